"""Studies (flutter.app.study, docs/studies.md): the study file, the variants against separate
runs, resume after a kill, the A(p) cache, failed variants, Dask, the CLI and the outputs.

The cases are Goland's wing (cases/goland.toml) on a coarse grid (6 x 10 elements, 13 speeds)
so that one variant takes about a second."""
import json
import shutil
from pathlib import Path

import pytest

from flutter.app import flutter as flutter_of
from flutter.app.cli import main
from flutter.app.study import load_study, run_study, worker
from flutter.casefile import CaseError
from tests.conftest import ROOT

COARSE = """
[set]
"grid.i_s" = 6
"grid.j_s" = 10
"flight.n_speeds" = 13
"""
STIFFNESS = [0.8e6, 0.987e6, 1.2e6]


def write_study(folder: Path, body: str, head: str = "", name: str = "s.toml") -> Path:
    base = (ROOT / "cases" / "goland.toml").as_posix()
    path = folder / name
    path.write_text(f'[study]\nbase = "{base}"\n{head}\n{COARSE}\n{body}\n')
    return path


VARY = f"""
[[vary]]
key = "structure.torsion_stiffness_n_m2"
values = {STIFFNESS}
"""


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """The CLI on a 3-variant study with 2 worker processes: (study file, folder, exit code, out, err)."""
    tmp = tmp_path_factory.mktemp("study")
    path = write_study(tmp, VARY, 'name = "gj"')
    folder = tmp / "out"
    import contextlib
    import io

    from flutter.app import cli

    class Immediate(cli.Progress):   # progress lines of short runs too (the threshold is 1 s)
        def __init__(self, label, stream=None, min_seconds=0.0):
            super().__init__(label, stream, min_seconds=0.0)

    out, err = io.StringIO(), io.StringIO()
    saved, cli.Progress = cli.Progress, Immediate
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(["study", str(path), "-o", str(folder), "--workers", "2"])
    finally:
        cli.Progress = saved
    return path, folder, code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def result(cli_run):
    """The StudyResult of the CLI's folder, read back (nothing is computed again)."""
    path, folder, *_ = cli_run
    done = run_study(load_study(path), workers=1, out=folder)
    assert done.computed == () and len(done.reused) == 3
    return done


