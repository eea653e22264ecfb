#!/usr/bin/env bash
# Builds and runs every test: native Release, native Debug with sanitizers, and aarch64 under qemu
# (Pi 4 = cortex-a72; the vector kernels again on Pi 5 = cortex-a76). Installs what it needs first
# (tools/setup.sh).
set -euo pipefail
cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/.."

bash tools/setup.sh --aarch64

for preset in native native-debug aarch64; do
    echo "== $preset: configure and build"
    cmake --preset "$preset" >/dev/null
    cmake --build --preset "$preset"
done

for preset in native native-debug; do
    echo "== $preset: test"
    ctest --preset "$preset"
done
echo "== aarch64 (cortex-a72 under qemu, the Pi 4): test"
MOODCAM_QEMU_CPU=cortex-a72 ctest --preset aarch64
# The Pi 5's CPU runs the same binary; what could differ there is the vector code: the colour
# conversions and the int8 kernels with the networks on them.
echo "== aarch64 (cortex-a76 under qemu, the Pi 5): the NEON kernels again"
MOODCAM_QEMU_CPU=cortex-a76 ctest --preset aarch64 -R '^(ColorConvert|ReferenceKernels|KernelSelection|Mlp|Paths/|LandmarkAccuracy)'

echo "== aarch64: Debian package"
bash tests/packaging/check_deb.sh build/aarch64 arm64

# Real drivers and real systemd: the native .deb in a Debian 12 VM under qemu TCG (tools/vm/).
# 77: the VM cannot run on this machine, and run.sh says why.
echo "== the device suite in a VM"
rc=0
bash tools/vm/run.sh build/native || rc=$?
[[ $rc -eq 0 || $rc -eq 77 ]] || exit "$rc"
