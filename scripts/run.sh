#!/usr/bin/env bash
# Runs the game. Until the renderer lands this inspects a bundled level-sized sample and
# prints what the engine imported; pass your own arguments to run any `game` subcommand
# (e.g. `scripts/run.sh inspect my-level.gltf --json`).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/ensure-system-deps.sh
if [ $# -eq 0 ]; then
    set -- inspect test-assets/gltf/OrientationTest/OrientationTest.gltf
fi
exec cargo run --release --locked -q -p game -- "$@"
