#!/usr/bin/env python3
"""What every job of a split frame pays besides its share (PERF.md section 8): for each scene,
job 0 of 16 (bands) with one thread and --stats: load, build, preview and write seconds, and
the whole process's wall seconds less its render; and the frame's render seconds with one
thread (a plain render). Then the model of the wall time of N one-CPU jobs with perfectly
balanced shares: wall(N) = overhead + render / N (N = 1: the plain render's own wall time).
Multiply the share by the max/mean of scripts/measure_split.py for the real split; add
Slurm's start-up and the merge.

    python3 scripts/measure_overhead.py [--octoray target/release/octoray] [SCENES...]"""
import argparse, json, os, subprocess, tempfile, time

ap = argparse.ArgumentParser()
ap.add_argument("--octoray", default="target/release/octoray")
ap.add_argument("--runs", type=int, default=3, help="runs of each command; the median is kept")
ap.add_argument("scenes", nargs="*")
a = ap.parse_args()
scenes = a.scenes or ["scenes/cols238.toml", "scenes/glossy_balls.toml", "scenes/soft_shadow.toml",
                      "scenes/sphereflake.nff"] + sorted(
    "scenes/bench/" + f for f in os.listdir("scenes/bench") if f.endswith((".toml", ".nff")))
med = lambda xs: sorted(xs)[len(xs) // 2]

def run(args, d):
    js = os.path.join(d, "s.json")
    t0 = time.perf_counter()
    subprocess.run([a.octoray, "render"] + args + ["--threads", "1", "-q", "--stats", js], check=True,
                   stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    return json.load(open(js))["seconds"], wall

print("| scene | load s | build s | preview s | write s | process − render s (job 0/16) | frame render s, 1 thread | model wall s, N=1 | N=4 | N=16 | N=64 | N=256 | N=1000 |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
with tempfile.TemporaryDirectory() as d:
    for scene in scenes:
        jobs = [run([scene, "--job", "0/16", "-o", os.path.join(d, "p.partial")], d) for _ in range(a.runs)]
        full = [run([scene, "-o", os.path.join(d, "f.png")], d) for _ in range(a.runs)]
        pick = lambda k: med([s[k] for s, _ in jobs])
        over = med([w - s["render"] for s, w in jobs])
        t = med([s["render"] for s, _ in full])
        model = [over + t / n if n > 1 else med([w for _, w in full]) for n in (1, 4, 16, 64, 256, 1000)]
        print(f"| `{scene}` | {pick('load'):.3f} | {pick('build'):.3f} | {pick('preview'):.3f} | {pick('write'):.3f} | "
              f"{over:.3f} | {t:.3f} | " + " | ".join(f"{m:.3f}" for m in model) + " |", flush=True)
