#!/usr/bin/env python3
"""Rays per second and build time from Python, side by side in one run: octoray's package
(octoray.Scene.cast_rays), embreex (Embree 4's Python bindings, EmbreeScene.run, one thread),
Open3D's RaycastingScene.cast_rays (Embree 4, its own threads) and trimesh's numpy backend
(trimesh.ray.ray_triangle), on the Stanford bunny and a 10^6-triangle torus, with 10^6 primary
and 10^6 incoherent rays, on 1 and 2 threads; then every hit along each ray: octoray's
list_intersections, and trimesh's multi-hit loop over embreex (its embree backend's
intersects_id(multiple_hits=True)) beside octoray's trimesh backend doing the same.

Each figure is the median of --repeat runs, the engines timed in turn round by round, from numpy
arrays in to numpy arrays out (the crossing from Python included); the spread is the lowest and
highest run. Builds are timed to the first
answer (adding the mesh and casting one ray: each engine builds its tree on the first query).
The numpy backend traces a random --numpy-rays subset, --numpy-chunk rays a call (it is
slower by orders of magnitude, and its memory grows with the rays a call), scaled to rays per
second. Prints the tables of PERF.md section 10 as markdown.

Needs: pip install ./python embreex open3d trimesh rtree scipy (open3d needs Debian's
libusb-1.0-0). Engines that do not import are left out of the tables.

Usage: python3 scripts/bench_python.py [--repeat 5] [--rays 1000000] [--numpy-rays 500]
       [--numpy-chunk 10] [--multi-rays 100000] [--bunny PATH]
"""

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import octoray

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def optional(name):
    try:
        return __import__(name)
    except Exception as e:  # noqa: BLE001 - any failure to import leaves the engine out
        print(f"# {name}: not available ({type(e).__name__}: {e})", file=sys.stderr)
        return None


def read_obj(path):
    vertices, faces = [], []
    with open(path) as f:
        for line in f:
            p = line.split()
            if p and p[0] == "v":
                vertices.append([float(x) for x in p[1:4]])
            elif p and p[0] == "f":
                faces.append([int(x.split("/")[0]) - 1 for x in p[1:4]])
    return np.array(vertices, dtype=np.float32), np.array(faces, dtype=np.int32)


