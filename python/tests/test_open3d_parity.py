"""octoray.Scene.cast_rays against Open3D's RaycastingScene (Embree 4) on the same meshes and
rays: the same misses, t within 1e-5 relative (of the mesh's size for hits closer than that), the same primitive except where two primitives
are hit at the same distance (a tie: a shared edge or vertex, which either engine may report),
the same normals and hit points (from the uvs) where the primitive is the same. Skipped where open3d does not install
(it needs Debian's libusb-1.0-0)."""

import os

import numpy as np
import pytest

import octoray

o3d = pytest.importorskip("open3d", reason="open3d is not installed here")

BUNNY = os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "anchors", "embree", "data", "bunny.obj")


def read_obj(path):
    vertices, faces = [], []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if parts and parts[0] == "v":
                vertices.append([float(x) for x in parts[1:4]])
            elif parts and parts[0] == "f":
                faces.append([int(p.split("/")[0]) - 1 for p in parts[1:4]])
    return np.array(vertices, dtype=np.float32), np.array(faces, dtype=np.int64)


def sphere_mesh():
    m = o3d.geometry.TriangleMesh.create_sphere(radius=1.0, resolution=40)
    return np.asarray(m.vertices, dtype=np.float32), np.asarray(m.triangles, dtype=np.int64)


def soup(rng):
    """200 random triangles in a unit box, sharing no vertex."""
    return rng.uniform(-1, 1, size=(600, 3)).astype(np.float32), np.arange(600).reshape(200, 3)


def meshes():
    rng = np.random.default_rng(7)
    out = [("sphere", *sphere_mesh()), ("soup", *soup(rng))]
    if os.path.exists(BUNNY):
        out.append(("bunny", *read_obj(BUNNY)))
    return out


def rays_for(vertices, rng, n=20000):
    """Primary rays from a camera outside the bounding box, and incoherent rays from points in
    and around it."""
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    centre, size = (lo + hi) / 2, float(np.linalg.norm(hi - lo))
    eye = centre + np.array([0.3, 0.4, 1.0]) * size
    target = centre + rng.uniform(-0.6, 0.6, size=(n, 3)) * (hi - lo)
    primary = np.hstack([np.tile(eye, (n, 1)), target - eye])
    origins = centre + rng.uniform(-0.75, 0.75, size=(n, 3)) * (hi - lo)
    incoherent = np.hstack([origins, rng.normal(size=(n, 3))])
    return np.vstack([primary, incoherent]).astype(np.float32)


@pytest.mark.parametrize("name,vertices,faces", meshes(), ids=lambda x: x if isinstance(x, str) else "")
def test_cast_rays_matches_open3d(name, vertices, faces):
    rng = np.random.default_rng(len(faces))
    rays = rays_for(vertices, rng)
    ref_scene = o3d.t.geometry.RaycastingScene()
    ref_scene.add_triangles(o3d.core.Tensor(vertices), o3d.core.Tensor(faces.astype(np.uint32)))
    ref = {k: v.numpy() for k, v in ref_scene.cast_rays(o3d.core.Tensor(rays)).items()}
    scene = octoray.Scene()
    scene.add_triangles(vertices, faces)
    got = scene.cast_rays(rays)
    assert set(got) == set(ref)
    for k in ref:
        assert got[k].dtype == ref[k].dtype, k
        assert got[k].shape == ref[k].shape, k

    miss = np.isinf(ref["t_hit"])
    assert miss.sum() > 0 and (~miss).sum() > 0, "the rays both hit and miss"
    np.testing.assert_array_equal(np.isinf(got["t_hit"]), miss, err_msg=f"{name}: misses differ")
    assert (got["geometry_ids"][miss] == octoray.INVALID_ID).all()
    assert (got["primitive_ids"][miss] == octoray.INVALID_ID).all()
    hit = ~miss
    # t within 1e-5 relative; for hits near the origin (t small against the mesh's size over the
    # direction's length), within 1e-5 of that: float32 coordinates carry an absolute error of
    # that size, whatever t is.
    scale = float(np.abs(vertices).max()) / np.linalg.norm(rays[:, 3:], axis=1)
    t_ref, t_got = ref["t_hit"][hit], got["t_hit"][hit]
    near = t_ref < scale[hit]
    assert (np.abs(t_got - t_ref) <= 1e-5 * np.maximum(t_ref, scale[hit])).all(), f"{name}: t differs"
    assert (np.abs(t_got - t_ref)[~near] <= 1e-5 * t_ref[~near]).all()
    assert (got["geometry_ids"][hit] == ref["geometry_ids"][hit]).all()

    same = hit & (got["primitive_ids"] == ref["primitive_ids"])
    other = hit & ~same
    # A different primitive only at a tie: octoray's primitive is hit by the ray at Open3D's t.
    if other.any():
        mine = scene.list_intersections(rays[other])
        splits = mine["ray_splits"]
        for k, i in enumerate(np.flatnonzero(other)):
            a, b = splits[k], splits[k + 1]
            assert b > a
            assert abs(mine["t_hit"][a] - ref["t_hit"][i]) <= 1e-5 * max(ref["t_hit"][i], scale[i])
    assert other.sum() <= max(3, hit.sum() // 1000), f"{name}: {other.sum()} rays hit another primitive"
    np.testing.assert_allclose(got["primitive_normals"][same], ref["primitive_normals"][same], atol=1e-5)
    # The uvs name the same point of the triangle, within 1e-4 of the mesh's size: compared as
    # points (a sliver's barycentrics are ill-conditioned, its points are not), with the float32
    # error of a ray that grazes a small triangle.
    corners = vertices.astype(np.float64)[faces[got["primitive_ids"][same]]]

    def point(uv):
        u, v = uv[:, :1].astype(np.float64), uv[:, 1:].astype(np.float64)
        return corners[:, 0] * (1 - u - v) + corners[:, 1] * u + corners[:, 2] * v

    size = float(np.abs(vertices).max())
    np.testing.assert_allclose(point(got["primitive_uvs"][same]), point(ref["primitive_uvs"][same]), rtol=0, atol=1e-4 * size)

    occluded = scene.test_occlusions(rays)
    ref_occluded = ref_scene.test_occlusions(o3d.core.Tensor(rays)).numpy()
    np.testing.assert_array_equal(occluded, ref_occluded)
