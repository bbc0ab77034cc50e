#!/usr/bin/env bash
# Big scenes: octoray beside Embree 3 on the same generated meshes of 10^6, 10^7 and 3·10^7
# triangles (PERF.md section 5.1), in one run.
#
# usage: scripts/bench_big_scenes.sh [OUT]        (OUT defaults to ./anchors-out, which git ignores)
#
# Makes the lumpy-torus meshes with examples/make_mesh.rs into benches/big_scenes/generated/ (git
# ignored; kept for later runs), builds the Embree anchor's embree_bench as
# scripts/embree_compare.sh does (needs libembree-dev), then per size:
#   * BVH build time and memory, 1 and 2 build threads: embree_bench --build-only (MEDIUM,
#     default scene flags, and the COMPACT flag's memory) and examples/embree_anchor_rays
#     --build-only (octoray's fast and compact layouts); each process's peak RSS;
#   * Mrays/s on the anchor's ray sets for the mesh (primary, shadow, incoherent; the sphere1m
#     camera preset), 2 threads: embree_bench rtcIntersect8/rtcOccluded8 and rtcIntersect1,
#     octoray's packet engine (fast and compact) on the same rays (Embree's shadow rays);
#   * the whole renderer, both --accel layouts: octoray render benches/big_scenes/big_torus_N.toml (load, build, render,
#     Mrays/s, bytes of the structure, peak RSS from /usr/bin/time -v);
# and prints a markdown table (OUT/big/table.md; the raw logs are beside it).
#
# Env knobs: SIZES="1m 10m 30m"  MIN_TIME=0.5  REPS=3  BUILD_REPS=3  FORMAT=ply (the rendered
#            scenes' mesh format: ply or obj; Embree and the anchor harness read the OBJ)
#            TRACE=1 (0: builds and renders only)
set -euo pipefail

ROOT=$(git rev-parse --show-toplevel)
ANCHOR="$ROOT/../shared/anchors/embree"
[ -d "$ANCHOR" ] || ANCHOR=/work/shared/anchors/embree
OUT_ROOT=${1:-./anchors-out}
mkdir -p "$OUT_ROOT/embree" "$OUT_ROOT/big"
OUT_ROOT=$(cd "$OUT_ROOT" && pwd)
E="$OUT_ROOT/embree"
B="$OUT_ROOT/big"
GEN="$ROOT/benches/big_scenes/generated"
mkdir -p "$GEN"

SIZES=${SIZES:-"1m 10m 30m"}
MIN_TIME=${MIN_TIME:-0.5}
REPS=${REPS:-3}
BUILD_REPS=${BUILD_REPS:-3}
FORMAT=${FORMAT:-ply}
TRACE=${TRACE:-1}

triangles_of() {
  case "$1" in 1m) echo 1000000 ;; 10m) echo 10000000 ;; 30m) echo 30000000 ;; *) echo "unknown size $1" >&2; exit 1 ;; esac
}

# ------------------------------------------------------------------ programs
if [ ! -f /usr/include/embree3/rtcore.h ]; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libembree-dev >&2
  else
    echo "missing Embree 3 headers: run  sudo apt-get install -y libembree-dev" >&2
    exit 1
  fi
fi
if [ ! -x "$E/embree_bench" ] || [ "$ANCHOR/embree_bench.c" -nt "$E/embree_bench" ]; then
  gcc -O3 -march=native -ffp-contract=off -std=gnu11 -Wall -Wextra "$ANCHOR/embree_bench.c" \
    -o "$E/embree_bench" -lembree3 -lpthread -lm
fi
(cd "$ROOT" && cargo build --release --example make_mesh --example embree_anchor_rays --bin octoray >&2)
TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}
MAKE_MESH="$TARGET_DIR/release/examples/make_mesh"
OCTO="$TARGET_DIR/release/examples/embree_anchor_rays"
OCTORAY="$TARGET_DIR/release/octoray"

{
  echo "# date: $(date -u)"
  echo "# host: $(uname -srm); $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); $(nproc) cpus"
  echo "# octoray: $(cd "$ROOT" && git rev-parse --short HEAD)$(cd "$ROOT" && git diff --quiet HEAD || echo '+dirty')"
  echo "# MIN_TIME=$MIN_TIME REPS=$REPS BUILD_REPS=$BUILD_REPS FORMAT=$FORMAT"
} > "$B/header.txt"

