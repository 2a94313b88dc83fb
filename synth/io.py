"""Writing results safely: names checked, outputs staged and swapped in whole, files atomic.

- Every name that becomes a path (problem, scenario, data stem, file name) is checked with a full
  match of :data:`SAFE_NAME`, and every file written is checked to lie inside its folder after
  resolving.
- A command's output folder is staged in a hidden folder beside the problem's results root
  (``.<root>[.<sub>].synth-stage-<pid>-<token>``) and swapped in whole at the end (an atomic exchange
  of the two folders where the system has it, under a lock on the parent folder), so a kill leaves
  the previous complete result and a rerun never shows files of an earlier run. What the folder holds
  beyond its own last run's files (listed in its marker), such as other commands' sub-folders
  (``simulation/`` inside the solve folder) or a user's notes, is carried over; a stale stage of a
  killed run is cleaned, and whatever it still held of those put back, by the next run on that folder.
- A folder synth did not make (no :data:`MARKER` file), at any depth, is never written into: it is
  refused unless ``force``, and with ``force`` the run's files are moved into it at the end (replacing
  files of the same names), nothing else in it is touched. The working directory and the folders
  above it are never a results folder.
- Files are created with the mode the umask gives (0644 usually); JSON never holds NaN or Infinity.
"""

from __future__ import annotations

import ctypes
import errno
import json
import math
import os
import re
import secrets
import shutil
from pathlib import Path

from synth.errors import ProblemError

#: A file synth puts in each results folder it makes; a folder without it is the user's.
MARKER = ".synth-results"
#: Names that become paths: problem and scenario names, data stems.
SAFE_NAME = re.compile(r"[A-Za-z0-9_-]{1,64}")
#: File names synth writes: a safe name with up to two short suffixes.
SAFE_FILE = re.compile(r"[A-Za-z0-9_-]{1,64}(\.[A-Za-z0-9]{1,8}){0,2}")
_STAGE = re.compile(r"\.(?P<name>.+)\.synth-(?:stage|old)-(?P<pid>\d+)-[0-9a-f]+")
_TMP = re.compile(r"\..+\.synth-tmp-(?P<pid>\d+)-[0-9a-f]+")


def check_name(name: str, file="<command line>", key=None, what="a name") -> str:
    """A name that becomes a path: letters, digits, '-' and '_' (1 to 64), a full match."""
    if not isinstance(name, str) or not SAFE_NAME.fullmatch(name):
        raise ProblemError(file, key, f"{what} of letters, digits, '-' and '_' only (1 to 64 of them)",
                           repr(name)[:80])
    return name


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


# -- JSON without non-finite numbers -------------------------------------------------------------

def jsonable(obj, path="", nulled=None):
    """A copy of ``obj`` that JSON can hold: numpy scalars and arrays as floats and lists, tuples as
    lists, non-finite floats as None (their dotted paths appended to ``nulled``)."""
    if nulled is None:
        nulled = []
    if isinstance(obj, dict):
        return {str(k): jsonable(v, f"{path}.{k}" if path else str(k), nulled) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v, f"{path}[{i}]", nulled) for i, v in enumerate(obj)]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):
        return jsonable(obj.tolist(), path, nulled)
    if isinstance(obj, str):  # lone surrogates (undecodable file names) cannot be encoded: replaced
        return obj.encode("utf-8", "surrogateescape").decode("utf-8", "replace")
    if isinstance(obj, bool) or obj is None or isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        if math.isfinite(obj):
            return obj
        nulled.append(path)
        return None
    try:
        return jsonable(float(obj), path, nulled)
    except (TypeError, ValueError):
        return str(obj)


def _plain(obj):
    """json's ``default``: numpy scalars and arrays, tuples."""
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def dumps_json(obj, indent=None) -> str:
    """JSON text of an object; non-finite numbers become null and a top-level ``"non_finite"`` list
    names where (a note for the reader)."""
    try:  # the common case: everything finite
        return json.dumps(obj, indent=indent, allow_nan=False, default=_plain)
    except (ValueError, TypeError):
        pass
    nulled: list = []
    clean = jsonable(obj, "", nulled)
    if nulled and isinstance(clean, dict):
        clean["non_finite"] = {"note": "non-finite values (NaN or infinity) written as null", "keys": nulled[:100]}
    return json.dumps(clean, indent=indent, allow_nan=False)


# -- atomic files --------------------------------------------------------------------------------

def atomic_write_bytes(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename); the
    file gets the umask's mode."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.synth-tmp-{os.getpid()}-{secrets.token_hex(4)}"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    """Write text (UTF-8) atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path, obj) -> Path:
    """Write an object as indented JSON atomically (non-finite numbers as null, with a note)."""
    return atomic_write_text(path, dumps_json(obj, indent=2) + "\n")


