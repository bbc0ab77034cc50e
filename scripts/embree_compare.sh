#!/usr/bin/env bash
# Embree 3 anchor vs octoray on the same scenes and the same, exactly specified rays, in one run.
#
# usage: scripts/embree_compare.sh [OUT]        (OUT defaults to ./anchors-out, which git ignores)
#
# Builds the anchor's embree_bench once (gcc, the anchor README's flags; needs libembree-dev:
# installed here with apt-get when running as root, as the anchor's run.sh does), prepares the
# scene files in OUT/embree/data (copies of the shipped ones plus sphere_1m.obj from the anchor's
# tools/gen_scenes.py, MD5-checked), builds examples/embree_anchor_rays, then for each scene runs
# embree_bench (MEDIUM BVH, `--apis 1,8`, with `--dump`) and right after it octoray's example, and
# prints a markdown table (also written to OUT/compare/table.md; the raw logs are beside it).
#
# Env knobs: SCENES="bunny sphereflake sphere1m"  THREADS=1,2  SETS=primary,shadow,incoherent
#            MIN_TIME=0.5  REPS=5 (anchor defaults)  ENGINE=packet  APIS=1,8
#            BUILD_REPS=5 (octoray builds per scene after a warm-up build)
#            KEEP_DUMPS=0 (1: keep Embree's primary/incoherent ray dumps, 32 MB each)
#            ROUNDS=1 (>1: Embree and octoray run in turn that many times per scene, and each
#            ratio is the median of the rounds' ratios, so slow drift of the machine cancels)
#            TRIANGLE_TEST=moeller (Embree's default test, so t and the shadow rays match it
#            bit for bit; watertight: octoray's renderer default)
set -euo pipefail

ROOT=$(git rev-parse --show-toplevel)
ANCHOR="$ROOT/../shared/anchors/embree"
[ -d "$ANCHOR" ] || ANCHOR=/work/shared/anchors/embree
[ -f "$ANCHOR/embree_bench.c" ] || { echo "anchor not found: $ANCHOR" >&2; exit 1; }
ANCHOR=$(cd "$ANCHOR" && pwd)

OUT_ROOT=${1:-./anchors-out}
mkdir -p "$OUT_ROOT/embree/data" "$OUT_ROOT/compare"
OUT_ROOT=$(cd "$OUT_ROOT" && pwd)
E="$OUT_ROOT/embree"
C="$OUT_ROOT/compare"

SCENES=${SCENES:-"bunny sphereflake sphere1m"}
THREADS=${THREADS:-1,2}
SETS=${SETS:-primary,shadow,incoherent}
MIN_TIME=${MIN_TIME:-0.5}
REPS=${REPS:-5}
ENGINE=${ENGINE:-packet}
APIS=${APIS:-1,8}
BUILD_REPS=${BUILD_REPS:-5}
KEEP_DUMPS=${KEEP_DUMPS:-0}
TRIANGLE_TEST=${TRIANGLE_TEST:-moeller}
ROUNDS=${ROUNDS:-1}

# ------------------------------------------------------------------ embree_bench
if [ ! -f /usr/include/embree3/rtcore.h ]; then
  if [ "$(id -u)" = 0 ]; then
    echo "== installing libembree-dev" >&2
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libembree-dev >&2
  else
    echo "missing Embree 3 headers: run  sudo apt-get install -y libembree-dev" >&2
    exit 1
  fi
fi
if [ ! -x "$E/embree_bench" ] || [ "$ANCHOR/embree_bench.c" -nt "$E/embree_bench" ]; then
  echo "== gcc embree_bench.c -> $E/embree_bench" >&2
  gcc -O3 -march=native -ffp-contract=off -std=gnu11 -Wall -Wextra "$ANCHOR/embree_bench.c" \
    -o "$E/embree_bench" -lembree3 -lpthread -lm
fi

# ------------------------------------------------------------------ data (as the anchor's run.sh)
cp -f "$ANCHOR/data/bunny.obj" "$ANCHOR/data/sphereflake4.txt" "$E/data/"
if [[ " $SCENES " == *" sphere1m "* ]] && [ ! -f "$E/data/sphere_1m.obj" ]; then
  echo "== generating sphere_1m.obj (tools/gen_scenes.py)" >&2
  rm -rf "$E/data/gen"
  python3 "$ANCHOR/tools/gen_scenes.py" "$E/data/gen" >&2
  mv "$E/data/gen/sphere_1m.obj" "$E/data/sphere_1m.obj"
  rm -rf "$E/data/gen"
