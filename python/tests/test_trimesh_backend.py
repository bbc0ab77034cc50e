"""octoray.trimesh.RayMeshIntersector as trimesh's embree backend has it: return order, dtypes,
(0, 3) when nothing is hit, pickling, attach and install; answers beside trimesh's own numpy
backend (ray_triangle) on random rays."""

import copy
import pickle

import numpy as np
import pytest

trimesh = pytest.importorskip("trimesh")
import octoray.trimesh  # noqa: E402
from octoray.trimesh import RayMeshIntersector  # noqa: E402


def rays(rng, n, scale=3.0):
    origins = rng.uniform(-scale, scale, size=(n, 3))
    return origins, trimesh.unitize(rng.normal(size=(n, 3)))


def test_dtypes_order_and_empty():
    mesh = trimesh.creation.icosphere()
    r = RayMeshIntersector(mesh)
    origins = np.array([[0.1, 0.05, -5.0], [0, 5, -5.0]])
    directions = np.array([[0, 0, 1.0], [0, 0, 1.0]])
    tri, ray, loc = r.intersects_id(origins, directions, multiple_hits=True, return_locations=True)
    assert tri.dtype == np.int64 and ray.dtype == np.int64 and loc.dtype == np.float64
    assert loc.shape == (2, 3) and ray.tolist() == [0, 0]
    np.testing.assert_allclose(loc[:, 2], [-1, 1], atol=0.01)
    loc2, ray2, tri2 = r.intersects_location(origins, directions)
    np.testing.assert_array_equal(loc2, loc)
    np.testing.assert_array_equal(ray2, ray)
    np.testing.assert_array_equal(tri2, tri)
    first = r.intersects_first(origins, directions)
    assert first.dtype == np.int64 and first[1] == -1 and first[0] == tri[0]
    assert r.intersects_any(origins, directions).tolist() == [True, False]
    # Nothing hit: empty arrays of the right shapes.
    tri, ray, loc = r.intersects_id(origins[1:], directions[1:], return_locations=True)
    assert tri.shape == (0,) and ray.shape == (0,) and loc.shape == (0, 3)
    assert tri.dtype == np.int64 and loc.dtype == np.float64
    loc, ray, tri = r.intersects_location(origins[1:], directions[1:], multiple_hits=False)
    assert loc.shape == (0, 3)
    # Rays with no direction hit nothing, as with embree.
    assert r.intersects_any([[0, 0, -5.0]], [[0, 0, 0.0]]).tolist() == [False]


def test_order_is_depth_major_and_max_hits():
    """As the embree backend: every ray's first hit, then every second hit..."""
    mesh = trimesh.creation.box(extents=[2, 2, 2])
    r = RayMeshIntersector(mesh)
    origins = np.array([[0.3, 0.2, -5.0], [0.1, -0.4, -5.0], [0.5, 0.5, 5.0]])
    directions = np.array([[0, 0, 1.0], [0, 0, 1.0], [0, 0, -1.0]])
    tri, ray, loc = r.intersects_id(origins, directions, return_locations=True)
    assert ray.tolist() == [0, 1, 2, 0, 1, 2]
    np.testing.assert_allclose(loc[:, 2], [-1, -1, 1, 1, 1, -1], atol=1e-6)
    tri, ray = r.intersects_id(origins, directions, max_hits=1)
    assert ray.tolist() == [0, 1, 2]


def test_pickle_copy_attach_install():
    mesh = trimesh.creation.icosphere()
    r = RayMeshIntersector(mesh, scale_to_box=False, nthreads=1)
    r.intersects_any([[0, 0, -5.0]], [[0, 0, 1.0]])
    for other in (pickle.loads(pickle.dumps(r)), copy.copy(r), copy.deepcopy(r)):
        assert isinstance(other, RayMeshIntersector)
        assert other.intersects_any([[0, 0, -5.0]], [[0, 0, 1.0]]).tolist() == [True]
    m = octoray.trimesh.attach(trimesh.creation.box())
    assert isinstance(m.ray, RayMeshIntersector)
    assert m.contains([[0, 0, 0], [2, 0, 0]]).tolist() == [True, False]
    # The structure follows the mesh when it changes.
    m.apply_translation([10, 0, 0])
    assert m.contains([[0, 0, 0], [10, 0, 0]]).tolist() == [False, True]
    saved = (trimesh.ray.ray_pyembree, trimesh.ray.has_embree)
    try:
        octoray.trimesh.install()
        assert isinstance(trimesh.creation.icosphere().ray, RayMeshIntersector)
    finally:
        trimesh.ray.ray_pyembree, trimesh.ray.has_embree = saved


def test_agrees_with_trimesh_numpy_backend():
    rng = np.random.default_rng(3)
    mesh = trimesh.creation.icosphere(subdivisions=2)
    ours = RayMeshIntersector(mesh)
    theirs = trimesh.ray.ray_triangle.RayMeshIntersector(mesh)
    origins, directions = rays(rng, 500)
    np.testing.assert_array_equal(ours.intersects_any(origins, directions), theirs.intersects_any(origins, directions))
    first = ours.intersects_first(origins, directions)
    np.testing.assert_array_equal(first, theirs.intersects_first(origins, directions))
    _, ray_a, _ = ours.intersects_location(origins, directions, multiple_hits=True)
    _, ray_b, _ = theirs.intersects_location(origins, directions, multiple_hits=True)
    np.testing.assert_array_equal(np.bincount(ray_a, minlength=500), np.bincount(ray_b, minlength=500))
    points = rng.uniform(-1.2, 1.2, size=(300, 3))
    radius = np.linalg.norm(points, axis=1)
    clear = (radius < 0.95) | (radius > 1.01)
    inside = ours.contains_points(points)
    np.testing.assert_array_equal(inside[clear], radius[clear] < 0.95)
