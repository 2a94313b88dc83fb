"""Design exploration: Pareto fronts and parameter sweeps over the parametric NLP (``synth sweep``).

    import synth
    problem = synth.load("problems/liu2018.toml")
    df = synth.sweep(problem, front=50)                                 # the epsilon front
    df = synth.sweep(problem, vary={"torsion_bar_length_max": "350mm:500mm:4"}, front=20)
    knee = synth.pick(df[df["envelope.torsion_bar_length_max"] == 0.45], knee=True)
    synth.evaluate(knee)

With ``[hinges]`` (``[objective] force_error_measure = "built"``, its default) each front point minimises
the built unit's force error |FE| + H, and the front, knee, pick, figures and reports use the column
``max_force_error_built`` (:func:`synth.explore.front.error_column`); every table has it and
``hysteresis_max`` (N) beside ``max_force_error``.

On the command line each sweep writes a folder of its own under the results root (:func:`folder_name`):
``sweep/`` for a front alone, ``sweep-<name>/`` otherwise, the name given (``--name``) or made of the
axes (:func:`default_name`), so a sweep of other axes keeps the earlier one; the journals of all of
them share ``sweep-journal/``.

With spring groups (``[springs] groups``) a group's design parameter is an axis (``vary={"e_2": "80mm:100mm:3"}``)
and so is the layout (``vary={"groups": "[8];[4,4];[2,2,4]"}``, :mod:`synth.problem.axes`); the table then has
every group's design columns (``e_1``, ``e_2``, .., :func:`synth.explore.point.design_columns`).

A cam problem (``[mechanism] kind = "cam"``) is swept alike over its own keys (``vary={"followers": "2,3"}``,
``spring_energy_max``, ``min_stiffness``, ``pressure_angle_max``, ``base_radius``, ..: :mod:`synth.explore.cam`),
each point solved by the cam's program; its table has the cam's design and figures.

The plan (grid, fronts, anchors, chains) is in :mod:`synth.explore.plan`, a point's solve in
:mod:`synth.explore.point`, the runners (this process, local workers, Dask) in
:mod:`synth.explore.runner`, the resumable journal in :mod:`synth.explore.store`, the table in
:mod:`synth.explore.table`, choosing a point in :mod:`synth.explore.front`. (The package is not
called ``sweep`` so that ``synth.sweep`` stays the API function.)
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from synth.errors import ARGUMENT, ProblemError
from synth.explore import cam as cam_sweep
from synth.explore.front import ERROR, LABELS, error_column, error_column_of
from synth.explore.plan import Plan
from synth.explore.runner import drive, runner_for
from synth.explore.store import Journal, sweep_hash
from synth.explore.table import frame
from synth.io import check_name
from synth.problem.axes import Axis, axis, parse_axis
from synth.problem.validate import to_si
from synth.report import fmt
from synth.requirements import CAM, DEFAULT
from synth.result import ResultMixin, json_result, pick_frame
from synth.units import UnitParseError

#: Points of the front when neither the call nor the problem's [sweep] asks for anything.
DEFAULT_FRONT = 20
#: The folder of a sweep without a name (a front alone): ``<root>/sweep/``; a named one's is ``sweep-<name>``.
FOLDER = "sweep"
#: The journals' folder (one journal per sweep, by its hash): ``<root>/sweep-journal/``.
JOURNAL = "sweep-journal"


@dataclass(frozen=True, repr=False)
class SweepResult(ResultMixin):
    """A finished sweep: the table, its plan, the sweep's hash, its journal (or None), how many tasks
    were solved in this run and how many came from the journal, and its name (None: unnamed).

    Examples
    --------
    >>> import synth
    >>> from synth.api import plan_sweep, run_sweep
    >>> result = run_sweep(plan_sweep("problems/liu2018.toml", front=5))  # doctest: +SKIP
    >>> len(result.frame)  # doctest: +SKIP
    5
    """

    frame: object
    plan: Plan
    key: str
    journal: object
    computed: int
    resumed: int
    name: str | None = None

    def _counts(self) -> tuple:
        df: Any = self.frame
        return len(df), int(df["passed"].sum()) if "passed" in df else 0

    def _knee(self):
        df: Any = self.frame
        rows = df[df["knee"].astype(bool)] if "knee" in df else df.iloc[:0]
        return None if rows.empty else rows.iloc[0]

    def _error(self) -> str:
        """The error column of the table (:func:`synth.explore.front.error_column`)."""
        return error_column(self.frame)

    def __repr__(self) -> str:
        n, held = self._counts()
        knee = self._knee()
        error = self._error()
        what = "" if error == ERROR else "built "
        tail = (
            ""
            if knee is None
            else f"; knee {what}{fmt(knee[error], 'N', 4)} at {fmt(knee['spring_energy_max'], 'J', 4)}"
        )
        return (
            f"<SweepResult {self.plan.problem.name}{f' ({self.name})' if self.name else ''}: {held} of {n} points "
            f"hold (dense re-check){tail}; {self.computed} computed, {self.resumed} resumed>"
        )

    def _summary(self) -> tuple:
        df: Any = self.frame
        n, held = self._counts()
        statuses = df["status"].value_counts().sort_index().to_dict() if "status" in df else {}
        figures = [
            ("points", f"{n} ({', '.join(f'{k} {v}' for k, v in statuses.items())})"),
            ("tasks", f"{self.computed} computed, {self.resumed} from the journal"),
        ]
        knee = self._knee()
        if knee is not None:
            error = self._error()
            built = (
                ""
                if error == ERROR
                else f" (|FE| {fmt(knee[ERROR], 'N', 4)}, hysteresis {fmt(knee['hysteresis_max'], 'N', 4)})"
            )
            figures.append(
                (
                    "knee",
                    f"{LABELS[error]} {fmt(knee[error], 'N', 4)}{built} at spring energy "
                    f"{fmt(knee['spring_energy_max'], 'J', 4)}",
                )
            )
        if "pareto" in df:
            figures.append(("non-dominated points", str(int(df["pareto"].astype(bool).sum()))))
        failing = []
        if "status" in df and "point" in df:
            failing = [
                (str(r["point"]), f"{r['status']}, dense re-check fails")
                for _, r in df[~df["passed"].astype(bool)].head(10).iterrows()
            ]
        status = f"{held} of {n} points hold"
        return f"SweepResult {self.plan.problem.name}", status, (None if held else False), figures, failing

    def metadata(self) -> dict:
        """The sweep's metadata (what ``sweep.json`` holds).

        Returns
        -------
        dict
            Problem, hashes, statuses, axes, fronts, columns and their units.

        Examples
        --------
        >>> result.metadata()["rows"]  # doctest: +SKIP
        5
        """
        from synth.explore.store import metadata  # lazy: the same function synth sweep writes sweep.json by

        return metadata(self.plan, self.frame, self.key)

    @json_result
    def to_json(self) -> dict:
        """The sweep as JSON: its metadata (as ``sweep.json``), the counts and every point.

        Returns
        -------
        dict
            JSON-able (non-finite numbers as null): ``sweep`` (the metadata), ``computed``, ``resumed`` and
            ``points`` (one dict per row of the table, SI; a cam sweep's each with its ``design`` and ``cam``,
            :func:`synth.explore.cam.point_json`).

        Examples
        --------
        >>> len(result.to_json()["points"])  # doctest: +SKIP
        5
        """
        df: Any = self.frame
        points = df.to_dict("records")
        if self.plan.cam:
            inputs = [ax.key for ax in self.plan.axes] + (["objective.spring_energy_max"] * bool(self.plan.spec.front))
            for p in points:
                p.update(cam_sweep.point_json(p, cam_sweep.point_problem(self.plan.problem, p, inputs)))
        return {
            "sweep": self.metadata(),
            "computed": self.computed,
            "resumed": self.resumed,
            "points": points,
        }

    def to_pandas(self, what: str = "points"):
        """The sweep's table.

        Parameters
        ----------
        what : {"points", "pareto"}
            ``"points"``: every point (one row each, SI); ``"pareto"``: the non-dominated points only.

        Returns
        -------
        pandas.DataFrame
            A copy of the table (its ``attrs`` kept, for :func:`synth.pick`).

        Raises
        ------
        ValueError
            For any other ``what``.

        Examples
        --------
        >>> result.to_pandas("pareto")["max_force_error"].min()  # doctest: +SKIP
        41.1
        """
        df: Any = self.frame
        return pick_frame(
            what,
            {
                "points": lambda: df.copy(),
                "pareto": lambda: df[df["pareto"].astype(bool)].copy() if "pareto" in df else df.iloc[:0].copy(),
            },
        )

    def plot(self) -> dict:
        """The sweep's figures, as ``synth sweep`` draws them.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            ``front`` (with a front; the problem's [design] marked when it has one) and ``influence_<axis>``
            per axis; figures of their own (not pyplot's).

        Examples
        --------
        >>> sorted(result.plot())  # doctest: +SKIP
        ['front']
        """
        from synth.explore.figures import (  # lazy: matplotlib (start-up time)
            front_figure,
            influence_figure,
        )
        from synth.explore.recheck import design_marks  # lazy: the dense re-check (casadi)

        problem, figs = self.plan.problem, {}
        if self.plan.spec.front:
            error = self._error()
            marks = design_marks(problem, error)
            figs["front"] = front_figure(self.frame, marks, f"{problem.name}: {LABELS[error]} against spring energy")
        for ax in self.plan.axes:
            figs[f"influence_{ax.name}"] = influence_figure(self.frame, ax.key, f"{problem.name}: {ax.key}")
        return figs

    def report(self) -> str:
        """The sweep as text, as ``synth sweep`` writes ``report.md``.

        Returns
        -------
        str
            What was swept, how the points ended, every point, the non-dominated points.

        Examples
        --------
        >>> print(result.report())  # doctest: +SKIP
        synth sweep: liu2018: 5 points ...
        """
        from synth.explore.figures import report  # lazy: the report's tables (its module draws figures)

        return report(self.frame, self.metadata())


def _on_this_machine(address: str) -> bool:

    return bool(re.fullmatch(r"(tcp|tls|inproc)://(127\.0\.0\.1|localhost|\[::1\])(:\d{1,5})?/?", address.strip()))


def spec_for(problem, vary=None, front=None, front_range=None, chain=None, workers=None, scheduler=None, file=ARGUMENT):
    """The sweep of a problem: its ``[sweep]`` with the given settings in place of the file's.

    ``vary``: a dict {name: "START:STOP:COUNT" | "V1,V2,..." | [values]} or a list of
    "NAME=START:STOP:COUNT" strings (names short or dotted, values with units or SI).
    """

    cam = cam_sweep.is_cam(problem)
    spec = problem.base.sweep if cam else problem.sweep
    make, parse = (cam_sweep.axis, cam_sweep.parse_axis) if cam else (axis, parse_axis)
    changes = {}
    if vary is not None:
        if isinstance(vary, dict):
            axes = tuple(v if isinstance(v, Axis) else make(k, v, file, f"vary.{k}") for k, v in vary.items())
        else:
            items = [vary] if isinstance(vary, str) else vary
            if not isinstance(items, (list, tuple)):
                raise ProblemError(
                    file,
                    "vary",
                    "a dict {name: values} or a list of 'NAME=START:STOP:COUNT' strings",
                    type(vary).__name__,
                )
            axes = tuple(v if isinstance(v, Axis) else parse(v, file, "vary") for v in items)
        changes["vary"] = axes
    if front is not None:
        changes["front"] = front
    if front_range is not None:
        try:
            changes["front_range"] = tuple(to_si(v, "energy") for v in front_range)
        except (UnitParseError, TypeError, ValueError) as err:
            raise ProblemError(file, "front_range", "two spring energies like '5 J'", str(err)[:80]) from None
    for name, value in (("chain", chain), ("workers", workers), ("scheduler", scheduler)):
        if value is not None:
            changes[name] = value
    if scheduler is None and spec.scheduler is not None and not _on_this_machine(spec.scheduler):
        # a Dask scheduler runs code in this process: a problem file may not choose a remote one
        raise ProblemError(
            problem.path,
            "sweep.scheduler",
            "a scheduler on this machine (tcp://127.0.0.1:PORT or "
            "tcp://localhost:PORT) in a file; another host only with scheduler=...",
            spec.scheduler[:80],
        )
    spec = dataclasses.replace(spec, **changes)
    if not spec.vary and not spec.front:
        if front is not None:
            raise ProblemError(
                file, "front", "something to sweep: vary=... or front=N >= 1", f"front {front} and no axis"
            )
        spec = dataclasses.replace(spec, front=DEFAULT_FRONT)
    return (problem.base if cam else problem).replace(sweep=spec).sweep  # validated with the problem


def default_name(spec) -> str | None:
    """The name of a sweep that is given none: its axes' short names joined by ``-`` (``count``,
    ``torsion_bar_length_max-e_max``), ``-front`` added when a front is taken at each grid point; None
    for a front alone (its folder is ``<root>/sweep/``). A name longer than 64 characters keeps its
    first 55 and a hash of the whole."""

    if not spec.vary:
        return None
    name = "-".join(ax.name for ax in spec.vary) + ("-front" if spec.front else "")
    if len(name) > 64:
        name = f"{name[:55]}-{hashlib.sha256(name.encode()).hexdigest()[:8]}"
    return name


def folder_name(spec, name=None, root=None) -> str:
    """The folder (one path component under the results root) of a sweep named ``name`` (default:
    :func:`default_name`): ``sweep`` for a front alone without a name, else ``sweep-<name>``, so a sweep
    of other axes (or another name) keeps the earlier one's files. A given name must be 1-64 letters,
    digits, ``-`` and ``_`` (a full match) and not ``journal`` in any case (the journals' folder); with ``root``, the
    folder must lie directly inside it after resolving (a symbolic link named like it is refused)."""

    if name is None:
        name = default_name(spec)
    else:
        check_name(name, ARGUMENT, "name", "a sweep name")
        if f"{FOLDER}-{name}".lower() == JOURNAL:  # in any case: the same folder where case is not told apart
            raise ProblemError(
                ARGUMENT, "name", f"a sweep name other than 'journal' (the journals' folder is {JOURNAL}/)", repr(name)
            )
    folder = FOLDER if name is None else f"{FOLDER}-{name}"
    if root is not None:
        path = Path(root) / folder
        if path.is_symlink() or Path(os.path.realpath(path)).parent != Path(os.path.realpath(root)):
            raise ProblemError(ARGUMENT, "name", "a sweep folder inside the results folder", str(path))
    return folder


def plan_for(problem, spec=None, registry=None):
    """The plan of a sweep (its points, anchors and chains; ``plan.total`` tasks); a cam problem's with the cam's
    requirements (:data:`synth.requirements.CAM`)."""

    if cam_sweep.is_cam(problem):
        return Plan(problem, spec or spec_for(problem), CAM)
    return Plan(problem, spec or spec_for(problem), registry or DEFAULT)


def run(
    problem, spec=None, registry=None, store=None, progress=None, client=None, plan=None, root=None, name=None
) -> SweepResult:
    """Run a sweep (default: the problem's [sweep]); ``store`` is the journal's folder (None: no journal),
    made (with the results ``root`` it lies in) when the first point finishes; ``name``: the sweep's
    name (:func:`folder_name`; kept in the table's attrs and its metadata)."""

    registry = CAM if cam_sweep.is_cam(problem) else registry or DEFAULT
    spec = spec or spec_for(problem)
    plan = plan or plan_for(problem, spec, registry)
    key = sweep_hash(plan)
    journal = Journal(store, key, root, plan.shape_of) if store is not None else None
    before = len(journal.load()) if journal is not None else 0
    try:
        runner = runner_for(plan, spec.workers, spec.scheduler, registry, client)
    except ProblemError as err:
        if (
            client is None
            and err.key == "scheduler"
            and spec.scheduler is not None
            and spec.scheduler == (problem.base if cam_sweep.is_cam(problem) else problem).sweep.scheduler
        ):  # the file's [sweep] scheduler, not an argument's (a cam's [sweep] is its base's)
            raise ProblemError(problem.path, "sweep.scheduler", err.expected, err.found) from None
        raise
    try:
        records = drive(plan, runner, journal, progress)
    finally:
        if journal is not None:
            journal.close()
    df = frame(plan, records)
    # the swept problem's tables (a cam's without [sweep]: its axes are the cam's, which [sweep] does not read)
    tables = problem.to_dict() if plan.cam else problem.replace(sweep=spec).to_dict()
    df.attrs["synth"] = {
        **df.attrs.get("synth", {}),  # the error column (force_error_column)
        "problem": tables,
        "front": spec.front,
        "sweep_hash": key,
        "axes": [ax.spec() for ax in spec.vary],
        "name": name,
    }
    return SweepResult(df, plan, key, journal, len(records) - before, before, name)


def read_table(path):
    """A sweep table written by ``synth sweep`` (its folder, ``<root>/sweep/`` or ``<root>/sweep-<name>/``,
    or its ``sweep.parquet``), with the swept problem in ``df.attrs["synth"]`` for :func:`synth.pick`."""

    import pandas as pd  # lazy: pandas (start-up time)

    path = Path(path)
    folder = path if path.is_dir() else path.parent
    try:
        df = pd.read_parquet(folder / "sweep.parquet")
        meta = json.loads((folder / "sweep.json").read_text())
    except (OSError, ValueError) as err:
        raise ProblemError(
            str(path), None, "a folder written by synth sweep (sweep.parquet, sweep.json)", str(err)[:80]
        ) from None
    problem = meta.get("problem_tables")
    df.attrs["synth"] = {
        "force_error_column": meta.get("force_error_column")
        or (error_column_of(problem) if isinstance(problem, dict) else ERROR),
        "problem": problem,
        "front": meta.get("front", 0),
        "sweep_hash": meta.get("sweep_hash"),
        "axes": [a["key"] for a in meta.get("axes", [])],
        "name": meta.get("name"),
    }
    return df
