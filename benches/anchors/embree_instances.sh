#!/usr/bin/env bash
# Embree 3 instances beside octoray's on the same instanced forest and the same rays (PERF.md
# section 5.4): compiles benches/anchors/embree_instances.c against -lembree3 (needs
# libembree-dev), makes the forest with scripts/gen_instances.py, runs Embree (which writes the
# rays and its answers), then examples/instances_rays on those rays, for each placement count.
#
# usage: benches/anchors/embree_instances.sh [OUT]     (OUT defaults to /tmp/anchors-out/instances)
# Env: PLACEMENTS="100 10000"  THREADS=2  REPS=5  BUILD_REPS=5  MIN_TIME=0.5  LAYOUT=fast|compact
set -euo pipefail
ROOT=$(git rev-parse --show-toplevel)
OUT=${1:-/tmp/anchors-out/instances}
PLACEMENTS=${PLACEMENTS:-"100 10000"}
THREADS=${THREADS:-2} REPS=${REPS:-5} BUILD_REPS=${BUILD_REPS:-5} MIN_TIME=${MIN_TIME:-0.5} LAYOUT=${LAYOUT:-fast}
mkdir -p "$OUT"
gcc -O3 -march=native -ffp-contract=off -std=gnu11 -Wall -Wextra "$ROOT/benches/anchors/embree_instances.c" \
  -o "$OUT/embree_instances" -lembree3 -lpthread -lm
(cd "$ROOT" && cargo build --release --example instances_rays >&2)
OCTO="${CARGO_TARGET_DIR:-$ROOT/target}/release/examples/instances_rays"
echo "# $(date -u) octoray $(cd "$ROOT" && git rev-parse --short HEAD); $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
for n in $PLACEMENTS; do
  d="$OUT/forest_$n"
  mkdir -p "$d/rays"
  [ -f "$d/placements.txt" ] || python3 "$ROOT/scripts/gen_instances.py" toml "$d" --placements "$n" >&2
  # The forest's camera and light, as gen_instances.py writes them into forest.toml.
  half=$(python3 -c "import math; print(math.ceil(math.sqrt($n)) * 1.5)")
  eye=$(python3 -c "print(f'0,{$half * 0.9},{$half * 1.4}')")
  light=$(python3 -c "print(f'0,{$half * 2},0')")
  echo "== $n placements: Embree 3 (instances over one MEDIUM mesh scene)"
  "$OUT/embree_instances" "$d/blob.obj" "$d/placements.txt" "$d/rays" --threads "$THREADS" --eye "$eye" \
    --look 0,0,0 --fov 50 --size 800x600 --light "$light" --reps "$REPS" --build-reps "$BUILD_REPS" --min-time "$MIN_TIME" \
    | tee "$d/embree.log"
  echo "== $n placements: octoray (AccelBuilder::instance over one $LAYOUT mesh structure)"
  "$OCTO" "$d/blob.obj" "$d/placements.txt" "$d/rays" --threads "$THREADS" --reps "$REPS" --build-reps "$BUILD_REPS" \
    --min-time "$MIN_TIME" --layout "$LAYOUT" | tee "$d/octoray.log"
done
