"""The resumable store of a sweep: an append-only journal of finished points, and the table's files.

The journal is one JSON line per finished task (a point's row and the raw result its neighbour
warm-starts from, or an anchor), appended, flushed and synced to disk as each task finishes, in
``<folder>/<sweep hash>.jsonl``. The hash covers the problem, the sweep (axes, front, range, chain)
and the code that computes the answers, not the number of workers or the scheduler, so a re-run of
the same sweep finds its journal and solves only what is missing; a line cut short by a kill is
ignored. Floats are written with ``repr`` and read back exactly, so a resumed chain warm-starts from
the very numbers an uninterrupted one would.

Each line is sealed with an HMAC-SHA256 under a secret of that journal alone, kept beside it in
``<sweep hash>.key`` (32 random bytes, made with ``O_EXCL``, mode 0600). A line is taken only when the
key file is a regular file of this user that nobody else can read or write, the line's seal matches
and its values have the shape and ranges synth writes (:func:`_valid_record`); anything else (a
missing, foreign or readable key, an edited or re-sealed line, a forged anchor) is computed again,
and an unusable key is replaced by a new one with the first finished point.

A record's design, design columns and warm start must have the sizes of its own point's problem (its NLP's
variables and spring groups, :meth:`synth.explore.plan.Plan.shape_of`): a line of another point's layout is
computed again, never used as a start. A cam point's record has the cam's design columns and figures
(:mod:`synth.explore.cam`, its shape a :class:`~synth.explore.cam.CamShape`: the lift's knots of its problem) and
no primal-dual warm start (its neighbour starts from its design).

The journal's entries are versioned by the hash: it covers the tool's version and the source of every
module an answer comes from (:func:`code_fingerprint`), so a journal written by other code is never
resumed (its points are solved again). A row without the built unit's columns (``max_force_error_built``,
``hysteresis_max``; a journal written before they were columns) is still taken: the table fills them from
the row's design (:func:`synth.explore.table.filled`), and an anchor without its built error is taken as
it is (the caps are made of its spring energy alone).

The table is written as Parquet (pyarrow) beside a JSON metadata file (problem hash, tool version,
axes, fronts, columns with their units, the error column of the fronts: ``force_error_column``).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import hmac
import json
import math
import os
import re
import secrets
import stat
from pathlib import Path
from typing import IO

from synth import __version__
from synth.errors import ProblemError
from synth.explore import cam as cam_sweep
from synth.explore.front import error_column_of
from synth.explore.plan import Plan, problem_key
from synth.explore.point import WARM_FIELDS, design_columns
from synth.explore.table import BUILT_COLUMNS, OBJECTIVES, column_units
from synth.io import prepare_output_dir
from synth.optimise.variables import NAMES
from synth.units import KINDS

#: The shape of a record of a one-group problem: its NLP's variables and its spring groups.
ONE_GROUP = (len(NAMES), 1)


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """A hash of the source of every module a sweep's answers come from."""
    root = Path(__file__).resolve().parents[1]
    files = sorted(
        list((root / "model").glob("*.py"))
        + list((root / "optimise").glob("*.py"))
        + list((root / "explore").glob("*.py"))
        + list((root / "problem").glob("*.py"))
        + [
            root / "requirements.py",
            root / "evaluation.py",
            root / "checks.py",
            root / "units.py",
            root / "materials.py",
        ]
    )
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def sweep_hash(plan: Plan) -> str:
    """The identity of a sweep: problem, axes, front, front range, chain length, tool and code."""

    problem = plan.problem.to_dict()
    problem.pop("sweep", None)
    spec = plan.spec
    data = {
        "problem": problem,
        "axes": [ax.spec() for ax in plan.axes],
        "front": spec.front,
        "front_range": list(spec.front_range) if spec.front_range else None,
        "chain": spec.chain,
        "registry": list(plan.registry.names),
        "version": __version__,
        "code": code_fingerprint(),
    }
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:20]


#: Bytes of a journal's secret.
KEY_BYTES = 32
_KEY_TEXT = re.compile(rb"[0-9a-f]{%d}\n?" % (2 * KEY_BYTES))


def _seal(secret: bytes, body: bytes) -> str:
    """The HMAC-SHA256 of a record's JSON under the journal's secret."""
    return hmac.new(secret, b"synth-journal\0" + body, hashlib.sha256).hexdigest()


def _body(record) -> bytes:
    return json.dumps(record, allow_nan=True, sort_keys=True).encode()


