"""The resumable store of a sweep: an append-only journal of finished points, and the table's files.

The journal is one JSON line per finished task (a point's row and the raw result its neighbour
warm-starts from, or an anchor), appended, flushed and synced to disk as each task finishes, in
``<folder>/<sweep hash>.jsonl``. The hash covers the problem, the sweep (axes, front, range, chain)
and the code that computes the answers, not the number of workers or the scheduler, so a re-run of
the same sweep finds its journal and solves only what is missing; a line cut short by a kill is
ignored. Floats are written with ``repr`` and read back exactly, so a resumed chain warm-starts from
the very numbers an uninterrupted one would.

The table is written as Parquet (pyarrow) beside a JSON metadata file (problem hash, tool version,
axes, fronts, columns with their units).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from pathlib import Path

from synth.errors import ProblemError

from synth.explore.plan import Plan, problem_key


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """A hash of the source of every module a sweep's answers come from."""
    root = Path(__file__).resolve().parents[1]
    files = sorted(list((root / "model").glob("*.py")) + list((root / "optimise").glob("*.py"))
                   + list((root / "explore").glob("*.py")) + list((root / "problem").glob("*.py"))
                   + [root / "requirements.py", root / "evaluation.py", root / "checks.py", root / "units.py",
                      root / "materials.py"])
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def sweep_hash(plan: Plan) -> str:
    """The identity of a sweep: problem, axes, front, front range, chain length, tool and code."""
    from synth import __version__

    problem = plan.problem.to_dict()
    problem.pop("sweep", None)
    spec = plan.spec
    data = {"problem": problem, "axes": [ax.spec() for ax in plan.axes], "front": spec.front,
            "front_range": list(spec.front_range) if spec.front_range else None, "chain": spec.chain,
            "registry": list(plan.registry.names), "version": __version__, "code": code_fingerprint()}
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:20]


def _digest(body: bytes) -> str:
    return hashlib.sha256(b"synth-journal\0" + body).hexdigest()[:32]


def _sealed(record: dict) -> bytes:
    """A record as one JSON line with a checksum of its content (``"sum"``)."""
    body = json.dumps(record, allow_nan=True, sort_keys=True).encode()
    return json.dumps({"sum": _digest(body), "record": record}, allow_nan=True, sort_keys=True).encode()


_ANCHOR_KEYS = {"status": str, "max_force_error": float, "spring_energy_max": float, "design": list}


def _verified(line: bytes):
    """The record of a journal line whose checksum matches and whose shape is a point's or an anchor's."""
    try:
        outer = json.loads(line)
        record = outer["record"]
        if _digest(json.dumps(record, allow_nan=True, sort_keys=True).encode()) != outer["sum"]:
            return None
    except (ValueError, TypeError, KeyError):
        return None
    if not isinstance(record, dict) or not isinstance(record.get("id"), str):
        return None
    if "anchor" in record:
        a = record["anchor"]
        ok = isinstance(a, dict) and all(isinstance(a.get(k), t) or (t is float and isinstance(a.get(k), int))
                                         for k, t in _ANCHOR_KEYS.items())
        return record if ok else None
    row = record.get("row")
    return record if isinstance(row, dict) and isinstance(row.get("status"), str) else None


class Journal:
    """The append-only journal of one sweep in a folder (see the module docstring)."""

    def __init__(self, folder, key: str, root=None):
        self.folder = Path(folder)
        self.root = Path(root) if root is not None else None
        self.path = self.folder / f"{key}.jsonl"
        self._fh = None

    def load(self) -> dict:
        """The finished records by id. A line cut short by a kill, a line that is not a record of
        this code (its checksum does not match: edited or corrupt) or a record of another shape is
        ignored: that point is computed again."""
        out = {}
        with self._open(os.O_RDONLY) as fh:
            if fh is None:
                return out
            for line in fh:
                record = _verified(line)
                if record is not None:
                    out[record["id"]] = record
        return out

    def _open(self, flags):
        """The journal opened without following a link and only if it is a regular file (None when absent)."""
        import contextlib
        import stat

        try:
            fd = os.open(self.path, flags | os.O_NOFOLLOW | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0), 0o666)
        except FileNotFoundError:
            return contextlib.nullcontext(None)
        except OSError as err:
            raise ProblemError(self.path, None, "a sweep journal that is a regular file", err.strerror or str(err)) \
                from None
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            os.close(fd)
            raise ProblemError(self.path, None, "a sweep journal that is a regular file", "a FIFO, device or folder")
        return os.fdopen(fd, "ab" if flags & os.O_APPEND else "rb")

    def append(self, record: dict) -> None:
        """Write one finished record (with its checksum) and sync it to disk."""
        if self._fh is None:  # the folders are made with the first finished point, not before
            from synth.io import prepare_output_dir

            if self.root is not None:
                prepare_output_dir(self.root, force=True)
            prepare_output_dir(self.folder, force=True)
            self._fh = self._open(os.O_WRONLY | os.O_APPEND | os.O_CREAT)
            # a line cut short by a kill: end it, so the next record starts on a line of its own
            if self._fh.tell() > 0 or os.fstat(self._fh.fileno()).st_size > 0:
                with open(self.path, "rb") as fh:
                    fh.seek(-1, os.SEEK_END)
                    if fh.read(1) != b"\n":
                        self._fh.write(b"\n")
        self._fh.write(_sealed(record) + b"\n")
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
    from synth import __version__
    from synth.explore.table import column_units

    fronts = []
    for g in plan.groups:
        if plan.spec.front:
            entry = {"inputs": g.inputs, "caps": list(g.caps) if g.caps is not None else None}
            if g.anchors:
                entry["anchors"] = {w: {k: a[k] for k in ("status", "max_force_error", "spring_energy_max")}
                                    for w, a in g.anchors.items()}
            fronts.append(entry)
    return {
        "tool": "synth", "version": __version__, "problem": plan.problem.name, "problem_hash": problem_key(plan.problem),
        "sweep_hash": key, "rows": len(frame),
        "axes": [{"key": ax.key, "name": ax.name, "unit": column_units().get(ax.key, ax.kind),
                  "values": list(ax.values)} for ax in plan.axes],
        "front": plan.spec.front, "front_range": list(plan.spec.front_range) if plan.spec.front_range else None,
        "chain": plan.spec.chain, "fronts": fronts, "requirements": list(plan.registry.names),
        "columns": {c: column_units().get(c, "") for c in frame.columns},
        "problem_tables": frame.attrs.get("synth", {}).get("problem"),
    }
