"""Bad input raises ValueError naming the argument and its first bad element; each message here
is the whole message."""

import re

import numpy as np
import pytest

import octoray

TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=np.float32)
FACES = np.array([[0, 1, 2], [1, 3, 2]])
RAYS = np.array([[0.2, 0.2, -1, 0, 0, 1], [0.7, 0.7, -1, 0, 0, 1]], dtype=np.float32)


def raises(message, f, *args, **kwargs):
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        f(*args, **kwargs)


def scene():
    s = octoray.Scene()
    s.add_triangles(TRI, FACES)
    return s


def test_vertices():
    s = octoray.Scene()
    raises("vertices: shape (4, 2), expected (n, 3)", s.add_triangles, TRI[:, :2], FACES)
    raises("vertices: shape (12,), expected (n, 3)", s.add_triangles, TRI.ravel(), FACES)
    raises("vertices: a scalar, expected shape (n, 3)", s.add_triangles, 1.0, FACES)
    bad = TRI.copy()
    bad[2, 1] = np.nan
    raises("vertices[2] = [0.0, NaN, 0.0] is not finite (as float32)", s.add_triangles, bad, FACES)
    big = TRI.astype(np.float64)
    big[3, 0] = 1e300
    raises("vertices[3] = [inf, 1.0, 0.0] is not finite (as float32)", s.add_triangles, big, FACES)
    raises(
        "vertices: dtype <U1 cannot be converted to float32 (a float or integer array is needed)",
        s.add_triangles,
        [["a", "b", "c"]],
        FACES,
    )
    raises(
        "vertices: dtype bool cannot be converted to float32 (a float or integer array is needed)",
        s.add_triangles,
        TRI > 0,
        FACES,
    )
    with pytest.raises(ValueError, match=r"^vertices: not an array of numbers \(.*\)$"):
        s.add_triangles([[0, 0, 0], [1, 0]], FACES)
    assert s.primitive_count() == 0, "nothing was added"


def test_triangles():
    s = octoray.Scene()
    raises(
        "triangles[1] = [1, 3, 7] names vertex 7, but vertices has 4 rows (indices 0 to 3)",
        s.add_triangles,
        TRI,
        [[0, 1, 2], [1, 3, 7]],
    )
    raises(
        "triangles[0] = [0, -1, 2] names vertex -1, but vertices has 4 rows (indices 0 to 3)",
        s.add_triangles,
        TRI,
        np.array([[0, -1, 2]], dtype=np.int8),
    )
    raises(
        "triangles[0] = [4294967296, 0, 1] names vertex 4294967296, but vertices has 4 rows (indices 0 to 3)",
        s.add_triangles,
        TRI,
        np.array([[2**32, 0, 1]], dtype=np.uint64),
    )
    raises(
        "triangles: dtype float64 is not an integer type (vertex indices are needed)",
        s.add_triangles,
        TRI,
        FACES.astype(np.float64),
    )
    raises("triangles: shape (2, 4), expected (m, 3)", s.add_triangles, TRI, np.zeros((2, 4), dtype=int))
    raises(
        "triangles[0] = [0, 1, 2] names vertex 0, but vertices has 0 rows (indices 0 to -1)",
        s.add_triangles,
        np.zeros((0, 3)),
        FACES[:1],
    )


def test_spheres():
    s = octoray.Scene()
    raises("centres: shape (2,), expected (n, 3)", s.add_spheres, [1.0, 2.0], [1.0])
    raises("centres[1] = [inf, 0.0, 0.0] is not finite (as float32)", s.add_spheres, [[0, 0, 0], [np.inf, 0, 0]], [1, 1])
    raises("radii: shape (2, 1), expected (n,)", s.add_spheres, [[0, 0, 0], [1, 0, 0]], [[1], [1]])
    raises("radii: 1 radii for 2 centres (one radius per sphere)", s.add_spheres, [[0, 0, 0], [1, 0, 0]], [1])
    raises("radii[1] = -1 is not a positive finite number (as float32)", s.add_spheres, [[0, 0, 0], [1, 0, 0]], [1, -1])
    raises("radii[0] = 0 is not a positive finite number (as float32)", s.add_spheres, [[0, 0, 0]], [0])
    raises("radii[0] = NaN is not a positive finite number (as float32)", s.add_spheres, [[0, 0, 0]], [np.nan])


