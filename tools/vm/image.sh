#!/usr/bin/env bash
# Builds a Debian 12 (bookworm) amd64 VM image with real kernel drivers (vivid, vgem, ...) for the
# tests that this machine's own kernel cannot run. Boot it with tools/vm/boot.sh.
#
# Usage: tools/vm/image.sh OUT_DIR
#   Writes OUT_DIR/rootfs.img (ext4), OUT_DIR/vmlinuz, OUT_DIR/initrd.img and OUT_DIR/stamp.
#   Cached: nothing is rebuilt while OUT_DIR/stamp matches this script and the package list
#   (delete the stamp to force a rebuild, e.g. to pick up Debian point-release updates).
# Environment:
#   MOODCAM_VM_EXTRA        more packages for the image, space-separated (e.g.
#                           "linux-headers-amd64 gcc v4l2loopback-dkms": the module builds during dpkg)
#   MOODCAM_DEBIAN_MIRROR   Debian mirror (default: http://deb.debian.org/debian)
#   MOODCAM_DEBIAN_SECURITY Debian security mirror (default: http://deb.debian.org/debian-security)
#
# In the image, moodcam-vm-suite.service mounts the 9p share tagged "out" at /out, runs
# /out/suite.sh (output to /out/suite.log and the console, exit code to /out/suite.rc) and powers off.
# Needs root: mmdebstrap's root mode and mkfs.ext4 -d keep the files' owners only that way.
set -euo pipefail

SELF="$(readlink -f "${BASH_SOURCE[0]}")"
REPO="$(cd "$(dirname "$SELF")/../.." && pwd)"
readonly SELF REPO
readonly SUITE=bookworm
readonly DEBIAN_MIRROR="${MOODCAM_DEBIAN_MIRROR:-http://deb.debian.org/debian}"
readonly DEBIAN_SECURITY="${MOODCAM_DEBIAN_SECURITY:-http://deb.debian.org/debian-security}"

say() { printf 'vm-image: %s\n' "$*"; }
die() { printf 'vm-image: error: %s\n' "$*" >&2; exit 1; }

