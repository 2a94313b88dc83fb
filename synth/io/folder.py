"""The results folder: names checked, outputs staged and swapped in whole under a lock.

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
import fcntl
import json
import os
import re
import secrets
import shutil
from pathlib import Path

from synth import __version__
from synth.errors import ARGUMENT, ProblemError
from synth.io.encode import csv_text, dumps_json, figure_png, toml_text
from synth.io.files import atomic_write_bytes, atomic_write_text

#: A file synth puts in each results folder it makes; a folder without it is the user's.
MARKER = ".synth-results"
#: Names that become paths: problem and scenario names, data stems.
SAFE_NAME = re.compile(r"[A-Za-z0-9_-]{1,64}")
#: File names synth writes: a safe name with up to two short suffixes.
SAFE_FILE = re.compile(r"[A-Za-z0-9_-]{1,64}(\.[A-Za-z0-9]{1,8}){0,2}")
_STAGE = re.compile(r"\.(?P<name>.+)\.synth-(?:stage|old)-(?P<pid>\d+)-[0-9a-f]+")
_TMP = re.compile(r"\..+\.synth-tmp-(?P<pid>\d+)-[0-9a-f]+")


def check_name(name: str, file=ARGUMENT, key=None, what="a name") -> str:
    """A name that becomes a path: letters, digits, '-' and '_' (1 to 64), a full match."""
    if not isinstance(name, str) or not SAFE_NAME.fullmatch(name):
        raise ProblemError(file, key, f"{what} of letters, digits, '-' and '_' only (1 to 64 of them)", repr(name)[:80])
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


#: renameat2(2): a path relative to the working directory, and the flag that swaps two paths atomically.
AT_FDCWD = -100
RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False where not available."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def is_synth_folder(path: Path) -> bool:
    return (Path(path) / MARKER).is_file()


def _usable(path: Path, force: bool, what: str):
    """Refuse a path that is a file, a symbolic link, or a folder synth did not make (unless force): a
    ProblemError naming the argument ``out`` (the command line's ``--out``)."""
    if path.is_symlink():
        raise ProblemError(
            ARGUMENT, "out", f"{what} that is a real folder, not a symbolic link", f"{path}, a symbolic link"
        )
    if path.exists() and not path.is_dir():
        raise ProblemError(ARGUMENT, "out", f"{what} (a folder)", f"{path}, which is a file")
    if path.is_dir() and not force and not is_synth_folder(path) and any(path.iterdir()):
        raise ProblemError(
            ARGUMENT,
            "out",
            f"{what}: an empty folder or one synth made (pass force=True to write into it anyway)",
            f"{path}, which holds files synth did not write",
        )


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
                    raise ProblemError(ARGUMENT, "out", "a path through folders", f"{ancestor}, which is a file")
            if _is_cwd_or_above(folder):
                raise ProblemError(
                    ARGUMENT,
                    "out",
                    "a results folder that is not the working directory or a folder above it",
                    str(folder),
                )
            _usable(folder, force, "the results folder")
        self.direct = self.target.is_dir() and not is_synth_folder(self.target) and any(self.target.iterdir())
        top = self.root or self.target
        self.base = top.parent
        self.stem = top.name if self.target == top else f"{top.name}.{self.target.name}"
        self._stage: Path | None = None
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
            raise ProblemError(
                ARGUMENT, None, "an output file name of letters, digits, '-', '_' and a suffix", repr(name)[:80]
            )
        stage = self.stage
        if not stage.is_dir():
            raise OSError(errno.ENOENT, "the staging folder was removed (another run on the same folder?)", str(stage))
        path = stage / name
        if Path(os.path.realpath(path)).parent != Path(os.path.realpath(stage)):
            raise ProblemError(ARGUMENT, None, "an output path inside the results folder", str(path))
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

    atomic_write_text(
        folder / MARKER, json.dumps({"tool": "synth", "version": __version__, "files": sorted(files)}) + "\n"
    )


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