for s in $SIZES; do
  n=$(triangles_of "$s")
  mesh="$GEN/torus_$s.$FORMAT"
  obj="$GEN/torus_$s.obj"
  for f in "$obj" "$mesh"; do
    [ -f "$f" ] || { echo "== make_mesh $n -> $f" >&2; "$MAKE_MESH" --triangles "$n" --format "${f##*.}" -o "$f" >&2; }
  done
  log="$B/$s.log"
  : > "$log"
  echo "== builds, $s" >&2
  for bt in 1 2; do
    cfg=(); [ "$bt" = 1 ] && cfg=(--config threads=1)
    "$E/embree_bench" sphere1m "$obj" --build-only --threads "$bt" --quality medium --build-reps "$BUILD_REPS" \
      "${cfg[@]}" | grep -E '^(BUILD|MEMORY|RSS)' | sed "s/^/EMBREE build_threads=$bt /" >> "$log"
    for eng in packet packet+compact; do
      "$OCTO" sphere1m "$obj" --engine "$eng" --build-only --build-reps "$BUILD_REPS" --build-threads "$bt" \
        | grep -E '^(BUILD|MEMORY|RSS)' | sed "s/^/OCTORAY /" >> "$log"
    done
  done
  "$E/embree_bench" sphere1m "$obj" --build-only --threads 2 --quality medium --build-reps 1 --scene-flags compact \
    | grep -E '^(MEMORY|RSS)' | sed "s/^/EMBREE build_threads=2 /" >> "$log"
  if [ "$TRACE" = 1 ]; then
    echo "== tracing, $s" >&2
    mkdir -p "$B/dumps_$s"
    "$E/embree_bench" sphere1m "$obj" --quality medium --threads 2 --apis 1,8 --sets primary,shadow,incoherent \
      --min-time "$MIN_TIME" --reps "$REPS" --build-reps 1 --dump "$B/dumps_$s" | grep -E '^(RESULT|RSS)' \
      | sed "s/^/EMBREE /" >> "$log"
    for eng in packet packet+compact; do
      "$OCTO" sphere1m "$obj" --engine "$eng" --threads 2 --sets primary,shadow,incoherent --min-time "$MIN_TIME" \
        --reps "$REPS" --build-reps 1 --build-threads 2 --embree-dump "$B/dumps_$s" \
        | grep -E '^(RESULT|RSS)' | sed "s/^/OCTORAY /" >> "$log"
    done
    rm -f "$B/dumps_$s"/*_rays.bin
  fi
  echo "== octoray render, $s" >&2
  scene="$ROOT/benches/big_scenes/big_torus_$s.toml"
  if [ "$FORMAT" != ply ]; then
    sed "s#generated/torus_$s\.ply#torus_$s.$FORMAT#" "$scene" > "$GEN/big_torus_$s.toml"
    scene="$GEN/big_torus_$s.toml"
  fi
  for l in fast compact; do
    /usr/bin/time -v "$OCTORAY" render "$scene" --accel "$l" --threads 2 -o "$B/render_${s}_$l.pfm" -q \
      --stats "$B/render_${s}_$l.json" 2> "$B/render_${s}_$l.time"
    echo "RENDER layout=$l peak_rss_kb=$(grep 'Maximum resident' "$B/render_${s}_$l.time" | awk '{print $NF}')" >> "$log"
  done
  cmp -s "$B/render_${s}_fast.pfm" "$B/render_${s}_compact.pfm" || echo "WARNING: $s: the layouts' images differ" >&2
  rm -f "$B/render_${s}"_*.pfm
done

# ------------------------------------------------------------------ table
python3 - "$B" $SIZES > "$B/table.md" <<'EOF'
import json, sys
bdir, sizes = sys.argv[1], sys.argv[2:]

def records(path):
    out = []
    for line in open(path):
        p = line.split()
        kv = {}
        for tok in p:
            if '=' in tok:
                k, v = tok.split('=', 1)
                kv[k] = v.strip("'")
        out.append((p[0], p[1] if len(p) > 1 else '', kv))
    return out

def mb(b):
    return '%.0f' % (float(b) / 1e6)

print(open(bdir + '/header.txt').read().strip().replace('\n', '  \n'))
print()
print('| triangles | build 1T / 2T, s: Embree MEDIUM | octoray fast | octoray compact | bytes/triangle: Embree / Embree COMPACT | octoray fast / compact | peak RSS MB, build only: Embree / octoray fast / compact | octoray render (fast): load / build / render s, Mrays/s, peak RSS MB |')
print('|---:|---|---|---|---|---|---|---|')
for s in sizes:
    recs = records('%s/%s.log' % (bdir, s))
    eb = {kv['build_threads']: kv for who, t, kv in recs if who == 'EMBREE' and t.startswith('build_threads') and 'median_ms' in kv}
    emem = {('compact' if kv.get('scene_flags') == 'compact' else 'default'): kv for who, _, kv in recs
            if who == 'EMBREE' and 'embree_bytes' in kv and kv.get('build_threads') in ('2', None)}
    ob = {(kv['engine'], kv['build_threads']): kv for who, t, kv in recs if who == 'OCTORAY' and t == 'BUILD'}
    om = {kv['engine']: kv for who, t, kv in recs if who == 'OCTORAY' and t == 'MEMORY'}
    ers = [kv for who, t, kv in recs if who == 'EMBREE' and 'peak_rss_kb' in kv and kv.get('mode') == 'build-only' and kv.get('scene_flags') is None]
    ors = {kv['engine']: kv for who, t, kv in recs if who == 'OCTORAY' and t == 'RSS' and kv.get('mode') == 'build-only'}
    rj = json.load(open('%s/render_%s_fast.json' % (bdir, s)))
    rss = [kv for who, t, kv in recs if who == 'RENDER' and kv.get('layout') == 'fast'][0]
    sec = lambda kv: '%.2f' % (float(kv['median_ms']) / 1e3)
    n = int(emem['default']['prims'])
    print('| %s | %s / %s | %s / %s | %s / %s | %s / %s | %.1f / %.1f | %s / %s / %s | %.2f / %.2f / %.2f, %.2f, %s |' % (
        '{:,}'.format(n), sec(eb['1']), sec(eb['2']),
        sec(ob[('packet', '1')]), sec(ob[('packet', '2')]), sec(ob[('packet+compact', '1')]), sec(ob[('packet+compact', '2')]),
        emem['default']['bytes_per_prim'], emem.get('compact', {}).get('bytes_per_prim', '–'),
        int(om['packet']['accel_bytes']) / n, int(om['packet+compact']['accel_bytes']) / n,
        '%.0f' % (max(int(k['peak_rss_kb']) for k in ers) / 1e3), '%.0f' % (int(ors['packet']['peak_rss_kb']) / 1e3),
        '%.0f' % (int(ors['packet+compact']['peak_rss_kb']) / 1e3),
        rj['seconds']['load'], rj['seconds']['build'], rj['seconds']['render'], rj['mrays_per_second'],
        '%.0f' % (int(rss['peak_rss_kb']) / 1e3)))
print()
print('Mrays/s, 2 threads, the anchor\'s ray sets for each mesh (sphere1m camera preset); octoray traces Embree\'s shadow rays:')
print()
print('| triangles | set | Embree rtcIntersect1 / 8 | octoray fast | octoray compact | fast / Embree 8 | compact / fast |')
print('|---:|---|---:|---:|---:|---:|---:|')
for s in sizes:
    recs = records('%s/%s.log' % (bdir, s))
    er = {(kv['set'], kv['api']): float(kv['mrays_median']) for who, t, kv in recs if who == 'EMBREE' and t == 'RESULT' and kv.get('threads') == '2'}
    orr = {(kv['engine'], kv['set']): float(kv['mrays_median']) for who, t, kv in recs if who == 'OCTORAY' and t == 'RESULT'}
    if not er:
        continue
    n = [kv for who, t, kv in recs if who == 'EMBREE' and 'prims' in kv][0]['prims']
    for st, oset in [('primary', 'primary'), ('shadow', 'shadow_embree'), ('incoherent', 'incoherent')]:
        e1, e8 = er.get((st, 'rtcIntersect1' if st != 'shadow' else 'rtcOccluded1')), er.get((st, 'rtcIntersect8' if st != 'shadow' else 'rtcOccluded8'))
        f, c = orr.get(('packet', oset)), orr.get(('packet+compact', oset))
        print('| %s | %s | %.2f / %.2f | %.2f | %.2f | %.2f | %.2f |' % ('{:,}'.format(int(n)), st, e1, e8, f, c, f / e8, c / f))
EOF
cat "$B/table.md"
echo "logs and table: $B" >&2