def test_rays():
    s = scene()
    for query in (s.cast_rays, s.test_occlusions, s.count_intersections, s.list_intersections):
        raises("rays: shape (2, 5), expected (..., 6): origin and direction", query, RAYS[:, :5])
        raises("rays: a scalar, expected shape (..., 6)", query, 3.0)
        bad = RAYS.copy()
        bad[1, 4] = np.nan
        raises("rays[1] = [0.699999988079071, 0.699999988079071, -1.0, 0.0, nan, 1.0] has a non-finite component (as float32)", query, bad)
        zero = RAYS.copy()
        zero[0, 3:] = 0
        raises("rays[0] = [0.20000000298023224, 0.20000000298023224, -1.0, 0.0, 0.0, 0.0] has a zero direction", query, zero)
        batch = np.tile(RAYS, (3, 1, 1))
        batch[2, 1, 0] = np.inf
        raises("rays[2, 1] = [inf, 0.699999988079071, -1.0, 0.0, 0.0, 1.0] has a non-finite component (as float32)", query, batch)
        raises("rays: dtype complex128 cannot be converted to float32 (a float or integer array is needed)", query, RAYS.astype(complex))
        raises("nthreads: -1 is not a thread count (0 for one thread per core, or 1 to 4096)", query, RAYS, nthreads=-1)
        raises("nthreads: 100000 is not a thread count (0 for one thread per core, or 1 to 4096)", query, RAYS, nthreads=100000)
        raises("nthreads: 1.5 is not an integer (0 for one thread per core)", query, RAYS, nthreads=1.5)
        raises("nthreads: True is not an integer (0 for one thread per core)", query, RAYS, nthreads=True)


def test_intervals_and_quality():
    s = scene()
    raises("tnear: -1 is not a finite number >= 0", s.test_occlusions, RAYS, tnear=-1.0)
    raises("tnear: NaN is not a finite number >= 0", s.test_occlusions, RAYS, tnear=np.nan)
    raises("tfar: 0.5 is not a number >= tnear (1)", s.test_occlusions, RAYS, tnear=1.0, tfar=0.5)
    raises("tnear: '0' is not a number", s.test_occlusions, RAYS, tnear="0")
    raises('build_quality: "best" is not one of "low", "medium", "high"', octoray.Scene, "best")
    raises('build_quality: 3 is not one of "low", "medium", "high"', octoray.Scene, 3)


def test_nothing_half_done():
    """A refused geometry leaves the scene as it was: its queries answer as before."""
    s = scene()
    before = s.cast_rays(RAYS)["t_hit"].tolist()
    with pytest.raises(ValueError):
        s.add_triangles(TRI, [[0, 1, 9]])
    with pytest.raises(ValueError):
        s.add_spheres([[0, 0, 0]], [-1])
    assert s.cast_rays(RAYS)["t_hit"].tolist() == before
    assert s.primitive_count() == 2


def test_isa_names_the_kernels_and_a_bad_variable_fails_the_import():
    import os
    import subprocess
    import sys

    assert octoray.isa in ("avx2", "avx512", "portable")

    def import_with(value):
        env = dict(os.environ, OCTORAY_ISA=value)
        return subprocess.run(
            [sys.executable, "-c", "import octoray; print(octoray.isa)"], env=env, capture_output=True, text=True
        )

    bad = import_with("sse2")
    assert bad.returncode != 0
    assert "ValueError: OCTORAY_ISA: unknown instruction set 'sse2': expected avx2 or avx512" in bad.stderr
    if octoray.isa != "portable":
        forced = import_with("avx2")
        assert forced.returncode == 0, forced.stderr
        assert forced.stdout.strip() == "avx2"
        wide = import_with("avx512")
        if octoray.isa == "avx512":
            assert wide.stdout.strip() == "avx512"
        else:
            assert "asked for, but this CPU has only avx2 (it lacks avx512f" in wide.stderr
