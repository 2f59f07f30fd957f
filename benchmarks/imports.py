"""Import time of the CLI against the third-party modules it could pull in, in fresh interpreters.

    python benchmarks/imports.py [repeats]

Each measurement is a new ``python`` process (nothing cached in ``sys.modules``), repeated and the
best kept (the machine is shared). Printed:

* the floor: ``python -c pass`` (interpreter start-up, site);
* the peers: ``import numpy`` and the heavy modules the package could load at import
  (scipy.linalg, scipy.optimize, scipy.special, control, mpmath, matplotlib.pyplot), each alone;
* the project: ``import flutter.app`` (``-X importtime``: its cumulative import time) and the wall
  time of ``python -m flutter --help``, with its share over the floor and its ratio to numpy;
* which of the heavy modules ``--help`` and ``import flutter.app`` loaded (none is the goal: the
  package inits export their names lazily, scipy is imported by the functions that use it).
"""
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("scipy.linalg", "scipy.optimize", "scipy.special", "control", "mpmath", "matplotlib.pyplot")
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1"}


def wall(args, repeats):
    """Best wall time [s] of ``python *args`` in a fresh process."""
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        subprocess.run([sys.executable, *args], cwd=ROOT, env=ENV, capture_output=True, check=True)
        best = min(best, time.perf_counter() - t)
    return best


def importtime(module, repeats):
    """Best cumulative ``-X importtime`` of ``module`` [s] and the heavy modules it loaded."""
    best, loaded = float("inf"), ()
    code = f"import sys, {module}; print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    for _ in range(repeats):
        done = subprocess.run([sys.executable, "-X", "importtime", "-c", code], cwd=ROOT, env=ENV,
                              capture_output=True, text=True, check=True)
        rows = [line.split("|") for line in done.stderr.splitlines() if line.startswith("import time:")]
        top = module.split(".")[0]   # its top-level rows: the package, then the module [us]
        total = sum(int(r[1]) for r in rows if r[2].strip().split(".")[0] == top and not r[2].startswith("  "))
        best, loaded = min(best, total * 1e-6), done.stdout.split()
    return best, loaded


def help_loads():
    code = ("import runpy, sys\nsys.argv = ['flutter', '--help']\ntry:\n    runpy.run_module('flutter', "
            "run_name='__main__')\nexcept SystemExit:\n    pass\n"
            f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=ENV, capture_output=True, text=True)
    return done.stderr.split()


def main(argv):
    repeats = int(argv[1]) if len(argv) > 1 else 5
    floor = wall(["-c", "pass"], repeats)
    print(f"floor: python -c pass                 {floor:7.3f} s")
    numpy_s = importtime("numpy", repeats)[0]
    print(f"peer:  import numpy                   {numpy_s:7.3f} s (-X importtime)")
    for m in HEAVY:
        try:
            print(f"peer:  import {m:<24s} {importtime(m, repeats)[0]:7.3f} s (-X importtime)")
        except subprocess.CalledProcessError:
            print(f"peer:  import {m:<24s}     not installed")
    app_s, app_loaded = importtime("flutter.app", repeats)
    print(f"project: import flutter.app           {app_s:7.3f} s (-X importtime), {app_s / numpy_s:.2f}x numpy;"
          f" heavy modules loaded: {', '.join(app_loaded) or 'none'}")
    help_s = wall(["-m", "flutter", "--help"], repeats)
    print(f"project: python -m flutter --help     {help_s:7.3f} s wall, {help_s / floor:.2f}x the floor, "
          f"{(help_s - floor) / help_s:.0%} of it above the floor; heavy modules loaded: "
          f"{', '.join(help_loads()) or 'none'}")


if __name__ == "__main__":
    main(sys.argv)