def _sealed(record: dict, secret: bytes) -> bytes:
    """A record as one JSON line with its seal (``"sum"``)."""
    return json.dumps({"sum": _seal(secret, _body(record)), "record": record}, allow_nan=True, sort_keys=True).encode()


def read_key(path) -> bytes | None:
    """A journal's secret from its key file, or None unless the file is a regular file (not a link) of
    this user that nobody else can read or write, holding one key as synth writes it."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except (OSError, ValueError):
        return None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o077:
            return None
        data = os.read(fd, 4 * KEY_BYTES)
    except OSError:
        return None
    finally:
        os.close(fd)
    return bytes.fromhex(data[: 2 * KEY_BYTES].decode()) if _KEY_TEXT.fullmatch(data) else None


def _new_key(path) -> bytes:
    """A new secret written to a key file that did not exist (``O_EXCL``, mode 0600, synced)."""
    secret = secrets.token_bytes(KEY_BYTES)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0), 0o600)
    try:
        os.write(fd, secret.hex().encode() + b"\n")
        os.fsync(fd)
    finally:
        os.close(fd)
    return secret


# -- what a line may hold: the shapes and ranges synth writes ------------------------------------------

_STATUSES = ("optimal", "infeasible", "failed")
_ANCHOR_ID = re.compile(r"g\d{1,9}\.(?:lo|hi)")
_POINT_ID = re.compile(r"g\d{1,9}(?:\.f\d{1,9})?")
_MARGIN = re.compile(r"margin\..{1,200}", re.S)  # any requirement's name
#: Largest magnitude of an objective, a design value or a time in a line (far beyond any real one).
_LARGEST = 1e12
#: Longest vector of a warm start in a line.
_LONGEST = 1_000_000


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _finite(v, lo=-_LARGEST, hi=_LARGEST) -> bool:
    return _number(v) and math.isfinite(v) and lo <= v <= hi


def _count(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 10**9


def _vector(v, n=None) -> bool:
    return (
        isinstance(v, list)
        and 0 < len(v) <= _LONGEST
        and (n is None or len(v) == n)
        and all(_finite(x, -1e300, 1e300) for x in v)
    )


def _objectives_ok(obj: dict) -> bool:
    """The objectives of a record (and the built unit's columns it has: a record written before they were
    columns has none, see :func:`synth.explore.table.filled`): finite and non-negative when optimal (they
    bound a front's caps), numbers otherwise."""
    names = ["max_force_error", "spring_energy_max", *(c for c in BUILT_COLUMNS if c in obj)]
    if obj["status"] == "optimal":
        return all(_finite(obj[c], 0.0) for c in names)
    return all(_number(obj[c]) for c in names)


#: The keys of an anchor record: all of them, less the built error (an anchor written before it was kept).
_ANCHOR_KEYS = {"status", "max_force_error", "spring_energy_max", "design", "iterations", "solve_time_s"}
_ANCHOR_KEYS_NOW = _ANCHOR_KEYS | {"max_force_error_built"}


def _anchor_ok(a, n_names: int = len(NAMES)) -> bool:
    if not isinstance(a, dict) or set(a) not in (_ANCHOR_KEYS, _ANCHOR_KEYS_NOW) or a["status"] not in _STATUSES:
        return False
    if a["status"] == "optimal":  # the front's caps are made of it: an energy a problem file may hold
        lo, hi = KINDS["energy"].span
        if not _finite(a["spring_energy_max"], lo, hi):
            return False
    design = a["design"]
    design_ok = (
        isinstance(design, list)
        and len(design) == n_names
        and all((_finite(x) if a["status"] == "optimal" else _number(x)) for x in design)
    )  # a chain starts from it
    return _objectives_ok(a) and design_ok and _count(a["iterations"]) and _finite(a["solve_time_s"], 0.0)


def _row_ok(row, n_groups: int | cam_sweep.CamShape = 1) -> bool:

    cam = isinstance(n_groups, cam_sweep.CamShape)
    if isinstance(n_groups, cam_sweep.CamShape):
        columns = cam_sweep.design_columns(n_groups.profile_points)
    else:
        columns = design_columns(n_groups)
    fixed = {
        "status",
        *OBJECTIVES,
        *columns,
        "iterations",
        "solve_time_s",
        "passed",
        "warm_started",
        "refinements",
        "ipopt_status",
    }
    if cam:
        fixed |= {*BUILT_COLUMNS, *cam_sweep.METRICS}
    if not isinstance(row, dict) or not fixed <= set(row) or row["status"] not in _STATUSES:
        return False
    if cam and (not _count(row["followers"]) or any(not _number(row[c]) for c in cam_sweep.METRICS)):
        return False
    optional = set(BUILT_COLUMNS)  # a row written before the built unit's columns has none of them
    if not all(
        isinstance(k, str) and (k in fixed or k in optional or (_MARGIN.fullmatch(k) and _number(v)))
        for k, v in row.items()
    ):
        return False
    design = [row[c] for c in columns]
    design_ok = all(_finite(v) for v in design) if row["status"] == "optimal" else all(_number(v) for v in design)
    return (
        design_ok
        and _objectives_ok(row)
        and isinstance(row["passed"], bool)
        and isinstance(row["warm_started"], bool)
        and _count(row["iterations"])
        and _count(row["refinements"])
        and _finite(row["solve_time_s"], 0.0)
        and isinstance(row["ipopt_status"], str)
        and len(row["ipopt_status"]) <= 200
    )


def _warm_ok(warm, row, n_names: int = len(NAMES)) -> bool:

    if warm is None:
        return True
    return (
        isinstance(warm, dict)
        and set(warm) == set(WARM_FIELDS)
        and row["status"] == "optimal"
        and _vector(warm["design_si"], n_names)
        and _vector(warm["x"])
        and _vector(warm["lam_x"], len(warm["x"]))
        and len(warm["x"]) >= n_names
        and (warm["lam_g"] == [] or _vector(warm["lam_g"]))
    )


def _valid_record(record, shape=None) -> bool:
    """True when a record has the shape and ranges of one synth writes: an anchor
    ``{"id": "g<i>.lo|hi", "anchor": {...}}`` or a point ``{"id": "g<i>[.f<j>]", "row": {...}, "warm": ...}``;
    its design, design columns and warm start of the sizes ``shape(id)`` gives, (NLP variables, spring groups)
    of the task's problem (:meth:`synth.explore.plan.Plan.shape_of`; None: not a task of the sweep), or of one
    spring group without ``shape``."""
    if not isinstance(record, dict) or not isinstance(record.get("id"), str):
        return False
    if shape is None:
        n_names, n_groups = ONE_GROUP
    else:
        if not (_ANCHOR_ID.fullmatch(record["id"]) or _POINT_ID.fullmatch(record["id"])):
            return False
        expected = shape(record["id"])
        if expected is None:
            return False
        n_names, n_groups = expected
    if set(record) == {"id", "anchor"}:
        return bool(_ANCHOR_ID.fullmatch(record["id"])) and _anchor_ok(record["anchor"], n_names)
    if set(record) == {"id", "row", "warm"}:
        return (
            bool(_POINT_ID.fullmatch(record["id"]))
            and _row_ok(record["row"], n_groups)
            and _warm_ok(record["warm"], record["row"], n_names)
        )
    return False


def _verified(line: bytes, secret: bytes, shape=None):
    """The record of a journal line whose seal matches under ``secret`` and whose values are valid, or None."""
    try:
        outer = json.loads(line)
        record, seal = outer["record"], outer["sum"]
        if not isinstance(seal, str) or not hmac.compare_digest(_seal(secret, _body(record)), seal):
            return None
    except (ValueError, TypeError, KeyError, RecursionError):
        return None
    try:
        return record if _valid_record(record, shape) else None
    except (TypeError, ValueError, KeyError, OverflowError):
        return None


class Journal:
    """The append-only journal of one sweep in a folder (see the module docstring); ``shape``: the sizes a
    record of each task id must have (:meth:`synth.explore.plan.Plan.shape_of`; default: one spring group)."""

    def __init__(self, folder, key: str, root=None, shape=None):
        self.shape = shape
        self.folder = Path(folder)
        self.root = Path(root) if root is not None else None
        self.path = self.folder / f"{key}.jsonl"
        self.key_path = self.folder / f"{key}.key"
        self._fh: IO[bytes] | None = None
        self._secret: bytes | None = None

    def load(self) -> dict:
        """The finished records by id. Without a usable key (missing, not this user's, readable or
        writable by others) every point is computed again; so is a line cut short by a kill, a line whose
        seal does not match (edited, corrupt, or sealed without this journal's key) or whose values are
        not of the shape and ranges synth writes."""
        out: dict[str, dict] = {}
        with self._open(os.O_RDONLY) as fh:
            if fh is None:
                return out
            secret = read_key(self.key_path)
            if secret is None:
                return out
            self._secret = secret
            for line in fh:
                record = _verified(line, secret, self.shape)
                if record is not None:
                    out[record["id"]] = record
        return out

    def _usable_key(self) -> bytes:
        """This journal's secret: the key file's, or (when it is missing or not to be trusted) a new one
        in a new key file. A key file that cannot be replaced is a one-line error."""
        secret = read_key(self.key_path)
        if secret is not None:
            return secret
        try:
            try:
                os.unlink(self.key_path)  # a foreign, readable, damaged key (or a link): never used
            except FileNotFoundError:
                pass
            return _new_key(self.key_path)
        except FileExistsError:  # another run of this sweep made it just now
            secret = read_key(self.key_path)
            if secret is not None:
                return secret
            err = "a key file that is not this user's alone"
        except OSError as e:
            err = e.strerror or str(e)
        raise ProblemError(self.key_path, None, "a sweep journal key of this user (mode 0600)", err)

    def _open(self, flags: int) -> contextlib.nullcontext[None] | IO[bytes]:
        """The journal opened without following a link and only if it is a regular file (None when absent)."""

        try:
            fd = os.open(self.path, flags | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0), 0o666)
        except FileNotFoundError:
            return contextlib.nullcontext(None)
        except OSError as err:
            raise ProblemError(
                self.path, None, "a sweep journal that is a regular file", err.strerror or str(err)
            ) from None
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise ProblemError(self.path, None, "a sweep journal that is a regular file", "a FIFO, device or folder")
        return os.fdopen(fd, "ab" if flags & os.O_APPEND else "rb")

    def append(self, record: dict) -> None:
        """Write one finished record (with its seal) and sync it to disk."""
        if self._fh is None:  # the folders are made with the first finished point, not before
            if self.root is not None:
                prepare_output_dir(self.root, force=True)
            prepare_output_dir(self.folder, force=True)
            self._secret = self._usable_key()
            opened = self._open(os.O_WRONLY | os.O_APPEND | os.O_CREAT)
            assert not isinstance(opened, contextlib.nullcontext)  # O_CREAT: the journal is never absent
            self._fh = opened
            # a line cut short by a kill: end it, so the next record starts on a line of its own
            if self._fh.tell() > 0 or os.fstat(self._fh.fileno()).st_size > 0:
                with open(self.path, "rb") as fh:
                    fh.seek(-1, os.SEEK_END)
                    if fh.read(1) != b"\n":
                        self._fh.write(b"\n")
        assert self._secret is not None  # set with the journal's file
        self._fh.write(_sealed(record, self._secret) + b"\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def lines(self) -> int:
        """Lines in the journal (a test counts recomputed points by them)."""
        if not self.path.is_file():
            return 0
        with open(self.path, "rb") as fh:
            return sum(1 for _ in fh)


def metadata(plan: Plan, frame, key: str) -> dict:
    """The JSON metadata of a sweep table."""

    fronts = []
    knee_of = {}
    if plan.spec.front and "knee" in frame.columns and "point" in frame.columns:
        for pid in frame.loc[frame["knee"], "point"]:
            knee_of[str(pid).partition(".")[0]] = str(pid)
    for g in plan.groups:
        if plan.spec.front:
            entry = {
                "inputs": g.inputs,
                "caps": list(g.caps) if g.caps is not None else None,
                "knee": knee_of.get(f"g{g.index}"),
            }
            if g.anchors:
                entry["anchors"] = {
                    w: {
                        k: a[k]
                        for k in ("status", "max_force_error", "spring_energy_max", "max_force_error_built")
                        if k in a
                    }
                    for w, a in g.anchors.items()
                }
            fronts.append(entry)
    return {
        "tool": "synth",
        "version": __version__,
        "problem": plan.problem.name,
        "problem_hash": problem_key(plan.problem),
        "sweep_hash": key,
        "name": frame.attrs.get("synth", {}).get("name"),
        "rows": len(frame),
        "statuses": {str(k): int(v) for k, v in frame["status"].value_counts().sort_index().items()},
        "passed": int(frame["passed"].sum()),
        "axes": [
            {"key": ax.key, "name": ax.name, "unit": column_units().get(ax.key, ax.kind), "values": list(ax.values)}
            for ax in plan.axes
        ],
        "front": plan.spec.front,
        "front_range": list(plan.spec.front_range) if plan.spec.front_range else None,
        "chain": plan.spec.chain,
        "fronts": fronts,
        "requirements": list(plan.registry.names),
        "columns": {c: column_units().get(c, "") for c in frame.columns},
        "force_error_column": error_column_of(plan.problem),
        "force_error_measure": plan.problem.objective.force_error_measure,
        "problem_tables": frame.attrs.get("synth", {}).get("problem"),
    }
