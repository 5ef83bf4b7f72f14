#!/usr/bin/env bash
# The README's pictures of the viewer, made again from today's program: the default scene with
# the status line and the panel (screenshot.png), compare mode (compare.png) and the error view
# (error-view.png). Each is the last of a few frames of `tessera view --screenshot`, under an
# X server of its own (Xvfb) with a window manager (openbox), as a user's desktop would run it.
#
#   scripts/screenshots.sh [OUT_DIR]     (default: docs/)
#
# Needs xvfb and openbox (apt-get install xvfb openbox), and builds tessera in release.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-docs}
mkdir -p "$out"
cargo build --release --quiet
display=:${SCREENSHOT_DISPLAY:-91}
Xvfb "$display" -screen 0 1600x1000x24 -nolisten tcp >/dev/null 2>&1 &
xvfb=$!
sleep 1
DISPLAY=$display openbox >/dev/null 2>&1 &
wm=$!
trap 'kill $wm $xvfb 2>/dev/null || true' EXIT
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
view() {
  DISPLAY=$display ./target/release/tessera view --width 1280 --height 720 --force "$@" 2>/dev/null
}
# The default scene after the frame-time governor has had forty frames to settle.
view --frames 40 --screenshot "$out/screenshot.png"
# Compare mode: Blinn-Phong with normal mapping left, Cook-Torrance with self-shadowed
# parallax occlusion mapping right.
view --frames 6 --model cube --material bricks --compare blinn-phong:normal-map cook-torrance:pom-shadow \
  --frame-target-ms 0 --screenshot "$out/compare.png"
# The error view: normal mapping's FLIP map against displacement at uniform level 64. (The
# governor is off in these two: they show techniques, not the frame rate.)
view --frames 6 --model sphere --material bricks --vt off --error-view --frame-target-ms 0 \
  --screenshot "$out/error-view.png"
echo "wrote $out/screenshot.png, $out/compare.png, $out/error-view.png"