def test_cli_writes_the_table_figure_and_report(cli_run):
    _path, folder, code, out, err = cli_run
    assert code == 0, err
    assert "3 variants (3 computed, 0 read back), 0 failed" in out
    for name in ("study.csv", "study.json", "report.html", "study_flutter_speed.png"):
        assert (folder / name).is_file(), name
    assert len(list((folder / "variants").glob("*.json"))) == 3
    page = (folder / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 1        # self-contained
    assert "study variants: 3/3" in err                     # the progress line closes
    rows = (folder / "study.csv").read_text().splitlines()
    assert rows[0].split(",")[:5] == ["variant", "hash", "status", "reason", "structure.torsion_stiffness_n_m2"]
    assert len(rows) == 1 + 3 * 2                            # 3 variants x 2 densities


def test_variants_equal_separate_runs(result):
    """Each variant's flutter point equals ``flutter(case)`` run alone (1e-9 relative), whatever
    process pool and A(p) cache computed it."""
    study = result.study
    for i, case in enumerate(study.cases):
        alone = flutter_of(case)
        for row in (r for r in result.table if r["variant"] == i):
            point = alone.first_flutter(row["density_kg_m3"])
            assert row["flutter_speed_m_s"] == pytest.approx(point.speed_m_s, rel=1e-9)
            assert row["flutter_frequency_hz"] == pytest.approx(point.frequency_hz, rel=1e-9)
            assert row["flutter_reduced_frequency"] == pytest.approx(point.reduced_frequency, rel=1e-9)
            assert row["flutter_branch"] == point.branch
    speeds = [r["flutter_speed_m_s"] for r in result.table if r["density_kg_m3"] == 1.225]
    assert speeds == sorted(speeds)          # a stiffer torsion spring flutters later (Goland's trend)


def test_rerun_reads_back_and_recomputes_only_deleted_variants(cli_run, result, tmp_path):
    path, folder, *_ = cli_run
    copy = tmp_path / "out"
    shutil.copytree(folder, copy)
    deleted = result.hashes[1]
    (copy / "variants" / f"{deleted}.json").unlink()
    again = run_study(load_study(path), workers=1, out=copy)
    assert again.computed == (deleted,)
    assert sorted(again.reused) == sorted(set(result.hashes) - {deleted})
    assert again.table == result.table


def test_killed_study_resumes_with_the_unfinished_variants(cli_run, result, tmp_path):
    """A study interrupted after its first variant keeps that record; the rerun computes the rest."""
    path, folder, *_ = cli_run
    copy = tmp_path / "out"
    copy.mkdir()
    shutil.copytree(folder / "cache", copy / "cache")

    def kill(k, n):
        if k == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(load_study(path), workers=1, out=copy, progress=kill)
    kept = {p.stem for p in (copy / "variants").glob("*.json")}
    assert len(kept) == 1
    again = run_study(load_study(path), workers=1, out=copy)
    assert set(again.reused) == kept and len(again.computed) == 2 and not kept & set(again.computed)
    assert again.table == result.table


def test_cli_rerun_says_what_it_read_back(cli_run, tmp_path):
    path, folder, *_ = cli_run
    copy = tmp_path / "out"
    shutil.copytree(folder, copy)
    code = main(["study", str(path), "-o", str(copy), "--workers", "1"])
    assert code == 0
    assert json.loads((copy / "study.json").read_text())["reused"] == 3


def test_variant_hash_is_the_content_not_the_index(result):
    study = result.study
    assert len(set(result.hashes)) == 3
    same = study.cases[1].replace("structure.torsion_stiffness_n_m2", 0.987e6)   # same value again
    assert worker.variant_hash(same) == result.hashes[1]
    other = study.cases[1].replace("flight.n_speeds", 14)
    assert worker.variant_hash(other) != result.hashes[1]


def test_aero_is_computed_once_for_variants_that_share_it(result, tmp_path):
    """Variants that change only flight or damping keys share A(p): one computation, then memory,
    then the disk cache in a process that has not seen it (its memory cleared)."""
    base = result.study.cases[1]
    cases = [base.replace("flight.densities_kg_m3", [rho]) for rho in (0.9, 1.1)]
    assert worker.aero_key(cases[0]) == worker.aero_key(cases[1]) == worker.aero_key(base)
    assert worker.aero_key(result.study.cases[0]) != worker.aero_key(base)   # GJ changes the beam's modes
    worker._MEMORY.clear()
    before = worker.COMPUTED["aero"]
    assert worker.aero_for(cases[0], tmp_path)[0] == "computed"
    assert worker.aero_for(cases[1], tmp_path)[0] == "memory"
    worker._MEMORY.clear()
    source, model = worker.aero_for(cases[1], tmp_path)
    assert source == "disk" and worker.COMPUTED["aero"] == before + 1
    import numpy as np

    fresh = worker._compute(cases[1])
    for s in (0.3j, 0.1 + 1.0j):
        assert np.array_equal(model.A(s), fresh.A(s))    # the cached A(p) is the same model


@pytest.fixture
def no_dask_thread_left():
    """Dask's offload thread (``distributed.utils._offload_executor``, started on first use and
    kept for the process) would stay in this pytest-xdist worker after the test and make
    ``flutter.app.parallel.enabled()`` false for every later test there (a fork copies one
    thread): a fresh executor, which starts its thread only when used, replaces it after the test."""
    yield
    from concurrent.futures import ThreadPoolExecutor

    import distributed.utils

    old = distributed.utils._offload_executor
    distributed.utils._offload_executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="Dask-Offload")
    old.shutdown(wait=True)


@pytest.mark.usefixtures("no_dask_thread_left")
def test_dask_cluster_gives_the_same_table(result):
    distributed = pytest.importorskip("distributed")
    study = result.study
    two = [study.cases[0], study.cases[2]]
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None) as client:
        on_dask = run_study(two, scheduler=client)
    local = {r["hash"]: r for r in result.table}
    for row in on_dask.table:
        ref = [r for r in result.table if r["hash"] == row["hash"] and r["density_kg_m3"] == row["density_kg_m3"]]
        assert local and len(ref) == 1
        for column in ("flutter_speed_m_s", "flutter_frequency_hz", "flutter_reduced_frequency"):
            assert row[column] == pytest.approx(ref[0][column], rel=1e-12, abs=0)


