#!/usr/bin/env bash
# Trains the shipped expression maps (models/expression_maps.mcm) and their loss plots: one
# CycleGAN pair per target on the synthetic speech + emotion process, deterministic for the seed.
# Two processes train at a time (one core each); a target takes 1–2 minutes on this machine.
set -euo pipefail
cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/.."
train=build/native/bin/moodcam-train
[[ -x "$train" ]] || { cmake --preset native >/dev/null && cmake --build --preset native --target moodcam-train; }
out="${1:-models/expression_maps.mcm}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
common=(--steps 10000 --seed 1 --keep-weight 0.3 --plots docs/images/training)
# Every target's generators have a logit skip: the paper's, from a neutral face at rest, drew sad
# as an open jaw and one raised brow (on real faces upstream's classifier then saw sad on 20 % of
# frames, 40 % with the skip; docs/real_faces.md). Happy also learns on neutral faces whose passing
# smiles and frowns reach 0.35 and may be one-sided, so that a one-sided smile keeps its side; on
# the other targets those data made them weaker.
"$train" "${common[@]}" --targets happy --logit-skip --neutral-expression-max 0.35 --neutral-asymmetry 1 \
    --out "$work/a.mcm" > "$work/a.log" &
"$train" "${common[@]}" --targets sad,angry,surprised --logit-skip --out "$work/b.mcm" > "$work/b.log" &
wait
cat "$work/a.log" "$work/b.log"
"$train" --merge "$work/a.mcm" --merge "$work/b.mcm" --out "$out"
