"""The resource estimate (flutter.app.budget, docs/limits.md) against measured runs.

For each step and a few sizes: the estimated peak memory and time next to the measured peak of
the Python-level allocations (tracemalloc, which numpy reports to) and the wall time. A ratio
estimate/measured above 1 is on the safe side. Run: ``python benchmarks/budget.py [--quick]``.
"""
from __future__ import annotations

import argparse
import sys
import time
import tracemalloc
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from flutter.app import budget, pipeline  # noqa: E402
from flutter.casefile import load_case  # noqa: E402
from flutter.casefile.loader import parse_case  # noqa: E402


def measure(fn):
    """(peak traced bytes, seconds) of ``fn()``: the time of a run without tracing (tracemalloc
    slows interpreter-heavy loops many times), the memory of a second, traced run."""
    start = time.perf_counter()
    fn()
    seconds = time.perf_counter() - start
    tracemalloc.start()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak, seconds


def row(label, parts, peak, seconds):
    est_mem = sum(p.memory_bytes for p in parts)
    est_s = sum(p.seconds for p in parts)
    print(f"{label:44s} memory {est_mem / 1e6:9.1f} MB est / {peak / 1e6:9.1f} MB measured ({est_mem / max(peak, 1):5.2f})"
          f"   time {est_s:8.2f} s est / {seconds:8.2f} s measured ({est_s / max(seconds, 1e-9):5.2f})", flush=True)


def indicial_rows(sizes):
    delta = load_case(ROOT / "cases" / "cropped_delta.toml")
    for i_s, j_s, steps in sizes:
        case = replace(delta, grid=replace(delta.grid, i_s=i_s, j_s=j_s, steps=steps, rule="trailing_edge"))
        peak, seconds = measure(lambda: pipeline.indicial(case))
        row(f"indicial {i_s} x {j_s}, {steps} steps ({case.make_grid().n_elements} el.)",
            budget.indicial_parts(case), peak, seconds)


def _with(text: str, old: str, new: str, file: str):
    import tomllib

    assert old in text, old
    return parse_case(tomllib.loads(text.replace(old, new, 1)), file)


def structure_rows(elements, points):
    goland = (ROOT / "cases" / "goland.toml").read_text()
    for n in elements:
        case = _with(goland, "elements = 20", f"elements = {n}", "goland")
        peak, seconds = measure(lambda: pipeline.modal_model(case))
        row(f"beam, {n} elements", budget.structure_parts(case), peak, seconds)
    delta = (ROOT / "cases" / "cropped_delta.toml").read_text()
    for q in points:
        case = _with(delta, "poisson_ratio = 0.3", f"poisson_ratio = 0.3\nquadrature_points = {q}", "delta")
        peak, seconds = measure(lambda: pipeline.modal_model(case))
        row(f"plate, {q} quadrature points", budget.structure_parts(case), peak, seconds)


def fe_rows(nodes):
    """fe_modes: one surface spline on N scattered nodes of cases/fe_wing (its 12 x 10 grid made
    24 x 20), fitted and evaluated (values and slopes of 5 modes) on the elements."""
    import tempfile

    import numpy as np

    from aero.modes import evaluate
    from structures.fe_modes import write_modal_file

    text = (ROOT / "cases" / "fe_wing" / "fe_wing.toml").read_text()
    text = text[: text.index("[[structure.splines]]")] + text[text.index("[flight]"):]
    text = text.replace("i_s = 12\nj_s = 10", "i_s = 24\nj_s = 20")
    folder = Path(tempfile.mkdtemp())
    rng = np.random.default_rng(0)
    for n in nodes:
        xyz = np.column_stack([rng.uniform(0, 2, n), rng.uniform(0, 1.4, n), np.zeros(n)])
        shapes = np.zeros((5, n, 3))
        for k in range(5):
            shapes[k, :, 2] = np.cos((k + 1) * xyz[:, 0]) * (1 + xyz[:, 1] ** 2)
        write_modal_file(folder / f"n{n}.npz", units="SI", node_ids=np.arange(n) + 1, node_xyz=xyz, shapes=shapes,
                         frequencies_hz=np.arange(1.0, 6.0), generalized_mass=np.ones(5))
        case = _with(text.replace('file = "fe_wing_modes.csv"', f'file = "{folder / f"n{n}.npz"}"'), "steps = 60",
                     "steps = 60", str(folder / "case.toml"))

        def work(case=case):
            model = case.sections["structure"].model
            object.__setattr__(model, "__dict__", {k: v for k, v in model.__dict__.items() if k != "_modal_model"})
            grid = case.make_grid()
            for mode in model.modal_model().shapes:
                evaluate(mode, grid)
                mode.slope(grid.X, grid.Y / grid.planform.semispan)

        peak, seconds = measure(work)
        row(f"fe_modes, {n} nodes, 24 x 20 grid", budget.structure_parts(case), peak, seconds)


