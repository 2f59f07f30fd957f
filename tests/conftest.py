"""Shared fixtures: the paper's cropped-delta case, computed once per test session.

Hypothesis profiles: "ci" (loaded when the environment variable CI is set, as the CI runner
does with CI=true) draws the same examples on every run (``derandomize``), so a red run can be
reproduced by running it again, prints the blob that replays a failing example, and has no
per-example deadline (a loaded machine must not turn a slow example into a failure). "dev" is
Hypothesis's default (random examples) for local runs.
"""
import json
import os
from pathlib import Path

# One OpenBLAS thread per test process unless the user chose a count, the application's own policy
# (flutter/app/__init__.py): with one pytest-xdist worker per core, more threads only oversubscribe
# the cores (2 workers x 2 threads: 156 s against 111 s on 2 cores). Set before numpy loads.
if not any(os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS")):
    os.environ["OPENBLAS_NUM_THREADS"] = "1"

import matplotlib  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

matplotlib.use("Agg")

settings.register_profile("ci", derandomize=True, print_blob=True, deadline=None)
settings.register_profile("dev")
settings.load_profile("ci" if os.environ.get("CI") else "dev")

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"

#: Session fixtures so costly that every pytest-xdist worker computing its own copy shows in the
#: suite's time: the tests that use one run on one worker (``--dist loadgroup`` in pyproject's
#: addopts: "load" for every other test). ``bundled_run`` is a whole `run` of the cropped delta. The
#: tests of a module that share a module- or session-scoped fixture of that module are kept
#: together the same way (``_module_fixture_group``).
GROUPED_FIXTURES = ("bundled_run",)


def _module_fixture_group(item):
    """The module's node id when the test uses a module- or session-scoped fixture defined in its
    own module (its tests on one worker compute it once, not once per worker), else None."""
    info = getattr(item, "_fixtureinfo", None)
    module = item.nodeid.split("::", 1)[0]
    for defs in (info.name2fixturedefs.values() if info is not None else ()):
        for fixturedef in defs:
            if fixturedef.scope in ("module", "session") and fixturedef.baseid == module:
                return module
    return None


def pytest_collection_modifyitems(items):
    for item in items:
        names = [name for name in GROUPED_FIXTURES if name in getattr(item, "fixturenames", ())]
        if not names and (module := _module_fixture_group(item)) is not None:
            names = [module]
        for name in names:
            item.add_marker(pytest.mark.xdist_group(name))


@pytest.fixture(scope="session")
def stark_tables():
    """Stark's Tables 1-3 and T values (tests/data, transcribed from the paper)."""
    return json.loads((DATA / "stark_cropped_delta_tables.json").read_text())


@pytest.fixture(scope="session")
def cropped_delta_case():
    from flutter.casefile import load_case

    return load_case(ROOT / "cases" / "cropped_delta.toml")


@pytest.fixture(scope="session")
def cropped_delta_indicial(cropped_delta_case):
    """The paper's run: 24 x 20 grid, 100 steps, six modes of Eq. 27, symmetric."""
    from flutter.app import pipeline

    return pipeline.indicial(cropped_delta_case)


@pytest.fixture(scope="session")
def bundled_run(tmp_path_factory):
    """The README's first command, `flutter-analysis run cases/cropped_delta.toml`, run once per
    session in-process: (exit code, stdout, stderr, output folder). Tests that read what a user
    sees of the bundled case share it instead of each paying the whole run."""
    import contextlib
    import io

    from flutter.app.cli import main

    out = tmp_path_factory.mktemp("bundled_run") / "out"
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(["run", str(ROOT / "cases" / "cropped_delta.toml"), "--out", str(out)])
    return code, stdout.getvalue(), stderr.getvalue(), out


#: Python code importing every module of the project (an optional extra that is not installed is
#: left out): a test process that drops root privileges runs it first, since the CLI imports its
#: parts lazily and a checkout in a folder only root may read (``mktemp -d``) has nothing more to
#: give the unprivileged user.
IMPORT_ALL = ("import importlib, pkgutil; "
              "[importlib.import_module(m.name) for p in ('aero', 'structures', 'flutter') "
              "for m in pkgutil.walk_packages(importlib.import_module(p).__path__, p + '.') "
              "if m.name.rsplit('.', 1)[-1] not in ('__main__', 'nastran_op2', 'dask')]; ")


def write_case(tmp_path, text, name="case.toml"):
    """Write a case file into tmp_path and return its path."""
    path = tmp_path / name
    path.write_text(text)
    return path


def run_cli(args, capsys):
    """Run the CLI in-process: (exit code, stdout, stderr)."""
    from flutter.app.cli import main

    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err
