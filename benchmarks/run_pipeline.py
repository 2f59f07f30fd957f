"""Time of `run` on a case, step by step (flutter.app.report.STEPS), the report and the page size.

    python benchmarks/run_pipeline.py [cases/cropped_delta.toml]

Prints the wall time of each step (indicial coefficients and Figs. 2-4, structure and the
mode-shape figure, flutter sweep and its three figures), of results.json and the two reports, and
the size of report.html with its embedded figures.
"""
import sys
import tempfile
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from flutter.app import report  # noqa: E402
from flutter.app.pipeline import header  # noqa: E402
from flutter.casefile import load_case  # noqa: E402


class Quiet:
    def __init__(self, label):
        pass

    def __call__(self, k, n):
        pass


def main(path="cases/cropped_delta.toml"):
    case = load_case(path)
    with tempfile.TemporaryDirectory() as tmp:
        run = report.Run(case=case, folder=Path(tmp), Progress=Quiet, results=header(case, "run"))
        total = time.perf_counter()
        for step in report.STEPS:
            t = time.perf_counter()
            step(run)
            print(f"{step.__name__:<16} {time.perf_counter() - t:7.2f} s")
        t = time.perf_counter()
        sections = [out for _, section in report.REPORT_SECTIONS if (out := section(run)) is not None]
        text = report._markdown(case, [md for md, _ in sections])
        page = report._html(case, text, run.folder)
        print(f"{'report':<16} {time.perf_counter() - t:7.2f} s  (report.html {len(page) / 1e6:.2f} MB, "
              f"{page.count('data:image/png')} embedded figures)")
        print(f"{'total':<16} {time.perf_counter() - total:7.2f} s  ({case.name})")


if __name__ == "__main__":
    main(*sys.argv[1:])
