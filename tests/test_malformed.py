"""Malformed inputs: one case file per rule in tests/malformed/, each refused with exit status 2.

Every file is a complete case that breaks exactly one rule; its header says what the single
stderr line must match and, optionally, the command and extra arguments::

    # expect: <regex searched in the one stderr line, naming the field>
    # command: flutter     (default; indicial, modes, flutter, run, rfa, response)
    # args: --method k     (optional)

The runner adds the output option (``--out`` for ``run``, ``--json`` otherwise) into an empty
temporary folder and asserts: exit status 2, exactly one non-empty stderr line matching
``expect``, no traceback, nothing written there. The files run in-process through
``flutter.app.cli.main`` (each is refused while the case is read or checked, before any
computation; no wall time is asserted: it depends on the machine's load). Inputs that are not text files (other encodings, directories, deep nesting, an
unreadable file) are generated here, as are the output-path rules, the signals and the caps
under an address-space limit.
"""
import os
import re
import resource
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import IMPORT_ALL, ROOT

MALFORMED = Path(__file__).resolve().parent / "malformed"
FILES = sorted(MALFORMED.glob("*.toml"))
COMMANDS = ("indicial", "modes", "flutter", "run", "rfa", "response")
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def header(path: Path) -> dict:
    """The ``# key: value`` lines at the top of a malformed case file."""
    out = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        match = re.match(r"#\s*(expect|command|args):\s?(.*)$", line)
        if not match:
            if line.startswith("#"):
                continue
            break
        out[match.group(1)] = match.group(2).strip()
    return out


def cli_args(command: str, case, out_dir: Path, extra: str = "") -> list:
    """Arguments of one refused run: the output goes into ``out_dir``."""
    output = ["--out", str(out_dir / "out")] if command == "run" else ["--json", str(out_dir / "out.json")]
    return [command, str(case), *output, *shlex.split(extra)]