[[ $# -eq 1 ]] || die "usage: $0 OUT_DIR"
[[ $(id -u) -eq 0 ]] || die "must run as root (mmdebstrap root mode; mkfs.ext4 -d copies file owners)"
OUT="$(mkdir -p "$1" && cd "$1" && pwd)"
readonly OUT

# --- host tools -------------------------------------------------------------------------------------
# command -> Debian package; apt only runs when one is missing.
declare -rA HOST_TOOLS=(
    [mmdebstrap]=mmdebstrap [mkfs.ext4]=e2fsprogs
    [qemu-system-x86_64]=qemu-system-x86 [qemu-img]=qemu-utils
)
missing=()
for cmd in "${!HOST_TOOLS[@]}"; do
    command -v "$cmd" >/dev/null || missing+=("${HOST_TOOLS[$cmd]}")
done
if ((${#missing[@]})); then
    say "installing host tools: ${missing[*]}"
    apt-get update -qq
    # No recommends: the GUI, OVMF and the other qemu front ends are not needed for a serial console.
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# --- package list -----------------------------------------------------------------------------------
# The firmware .deb's runtime dependencies, read from cmake/packaging.cmake so that the image follows
# the package: a suite can then `dpkg -i` the built .deb with no network in the VM.
deb_depends() {
    local file="$REPO/cmake/packaging.cmake" text
    text="$(sed -n '/set(CPACK_DEBIAN_PACKAGE_DEPENDS/,/")/p' "$file" | tr '\n' ' ' | grep -o '"[^"]*"' | head -n1)" ||
        die "no CPACK_DEBIAN_PACKAGE_DEPENDS string in $file"
    # "a (>= 1), b | c" -> "a b": versions dropped (the suite is fixed), first alternative taken.
    tr -d '"' <<<"$text" | tr ',' '\n' | sed -e 's/|.*//' -e 's/([^)]*)//g' -e 's/[[:space:]]//g' | sed '/^$/d'
}
mapfile -t DEB_DEPENDS < <(deb_depends)
((${#DEB_DEPENDS[@]})) || die "empty dependency list read from cmake/packaging.cmake"

# libgl1-mesa-dri holds the driver (llvmpipe, kms_swrast) without which EGL finds no device; the
# kernel headers and gcc let v4l2loopback-dkms (the package's Recommends) build during dpkg.
# The loopback's readers: ffmpeg, and GStreamer's v4l2src. The kernel's source, for gpio-sim.
readonly SUITE_PACKAGES=(libgl1-mesa-dri linux-headers-amd64 gcc v4l2loopback-dkms ffmpeg gstreamer1.0-tools
    gstreamer1.0-plugins-good linux-source-6.1)

# shellcheck disable=SC2206  # word splitting of the extra list is intended
PACKAGES=(
    systemd systemd-sysv udev kmod linux-image-amd64 v4l-utils
    "${DEB_DEPENDS[@]}"
    "${SUITE_PACKAGES[@]}"
    ${MOODCAM_VM_EXTRA:-}
)
mapfile -t PACKAGES < <(printf '%s\n' "${PACKAGES[@]}" | sort -u)
readonly PACKAGES

# --- cache ------------------------------------------------------------------------------------------
stamp_text="script $(sha256sum "$SELF" | cut -d' ' -f1)
packages ${PACKAGES[*]}"
if [[ -f $OUT/stamp && -f $OUT/rootfs.img && -f $OUT/vmlinuz && -f $OUT/initrd.img ]] &&
    [[ "$(cat "$OUT/stamp")" == "$stamp_text" ]]; then
    say "up to date: $OUT (stamp matches)"
    exit 0
fi

# --- root file system -------------------------------------------------------------------------------
# mmdebstrap's root mode mounts /proc, /sys and /dev in the chroot: a container without
# CAP_SYS_ADMIN cannot, and then there is no image to boot here (77: skipped, with the reason).
probe="$(mktemp -d)"
if ! mount -t tmpfs moodcam-probe "$probe" 2>/dev/null; then
    rmdir "$probe"
    say "SKIP: this machine cannot mount file systems (no CAP_SYS_ADMIN), which mmdebstrap needs for the image"
    exit 77
fi
umount "$probe" && rmdir "$probe"

readonly ROOT="$OUT/rootfs.tmp"
cleanup() { rm -rf "$ROOT" "$OUT/rootfs.img.tmp"; }
trap cleanup EXIT
cleanup
rm -f "$OUT/stamp"

# The unit's script. FailureAction/SuccessAction in the unit power off even if this script dies,
# so a broken suite cannot leave the VM running until boot.sh's timeout.
read -r -d '' SUITE_RUNNER <<'EOF' || true
#!/bin/bash
# Runs /out/suite.sh from the 9p share "out"; its output goes to /out/suite.log and the console.
set -uo pipefail
mkdir -p /out
if ! mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 out /out; then
    echo "moodcam-vm-suite: cannot mount the 9p share 'out' at /out"
    exit 1
fi
if [[ ! -f /out/suite.sh ]]; then
    echo "moodcam-vm-suite: no /out/suite.sh, nothing to run"
    exit 0
fi
echo "moodcam-vm-suite: running /out/suite.sh"
rm -f /out/suite.rc
cd /out
# Run through bash so that a suite without the executable bit (9p keeps host modes) still runs.
if [[ -x /out/suite.sh ]]; then runner=(/out/suite.sh); else runner=(bash /out/suite.sh); fi
"${runner[@]}" </dev/null 2>&1 | tee /out/suite.log
rc=${PIPESTATUS[0]}
echo "$rc" >/out/suite.rc
sync
echo "moodcam-vm-suite: suite.sh exited $rc"
# A failing suite is reported through suite.rc; the unit fails only when the runner itself does.
exit 0
EOF

read -r -d '' SUITE_UNIT <<'EOF' || true
[Unit]
Description=moodcam VM test suite from the 9p share "out"
After=local-fs.target
# poweroff-force skips the orderly stop of every unit: the results are on the host already.
SuccessAction=poweroff-force
FailureAction=poweroff-force

[Service]
Type=oneshot
ExecStart=/usr/local/sbin/moodcam-vm-suite
StandardOutput=tty
StandardError=inherit
TTYPath=/dev/ttyS0
# Services get no HOME; tools that keep state there (v4l2-ctl, ffmpeg) expect one.
Environment=HOME=/root
WorkingDirectory=/root

[Install]
WantedBy=multi-user.target
EOF

say "mmdebstrap $SUITE amd64 minbase: ${#PACKAGES[@]} packages + dependencies"
t0=$(date +%s)
# Mirrors are given explicitly: without them mmdebstrap reads sources from stdin when it is no tty.
# The hook's "$1" is the root folder, expanded by mmdebstrap.
# Docs, man pages and locales are left out: nothing in the VM reads them and they cost space and time.
# shellcheck disable=SC2016
mmdebstrap --quiet --mode=root --variant=minbase --architectures=amd64 \
    --include="$(IFS=,; echo "${PACKAGES[*]}")" \
    --dpkgopt='path-exclude=/usr/share/man/*' \
    --dpkgopt='path-exclude=/usr/share/locale/*' \
    --dpkgopt='path-include=/usr/share/locale/locale.alias' \
    --dpkgopt='path-exclude=/usr/share/doc/*' \
    --dpkgopt='path-include=/usr/share/doc/*/copyright' \
    --dpkgopt='path-exclude=/usr/share/info/*' \
    --essential-hook='printf "/dev/vda / ext4 rw,errors=remount-ro 0 1\n" >"$1/etc/fstab"' \
    "$SUITE" "$ROOT" \
    "deb $DEBIAN_MIRROR $SUITE main" \
    "deb $DEBIAN_MIRROR $SUITE-updates main" \
    "deb $DEBIAN_SECURITY $SUITE-security main" </dev/null
say "mmdebstrap done in $(($(date +%s) - t0)) s"

say "configuring the image"
echo moodcam-vm >"$ROOT/etc/hostname"
printf '127.0.0.1\tlocalhost\n127.0.1.1\tmoodcam-vm\n' >"$ROOT/etc/hosts"
# Root logs in on the serial console without a password: the VM is throwaway and has no network.
chroot "$ROOT" passwd -d root >/dev/null
# A fixed machine id: with none, every -snapshot boot is a "first boot" and systemd-firstboot would
# wait on the console for a locale and a root password.
od -An -N16 -tx1 /dev/urandom | tr -d ' \n' >"$ROOT/etc/machine-id"
echo >>"$ROOT/etc/machine-id"
ln -sf /dev/null "$ROOT/etc/systemd/system/systemd-firstboot.service"

mkdir -p "$ROOT/usr/local/sbin" "$ROOT/etc/systemd/system/multi-user.target.wants" \
    "$ROOT/etc/systemd/system/serial-getty@ttyS0.service.d"
printf '%s\n' "$SUITE_RUNNER" >"$ROOT/usr/local/sbin/moodcam-vm-suite"
chmod 0755 "$ROOT/usr/local/sbin/moodcam-vm-suite"
printf '%s\n' "$SUITE_UNIT" >"$ROOT/etc/systemd/system/moodcam-vm-suite.service"
ln -sf /etc/systemd/system/moodcam-vm-suite.service \
    "$ROOT/etc/systemd/system/multi-user.target.wants/moodcam-vm-suite.service"
# agetty's vhangup on ttyS0 would cut the suite's console output; after the suite the VM is off, so
# the login prompt only appears when the suite unit is masked (systemd.mask=moodcam-vm-suite.service).
cat >"$ROOT/etc/systemd/system/serial-getty@ttyS0.service.d/after-suite.conf" <<'EOF'
[Unit]
After=moodcam-vm-suite.service
EOF

kernels=("$ROOT"/boot/vmlinuz-*)
[[ ${#kernels[@]} -eq 1 && -f ${kernels[0]} ]] || die "expected one kernel in $ROOT/boot, found: ${kernels[*]}"
kver="${kernels[0]##*/vmlinuz-}"

# gpio-sim for the buttons: Debian 12's kernel is built without it and without irq_sim, so both are
# built here from the kernel's own source as one module. irq_to_desc is not exported to modules:
# the simulator's interrupt handler calls generic_handle_irq instead. Only the three source files
# are kept from the 140 MB source package, which is then purged.
# The headers come from the same source package as linux-source (linux-image is re-signed, with a
# version of its own).
headers_version="$(chroot "$ROOT" dpkg-query -W -f='${Version}' "linux-headers-$kver")"
source_version="$(chroot "$ROOT" dpkg-query -W -f='${Version}' linux-source-6.1)"
[[ "$headers_version" == "$source_version" ]] ||
    die "linux-source-6.1 $source_version is not the source of linux-headers-$kver $headers_version (the mirror is mid-update?)"
gpio_build="$ROOT/tmp/gpio-sim"
mkdir -p "$gpio_build"
tar -xJf "$ROOT/usr/src/linux-source-6.1.tar.xz" -C "$gpio_build" --strip-components=3 \
    linux-source-6.1/drivers/gpio/gpio-sim.c linux-source-6.1/drivers/gpio/gpiolib.h linux-source-6.1/kernel/irq/irq_sim.c
mv "$gpio_build/gpio-sim.c" "$gpio_build/gpio-sim-main.c"
sed -i 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq(irqnum);/' "$gpio_build/irq_sim.c"
grep -q 'generic_handle_irq(irqnum);' "$gpio_build/irq_sim.c" || die "irq_sim.c of $source_version: the irq_to_desc call to replace is not there"
printf 'obj-m := gpio-sim.o\ngpio-sim-objs := gpio-sim-main.o irq_sim.o\n' >"$gpio_build/Kbuild"
chroot "$ROOT" make -s -C "/usr/src/linux-headers-$kver" M=/tmp/gpio-sim modules >/dev/null ||
    die "building gpio-sim for $kver failed"
install -D -m 0644 "$gpio_build/gpio-sim.ko" "$ROOT/usr/local/lib/moodcam-vm/gpio-sim.ko"
rm -rf "$gpio_build"
chroot "$ROOT" dpkg --purge linux-source-6.1 >/dev/null
say "gpio-sim built for $kver from linux-source-6.1 $source_version"

# --- kernel, initrd, ext4 image ---------------------------------------------------------------------
initrds=("$ROOT"/boot/initrd.img-*)
[[ ${#initrds[@]} -eq 1 && -f ${initrds[0]} ]] || die "expected one initrd in $ROOT/boot, found: ${initrds[*]}"
# Readable by anyone, so that boot.sh does not need root.
install -m 0644 "${kernels[0]}" "$OUT/vmlinuz"
install -m 0644 "${initrds[0]}" "$OUT/initrd.img"

# Size: the tree plus a third and 512 MiB, room for a suite that installs the .deb or writes files.
used_mb=$(du -sxm "$ROOT" | cut -f1)
size_mb=$((used_mb + used_mb / 3 + 512))
say "mkfs.ext4 -d: $used_mb MiB of files into a $size_mb MiB image"
rm -f "$OUT/rootfs.img.tmp"
# -q still prints "Creating regular file" on stdout.
mkfs.ext4 -q -F -L moodcam-vm -d "$ROOT" "$OUT/rootfs.img.tmp" "${size_mb}M" >/dev/null
mv -f "$OUT/rootfs.img.tmp" "$OUT/rootfs.img"
printf '%s\n' "$stamp_text" >"$OUT/stamp"
say "done in $(($(date +%s) - t0)) s: $OUT/rootfs.img ($(du -m --apparent-size "$OUT/rootfs.img" | cut -f1) MiB, $(du -m "$OUT/rootfs.img" | cut -f1) MiB on disk), kernel ${kernels[0]##*/}"
