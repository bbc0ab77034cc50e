#!/usr/bin/env bash
# Per incoherent ray, one ray at a time: instructions, data references, simulated D1 and LL
# misses, branches and simulated mispredictions, for octoray's one-ray path and Embree's
# `rtcIntersect1`, from cachegrind (its cache and branch simulators; exact and independent of
# the machine's load, the caches' sizes those this machine reports). Each is the difference of a
# run with `--reps 3` and one with `--reps 1` (two passes over the anchor's 2^20 rays), so the
# build, the ray generation and the set-up cancel.
#
# usage: scripts/per_ray_cachegrind.sh [OUT]   (OUT as scripts/embree_compare.sh's, which must
#        have run once; SCENES="bunny sphereflake sphere1m"; two runs at a time)
set -euo pipefail
ROOT=$(git rev-parse --show-toplevel)
OUT=$(cd "${1:-./anchors-out}" && pwd)
E=$OUT/embree
SCENES=${SCENES:-"bunny sphereflake sphere1m"}
command -v valgrind >/dev/null || apt-get install -y -qq valgrind >/dev/null
(cd "$ROOT" && cargo build --release --quiet --example embree_anchor_rays)
OCT=$ROOT/target/release/examples/embree_anchor_rays
W=$OUT/compare/cachegrind
mkdir -p "$W"

# shellcheck source=scripts/anchor_files.sh
source "$ROOT/scripts/anchor_files.sh"
run() { # lib scene reps
  local f; f=$(file_of "$2")
  local cmd=("$OCT" "$2" "$f" --engine single --triangle-test moeller --build-reps 1)
  [ "$1" = embree ] && cmd=("$E/embree_bench" "$2" "$f" --quality medium --apis 1)
  valgrind --tool=cachegrind --cache-sim=yes --branch-sim=yes --cachegrind-out-file="$W/$1.$2.$3.out" \
    "${cmd[@]}" --threads 1 --sets incoherent --min-time 0 --reps "$3" > "$W/$1.$2.$3.log" 2>&1
}
for s in $SCENES; do
  for lib in octoray embree; do
    run "$lib" "$s" 1 &
    run "$lib" "$s" 3 &
    wait
  done
done

python3 - "$W" $SCENES <<'PY'
import re, sys
w, scenes = sys.argv[1], sys.argv[2:]
def summary(path):
    ev = su = None
    for line in open(path):
        if line.startswith("events:"): ev = line.split()[1:]
        if line.startswith("summary:"): su = [int(x) for x in line.split()[1:]]
    return dict(zip(ev, su))
def rays(path):
    for line in open(path):
        m = re.search(r"^RESULT .*?rays=(\d+) passes=(\d+)", line)
        if m: return int(m.group(1)), int(m.group(2))
print("| per ray | instructions | data refs | D1 misses | LL misses | branches | mispredicted |")
print("|---|---:|---:|---:|---:|---:|---:|")
for s in scenes:
    for lib in ("octoray", "embree"):
        a, b = summary(f"{w}/{lib}.{s}.3.out"), summary(f"{w}/{lib}.{s}.1.out")
        (n, p3), (_, p1) = rays(f"{w}/{lib}.{s}.3.log"), rays(f"{w}/{lib}.{s}.1.log")
        assert p3 == p1, "passes per timing differ"
        k = n * p1 * (3 - 1)
        d = {e: (a[e] - b[e]) / k for e in a}
        refs = d["Dr"] + d["Dw"]
        d1 = d["D1mr"] + d["D1mw"]
        ll = d["DLmr"] + d["DLmw"]
        br = d["Bc"] + d["Bi"]
        mp = d["Bcm"] + d["Bim"]
        print(f"| {lib}, {s} | {d['Ir']:.0f} | {refs:.0f} | {d1:.1f} | {ll:.2f} | {br:.1f} | {mp:.2f} |")
PY