def run_main(args, capsys):
    from flutter.app.cli import main

    code = main(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def assert_refused(code, out, err, expect, out_dir):
    assert "Traceback" not in err + out, err
    assert code == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert re.search(expect, lines[0]), lines[0]
    assert list(out_dir.iterdir()) == [], "something was written"


def test_the_suite_holds_one_file_per_rule():
    assert len(FILES) >= 60
    for path in FILES:
        head = header(path)
        assert "expect" in head and head["expect"], path.name
        assert head.get("command", "flutter") in COMMANDS, path.name
        assert re.fullmatch(r"[a-z_]+__[A-Za-z0-9_]+\.toml", path.name), path.name


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_malformed_case_is_refused_in_one_line(path, tmp_path, capsys):
    head = header(path)
    command = head.get("command", "flutter")
    out_dir = tmp_path / "outputs"
    out_dir.mkdir()
    code, out, err = run_main(cli_args(command, path, out_dir, head.get("args", "")), capsys)
    assert_refused(code, out, err, head["expect"], out_dir)
    assert str(path) in err  # the file is named


# ----------------------------------------------------------------- inputs that are not case text

VALID = (ROOT / "cases" / "typical_section.toml").read_text()


def _odd_inputs(tmp_path):
    deep_arrays = "a = " + "[" * 100_000 + "]" * 100_000 + "\n"
    deep_tables = "a = " + "{b = " * 100_000 + "1" + "}" * 100_000 + "\n"
    return {
        "latin1": (VALID.replace("pitch-plunge", "tangage-pilonnement é").encode("latin-1"), r"is not UTF-8 text"),
        "utf16": (VALID.encode("utf-16"), r"is UTF-16 encoded; TOML case files must be UTF-8"),
        "random": (bytes(range(128, 256)) * 20, r"is not UTF-8 text"),
        "deep_arrays": (deep_arrays.encode(), r"nests arrays or tables too deeply"),
        "deep_tables": (deep_tables.encode(), r"nests arrays or tables too deeply"),
        "bad_toml": (b"[planform\n", r"is not valid TOML"),
    }


@pytest.mark.parametrize("kind", ["latin1", "utf16", "random", "deep_arrays", "deep_tables", "bad_toml"])
def test_unreadable_text_is_refused_in_one_line(kind, tmp_path, capsys):
    data, expect = _odd_inputs(tmp_path)[kind]
    case = tmp_path / "case.toml"
    case.write_bytes(data)
    out_dir = tmp_path / "outputs"
    out_dir.mkdir()
    code, out, err = run_main(cli_args("flutter", case, out_dir), capsys)
    assert_refused(code, out, err, expect, out_dir)


def test_a_utf8_byte_order_mark_is_accepted(tmp_path):
    from flutter.casefile import load_case

    case = tmp_path / "case.toml"
    case.write_bytes(b"\xef\xbb\xbf" + VALID.encode())
    assert load_case(case).name == "typical_section"


@pytest.mark.parametrize("kind", ["directory", "missing", "fifo"])
def test_a_case_path_that_is_not_a_file_is_refused(kind, tmp_path, capsys):
    case = tmp_path / "case.toml"
    expect = {"directory": r"is a directory, not a case file", "missing": r"file not found",
              "fifo": r"is not a regular file"}[kind]
    if kind == "directory":
        case.mkdir()
    elif kind == "fifo":
        os.mkfifo(case)   # opening it for reading would block without the check
    out_dir = tmp_path / "outputs"
    out_dir.mkdir()
    code, out, err = run_main(cli_args("flutter", case, out_dir), capsys)
    assert_refused(code, out, err, expect, out_dir)


def test_an_unreadable_case_file_is_refused(tmp_path):
    """Without read permission: exit 2, one line. Root reads any file, so as root the process
    drops to an unprivileged user after importing every module of the project
    (``conftest.IMPORT_ALL``: the CLI imports its parts lazily)."""
    work = tmp_path / "work"
    work.mkdir()
    work.chmod(0o777)
    case = work / "case.toml"
    case.write_text(VALID)
    case.chmod(0)
    drop = "os.setgid(65534); os.setuid(65534); " if os.geteuid() == 0 else ""
    code = ("import os, sys; import flutter.app.cli as cli; " + IMPORT_ALL + drop +
            f"sys.exit(cli.main(['flutter', {str(case)!r}, '--json', '-']))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV, timeout=60)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1 and done.stdout == "", done.stderr
    assert "cannot be read: permission denied" in lines[0] and str(case) in lines[0]
    assert sorted(p.name for p in work.iterdir()) == ["case.toml"]


# ----------------------------------------------------------------- output paths, before any work


def _output_cases(tmp_path):
    (tmp_path / "afile").write_text("not a folder")
    (tmp_path / "adir").mkdir()
    os.symlink("/dev/null", tmp_path / "to_device")
    os.symlink(tmp_path / "nowhere", tmp_path / "dangling")
    return {
        "out_is_a_file": (["run", "--out", "afile"], r"--out afile: is a regular file, not a folder"),
        "out_under_a_file": (["run", "--out", "afile/sub"], r"--out afile/sub: .*afile is a regular file, not a folder"),
        "json_is_a_directory": (["flutter", "--json", "adir"], r"--json adir: is a directory"),
        "csv_is_a_directory": (["flutter", "--json", "x.json", "--csv", "adir"], r"--csv adir: is a directory"),
        "json_empty": (["flutter", "--json", ""], r"--json '': must name a file \(or '-' for stdout\)"),
        "json_to_a_device": (["flutter", "--json", "to_device"], r"--json to_device: is a character device.*use '-'"),
        "json_dangling_link": (["flutter", "--json", "dangling"], r"--json dangling: is a symlink to nothing"),
        "json_and_csv_same": (["flutter", "--json", "x.json", "--csv", "./x.json"], r"--csv ./x.json: names the same output as --json"),
        "json_folder_name": (["flutter", "--json", "new/"], r"--json new/: names a folder"),
        # matplotlib refused these after the work, with a traceback and the JSON already written
        "figure_unknown_format": (["modes", "--json", "x.json", "--figure", "m.txt"],
                                  r"--figure m.txt: must end in a figure format \(.png, .*got '\.txt'"),
        "figure_no_suffix": (["modes", "--json", "x.json", "--figure", "modes"],
                             r"--figure modes: must end in a figure format .*got no suffix"),
        # a folder that holds no new files although os.access says it is writable (for root): the
        # writes failed after the work
        "json_in_proc": (["flutter", "--json", "/proc/x.json"], r"--json /proc/x.json: cannot create a file in /proc"),
        "out_in_proc": (["run", "--out", "/proc/flutter_out"], r"--out /proc/flutter_out: cannot create a file in /proc"),
    }


@pytest.mark.parametrize("kind", ["out_is_a_file", "out_under_a_file", "json_is_a_directory", "csv_is_a_directory",
                                  "json_empty", "json_to_a_device", "json_dangling_link", "json_and_csv_same",
                                  "json_folder_name", "figure_unknown_format", "figure_no_suffix", "json_in_proc",
                                  "out_in_proc"])
def test_bad_output_path_is_refused_before_any_work(kind, tmp_path, capsys, monkeypatch):
    args, expect = _output_cases(tmp_path)[kind]
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    command, *rest = args
    from dataclasses import replace

    from flutter.app import commands

    def no_work(*_):
        raise AssertionError("the command ran: the bad output path was not refused before the work")

    monkeypatch.setitem(commands.COMMANDS, command, replace(commands.COMMANDS[command], run=no_work))
    code, out, err = run_main([command, str(ROOT / "cases" / "cropped_delta.toml"), *rest], capsys)
    assert "Traceback" not in err and code == 2, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and re.search(expect, lines[0]), err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    assert os.readlink(tmp_path / "to_device") == "/dev/null"


@pytest.mark.parametrize("args, expect", [
    (["run", "CASE", "--axis", "bad"], r"^flutter-analysis run: argument --axis: invalid choice: 'bad'"),
    (["flutter", "CASE", "--json", "x.json", "--bogus"], r"^flutter-analysis: unrecognized arguments: --bogus"),
    (["flutter"], r"^flutter-analysis flutter: the following arguments are required: case"),
    (["nope"], r"^flutter-analysis: argument command: invalid choice: 'nope'"),
    (["run", "CASE", "--max-hours", "nan"], r"^flutter-analysis run: argument --max-hours: must be a number > 0"),
    (["rfa", "CASE", "--json", "x.json", "--speed", "abc"], r"^flutter-analysis rfa: argument --speed: invalid float"),
], ids=["choice", "unknown_option", "missing_case", "unknown_command", "bad_cap", "bad_float"])
def test_a_bad_command_line_is_refused_in_one_line(args, expect, tmp_path, capsys, monkeypatch):
    """argparse printed its usage (four lines and more) before the error: now one line, exit 2."""
    from flutter.app.cli import main

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main([str(ROOT / "cases" / "typical_section.toml") if a == "CASE" else a for a in args])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert exc.value.code == 2 and len(lines) == 1, err
    assert re.search(expect, lines[0]) and "--help`)" in lines[0], lines[0]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("extra, expect", [
    (["--speed", "inf"], r"--speed must be in \[0.01, 10000\] .*got inf"),
    (["--speed", "1e300"], r"--speed must be in \[0.01, 10000\] .*got 1e\+300"),
    (["--speed", "100", "--density", "1e300"], r"--density must be in \[1e-06, 2000\] .*got 1e\+300"),
], ids=["speed_inf", "speed_huge", "density_huge"])
def test_rfa_export_conditions_outside_the_case_ranges_are_refused(extra, expect, tmp_path, capsys):
    """--speed inf and 1e300 ended in tracebacks after the fits (U must be > 0; an overflow in
    U^2 K2); --density 1e300 was exported."""
    out_dir = tmp_path / "outputs"
    out_dir.mkdir()
    args = ["rfa", str(ROOT / "cases" / "typical_section.toml"), "--json", str(out_dir / "x.json"),
            "--export", str(out_dir / "export"), *extra]
    code, out, err = run_main(args, capsys)
    assert_refused(code, out, err, expect, out_dir)


def test_json_dash_writes_to_stdout_only(tmp_path, capsys):
    import json

    code, out, err = run_main(["modes", str(ROOT / "cases" / "typical_section.toml"), "--json", "-"], capsys)
    assert code == 0, err
    assert json.loads(out)["command"] == "modes"


def test_json_through_a_symlink_to_a_file_keeps_the_link(tmp_path, capsys):
    target = tmp_path / "real.json"
    target.write_text("{}")
    os.symlink(target, tmp_path / "link.json")
    code, _, err = run_main(["modes", str(ROOT / "cases" / "typical_section.toml"), "--json",
                                str(tmp_path / "link.json")], capsys)
    assert code == 0, err
    assert (tmp_path / "link.json").is_symlink() and '"modes"' in target.read_text()
    assert oct(target.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


# ----------------------------------------------------------------- caps under an address-space limit


def _limited(args, limit_bytes, timeout=60):
    """The CLI in a subprocess whose address space is limited to ``limit_bytes``."""
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (limit_bytes, limit_bytes))

    env = {**ENV, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "flutter", *map(str, args)], capture_output=True, text=True,
                          env=env, preexec_fn=limit, timeout=timeout)
    return done, time.perf_counter() - start


OVERSIZED = ["grid__elements_over_memory_cap", "grid__aero_counts_over_memory_cap", "grid__steps_over_time_cap", "grid__steps_over_memory_cap",
             "flight__n_speeds_over_cap", "flutter__n_nodes_over_cap", "flutter__n_k_over_cap", "flutter__maxit_over_time_cap",
             "structure__beam_elements_over_memory_cap", "structure__quadrature_over_memory_cap",
             "structure__stations_over_memory_cap", "approximations__n_k_over_cap", "response__n_times_over_cap"]


_REFUSE_ALL = """
import contextlib, io, json, sys
from flutter.app.cli import main
out = []
for args in json.loads(sys.argv[1]):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(args)
        except SystemExit as exc:
            code = exc.code
    out.append([code, err.getvalue()])
print(json.dumps(out))
"""


def test_oversized_cases_are_refused_under_a_2_gb_address_space(tmp_path):
    """Each oversized case is refused by the estimate without allocating: one interpreter under a
    2 GB address space (which could not hold any of them) runs all of them through
    ``flutter.app.cli.main``, one after the other."""
    import json

    heads = [header(MALFORMED / f"{name}.toml") for name in OVERSIZED]
    runs = [cli_args(head.get("command", "flutter"), MALFORMED / f"{name}.toml", tmp_path, head.get("args", ""))
            for name, head in zip(OVERSIZED, heads)]

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (2 * 10**9, 2 * 10**9))

    env = {**ENV, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", _REFUSE_ALL, json.dumps(runs)], capture_output=True, text=True,
                          env=env, preexec_fn=limit, timeout=120)
    assert done.returncode == 0, done.stderr
    results = json.loads(done.stdout)
    assert len(results) == len(OVERSIZED)
    for name, head, (code, err) in zip(OVERSIZED, heads, results):
        lines = [line for line in err.splitlines() if line.strip()]
        assert code == 2 and len(lines) == 1 and re.search(head["expect"], lines[0]), (name, err)
        assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_many_densities_are_named_in_the_estimate(tmp_path, capsys):
    """5000 densities at 100 speeds: over the time cap, and the line names both fields (it said
    `flight.n_speeds` = 100 alone, which is not what to lower)."""
    case = tmp_path / "dense.toml"
    densities = ", ".join(f"{0.5 + 1e-4 * i:.4f}" for i in range(5000))
    case.write_text(VALID.replace("densities_kg_m3 = [1.225]", f"densities_kg_m3 = [{densities}]")
                    .replace("n_speeds = 80", "n_speeds = 100"))
    out_dir = tmp_path / "outputs"
    out_dir.mkdir()
    code, out, err = run_main(cli_args("flutter", case, out_dir), capsys)
    assert_refused(code, out, err, r"`flight.n_speeds x flight.densities_kg_m3` = 100 x 5000 densities needs about "
                                   r".* for the speed loop \(cap 1 h\)", out_dir)


