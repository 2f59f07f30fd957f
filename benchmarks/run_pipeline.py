"""Time of `run` on a case against the `flutter` command on the same case, and `run` step by step.

    python benchmarks/run_pipeline.py [cases/cropped_delta.toml] [--repeat N] [--steps-only] [--commands-only]
                                      [--compare-figures] [--against CHECKOUT]

1. The commands as a user runs them (``python -m flutter``, a fresh interpreter each, imports
   included), interleaved ``--repeat`` times (default 3): a fixed floor (``FLOOR``: one LU of a
   wing-sized matrix and a pure-Python loop in a fresh interpreter, the machine's speed at that
   moment), ``flutter CASE``, ``run CASE`` (child processes when the machine is not busy,
   flutter.app.parallel.LOAD_PER_CPU), ``run CASE`` with them (``FLUTTER_ANALYSIS_JOBS=2``) and
   serial (``FLUTTER_ANALYSIS_JOBS=1``); with ``--against CHECKOUT`` also ``run CASE`` (jobs) of
   another checkout (``PYTHONPATH=CHECKOUT``, e.g. the main branch: before and after). Prints the
   wall and CPU time (user + system of the process and its children) of each, best and median of
   the repeats, and the rows of the speed targets from the best wall times: run/flutter (target
   <= 1.5), run/floor with run's seconds (target: under 5 s on an idle 2-core machine; the floor
   takes 0.45-0.5 s there) and serial/jobs; and the lower bound of any schedule of run's work on
   the usable cores against the flutter command: the start of ``run`` (imports, the case, the
   resource estimate: ``run`` refused by ``--max-hours 1e-9``, which only the work that needs no
   case, matplotlib's import, could overlap), plus the rest of its serial CPU time divided by the
   number of cores. Ratios are measured in the same run, so the load of a
   shared machine falls on both sides alike.
2. ``run`` step by step in this process (flutter.app.report.STEPS, with the run's garbage-collector
   setting, flutter.app.parallel.quiet_collector), the figures and the background parts
   (flutter.app.report.BACKGROUND) in child processes as ``run`` does them, then serial: the wall
   time of each step (in the concurrent run a step that merges a part started earlier waits only
   for what is left of it), the time spent in ``flutter.app.output.save_figure`` (serial: drawing
   and writing; concurrent: queueing the figure for its step's child), results.json and the
   report (concurrent: with the last step's figures, drawn in this process, and the wait for the
   others), the size of report.html.

``--compare-figures`` adds a serial run with the former ``save_figure`` (``bbox_inches="tight"``,
no layout engine) and prints both figure-saving times and their ratio.
"""
import functools
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import nullcontext
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

from flutter.app import (
    approximations,
    output,
    parallel,
    report,
    report_flutter,
    report_response,
)
from flutter.app.pipeline import header
from flutter.casefile import load_case

print = functools.partial(print, flush=True)   # rows appear as they are measured
SAVING = {"s": 0.0, "n": 0}
MODULES = (output, report, approximations, report_flutter, report_response)   # those calling save_figure


# ----------------------------------------------------------------------------- 1. the commands


#: The floor of the command rows: a fixed amount of dense linear algebra (one LU of a matrix of the
#: bundled conforming grid's size, 1280 panels) and interpreted Python, in a fresh interpreter.
FLOOR = ("import numpy as np, scipy.linalg as la; a = np.random.default_rng(0).standard_normal((1280, 1280)); "
         "[la.lu_factor(a) for _ in range(2)]; sum(i * i for i in range(2_000_000))")


