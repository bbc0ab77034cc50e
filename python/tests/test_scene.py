"""octoray.Scene against the Rust API's own answers (octoray._octoray.reference_hits: a structure
built from plain lists, each ray traced alone), for random scenes and rays, over thread counts,
batch splits, dtypes and batch shapes; and the results' keys, dtypes and miss values."""

import sys
import threading
import time

import numpy as np
import pytest

import octoray
from octoray import _octoray


def grid_mesh(rng, n):
    """A height field over an n x n grid of unit cells, heights on a half-unit grid: rays with
    half-integer origins along the axes pass exactly through its edges and vertices."""
    x, y = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="xy")
    z = rng.integers(-2, 3, size=x.shape) * 0.5
    vertices = np.column_stack([x.ravel(), y.ravel(), z.ravel()]).astype(np.float64)
    faces = []
    for j in range(n):
        for i in range(n):
            a, b, c, d = j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i
            faces += [[a, b, c], [a, c, d]] if rng.random() < 0.5 else [[a, b, d], [b, c, d]]
    return vertices, np.array(faces, dtype=np.int64)


def random_rays(rng, count, n):
    """Half of them on the half-unit grid along an axis or a diagonal, half anywhere."""
    exact = rng.integers(0, 2 * n + 1, size=(count, 3)) * 0.5
    exact[:, 2] = rng.choice([-3.0, 3.0], size=count)
    d = rng.choice([-1.0, 0.0, 1.0], size=(count, 3))
    d[:, 2] = -np.sign(exact[:, 2])
    free = np.column_stack([rng.uniform(-1, n + 1, size=(count, 2)), rng.uniform(-3, 3, size=count)])
    fd = rng.normal(size=(count, 3))
    pick = rng.random(count) < 0.5
    origins = np.where(pick[:, None], exact, free)
    dirs = np.where(pick[:, None], d, fd)
    return np.hstack([origins, dirs]).astype(np.float32)


def random_scene(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 6))
    vertices, faces = grid_mesh(rng, n)
    k = int(rng.integers(0, 4))
    centres = rng.uniform(-1, n + 1, size=(k, 3)).astype(np.float32)
    radii = rng.uniform(0.2, 1.5, size=k).astype(np.float32)
    rays = random_rays(rng, 200, n)
    return vertices, faces, centres, radii, rays


def build(vertices, faces, centres, radii, quality="medium"):
    scene = octoray.Scene(build_quality=quality)
    assert scene.add_triangles(vertices, faces) == 0
    if len(centres):
        assert scene.add_spheres(centres, radii) == 1
    return scene


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("quality", ["low", "medium", "high"])
def test_matches_rust_api(seed, quality):
    vertices, faces, centres, radii, rays = random_scene(seed)
    reference = _octoray.reference_hits(
        vertices.astype(np.float32).tolist(),
        faces.tolist(),
        centres.tolist(),
        radii.tolist(),
        rays.tolist(),
        quality,
    )
    scene = build(vertices, faces, centres, radii, quality)
    for nthreads in (1, 2, 3, 0):
        got = scene.cast_rays(rays, nthreads=nthreads)
        listed = scene.list_intersections(rays, nthreads=nthreads)
        counts = scene.count_intersections(rays, nthreads=nthreads)
        occluded = scene.test_occlusions(rays, nthreads=nthreads)
        splits = listed["ray_splits"]
        for i, (first, every) in enumerate(reference):
            if first is None:
                assert got["t_hit"][i] == np.inf
                assert got["geometry_ids"][i] == octoray.INVALID_ID
                assert got["primitive_ids"][i] == octoray.INVALID_ID
                assert not occluded[i]
            else:
                t, g, p, u, v = first
                assert (got["t_hit"][i], got["geometry_ids"][i], got["primitive_ids"][i]) == (np.float32(t), g, p)
                assert tuple(got["primitive_uvs"][i]) == (np.float32(u), np.float32(v))
                assert occluded[i]
            a, b = splits[i], splits[i + 1]
            assert counts[i] == b - a == len(every)
            mine = list(
                zip(
                    listed["t_hit"][a:b].tolist(),
                    listed["geometry_ids"][a:b].tolist(),
                    listed["primitive_ids"][a:b].tolist(),
                    listed["primitive_uvs"][a:b, 0].tolist(),
                    listed["primitive_uvs"][a:b, 1].tolist(),
                )
            )
            assert mine == [tuple(np.float32(x).item() if k in (0, 3, 4) else x for k, x in enumerate(h)) for h in every]
            assert (listed["ray_ids"][a:b] == i).all()