def test_force_prints_the_estimate_and_memory_exhaustion_is_one_line(tmp_path):
    """With --force the 300 x 300 grid goes on and cannot get its 20 GB wing matrix under a 2 GB
    address space: MemoryError ends with exit status 2 and one line, not a traceback."""
    case = MALFORMED / "grid__elements_over_memory_cap.toml"
    done, elapsed = _limited(["indicial", case, "--json", tmp_path / "o.json", "--force"], 2 * 10**9)
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert len(lines) == 2 and re.search(r"estimate .* peak memory, .*\(--force\)", lines[0]), done.stderr
    assert "out of memory" in lines[1]
    assert not (tmp_path / "o.json").exists()


def test_caps_are_settable_from_the_environment_and_the_command_line(tmp_path, capsys, monkeypatch):
    case = ROOT / "cases" / "typical_section.toml"
    code, _, err = run_main(["flutter", str(case), "--json", str(tmp_path / "a.json"), "--max-hours", "1e-9"], capsys)
    assert code == 2 and re.search(r"`.*` = .* needs about .* \(cap 3\.6e-06 s\)", err), err
    monkeypatch.setenv("FLUTTER_MAX_MEMORY_GB", "0.001")
    code, _, err = run_main(["flutter", str(case), "--json", str(tmp_path / "b.json")], capsys)
    assert code == 2 and "of memory" in err and "cap 1 MB" in err, err
    monkeypatch.setenv("FLUTTER_MAX_MEMORY_GB", "lots")
    code, _, err = run_main(["flutter", str(case), "--json", str(tmp_path / "c.json")], capsys)
    assert code == 2 and "FLUTTER_MAX_MEMORY_GB must be a number > 0, got 'lots'" in err, err
    assert list(tmp_path.iterdir()) == []


