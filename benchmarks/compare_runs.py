"""Compare two ``run`` output folders: results.json value by value and byte for byte, every PNG by
its decoded pixels and its bytes, report.md and report.html byte for byte.

    python benchmarks/compare_runs.py BEFORE_FOLDER AFTER_FOLDER

A change meant for speed alone (child processes, figure batches, reuse of solves) leaves every line
"equal True"; exit status 1 when anything differs.
"""
import json
import sys
from pathlib import Path

import numpy as np
from PIL import Image


def differences(x, y, path="$"):
    """Paths where two parsed JSON values differ (type, keys and their order, length, value)."""
    if type(x) is not type(y):
        return [f"{path}: type {type(x).__name__} != {type(y).__name__}"]
    if isinstance(x, dict):
        out = [] if list(x) == list(y) else [f"{path}: keys differ {sorted(set(x) ^ set(y))}"]
        return out + [d for k in x if k in y for d in differences(x[k], y[k], f"{path}.{k}")]
    if isinstance(x, list):
        if len(x) != len(y):
            return [f"{path}: length {len(x)} != {len(y)}"]
        return [d for i, (u, v) in enumerate(zip(x, y)) for d in differences(u, v, f"{path}[{i}]")]
    return [] if x == y else [f"{path}: {x!r} != {y!r}"]


def main(before, after) -> int:
    a, b = Path(before), Path(after)
    found = differences(*(json.loads((d / "results.json").read_text()) for d in (a, b)))
    same = (a / "results.json").read_bytes() == (b / "results.json").read_bytes()
    print(f"results.json: {len(found)} differing values; bytes equal {same}")
    for line in found[:20]:
        print("  ", line)
    ok = same and not found
    names = sorted(p.name for p in a.glob("*.png"))
    if names != sorted(p.name for p in b.glob("*.png")):
        print("the folders hold different PNG files")
        ok = False
    for name in names:
        x, y = (np.asarray(Image.open(d / name)) for d in (a, b))
        pixels = x.shape == y.shape and np.array_equal(x, y)
        raw = (a / name).read_bytes() == (b / name).read_bytes()
        print(f"{name:<34} pixels equal {pixels}  bytes equal {raw}")
        ok = ok and pixels
    for name in ("report.md", "report.html"):
        raw = (a / name).read_bytes() == (b / name).read_bytes()
        print(f"{name:<34} bytes equal {raw}")
        ok = ok and raw
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:3]))
