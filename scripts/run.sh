#!/usr/bin/env bash
# Runs the game. With no arguments it plays level 1 in a window when a display is reachable
# (docs/game.md: controls), and otherwise plays level 1's committed replay headless, writing
# its frames, a contact sheet and the final state to play-frames/. Pass your own arguments to
# run any `game` subcommand (e.g. `scripts/run.sh inspect my-level.gltf --json`).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/ensure-system-deps.sh
if [ $# -eq 0 ]; then
    if [ -n "${DISPLAY:-}" ] && xdpyinfo >/dev/null 2>&1; then
        echo "Playing level 1 in a window (WASD or the left stick to walk, drag the mouse or Q/R to turn, Space to jump, E to switch a generator, Esc to quit)." >&2
        set -- play levels/level1/level.json
    else
        echo "No X display reachable: playing level 1's committed replay headless; frames, contact_sheet.png and state.json go to play-frames/." >&2
        set -- play --replay levels/level1/complete.replay.json --headless --out play-frames \
            --every 120 --size 640x360 --validation
    fi
fi
# The build (minutes the first time) prints cargo's progress; the game starts when it is done.
echo "Building the game (release; cargo shows its progress)..." >&2
exec cargo run --release --locked -p game -- "$@"