fi
while read -r sum name; do
  [ -n "$name" ] && [ -f "$E/data/$name" ] || continue
  got=$(md5sum < "$E/data/$name" | cut -d' ' -f1)
  [ "$got" = "$sum" ] || echo "WARNING: $name differs from the anchor's data/MD5SUMS: its published hashes do not apply" >&2
done < "$ANCHOR/data/MD5SUMS"

# ------------------------------------------------------------------ octoray
echo "== cargo build --release --example embree_anchor_rays" >&2
(cd "$ROOT" && cargo build --release --example embree_anchor_rays >&2)
TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}
OCTO="$TARGET_DIR/release/examples/embree_anchor_rays"

# ------------------------------------------------------------------ runs, side by side per scene
# shellcheck source=scripts/anchor_files.sh
source "$ROOT/scripts/anchor_files.sh"
{
  echo "# date: $(date -u)"
  echo "# host: $(uname -srm); $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); $(nproc) cpus"
  echo "# octoray: $(cd "$ROOT" && git rev-parse --short HEAD)$(cd "$ROOT" && git diff --quiet HEAD || echo '+dirty') engine=$ENGINE"
  echo "# MIN_TIME=$MIN_TIME REPS=$REPS THREADS=$THREADS"
} > "$C/header.txt"
for s in $SCENES; do
  f=$(file_of "$s")
  mkdir -p "$C/dumps_$s"
  rm -f "$C/embree_${s}"_r*.log "$C/octoray_${s}"_r*.log
  for r in $(seq 1 "$ROUNDS"); do
    # Round 1 writes the logs the table reads hits from (and Embree's dumps); later rounds
    # only add timings.
    sfx=""; dump=(--dump "$C/dumps_$s"); obuild="$BUILD_REPS"
    [ "$r" = 1 ] || { sfx="_r$r"; dump=(); obuild=1; }
    echo "== embree_bench $s (round $r of $ROUNDS)" >&2
    "$E/embree_bench" "$s" "$f" --quality medium --threads "$THREADS" --apis "$APIS" --sets "$SETS" \
      --min-time "$MIN_TIME" --reps "$REPS" "${dump[@]}" > "$C/embree_$s$sfx.log"
    grep '^RESULT' "$C/embree_$s$sfx.log" | cut -c1-160 >&2 || true
    echo "== octoray embree_anchor_rays $s (engine $ENGINE, round $r of $ROUNDS)" >&2
    "$OCTO" "$s" "$f" --engine "$ENGINE" --triangle-test "$TRIANGLE_TEST" --threads "$THREADS" --sets "$SETS" --min-time "$MIN_TIME" \
      --reps "$REPS" --build-reps "$obuild" --embree-dump "$C/dumps_$s" > "$C/octoray_$s$sfx.log"
    grep -E '^(RAYS|RESULT|BUILD)' "$C/octoray_$s$sfx.log" | cut -c1-160 >&2 || true
  done
  [ "$KEEP_DUMPS" = 1 ] || rm -f "$C/dumps_$s/${s}_primary_rays.bin" "$C/dumps_$s/${s}_incoherent_rays.bin"
done

# ------------------------------------------------------------------ table
python3 - "$C" "$ROUNDS" $SCENES > "$C/table.md" <<'EOF'
import sys, statistics
cdir, rounds, scenes = sys.argv[1], int(sys.argv[2]), sys.argv[3:]

def records(path):
    out = []
    for line in open(path):
        p = line.split()
        if not p or p[0].startswith('#'):
            continue
        kv = {}
        for tok in p[1:]:
            if '=' in tok:
                k, v = tok.split('=', 1)
                kv[k] = v.strip("'")
        out.append((p[0], kv))
    return out

print(open(cdir + '/header.txt').read().strip().replace('\n', '  \n'))
print()
print('| scene | set | Embree API | threads | Embree Mrays/s | octoray Mrays/s | ratio | hits Embree | hits octoray '
      '| sum_t rel. diff | ray_hash check | octoray vs Embree ray-for-ray |')