def test_the_legal_large_case_passes_the_estimate():
    """The 96 x 80 grid with 400 steps needs no --force (measured: 17 s, 0.87 GB peak)."""
    from dataclasses import replace

    from flutter.app import budget
    from flutter.casefile import load_case

    case = load_case(ROOT / "cases" / "cropped_delta.toml")
    case = replace(case, grid=replace(case.grid, i_s=96, j_s=80, steps=400, rule="trailing_edge"))
    for command in ("indicial", "run"):
        parts = budget.check(case, command)
        memory, seconds = budget.totals(parts)
        assert 0.5e9 < memory < 2.5e9 and 5 < seconds < 600, (command, memory, seconds)
    # `flutter` fits A(p) on the conforming grid (the case's 40 x 32 and its companions), not on the
    # march's 96 x 80: it passes with less than `run`, which marches on 96 x 80 too
    flutter_memory, _ = budget.totals(budget.check(case, "flutter"))
    assert 0.05e9 < flutter_memory < budget.totals(budget.check(case, "run"))[0]


# ----------------------------------------------------------------- signals and killed runs


RUN_CASE = (ROOT / "cases" / "typical_section.toml").read_text().replace("n_speeds = 80", "n_speeds = 4000")


def _previous_results(out: Path):
    """A folder written by an earlier run (marker and files)."""
    import json

    out.mkdir()
    (out / "results.json").write_text('{"previous": true}\n')
    (out / "report.md").write_text("previous report\n")
    (out / ".flutter-analysis.json").write_text(json.dumps({"tool": "flutter-analysis",
                                                             "files": ["results.json", "report.md"]}))
    return {p.name: p.read_text() for p in out.iterdir()}


