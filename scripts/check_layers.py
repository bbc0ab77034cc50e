#!/usr/bin/env python3
"""Fails when a module imports one above it in octoray's layer order (docs/architecture.md).

The layers, from the ground up: in the intersection crate (crates/intersect) simd and geometry, kernels,
accel (its own order: the shared pieces, then the binary tree, the 8-wide tree, the packet BVH
over both), the `Accel` API; in the renderer (src/) error and memory, scene, sampling, film,
shading, engine, formats, metrics, then jobs (distributed) and sweeps; the command line
(crates/cli) on top. A file may use its own layer and any below it. A crate cannot name a crate
that depends on it (cargo refuses the cycle), so across crates only the renderer and the command
line are read for `octoray_intersect::` paths, and only the command line for `octoray::`.

What counts as an import: a path `crate::a::b`, `super::...` or (in the renderer, which names
itself `octoray` for its test scenes) `octoray::a::b` outside comments, resolved through the
`pub use` re-exports of mod.rs and lib.rs files. Tests are exempt: `#[cfg(test)]` modules and
files under a `tests` folder or named tests.rs may use any layer.

Usage: scripts/check_layers.py   (from the repository root; exit 1 and a line per import
running up the order).
"""

import os
import re
import sys

# (crate source root, module prefix) -> layer rank; the longest matching prefix wins.
LAYERS = [
    ("crates/intersect/src", "simd", 0),  # the 8-lane vector types, under everything
    ("crates/intersect/src", "geometry", 0),
    ("crates/intersect/src", "kernels", 1),
    ("crates/intersect/src", "accel", 2),  # accel's mod.rs, config, primitives, sources, leaves
    ("crates/intersect/src", "accel::bvh2", 3),
    ("crates/intersect/src", "accel::bvh8", 4),
    ("crates/intersect/src", "accel::packet_build", 5),
    ("crates/intersect/src", "accel::packet_bvh", 5),
    ("crates/intersect/src", "accel::brute_force", 5),
    ("crates/intersect/src", "accel::instances", 5),
    ("crates/intersect/src", "api", 6),
    ("crates/intersect/src", "", 6),  # lib.rs re-exports the API
    ("src", "error", 10),
    ("src", "memory", 10),
    ("src", "scene", 11),
    ("src", "sampling", 12),
    ("src", "film", 13),
    ("src", "shading", 14),
    ("src", "engine", 15),
    ("src", "formats", 16),
    ("src", "metrics", 17),
    ("src", "distributed", 18),
    ("src", "sweep", 18),
    ("src", "", 19),  # lib.rs: the renderer's API, re-exports of every layer
    ("crates/cli/src", "", 20),
]

NAMES = {
    0: "simd/geometry", 1: "kernels", 2: "accel", 3: "accel::bvh2", 4: "accel::bvh8", 5: "the packet BVH",
    6: "the intersection API", 10: "error/memory", 11: "scene", 12: "sampling", 13: "film",
    14: "shading", 15: "engine", 16: "formats", 17: "metrics", 18: "jobs/sweeps", 19: "the renderer's root",
    20: "the command line",
}

# Imports allowed although they run up the order, each with its reason (at most 3).
EXCEPTIONS = {}

ROOTS = ["crates/intersect/src", "src", "crates/cli/src"]
CRATE_NAMES = {"crates/intersect/src": "octoray_intersect", "src": "octoray", "crates/cli/src": None}


def rank(root, module):
    best = None
    for r, prefix, k in LAYERS:
        if r != root:
            continue
        if prefix == "" or module == prefix or module.startswith(prefix + "::"):
            if best is None or len(prefix) > len(best[0]):
                best = (prefix, k)
    return best[1] if best else None


def module_of(root, path):
    rel = os.path.relpath(path, root)[:-3].split(os.sep)
    if rel[-1] in ("mod", "lib", "main"):
        rel = rel[:-1]
    return "::".join(rel)