def figure_png(fig) -> bytes:
    """A matplotlib figure as PNG bytes (the figure is closed)."""
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def save_figure(fig, path) -> Path:
    """Save a matplotlib figure as PNG atomically and close it."""
    return atomic_write_bytes(path, figure_png(fig))


def csv_text(rows, fieldnames=None) -> str:
    """CSV text of a list of dicts (header from the first row) or of a header and rows."""
    import csv
    import io

    buf = io.StringIO()
    if fieldnames is None:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else [])
        w.writeheader()
        w.writerows(rows)
    else:
        w = csv.writer(buf)
        w.writerow(fieldnames)
        w.writerows(rows)
    return buf.getvalue()


def toml_text(data: dict) -> str:
    """TOML text through tomli-w (never string formatting): quotes, backslashes and newlines escaped."""
    import tomli_w

    return tomli_w.dumps(jsonable(data))


# -- folders -------------------------------------------------------------------------------------

def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False where not available."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(-100, os.fsencode(a), -100, os.fsencode(b), 2) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def is_synth_folder(path: Path) -> bool:
    return (Path(path) / MARKER).is_file()


def _usable(path: Path, force: bool, what: str):
    """Refuse a path that is a file, a symbolic link, or a folder synth did not make (unless force)."""
    if path.is_symlink():
        raise ProblemError("<command line>", "--out", f"{what} that is a real folder, not a symbolic link",
                           f"{path}, a symbolic link")
    if path.exists() and not path.is_dir():
        raise ProblemError("<command line>", "--out", f"{what} (a folder)", f"{path}, which is a file")
    if path.is_dir() and not force and not is_synth_folder(path) and any(path.iterdir()):
        raise ProblemError("<command line>", "--out",
                           f"{what}: an empty folder or one synth made (pass --force to write into it anyway)",
                           f"{path}, which holds files synth did not write")


def _manifest(folder: Path) -> set | None:
    """The names a synth folder's last run wrote (from its marker), or None (no marker, or an old one)."""
    try:
        data = json.loads((folder / MARKER).read_text())
    except (OSError, ValueError):
        return None
    names = data.get("files") if isinstance(data, dict) else None
    return set(names) if isinstance(names, list) else None


def _carry(old: Path, new: Path) -> None:
    """Move into ``new`` what ``old`` holds beyond its own run's files: other commands' folders and
    anything a user put there (never a file of the run ``old`` was, which ``new`` replaces)."""
    own = _manifest(old)
    for entry in old.iterdir():
        if entry.name == MARKER or (new / entry.name).exists() or entry.is_symlink():
            continue
        if own is None:  # a folder of an older synth: its sub-folders are the other commands'
            if not (entry.is_dir() and is_synth_folder(entry)):
                continue
        elif entry.name in own:
            continue
        os.rename(entry, new / entry.name)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        try:
            path.unlink()
        except OSError:
            pass


def recover(base: Path, stem: str, target: Path) -> None:
    """Clean the stale stages (``.<stem>.synth-stage-<pid>-...`` of dead runs) in ``base``, putting back
    into ``target`` what a swap killed half way left in them; and stale temporary files."""
    if not base.is_dir():
        return
    for entry in base.iterdir():
        m = _STAGE.fullmatch(entry.name)
        if not m or m.group("name") != stem or _alive(int(m.group("pid"))):
            continue
        if entry.is_dir() and not entry.is_symlink() and target.is_dir():
            _carry(entry, target)
        _remove(entry)
    for folder in (base, target) if target.is_dir() else (base,):
        for entry in folder.iterdir():
            m = _TMP.fullmatch(entry.name)
            if m and not _alive(int(m.group("pid"))):
                _remove(entry)


