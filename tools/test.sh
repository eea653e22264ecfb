#!/usr/bin/env bash
# Builds and runs every test: native Release, native Debug with sanitizers, and aarch64 under qemu
# (Pi 4 = cortex-a72 and Pi 5 = cortex-a76). Installs what it needs first (tools/setup.sh).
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
for cpu in cortex-a72 cortex-a76; do
    echo "== aarch64 ($cpu under qemu): test"
    MOODCAM_QEMU_CPU="$cpu" ctest --preset aarch64
done
echo "== aarch64: Debian package"
bash tests/packaging/check_deb.sh build/aarch64 arm64
