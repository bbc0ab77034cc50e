#!/usr/bin/env python3
"""A big mesh scene for the per-job overhead measurements (PERF.md section 8): a UV sphere of
about TRIANGLES triangles (smooth normals) in OUT_DIR/big.obj, on a floor under one light, and
OUT_DIR/big.toml that places it.

    python3 scripts/make_big_mesh.py OUT_DIR [TRIANGLES (default 1000000)]"""
import math, os, sys

out = sys.argv[1]
tris = int(sys.argv[2]) if len(sys.argv) > 2 else 1_000_000
# 2·slices·(stacks − 1) triangles with slices = 2·stacks.
stacks = max(3, int(math.sqrt(tris / 4)))
slices = 2 * stacks
os.makedirs(out, exist_ok=True)
with open(os.path.join(out, "big.obj"), "w") as f:
    w = f.write
    for i in range(stacks + 1):
        t = math.pi * i / stacks
        for j in range(slices):
            p = 2 * math.pi * j / slices
            x, y, z = math.sin(t) * math.cos(p), math.cos(t), math.sin(t) * math.sin(p)
            w(f"v {x:.6f} {y:.6f} {z:.6f}\nvn {x:.6f} {y:.6f} {z:.6f}\n")
    v = lambda i, j: i * slices + (j % slices) + 1
    for i in range(stacks):
        for j in range(slices):
            a, b, c, d = v(i, j), v(i, j + 1), v(i + 1, j + 1), v(i + 1, j)
            if i > 0:
                w(f"f {a}//{a} {b}//{b} {c}//{c}\n")
            if i < stacks - 1:
                w(f"f {a}//{a} {c}//{c} {d}//{d}\n")
with open(os.path.join(out, "big.toml"), "w") as f:
    f.write("""[camera]
eye = [0, 1.5, 4]
look_at = [0, 0.2, 0]
fov = 40
width = 800
height = 600

[[lights]]
type = "point"
position = [3, 5, 4]
color = 1

[materials.ball]
color = [0.8, 0.3, 0.2]
diffuse = 0.7
specular = 0.4
shininess = 40

[materials.floor]
color = 0.7
diffuse = 0.8

[[meshes]]
file = "big.obj"
material = "ball"

[[triangles]]
vertices = [[-5, -1, -5], [-5, -1, 5], [5, -1, 5]]
material = "floor"

[[triangles]]
vertices = [[-5, -1, -5], [5, -1, 5], [5, -1, -5]]
material = "floor"
""")
print(f"{out}/big.obj: {2 * slices * (stacks - 1)} triangles; scene {out}/big.toml")
