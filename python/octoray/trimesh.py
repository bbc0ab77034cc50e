"""A ray backend for trimesh: :class:`RayMeshIntersector` has the methods, signatures, return
order and dtypes of trimesh's embree backend (``trimesh.ray.ray_pyembree``), answered by
octoray::

    import trimesh, octoray.trimesh
    mesh = trimesh.creation.icosphere()
    octoray.trimesh.attach(mesh)            # mesh.ray is now octoray's
    mesh.contains([[0, 0, 0]])               # [ True]

:func:`install` makes octoray the backend of every mesh made afterwards, as trimesh does for
embree when ``embreex`` is installed.

As trimesh's embree backend, the mesh is moved to a local frame (its bounding box's low corner at
the origin, scaled to about 100 units with ``scale_to_box``) and traced in float32; hit locations
are the rays' intersections with the hit triangles' planes in float64. Multiple hits come from
octoray's all-hits traversal (one per surface crossing, see ``Scene.list_intersections``), not
by casting again from each hit, in the order the embree backend gives them: every ray's first hit,
then every second hit, and so on. Rays with a zero or non-finite origin or direction hit nothing.
"""

import sys

import numpy as np
from trimesh import caching, intersections, util
from trimesh.ray.ray_util import contains_points

from . import Scene

__all__ = ["RayMeshIntersector", "attach", "install"]


