#!/usr/bin/env bash
# Uniform displacement against the thesis' own GL pipeline, side by side in one run on this
# machine: the sphere in bricks from plain textures, 640x360, 4x MSAA. Runs gl-tess-bench
# (OpenGL TCS/TES on Mesa's llvmpipe) at levels 16, 32 and 64, then `tessera bench` on the sphere
# (Table 7.1, with the raw flat-shaded draw of each case's triangles, displacement shaded as
# the viewer shades it), and prints both tables.
#
#   scripts/displacement-vs-gl.sh [OUT_DIR]     (default: a new temporary folder)
#
# Needs libegl-dev libgl-dev libstb-dev (to build gltess) and a release build of tessera.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-$(mktemp -d)}
mkdir -p "$out"
tool=../shared/tools/gl-tess-bench
[[ -d $tool ]] || { echo "error: $tool not found (it sits beside the checkout)" >&2; exit 2; }
cp -r "$tool" "$out/gl-tess-bench"
chmod -R u+w "$out/gl-tess-bench"
make -s -C "$out/gl-tess-bench" >/dev/null
cargo build --release --quiet
frames=${FRAMES:-3}
echo "GL (gl-tess-bench, llvmpipe):"
"$out/gl-tess-bench/gltess" --material bricks --levels 0,16,32,64 --frames "20,10,$frames,$frames" --png-level -1 \
  --json "$out/gl.json" 2>/dev/null
echo
echo "tessera (lavapipe):"
./target/release/tessera bench --models sphere --vt off --frames "$frames" --runs 1 \
  --json "$out/tessera.json" --force 2>/dev/null
echo
echo "JSON: $out/gl.json, $out/tessera.json"
