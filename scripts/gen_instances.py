#!/usr/bin/env python3
"""Instanced test scenes, generated (not committed): a forest of one displaced sphere.

  gen_instances.py toml OUTDIR [--placements N] [--tris T]
      OUTDIR/blob.obj (a displaced UV sphere of about T triangles, default 10^5) and
      OUTDIR/forest.toml placing it N times (default 10^4) on a jittered grid through one
      `[[meshes]]` entry with `placements` (N·T triangles once placed: 10^9 by default).
      OUTDIR/placements.txt has each placement's object-to-world matrix (12 numbers a line,
      rows of 3x4), which benches/anchors/embree_instances.c and examples/instances_rays.rs read.
      With --copies, OUTDIR/forest_copies.toml too: the same placements as N entries naming N
      links to blob.obj (different paths: each copied, the flattened scene to compare with).
  gen_instances.py glb OUTDIR [--nodes N] [--tris T]
      OUTDIR/nodes.glb: N nodes (default 3000) that all reference one mesh of about T triangles
      (default 20,000), and OUTDIR/nodes.toml including it.

Everything is a pure function of the arguments (a fixed-seed generator)."""
import argparse, json, math, os, random, struct


def blob(tris):
    """A UV sphere of radius ~1 with smooth bumps: (positions, triangles)."""
    rings = max(3, int(math.sqrt(tris / 2)) + 1)
    segs = max(3, -(-tris // (2 * (rings - 1))))
    pos = []
    for i in range(rings + 1):
        th = math.pi * i / rings
        for j in range(segs):
            ph = 2 * math.pi * j / segs
            r = 1 + 0.08 * math.sin(5 * th) * math.cos(7 * ph) + 0.03 * math.sin(17 * th + 3 * ph)
            pos.append((r * math.sin(th) * math.cos(ph), r * math.cos(th), r * math.sin(th) * math.sin(ph)))
    tri = []
    for i in range(rings):
        for j in range(segs):
            a, b = i * segs + j, i * segs + (j + 1) % segs
            c, d = a + segs, b + segs
            if i > 0:
                tri.append((a, c, b))
            if i < rings - 1:
                tri.append((b, c, d))
    return pos, tri


HEAD = """[camera]
eye = [{ex}, {ey}, {ez}]
look_at = [0, 0, 0]
fov = 50
width = 800
height = 600

[render]
aa = 1
max_depth = 3

[world]
background = [0.35, 0.45, 0.65]
ambient = 0.3

[materials.stone]
color = [0.8, 0.7, 0.6]
diffuse = 0.8
specular = 0.2
shininess = 20

[[lights]]
type = "point"
position = [0, {ly}, 0]
color = 1
"""


def toml_scene(out, n, tris, copies):
    pos, tri = blob(tris)
    with open(os.path.join(out, "blob.obj"), "w") as f:
        f.writelines(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in pos)
        f.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in tri)
    rng = random.Random(34)
    side = math.ceil(math.sqrt(n))
    half = side * 1.5
    places, rows = [], []
    with open(os.path.join(out, "forest.toml"), "w") as f:
        f.write(HEAD.format(ex=0, ey=half * 0.9, ez=half * 1.4, ly=half * 2))
        f.write('\n[[meshes]]\nfile = "blob.obj"\nmaterial = "stone"\nplacements = [\n')
        for k in range(n):
            x, z = (k % side) * 3 - half + rng.uniform(-0.5, 0.5), (k // side) * 3 - half + rng.uniform(-0.5, 0.5)
            s, r = rng.uniform(0.6, 1.3), rng.uniform(0, 360)
            f.write(f"  {{ translate = [{x:.4f}, 0, {z:.4f}], rotate = [0, {r:.2f}, 0], scale = {s:.3f} }},\n")
            places.append(f"translate = [{x:.4f}, 0, {z:.4f}]\nrotate = [0, {r:.2f}, 0]\nscale = {s:.3f}")
            rows.append(placement_rows(float(f"{x:.4f}"), float(f"{z:.4f}"), float(f"{r:.2f}"), float(f"{s:.3f}")))
        f.write("]\n")
    with open(os.path.join(out, "placements.txt"), "w") as f:
        f.writelines(" ".join(f"{v:.9g}" for v in m) + "\n" for m in rows)
    if copies:
        with open(os.path.join(out, "forest_copies.toml"), "w") as f:
            f.write(HEAD.format(ex=0, ey=half * 0.9, ez=half * 1.4, ly=half * 2))
            for k, p in enumerate(places):
                link = os.path.join(out, f"blob_{k}.obj")
                if not os.path.lexists(link):
                    os.symlink("blob.obj", link)
                f.write(f'\n[[meshes]]\nfile = "blob_{k}.obj"\nmaterial = "stone"\n{p}\n')
    print(f"{out}/forest.toml: {n} placements of {len(tri)} triangles = {n * len(tri)} placed")


def placement_rows(x, z, deg, s):
    """The object-to-world rows (3x4, row major) of a placement: T(x, 0, z)·Ry(deg)·S(s), as
    the TOML format composes it (glam's right-handed rotation about y)."""
    c, n = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return [s * c, 0.0, s * n, x, 0.0, s, 0.0, 0.0, -s * n, 0.0, s * c, z]


def glb_scene(out, n, tris):
    pos, tri = blob(tris)
    vbytes = b"".join(struct.pack("<3f", *p) for p in pos)
    ibytes = b"".join(struct.pack("<3I", *t) for t in tri)
    lo = [min(p[i] for p in pos) for i in range(3)]
    hi = [max(p[i] for p in pos) for i in range(3)]
    rng = random.Random(3000)
    side = math.ceil(math.sqrt(n))
    nodes = []
    for k in range(n):
        x, z = (k % side) * 3 - side * 1.5, (k // side) * 3 - side * 1.5
        a = rng.uniform(0, math.pi)
        nodes.append({"mesh": 0, "translation": [x, 0, z], "rotation": [0, math.sin(a), 0, math.cos(a)]})
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": list(range(n))}],
        "nodes": nodes,
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": len(vbytes) + len(ibytes)}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": len(vbytes)},
            {"buffer": 0, "byteOffset": len(vbytes), "byteLength": len(ibytes)},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5125, "count": 3 * len(tri), "type": "SCALAR"},
        ],
    }
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    binc = vbytes + ibytes
    binc += b"\0" * (-len(binc) % 4)
    total = 12 + 8 + len(js) + 8 + len(binc)
    with open(os.path.join(out, "nodes.glb"), "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, total))
        f.write(struct.pack("<II", len(js), 0x4E4F534A) + js)
        f.write(struct.pack("<II", len(binc), 0x004E4942) + binc)
    side_half = side * 1.5
    with open(os.path.join(out, "nodes.toml"), "w") as f:
        f.write(HEAD.format(ex=0, ey=side_half * 0.9, ez=side_half * 1.4, ly=side_half * 2))
        f.write('\n[[meshes]]\nfile = "nodes.glb"\nmaterial = "stone"\n')
    print(f"{out}/nodes.glb: {total} bytes, {n} nodes of {len(tri)} triangles")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("kind", choices=["toml", "glb"])
    ap.add_argument("out")
    ap.add_argument("--placements", type=int, default=10_000)
    ap.add_argument("--nodes", type=int, default=3000)
    ap.add_argument("--tris", type=int)
    ap.add_argument("--copies", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    if a.kind == "toml":
        toml_scene(a.out, a.placements, a.tris or 100_000, a.copies)
    else:
        glb_scene(a.out, a.nodes, a.tris or 20_000)


if __name__ == "__main__":
    main()
