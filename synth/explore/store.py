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


class Journal:
    """The append-only journal of one sweep in a folder (see the module docstring)."""

    def __init__(self, folder, key: str):
        from synth.io import prepare_output_dir

        self.folder = prepare_output_dir(folder, force=True)
        self.path = Path(self.folder) / f"{key}.jsonl"
        self._fh = None

    def load(self) -> dict:
        """The finished records by id (a last line cut short by a kill is ignored)."""
        out = {}
        if not self.path.is_file():
            return out
        with open(self.path, "rb") as fh:
            for line in fh:
                try:
                    record = json.loads(line)
                except ValueError:
                    continue
                if isinstance(record, dict) and "id" in record:
                    out[record["id"]] = record
        return out

    def append(self, record: dict) -> None:
        """Write one finished record and sync it to disk."""
        if self._fh is None:
            self._fh = open(self.path, "ab")
            # a line cut short by a kill: end it, so the next record starts on a line of its own
            if self._fh.tell() > 0:
                with open(self.path, "rb") as fh:
                    fh.seek(-1, os.SEEK_END)
                    if fh.read(1) != b"\n":
                        self._fh.write(b"\n")
        self._fh.write(json.dumps(record, allow_nan=True).encode() + b"\n")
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
