#!/usr/bin/env bash
# Plays the bundled demo clip through the firmware and writes the result to build/demo/.
# Installs what it needs first (tools/setup.sh), then builds the native Release preset.
set -euo pipefail
cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/.."

bash tools/setup.sh
cmake --preset native >/dev/null
cmake --build --preset native --target moodcam moodcam-models
mkdir -p build/demo
build/native/bin/moodcam --config config/moodcam.toml --model-dir build/native/models \
    --input build/assets/demo/astronaut.mp4 \
    --output build/demo/astronaut-moodcam.mp4 \
    --expression "${MOODCAM_DEMO_EXPRESSION:-happy}" --stats
echo "demo: wrote build/demo/astronaut-moodcam.mp4"