def test_independent_of_batch_split_dtype_and_shape():
    vertices, faces, centres, radii, rays = random_scene(99)
    scene = build(vertices, faces, centres, radii)
    whole = scene.cast_rays(rays, nthreads=2)
    pieces = [scene.cast_rays(rays[a:b], nthreads=1) for a, b in [(0, 1), (1, 17), (17, 130), (130, 200)]]
    for key in whole:
        np.testing.assert_array_equal(np.concatenate([p[key] for p in pieces]), whole[key])
    # float64 rays that are float32 values, a (10, 20, 6) batch, a non-contiguous view.
    shaped = scene.cast_rays(rays.astype(np.float64).reshape(10, 20, 6))
    assert shaped["t_hit"].shape == (10, 20)
    assert shaped["primitive_uvs"].shape == (10, 20, 2)
    assert shaped["primitive_normals"].shape == (10, 20, 3)
    np.testing.assert_array_equal(shaped["t_hit"].reshape(-1), whole["t_hit"])
    strided = np.zeros((200, 12), dtype=np.float32)
    strided[:, ::2] = rays
    np.testing.assert_array_equal(scene.cast_rays(strided[:, ::2])["t_hit"], whole["t_hit"])
    one = scene.list_intersections(rays[7:8])
    every = scene.list_intersections(rays)
    a, b = every["ray_splits"][7], every["ray_splits"][8]
    np.testing.assert_array_equal(one["t_hit"], every["t_hit"][a:b])


def test_any_vertex_and_index_dtype():
    vertices, faces, _, _, rays = random_scene(5)
    want = build(vertices.astype(np.float32), faces.astype(np.uint32), [], []).cast_rays(rays)
    for vdtype in (np.float64, np.float16, np.int32):
        if vdtype is not np.float64 and not np.array_equal(vertices.astype(vdtype), vertices):
            continue
        for idtype in (np.int8, np.uint16, np.int32, np.int64, np.uint64):
            if len(vertices) > np.iinfo(idtype).max:
                continue
            got = build(vertices.astype(vdtype), faces.astype(idtype), [], []).cast_rays(rays)
            np.testing.assert_array_equal(got["t_hit"], want["t_hit"])
            np.testing.assert_array_equal(got["primitive_ids"], want["primitive_ids"])
    # Fortran-ordered and reversed views are converted, not refused.
    fortran = np.asfortranarray(vertices)
    got = build(fortran, faces[::-1][::-1], [], []).cast_rays(rays)
    np.testing.assert_array_equal(got["t_hit"], want["t_hit"])


def test_contiguous_float32_is_not_copied():
    a = np.zeros((4, 3), dtype=np.float32)
    assert octoray._float32(a) is a
    assert octoray._points("vertices", a) is a
    rays = np.zeros((3, 6), dtype=np.float32)
    rays[:, 5] = 1
    assert np.shares_memory(octoray._rays(rays)[0], rays)


