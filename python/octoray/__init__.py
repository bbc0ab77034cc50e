"""octoray for Python: rays against triangle meshes and spheres, from numpy.

octoray's intersection core (an 8-wide BVH, a watertight ray-triangle test) behind the API of
Open3D's ``RaycastingScene``::

    import numpy as np
    import octoray

    scene = octoray.Scene()
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    scene.add_triangles(vertices, np.array([[0, 1, 2]]))
    rays = np.array([[0.25, 0.25, -1, 0, 0, 1]], dtype=np.float32)
    print(scene.cast_rays(rays)["t_hit"])          # [1.]

Every query takes rays as an array of shape (..., 6), origin then direction (any length: t is
in units of it), and returns arrays of the batch shape (...). Answers do not depend on the
thread count (``nthreads``, 0 for one thread per core) nor on how rays are split among calls:
each ray is traced alone. The GIL is released while tracing.

``octoray.trimesh`` has a ray backend for trimesh (``mesh.ray``). The documentation is
docs/python.md in the repository.
"""

import numbers

import numpy as np

from . import _octoray

__version__ = _octoray.__version__
#: The instruction set the kernels run with: ``"avx512"`` or ``"avx2"`` on x86-64 (the widest
#: the CPU has, unless the environment variable ``OCTORAY_ISA`` names a lower one at import),
#: ``"portable"`` elsewhere. The hits are the same bits whichever it is.
isa = _octoray.isa
__all__ = ["Scene", "INVALID_ID", "__version__", "isa"]

#: The geometry and primitive id of a miss, as Open3D's ``RaycastingScene.INVALID_ID``.
INVALID_ID = 0xFFFFFFFF


class Array(np.ndarray):
    """A numpy array, returned by the queries, with Open3D's ``Tensor.numpy()`` (the array
    itself as a plain ndarray, no copy), so that code written for Open3D's results runs
    unchanged."""

    def numpy(self):
        return self.view(np.ndarray)


def _out(a, shape=None):
    a = a if shape is None else a.reshape(shape)
    return a.view(Array)


def _as_array(name, a):
    if hasattr(a, "numpy") and not isinstance(a, np.ndarray):
        a = a.numpy()  # an Open3D or torch tensor
    try:
        return np.asarray(a)
    except (ValueError, TypeError) as e:
        raise ValueError(f"{name}: not an array of numbers ({e})") from None


def _floats(name, a, shape_text):
    """`a` as an array of a float or integer dtype (no conversion yet)."""
    a = _as_array(name, a)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"{name}: dtype {a.dtype} cannot be converted to float32 (a float or integer array is needed)")
    if a.ndim == 0:
        raise ValueError(f"{name}: a scalar, expected shape {shape_text}")
    return a


def _float32(a):
    """`a` as C-contiguous float32: `a` itself when it already is (no copy)."""
    if a.dtype == np.float32 and a.flags.c_contiguous:
        return a
    with np.errstate(over="ignore", invalid="ignore"):
        return np.ascontiguousarray(a, dtype=np.float32)


def _points(name, a, width=3):
    a = _floats(name, a, f"(n, {width})")
    if a.ndim != 2 or a.shape[1] != width:
        raise ValueError(f"{name}: shape {a.shape}, expected (n, {width})")
    return _float32(a)


def _indices(name, a, n_vertices):
    a = _as_array(name, a)
    if a.dtype.kind not in "iu":
        raise ValueError(f"{name}: dtype {a.dtype} is not an integer type (vertex indices are needed)")
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name}: shape {a.shape}, expected (m, 3)")
    if a.size:
        bad = (a < 0) | (a >= n_vertices)
        rows = bad.any(axis=1)
        if rows.any():
            i = int(np.argmax(rows))
            k = int(a[i][bad[i]][0])
            raise ValueError(
                f"{name}[{i}] = {a[i].tolist()} names vertex {k}, but vertices has {n_vertices} rows (indices 0 to {n_vertices - 1})"
            )
    if a.dtype == np.uint32 and a.flags.c_contiguous:
        return a
    return np.ascontiguousarray(a, dtype=np.uint32)


def _threads(nthreads):
    if isinstance(nthreads, bool) or not isinstance(nthreads, numbers.Integral):
        raise ValueError(f"nthreads: {nthreads!r} is not an integer (0 for one thread per core)")
    return int(nthreads)


def _rays(rays):
    """The rays as a C-contiguous float32 (n, 6) array and their batch shape. The queries check
    the rays' values as they trace them (:func:`_traced`)."""
    a = _floats("rays", rays, "(..., 6)")
    if a.shape[-1] != 6:
        raise ValueError(f"rays: shape {a.shape}, expected (..., 6): origin and direction")
    return _float32(a).reshape(-1, 6), a.shape[:-1]


def _traced(query, flat, batch, *args):
    """`query(flat, *args)`, its BadRay (a ray with a non-finite component or a zero direction)
    raised as a ValueError naming the ray by its index in the batch and its values."""
    try:
        return query(flat, *args)
    except _octoray.BadRay as e:
        i, why = e.args
    where = ", ".join(str(int(k)) for k in np.unravel_index(i, batch)) if len(batch) > 1 else str(i)
    raise ValueError(f"rays[{where}] = {flat[i].tolist()} {why}")


