"""OpenBLAS threads against time on small problems (to choose a threading policy by
measurement): the paper case's indicial solve and a 200-speed flutter sweep, each in a fresh
subprocess with OPENBLAS_NUM_THREADS = 1 and 2 (the variable is read when numpy loads OpenBLAS).

    python benchmarks/threads.py [cases/cropped_delta.toml] [repeats]

Prints the best time of each part per thread count and the ratio 2 threads / 1 thread (> 1: the
second thread slows the part down).
"""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def child(path, repeats):
    import tomllib

    from flutter.app import pipeline
    from flutter.casefile import load_case, parse_case

    case = load_case(path)
    out = {}
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        pipeline.indicial(case)
        best = min(best, time.perf_counter() - t)
    out["indicial solve"] = best
    text = Path(path).read_text()
    data = tomllib.loads(text)
    data["flight"]["n_speeds"] = 200
    sweep = parse_case(data, path)
    indicial = pipeline.indicial(sweep) if "grid" in data else None
    best = float("inf")
    for _ in range(max(1, repeats // 2)):
        t = time.perf_counter()
        pipeline.flutter(sweep, indicial_result=indicial)
        best = min(best, time.perf_counter() - t)
    out["200-speed flutter sweep"] = best
    print(json.dumps(out))


def main(path="cases/cropped_delta.toml", repeats="3"):
    times = {}
    for n in (1, 2):
        env = dict(os.environ, OPENBLAS_NUM_THREADS=str(n), PYTHONPATH=str(ROOT))
        done = subprocess.run([sys.executable, __file__, "--child", path, repeats], env=env, cwd=ROOT,
                              capture_output=True, text=True, check=True)
        times[n] = json.loads(done.stdout.strip().splitlines()[-1])
    for part in times[1]:
        t1, t2 = times[1][part], times[2][part]
        print(f"{part:<24} 1 thread {1e3 * t1:9.1f} ms   2 threads {1e3 * t2:9.1f} ms   "
              f"ratio 2/1 threads {t2 / t1:5.2f}x")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        child(sys.argv[2], int(sys.argv[3]))
    else:
        main(*sys.argv[1:])
