#!/usr/bin/env python3
"""Lists Rust source files over 700 lines and functions over 120 lines (rustfmt layout:
a function ends at the first line that is its own indentation followed by `}`).
Exit status 1 when anything is over. Usage: scripts/check_sizes.py [DIR...] (default src)."""
import os, re, sys

FN = re.compile(r'^(\s*)(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?(extern\s+"[^"]*"\s+)?fn\s+(\w+)')
over = []
for root in sys.argv[1:] or ['src']:
    for d, _, files in os.walk(root):
        for f in sorted(files):
            if not f.endswith('.rs'):
                continue
            p = os.path.join(d, f)
            lines = open(p, encoding='utf-8').read().split('\n')
            if len(lines) - 1 > 700:
                over.append(f'{p}: {len(lines) - 1} lines (file)')
            for i, line in enumerate(lines):
                m = FN.match(line)
                if not m or line.rstrip().endswith(';'):
                    continue
                indent = m.group(1)
                for j in range(i, len(lines)):
                    if lines[j] == indent + '}' or (j == i and line.rstrip().endswith('}')):
                        break
                n = j - i + 1
                if n > 120:
                    over.append(f'{p}:{i + 1}: fn {m.group(8)} is {n} lines')
print('\n'.join(over) if over else 'no file over 700 lines, no function over 120 lines')
sys.exit(1 if over else 0)
