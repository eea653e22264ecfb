#!/usr/bin/env bash
# Makes the talking demo clip (the astronaut photo, fitted and re-rendered speaking) and plays it through
# the firmware, writing the transformed video and a side-by-side one to build/demo/.
# Installs what it needs first (tools/setup.sh), then builds the native Release preset.
set -euo pipefail
cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/.."

bash tools/setup.sh
cmake --preset native >/dev/null
cmake --build --preset native --target moodcam moodcam-models moodcam-demo-input
mkdir -p build/demo
build/native/bin/moodcam --config config/moodcam.toml --model-dir build/native/models \
    --input build/native/demo/astronaut-talking.mp4 \
    --output build/demo/astronaut-moodcam.mp4 \
    --expression "${MOODCAM_DEMO_EXPRESSION:-happy}" --stats
build/native/bin/moodcam --config config/moodcam.toml --model-dir build/native/models \
    --input build/native/demo/astronaut-talking.mp4 \
    --output build/demo/astronaut-side-by-side.mp4 --side-by-side \
    --expression "${MOODCAM_DEMO_EXPRESSION:-happy}"
echo "demo: wrote build/demo/astronaut-moodcam.mp4 (and astronaut-side-by-side.mp4: input left, output right)"