def strip(src):
    """Source without comments, string literals and #[cfg(test)] modules."""
    keep_lines = lambda m: '"' + "\n" * m.group(0).count("\n") + '"'
    src = re.sub(r'"(?:\\.|[^"\\])*"', keep_lines, src)
    src = re.sub(r"//[^\n]*", "", src)
    out, i = [], 0
    for m in re.finditer(r"#\[cfg\(test\)\]\s*(?:#\[[^\]]*\]\s*)*(?:pub(?:\([^)]*\))?\s+)?mod\s+\w+\s*\{", src):
        if m.start() < i:
            continue
        out.append(src[i:m.start()])
        depth, j = 1, m.end()
        while j < len(src) and depth:
            depth += {"{": 1, "}": -1}.get(src[j], 0)
            j += 1
        out.append("\n" * src[m.start():j].count("\n"))
        i = j
    out.append(src[i:])
    return "".join(out)


def reexports(root):
    """(module, name) -> the module the name comes from, from `pub use` lines of mod.rs/lib.rs."""
    table = {}
    for dirpath, _, files in os.walk(root):
        for f in files:
            if f not in ("mod.rs", "lib.rs"):
                continue
            path = os.path.join(dirpath, f)
            module = module_of(root, path)
            for m in re.finditer(r"pub use (?:self::)?([\w:]+)::(\{[^}]*\}|\w+)", strip(open(path).read())):
                src, names = m.group(1), m.group(2).strip("{}")
                base = src if src.startswith("crate::") else ((module + "::") if module else "") + src
                base = base.removeprefix("crate::")
                for n in names.split(","):
                    parts = [x.strip() for x in n.split(" as ")]
                    if parts[0] == "self":
                        table[(module, parts[-1])] = base
                    elif parts[0]:
                        table[(module, parts[-1])] = base + "::" + parts[0]
    return table


def resolve(path, table):
    """The module a path names, following re-exports (path without `crate::`)."""
    parts = path.split("::")
    for _ in range(8):
        for k in range(len(parts) - 1, -1, -1):
            target = table.get(("::".join(parts[:k]), parts[k]))
            if target:
                parts = target.split("::") + parts[k + 1:]
                break
        else:
            return "::".join(parts)
    return "::".join(parts)


def check():
    bad = []
    for root in ROOTS:
        table = reexports(root)
        own = CRATE_NAMES[root]
        for dirpath, _, files in os.walk(root):
            if "tests" in dirpath.split(os.sep):
                continue
            for f in sorted(files):
                if not f.endswith(".rs") or f == "tests.rs":
                    continue
                path = os.path.join(dirpath, f)
                module = module_of(root, path)
                me = rank(root, module)
                src = strip(open(path).read())
                for m in re.finditer(r"\b(crate|super(?:::super)*|self|octoray|octoray_intersect)((?:::\w+)+)", src):
                    head, tail = m.group(1), m.group(2)[2:]
                    if head in ("octoray", "octoray_intersect") and head != own:
                        continue  # a lower crate (cargo forbids naming a higher one)
                    if head.startswith("super") or head == "self":
                        base = module.split("::") if module else []
                        target = "::".join(base[: max(len(base) - head.count("super"), 0)] + [tail])
                    else:
                        target = tail
                    target = resolve(target, table)
                    other = rank(root, target)
                    if other is not None and me is not None and other > me:
                        key = (f"{root}/{module or '<root>'}", target.split("::")[0])
                        if key in EXCEPTIONS:
                            continue
                        line = src[: m.start()].count("\n") + 1
                        bad.append(
                            f"{path}:{line}: {module or 'the crate root'} ({NAMES[me]}) imports "
                            f"{target} ({NAMES[other]}), a layer above it"
                        )
    return bad


if __name__ == "__main__":
    problems = sorted(set(check()))
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} imports run up the layer order (docs/architecture.md)", file=sys.stderr)
        sys.exit(1)
