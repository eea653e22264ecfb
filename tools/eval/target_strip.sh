#!/usr/bin/env bash
# The README's picture of every target on a real neutral face: ../shared/faces/biden.jpg framed as a
# 1280×720 call, held still for 3 s, through the firmware for neutral, happy, sad, angry and
# surprised; frame 80 of each (after calibration and the fade-in), cropped to the face, side by side.
#
# Usage: tools/eval/target_strip.sh [BUILD_DIR] [OUT.png]   (default build/native, docs/images/real_face_targets.png)
# Needs the native build (moodcam, moodcam-frame-faces, the models) and ffmpeg.
set -euo pipefail
cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/../.."
build="${1:-build/native}"
out="${2:-docs/images/real_face_targets.png}"
work="$build/target_strip"
rm -rf "$work" && mkdir -p "$work/framed"
"$build/bin/moodcam-frame-faces" --list tests/data/real_faces/photos.json --assets build/assets --shared ../shared --out "$work/framed" >/dev/null
ffmpeg -loglevel error -y -loop 1 -i "$work/framed/biden_f0.png" -frames:v 90 -r 30 -c:v libx264 -qp 0 -pix_fmt yuv444p "$work/biden.mkv"
inputs=()
for t in neutral happy sad angry surprised; do
    mkdir -p "$work/$t"
    "$build/bin/moodcam" --input "$work/biden.mkv" --output "$work/$t/" --expression "$t" --model-dir "$build/models" \
        --size 0x0 >/dev/null 2>&1
    inputs+=(-i "$work/$t/frame_000080.png")
done
# The framed face is a third of the frame high, centred: 300×330 around it.
ffmpeg -loglevel error -y "${inputs[@]}" -filter_complex \
    "[0]crop=300:330:490:195[a];[1]crop=300:330:490:195[b];[2]crop=300:330:490:195[c];[3]crop=300:330:490:195[d];[4]crop=300:330:490:195[e];[a][b][c][d][e]hstack=5" \
    "$out"
echo "$out"
