"""A pytest plugin that runs trimesh's own ray tests against octoray's backend.

trimesh's tests (``tests/test_ray.py`` and ``tests/test_ray_upstream.py`` in the peers' folder,
run unchanged from there) use the embree backend, ``trimesh.ray.ray_pyembree``, when it imports.
Loaded with ``-p octoray_trimesh_peer`` (this folder on PYTHONPATH), before any test module is
imported, this plugin puts ``octoray.trimesh`` in that module's place and sets
``trimesh.ray.has_embree``, so every ``mesh.ray`` and every ``ray_pyembree.RayMeshIntersector``
the tests make is octoray's. It refuses to run where embreex is installed: then the embree
backend itself could answer.
"""

import importlib.util

if importlib.util.find_spec("embreex") is not None:
    raise RuntimeError("embreex is installed: uninstall it so that only octoray's backend can answer trimesh's tests")

import octoray.trimesh  # noqa: E402

octoray.trimesh.install()


def pytest_report_header(config):
    import trimesh

    return f"trimesh {trimesh.__version__}, ray backend: octoray {octoray.__version__} as trimesh.ray.ray_pyembree"