def torus(n_major=1000, n_minor=500, big=1.0, small=0.35):
    """A closed torus of 2 * n_major * n_minor triangles (10^6 by default)."""
    a = np.linspace(0, 2 * np.pi, n_major, endpoint=False)
    b = np.linspace(0, 2 * np.pi, n_minor, endpoint=False)
    A, B = np.meshgrid(a, b, indexing="ij")
    r = big + small * np.cos(B)
    v = np.stack([r * np.cos(A), r * np.sin(A), small * np.sin(B)], axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    p00 = i * n_minor + j
    p10 = ((i + 1) % n_major) * n_minor + j
    p01 = i * n_minor + (j + 1) % n_minor
    p11 = ((i + 1) % n_major) * n_minor + (j + 1) % n_minor
    f = np.concatenate([np.stack([p00, p10, p11], -1).reshape(-1, 3), np.stack([p00, p11, p01], -1).reshape(-1, 3)])
    return v.astype(np.float32), f.astype(np.int32)


def primary_rays(vertices, n):
    """A pinhole camera's rays: a square grid of about n pixels framing the bounding sphere."""
    lo, hi = vertices.min(0), vertices.max(0)
    centre, radius = (lo + hi) / 2, np.linalg.norm(hi - lo) / 2
    eye = centre + np.array([0.4, 0.3, 1.0]) / np.linalg.norm([0.4, 0.3, 1.0]) * radius * 2.5
    forward = (centre - eye) / np.linalg.norm(centre - eye)
    right = np.cross(forward, [0, 1, 0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    side = int(round(np.sqrt(n)))
    s = (np.arange(side) + 0.5) / side * 2 - 1
    x, y = np.meshgrid(s, s)
    half = np.tan(np.radians(25))
    d = forward + (x.reshape(-1, 1) * right + y.reshape(-1, 1) * up) * half
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.hstack([np.tile(eye, (len(d), 1)), d]).astype(np.float32)


def incoherent_rays(vertices, n, rng):
    """Origins uniform in the bounding box, directions uniform on the sphere."""
    lo, hi = vertices.min(0), vertices.max(0)
    o = lo + rng.random((n, 3)) * (hi - lo)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.hstack([o, d]).astype(np.float32)


def timed(f, repeat):
    """(median, lowest, highest) seconds of `repeat` calls of f, and f's last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return (statistics.median(times), min(times), max(times)), out


def alternating(runs, repeat):
    """[(name, (median, lowest, highest), last result)] of each (name, f, argument) of `runs`,
    timed in turn, `repeat` rounds (trimesh's numpy backend once: it is slow), so that the
    machine's drift falls on all alike."""
    times = {name: [] for name, _, _ in runs}
    out = {}
    for r in range(repeat):
        for name, f, arg in runs:
            if r > 0 and name == "trimesh (numpy)":
                continue
            t0 = time.perf_counter()
            out[name] = f(arg)
            times[name].append(time.perf_counter() - t0)
    return [(name, (statistics.median(times[name]), min(times[name]), max(times[name])), out[name]) for name, _, _ in runs]


class Engines:
    def __init__(self, args):
        self.args = args
        self.embreex = optional("embreex")
        self.o3d = optional("open3d")
        self.trimesh = optional("trimesh")

    def builders(self, v, f):
        """name -> function that builds the engine's scene and answers one ray."""
        one = np.array([[0, 0, 0, 0, 0, 1]], dtype=np.float32)
        out = {}

        def octo():
            s = octoray.Scene()
            s.add_triangles(v, f)
            s.cast_rays(one)
            return s

        out["octoray"] = octo
        if self.embreex:
            from embreex import rtcore_scene
            from embreex.mesh_construction import TriangleMesh

            def emb():
                s = rtcore_scene.EmbreeScene()
                TriangleMesh(s, v, f)
                s.run(one[:, :3].copy(), one[:, 3:].copy())
                return s

            out["embreex"] = emb
        if self.o3d:
            o3d = self.o3d

            def o3():
                s = o3d.t.geometry.RaycastingScene()
                s.add_triangles(o3d.core.Tensor(v), o3d.core.Tensor(f.astype(np.uint32)))
                s.cast_rays(o3d.core.Tensor(one))
                return s

            out["open3d"] = o3
        if self.trimesh:
            tm = self.trimesh

            def tri():
                m = tm.Trimesh(v.astype(np.float64), f, process=False)
                r = tm.ray.ray_triangle.RayMeshIntersector(m)
                r.intersects_first(one[:, :3], one[:, 3:])
                return r

            out["trimesh (numpy)"] = tri
        return out

    def tracers(self, name, scene, threads):
        """The closest-hit query of engine `name` on `threads` threads (None: no thread control;
        the function is called only for threads = 1)."""
        if name == "octoray":
            return lambda rays: scene.cast_rays(rays, nthreads=threads)["t_hit"]
        if name == "embreex":
            if threads != 1:
                return None
            return lambda rays: scene.run(rays[:, :3], rays[:, 3:], output=1)["tfar"]
        if name == "open3d":
            o3d = self.o3d
            return lambda rays: scene.cast_rays(o3d.core.Tensor(rays), nthreads=threads)["t_hit"].numpy()
        if name == "trimesh (numpy)":
            if threads != 1:
                return None
            # A few rays a call: its candidate lists (every triangle whose box a ray's box meets)
            # grow with the rays' length, to gigabytes for long incoherent rays on 10^6 triangles.
            step = self.args.numpy_chunk
            return lambda rays: np.concatenate(
                [scene.intersects_first(rays[i : i + step, :3], rays[i : i + step, 3:]) for i in range(0, len(rays), step)]
            )
        raise KeyError(name)


def fmt(spread, count=1):
    """Median (lowest–highest) of `count` / seconds, in millions."""
    m, lo, hi = spread
    return f"{count / m / 1e6:.3g} ({count / hi / 1e6:.3g}–{count / lo / 1e6:.3g})"


def fmt_time(spread):
    m, lo, hi = spread
    return f"{m * 1e3:.1f} ({lo * 1e3:.1f}–{hi * 1e3:.1f})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rays", type=int, default=1_000_000)
    ap.add_argument("--numpy-rays", type=int, default=500)
    ap.add_argument("--numpy-chunk", type=int, default=10)
    ap.add_argument("--multi-rays", type=int, default=100_000)
    ap.add_argument("--tables", default="build,rays,multi,many,crossing", help="which tables, comma-separated")
    ap.add_argument("--bunny", default=os.path.join(ROOT, "..", "shared", "anchors", "embree", "data", "bunny.obj"))
    args = ap.parse_args()
    rng = np.random.default_rng(1)
    engines = Engines(args)
    meshes = []
    if os.path.exists(args.bunny):
        meshes.append(("bunny", *read_obj(args.bunny)))
    else:
        print(f"# the bunny ({args.bunny}) is missing: left out", file=sys.stderr)
    meshes.append(("torus 10^6", *torus()))
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    print(f"# commit {commit}, {os.cpu_count()} cores, octoray {octoray.__version__}, numpy {np.__version__}, "
          f"embreex {getattr(engines.embreex, '__version__', '-')}, open3d {getattr(engines.o3d, '__version__', '-')}, "
          f"trimesh {getattr(engines.trimesh, '__version__', '-')}; median (lowest–highest) of {args.repeat}")

    tables = set(args.tables.split(","))
    if "build" not in tables and "rays" not in tables:
        return after(engines, meshes, args, rng, tables)
    print("\n| mesh | triangles | engine | build ms |")
    print("| --- | --- | --- | --- |")
    built = {}
    for mname, v, f in meshes:
        for ename, build in engines.builders(v, f).items():
            spread, scene = timed(build, args.repeat if len(f) < 10**5 or ename != "trimesh (numpy)" else 1)
            built[(mname, ename)] = scene
            print(f"| {mname} | {len(f)} | {ename} | {fmt_time(spread)} |", flush=True)

    if "rays" not in tables:
        return after(engines, meshes, args, rng, tables)
    print("\n| mesh | rays | engine | threads | Mrays/s | hits |")
    print("| --- | --- | --- | --- | --- | --- |")
    for mname, v, f in meshes:
        for rname, rays in (("primary", primary_rays(v, args.rays)), ("incoherent", incoherent_rays(v, args.rays, rng))):
            numpy_subset = np.sort(rng.choice(len(rays), size=min(args.numpy_rays, len(rays)), replace=False))
            for threads in (1, 2):
                runs = []
                for ename in engines.builders(v, f):
                    trace = engines.tracers(ename, built[(mname, ename)], threads)
                    if trace is not None:
                        sub = rays[numpy_subset] if ename == "trimesh (numpy)" else rays
                        runs.append((ename, trace, sub))
                for (ename, spread, out), (_, _, sub) in zip(alternating(runs, args.repeat), runs):
                    valid = np.asarray(out) >= 0 if ename == "trimesh (numpy)" else np.asarray(out) < 1e30
                    hits = np.count_nonzero(valid) / len(sub)
                    print(f"| {mname} | {len(sub)} {rname} | {ename} | {threads} | {fmt(spread, len(sub))} | {hits:.3f} |", flush=True)
    after(engines, meshes, args, rng, tables)


def after(engines, meshes, args, rng, tables):
    if "multi" in tables or "many" in tables:
        print("\n| mesh | rays | query | threads | Mrays/s | hits a ray |")
        print("| --- | --- | --- | --- | --- | --- |")
    if "multi" in tables:
        multi_hits(engines, meshes, args, rng)
    if "many" in tables:
        many_hits(engines, args, rng)
    if "crossing" in tables:
        crossing(meshes, args, rng)


def multi_hits(engines, meshes, args, rng):
    """Every hit along each ray, one thread: octoray's list_intersections and its trimesh
    backend against trimesh's multi-hit loop over embreex."""
    tm = engines.trimesh
    for mname, v, f in meshes:
        rays = incoherent_rays(v, args.multi_rays, rng)
        scene = octoray.Scene()
        scene.add_triangles(v, f)
        scene.commit()
        for threads in (1, 2):
            spread, out = timed(lambda: scene.list_intersections(rays, nthreads=threads), args.repeat)
            print(f"| {mname} | {len(rays)} incoherent | octoray list_intersections | {threads} | {fmt(spread, len(rays))} | {len(out['t_hit']) / len(rays):.3f} |", flush=True)
        if tm is None:
            continue
        mesh = tm.Trimesh(v.astype(np.float64), f, process=False)
        import octoray.trimesh as otm

        backends = [("octoray.trimesh intersects_id(multiple_hits=True)", otm.RayMeshIntersector(mesh, nthreads=1))]
        if engines.embreex:
            from trimesh.ray import ray_pyembree

            backends.append(("trimesh embree backend intersects_id(multiple_hits=True)", ray_pyembree.RayMeshIntersector(mesh)))
        for _, backend in backends:
            # Builds the structure and computes the mesh's cached triangles and face normals.
            backend.intersects_id(rays[:100, :3], rays[:100, 3:], multiple_hits=True)
        runs = [(q, lambda r, b=b: b.intersects_id(r[:, :3], r[:, 3:], multiple_hits=True), rays) for q, b in backends]
        for qname, spread, (tri, _) in alternating(runs, args.repeat):
            print(f"| {mname} | {len(rays)} incoherent | {qname} | 1 | {fmt(spread, len(rays))} | {len(tri) / len(rays):.3f} |", flush=True)


def layers(n_layers=32, side=64):
    """`n_layers` parallel square sheets of side x side cells (2 triangles each), 1 apart in z: a
    ray along z crosses every one (the many-hits case)."""
    x, y = np.meshgrid(np.arange(side + 1, dtype=np.float32), np.arange(side + 1, dtype=np.float32))
    grid = np.column_stack([x.ravel(), y.ravel()])
    i, j = np.meshgrid(np.arange(side), np.arange(side), indexing="ij")
    a = (i * (side + 1) + j).ravel()
    quad = np.stack([a, a + 1, a + side + 2, a + side + 1], -1)
    faces = np.concatenate([quad[:, [0, 1, 2]], quad[:, [0, 2, 3]]])
    v = np.concatenate([np.column_stack([grid, np.full(len(grid), k, np.float32)]) for k in range(n_layers)])
    f = np.concatenate([faces + k * len(grid) for k in range(n_layers)])
    return v, f.astype(np.int32)


def many_hits(engines, args, rng):
    """The many-hits case: rays through a stack of sheets, every hit listed, one thread."""
    tm = engines.trimesh
    v, f = layers()
    n = args.multi_rays // 10
    origins = np.column_stack([rng.uniform(0.5, 63.5, size=(n, 2)), np.full(n, -1.0)])
    dirs = np.column_stack([rng.uniform(-0.2, 0.2, size=(n, 2)), np.ones(n)])
    rays = np.hstack([origins, dirs]).astype(np.float32)
    scene = octoray.Scene()
    scene.add_triangles(v, f)
    scene.commit()
    runs = [("octoray list_intersections", lambda r: scene.list_intersections(r, nthreads=1)["ray_ids"], rays)]
    if tm is not None:
        import octoray.trimesh as otm

        mesh = tm.Trimesh(v.astype(np.float64), f, process=False)
        backends = [("octoray.trimesh intersects_id(multiple_hits=True)", otm.RayMeshIntersector(mesh, nthreads=1))]
        if engines.embreex:
            from trimesh.ray import ray_pyembree

            backends.append(("trimesh embree backend intersects_id(multiple_hits=True)", ray_pyembree.RayMeshIntersector(mesh)))
        for qname, b in backends:
            b.intersects_id(rays[:100, :3], rays[:100, 3:], multiple_hits=True)
            runs.append((qname, lambda r, b=b: b.intersects_id(r[:, :3], r[:, 3:], multiple_hits=True)[1], rays))
    for qname, spread, ray_ids in alternating(runs, args.repeat):
        print(f"| {len(f)}-triangle stack of {32} sheets | {len(rays)} through it | {qname} | 1 | {fmt(spread, len(rays))} | {len(ray_ids) / len(rays):.3f} |", flush=True)


def crossing(meshes, args, rng):
    """Where octoray's time goes from Python: the whole call against the extension's call alone
    (no conversion, no reshaping, no dict)."""
    print("\n| mesh | rays | part | threads | ms |")
    print("| --- | --- | --- | --- | --- |")
    mname, v, f = meshes[-1]
    rays = incoherent_rays(v, args.rays, rng)
    scene = octoray.Scene()
    scene.add_triangles(v, f)
    scene.commit()
    for threads in (1, 2):
        for part, call in (
            ("Scene.cast_rays (all of it)", lambda: scene.cast_rays(rays, nthreads=threads)),
            ("the extension's cast_rays alone", lambda: scene._scene.cast_rays(rays, threads)),
        ):
            spread, _ = timed(call, args.repeat)
            print(f"| {mname} | {len(rays)} incoherent | {part} | {threads} | {fmt_time(spread)} |", flush=True)


if __name__ == "__main__":
    main()
