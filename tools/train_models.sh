#!/usr/bin/env bash
# Trains the shipped expression maps (models/expression_maps.mcm) and their loss plots: one
# CycleGAN pair per target on the synthetic speech + emotion process, deterministic for the seed.
# Two targets train at a time (one core each); each takes about 2 minutes on this machine.
set -euo pipefail
cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/.."
train=build/native/bin/moodcam-train
[[ -x "$train" ]] || { cmake --preset native >/dev/null && cmake --build --preset native --target moodcam-train; }
out="${1:-models/expression_maps.mcm}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
common=(--steps 10000 --seed 1 --keep-weight 0.3 --plots docs/images/training)
"$train" "${common[@]}" --targets happy,sad --out "$work/a.mcm" > "$work/a.log" &
"$train" "${common[@]}" --targets angry,surprised --out "$work/b.mcm" > "$work/b.log" &
wait
cat "$work/a.log" "$work/b.log"
"$train" --merge "$work/a.mcm" --merge "$work/b.mcm" --out "$out"
