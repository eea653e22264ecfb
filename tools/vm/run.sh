#!/usr/bin/env bash
# The device suite end to end: the firmware's .deb built from a finished native build, a Debian 12
# VM image with the kernel's real drivers (cached outside the checkout, so a fresh clone on the same
# machine reuses it), one boot under qemu TCG running tools/vm/suite.sh, and the results brought
# back and checked here.
#
# Usage: tools/vm/run.sh [BUILD_DIR]      (default build/native)
#   MOODCAM_VM_CACHE   where the image is kept (default /var/cache/moodcam-vm)
# Exit: 0 all cases passed or skipped, 1 a case failed, 77 the VM cannot run here (said why).
set -euo pipefail
cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/../.."
build="${1:-build/native}"
cache="${MOODCAM_VM_CACHE:-/var/cache/moodcam-vm}"
say() { printf 'vm: %s\n' "$*"; }

if [[ $(id -u) -ne 0 ]]; then
    say "SKIP: the VM image needs root (mmdebstrap's root mode keeps file owners)"
    exit 77
fi
if ! command -v cpack >/dev/null || ! command -v dpkg-deb >/dev/null; then
    say "SKIP: cpack or dpkg-deb is not installed"
    exit 77
fi
started=$(date +%s)
rc=0
bash tools/vm/image.sh "$cache" || rc=$?
[[ $rc -eq 0 ]] || exit "$rc"

share="$build/vm"
rm -rf "$share" && mkdir -p "$share"
(cd "$build" && cpack -G DEB -B "$PWD/vm/deb" >/dev/null)
deb="$(ls "$share"/deb/moodcam_*_amd64.deb | head -1)"
cp "$deb" "$share/moodcam.deb"
rm -rf "$share/deb"
cp tools/vm/suite.sh "$share/suite.sh"
booted=$(date +%s)
set +e
# Two display cards for the DRM cases: -vga std is bochs-drm, virtio-gpu-pci is virtio_gpu.
bash tools/vm/boot.sh "$cache" "$share" 900 -- -vga std -device virtio-gpu-pci
rc=$?
set -e
[[ $rc -eq 77 ]] && exit 77

# What the host can judge better than the VM: the frames read from vivid show its test pattern
# (colour bars, dark to bright), not a blank or torn buffer.
results="$share/results.txt"
touch "$results"
frame="$(ls "$share"/frames/*.png 2>/dev/null | tail -1)"
if [[ -n "$frame" ]] && command -v ffmpeg >/dev/null; then
    range="$(ffmpeg -v error -i "$frame" -vf "signalstats,metadata=print:file=-" -f null - 2>/dev/null |
        awk -F= '/YMIN=/{lo=$2} /YMAX=/{hi=$2} END{print hi - lo}')"
    if [[ "${range:-0}" -gt 150 ]]; then
        echo "PASS vivid_frames: the last frame read back spans luma $range levels (vivid's colour bars)" >>"$results"
    else
        echo "FAIL vivid_frames: the last frame read back spans only ${range:-0} luma levels" >>"$results"
    fi
fi
# The frames the loopback's reader took are the test pattern the firmware wrote, not a blank
# buffer: YUYV's luma bytes (every other one) span most of the range.
if [[ -s "$share/loopback.yuyv" ]]; then
    span="$(head -c $((640 * 480 * 2)) "$share/loopback.yuyv" | od -An -v -tu1 -w2 | awk '{if (NR == 1 || $1 < lo) lo = $1; if ($1 > hi) hi = $1} END {print hi - lo}')"
    if [[ "${span:-0}" -gt 150 ]]; then
        echo "PASS loopback_frames: the first frame the reader took spans luma $span levels (the test pattern)" >>"$results"
    else
        echo "FAIL loopback_frames: the first frame the reader took spans only ${span:-0} luma levels" >>"$results"
    fi
fi
# What ffmpeg read from the loopback is what the firmware composited: the test pattern's frame n (no
# face, so the frame goes out as it came in), drawn again here by the same firmware and converted to
# YUYV by ffmpeg. The frame's number is stamped in its first eight pixels, one byte each as grey;
# the pattern repeats every 256 frames apart from that stamp.
if [[ -s "$share/loopback_ffmpeg.yuyv" ]] && command -v ffmpeg >/dev/null; then
    frame_bytes=$((640 * 480 * 2))
    head -c "$frame_bytes" "$share/loopback_ffmpeg.yuyv" >"$share/loopback_first.yuyv"
    # Luma of grey v in the firmware's BT.601: ((220 v + 128) >> 8) + 16, which gives some pairs of
    # bytes the same luma: the stamp is read to within one, and the frames around it are tried (the
    # frame itself scores ≈ 50 dB, its neighbours ≈ 25 dB).
    n="$(od -An -v -tu1 -N16 "$share/loopback_first.yuyv" | awk '{ for (i = 1; i <= NF; i += 2) { v = int(($i - 16) * 256 / 220 + 0.5); if (v < 0) v = 0; n += v * 256 ^ ((i - 1) / 2) } } END { print n }')"
    m=$((n % 256))
    rm -rf "$share/expected"
    "$build/bin/moodcam" --input test-pattern --size 640x480 --frames $((m + 3)) --output "$share/expected/" >/dev/null 2>&1
    best=0 best_k=-1
    for k in $((m - 2)) $((m - 1)) $m $((m + 1)) $((m + 2)); do
        png="$share/expected/$(printf 'frame_%06d.png' "$k")"
        [[ $k -ge 0 && -f "$png" ]] || continue
        y="$(ffmpeg -v info -nostdin -f rawvideo -pix_fmt yuyv422 -s 640x480 -i "$share/loopback_first.yuyv" -i "$png" \
            -lavfi '[1]format=yuyv422[b];[0][b]psnr' -f null - 2>&1 | sed -n 's/.*PSNR y:\([0-9.inf]*\).*/\1/p' | tail -1)"
        [[ "$y" == inf ]] && y=99
        if awk -v a="${y:-0}" -v b="$best" 'BEGIN { exit !(a > b) }'; then best="$y" best_k=$k; fi
    done
    rm -rf "$share/expected"
    if awk -v a="$best" 'BEGIN { exit !(a >= 40) }'; then
        echo "PASS loopback_content: the first frame ffmpeg read (stamp read as $n) is the test pattern's frame $((n - m + best_k)) as composited (luma PSNR $best dB against the same firmware's frame drawn here)" >>"$results"
    else
        echo "FAIL loopback_content: the first frame ffmpeg read (stamp $n) is no frame the firmware drew: best luma PSNR $best dB (frame $best_k)" >>"$results"
    fi
fi
echo
say "results ($(grep -c '^PASS' "$results") passed, $(grep -c '^FAIL' "$results") failed, $(grep -c '^SKIP' "$results") skipped;" \
    "image $((booted - started)) s, boot and suite $(($(date +%s) - booted)) s; logs in $share/logs):"
cat "$results"
if [[ $rc -ne 0 ]] || grep -q '^FAIL' "$results" || ! grep -q '^PASS' "$results"; then
    say "FAILED (suite exit $rc)"
    exit 1
fi