print('|---|---|---|---:|---:|---:|---:|---:|---:|---:|---|---:|')
builds = []
for s in scenes:
    emb = records('%s/embree_%s.log' % (cdir, s))
    octo = records('%s/octoray_%s.log' % (cdir, s))
    erays = {kv['set']: kv for t, kv in emb if t == 'RAYS'}
    ores = {(kv['set'], kv['threads']): kv for t, kv in octo if t == 'RESULT'}
    orays = {kv['set']: kv for t, kv in octo if t == 'RAYS'}
    # Timings of the later rounds, by (set, api, threads) and (set, threads).
    emb_r = [{(kv['set'], kv['api'], kv['threads']): float(kv['mrays_median']) for t, kv in emb if t == 'RESULT'}]
    octo_r = [{(kv['set'], kv['threads']): float(kv['mrays_median']) for t, kv in octo if t == 'RESULT'}]
    for r in range(2, rounds + 1):
        e2 = records('%s/embree_%s_r%d.log' % (cdir, s, r))
        o2 = records('%s/octoray_%s_r%d.log' % (cdir, s, r))
        emb_r.append({(kv['set'], kv['api'], kv['threads']): float(kv['mrays_median']) for t, kv in e2 if t == 'RESULT'})
        octo_r.append({(kv['set'], kv['threads']): float(kv['mrays_median']) for t, kv in o2 if t == 'RESULT'})
    eb = [kv for t, kv in emb if t == 'BUILD']
    ob = [kv for t, kv in octo if t == 'BUILD']
    if eb and ob:
        builds.append('%s: Embree %s ms (2 TBB build threads), octoray %s ms (1 thread)'
                      % (s, eb[0]['median_ms'], ob[0]['median_ms']))
    for t, e in emb:
        if t != 'RESULT':
            continue
        oset_list = [e['set']] + (['shadow_embree'] if e['set'] == 'shadow' else [])
        for oset in oset_list:
            o = ores.get((oset, e['threads']))
            if not o:
                continue
            ek, ok = (e['set'], e['api'], e['threads']), (oset, e['threads'])
            pairs = [(er[ek], orr[ok]) for er, orr in zip(emb_r, octo_r) if ek in er and ok in orr]
            em = statistics.median(p[0] for p in pairs)
            om = statistics.median(p[1] for p in pairs)
            ratio = statistics.median(p[1] / p[0] for p in pairs if p[0])
            if e['set'] == 'shadow':
                rel = '–'
            else:
                st_e, st_o = float(e['sum_t']), float(o['sum_t'])
                rel = '%.2e' % ((st_o - st_e) / st_e) if st_e else '–'
            # ray hashes: octoray's set against Embree's own set of this run
            oh = orays.get(oset, {}).get('ray_hash')
            eh = erays.get(e['set'], {}).get('ray_hash')
            hc = 'match' if oh == eh else ('differs' if oh and eh else '?')
            if oset == 'shadow':
                hc += ' (from octoray hits)'
            mm = o.get('mismatch_vs_embree')
            mm = '%s rays, max Δt %s' % (mm, o.get('max_dt_vs_embree')) if mm is not None else '–'
            if oset == 'shadow':
                mm = '– (other rays)'
            label = 'shadow (Embree rays)' if oset == 'shadow_embree' else oset
            print('| %s | %s | %s | %s | %.1f | %.1f | %.2f | %s | %s | %s | %s | %s |'
                  % (s, label, e['api'], e['threads'], em, om, ratio,
                     e['hits'], o['hits'], rel, hc, mm))
print()
print('ratio = octoray / Embree, each the median Mrays/s of its timings (same run; per scene Embree, then octoray)'
      + ('; %d rounds in turn: Mrays/s are medians over the rounds, ratio the median of the rounds\' ratios.' % rounds
         if rounds > 1 else '.'))
print('hits: rays with a hit (shadow: occluded); Embree\'s from that API\'s own results.'
      ' sum_t rel. diff = (octoray − Embree) / Embree.')
print('"shadow" rows trace each tracer\'s own shadow set (built from its own primary hits, spec (ii)),'
      ' "shadow (Embree rays)" rows trace Embree\'s dumped shadow rays with octoray.')
print('Ray-for-ray: rays whose primID / occlusion differs from Embree\'s rtcIntersect1/rtcOccluded1 reference dump,'
      ' and the largest |t − t_Embree| among the others.')
print()
print('BVH build (median): ' + '; '.join(builds))
EOF
cat "$C/table.md"
echo
echo "logs and table: $C" >&2
