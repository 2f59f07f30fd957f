"""Time of `run` on a case, step by step (flutter.app.report.STEPS), the report and the page size.

    python benchmarks/run_pipeline.py [cases/cropped_delta.toml] [--compare-figures]

Prints the wall time of each step (indicial coefficients and Figs. 2-4, structure and the
mode-shape figure, flutter sweep and its three figures, approximations, responses) with the part
spent saving figures (``flutter.app.output.save_figure``), of results.json and the two reports, and the size of
report.html with its embedded figures. ``--compare-figures`` runs the pipeline a second time with
the former ``save_figure`` (``bbox_inches="tight"``, no layout engine) and prints both
figure-saving times and their ratio.
"""
import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from flutter.app import approximations, output, report, report_flutter, report_response  # noqa: E402
from flutter.app.pipeline import header  # noqa: E402
from flutter.casefile import load_case  # noqa: E402

SAVING = {"s": 0.0, "n": 0}
MODULES = (output, report, approximations, report_flutter, report_response)   # those calling save_figure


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


def run_once(case, label):
    SAVING.update(s=0.0, n=0)
    with tempfile.TemporaryDirectory() as tmp:
        run = report.Run(case=case, folder=Path(tmp), Progress=Quiet, results=header(case, "run"))
        total = time.perf_counter()
        for step in report.STEPS:
            t, s0 = time.perf_counter(), SAVING["s"]
            step(run)
            print(f"{step.__name__:<20} {time.perf_counter() - t:7.2f} s  (saving figures {SAVING['s'] - s0:5.2f} s)")
        t = time.perf_counter()
        sections = [out for _, section in report.REPORT_SECTIONS if (out := section(run)) is not None]
        text = report._markdown(case, [md for md, _ in sections])
        page = report._html(case, text, run.folder)
        print(f"{'report':<20} {time.perf_counter() - t:7.2f} s  (report.html {len(page) / 1e6:.2f} MB, "
              f"{page.count('data:image/png')} embedded figures)")
        elapsed = time.perf_counter() - total
        print(f"{'total':<20} {elapsed:7.2f} s  ({case.name}, {label}): saving {SAVING['n']} figures "
              f"{SAVING['s']:.2f} s = {100 * SAVING['s'] / elapsed:.0f} % of the run")
    return SAVING["s"], elapsed


def main(*argv):
    paths = [a for a in argv if not a.startswith("--")] or ["cases/cropped_delta.toml"]
    case = load_case(paths[0])
    with tempfile.TemporaryDirectory() as tmp:   # warm up: fonts and the first draw are not counted
        fig, ax = plt.subplots()
        ax.set_title("warm-up")
        output.save_figure(fig, Path(tmp) / "w.png")
    current = output.save_figure
    _use(current)
    if "--compare-figures" not in argv:
        run_once(case, "constrained layout, one canvas draw")
        return
    _use(_tight_save_figure)
    before, t_before = run_once(case, 'former bbox_inches="tight"')
    _use(current)
    after, t_after = run_once(case, "constrained layout, one canvas draw")
    print(f"saving figures: before {before:.2f} s, after {after:.2f} s, ratio before/after {before / after:.2f}x; "
          f"run {t_before:.2f} s -> {t_after:.2f} s ({t_before / t_after:.2f}x)")


if __name__ == "__main__":
    main(*sys.argv[1:])
