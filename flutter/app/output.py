"""Writing results: JSON with complex numbers as [re, im], atomic files and output folders.

* Output paths are checked before any computation (``check_output_file``, ``check_output_dir``):
  an existing directory, a device or a symlink to anything but a regular file is refused with
  an ``OutputError`` naming the argument; ``-`` writes to stdout.
* Every file is written under a temporary name in its destination folder and renamed into
  place, so a failed run never leaves a half-written file behind. Files get the permissions of
  a newly created file (0666 masked by the umask: 0644 under the usual umask 022), like figures.
* ``run`` writes into a staging folder and moves its files into the output folder at the end.
  The output folder keeps a marker (``MARKER``) listing the files the tool wrote there; the
  next run into the same folder replaces exactly those (stale figures of a previous run go),
  and never deletes or overwrites a file it did not write (``--out .`` is safe).
* Staging folders and temporary files carry the process id of their writer; a later run into
  the same place removes those whose process is no longer alive (left by a killed run).
"""
from __future__ import annotations

import fcntl
import json
import math
import os
import re
import shutil
import stat
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from . import signals

#: The marker file of a folder written by ``run``: JSON {"tool": ..., "files": [names]}.
MARKER = ".flutter-analysis.json"
_TOOL = "flutter-analysis"
_STAGE = ".flutter-stage-"
#: Files every ``run`` writes: an existing folder without the marker that holds one of them is
#: refused before the work (any other name the run would overwrite stops the final move).
RUN_FILES = ("results.json", "report.md", "report.html")


class OutputError(ValueError):
    """An output location that cannot be written (exit status 2, one line)."""


