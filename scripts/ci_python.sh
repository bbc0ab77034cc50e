#!/usr/bin/env bash
# The Python package in CI (.ci/run): installs it from the checkout into a fresh virtual
# environment as the README says (pip install ./python), runs its tests (python/tests: the
# comparison with the Rust API's answers, the bad-input messages, the trimesh backend, and the
# Open3D parity test where open3d installs), then trimesh's own ray tests, unchanged, from the
# peers' folder (../shared/peers/trimesh) against octoray's backend, with embreex not installed.
#
# Usage: bash scripts/ci_python.sh   (from the repository root; PYTHON names the interpreter,
# python3.11 by default; KEEP_VENV=DIR keeps the environment in DIR)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
python=${PYTHON:-python3.11}
if [ -n "${KEEP_VENV:-}" ]; then
  venv=$KEEP_VENV
else
  # A fresh environment, removed on exit (about 1.4 GB with Open3D).
  scratch=$(mktemp -d)
  trap 'rm -rf "$scratch"' EXIT
  venv=$scratch/venv
fi
[ -x "$venv/bin/python" ] || "$python" -m venv "$venv"
pip=("$venv/bin/python" -m pip --disable-pip-version-check -q)
# trimesh at the version whose tests the peers' folder holds; manifold3d for its boolean test.
"${pip[@]}" install ./python pytest "trimesh==5.2.5" rtree scipy manifold3d
"$venv/bin/python" -c "import octoray; print('octoray', octoray.__version__, 'installed')"

# Open3D, for the parity test: it needs libusb-1.0-0 from Debian. Where either will not install,
# the test reports itself skipped.
if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    apt-get install -y -qq libusb-1.0-0 >/dev/null 2>&1 ||
      { apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq libusb-1.0-0 >/dev/null 2>&1; } ||
      echo "ci_python: libusb-1.0-0 did not install"
  fi
fi
"${pip[@]}" install open3d || echo "ci_python: open3d did not install: the Open3D parity test will report itself skipped"
"${pip[@]}" uninstall -y embreex >/dev/null 2>&1 || true

(cd python/tests && PYTHONDONTWRITEBYTECODE=1 "$venv/bin/python" -m pytest -p no:cacheprovider -q -rs .)

peers=$root/../shared/peers/trimesh
if [ -f "$peers/tests/test_ray.py" ]; then
  # -c makes the plugin's folder pytest's root (nothing is written beside the peers' files, and
  # no bytecode either); -v lists each test and its result.
  (cd python/tests/trimesh_peer && PYTHONDONTWRITEBYTECODE=1 PYTHONPATH=$PWD "$venv/bin/python" -m pytest \
    -c pytest.ini -p octoray_trimesh_peer -v "$peers/tests/test_ray.py" "$peers/tests/test_ray_upstream.py")
else
  echo "################################################################################"
  echo "ci_python: SKIPPED trimesh's ray tests: $peers is missing"
  echo "################################################################################"
fi
