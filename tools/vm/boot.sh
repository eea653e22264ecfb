#!/usr/bin/env bash
# Boots the image from tools/vm/image.sh once, headless, to run SHARE_DIR/suite.sh inside it.
#
# Usage: tools/vm/boot.sh IMAGE_DIR SHARE_DIR [TIMEOUT_S] [-- QEMU_ARGS...]
#   SHARE_DIR is the guest's /out (9p, tag "out"); the guest writes suite.log and suite.rc there, and
#   the serial console goes to SHARE_DIR/console.log. QEMU_ARGS are added last (e.g. -vga std,
#   -device virtio-gpu-pci). TIMEOUT_S (default 600) bounds the whole boot.
# Exit: the suite's exit code from SHARE_DIR/suite.rc; 1 if the suite wrote none (timeout, no boot,
#   no suite.sh); 77 (skip) if qemu-system-x86_64 is missing and cannot be installed.
set -euo pipefail

say() { printf 'vm-boot: %s\n' "$*"; }
die() { printf 'vm-boot: error: %s\n' "$*" >&2; exit 1; }

[[ $# -ge 2 ]] || die "usage: $0 IMAGE_DIR SHARE_DIR [TIMEOUT_S] [-- QEMU_ARGS...]"
IMAGE="$(cd "$1" && pwd)" || die "no image folder $1"
SHARE="$(cd "$2" && pwd)" || die "no share folder $2"
shift 2
TIMEOUT_S=600
if [[ $# -gt 0 && $1 != -- ]]; then TIMEOUT_S=$1; shift; fi
[[ $TIMEOUT_S =~ ^[0-9]+$ ]] || die "TIMEOUT_S must be a number of seconds, got '$TIMEOUT_S'"
if [[ $# -gt 0 && $1 == -- ]]; then shift; fi
EXTRA_ARGS=("$@")
readonly IMAGE SHARE TIMEOUT_S EXTRA_ARGS

for f in rootfs.img vmlinuz initrd.img; do
    [[ -f $IMAGE/$f ]] || die "$IMAGE/$f missing: build it with tools/vm/image.sh $IMAGE"
done
# Without a suite the guest only powers off again: no use spending a boot on it.
[[ -f $SHARE/suite.sh ]] || die "$SHARE/suite.sh missing: nothing for the VM to run"

if ! command -v qemu-system-x86_64 >/dev/null; then
    if [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null; then
        say "installing qemu-system-x86"
        { apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
            apt-get install -y -qq --no-install-recommends qemu-system-x86 qemu-utils; } >/dev/null 2>&1 || true
    fi
    if ! command -v qemu-system-x86_64 >/dev/null; then
        echo "SKIP: qemu-system-x86_64 is missing and could not be installed (apt-get install qemu-system-x86)"
        exit 77
    fi
fi

# Results of an earlier boot must not pass for this one's.
rm -f "$SHARE/suite.rc" "$SHARE/suite.log" "$SHARE/console.log"

# TCG only: KVM guests hang on this kind of machine. -snapshot keeps rootfs.img pristine (writes go
# to a temporary overlay). panic=1 with -no-reboot turns a kernel panic into a quick qemu exit
# instead of a wait for the timeout. No NIC: the suite gets everything through the share.
# No AVX: with qemu 7.2's TCG emulating AVX2, llvmpipe's texture sampling (the hdmi-gl sink's
# textured draw) faulted in its JIT code on a wild address, in every process after the first few,
# with the shader cache cleared too; with AVX and AVX2 off it ran every time (docs/devices.md).
qemu=(
    qemu-system-x86_64
    -accel tcg -cpu max,avx=off,avx2=off -m 2048 -smp 2
    -nographic -vga none -monitor none -serial "file:$SHARE/console.log"
    -no-reboot -snapshot
    -drive "file=$IMAGE/rootfs.img,format=raw,if=virtio"
    -kernel "$IMAGE/vmlinuz" -initrd "$IMAGE/initrd.img"
    -append "root=/dev/vda console=ttyS0 rw panic=1"
    -virtfs "local,path=$SHARE,mount_tag=out,security_model=none"
    -nic none
    "${EXTRA_ARGS[@]}"
)

say "booting (TCG, timeout ${TIMEOUT_S} s); console: $SHARE/console.log"
t0=$(date +%s)
qemu_rc=0
timeout --kill-after=10 "$TIMEOUT_S" "${qemu[@]}" </dev/null || qemu_rc=$?
elapsed=$(($(date +%s) - t0))

if [[ $qemu_rc -eq 124 || $qemu_rc -eq 137 ]]; then
    say "timeout: killed qemu after ${elapsed} s (TIMEOUT_S=$TIMEOUT_S)"
elif [[ $qemu_rc -ne 0 ]]; then
    say "qemu exited $qemu_rc after ${elapsed} s"
else
    say "powered off after ${elapsed} s"
fi

rc_text=""
[[ -f $SHARE/suite.rc ]] && rc_text="$(tr -d '[:space:]' <"$SHARE/suite.rc")"
if [[ ! $rc_text =~ ^[0-9]+$ ]]; then
    say "the suite wrote no exit code to $SHARE/suite.rc (did the VM boot and find suite.sh?); last console lines:"
    tail -n 20 "$SHARE/console.log" 2>/dev/null | sed 's/^/  | /' || true
    exit 1
fi
say "suite.sh exited $rc_text (log: $SHARE/suite.log)"
exit "$rc_text"
