#!/usr/bin/env python3
"""A displaced, non-uniform sphere for the build-speed measurements (PERF.md section 5.1): not
the anchor's even UV sphere but one whose triangles vary in size and shape.

    python3 scripts/gen_displaced_sphere.py OUT.obj [--rings R] [--segs S] [--seed N]

A UV sphere of 2·S·(R − 1) triangles (default R = S = 1024: 2,095,104 triangles) whose rings
crowd towards one pole (the polar angle is u^1.6 of an even u, so triangles near the north
pole are up to 10x smaller than near the south), displaced along the radius by a sum of
sines of several frequencies and 40 sharp bumps of random size at random places (a fixed-seed
generator), so its boxes overlap unevenly and its centroids are far from a grid. Written as
Wavefront OBJ (v and f lines only), which Embree's harness and octoray both read. A pure
function of the arguments."""
import argparse, math, random


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--rings", type=int, default=1024)
    ap.add_argument("--segs", type=int, default=1024)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    bumps = []
    for _ in range(40):
        z = rng.uniform(-1, 1)
        p = rng.uniform(0, 2 * math.pi)
        s = math.sqrt(1 - z * z)
        bumps.append((s * math.cos(p), z, s * math.sin(p), rng.uniform(0.03, 0.3), rng.uniform(-0.2, 0.6)))
    rings, segs = a.rings, a.segs
    with open(a.out, "w") as f:
        w = f.write
        for i in range(rings + 1):
            th = math.pi * (i / rings) ** 1.6
            st, ct = math.sin(th), math.cos(th)
            line = []
            for j in range(segs):
                ph = 2 * math.pi * j / segs
                x, y, z = st * math.cos(ph), ct, st * math.sin(ph)
                r = 1 + 0.05 * math.sin(9 * th) * math.cos(13 * ph) + 0.02 * math.sin(41 * th + 5 * ph)
                r += 0.008 * math.sin(173 * th) * math.sin(211 * ph)
                for bx, by, bz, width, height in bumps:
                    d2 = (x - bx) ** 2 + (y - by) ** 2 + (z - bz) ** 2
                    if d2 < 9 * width * width:
                        r += height * math.exp(-d2 / (width * width))
                line.append(f"v {r * x:.6f} {r * y:.6f} {r * z:.6f}\n")
            w("".join(line))
        for i in range(rings):
            line = []
            for j in range(segs):
                a_, b_ = i * segs + j + 1, i * segs + (j + 1) % segs + 1
                c_, d_ = a_ + segs, b_ + segs
                if i > 0:
                    line.append(f"f {a_} {c_} {b_}\n")
                if i < rings - 1:
                    line.append(f"f {b_} {c_} {d_}\n")
            w("".join(line))
    print(f"wrote {a.out}: {2 * segs * (rings - 1)} triangles, {(rings + 1) * segs} vertices")


if __name__ == "__main__":
    main()