class RayMeshIntersector:
    """Ray queries on a trimesh mesh through octoray.

    Parameters
    ----------
    geometry : trimesh.Trimesh
        The mesh; the structure over it is rebuilt when the mesh changes (its hash).
    scale_to_box : bool
        Scale the mesh to about a 100-unit cube before converting it to float32 (as trimesh's
        embree backend), to help precision at very large or small scales.
    nthreads : int
        Threads to trace with; 0 for one per core.
    """

    def __init__(self, geometry, scale_to_box: bool = True, nthreads: int = 0):
        self.mesh = geometry
        self._scale_to_box = scale_to_box
        self.nthreads = nthreads
        self._cache = caching.Cache(id_function=self.mesh.__hash__)

    @property
    def _scale(self):
        """Scaling factor for precision."""
        if self._scale_to_box and self.mesh.scale > 0:
            return 100.0 / self.mesh.scale
        return 1.0

    @caching.cache_decorator
    def _scene(self):
        """The octoray scene of the mesh, in the local frame (cached)."""
        return _Wrap(self.mesh.vertices, self.mesh.faces, self._scale, self.nthreads)

    def intersects_location(self, ray_origins, ray_directions, multiple_hits: bool = True):
        """Where rays hit the surface.

        Returns
        -------
        locations : (m, 3) float64
            Intersection points.
        index_ray : (m,) int64
            The ray of each.
        index_tri : (m,) int64
            The face of each (rows of ``mesh.faces``).
        """
        index_tri, index_ray, locations = self.intersects_id(
            ray_origins=ray_origins,
            ray_directions=ray_directions,
            multiple_hits=multiple_hits,
            return_locations=True,
        )
        return locations, index_ray, index_tri

    def intersects_id(
        self,
        ray_origins,
        ray_directions,
        multiple_hits: bool = True,
        max_hits: int = 100,
        return_locations: bool = False,
    ):
        """The faces hit by rays: every hit along each ray (at most ``max_hits``) or only the
        first.

        Returns
        -------
        index_tri : (m,) int64
            Rows of ``mesh.faces``.
        index_ray : (m,) int64
            The ray of each hit.
        locations : (m, 3) float64
            The hit points, only with ``return_locations``.
        """
        origins, directions = _rays(ray_origins, ray_directions, np.float64)
        if multiple_hits:
            index_ray, index_tri = self._scene.all_hits(origins, directions, max_hits)
        else:
            first = self._scene.first(origins, directions)
            index_ray = np.flatnonzero(first != -1)
            index_tri = first[index_ray]
        locations = np.zeros((0, 3), dtype=np.float64)
        if (multiple_hits or return_locations) and len(index_tri):
            # The rays' intersections with the faces' planes in float64, as the embree backend
            # computes them; rays (nearly) parallel to a plane are dropped, as it drops them.
            locations, valid = intersections.planes_lines(
                plane_origins=self.mesh.triangles[index_tri, 0, :],
                plane_normals=self.mesh.face_normals[index_tri],
                line_origins=origins[index_ray],
                line_directions=directions[index_ray],
            )
            index_tri, index_ray = index_tri[valid], index_ray[valid]
            locations = np.asarray(locations, dtype=np.float64).reshape((-1, 3))
        if return_locations:
            return index_tri, index_ray, locations
        return index_tri, index_ray

    def intersects_first(self, ray_origins, ray_directions):
        """The first face each ray hits: (n,) int64, -1 where it hits none."""
        origins, directions = _rays(ray_origins, ray_directions, np.float64)
        return self._scene.first(origins, directions)

    def intersects_any(self, ray_origins, ray_directions):
        """Whether each ray hits the surface: (n,) bool."""
        return self.intersects_first(ray_origins, ray_directions) != -1

    def contains_points(self, points):
        """Whether the mesh contains each point, by ray tests (trimesh's
        ``ray_util.contains_points``): (n,) bool. Undefined for points on the surface."""
        return contains_points(self, points)

    def __getstate__(self):
        state = self.__dict__.copy()
        # The scene is rebuilt from the mesh on first use.
        state.pop("_cache", None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._cache = caching.Cache(id_function=self.mesh.__hash__)

    def __deepcopy__(self, *args):
        return self.__copy__()

    def __copy__(self, *args):
        return RayMeshIntersector(geometry=self.mesh, scale_to_box=self._scale_to_box, nthreads=self.nthreads)


def _rays(ray_origins, ray_directions, dtype):
    origins = np.array(ray_origins, dtype=dtype)
    directions = np.array(ray_directions, dtype=dtype)
    if origins.shape != directions.shape:
        raise ValueError("Ray origin and direction don't match!")
    origins = origins.reshape((-1, 3))
    directions = util.unitize(directions.reshape((-1, 3)))
    return origins, directions


class _Wrap:
    """The octoray scene of a mesh in its local frame: the bounding box's low corner at the
    origin, scaled by ``scale``; queries take rays in the mesh's frame."""

    def __init__(self, vertices, faces, scale, nthreads):
        local = np.array(vertices, dtype=np.float64).reshape((-1, 3))
        self.origin = local.min(axis=0) if len(local) else np.zeros(3)
        self.scale = float(scale)
        self.nthreads = nthreads
        self.scene = Scene()
        self.scene.add_triangles(((local - self.origin) * self.scale).astype(np.float32), np.asarray(faces))
        self.scene.commit()

    def _rays32(self, origins, directions):
        """The rays that can hit (finite, non-zero direction) in the local frame as (k, 6)
        float32, and their indices."""
        local = (origins - self.origin) * self.scale
        rays = np.empty((len(origins), 6), dtype=np.float32)
        with np.errstate(over="ignore", invalid="ignore"):
            rays[:, :3] = local
            rays[:, 3:] = directions
        usable = np.isfinite(rays).all(axis=1) & (rays[:, 3:] != 0).any(axis=1)
        if usable.all():
            return rays, None
        index = np.flatnonzero(usable)
        return rays[index], index

    def first(self, origins, directions):
        rays, index = self._rays32(origins, directions)
        ids = self.scene.cast_rays(rays, nthreads=self.nthreads)["primitive_ids"].numpy()
        hit = ids.astype(np.int64)
        hit[ids == 0xFFFFFFFF] = -1
        if index is None:
            return hit
        out = np.full(len(origins), -1, dtype=np.int64)
        out[index] = hit
        return out

    def all_hits(self, origins, directions, max_hits):
        """(index_ray, index_tri) of every hit, at most ``max_hits`` a ray, ordered by hit depth
        along the ray, then by ray."""
        rays, index = self._rays32(origins, directions)
        found = self.scene.list_intersections(rays, nthreads=self.nthreads)
        splits = found["ray_splits"].numpy().astype(np.int64)
        index_ray = found["ray_ids"].numpy().astype(np.int64)
        index_tri = found["primitive_ids"].numpy().astype(np.int64)
        if index is not None:
            index_ray = index[index_ray]
        depth = np.arange(len(index_tri)) - np.repeat(splits[:-1], np.diff(splits))
        keep = depth < max_hits
        if not keep.all():
            index_ray, index_tri, depth = index_ray[keep], index_tri[keep], depth[keep]
        # A stable sort by depth (radix sort for 16-bit keys): the embree backend's order.
        key = depth.astype(np.int16) if len(depth) and depth.max() < 2**15 else depth
        order = np.argsort(key, kind="stable")
        return index_ray[order], index_tri[order]


def attach(mesh, **kwargs):
    """Makes octoray ``mesh.ray`` (keyword arguments go to :class:`RayMeshIntersector`); returns
    the mesh."""
    mesh.ray = RayMeshIntersector(mesh, **kwargs)
    return mesh


def install():
    """Makes octoray trimesh's embree backend: ``trimesh.ray.ray_pyembree`` becomes this module
    and ``trimesh.ray.has_embree`` true, so every mesh made afterwards (``use_embree=True``, the
    default) casts its rays with octoray."""
    import trimesh.ray

    module = sys.modules[__name__]
    sys.modules["trimesh.ray.ray_pyembree"] = module
    trimesh.ray.ray_pyembree = module
    trimesh.ray.has_embree = True