def test_failed_variants_are_recorded_and_the_others_go_on(tmp_path):
    """Random samples outside a field's range are failed variants with their reason; a variant
    whose analysis raises is recorded as failed by the worker."""
    path = write_study(tmp_path, """
[[vary]]
key = "structure.torsion_stiffness_n_m2"
distribution = "normal"
mean = 0.987e6
std = 0.9e6
""", "samples = 4\nseed = 3")
    study = load_study(path)
    assert study.invalid, "seed 3 draws a negative GJ"
    assert study.assignments == load_study(path).assignments          # reproducible with the seed
    reason = next(iter(study.invalid.values()))
    assert "torsion_stiffness_n_m2" in reason and "\n" not in reason
    bad = dict(study.base.data, structure=dict(study.base.data["structure"], elements=0))
    record = worker.solve_variant(bad, "bad.toml")
    assert record["status"] == "failed" and "elements" in record["reason"] and "\n" not in record["reason"]


def test_samples_that_are_all_invalid_run_as_failed_variants(tmp_path):
    path = write_study(tmp_path, """
[[vary]]
key = "flight.densities_kg_m3"
distribution = "uniform"
low = -1.0
high = 1.2
""", "samples = 3\nseed = 0")
    study = load_study(path)
    # densities_kg_m3 takes an array: every sample is a number, so every variant fails validation
    assert len(study.invalid) == 3
    done = run_study(study, workers=1)
    assert [r["status"] for r in done.table] == ["failed"] * 3
    assert done.computed == () and "densities_kg_m3" in done.failed[0][1]


def test_plots_of_one_and_two_keys(result):
    _fig, ax = result.plot()
    assert result.plot_kind() == "line" and len(ax.lines) == 2      # one line per density
    with pytest.raises(ValueError, match="two varied keys"):
        result.plot("map")


def test_grid_zip_and_range(tmp_path):
    path = write_study(tmp_path, """
[[vary]]
key = "structure.torsion_stiffness_n_m2"
range = [0.8e6, 1.2e6, 3]
[[vary]]
key = "grid.i_s"
range = [6, 8, 2]
""")
    study = load_study(path)
    assert len(study.cases) == 6 and study.assignments[1] == (("structure.torsion_stiffness_n_m2", 0.8e6),
                                                              ("grid.i_s", 8))
    zipped = write_study(tmp_path, """
[[vary]]
key = "structure.torsion_stiffness_n_m2"
values = [0.8e6, 1.2e6]
[[vary]]
key = "structure.bending_stiffness_n_m2"
values = [9e6, 1e7]
""", 'combine = "zip"', name="z.toml")
    assert len(load_study(zipped).cases) == 2


