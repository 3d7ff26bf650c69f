#!/usr/bin/env python3
"""json_close.py A.json B.json [REL]: the two JSON documents have the same structure and keys, equal
strings and booleans, and numbers equal to REL relative (default 1e-9): |a - b| <= REL * max(|a|, |b|).
Exit 0 when they agree; 1 with every difference listed. Prints the largest relative difference seen."""
import json
import math
import sys


def walk(a, b, path, rel, out, worst):
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None or isinstance(a, str) or isinstance(b, str):
        if a != b:
            out.append(f"{path}: {a!r} != {b!r}")
        return
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if math.isnan(a) or math.isnan(b):
            if not (math.isnan(a) and math.isnan(b)):
                out.append(f"{path}: {a!r} vs {b!r}")
            return
        scale = max(abs(a), abs(b))
        d = abs(a - b) / scale if scale > 0 else 0.0
        worst[0] = max(worst[0], d)
        if d > rel:
            out.append(f"{path}: {a!r} vs {b!r} (relative {d:.3g})")
        return
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            out.append(f"{path}: keys {sorted(a.keys() ^ b.keys())} in one only")
        for k in a.keys() & b.keys():
            walk(a[k], b[k], f"{path}.{k}", rel, out, worst)
        return
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} vs {len(b)} elements")
        for i, (x, y) in enumerate(zip(a, b)):
            walk(x, y, f"{path}[{i}]", rel, out, worst)
        return
    out.append(f"{path}: {type(a).__name__} vs {type(b).__name__}")


def main():
    a, b = (json.load(open(p)) for p in sys.argv[1:3])
    rel = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-9
    out, worst = [], [0.0]
    walk(a, b, "$", rel, out, worst)
    for line in out:
        print(line)
    print(f"largest relative difference {worst[0]:.3g} (limit {rel:g})")
    return 1 if out else 0


if __name__ == "__main__":
    sys.exit(main())
