#!/usr/bin/env bash
# One ray at a time, side by side: octoray's `intersect1` path (`embree_anchor_rays --engine
# single`), Embree 3's `rtcIntersect1` (MEDIUM BVH) and tinybvh's fastest CPU layout
# (`BVH8_CPU::Intersect`, triangle scenes only) on the Embree anchor's incoherent rays, in turn
# per scene and round, and the table of their Mrays/s and ratios (PERF.md section 2's one-ray
# rows). Möller–Trumbore in octoray, as Embree's and tinybvh's tests. octoray's packet engine
# (`--engine packet`, `Coherence::Auto`: these packets go lane by lane) runs right after its
# one-ray path on the same rays, for the packet engine / one ray column.
#
# usage: scripts/one_ray_compare.sh [OUT]   (OUT as scripts/embree_compare.sh's, which must have
#        run once: its OUT/embree/embree_bench and OUT/embree/data; tinybvh_bench is built here)
# Env: SCENES="bunny sphereflake sphere1m"  THREADS=1,2  ROUNDS=2  MIN_TIME=0.3  REPS=3
set -euo pipefail
ROOT=$(git rev-parse --show-toplevel)
OUT=$(cd "${1:-./anchors-out}" && pwd)
E=$OUT/embree
TB=$ROOT/../shared/anchors/tinybvh
[ -d "$TB" ] || TB=/work/shared/anchors/tinybvh
SCENES=${SCENES:-"bunny sphereflake sphere1m"}
THREADS=${THREADS:-1,2}
ROUNDS=${ROUNDS:-2}
MIN_TIME=${MIN_TIME:-0.3}
REPS=${REPS:-3}
[ -x "$E/embree_bench" ] || { echo "no $E/embree_bench: run scripts/embree_compare.sh $OUT first" >&2; exit 1; }

mkdir -p "$OUT/tinybvh" "$OUT/compare"
if [ ! -x "$OUT/tinybvh/tinybvh_bench" ]; then
  flags="-std=c++17 -O3 -march=native -ffp-contract=off"
  g++ $flags -I"$TB/vendor" -DTINYBVH_COMMIT="\"$(cat "$TB/vendor/COMMIT")\"" -DBENCH_CXXFLAGS="\"$flags\"" \
    "$TB/tinybvh_bench.cpp" -o "$OUT/tinybvh/tinybvh_bench" -lpthread
fi
(cd "$ROOT" && cargo build --release --quiet --example embree_anchor_rays)
OCT=$ROOT/target/release/examples/embree_anchor_rays

# shellcheck source=scripts/anchor_files.sh
source "$ROOT/scripts/anchor_files.sh"
LOG=$OUT/compare/one_ray.log
: > "$LOG"
common=(--threads "$THREADS" --sets incoherent --min-time "$MIN_TIME" --reps "$REPS")
for r in $(seq 1 "$ROUNDS"); do
  for s in $SCENES; do
    f=$(file_of "$s")
    echo "== round $r: $s" >&2
    if [ "$s" != sphereflake ]; then
      "$OUT/tinybvh/tinybvh_bench" "$s" "$f" --engines bvh8 --builders bvh8 --build-threads auto --build-reps 1 \
        "${common[@]}" | grep '^RESULT' | sed "s/^/round=$r lib=tinybvh /" >> "$LOG"
    fi
    "$OCT" "$s" "$f" --engine single --triangle-test moeller --build-reps 1 "${common[@]}" |
      grep '^RESULT' | sed "s/^/round=$r lib=octoray /" >> "$LOG"
    "$OCT" "$s" "$f" --engine packet --triangle-test moeller --build-reps 1 "${common[@]}" |
      grep '^RESULT' | sed "s/^/round=$r lib=packet /" >> "$LOG"
    "$E/embree_bench" "$s" "$f" --quality medium --apis 1 "${common[@]}" |
      grep '^RESULT' | sed "s/^/round=$r lib=embree /" >> "$LOG"
  done
done

python3 - "$LOG" <<'PY' | tee "$OUT/compare/one_ray.md"
import re, statistics, sys
rows = {}
for line in open(sys.argv[1]):
    kv = dict(re.findall(r'(\w+)=(\S+)', line))
    rows.setdefault((kv['scene'], int(kv['threads']), kv['lib']), {})[int(kv['round'])] = float(kv['mrays_median'])
scenes = sorted({k[0] for k in rows}, key=["bunny", "sphereflake", "sphere1m"].index)
print("| scene | threads | octoray Mrays/s | Embree rtcIntersect1 | tinybvh BVH8_CPU | octoray / Embree | octoray / tinybvh | packet engine / one ray |")
print("|---|---:|---|---|---|---:|---:|---:|")
for s in scenes:
    for t in sorted({k[1] for k in rows if k[0] == s}):
        o, e, b, p = (rows.get((s, t, l), {}) for l in ("octoray", "embree", "tinybvh", "packet"))
        fmt = lambda d: " / ".join(f"{d[r]:.2f}" for r in sorted(d)) or "–"
        def ratio(x, y):
            rs = [x[r] / y[r] for r in sorted(x) if r in y]
            return f"**{statistics.median(rs):.2f}** ({' / '.join(f'{v:.2f}' for v in rs)})" if rs else "–"
        print(f"| {s} | {t} | {fmt(o)} | {fmt(e)} | {fmt(b)} | {ratio(o, e)} | {ratio(o, b)} | {ratio(p, o)} |")
PY
