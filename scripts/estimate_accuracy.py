#!/usr/bin/env python3
"""The ray estimate against the rays traced, on every scene in scenes/ at its own size and
settings: renders each with `--stats` and prints docs/estimate.md's table (Markdown).
Usage: scripts/estimate_accuracy.py [OCTORAY] (default target/release/octoray)."""
import json, os, subprocess, sys, tempfile

bin = sys.argv[1] if len(sys.argv) > 1 else 'target/release/octoray'
scenes = sorted(os.path.join(d, f) for d, _, fs in os.walk('scenes') for f in fs if f.endswith(('.toml', '.nff')))
kinds = ['camera', 'shadow', 'reflection', 'gloss', 'refraction']
print('| scene | estimated rays | ± (1 s.e.) | traced | traced / estimated | worst kind | estimate ms |')
print('|---|---:|---:|---:|---:|---|---:|')
with tempfile.TemporaryDirectory() as tmp:
    for s in scenes:
        stats = os.path.join(tmp, 's.json')
        subprocess.run([bin, 'render', s, '-o', os.path.join(tmp, 'x.png'), '--stats', stats, '-q'], check=True)
        d = json.load(open(stats))
        e, r = d['estimate'], d['rays']
        worst = max(kinds, key=lambda k: abs(r[k] - e['rays'][k]) / max(r[k], 1))
        dev = (r[worst] - e['rays'][worst]) / max(e['rays'][worst], 1)
        print(f"| `{s[len('scenes/'):]}` | {e['rays']['total']:.3g} | {100 * e['std_error'] / max(e['rays']['total'], 1):.1f}% "
              f"| {r['total']:.3g} | {r['total'] / max(e['rays']['total'], 1):.3f} | {worst} {100 * dev:+.1f}% "
              f"| {1000 * d['seconds']['estimate']:.0f} |")
