#!/usr/bin/env bash
# Fails when the intersection crate (crates/intersect) pulls in a dependency of the renderer or the
# command line: what a user of `Accel` alone compiles is the crate and its own few dependencies.
set -euo pipefail
cd "$(dirname "$0")/.."
tree=$(cargo tree -p octoray-intersect -e normal,build --prefix none --format '{p}' | awk '{print $1}' | sort -u)
bad=$(grep -xE 'clap|indicatif|plotters|image|toml|toml_edit|toml_parser|signal-hook|gltf|tobj|serde|serde_json|bumpalo|tempfile|memmap2|octoray|octoray-cli' <<<"$tree" || true)
if [[ -n $bad ]]; then
    echo "octoray-intersect depends on the renderer's or the command line's crates: $(echo $bad)" >&2
    exit 1
fi
echo "octoray-intersect depends on: $(echo $tree)"
