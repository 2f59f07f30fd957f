"""Compare two results.json files: keys exactly, numbers within a relative tolerance.

Usage: ``python docs/scripts/compare_results.py OLD.json NEW.json [--rtol 1e-10] [--ignore KEY ...]``.
Prints every key present on one side only, every number that differs by more than rtol relative
to the larger magnitude (with an absolute floor of rtol times the largest number of the same key
path, so that rounding noise on a quantity that is zero does not count), every string that
differs, and every list whose length differs, each under its path; then a count. Exit status 1
when anything differs.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from collections import defaultdict


def _walk(a, b, path, out, rtol, ignore):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in ignore:
                continue
            if k not in a or k not in b:
                out["keys"].append(f"{path}/{k}: only in {'new' if k not in a else 'old'}")
            else:
                _walk(a[k], b[k], f"{path}/{k}", out, rtol, ignore)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out["lengths"].append(f"{path}: {len(a)} -> {len(b)}")
        for i, (x, y) in enumerate(zip(a, b)):
            _walk(x, y, f"{path}[{i}]", out, rtol, ignore)
    elif isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str) or a is None or b is None:
        if a != b:
            out["values"].append(f"{path}: {a!r} -> {b!r}")
    elif isinstance(a, (int, float)) and isinstance(b, (int, float)):
        out["numbers"].append((path, float(a), float(b)))
    elif a != b:
        out["values"].append(f"{path}: {a!r} -> {b!r}")


def compare(old, new, rtol=1e-10, ignore=()):
    out = defaultdict(list)
    _walk(old, new, "", out, rtol, set(ignore))
    scale = defaultdict(float)
    for path, a, b in out["numbers"]:
        scale[re.sub(r"\[\d+\]", "[]", path)] = max(scale[re.sub(r"\[\d+\]", "[]", path)], abs(a), abs(b))
    bad = []
    for path, a, b in out["numbers"]:
        floor = rtol * scale[re.sub(r"\[\d+\]", "[]", path)]
        if abs(a - b) > max(rtol * max(abs(a), abs(b)), floor):
            bad.append(f"{path}: {a!r} -> {b!r} (rel {abs(a - b) / max(abs(a), abs(b), 1e-300):.2e})")
    return out["keys"], out["lengths"], out["values"], bad


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--rtol", type=float, default=1e-10)
    parser.add_argument("--ignore", nargs="*", default=["version", "source"])
    args = parser.parse_args(argv)
    with open(args.old) as f:
        old = json.load(f)
    with open(args.new) as f:
        new = json.load(f)
    keys, lengths, values, numbers = compare(old, new, args.rtol, args.ignore)
    for title, rows in (("keys", keys), ("lengths", lengths), ("values", values), ("numbers", numbers)):
        for row in rows:
            print(f"{title}: {row}")
    print(f"{len(keys)} keys, {len(lengths)} lengths, {len(values)} values, {len(numbers)} numbers differ "
          f"(rtol {args.rtol:g})")
    return 1 if (keys or lengths or values or numbers) else 0


if __name__ == "__main__":
    sys.exit(main())
