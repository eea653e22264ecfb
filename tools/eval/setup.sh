#!/usr/bin/env bash
# Installs the eval tools' node_modules from package-lock.json; idempotent, and fast when nothing changed.
#
# Usage: tools/eval/setup.sh
# Runs `npm ci` only when node_modules/ is missing or package-lock.json changed since the last install
# (node_modules/.moodcam-stamp holds the lock's sha256). Installs Debian's npm (apt-get) only if npm is missing.
# Install scripts are not run: nothing here needs one (the tfjs .wasm binaries ship inside the npm package).
set -euo pipefail

readonly DIR="$(cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")" && pwd)"
readonly LOCK="$DIR/package-lock.json"
readonly STAMP="$DIR/node_modules/.moodcam-stamp"

if ! command -v npm >/dev/null || ! command -v node >/dev/null; then
    echo "eval/setup: installing Debian's nodejs and npm" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq nodejs npm >/dev/null
fi

want="$(sha256sum "$LOCK" | cut -d' ' -f1)"
if [[ -f "$STAMP" && "$(cat "$STAMP")" == "$want" ]]; then
    exit 0
fi

echo "eval/setup: npm ci in $DIR" >&2
npm ci --prefix "$DIR" --ignore-scripts --no-audit --no-fund --loglevel=error
echo "$want" >"$STAMP"