class _Lock:
    """An exclusive lock on a folder (flock on its descriptor: no file is made) while a result is swapped."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.fd = None

    def __enter__(self):
        import fcntl

        try:
            self.fd = os.open(self.folder, os.O_RDONLY)
            fcntl.flock(self.fd, fcntl.LOCK_EX)
        except OSError:
            self.fd = None
        return self

    def __exit__(self, *exc):
        if self.fd is not None:
            os.close(self.fd)  # closing releases the lock


def _is_cwd_or_above(path: Path) -> bool:
    try:
        cwd = Path(os.path.realpath(os.getcwd()))
    except OSError:
        return False
    real = Path(os.path.realpath(path))
    return real == cwd or real in cwd.parents


class Output:
    """The output folder of one command run, staged and swapped in whole (see the module docstring).

    Parameters
    ----------
    target : the folder the results end up in
    force : write into a folder synth did not make (file by file; nothing else in it touched)
    root : the problem's results root when ``target`` is a sub-folder of it (checked and made too)

    The target (and root) are checked on construction, before anything is created: a file on the path,
    a symbolic link, the working directory or a folder above it, or a folder synth did not make (unless
    ``force``) is refused. Files are written into a stage beside the root (``.<root>[.<sub>].synth-stage-
    <pid>-<token>``); :meth:`commit` swaps it in, carrying over what the folder holds beyond the files of
    its own last run (other commands' folders, a user's files); :meth:`abort` drops it.
    """

    def __init__(self, target, force: bool = False, root=None):
        self.target = Path(os.path.abspath(target))
        self.root = Path(os.path.abspath(root)) if root is not None else None
        self.force = force
        for folder in [p for p in (self.root, self.target) if p is not None]:
            real = Path(os.path.realpath(folder))
            for ancestor in reversed(real.parents):
                if ancestor.exists() and not ancestor.is_dir():
                    raise ProblemError("<command line>", "--out", "a path through folders",
                                       f"{ancestor}, which is a file")
            if _is_cwd_or_above(folder):
                raise ProblemError("<command line>", "--out", "a results folder that is not the working directory "
                                   "or a folder above it", str(folder))
            _usable(folder, force, "the results folder")
        self.direct = self.target.is_dir() and not is_synth_folder(self.target) and any(self.target.iterdir())
        top = self.root or self.target
        self.base = top.parent
        self.stem = top.name if self.target == top else f"{top.name}.{self.target.name}"
        self._stage = None
        self.written: list = []

    def __repr__(self):
        return f"<Output {self.target}>"

    @property
    def stage(self) -> Path:
        """The folder files are written to (made on first use)."""
        if self._stage is None:
            self.base.mkdir(parents=True, exist_ok=True)
            recover(self.base, self.stem, self.target)
            stage = self.base / f".{self.stem}.synth-stage-{os.getpid()}-{secrets.token_hex(4)}"
            stage.mkdir(mode=0o777)
            self._stage = stage
        return self._stage

    def path(self, name: str) -> Path:
        """The path of an output file: the name fully matched, the path inside the stage."""
        if not SAFE_FILE.fullmatch(name) or name == MARKER:
            raise ProblemError("<command line>", None, "an output file name of letters, digits, '-', '_' and a suffix",
                               repr(name)[:80])
        stage = self.stage
        if not stage.is_dir():
            raise OSError(errno.ENOENT, "the staging folder was removed (another run on the same folder?)", str(stage))
        path = stage / name
        if Path(os.path.realpath(path)).parent != Path(os.path.realpath(stage)):
            raise ProblemError("<command line>", None, "an output path inside the results folder", str(path))
        if name not in self.written:
            self.written.append(name)
        return path

    def write_bytes(self, name: str, data: bytes) -> Path:
        return atomic_write_bytes(self.path(name), data)

    def write_text(self, name: str, text: str) -> Path:
        return self.write_bytes(name, text.encode("utf-8", "backslashreplace"))

    def write_json(self, name: str, obj, indent: int | None = None) -> Path:
        """JSON on one line by default (the fast encoder: result files hold long curves); ``indent`` for
        files people read and edit (a solution.json)."""
        return self.write_text(name, dumps_json(obj, indent=indent) + "\n")

    def write_toml(self, name: str, data: dict) -> Path:
        return self.write_text(name, toml_text(data))

    def write_csv(self, name: str, rows, fieldnames=None) -> Path:
        return self.write_text(name, csv_text(rows, fieldnames))

    def write_figure(self, name: str, fig) -> Path:
        return self.write_bytes(name, figure_png(fig))

    def commit(self) -> Path:
        """Swap the staged folder in whole (or, into a user's folder with ``force``, move its files in)."""
        stage = self.stage
        with _Lock(self.base):
            if self.root is not None and self.root != self.target:
                _make_synth_folder(self.root)
            if self.direct:
                for name in self.written:
                    os.replace(stage / name, self.target / name)
                shutil.rmtree(stage, ignore_errors=True)
            else:
                _write_marker(stage, self.written)
                if self.target.exists():
                    if not _exchange(stage, self.target):
                        old = self.base / stage.name.replace("synth-stage", "synth-old")
                        os.rename(self.target, old)
                        os.rename(stage, self.target)
                        stage = old
                    _carry(stage, self.target)  # stage now holds the previous result
                    shutil.rmtree(stage, ignore_errors=True)
                else:
                    os.rename(stage, self.target)
        self._stage = None
        return self.target

    def abort(self) -> None:
        """Drop the staged files (the previous result stays)."""
        if self._stage is not None:
            shutil.rmtree(self._stage, ignore_errors=True)
        self._stage = None

    def keep_partial(self, suffix: str = "interrupted") -> Path | None:
        """Keep what an interrupted run finished, beside the previous result: ``<target>.<suffix>``."""
        if self._stage is None or self.direct or not self.written:
            self.abort()
            return None
        dest = self.target.parent / f"{self.target.name}.{suffix}"
        with _Lock(self.base):
            if self.root is not None and self.root != self.target:
                _make_synth_folder(self.root)
            _write_marker(self._stage, self.written)
            if dest.exists() and is_synth_folder(dest) and not dest.is_symlink():
                shutil.rmtree(dest, ignore_errors=True)
            if dest.exists():
                self.abort()
                return None
            os.rename(self._stage, dest)
        self._stage = None
        return dest


def _write_marker(folder: Path, files=()):
    from synth import __version__

    atomic_write_text(folder / MARKER, json.dumps({"tool": "synth", "version": __version__,
                                                   "files": sorted(files)}) + "\n")


def _make_synth_folder(folder: Path):
    if folder.is_dir():
        return
    folder.mkdir(parents=True, exist_ok=True)
    _write_marker(folder)


def prepare_output_dir(path, force: bool = False) -> Path:
    """Make (or reuse) a results folder for files written one by one (notebooks, benchmarks).

    A folder that exists, is not empty and was not made by synth is refused unless ``force``.
    """
    path = Path(os.path.abspath(path))
    _usable(path, force, "the results folder")
    if not path.exists():
        _make_synth_folder(path)
    return path


# -- reading data files --------------------------------------------------------------------------

#: Largest data file read, bytes.
MAX_DATA_BYTES = 64 * 1024 * 1024


def read_text_file(path, what: str = "text file", max_bytes: int = MAX_DATA_BYTES) -> str:
    """The text of a regular UTF-8 file of at most ``max_bytes`` (a leading BOM dropped).

    A missing, special (FIFO, device, directory: refused before opening), oversized, binary or
    non-UTF-8 file is a one-line ProblemError naming it.
    """
    import stat

    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise ProblemError(p, None, f"an existing {what}", "no such file") from None
    except OSError as err:
        raise ProblemError(p, None, f"a readable {what}", err.strerror or str(err)) from None
    except ValueError:  # a NUL character in the path
        raise ProblemError(repr(str(path))[:80], None, f"a {what} path", "a NUL character in it") from None
    if stat.S_ISDIR(st.st_mode):
        raise ProblemError(p, None, f"a {what}", "a directory")
    if not stat.S_ISREG(st.st_mode):
        raise ProblemError(p, None, f"a regular {what}", "a FIFO, socket or device")
    if st.st_size > max_bytes:
        raise ProblemError(p, None, f"a {what} of at most {max_bytes} bytes", f"{st.st_size} bytes")
    try:
        raw = p.read_bytes()
    except OSError as err:
        raise ProblemError(p, None, f"a readable {what}", err.strerror or str(err)) from None
    if b"\x00" in raw:
        raise ProblemError(p, None, f"a text {what}", "binary content")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ProblemError(p, None, f"a UTF-8 {what}", f"undecodable bytes at offset {err.start}") from None


def read_numeric_csv(path, min_columns: int = 2, min_rows: int = 2, max_rows: int | None = None):
    """Read a CSV of numbers with an optional header row (``#`` lines are comments).

    Returns (header as lower-case names or None, data as a 2-D float array). Refused with a
    one-line ProblemError naming the file: a missing, special, binary or non-UTF-8 file, rows of
    different lengths, fewer than ``min_columns`` columns or ``min_rows`` rows, text or non-finite
    numbers in the data.
    """
    import csv
    import io

    import numpy as np

    p = Path(path)
    text = read_text_file(p, "CSV file", MAX_DATA_BYTES)
    rows = [r for r in csv.reader(io.StringIO(text)) if r and not r[0].lstrip().startswith("#")]
    if max_rows is not None and len(rows) > max_rows + 1:
        raise ProblemError(p, None, f"at most {max_rows} rows of data", f"{len(rows) - 1} rows")
    header = None
    if rows and not _is_number(rows[0][0]):
        header = [c.strip().lower() for c in rows[0]]
        rows = rows[1:]
    width = len(header) if header else (len(rows[0]) if rows else 0)
    if width < min_columns:
        raise ProblemError(p, "header" if header else None, f"at least {min_columns} columns", f"{width}")
    for n, r in enumerate(rows, 2 if header else 1):
        if len(r) != width:
            raise ProblemError(p, f"line {n}", f"{width} columns", f"{len(r)}")
    try:
        data = np.array([[float(x) for x in r] for r in rows], float).reshape(-1, width)
    except ValueError as err:
        raise ProblemError(p, None, "numbers below the header", str(err)[:80]) from None
    if not np.all(np.isfinite(data)):
        bad = int(np.argwhere(~np.isfinite(data))[0][0]) + (2 if header else 1)
        raise ProblemError(p, f"line {bad}", "finite numbers", "NaN or infinity")
    if len(data) < min_rows:
        raise ProblemError(p, None, f"at least {min_rows} rows of data", f"{len(data)}")
    return header, data


def _is_number(s) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False
