#!/usr/bin/env bash
# systemd-analyze verify on every shipped unit; parse problems are only warnings there, so any
# output at all fails. ExecStart points at the freshly built binary, since nothing is installed.
# Then the service's exposure score, which must stay at or below 2.5.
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
for unit in "$src"/systemd/*.service "$src"/systemd/*.timer; do
    name="$(basename "$unit")"
    sed "s|/usr/bin/moodcam-health|$bin-health|; s|/usr/bin/moodcam |$bin |" "$unit" >"$work/$name"
    # Any output at all is a failure: verify reports problems as warnings and still exits 0.
    out="$(cd "$work" && systemd-analyze verify --man=no "$name" 2>&1 || true)"
    if [[ -n "$out" ]]; then
        echo "FAIL: $name"
        echo "$out"
        status=1
    else
        echo "ok: $name"
    fi
done
# Exposure of the firmware's service: at most 2.5 ("OK" or better), the figure in the README.
score="$(systemd-analyze security --offline=true "$work/moodcam.service" 2>&1 | sed -n 's/.*Overall exposure level for moodcam.service: \([0-9.]*\).*/\1/p')"
if [[ -z "$score" ]]; then
    echo "FAIL: systemd-analyze security printed no exposure level for moodcam.service"
    status=1
elif awk -v s="$score" 'BEGIN { exit !(s <= 2.5) }'; then
    echo "ok: moodcam.service exposure $score (<= 2.5)"
else
    echo "FAIL: moodcam.service exposure $score > 2.5"
    status=1
fi
exit "$status"
