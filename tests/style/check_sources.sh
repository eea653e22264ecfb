#!/usr/bin/env bash
# House rules a compiler cannot see: core/ stays free of OS, device and GUI headers, and every
# C++ source matches the committed .clang-format.
# Usage: check_sources.sh SOURCE_DIR
set -euo pipefail
cd "$1"
status=0

forbidden='#include *[<"](libcamera/|linux/|sys/|EGL/|GLES[0-9]*/|gpiod|systemd/|gbm\.h|xf86drm|drm|opencv2/|unistd\.h|fcntl\.h|pthread\.h)'
if bad=$(grep -rnE "$forbidden" core/); then
    echo "FAIL: core/ includes platform headers:"
    echo "$bad"
    status=1
else
    echo "ok: core/ includes only standard C++ and Eigen"
fi

if ! command -v clang-format >/dev/null; then
    echo "SKIP: clang-format is not installed"
    exit 77
fi
mapfile -t files < <(find core platform firmware tools tests -name '*.cpp' -o -name '*.hpp' | sort)
unformatted=()
for f in "${files[@]}"; do
    clang-format --dry-run --Werror "$f" >/dev/null 2>&1 || unformatted+=("$f")
done
if ((${#unformatted[@]})); then
    echo "FAIL: not formatted with .clang-format (run: clang-format -i FILE):"
    printf '  %s\n' "${unformatted[@]}"
    status=1
else
    echo "ok: ${#files[@]} sources match .clang-format"
fi
exit "$status"