def test_results_as_open3d():
    scene = octoray.Scene()
    scene.add_triangles(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32), np.array([[0, 1, 2]]))
    scene.add_spheres(np.array([[5.0, 5.0, 0.0]]), np.array([1.0]))
    rays = np.array(
        [
            [0.25, 0.25, -1, 0, 0, 2],  # the triangle from below, at t = 0.5
            [0.25, 0.25, 1, 0, 0, -1],  # from above
            [5, 5, -3, 0, 0, 1],  # the sphere
            [9, 9, 9, 0, 0, 1],  # nothing
        ],
        dtype=np.float32,
    )
    ans = scene.cast_rays(rays)
    assert set(ans) == {"t_hit", "geometry_ids", "primitive_ids", "primitive_uvs", "primitive_normals"}
    assert [ans[k].dtype for k in ("t_hit", "geometry_ids", "primitive_ids", "primitive_uvs", "primitive_normals")] == [
        np.float32,
        np.uint32,
        np.uint32,
        np.float32,
        np.float32,
    ]
    assert ans["t_hit"].tolist() == [0.5, 1.0, 2.0, np.inf]
    assert ans["geometry_ids"].tolist() == [0, 0, 1, octoray.INVALID_ID]
    assert ans["primitive_ids"].tolist() == [0, 0, 0, 0xFFFFFFFF]
    np.testing.assert_allclose(ans["primitive_uvs"][0], [0.25, 0.25])
    assert ans["primitive_normals"].tolist() == [[0, 0, 1], [0, 0, 1], [0, 0, -1], [0, 0, 0]]
    assert ans["primitive_uvs"][3].tolist() == [0, 0]
    # Open3D's Tensor.numpy() works on every result.
    assert type(ans["t_hit"].numpy()) is np.ndarray
    occ = scene.test_occlusions(rays)
    assert occ.dtype == np.bool_ and occ.tolist() == [True, True, True, False]
    assert scene.test_occlusions(rays, tfar=0.4).tolist() == [False, False, False, False]
    assert scene.test_occlusions(rays, tnear=1.5).tolist() == [False, False, True, False]
    counts = scene.count_intersections(rays)
    assert counts.dtype == np.int32 and counts.tolist() == [1, 1, 2, 0]
    listed = scene.list_intersections(rays)
    assert set(listed) == {"ray_splits", "ray_ids", "geometry_ids", "primitive_ids", "primitive_uvs", "t_hit"}
    assert listed["ray_splits"].dtype == np.uint32 and listed["ray_splits"].tolist() == [0, 1, 2, 4, 4]
    assert listed["ray_ids"].tolist() == [0, 1, 2, 2]
    assert listed["t_hit"].tolist() == [0.5, 1.0, 2.0, 4.0]
    assert listed["primitive_uvs"].shape == (4, 2)


def test_edges_and_vertices_count_once():
    """A closed box's triangles share edges and corners: rays through them from outside cross it
    twice, from inside once."""
    v = np.array([[x, y, z] for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)], dtype=np.float32)
    quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    faces = np.array([t for a, b, c, d in quads for t in ([a, b, c], [a, c, d])])
    scene = octoray.Scene()
    scene.add_triangles(v, faces)
    targets = np.vstack([v, (v[:, None] + v[None]).reshape(-1, 3) / 2])
    targets = targets[np.linalg.norm(targets, axis=1) > 0]
    outside = np.hstack([-3 * targets, targets])
    inside = np.hstack([np.zeros_like(targets), targets])
    assert (scene.count_intersections(outside) == 2).all()
    assert (scene.count_intersections(inside) == 1).all()
    # An empty scene answers every query with misses.
    empty = octoray.Scene()
    assert empty.count_intersections(outside).tolist() == [0] * len(outside)
    assert (empty.cast_rays(outside)["t_hit"] == np.inf).all()
    assert empty.list_intersections(outside)["t_hit"].shape == (0,)


def test_geometry_added_after_a_query_is_seen():
    scene = octoray.Scene()
    scene.add_triangles(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))
    rays = np.array([[0.2, 0.2, -1, 0, 0, 1]])
    assert scene.cast_rays(rays)["t_hit"].tolist() == [1.0]
    assert scene.add_triangles(np.array([[0, 0, -0.5], [1, 0, -0.5], [0, 1, -0.5]]), np.array([[0, 1, 2]])) == 1
    assert scene.cast_rays(rays)["geometry_ids"].tolist() == [1]
    assert scene.primitive_count() == 2


def test_gil_released_while_tracing():
    """Another Python thread runs while a long query traces. With a switch interval of 100 s the
    interpreter never takes the GIL from the thread holding it, so the main thread runs while the
    worker is inside the query only if the query released it (the main thread lets it go at each
    turn of its loop)."""
    rng = np.random.default_rng(1)
    vertices, faces = grid_mesh(rng, 40)
    scene = octoray.Scene()
    scene.add_triangles(vertices, faces)
    scene.commit()
    rays = random_rays(rng, 400_000, 40)
    state = {"inside": False, "ticks_inside": 0}

    def trace():
        state["inside"] = True
        scene.list_intersections(rays, nthreads=1)
        state["inside"] = False

    interval = sys.getswitchinterval()
    sys.setswitchinterval(100.0)
    try:
        worker = threading.Thread(target=trace)
        worker.start()
        while worker.is_alive():
            if state["inside"]:
                state["ticks_inside"] += 1
            # Lets the worker take the GIL back when its query ends.
            time.sleep(0)
        worker.join()
    finally:
        sys.setswitchinterval(interval)
    assert state["ticks_inside"] > 0
