#!/usr/bin/env bash
# The real-face yardstick end to end: every test face that upstream face-api calls neutral, framed as a
# 1280×720 call and held still for 3 s, through the firmware for each target; upstream's expression net
# scores the output frames after calibration and fade-in against the untouched ones.
#
# Usage: tools/eval/real_faces.sh [BUILD_DIR] [TARGET...]    (default build/native; happy sad angry surprised)
#   MOODCAM_EVAL_SOURCE=happy   the faces upstream calls happy instead (a smiling user; at most 6)
# Needs the native build (moodcam, moodcam-frame-faces, the models), ffmpeg and tools/eval/setup.sh.
set -euo pipefail
cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/../.."
build="${1:-build/native}"
work_suffix="${MOODCAM_EVAL_SUFFIX:-}"
source_class="${MOODCAM_EVAL_SOURCE:-neutral}"
shift || true
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(happy sad angry surprised)
bash tools/eval/setup.sh
work="$build/eval$work_suffix"
rm -rf "$work" && mkdir -p "$work/framed"
"$build/bin/moodcam-frame-faces" --list tests/data/real_faces/photos.json --assets build/assets --shared ../shared --out "$work/framed" >/dev/null
# The faces upstream calls neutral (or the source class) on their framed picture
# (tests/data/real_faces/framed_upstream.jsonl).
mapfile -t faces < <(node -e '
  const lines = require("fs").readFileSync(process.argv[1], "utf8").trim().split("\n");
  let shown = 0;
  for (const l of lines) {
    const d = JSON.parse(l);
    const c = (f) => Math.hypot(f.box[0] + f.box[2] / 2 - 640, f.box[1] + f.box[3] / 2 - 360);
    const f = d.faces.sort((a, b) => c(a) - c(b))[0];
    if (!f || c(f) > 100) continue;
    const top = Object.entries(f.expressions).sort((a, b) => b[1] - a[1])[0][0];
    if (top === process.argv[2] && shown++ < 6) console.log(d.image.replace(/\.png$/, ""));
  }' tests/data/real_faces/framed_upstream.jsonl "$source_class")
echo "$source_class faces: ${faces[*]}"
# 90 frames: 30 to learn the person, 3 for the appearance, then the 300 ms fade; frames 55.. are scored.
skip=55
for face in "${faces[@]}"; do
    ffmpeg -loglevel error -y -loop 1 -i "$work/framed/$face.png" -frames:v 90 -r 30 -c:v libx264 -qp 0 -pix_fmt yuv444p "$work/$face.mkv"
    for t in neutral "${targets[@]}"; do
        mkdir -p "$work/$face-$t/all" "$work/$face-$t/scored"
        "$build/bin/moodcam" --input "$work/$face.mkv" --output "$work/$face-$t/all/" --expression "$t" \
            --model-dir "$build/models" --size 0x0 >/dev/null 2>&1
        # Every 5th frame from the first scored one: upstream takes about a second a frame here.
        for ((i = skip; i < 90; i += 5)); do
            cp "$work/$face-$t/all/$(printf 'frame_%06d.png' "$i")" "$work/$face-$t/scored/"
        done
    done
done
for t in neutral "${targets[@]}"; do
    prefixes=()
    for face in "${faces[@]}"; do prefixes+=("$work/$face-$t"); done
    # One report over all faces: the frames of every face pooled, matched by name within each face.
    # Only the face at the centre is the user's (a bystander is never scored in its place); an output
    # frame where the classifier finds no face there is a miss. A face the classifier does not find
    # even untouched (the neutral target's output) cannot be scored, and is named.
    for face in "${faces[@]}"; do
        node tools/eval/expressions.mjs --target "$t" --centred 0.15 --baseline "$work/$face-neutral/scored" --json "$work/$face-$t/scored" \
            > "$work/$face-$t.json" 2>/dev/null || true
    done
    node -e '
      const fs = require("fs");
      const [t, ...files] = process.argv.slice(1);
      let frames = 0, hits = 0, p = 0, lost = 0, rise = 0, riseN = 0;
      const unscored = [];
      for (const f of files) {
        const text = fs.readFileSync(f + ".json", "utf8").trim();
        const r = text ? JSON.parse(text) : null;
        if (!r || !r.baseline || !r.baseline.frames_with_face) { unscored.push(f.replace(/.*\//, "")); continue; }
        const o = r.output, n = o.frames_with_face;
        frames += o.frames; lost += o.frames - n; hits += (o.hit_rate ?? 0) * n; p += (o.mean_target ?? 0) * n;
        if (r.rise && r.rise.mean !== null) { rise += r.rise.mean * r.rise.matched_frames; riseN += r.rise.matched_frames; }
      }
      const fmt = (v) => (frames ? (v / frames).toFixed(3) : "-");
      console.log(`${t.padEnd(10)} frames ${frames}  hit rate ${fmt(hits)}  mean p ${fmt(p)}  rise ${riseN ? (rise / riseN).toFixed(3) : "-"}`
        + `  face lost ${lost}${unscored.length ? `  not scored (no face untouched): ${unscored.join(" ")}` : ""}`);
    ' "$t" "${prefixes[@]}"
done
