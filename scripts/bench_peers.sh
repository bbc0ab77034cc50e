#!/usr/bin/env bash
# Peer comparison: octoray vs POV-Ray 3.7 and Tachyon 0.99b6 on the anchor scenes.
#
#   bash scripts/bench_peers.sh [OUT_DIR]        (OUT_DIR default: ./anchors-out, git-ignored)
#
# 1. builds octoray in release (cargo's usual target dir: $CARGO_TARGET_DIR or ./target);
# 2. renders every scene of scenes/bench/ with octoray, REPS clean runs each (2 threads,
#    and 1 thread for sphereflake), timing the whole process with /usr/bin/time, and keeps
#    the image and --stats JSON of every run;
# 3. runs the anchor set's own run.sh (shared/anchors/full/run.sh), which renders the same
#    scenes with POV-Ray and Tachyon and writes OUT_DIR/full/results.tsv;
# 4. prints (and writes to OUT_DIR/peers.md, OUT_DIR/peers.tsv) the table of medians,
#    speed ratios and ray counts, and the image differences octoray vs POV-Ray / Tachyon.
#
# Everything is written under OUT_DIR (octoray's files under OUT_DIR/octoray/, the anchor's
# under OUT_DIR/full/); the only other writes are cargo's build outputs.
#
# Environment: REPS (clean runs per row, default 3), MAX_TRIES (6), NOISE_LIMIT (0.10
# cores), QUIET_WAIT (240 s) as in the anchor's run.sh, which receives them too;
# ONLY=STRING keeps only rows whose id contains STRING (the anchor then writes
# OUT_DIR/full/partial/); SKIP_ANCHOR=1 reuses an existing OUT_DIR/full/results.tsv
# instead of running run.sh again (the octoray side is always rerun).
#
# A run is "clean" when other processes used < NOISE_LIMIT cores on average during it
# (busy jiffies of /proc/stat minus octoray's own user+sys), the same rule as run.sh;
# medians are over clean runs, rows with fewer than REPS clean runs are flagged "(!)".
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(git -C "$HERE" rev-parse --show-toplevel 2>/dev/null || (cd "$HERE/.." && pwd))"
OUT_ARG="${1:-./anchors-out}"
if [[ $# -gt 1 || "$OUT_ARG" == -* ]]; then
  echo "usage: bash scripts/bench_peers.sh [OUT_DIR]" >&2
  exit 2
fi

if [[ -d "$REPO/../shared/anchors/full" ]]; then
  SHARED="$(cd "$REPO/../shared" && pwd)"
elif [[ -d /work/shared/anchors/full ]]; then
  SHARED=/work/shared
else
  echo "error: anchor set not found: neither $REPO/../shared/anchors/full nor /work/shared/anchors/full" >&2
  exit 1
fi
ANCHOR="$SHARED/anchors/full"
[[ -f "$ANCHOR/run.sh" ]] || { echo "error: $ANCHOR/run.sh missing" >&2; exit 1; }

missing=()
for t in povray tachyon /usr/bin/time python3 cargo; do
  command -v "$t" >/dev/null 2>&1 || missing+=("$t")
done
if (( ${#missing[@]} )); then
  echo "error: missing: ${missing[*]}" >&2
  echo "install the peers with:  sudo apt-get install -y povray tachyon-bin-nox time python3" >&2
  echo "(cargo: https://rustup.rs)" >&2
  exit 1
fi

REPS="${REPS:-3}"
MAX_TRIES="${MAX_TRIES:-6}"
NOISE_LIMIT="${NOISE_LIMIT:-0.10}"
QUIET_WAIT="${QUIET_WAIT:-240}"
ONLY="${ONLY:-}"
SKIP_ANCHOR="${SKIP_ANCHOR:-0}"
export REPS MAX_TRIES NOISE_LIMIT QUIET_WAIT ONLY

mkdir -p "$OUT_ARG"
OUT="$(cd "$OUT_ARG" && pwd)"
OCT="$OUT/octoray"
if [[ -n "$ONLY" ]]; then
  OCT="$OUT/octoray/partial"
  ANCHOR_OUT="$OUT/full/partial"
  REPORT="$OUT/partial"
else
  ANCHOR_OUT="$OUT/full"
  REPORT="$OUT"
fi
mkdir -p "$OCT/logs" "$REPORT"
echo "== output folder: $OUT" >&2
echo "== anchor set:    $ANCHOR" >&2

# ------------------------------------------------------------------ build
echo "== building octoray (release)" >&2
(cd "$REPO" && cargo build --release --quiet)
TARGET_DIR="$(cd "$REPO" && cargo metadata --format-version 1 --no-deps |
  python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')"
BIN="$TARGET_DIR/release/octoray"
[[ -x "$BIN" ]] || { echo "error: $BIN not built" >&2; exit 1; }
SC="$REPO/scenes/bench"

# ------------------------------------------------------------------ octoray runs
HZ="$(getconf CLK_TCK)"
busy_jiffies() { awk '/^cpu /{print $2+$3+$4+$7+$8+$9}' /proc/stat; }
wait_quiet() {
  local start=$SECONDS a b
  while :; do
    a="$(busy_jiffies)"; sleep 1; b="$(busy_jiffies)"
    if awk -v d=$((b - a)) -v hz="$HZ" -v lim="$NOISE_LIMIT" 'BEGIN{exit !(d/hz < lim)}'; then return 0; fi
    if (( SECONDS - start > QUIET_WAIT )); then
      echo "  (machine still busy after ${QUIET_WAIT}s; running anyway)" >&2
      return 0
    fi
    sleep 2
  done
}

RUNS="$OCT/runs.tsv"
printf 'id\ttry\trc\twall_s\tuser_s\tsys_s\tother_cores\tstatus\n' >"$RUNS"

# oct_row ID SCENE_FILE THREADS: REPS clean runs of one octoray configuration.
oct_row() {
  local id="$1" scene="$2" threads="$3"
  if [[ -n "$ONLY" && "$id" != *"$ONLY"* ]]; then return 0; fi
  local clean=0 try=0 rc b0 b1 line st
  while (( clean < REPS && try < MAX_TRIES )); do
    try=$((try + 1))
    local tf="$OCT/logs/$id.try$try.time" log="$OCT/logs/$id.try$try.log"
    wait_quiet
    b0="$(busy_jiffies)"
    rc=0
    /usr/bin/time -f '%e %U %S' -o "$tf" \
      "$BIN" render "$scene" -o "$OCT/$id.png" --threads "$threads" \
      --stats "$OCT/logs/$id.try$try.json" -q >"$log" 2>&1 || rc=$?
    b1="$(busy_jiffies)"
    line="$(awk -v id="$id" -v try="$try" -v rc="$rc" -v b0="$b0" -v b1="$b1" -v hz="$HZ" \
      -v lim="$NOISE_LIMIT" 'NF == 3 && $1 ~ /^[0-9.]+$/ {
        other_s = (b1 - b0) / hz - ($2 + $3); if (other_s < 0) other_s = 0
        w = ($1 > 0.001) ? $1 : 0.001; other = other_s / w
        st = (rc != 0) ? "fail" : ((other > lim && other_s > 0.05) ? "disturbed" : "clean")
        printf "%s\t%s\t%s\t%s\t%s\t%s\t%.3f\t%s\n", id, try, rc, $1, $2, $3, other, st }' "$tf")"
    [[ -n "$line" ]] || line="$(printf '%s\t%s\t%s\t\t\t\t\tfail' "$id" "$try" "$rc")"
    printf '%s\n' "$line" >>"$RUNS"
    st="$(cut -f8 <<<"$line")"
    printf '  octoray %-34s try %d: %s wall=%ss other=%s cores\n' "$id" "$try" "$st" \
      "$(cut -f4 <<<"$line")" "$(cut -f7 <<<"$line")" >&2
    if [[ "$st" == fail ]]; then
      echo "error: octoray failed on $scene (see $log):" >&2
      cat "$log" >&2
      exit 1
    fi
    [[ "$st" == clean ]] && clean=$((clean + 1))
    cp "$OCT/logs/$id.try$try.json" "$OCT/$id.json"
  done
}

echo "== octoray (REPS=$REPS, MAX_TRIES=$MAX_TRIES, NOISE_LIMIT=$NOISE_LIMIT cores)" >&2
oct_row spheres_soft.t2 "$SC/spheres_soft.toml" 2
oct_row spheres_soft-fixedgrid.t2 "$SC/spheres_soft_fixedgrid.toml" 2
oct_row balls_glossy.t2 "$SC/balls_glossy.toml" 2
oct_row balls_glossy-mirror.t2 "$SC/balls_mirror.toml" 2
oct_row sphereflake.t2 "$SC/sphereflake.nff" 2
oct_row sphereflake.t1 "$SC/sphereflake.nff" 1

# ------------------------------------------------------------------ POV-Ray and Tachyon
if [[ "$SKIP_ANCHOR" == 1 ]]; then
  echo "== SKIP_ANCHOR=1: reusing $ANCHOR_OUT/results.tsv" >&2
else
  echo "== anchor renders: bash $ANCHOR/run.sh $OUT" >&2
  bash "$ANCHOR/run.sh" "$OUT" >"$OCT/anchor-run.log" || {
    echo "error: $ANCHOR/run.sh failed (its output: $OCT/anchor-run.log)" >&2
    exit 1
  }
fi
[[ -f "$ANCHOR_OUT/results.tsv" ]] || { echo "error: $ANCHOR_OUT/results.tsv missing" >&2; exit 1; }

# ------------------------------------------------------------------ image differences
DIFFS="$OCT/diffs.tsv"
printf 'id\tpeer\tmean_255\tmax_255\tpsnr_db\tdiffering_pct\n' >"$DIFFS"
img_diff() {  # img_diff OCT_ID PEER PEER_ROW_ID
  local a="$OCT/$1.png" b="$ANCHOR_OUT/$3.png" out
  [[ -f "$a" && -f "$b" ]] || return 0
  out="$("$BIN" diff "$a" "$b")" || { echo "warning: octoray diff $a $b failed" >&2; return 0; }
  awk -v id="$1" -v peer="$2" '
    /^differing pixels/ { gsub(/[()%]/, "", $4); pct = $4 }
    /^mean \|difference\|/ { split($4, m, "/"); gsub(/\(/, "", m[1]); mean = m[1] }
    /^max \|difference\|/ { split($4, x, "/"); gsub(/\(/, "", x[1]); mx = x[1] }
    /^PSNR/ { psnr = $2 }
    END { printf "%s\t%s\t%s\t%s\t%s\t%s\n", id, peer, mean, mx, psnr, pct }' <<<"$out" >>"$DIFFS"
}
img_diff spheres_soft.t2 povray spheres_soft.povray.t2
img_diff spheres_soft-fixedgrid.t2 povray spheres_soft.povray-fixedgrid.t2
img_diff spheres_soft-fixedgrid.t2 tachyon spheres_soft.tachyon.t2
img_diff balls_glossy.t2 povray balls_glossy.povray.t2
img_diff balls_glossy-mirror.t2 povray balls_glossy.povray-mirror.t2
img_diff balls_glossy-mirror.t2 tachyon balls_glossy.tachyon.t2
img_diff sphereflake.t2 povray sphereflake.povray.t2
img_diff sphereflake.t2 tachyon sphereflake.tachyon.t2

# ------------------------------------------------------------------ table
python3 - "$OCT" "$ANCHOR_OUT" "$REPORT" "$REPS" <<'EOF'
import csv, json, os, re, statistics, sys
oct_dir, anchor_dir, report, reps = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])

runs = list(csv.DictReader(open(os.path.join(oct_dir, "runs.tsv")), delimiter="\t"))
peer = {r["id"]: r for r in csv.DictReader(open(os.path.join(anchor_dir, "results.tsv")), delimiter="\t")}
diffs = list(csv.DictReader(open(os.path.join(oct_dir, "diffs.tsv")), delimiter="\t"))

# (octoray id, scene, variant, threads, POV-Ray row, Tachyon row)
ROWS = [
    ("spheres_soft.t2", "spheres_soft", "3x3 jittered area light", 2, "spheres_soft.povray.t2", None),
    ("spheres_soft-fixedgrid.t2", "spheres_soft", "9 fixed point lights", 2,
     "spheres_soft.povray-fixedgrid.t2", "spheres_soft.tachyon.t2"),
    ("balls_glossy.t2", "balls_glossy", "3x3 AA, 3x3 glossy", 2, "balls_glossy.povray.t2", None),
    ("balls_glossy-mirror.t2", "balls_glossy", "3x3 AA, mirror", 2,
     "balls_glossy.povray-mirror.t2", "balls_glossy.tachyon.t2"),
    ("sphereflake.t2", "sphereflake", "1 spp", 2, "sphereflake.povray.t2", "sphereflake.tachyon.t2"),
    ("sphereflake.t1", "sphereflake", "1 spp", 1, "sphereflake.povray.t1", "sphereflake.tachyon.t1"),
]

def oct_stats(rid):
    rr = [r for r in runs if r["id"] == rid and r["status"] != "fail"]
    if not rr:
        return None
    clean = [r for r in rr if r["status"] == "clean"]
    use = clean or rr
    js = []
    for r in use:
        p = os.path.join(oct_dir, "logs", "%s.try%s.json" % (rid, r["try"]))
        if os.path.exists(p):
            js.append(json.load(open(p)))
    return dict(wall=statistics.median(float(r["wall_s"]) for r in use),
                render=statistics.median(j["seconds"]["render"] for j in js) if js else None,
                rays=js[-1]["rays"]["total"] if js else None,
                flag="" if len(clean) >= reps else " (!)")

def pov_rays(row):
    m = re.search(r"eye\+refl (\d+) \(refl \d+\), shadow (\d+)", row.get("detail", ""))
    return int(m.group(1)) + int(m.group(2)) if m else None

def num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return None

def f2(x):
    return "—" if x is None else "%.2f" % x

def ratio(a, b):
    return "—" if a is None or b is None or b == 0 else "%.2f" % (a / b)

def mrays(n):
    return "—" if n is None else "%.2fM" % (n / 1e6)

hdr = ["scene", "variant", "threads", "octoray wall s", "POV-Ray wall s", "Tachyon wall s",
       "octoray/POV-Ray", "octoray/Tachyon", "rays octoray / POV-Ray",
       "octoray render s", "POV-Ray trace s", "Tachyon trace s"]
md = ["| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
tsv = ["\t".join(["id"] + hdr)]
for oid, scene, variant, thr, prow, trow in ROWS:
    o = oct_stats(oid)
    if o is None:
        continue
    p, t = peer.get(prow), (peer.get(trow) if trow else None)
    pw = num(p["wall"]) if p else None
    tw = num(t["wall"]) if t else None
    pflag = " (!)" if p and "(!)" in p["n"] else ""
    tflag = " (!)" if t and "(!)" in t["n"] else ""
    cells = [scene, variant, str(thr), f2(o["wall"]) + o["flag"], f2(pw) + pflag,
             (f2(tw) + tflag) if trow else "— (cannot)",
             ratio(o["wall"], pw), ratio(o["wall"], tw),
             "%s / %s" % (mrays(o["rays"]), mrays(pov_rays(p) if p else None)),
             f2(o["render"]), f2(num(p["trace"]) if p else None),
             f2(num(t["trace"]) if t else None)]
    md.append("| " + " | ".join(cells) + " |")
    tsv.append("\t".join([oid] + cells))

dmd = ["| octoray image | vs | mean abs diff (/255) | max (/255) | PSNR dB | differing pixels % |",
       "|---|---|---|---|---|---|"]
for d in diffs:
    dmd.append("| %s | %s | %s | %s | %s | %s |" % (d["id"], d["peer"], d["mean_255"], d["max_255"],
                                                 d["psnr_db"], d["differing_pct"]))
text = ("Median wall seconds (whole process: start-up, parsing, rendering, PNG) over clean runs; "
        "(!) = fewer clean runs than REPS. Ratios < 1: octoray is faster. "
        "Rays: octoray's --stats total vs POV-Ray's Rays + Shadow Ray Tests (Tachyon counts none). "
        "Last three columns: the renderers' own render/trace timers.\n\n"
        + "\n".join(md) + "\n\nImage differences (octoray's last image vs the peer's, raw 8-bit linear values):\n\n"
        + "\n".join(dmd) + "\n")
open(os.path.join(report, "peers.md"), "w").write(text)
open(os.path.join(report, "peers.tsv"), "w").write("\n".join(tsv) + "\n")
print(text)
EOF
echo "== written: $REPORT/peers.md, $REPORT/peers.tsv, $OCT/, $ANCHOR_OUT/" >&2
