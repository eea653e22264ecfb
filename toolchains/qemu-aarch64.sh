#!/usr/bin/env bash
# Runs an aarch64 program from the arm64 sysroot under qemu-user (CMAKE_CROSSCOMPILING_EMULATOR).
#
#   toolchains/qemu-aarch64.sh ./build/arm64/tests/core_tests --gtest_brief=1
# Environment:
#   MOODCAM_SYSROOT   sysroot (default: <repo>/build/sysroot-arm64)
#   MOODCAM_QEMU_CPU  emulated CPU (default cortex-a72 = Pi 4, no dot product; cortex-a76 = Pi 5, has it)
set -euo pipefail

sysroot="${MOODCAM_SYSROOT:-$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/../build/sysroot-arm64}"
if [[ ! -e "$sysroot/lib/ld-linux-aarch64.so.1" ]]; then
    echo "qemu-aarch64.sh: no arm64 sysroot at $sysroot (run tools/setup.sh --aarch64)" >&2
    exit 127
fi
sysroot="$(readlink -f "$sysroot")"
lib="$sysroot/usr/lib/aarch64-linux-gnu"

# blas/ and lapack/ stand in for the update-alternatives links the extracted sysroot lacks.
exec qemu-aarch64-static -L "$sysroot" -cpu "${MOODCAM_QEMU_CPU:-cortex-a72}" \
    -E LD_LIBRARY_PATH="$lib/blas:$lib/lapack" "$@"