@pytest.mark.parametrize("body, head, words", [
    ('[[vary]]\nkey = "structure.torsion_stifness_n_m2"\nvalues = [1e6]', "",
     ["torsion_stifness_n_m2", "did you mean `torsion_stiffness_n_m2`"]),
    ('[[vary]]\nkey = "structure.torsion_stiffness_n_m2"\nvalues = [1e6, -5.0]', "",
     ["variant 1", "torsion_stiffness_n_m2", "-5"]),
    ('[[vary]]\nkey = "structure.torsion_stiffness_n_m2"\nrange = [1e6, 2e6]', "", ["`vary[0].range`", "[start, stop, n]"]),
    ('[[vary]]\nkey = "structure.torsion_stiffness_n_m2"\ndistribution = "normal"\nmean = 1e6\nstd = 1e5', "",
     ["`study.samples` is required"]),
    ('[[vary]]\nkey = "structure.torsion_stiffness_n_m2"\nvalues = [1e6]\nrange = [1, 2, 3]', "",
     ["`vary[0].values`", "exactly one"]),
    ("", "", ["`vary` is required"]),
    # a repeated variant was computed again and counted twice in the summary ("2 of 2 variants flutter")
    ('[[vary]]\nkey = "structure.torsion_stiffness_n_m2"\nvalues = [1e6, 9e5, 1000000]', "",
     ["`vary[0].values` must not repeat a value, got [1000000.0, 900000.0, 1000000]"]),
    ('[[vary]]\nkey = "structure.torsion_stiffness_n_m2"\nrange = [1e6, 1e6, 3]', "",
     ["`vary[0].range` start and stop must differ"]),
    (('[[vary]]\nkey = "structure.torsion_stiffness_n_m2"\nvalues = [1e6, 1e6]\n[[vary]]\nkey = "flight.n_speeds"\n'
      'values = [5, 5]'), 'combine = "zip"', ['`study.combine` = "zip" must not repeat a variant']),
    ('[[vary]]\nkey = "structure.torsion_stiffness_n_m2"\nvalues = [1e6]', "combin = \"zip\"",
     ["`study.combin`", "did you mean `combine`"]),
])
def test_bad_study_files_name_the_file_field_and_rule(tmp_path, capsys, body, head, words):
    path = write_study(tmp_path, body, head)
    with pytest.raises(CaseError) as info:
        load_study(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    for word in words:
        assert word in message
    out = tmp_path / "out"
    assert main(["study", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0]
    assert not out.exists()                                  # nothing written


def test_bad_base_case_and_scheduler_are_boundary_errors(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text('[study]\nbase = "missing.toml"\n[[vary]]\nkey = "flight.n_speeds"\nvalues = [5]\n')
    assert main(["study", str(path)]) == 2
    assert "`study.base` = 'missing.toml'" in capsys.readouterr().err
    good = write_study(tmp_path, VARY, name="g.toml")
    assert main(["study", str(good), "-o", str(tmp_path / "o"), "--workers", "2", "--scheduler", "x:1"]) == 2
    assert "exclude each other" in capsys.readouterr().err


def test_bundled_study_has_twenty_valid_variants():
    study = load_study(ROOT / "studies" / "goland_stiffness.toml")
    assert len(study.cases) == 20 and not study.invalid
    values = [dict(a)["structure.torsion_stiffness_n_m2"] for a in study.assignments]
    assert values[0] == pytest.approx(0.7 * 0.987e6) and values[-1] == pytest.approx(1.3 * 0.987e6)


def test_solver_failure_is_recorded_and_stored(tmp_path):
    """`flutter.k_min` = 100 passes the case's validation but the k method refuses it when it
    runs (above the default k_max): that variant fails with its reason, the other computes."""
    path = write_study(tmp_path, """
"flutter.method" = "k"
[[vary]]
key = "flutter.k_min"
values = [0.05, 100.0]
""")
    done = run_study(load_study(path), workers=1, out=tmp_path / "out")
    status = [r["status"] for r in done.records]
    assert status == ["ok", "failed"]
    assert "k_min" in done.records[1]["reason"] and "\n" not in done.records[1]["reason"]
    assert done.failed == [(1, done.records[1]["reason"])]
    again = run_study(load_study(path), workers=1, out=tmp_path / "out")
    assert again.computed == () and again.records == done.records     # the failure is stored too


def _fabricated(study, speed):
    """A StudyResult with made-up records (no analysis): speed(i, assignment) at each density."""
    from flutter.app.study import StudyResult

    records = tuple({"status": "ok", "reason": "", "rows": [
        {"density_kg_m3": rho, "flutter_speed_m_s": speed(i, dict(a)), "flutter_frequency_hz": 10.0,
         "flutter_reduced_frequency": 0.3, "flutter_branch": "torsion_1", "flutter_mode": "mode 2",
         "divergence_speed_m_s": None, "divergence_branch": None} for rho in (1.02, 1.225)]}
        for i, a in enumerate(study.assignments))
    return StudyResult(study=study, hashes=tuple(f"h{i}" for i in range(len(records))), records=records)


def test_colour_map_of_two_keys_and_report(tmp_path):
    import numpy as np

    from flutter.app.study.report import write_outputs

    path = write_study(tmp_path, """
[[vary]]
key = "structure.torsion_stiffness_n_m2"
values = [0.8e6, 1.0e6, 1.2e6]
[[vary]]
key = "structure.bending_stiffness_n_m2"
values = [9e6, 1e7]
""")
    result = _fabricated(load_study(path), lambda i, a: a["structure.torsion_stiffness_n_m2"] / 1e4
                         + a["structure.bending_stiffness_n_m2"] / 1e6)
    assert result.plot_kind() == "map"
    _fig, axes = result.plot()
    mesh = axes[0].collections[0]
    z = np.asarray(mesh.get_array()).reshape(2, 3)          # rows: EI, columns: GJ
    assert np.allclose(z, [[89.0, 109.0, 129.0], [90.0, 110.0, 130.0]])
    names = write_outputs(result, tmp_path / "out")
    assert "study_flutter_map.png" in names
    assert (tmp_path / "out" / "report.html").read_text().count("data:image/png;base64,") == 1


def test_histogram_marks_the_quantiles(tmp_path):
    import numpy as np

    path = write_study(tmp_path, """
[[vary]]
key = "structure.torsion_stiffness_n_m2"
distribution = "uniform"
low = 0.8e6
high = 1.2e6
""", "samples = 40\nseed = 1")
    study = load_study(path)
    assert not study.invalid and len(study.cases) == 40
    gj = np.array([dict(a)["structure.torsion_stiffness_n_m2"] for a in study.assignments])
    assert gj.min() >= 0.8e6 and gj.max() <= 1.2e6
    result = _fabricated(study, lambda i, a: a["structure.torsion_stiffness_n_m2"] / 1e4)
    assert result.plot_kind() == "histogram"
    _fig, ax = result.plot()
    marks = sorted(line.get_xdata()[0] for line in ax.lines)
    expected = sorted(np.r_[np.quantile(gj / 1e4, (0.05, 0.5, 0.95))] .tolist() * 2)   # two densities
    assert np.allclose(marks, expected)


@pytest.mark.usefixtures("no_dask_thread_left")
def test_cli_on_a_dask_scheduler_address(cli_run, result, tmp_path):
    distributed = pytest.importorskip("distributed")
    path, folder, *_ = cli_run
    copy = tmp_path / "out"
    shutil.copytree(folder, copy)
    (copy / "variants" / f"{result.hashes[2]}.json").unlink()
    with distributed.LocalCluster(processes=False, n_workers=1, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        code = main(["study", str(path), "-o", str(copy), "--scheduler", cluster.scheduler_address])
    assert code == 0
    payload = json.loads((copy / "study.json").read_text())
    assert payload["computed"] == 1 and payload["reused"] == 2
    assert payload["table"] == json.loads((folder / "study.json").read_text())["table"]


def test_sigterm_mid_study_keeps_finished_variants_and_rerun_computes_the_rest(tmp_path):
    """The CLI on 2 worker processes, sent SIGTERM once its first record is written: exit 143,
    the finished records stay, no worker is left, and the rerun computes only the others. Four
    variants, each computing its own A(p) (GJ changes Goland's mode shapes; about a second each):
    the main process writes a record as a worker hands it over, so when the first appears at most
    the two the workers held can be done, and at least two have not started, whatever the
    machine's speed (eight variants before: the claim does not depend on the count beyond that,
    and the rerun computes 4 - kept instead of 8 - kept)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    path = write_study(tmp_path, """
[[vary]]
key = "structure.torsion_stiffness_n_m2"
range = [0.8e6, 1.2e6, 4]
""", 'name = "gj4"')
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "flutter", "study", str(path), "-o", str(out), "--workers", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    deadline = time.monotonic() + 120
    while not list((out / "variants").glob("*.json")) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    kept = {p.stem for p in (out / "variants").glob("*.json")}
    assert proc.returncode == 143, err
    assert "a rerun computes only the others" in err
    assert 1 <= len(kept) < 4
    again = run_study(load_study(path), workers=1, out=out)
    assert set(again.reused) == kept and len(again.computed) == 4 - len(kept)
    assert set(again.hashes) == kept | set(again.computed)


def test_study_folder_refuses_a_run_folder_and_a_file(tmp_path, capsys):
    path = write_study(tmp_path, VARY)
    run_folder = tmp_path / "run"
    run_folder.mkdir()
    (run_folder / "results.json").write_text("{}")
    assert main(["study", str(path), "-o", str(run_folder)]) == 2
    assert "holds the results of a `run`" in capsys.readouterr().err
    (tmp_path / "file").write_text("")
    assert main(["study", str(path), "-o", str(tmp_path / "file")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a folder" in err[0]


def test_the_variants_together_are_checked_against_the_time_cap(tmp_path, capsys):
    """Each variant passed the estimate alone, so 100 000 variants were taken without a word; the
    variants to compute, shared by the workers, are checked against the time cap too (here a cap
    that holds 1.5 variants: each passes, the three together do not)."""
    from flutter.app import budget

    path = write_study(tmp_path, VARY)
    one = max(budget.totals(budget.check(c, "flutter"))[1] for c in load_study(path).cases)
    hours = f"{1.5 * one / 3600:.6g}"
    out = tmp_path / "out"
    assert main(["study", str(path), "-o", str(out), "--workers", "1", "--max-hours", hours]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "`vary` = 3 variants to compute need about" in err[0], err
    assert "on 1 worker process(es)" in err[0] and str(path) in err[0]
    assert not out.exists()
