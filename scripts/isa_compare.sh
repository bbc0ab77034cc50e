#!/usr/bin/env bash
# The AVX-512 kernels (`simd::isa`: the one-ray traversal's AVX-512 copy) against the AVX2 ones,
# in one binary: the Embree anchor's rays (the incoherent set unless SETS says more) through
# `embree_anchor_rays --engine single` and `--engine packet`, once as the CPU chooses and once
# with `OCTORAY_ISA=avx2`, in turn per scene and round, the order swapped every round (whichever
# runs first in a round tends to read faster or slower). Prints the table of PERF.md section 2's
# AVX-512 rows: AVX-512 Mrays/s ÷ AVX2's, the median of the rounds, each round's in brackets; the
# hits of the two must be the same.
#
# usage: scripts/isa_compare.sh [OUT]   (OUT as scripts/embree_compare.sh's, which must have run
#        once: its OUT/embree/data). Env: SCENES="bunny sphereflake sphere1m"  THREADS=1,2
#        ENGINES="single packet"  SETS=incoherent (or e.g. primary,shadow,incoherent)  ROUNDS=6
#        MIN_TIME=0.3  REPS=3
set -euo pipefail
ROOT=$(git rev-parse --show-toplevel)
OUT=$(cd "${1:-./anchors-out}" && pwd)
E=$OUT/embree
SCENES=${SCENES:-"bunny sphereflake sphere1m"}
THREADS=${THREADS:-1,2}
ENGINES=${ENGINES:-"single packet"}
SETS=${SETS:-incoherent}
ROUNDS=${ROUNDS:-6}
MIN_TIME=${MIN_TIME:-0.3}
REPS=${REPS:-3}
[ -d "$E/data" ] || { echo "no $E/data: run scripts/embree_compare.sh $OUT first" >&2; exit 1; }
grep -qw avx512f /proc/cpuinfo || { echo "this CPU has no AVX-512: nothing to compare" >&2; exit 1; }
(cd "$ROOT" && cargo build --release --quiet --example embree_anchor_rays)
OCT=$ROOT/target/release/examples/embree_anchor_rays

# shellcheck source=scripts/anchor_files.sh
source "$ROOT/scripts/anchor_files.sh"
mkdir -p "$OUT/compare"
LOG=$OUT/compare/isa.log
: > "$LOG"
for r in $(seq 1 "$ROUNDS"); do
  order="avx512 avx2"
  [ $((r % 2)) = 0 ] && order="avx2 avx512"
  for s in $SCENES; do
    f=$(file_of "$s")
    echo "== round $r: $s" >&2
    for e in $ENGINES; do
      for isa in $order; do
        OCTORAY_ISA=$isa "$OCT" "$s" "$f" --engine "$e" --triangle-test moeller --build-reps 1 --threads "$THREADS" \
          --sets "$SETS" --min-time "$MIN_TIME" --reps "$REPS" | grep '^RESULT' | sed "s/^/round=$r isa=$isa /" >> "$LOG"
      done
    done
  done
done

python3 - "$LOG" <<'PY' | tee "$OUT/compare/isa.md"
import re, statistics, sys
rows, hits = {}, {}
for line in open(sys.argv[1]):
    kv = dict(re.findall(r'(\w+)=(\S+)', line))
    key = (kv['engine'], kv['set'], int(kv['threads']), kv['scene'])
    rows.setdefault(key, {}).setdefault(int(kv['round']), {})[kv['isa']] = float(kv['mrays_median'])
    hits.setdefault(key, set()).add((kv['hits'], kv['sum_t'], kv['sum_prim']))
scenes = ["bunny", "sphereflake", "sphere1m"]
bad = [k for k, v in hits.items() if len(v) != 1]
print("| engine | rays | threads | " + " | ".join(s for s in scenes if any(k[3] == s for k in rows)) + " |")
print("|---|---|---:|" + "---:|" * len({k[3] for k in rows}))
for e, st, t in sorted({k[:3] for k in rows}):
    cells = []
    for s in scenes:
        if (e, st, t, s) not in rows:
            continue
        rs = [d['avx512'] / d['avx2'] for _, d in sorted(rows[(e, st, t, s)].items()) if len(d) == 2]
        cells.append(f"{statistics.median(rs):.3f} ({' / '.join(f'{x:.2f}' for x in rs)})")
    print(f"| {e} | {st} | {t} | " + " | ".join(cells) + " |")
if bad:
    sys.exit(f"hits differ between the two copies: {bad}")
PY