def _command(args, env=None, python_args=("-m", "flutter"), path=ROOT, status=0):
    """(wall s, CPU s) of ``python -m flutter ARGS`` (CPU: user + system of the child and its children),
    which must end with exit status ``status``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, *python_args, *map(str, args)], check=False, cwd=ROOT,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                          env={**os.environ, "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", "1"),
                               "PYTHONPATH": str(path), **(env or {})})
    if done.returncode != status:
        raise SystemExit(f"python -m flutter {' '.join(map(str, args))}: exit status {done.returncode}, not {status}")
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def commands(case_path, repeat, against=None):
    kinds = {"floor": ([], None, ("-c", FLOOR), ROOT),
             # matplotlib's import, the one part of run that needs no case (its start can overlap it)
             "interpreter": ([], None, ("-c", "pass"), ROOT),
             "matplotlib": ([], None, ("-c", "import matplotlib; matplotlib.use('Agg'); import matplotlib.pyplot"), ROOT),
             # run's serial start: imports, the case and its resource estimate (refused: exit status 2)
             "run start": (["run", case_path, "--out", None, "--max-hours", "1e-9"], None, ("-m", "flutter"), ROOT),
             "flutter": (["flutter", case_path], None, ("-m", "flutter"), ROOT),
             "run": (["run", case_path, "--out", None], None, ("-m", "flutter"), ROOT),
             "run jobs": (["run", case_path, "--out", None], {"FLUTTER_ANALYSIS_JOBS": "2"}, ("-m", "flutter"), ROOT),
             "run serial": (["run", case_path, "--out", None], {"FLUTTER_ANALYSIS_JOBS": "1"}, ("-m", "flutter"), ROOT)}
    if against is not None:
        kinds["run against"] = (["run", case_path, "--out", None], {"FLUTTER_ANALYSIS_JOBS": "2"}, ("-m", "flutter"),
                                Path(against).resolve())
    times = {k: [] for k in kinds}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat):
            for name, (args, env, python_args, path) in kinds.items():
                args = [Path(tmp) / f"out{i}" if a is None else a for a in args]
                times[name].append(_command(args, env, python_args, path, status=2 if name == "run start" else 0))
    print(f"commands on {case_path}, {repeat} interleaved repeats (os.cpu_count() = {os.cpu_count()}, "
          f"load average {os.getloadavg()[0]:.1f} at the end):")
    best, best_cpu = {}, {}
    for name, rows in times.items():
        walls, cpus = [w for w, _ in rows], [c for _, c in rows]
        best[name], best_cpu[name] = min(walls), min(cpus)
        label = f"run jobs of {against}" if name == "run against" else name
        print(f"  {label:<11} wall best {min(walls):6.2f} s, median {statistics.median(walls):6.2f} s;"
              f"  CPU best {min(cpus):6.2f} s, median {statistics.median(cpus):6.2f} s")
    print(f"  ratio run / flutter (best walls) {best['run'] / best['flutter']:.2f}x "
          f"(run with jobs {best['run jobs'] / best['flutter']:.2f}x; target <= 1.5x); "
          f"run serial / run with jobs {best['run serial'] / best['run jobs']:.2f}x")
    cpus, start = len(os.sched_getaffinity(0)), best["run start"]
    free = min(start, max(0.0, best_cpu["matplotlib"] - best_cpu["interpreter"]))   # what may run beside the start
    bound = start + (best_cpu["run serial"] - start - free) / cpus
    print(f"  lower bound of run on {cpus} cores: its start {start:.2f} s, beside which only the matplotlib import "
          f"({free:.2f} s) can run, + the rest of its serial CPU ({best_cpu['run serial']:.2f} - {start:.2f} - "
          f"{free:.2f} s) / {cpus} = {bound:.2f} s = {bound / best['flutter']:.2f}x the flutter command: no schedule "
          f"of the same work on {cpus} cores beats it; 1.5x needs a serial CPU of at most "
          f"{start + free + cpus * (1.5 * best['flutter'] - start):.2f} s, with no overhead")
    print(f"  run wall {best['run']:.2f} s = {best['run'] / best['floor']:.2f}x the floor of {best['floor']:.2f} s "
          f"(run with jobs {best['run jobs']:.2f} s = {best['run jobs'] / best['floor']:.2f}x; target under 5 s idle)")
    if against is not None:
        print(f"  run with jobs of {against} / of this checkout {best['run against'] / best['run jobs']:.2f}x "
              f"({best['run against']:.2f} s -> {best['run jobs']:.2f} s; "
              f"{best['run against'] / best['flutter']:.2f}x -> {best['run jobs'] / best['flutter']:.2f}x the flutter command)")
    return best


# ----------------------------------------------------------------------------- 2. step by step


def _timed(save_figure):
    def timed(fig, path):
        t = time.perf_counter()
        try:
            return save_figure(fig, path)
        finally:
            SAVING["s"] += time.perf_counter() - t
            SAVING["n"] += 1
    return timed


def _use(save_figure):
    for m in MODULES:
        m.save_figure = _timed(save_figure)


def _tight_save_figure(fig, path):
    """The former flutter.app.output.save_figure (bbox_inches="tight")."""
    path = Path(path)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


class Quiet:
    def __init__(self, label):
        pass

    def __call__(self, k, n):
        pass


def run_once(case, label, concurrent):
    """The steps, results.json and the report as ``report.run_all`` does them; prints each step."""
    SAVING.update(s=0.0, n=0)
    previous = os.environ.get("FLUTTER_ANALYSIS_JOBS")
    os.environ["FLUTTER_ANALYSIS_JOBS"] = "2" if concurrent else "1"   # also the approximations' own jobs
    try:
        return _run_once(case, label, concurrent)
    finally:
        if previous is None:
            del os.environ["FLUTTER_ANALYSIS_JOBS"]
        else:
            os.environ["FLUTTER_ANALYSIS_JOBS"] = previous


def _run_once(case, label, concurrent):
    with tempfile.TemporaryDirectory() as tmp:
        run = report.Run(case=case, folder=Path(tmp), Progress=Quiet, results=header(case, "run"))
        total = time.perf_counter()
        marks = {"t": time.perf_counter(), "s": 0.0}

        def after(step):
            now = time.perf_counter()
            print(f"  {step.__name__:<20} {now - marks['t']:7.2f} s  (save_figure {SAVING['s'] - marks['s']:5.2f} s)")
            marks.update(t=now, s=SAVING["s"])

        with parallel.quiet_collector(), parallel.Workers() if concurrent else nullcontext() as workers:
            report.run_steps(run, after_step=after)
            t = time.perf_counter()
            if workers is not None:
                workers.draw_pending()
            output.write_json(run.folder / "results.json", run.results)
            sections = [out for _, section in report.REPORT_SECTIONS if (out := section(run)) is not None]
            text = report._markdown(case, [md for md, _ in sections])
            if workers is not None:
                workers.join_figures()
            page = report._html(case, text, run.folder)
            print(f"  {'results and report':<20} {time.perf_counter() - t:7.2f} s  (report.html {len(page) / 1e6:.2f} MB, "
                  f"{page.count('data:image/png')} embedded figures, figures joined)")
        elapsed = time.perf_counter() - total
        print(f"  {'total':<20} {elapsed:7.2f} s  ({case.name}, {label}): save_figure of {SAVING['n']} figures "
              f"{SAVING['s']:.2f} s = {100 * SAVING['s'] / elapsed:.0f} % of the run")
    return SAVING["s"], elapsed


def steps(case_path, compare_figures):
    """The step rows; each run reads the case afresh, so that no run finds the oscillating solves
    of an earlier one (flutter.app.pipeline.oscillating_source keeps them by case object)."""
    def case():
        return load_case(ROOT / case_path)

    with tempfile.TemporaryDirectory() as tmp:   # warm up: fonts and the first draw are not counted
        fig, ax = plt.subplots()
        ax.set_title("warm-up")
        output.save_figure(fig, Path(tmp) / "w.png")
    current = output.save_figure
    _use(current)
    print("run step by step (in-process), serial (the first run here: it pays the first calls' imports):")
    after, t_serial = run_once(case(), "serial, constrained layout, one canvas draw", False)
    print("run step by step (in-process), concurrent (flutter.app.parallel):")
    _, t_conc = run_once(case(), "figures and background parts in child processes", True)
    print(f"  in-process serial / concurrent {t_serial / t_conc:.2f}x")
    if compare_figures:
        _use(_tight_save_figure)
        print("run step by step, serial, the former save_figure:")
        before, t_before = run_once(case(), 'former bbox_inches="tight"', False)
        _use(current)
        print(f"  saving figures: before {before:.2f} s, after {after:.2f} s, ratio before/after {before / after:.2f}x; "
              f"run {t_before:.2f} s -> {t_serial:.2f} s ({t_before / t_serial:.2f}x)")


def main(*argv):
    argv = list(argv)
    options = {}
    for name in ("--repeat", "--against"):
        if name in argv:
            i = argv.index(name)
            options[name] = argv[i + 1]
            del argv[i:i + 2]
    paths = [a for a in argv if not a.startswith("--")]
    repeat = int(options.get("--repeat", 3))
    path = paths[0] if paths else "cases/cropped_delta.toml"
    if "--steps-only" not in argv:
        commands(path, repeat, options.get("--against"))
    if "--commands-only" not in argv:
        steps(path, "--compare-figures" in argv)


if __name__ == "__main__":
    main(*sys.argv[1:])
