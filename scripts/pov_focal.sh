#!/usr/bin/env bash
# The POV-Ray side of PERF.md section 3's focal-blur row: the anchor's balls_glossy.pov
# (../shared/anchors/full, MIRROR_ONLY=1: the scene of scenes/bench/balls_mirror.toml) with a
# thin lens on its camera, focused on the front middle ball, 9 lens samples a pixel and AA off:
# octoray's scenes/bench/balls_focal.toml traces the same 9 camera rays a pixel.
#   scripts/pov_focal.sh OUT_DIR [THREADS]   writes OUT_DIR/balls_focal.pov and renders OUT_DIR/pov.png
# `variance 0` keeps POV-Ray from stopping a pixel's lens samples early (all 9 are traced).
set -euo pipefail
out=${1:?usage: pov_focal.sh OUT_DIR [THREADS]}
threads=${2:-2}
here=$(cd "$(dirname "$0")/.." && pwd)
anchor=${ANCHOR:-$here/../shared/anchors/full/scenes/balls_glossy.pov}
mkdir -p "$out"
sed 's|look_at <0, 0.7, 0> }|look_at <0, 0.7, 0> aperture 1 focal_point <0, 0.7, 1> blur_samples 9 variance 0 }|' \
    "$anchor" > "$out/balls_focal.pov"
grep -q 'aperture 1 focal_point' "$out/balls_focal.pov" || { echo "camera line not found in $anchor" >&2; exit 1; }
exec povray +I"$out/balls_focal.pov" +O"$out/pov.png" +FN +W800 +H600 -D -V File_Gamma=1.0 +WT"$threads" -A \
    Declare=MIRROR_ONLY=1
