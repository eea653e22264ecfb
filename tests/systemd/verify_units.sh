#!/usr/bin/env bash
# systemd-analyze verify on every shipped unit; parse problems are only warnings there, so any
# output at all fails. ExecStart points at the freshly built binary, since nothing is installed.
# Usage: verify_units.sh SOURCE_DIR MOODCAM_BINARY
set -euo pipefail
src="$1"
bin="$2"
if ! command -v systemd-analyze >/dev/null; then
    echo "SKIP: systemd-analyze is not installed"
    exit 77
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
status=0
for unit in "$src"/systemd/*.service; do
    name="$(basename "$unit")"
    sed "s|/usr/bin/moodcam|$bin|" "$unit" >"$work/$name"
    # Only what concerns our unit: units it pulls in (multi-user.target, ...) belong to the host.
    out="$(systemd-analyze verify --man=no "$work/$name" 2>&1 | grep -F "$name" || true)"
    if [[ -n "$out" ]]; then
        echo "FAIL: $name"
        echo "$out"
        status=1
    else
        echo "ok: $name"
    fi
done
exit "$status"
