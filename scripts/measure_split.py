#!/usr/bin/env python3
"""How evenly `octoray render --job K/N` shares a frame: for each scene and N, renders every
job (one thread each, one after another) and reports max/mean of the jobs' render seconds
(wall), whole-process CPU seconds and rays, for the bands balanced by the preview's ray counts (the default) and
for equal bands (OCTORAY_EQUAL_BANDS=1), and for --split samples.

    python3 scripts/measure_split.py [--octoray target/release/octoray] [--n 4,16] [SCENES...]

Prints one Markdown table row per scene, split and N."""
import argparse, json, os, subprocess, sys, tempfile

ap = argparse.ArgumentParser()
ap.add_argument("--octoray", default="target/release/octoray")
ap.add_argument("--n", default="4,16")
ap.add_argument("--splits", default="equal,preview,samples")
ap.add_argument("--flags", default="", help="extra render flags, split on blanks")
ap.add_argument("scenes", nargs="*")
a = ap.parse_args()
scenes = a.scenes or ["scenes/cols238.toml", "scenes/glossy_balls.toml", "scenes/soft_shadow.toml",
                      "scenes/sphereflake.nff"] + sorted(
    "scenes/bench/" + f for f in os.listdir("scenes/bench") if f.endswith((".toml", ".nff")))

def job(scene, k, n, split, out):
    env = dict(os.environ)
    cmd = [a.octoray, "render", scene, "--job", f"{k}/{n}", "--threads", "1", "-q", "-o", out + ".partial",
           "--stats", out + ".json"] + a.flags.split()
    if split == "equal":
        env["OCTORAY_EQUAL_BANDS"] = "1"
    if split == "samples":
        cmd += ["--split", "samples"]
    # CPU seconds of the whole process (user + system, one thread): on a shared machine they
    # move less with the load than wall seconds do.
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, status, ru = os.wait4(p.pid, 0)
    err = p.stderr.read()
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        return None, err.strip()
    cpu = ru.ru_utime + ru.ru_stime
    s = json.load(open(out + ".json"))
    return (s["seconds"]["render"], cpu, s["rays"]["total"], s["seconds"]["load"], s["seconds"]["build"]), None

print("| scene | split | N | render s max/mean | process CPU s max/mean | rays max/mean | mean job CPU s | load + build s |")
print("|---|---|---:|---:|---:|---:|---:|---:|")
with tempfile.TemporaryDirectory() as d:
    for scene in scenes:
        for n in [int(x) for x in a.n.split(",")]:
            for split in a.splits.split(","):
                res = []
                for k in range(n):
                    r, err = job(scene, k, n, split, os.path.join(d, f"p{k}"))
                    if r is None:
                        res = err
                        break
                    res.append(r)
                if isinstance(res, str):
                    print(f"| `{scene}` | {split} | {n} | – | – | – | – | {res[:60]} |")
                    continue
                ratio = lambda i: max(x[i] for x in res) / max(1e-12, sum(x[i] for x in res) / n)
                mean = sum(x[1] for x in res) / n
                lb = sum(x[3] + x[4] for x in res) / n
                print(f"| `{scene}` | {split} | {n} | {ratio(0):.2f} | {ratio(1):.2f} | {ratio(2):.2f} | {mean:.3f} | {lb:.3f} |")
                sys.stdout.flush()
