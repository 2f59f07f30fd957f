"""Shared fixtures: the paper's cropped-delta case, computed once per test session."""
import json
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"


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
