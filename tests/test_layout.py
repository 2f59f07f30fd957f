"""The package layout: layers, no import cycles, a standalone flutter.nep, packaging, the README's
Python example, and documentation that cites only this repository."""
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile

import pytest

from tests.conftest import ROOT
from tests.import_graph import cycles, import_graph

PACKAGES = ("aero", "structures", "flutter")


@pytest.fixture(scope="module")
def graph():
    return import_graph(ROOT, PACKAGES)


def test_no_import_cycles(graph):
    found = cycles(graph)
    assert not found, "import cycles: " + "; ".join(" -> ".join(c) for c in found)


def test_cycle_detector_names_a_synthetic_cycle(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("def f():\n    from pkg.c import g\n    return g\n")   # inside a function
    (pkg / "c.py").write_text("import pkg.a\n")
    (pkg / "d.py").write_text("from .a import b\n")                                  # not in the cycle
    assert cycles(import_graph(tmp_path, ["pkg"])) == [["pkg.a", "pkg.b", "pkg.c", "pkg.a"]]
    (pkg / "c.py").write_text("import numpy\n")
    assert cycles(import_graph(tmp_path, ["pkg"])) == []


def _reaches(graph, module):
    seen, todo = set(), [module]
    while todo:
        for w in graph[todo.pop()]:
            if w not in seen:
                seen.add(w)
                todo.append(w)
    return seen


# Each layer imports only those below it (or its own modules): app -> casefile -> the analyses ->
# aero, structures, nep; structures -> aero; aero and nep import no other layer. The package
# facade (flutter/__init__, python -m flutter) may name anything.
RANK = {"aero": 0, "nep": 0, "structures": 1, "analyses": 2, "casefile": 3, "app": 4, "facade": 5}


def layer(module):
    parts = module.split(".")
    if parts[0] != "flutter":
        return parts[0]
    if module in ("flutter", "flutter.__main__"):
        return "facade"
    return parts[1] if parts[1] in ("nep", "casefile", "app") else "analyses"


def test_layers_import_only_downwards(graph):
    bad = [f"{m} ({layer(m)}) -> {w} ({layer(w)})" for m in graph for w in graph[m]
           if layer(w) != layer(m) and RANK[layer(w)] >= RANK[layer(m)]]
    assert not bad, "imports against the layers: " + ", ".join(bad)


@pytest.fixture(scope="module")
def fresh_imports():
    """One fresh interpreter (a launch each before): first ``import flutter.nep`` alone, the modules
    of aero, structures and flutter it loaded on stderr; then ``flutter --help`` and the package
    inits, the heavy modules loaded on stderr (both JSON lists, one a line). The second list
    includes what the first import loaded, as it did in its own process (it imports flutter.nep)."""
    code = ("import json, runpy, sys\nimport flutter.nep\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('aero', 'structures') or "
            "(m.startswith('flutter.') and not m.startswith('flutter.nep')))\n"
            "print(json.dumps(bad), file=sys.stderr)\n"
            "sys.argv = ['flutter', '--help']\ntry:\n"
            "    runpy.run_module('flutter', run_name='__main__')\nexcept SystemExit:\n    pass\n"
            "import aero, flutter, flutter.app, flutter.casefile, flutter.nep\n"
            "heavy = ('scipy', 'control', 'mpmath', 'matplotlib', 'aero.indicial', 'aero.rational', 'structures')\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith(heavy))), file=sys.stderr)\n")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)


def test_import_flutter_nep_stands_alone(fresh_imports):
    done = fresh_imports
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines()[0] == "[]", done.stderr


def test_cli_help_and_package_imports_load_no_scipy(fresh_imports):
    """The lazy imports (benchmarks/imports.py measures their time): ``--help`` and importing the
    package inits load none of scipy, control, mpmath, matplotlib, aero's solvers or structures."""
    done = fresh_imports
    assert "usage: flutter-analysis" in done.stdout, done.stderr
    assert done.stderr.strip().splitlines()[1:] == ["[]"], done.stderr


def test_old_flat_module_paths_are_gone():
    """The 0.1 shims (flutter.pipeline, flutter.tracking, aero.rfa, ...) were removed with the rooms
    (in this interpreter; a subprocess before)."""
    import importlib

    found = []
    for name in ("flutter.pipeline", "flutter.case", "flutter.nep_contour", "flutter.tracking",
                 "flutter.response_march", "flutter.plots_rfa", "aero.rfa"):
        try:
            importlib.import_module(name)
            found.append(name)
        except ModuleNotFoundError:
            pass
    assert found == []


def test_public_api_lists_resolve():
    import aero
    import flutter
    import flutter.app
    import flutter.casefile
    import flutter.nep
    import structures

    for pkg in (aero, structures, flutter, flutter.nep, flutter.casefile, flutter.app):
        assert pkg.__all__, pkg.__name__
        for name in pkg.__all__:
            assert getattr(pkg, name) is not None, f"{pkg.__name__}.{name}"