def _start_run(tmp_path, out):
    case = tmp_path / "slow.toml"
    case.write_text(RUN_CASE)
    proc = subprocess.Popen([sys.executable, "-m", "flutter", "run", str(case), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=tmp_path)
    deadline = time.time() + 60
    while not any(p.name.startswith(".flutter-stage-") for p in out.iterdir()):
        assert proc.poll() is None and time.time() < deadline, proc.communicate()
        time.sleep(0.05)
    time.sleep(0.3)
    return proc


def _stages(*folders):
    return [p for f in folders for p in f.iterdir() if p.name.startswith(".flutter-stage-")]


@pytest.mark.parametrize("signum, code, word", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")])
def test_a_signal_ends_the_run_in_one_line_and_keeps_the_previous_results(tmp_path, signum, code, word):
    out = tmp_path / "out"
    before = _previous_results(out)
    proc = _start_run(tmp_path, out)
    proc.send_signal(signum)
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr
    message = [line for line in stderr.splitlines() if line.startswith("flutter-analysis:")]
    assert len(message) == 1 and word in message[0], stderr
    assert {p.name: p.read_text() for p in out.iterdir()} == before
    assert _stages(out, tmp_path) == []


def test_a_live_runs_stage_is_kept_and_a_killed_runs_is_removed_by_the_next_run(tmp_path):
    """One slow run (a process launch is ~1 s of imports; these were two tests, one process each):
    while it lives, ``remove_stale`` keeps its stage; SIGKILLed, it leaves the stage, which the
    next run into the folder removes, and ``remove_stale`` removes it too (on a copy of the
    killed run's folder: the stage's name, which holds the dead process's id, is kept)."""
    from flutter.app.output import remove_stale, staged_directory

    out = tmp_path / "out"
    before = _previous_results(out)
    proc = _start_run(tmp_path, out)
    try:
        assert remove_stale(out) == [] and len(_stages(out)) == 1     # the stage of a live run is kept
    finally:
        proc.kill()
        proc.communicate(timeout=30)
    left = _stages(out)
    assert len(left) == 1   # SIGKILL cannot be handled
    assert {p.name: p.read_text() for p in out.iterdir() if p not in left} == before
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    assert len(remove_stale(copy)) == 1 and _stages(copy) == []        # a dead run's stage is removed
    with staged_directory(out) as stage:   # the next run into the same folder
        assert _stages(out) == [stage]
        (stage / "results.json").write_text("{}\n")
    assert _stages(out) == [] and remove_stale(out) == []
    assert sorted(p.name for p in out.iterdir()) == [".flutter-analysis.json", "results.json"]


# ----------------------------------------------------------------- absurd numbers, key by key


ABSURD = (1e300, -1e300, float("nan"), float("inf"), 0.0)

#: Optional numeric keys that no bundled case sets, walked on the typical section (fast): table
#: path -> keys with a valid value (the walk replaces one at a time).
EXTRA_KEYS = [
    (("flutter",), dict(g_min=-2.0, band_low=0.2, band_high=3.0, stretch=1.5, n_nodes=128, sweep_every=20,
                        tol=1e-12, maxit=20, mac_min=0.8, max_halvings=12, hump_g=-0.05, k_min=0.01, k_max=5.0,
                        n_k=400, pk_tol=1e-11, pk_maxit=60)),
    (("flight",), dict(g_required=0.03, dive_speed_eas_m_s=150.0, mach=0.0, temperature_offset_k=0.0)),
    (("response",), dict(shift_rad_s=1.0, mu_rad_s=300.0, theta_max=1.0, n_nodes=64, window_ratio=2.0, tol=1e-8,
                         root_g_min=-1.0, root_band=[0.2, 3.0])),
    (("structure", "damping"), dict(structural_damping=0.02)),
    (("structure", "flap"), dict(hinge=0.6, cg_offset=0.0, radius_of_gyration_squared=0.01, frequency_rad_s=300.0)),
]

#: Keys for which 0 is a legitimate value (the documented rule allows it: ">= 0", "in [0, 1]",
#: "finite", an integer power or a position); every other absurd value must be refused.
ZERO_ALLOWED = {"eta_inner", "terms", "x_shift", "flexural_rigidity_n_m", "poisson_ratio", "x", "eta",
                "plunge_stiffness_n_m", "pitch_stiffness_n_m_rad", "rotation_stiffness_n_m_rad",
                "translation_stiffness_n_m", "amplitude", "elastic_axis", "cg_offset", "frequency_ratio",
                "sweep_every", "mac_min", "max_halvings", "g_required", "shift_rad_s", "structural_damping",
                "hinge", "frequency_rad_s", "box",
                "mach", "temperature_offset_k"}   # M = 0: incompressible; dT = 0: the standard day       # box: [x_min, x_max, y_min, y_max] [m] of FE nodes


def _numeric_paths(value, prefix=()):
    """Paths of the numeric leaves of a parsed case (the first entry of a list of numbers)."""
    if isinstance(value, dict):
        for key, v in value.items():
            yield from _numeric_paths(v, prefix + (key,))
    elif isinstance(value, list) and value:
        if all(isinstance(v, dict) for v in value):
            for i, v in enumerate(value):
                yield from _numeric_paths(v, prefix + (i,))
        else:
            yield from _numeric_paths(value[0], prefix + (0,))
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield prefix


def _walk_cases():
    import tomllib

    out = []
    for path in sorted((ROOT / "cases").rglob("*.toml")):      # sub-folders too (cases/fe_wing/)
        data = tomllib.loads(path.read_text())
        out += [(path, data, p) for p in _numeric_paths(data)]
    path = ROOT / "cases" / "typical_section.toml"
    for table, keys in EXTRA_KEYS:
        data = tomllib.loads(path.read_text())
        target = data
        for part in table:
            target = target.setdefault(part, {})
        target.update(keys)
        out += [(path, data, table + (k,) + ((0,) if isinstance(v, list) else ())) for k, v in keys.items()]
    return out


WALK = _walk_cases()


def _with_value(data, path, value):
    import copy
    import math

    data = copy.deepcopy(data)
    target = data
    for part in path[:-1]:
        target = target[part]
    integer = isinstance(target[path[-1]], int) and math.isfinite(value) and abs(value) < 2**63
    target[path[-1]] = int(value) if integer else value
    return data


def test_the_walk_covers_every_section():
    tables = {p[0] for _, _, p in WALK}
    assert {"planform", "control_surfaces", "grid", "aero", "modes", "structure", "flight", "flutter",
            "approximations", "response"} <= tables
    assert len(WALK) > 100


@pytest.mark.parametrize("path, data, leaf", WALK, ids=[f"{p.stem}-{'.'.join(map(str, k))}" for p, _, k in WALK])
def test_an_absurd_number_is_refused_at_the_boundary(path, data, leaf):
    """Each numeric key of each bundled case (and each optional numeric key, on the typical
    section) set to 1e300, -1e300, nan, inf and 0 in turn: refused while the case is read, in
    one line naming the file, the field and the rule (a CaseError: exit status 2 from the CLI),
    or accepted by load_case only where the rule allows the value (0 for the ZERO_ALLOWED keys);
    never another exception."""
    import warnings

    from flutter.casefile import CaseError, parse_case

    key = next(part for part in reversed(leaf) if isinstance(part, str))
    for value in ABSURD:
        with warnings.catch_warnings():
            warnings.simplefilter("error")   # an overflow on the way is a value that went too far
            try:
                parse_case(_with_value(data, leaf, value), str(path))
            except CaseError as exc:
                message = str(exc)
            else:
                assert value == 0.0 and key in ZERO_ALLOWED, f"{'.'.join(map(str, leaf))} = {value} was accepted"
                continue
        assert "\n" not in message and message.startswith(f"{path}: "), message
        assert re.search(r" must |is not|lies |leaves |do not fit", message), message         # a rule
        if not (value == 0.0 and key in ZERO_ALLOWED):   # an allowed 0 may break a rule across fields
            assert re.search(rf"`[^`]*\b{re.escape(key)}`", message), (leaf, value, message)  # the field itself


def _assert_variant_refused(tmp_path, capsys, text: str, command: str, pattern: str) -> None:
    """``command`` on a case file of ``text``: refused with one line matching ``pattern``, nothing written."""
    case = tmp_path / "variant.toml"
    case.write_text(text)
    out_dir = tmp_path / "outputs"
    out_dir.mkdir()
    code, out, err = run_main(cli_args(command, case, out_dir), capsys)
    assert_refused(code, out, err, pattern, out_dir)


def test_fe_nodes_placed_off_the_wing_are_refused(tmp_path, capsys):
    """`structure.origin_m` 100 m ahead of the FE nodes was taken: every spline extrapolated its
    shapes onto the wing from 100 L away. Refused while the case is read, naming origin_m."""
    fe = ROOT / "cases" / "fe_wing"
    text = (fe / "fe_wing.toml").read_text().replace('file = "fe_wing_modes.csv"',
                                                     f'file = "{fe / "fe_wing_modes.csv"}"\norigin_m = [100.0, 0.0, 0.0]')
    _assert_variant_refused(tmp_path, capsys, text, "modes",
                            r"`structure.origin_m` = \[100.0, 0.0, 0.0\] puts no FE node of .*fe_wing_modes.csv "
                            r"on the wing: the nodes lie at x = -100 .. -98 L")


def test_a_shift_alone_that_amplifies_rounding_is_refused(tmp_path, capsys):
    """`response.shift_rad_s` without `mu_rad_s` was applied to the automatic contour unchecked:
    1e4 rad/s gave NaN responses with exit status 0. It is checked as with a given scale."""
    _assert_variant_refused(tmp_path, capsys, VALID.replace('contour = "hyperbola"', 'contour = "hyperbola"\nshift_rad_s = 1e4'),
                            "response", r"`response.contour`: the hyperbola with mu = .* and shift = 10000 rad/s crosses "
                                        r"the real axis .* amplifies rounding by e\^.*; give shift_rad_s <=")


def test_an_excitation_key_the_input_does_not_read_is_said(tmp_path, capsys):
    """`response.frequency_hz` with an impulse (and `pulse_s` with a step, `shape` without a
    control surface) was ignored without a word; the response says so, as `flutter` does."""
    case = tmp_path / "impulse.toml"
    case.write_text(VALID.replace('input = "impulse"', 'input = "impulse"\nfrequency_hz = 5.0'))
    code, _, err = run_main(["response", str(case), "--json", str(tmp_path / "r.json")], capsys)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 0 and len(lines) == 1, err
    assert lines[0] == (f"flutter-analysis: warning: {case}: `response.frequency_hz` not used by `response.input` = "
                        "'impulse'; ignored")


def test_band_high_is_bounded_in_one_line(tmp_path, capsys):
    """`flutter.band_high = 1e300` ended in a traceback (ContourError); now the case is refused
    before the work with the rule."""
    case = tmp_path / "wide_band.toml"
    case.write_text(VALID + "\n[flutter]\nband_high = 1e300\n")
    out_dir = tmp_path / "outputs"
    out_dir.mkdir()
    code, out, err = run_main(cli_args("flutter", case, out_dir), capsys)
    assert_refused(code, out, err, r"`flutter.band_high` must be in \[1, 100\] .*got 1e\+300", out_dir)
    assert str(case) in err


@pytest.mark.parametrize("command, field", [("flutter", "flutter.band_high"), ("response", "response.mu_rad_s")])
def test_a_contour_that_cannot_be_placed_ends_in_one_line(command, field, tmp_path, capsys, monkeypatch):
    """A solver that cannot place its contour (ContourError raised during the run, produced here
    by a pipeline that raises it) ends with exit status 2 and one line giving the cause and the
    case fields to change, without a traceback and without output."""
    from flutter.app import pipeline, responses
    from flutter.nep import ContourError

    def no_contour(*_, **__):
        raise ContourError("det T(s) vanishes on the contour at s = 503.9-0.47j; move the contour", 503.9 - 0.47j)

    monkeypatch.setattr(pipeline, "flutter", no_contour)
    monkeypatch.setattr(responses, "response", no_contour)
    case = ROOT / "cases" / "typical_section.toml"
    out_dir = tmp_path / "outputs"
    out_dir.mkdir()
    code, out, err = run_main(cli_args(command, case, out_dir), capsys)
    assert_refused(code, out, err, rf"^flutter-analysis: {re.escape(str(case))}: the eigenvalue search cannot place "
                                   rf"its contour \(det T\(s\) vanishes on the contour at s = 503.9-0.47j; "
                                   rf"move the contour\); change .*`{re.escape(field)}`", out_dir)