class Scene:
    """Triangle meshes and spheres to cast rays against, as Open3D's ``RaycastingScene``.

    Geometries are numbered from 0 in the order added. The acceleration structure over all of
    them is built on the first query after a change (or by :meth:`commit`).

    Parameters
    ----------
    build_quality : {"low", "medium", "high"}
        The tree builder's effort (8, 16 or 32 SAH bins per axis): build time against trace
        speed, as Embree's ``RTC_BUILD_QUALITY_*``. The hits do not depend on it.
    """

    def __init__(self, build_quality="medium"):
        if not isinstance(build_quality, str):
            raise ValueError(f"build_quality: {build_quality!r} is not one of \"low\", \"medium\", \"high\"")
        self._scene = _octoray.Scene(build_quality)

    def add_triangles(self, vertices, triangles):
        """Adds a triangle mesh; returns its geometry id.

        Parameters
        ----------
        vertices : (n, 3) float array
            float32 (used as it is when C-contiguous, no copy) or any float or integer dtype
            (converted to float32). Every coordinate must be finite.
        triangles : (m, 3) integer array
            Rows of ``vertices``, any integer dtype, each in 0 to n - 1.

        Raises
        ------
        ValueError
            Naming the argument and its first bad element.
        """
        v = _points("vertices", vertices)
        t = _indices("triangles", triangles, len(v))
        return self._scene.add_triangles(v, t)

    def add_spheres(self, centres, radii):
        """Adds spheres; returns their geometry id.

        Parameters
        ----------
        centres : (n, 3) float array
            Finite.
        radii : (n,) float array
            Positive and finite.
        """
        c = _points("centres", centres)
        r = _floats("radii", radii, "(n,)")
        if r.ndim != 1:
            raise ValueError(f"radii: shape {r.shape}, expected (n,)")
        return self._scene.add_spheres(c, _float32(r))

    def commit(self):
        """Builds the acceleration structure now (the queries build it when needed)."""
        self._scene.commit()

    def primitive_count(self):
        """Triangles and spheres over all geometries."""
        return self._scene.primitive_count()

    def cast_rays(self, rays, nthreads=0):
        """The closest hit of each ray, as Open3D's ``RaycastingScene.cast_rays``.

        Parameters
        ----------
        rays : (..., 6) float array
            Origin and direction of each ray. A ray hits at distances t > 0 along it.
        nthreads : int
            Threads to trace with; 0 for one per core.

        Returns
        -------
        dict
            ``t_hit`` (...) float32: the distance in units of the direction's length, inf on a
            miss; ``geometry_ids``, ``primitive_ids`` (...) uint32: ``INVALID_ID`` on a miss;
            ``primitive_uvs`` (..., 2) float32: barycentrics (u, v) of the triangle's second
            and third vertex (0 for spheres and misses); ``primitive_normals`` (..., 3) float32:
            the unit normal, (v1 - v0) x (v2 - v0) normalised for a triangle whichever side is
            hit, outward for a sphere, 0 on a miss.
        """
        flat, batch = _rays(rays)
        t, g, p, uv, n = _traced(self._scene.cast_rays, flat, batch, _threads(nthreads))
        return {
            "t_hit": _out(t, batch),
            "geometry_ids": _out(g, batch),
            "primitive_ids": _out(p, batch),
            "primitive_uvs": _out(uv, batch + (2,)),
            "primitive_normals": _out(n, batch + (3,)),
        }

    def test_occlusions(self, rays, tnear=0.0, tfar=np.inf, nthreads=0):
        """Whether each ray hits anything at tnear < t < tfar: (...) bool."""
        flat, batch = _rays(rays)
        for name, x in (("tnear", tnear), ("tfar", tfar)):
            if isinstance(x, bool) or not isinstance(x, numbers.Real):
                raise ValueError(f"{name}: {x!r} is not a number")
        occluded = _traced(self._scene.test_occlusions, flat, batch, float(tnear), float(tfar), _threads(nthreads))
        return _out(occluded, batch)

    def count_intersections(self, rays, nthreads=0):
        """The number of surface crossings along each ray: (...) int32.

        One per crossing, as :meth:`list_intersections` lists them: a ray through an edge or a
        vertex shared by triangles of one mesh counts once; a sphere counts twice when the ray
        passes through it and starts outside.
        """
        flat, batch = _rays(rays)
        return _out(_traced(self._scene.count_intersections, flat, batch, _threads(nthreads)), batch)

    def list_intersections(self, rays, nthreads=0):
        """Every hit along each ray, nearest first, as Open3D's ``list_intersections``.

        By a traversal that visits every part of the tree the ray passes (not by casting again
        from each hit), one hit per surface crossing: where a ray passes exactly through an edge
        or a vertex that triangles of one mesh share (by position), the hit of the first of them
        in (t, primitive) order stands for all.

        Returns
        -------
        dict
            ``ray_splits`` (n + 1,) uint32: the hits of ray i (in the flattened batch) are
            entries ``ray_splits[i]`` to ``ray_splits[i + 1]`` of the others; ``ray_ids`` (m,)
            uint32; ``geometry_ids``, ``primitive_ids`` (m,) uint32; ``primitive_uvs`` (m, 2)
            float32; ``t_hit`` (m,) float32.
        """
        flat, batch = _rays(rays)
        splits, ray_ids, g, p, uv, t = _traced(self._scene.list_intersections, flat, batch, _threads(nthreads))
        return {
            "ray_splits": _out(splits),
            "ray_ids": _out(ray_ids),
            "geometry_ids": _out(g),
            "primitive_ids": _out(p),
            "primitive_uvs": _out(uv),
            "t_hit": _out(t),
        }