def to_jsonable(obj):
    """Convert numpy arrays/scalars and complex numbers to JSON types (complex -> [re, im], NaN -> null)."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (complex, np.complexfloating)):
        return [to_jsonable(float(obj.real)), to_jsonable(float(obj.imag))]
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        value = float(obj)
        return value if math.isfinite(value) else None
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


# ------------------------------------------------------------------------------ path checks

#: Command-line destinations of output files and folders: argparse dest -> option.
FILE_ARGUMENTS = {"json": "--json", "csv": "--csv", "figure": "--figure"}
#: Figure formats ``--figure`` may name by its suffix: those matplotlib writes with its own
#: backends and Pillow (``pgf`` needs a TeX installation; no suffix has no format).
FIGURE_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp")
DIR_ARGUMENTS = {"out": "--out", "export": "--export"}


def check_output_arguments(args) -> None:
    """``check_output_file``/``check_output_dir`` for every output option given in ``args``,
    and no two options naming the same file (or both stdout)."""
    seen = {}
    for dest, flag in FILE_ARGUMENTS.items():
        value = getattr(args, dest, None)
        if value is None:
            continue
        check_output_file(value, flag)
        if dest == "figure":
            check_figure_format(value, flag)
        key = "-" if str(value) == "-" else os.path.realpath(value)
        if key in seen:
            raise OutputError(f"{flag} {value}: names the same output as {seen[key]}")
        seen[key] = flag
    for dest, flag in DIR_ARGUMENTS.items():
        value = getattr(args, dest, None)
        if value is not None:
            check_output_dir(value, flag)


def check_figure_format(path, argument: str) -> None:
    """Refuse a figure file whose suffix names no format of ``FIGURE_FORMATS`` (matplotlib failed
    on it only after the work, once the JSON was written)."""
    suffix = Path(os.fspath(path)).suffix.lower().lstrip(".")
    if suffix not in FIGURE_FORMATS:
        got = f"'.{suffix}'" if suffix else "no suffix"
        raise OutputError(f"{argument} {os.fspath(path)}: must end in a figure format "
                          f"({', '.join('.' + f for f in FIGURE_FORMATS)}), got {got}")


def check_output_file(path, argument: str) -> None:
    """Refuse an output file path that cannot be written, before any work is done.

    ``-`` (stdout) is accepted. Otherwise the path must not be empty, must not be (or lead
    through a symlink to) a directory, device, FIFO or socket, and its nearest existing parent
    must be a directory the process may write into.

    Raises
    ------
    OutputError
        Naming ``argument`` (e.g. ``--json``) and the rule.
    """
    if str(path) == "-":
        return
    text = os.fspath(path)
    if not text or "\0" in text:
        raise OutputError(f"{argument} {text!r}: must name a file (or '-' for stdout)")
    if text.endswith(os.sep):
        raise OutputError(f"{argument} {text}: names a folder; give a file name")
    target = Path(text)
    kind = _kind(target)
    if kind is None:
        if target.is_symlink():
            raise OutputError(f"{argument} {text}: is a symlink to nothing (a dangling symlink); give a file name")
        _check_parent(target.parent, argument, text)
        return
    if kind != "a regular file":
        hint = " (use '-' to write to stdout)" if kind in ("a character device", "a FIFO", "a socket") else ""
        raise OutputError(f"{argument} {text}: is {kind}, not a regular file{hint}")
    _check_parent(target.resolve().parent, argument, text)


def check_output_dir(path, argument: str = "--out") -> None:
    """Refuse an output folder that cannot be written, before any work is done.

    It must be a directory (or not exist, with a writable nearest existing parent); an existing
    folder without the tool's marker must not hold files ``run`` writes (they would be replaced).
    """
    text = os.fspath(path)
    if not text or "\0" in text:
        raise OutputError(f"{argument} {text!r}: must name a folder")
    folder = Path(text)
    if folder.exists():
        if not folder.is_dir():
            raise OutputError(f"{argument} {text}: is {_kind(folder)}, not a folder")
        if not os.access(folder, os.W_OK | os.X_OK):
            raise OutputError(f"{argument} {text}: no permission to write into this folder")
        _check_creatable(folder, argument, text)
        _check_unmarked(folder, argument)
        return
    _check_parent(folder.parent, argument, text)


def _check_unmarked(folder: Path, argument: str) -> None:
    if (folder / MARKER).is_file():
        return
    clash = [name for name in RUN_FILES if (folder / name).exists() or (folder / name).is_symlink()]
    if clash:
        raise OutputError(f"{argument} {folder}: holds {', '.join(clash[:3])}{' ...' if len(clash) > 3 else ''} "
                          f"not written by {_TOOL} (no {MARKER}); choose another folder or remove them")


def _check_parent(parent: Path, argument: str, text: str) -> None:
    """The nearest existing ancestor of ``parent`` must be a writable directory."""
    ancestor = Path(parent)
    while _kind(ancestor) is None and not ancestor.is_symlink() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    kind = _kind(ancestor)
    if kind != "a directory":
        raise OutputError(f"{argument} {text}: {ancestor} is {kind}, not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(f"{argument} {text}: no permission to write into {ancestor}")
    _check_creatable(ancestor, argument, text)


def _check_creatable(folder: Path, argument: str, text: str) -> None:
    """Create and remove an empty file in ``folder``: ``os.access`` answers yes for root on any
    folder, and a folder of /proc or /sys (or a full disk) failed only when the results were
    written, after the work."""
    try:
        fd, name = tempfile.mkstemp(prefix=f".flutter-probe-{os.getpid()}-", dir=folder)
    except OSError as exc:
        raise OutputError(f"{argument} {text}: cannot create a file in {folder} ({exc.strerror})") from None
    os.close(fd)
    os.unlink(name)


def _kind(path: Path) -> str | None:
    """What ``path`` is (following symlinks), as words; None when nothing is there."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return None
    except OSError as exc:
        return f"not accessible ({exc.strerror})"
    for test, name in ((stat.S_ISREG, "a regular file"), (stat.S_ISDIR, "a directory"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


# ------------------------------------------------------------------------------ writing


def write_json(path, payload: dict) -> Path:
    """Write ``payload`` as JSON atomically (``-``: to stdout); returns the path."""
    text = json.dumps(to_jsonable(payload), indent=1, allow_nan=False)
    return write_text(path, text + "\n")


def write_text(path, text: str) -> Path:
    """Write text atomically (temporary file in the same folder, then rename); ``-``: stdout.

    A symlink to a regular file is written through (the link stays, its target is replaced).
    """
    if str(path) == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return Path("-")
    path = Path(path)
    if path.is_symlink():
        path = path.resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale(path.parent)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.chmod(tmp, _file_mode())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _file_mode() -> int:
    """0666 masked by the process umask (what open() gives a new file, e.g. a figure)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


# ------------------------------------------------------------------------------ staging


_STAGE_NAME = re.compile(r"^\.flutter-stage-(\d+)-[a-z0-9_]{8}$")      # tempfile.mkdtemp's 8 characters
_TEMP_NAME = re.compile(r"^\..+\.(\d+)\.[a-z0-9_]{8}\.tmp$")
_LOCK = ".lock"


def _pid_of(name: str) -> int | None:
    """The writer's process id encoded in a staging folder or temporary file name."""
    match = _STAGE_NAME.match(name) or _TEMP_NAME.match(name)
    return int(match.group(1)) if match else None


def _stage_in_use(stage: Path) -> bool:
    """Whether the run that made ``stage`` still holds its lock (a run killed by any signal,
    SIGKILL included, releases it); without a lock file, whether its process is alive."""
    try:
        fd = os.open(stage / _LOCK, os.O_RDONLY)
    except FileNotFoundError:
        pid = _pid_of(stage.name)
        return pid is not None and _alive(pid)
    except OSError:
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return False
    except OSError:
        return True
    finally:
        os.close(fd)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale(folder: Path) -> list:
    """Remove staging folders and temporary files in ``folder`` left by processes that are
    no longer alive; returns what was removed."""
    removed = []
    try:
        entries = list(Path(folder).iterdir())
    except OSError:
        return removed
    for entry in entries:
        name, pid = entry.name, _pid_of(entry.name)
        if pid is None or entry.is_symlink():
            continue
        if _STAGE_NAME.match(name) and entry.is_dir():
            if not _stage_in_use(entry):
                shutil.rmtree(entry, ignore_errors=True)
                removed.append(name)
        elif _TEMP_NAME.match(name) and entry.is_file() and pid != os.getpid() and not _alive(pid):
            entry.unlink(missing_ok=True)
            removed.append(name)
    return removed


@contextmanager
def staged_directory(out_dir):
    """Yield a staging folder; on success its files replace the previous results in ``out_dir``.

    The staging folder lives inside ``out_dir`` when it exists, else beside it (then it is
    renamed to ``out_dir`` as a whole); it is removed on any failure or interruption. On
    success the files listed in ``out_dir``'s marker that the new run did not write are
    deleted, and the marker lists the new files. Files not listed in a marker are never
    deleted; one the run would overwrite stops the move with an ``OutputError``.
    """
    out_dir = Path(out_dir)
    exists = out_dir.is_dir()
    home = out_dir if exists else Path(os.path.abspath(out_dir)).parent
    home.mkdir(parents=True, exist_ok=True)
    remove_stale(home)
    stage = Path(tempfile.mkdtemp(prefix=f"{_STAGE}{os.getpid()}-", dir=home))
    lock = os.open(stage / _LOCK, os.O_WRONLY | os.O_CREAT, 0o600)
    try:
        fcntl.flock(lock, fcntl.LOCK_EX)
        yield stage
        signals.check()   # a signal deferred during the run ends it here, before anything is replaced
        os.unlink(stage / _LOCK)
        written = sorted(p.name for p in stage.iterdir())
        _write_marker(stage, written)
        if exists:
            _replace_results(out_dir, stage, written)
        else:
            os.chmod(stage, 0o777 & ~_umask())
            os.replace(stage, out_dir)
    finally:
        os.close(lock)
        shutil.rmtree(stage, ignore_errors=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _write_marker(folder: Path, names) -> None:
    path = folder / MARKER
    path.write_text(json.dumps({"tool": _TOOL, "files": list(names)}, indent=1) + "\n")
    os.chmod(path, _file_mode())


def previous_results(out_dir: Path) -> list:
    """Names the marker of ``out_dir`` lists as written by the tool (plain names only)."""
    try:
        data = json.loads((Path(out_dir) / MARKER).read_text())
    except (OSError, ValueError):
        return []
    files = data.get("files", []) if isinstance(data, dict) and data.get("tool") == _TOOL else []
    return [n for n in files if isinstance(n, str) and n and "/" not in n and n not in (".", "..", MARKER)]


def _replace_results(out_dir: Path, stage: Path, written) -> None:
    old = set(previous_results(out_dir))
    for name in written:
        target = out_dir / name
        if (target.exists() or target.is_symlink()) and name not in old:
            raise OutputError(f"--out {out_dir}: {name} exists and was not written by {_TOOL}; "
                              f"nothing was replaced (remove it or choose another folder)")
    for name in sorted(old - set(written)):
        target = out_dir / name
        if target.is_file() and not target.is_symlink():
            target.unlink()
    for name in written:
        if name != MARKER:
            os.replace(stage / name, out_dir / name)
    os.replace(stage / MARKER, out_dir / MARKER)


#: Resolution of the saved figures [dots per inch].
_DPI = 120

#: PNG text key of the smallest legend font of a saved figure, in pixels of the PNG (the report
#: shows figures at most at their pixel size and checks legend text >= 10 px: docs/results.md).
LEGEND_PX_KEY = "Legend-Min-Px"


def legend_font_px(fig, dpi: float = _DPI) -> float | None:
    """Smallest font size [px at ``dpi``] of the legend texts of ``fig`` (None without a legend)."""
    legends = [ax.get_legend() for ax in fig.get_axes()] + list(fig.legends)
    sizes = [t.get_fontsize() for lg in legends if lg is not None for t in lg.get_texts() if t.get_text()]
    return min(sizes) * dpi / 72.0 if sizes else None


def save_figure(fig, path) -> Path:
    """Save a matplotlib figure as PNG (120 dpi) and close it; a PNG records the smallest legend font
    in pixels (``LEGEND_PX_KEY``, ``legend_font_px``) for the report.

    A figure without a layout engine gets the constrained layout, which keeps titles, labels and the
    legends placed outside the axes inside the figure. ``bbox_inches="tight"`` did that with an extra
    draw (about a third of the figure-saving time), and ``Figure.savefig`` with a layout
    engine also draws once more before printing; drawing the Agg canvas once (the layout is done in
    that draw) and writing its pixels is 1.2-1.3x faster (benchmarks/run_pipeline.py --compare-figures).
    While a run's ``flutter.app.parallel.Workers`` are active, a PNG is queued and drawn and written
    with the other figures of its step by a child process (the same pixels) while the run goes on;
    ``Workers.join_figures`` draws those still queued and waits for the others.
    """
    import matplotlib.pyplot as plt

    path = Path(path)
    if fig.get_layout_engine() is None:
        fig.set_layout_engine("constrained")
    px = legend_font_px(fig)
    metadata = {} if px is None else {LEGEND_PX_KEY: f"{px:.3f}"}
    if path.suffix.lower() != ".png":
        fig.savefig(path, dpi=_DPI)
    else:
        from . import parallel

        workers = parallel.current()
        if workers is None:
            _write_png(fig, path, metadata)
        else:   # drawn and written by a child process while the run goes on (flutter.app.parallel)
            workers.render(lambda: _write_png(fig, path, metadata))
    plt.close(fig)
    return path


#: zlib level of the PNGs: 3 encodes the run's figures in 0.6x the time of the default 6, and
#: without the alpha channel of an opaque figure they are 5-10 % smaller than before (RGBA, level 6).
_PNG_LEVEL = 3


def _write_png(fig, path: Path, metadata=None) -> None:
    """Draw ``fig`` on an Agg canvas at ``_DPI`` and write its pixels as PNG (``save_figure``): RGB
    when every pixel is opaque (a figure's usual white face), else RGBA; the text chunks of
    ``metadata`` and matplotlib's Software key, the resolution in pHYs."""
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image, PngImagePlugin

    fig.set_dpi(_DPI)
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    pixels = rgba[..., :3] if rgba[..., 3].min() == 255 else rgba
    info = PngImagePlugin.PngInfo()
    for key, value in {"Software": f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/",
                       **(metadata or {})}.items():
        info.add_text(key, value)
    Image.fromarray(np.ascontiguousarray(pixels)).save(path, format="png", pnginfo=info, dpi=(_DPI, _DPI),
                                                        compress_level=_PNG_LEVEL)
