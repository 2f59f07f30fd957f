"""A 20-variant structural study of Goland's wing (studies/goland_stiffness.toml) three ways.

    python benchmarks/study.py [--workers N] [--runs N]

Rows (all measured in this run, printed as ratios; docs/studies.md):

1. the study on ``--workers`` processes (default 2) against the same variants one after
   another in this process (``run_study(workers=1)``), with the CPU seconds each used: their
   ratio to the wall time is the number of cores the (shared) machine gave each;
2. the study against separate ``python -m flutter run`` commands, one per variant (``--runs``
   of them, default all 20; fewer are timed and scaled to 20, which the row says);
3. the flutter points of the study against those of the separate runs' results.json (largest
   relative difference; the acceptance is 1e-9);
4. reuse: one variant with A(p) from the cache against the same variant computing it, and a
   variant of the study against one `run` (the per-variant gain);
5. the same on Stark's cropped delta (cases/cropped_delta.toml), whose explicit [[modes]] make
   every structural variant share A(p).
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from flutter.app.study import load_study, run_study, worker


def cpu(who) -> float:
    """User + system CPU seconds of this process or of its waited-for children."""
    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


def timed(fn):
    start = time.perf_counter()
    value = fn()
    return time.perf_counter() - start, value


def separate_runs(study, n, folder):
    """``python -m flutter run`` on each of the first n variants' case files -> (seconds, points)."""
    points, seconds = [], 0.0
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    for i, case in enumerate(study.cases[:n]):
        path = folder / f"variant{i}.toml"
        path.write_text(_toml(case.data))
        command = [sys.executable, "-m", "flutter", "run", str(path), "--out", str(folder / f"run{i}")]
        t, done = timed(lambda command=command: subprocess.run(command, check=False, capture_output=True,
                                                               text=True, env=env, cwd=ROOT))
        if done.returncode != 0:
            raise SystemExit(f"run of variant {i} failed: {done.stderr[-500:]}")
        seconds += t
        flutter = json.loads((folder / f"run{i}" / "results.json").read_text())["flutter"]["flutter"]
        points.append({p["density_kg_m3"]: p["speed_m_s"] for p in sorted(flutter, key=lambda p: -p["speed_m_s"])
                       if p["onset"]})
    return seconds, points


def _toml(data, prefix=""):
    """The case data as TOML (tables, arrays of tables, numbers, strings, arrays)."""
    lines, tables = [], []
    for key, value in data.items():
        if isinstance(value, dict) or (isinstance(value, list) and value and all(isinstance(v, dict) for v in value)):
            tables.append((key, value))
        else:
            lines.append(f"{key} = {json.dumps(value)}")
    out = "\n".join(lines) + "\n"
    for key, value in tables:
        name = f"{prefix}{key}"
        if isinstance(value, list):
            for item in value:
                out += f"\n[[{name}]]\n" + _toml(item, f"{name}.")
        else:
            out += f"\n[{name}]\n" + _toml(value, f"{name}.")
    return out


def reuse_row():
    """Row 5 (module docstring)."""
    # Stark's cropped delta: explicit [[modes]], so every structural variant shares A(p)
    from flutter.casefile import load_case

    delta = load_case(ROOT / "cases" / "cropped_delta.toml")
    worker._MEMORY.clear()
    t_first, rec = timed(lambda: worker.solve_variant(delta.data, delta.path, None))
    assert rec["aero"] == "computed"
    stiffer = delta.replace("structure.flexural_rigidity_n_m", 2.4e4)
    assert worker.aero_key(stiffer) == worker.aero_key(delta)
    t_shared, rec = timed(lambda: worker.solve_variant(stiffer.data, stiffer.path, None))
    assert rec["aero"] == "memory"
    print(f"5. cropped delta (24 x 20 grid, explicit modes): a variant computing A(p) {t_first:.2f} s, a "
          f"structural variant sharing it (plate D + 20 %) {t_shared:.2f} s: {t_first / t_shared:.2f}x per variant")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--reuse-only", action="store_true", help="only row 5 (the A(p) sharing)")
    args = parser.parse_args()
    if args.reuse_only:
        reuse_row()
        return
    study = load_study(ROOT / "studies" / "goland_stiffness.toml")
    n = len(study.cases)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cpu_self = cpu(resource.RUSAGE_SELF)
        t_serial, serial = timed(lambda: run_study(study, workers=1, out=tmp / "serial"))
        cpu_serial = cpu(resource.RUSAGE_SELF) - cpu_self
        cpu_children = cpu(resource.RUSAGE_CHILDREN)
        t_pool, pool = timed(lambda: run_study(study, workers=args.workers, out=tmp / "pool"))
        cpu_pool = cpu(resource.RUSAGE_CHILDREN) - cpu_children
        assert pool.table == serial.table, "the pool and the serial study differ"
        print(f"1. study of {n} variants: {args.workers} workers {t_pool:.1f} s, one after another "
              f"{t_serial:.1f} s: {t_serial / t_pool:.2f}x (acceptance >= 1.7x on 2 idle cores); CPU seconds "
              f"{cpu_serial:.1f} serial, {cpu_pool:.1f} in the workers: the machine gave the serial run "
              f"{cpu_serial / t_serial:.2f} and the pool {cpu_pool / t_pool:.2f} cores; with {args.workers} "
              f"free cores, CPU seconds serial / (pool / workers) = "
              f"{cpu_serial / (cpu_pool / args.workers):.2f}x (an estimate from the CPU seconds)")
        runs = min(args.runs, n)
        t_runs, points = separate_runs(study, runs, tmp)
        scaled = t_runs * n / runs
        note = "" if runs == n else f" ({runs} timed, scaled to {n})"
        print(f"2. {n} separate `python -m flutter run`: {scaled:.1f} s{note}; the study on {args.workers} "
              f"workers {t_pool:.1f} s: {scaled / t_pool:.2f}x (acceptance >= 5x)")
        worst = 0.0
        for i, ref in enumerate(points):
            for row in (r for r in pool.table if r["variant"] == i):
                v = ref[row["density_kg_m3"]]
                worst = max(worst, abs(row["flutter_speed_m_s"] - v) / v)
        print(f"3. flutter speeds of the study against the {runs} separate runs: max relative difference "
              f"{worst:.2e} (acceptance 1e-9)")
        case = study.cases[0]
        worker._MEMORY.clear()
        t_compute, _ = timed(lambda: worker.solve_variant(case.data, case.path, None))
        t_cached, rec = timed(lambda: worker.solve_variant(case.data, case.path, None))
        assert rec["aero"] == "memory"
        per_run = t_runs / runs
        print(f"4. one variant: {t_compute:.2f} s computing A(p), {t_cached:.2f} s with A(p) from the cache "
              f"({t_compute / t_cached:.2f}x); one `run` {per_run:.2f} s, a study variant on "
              f"{args.workers} workers {t_pool / n:.2f} s wall ({per_run / (t_pool / n):.1f}x per variant)")
        reuse_row()
    load = os.getloadavg()
    print(f"load average during the run: {load[0]:.2f} (1 min), {load[1]:.2f} (5 min) on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