def test_wheel_holds_every_subpackage_and_imports_outside_the_tree(tmp_path):
    """Build a wheel (offline, no build isolation), unpack it as a normal install would, and
    import every sub-package from there with the source tree out of sys.path."""
    src = tmp_path / "src"  # a copy, so that the build leaves nothing in the repository
    for item in ("pyproject.toml", "README.md", *PACKAGES):
        if (ROOT / item).is_dir():
            shutil.copytree(ROOT / item, src / item, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            src.mkdir(exist_ok=True)
            shutil.copy(ROOT / item, src / item)
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                            "--no-index", "-w", str(tmp_path / "dist"), str(src)],
                           capture_output=True, text=True, cwd=tmp_path)
    assert build.returncode == 0, build.stdout[-2000:] + build.stderr[-2000:]
    wheel, = (tmp_path / "dist").glob("flutter_analysis-*.whl")
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as zf:
        names = zf.namelist()
        zf.extractall(site)
    source_packages = {p.parent.relative_to(ROOT).as_posix() for pkg in PACKAGES
                       for p in (ROOT / pkg).rglob("__init__.py")}
    in_wheel = {n.rpartition("/")[0] for n in names if n.endswith("__init__.py")}
    assert source_packages <= in_wheel, sorted(source_packages - in_wheel)
    code = ("import sys, flutter, aero, structures, flutter.nep, flutter.casefile, flutter.app.cli\n"
            "from importlib import resources\n"
            "from aero.correlation import DATA_FILE, load_correlation\n"
            "print(flutter.__file__); print(flutter.app.cli.__file__)\n"
            "print(flutter.casefile.load_case(sys.argv[1]).name)\n"
            "print(resources.files('aero').joinpath(DATA_FILE)); print(load_correlation().T(2.4, 0.17))")
    # -S: no site-packages processing, so the editable install's path hook does not apply;
    # the dependencies (numpy, ...) come from the interpreter's purelib/platlib directories.
    deps = [sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]
    env = {"PYTHONPATH": ":".join([str(site), *deps]), "PATH": "/usr/bin:/bin"}
    done = subprocess.run([sys.executable, "-S", "-c", code, str(ROOT / "cases" / "typical_section.toml")],
                          capture_output=True, text=True, cwd=tmp_path, env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    first, second, name, data_file, T = done.stdout.splitlines()
    assert first.startswith(str(site)) and second.startswith(str(site))
    assert name == "typical_section"
    # the package data of aero.correlation (pyproject's package-data) is read from the wheel
    assert data_file.startswith(str(site)) and "aero/data/t_correlation.json" in names
    assert 2.3 < float(T) < 2.7


def _readme_python_example():
    text = (ROOT / "README.md").read_text()
    m = re.search(r"## Use it from Python\n.*?```python\n(.*?)```", text, re.S)
    assert m, "README has no 'Use it from Python' section with a python block"
    return m.group(1)


def test_readme_python_example_runs_and_uses_only_public_names(tmp_path, monkeypatch, capsys):
    """The README's Python example, run from a folder holding a copy of `cases/` (its paths are
    relative to the repository), in this interpreter: it imports every name it uses itself, so a
    fresh interpreter would run the same code, and this one saves the second import of numpy,
    scipy and matplotlib (a ``python -c`` subprocess before). The Agg backend is conftest's."""
    code = _readme_python_example()
    imported = re.findall(r"from (\w+(?:\.\w+)*) import ([\w, ]+)", code)
    import importlib

    for module, names in imported:
        public = importlib.import_module(module).__all__
        for name in (n.strip() for n in names.split(",")):
            assert name in public, f"{module}.{name} is not in {module}.__all__"
    shutil.copytree(ROOT / "cases", tmp_path / "cases")  # the example runs from the repository's folder
    monkeypatch.chdir(tmp_path)
    import matplotlib.pyplot as plt

    capsys.readouterr()
    try:
        exec(compile(code, "README.md", "exec"), {"__name__": "__main__"})  # noqa: S102  (raises if it fails)
    finally:
        plt.close("all")
    stdout = capsys.readouterr().out
    assert (tmp_path / "vg.png").stat().st_size > 1000
    lines = stdout.splitlines()
    assert re.fullmatch(r"flutter at 218\.\d\d m/s, 10\.\d{3} Hz \(branch mode \d+\)", lines[0]), stdout
    assert lines[1] == "Flutter and divergence: typical_section"          # result.summary(), the console table
    stiffer = re.fullmatch(r"(\d+\.\d\d) m/s with a 10 % stiffer pitch spring", lines[-1])
    assert stiffer and float(stiffer.group(1)) > 218.6, stdout      # case.replace: a stiffer pitch flutters later


def test_documentation_cites_only_this_repository():
    pattern = re.compile(r"METHOD\.md|DESIGN\.md|issue [0-9]|\bbrief\b|\.\./shared", re.I)
    hits = []
    for top in ("aero", "structures", "flutter", "docs", "cases", "tests", "benchmarks", "README.md"):
        paths = [ROOT / top] if (ROOT / top).is_file() else (ROOT / top).rglob("*")
        for path in paths:
            if path.is_file() and path.suffix in (".py", ".md", ".toml", ".json") and path.name != "test_layout.py":
                for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                    if pattern.search(line):
                        hits.append(f"{path.relative_to(ROOT)}:{i}")
    assert not hits, hits