def flutter_rows(settings):
    section = (ROOT / "cases" / "typical_section.toml").read_text()
    for label, extra, n_speeds in settings:
        text = section.replace("n_speeds = 80", f"n_speeds = {n_speeds}") + extra
        import tomllib

        case = parse_case(tomllib.loads(text), "section")
        peak, seconds = measure(lambda: pipeline.flutter(case))
        row(f"typical section, {label}, {n_speeds} speeds", budget.flutter_parts(case), peak, seconds)
    delta = load_case(ROOT / "cases" / "cropped_delta.toml")
    small = replace(delta, grid=replace(delta.grid, i_s=12, j_s=10, steps=50))
    indicial = pipeline.indicial(small)
    peak, seconds = measure(lambda: pipeline.flutter(small, indicial_result=indicial))
    row("cropped delta (5 modes), nonlinear, 79 speeds", budget.flutter_parts(small), peak, seconds)


def oscillating_rows(sizes):
    import numpy as np

    from aero.oscillating import oscillating_transfer

    delta = load_case(ROOT / "cases" / "cropped_delta.toml")
    for i_s, j_s, n_p in sizes:
        case = replace(delta, grid=replace(delta.grid, i_s=i_s, j_s=j_s, rule="trailing_edge"))
        grid, modes = case.make_grid(), pipeline.aero_modes(case)
        peak, seconds = measure(lambda: oscillating_transfer(grid, modes, 1j * np.linspace(0.0, 2.0, n_p), 1))
        row(f"oscillating {i_s} x {j_s}, {n_p} frequencies", budget.oscillating_parts(case, n_p), peak, seconds)


def response_rows(settings):
    import tomllib

    from flutter.app.responses import response

    section = (ROOT / "cases" / "typical_section.toml").read_text()
    for method, n_times in settings:
        text = section.replace("n_times = 501", f"n_times = {n_times}").replace(
            'method = "residues_contour"', f'method = "{method}"')
        case = parse_case(tomllib.loads(text), "section")
        peak, seconds = measure(lambda: response(case))
        row(f"response, {method}, {n_times} times", budget.response_parts(case), peak, seconds)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="smaller sizes only")
    args = parser.parse_args(argv)
    sizes = [(24, 20, 100), (48, 40, 100), (24, 20, 800)] if args.quick else \
        [(24, 20, 100), (48, 40, 100), (64, 50, 100), (24, 20, 800), (96, 80, 400)]
    indicial_rows(sizes)
    oscillating_rows([(24, 20, 21), (48, 40, 60)] if args.quick else [(24, 20, 21), (48, 40, 60), (64, 50, 25)])
    response_rows([("residues_contour", 501), ("residues_contour", 1000), ("residues_contour", 20000), ("time_marching", 20000),
                   ("bromwich", 501), ("bromwich", 5000 if args.quick else 20000)])
    structure_rows([20, 400] if args.quick else [20, 400, 1000], [16, 64] if args.quick else [16, 64, 200])
    fe_rows([500, 2000] if args.quick else [500, 2000, 4000])
    flutter_rows([("nonlinear, 128 nodes", "", 80), ("nonlinear, 512 nodes", "\n[flutter]\nn_nodes = 512\n", 80),
                  ("nonlinear, 128 nodes", "", 400), ("k-method, 400 k", '\n[flutter]\nmethod = "k"\n', 80),
                  ("k-method, 20000 k", '\n[flutter]\nmethod = "k"\nn_k = 20000\n', 80),
                  ("p-k", '\n[flutter]\nmethod = "pk"\n', 400)])


if __name__ == "__main__":
    main()
