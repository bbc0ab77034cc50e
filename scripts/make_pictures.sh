#!/usr/bin/env bash
# Regenerates the pictures in docs/images: the renders listed in docs/images/pictures.txt
# (deterministic: tests/cli/pictures.rs checks them), and with --sweeps also the sweep plots in
# docs/images/sweep (PNG and SVG, drawn with plotters) and their tables in docs/sweeps
# (measurements: their time axes differ from run to run; the commands are PERF.md section 8's).
#   scripts/make_pictures.sh [--sweeps] [OCTORAY]   (default: a release build of this tree)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -n "${2:-}" ]; then
    bin=$2
else
    cargo build --release --quiet
    bin=target/release/octoray
fi
grep -v '^#' docs/images/pictures.txt | while read -r picture args; do
    [ -n "$picture" ] || continue
    echo "docs/images/$picture: octoray render $args" >&2
    # shellcheck disable=SC2086 # the arguments are words
    "$bin" render $args -o "docs/images/$picture" --quiet
done
if [ "${1:-}" = "--sweeps" ]; then
    out=$(mktemp -d)
    trap 'rm -rf "$out"' EXIT
    S=(--width 200 --height 150 --reference 16 --values 1,2,3,4,6,8 --repeat 3 -o "$out")
    "$bin" sweep scenes/soft_shadow.toml --vary light --pattern all "${S[@]}"
    "$bin" sweep scenes/glossy_balls.toml --vary gloss --pattern all --aa 1 --max-depth 2 --cutoff 0 "${S[@]}"
    for s in soft_shadow.toml glossy_balls.toml cols238.toml sphereflake.nff; do
        "$bin" sweep "scenes/$s" --vary aa "${S[@]}"
    done
    T=(--width 200 --height 150 --repeat 1 -o "$out")
    "$bin" sweep scenes/depth_of_field.toml --vary lens --reference 12 --values 1,2,3,4,6,8 "${T[@]}"
    "$bin" sweep scenes/translucency.toml --vary transmission --reference 8 --values 1,2,3,4,6 \
        --gloss-budget 4096 "${T[@]}"
    "$bin" sweep scenes/motion_blur.toml --vary time --reference 12 --values 1,2,3,4,6,8 "${T[@]}"
    cp "$out"/*.csv docs/sweeps/
    for f in "$out"/*.png "$out"/*.svg; do
        case "$f" in *_light_samples.* | *_gloss_samples.* | *_lens_samples.* | *_transmission_samples.* | *_time_samples.* | *_time.*) cp "$f" docs/images/sweep/ ;; esac
    done
fi
