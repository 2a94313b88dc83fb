"""The plan of a sweep: its grid points, the fronts at each, the anchors that bound them, the chains.

The grid is the cartesian product of the ``vary`` axes (the last axis varies fastest). With a front,
each grid point (a *group*) has ``front`` points along the spring-energy cap, from the least spring
energy that meets the requirements (the *low anchor*: minimise the spring energy) to the spring
energy of the least force error (the *high anchor*: minimise the force error without a cap), or over
``front_range``. Each front point minimises the max force error under its cap.

Points are solved in *chains* of at most ``chain`` points, one after another, each warm-started from
its neighbour; chains run in parallel. The chains depend on the sweep alone (never on the number of
workers), so any runner, resumed or not, gives the same table. A front's first chain climbs from the
low anchor's design and its last chain descends from the high anchor's; a chain between them (a long
front) and every chain of a grid starts with the multistart of ``synth solve``.

A chain holds points of one structure (:func:`synth.optimise.nlp.structure_of`: the spring layout, the
variables, the requirements asked for), so a chain is cut where the structure changes (a ``springs.groups``
axis: every layout is solved by its own program, and a point is never started from a point of another layout).
The design a point starts from is in the order of its NLP's variables (:func:`synth.optimise.variables.names_of`).

A cam problem (``[mechanism] kind = "cam"``) is planned alike, its points solved by the cam's program
(:mod:`synth.explore.cam`): its structure is its followers and knots, its requirements :data:`synth.requirements.CAM`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

from synth.errors import ProblemError
from synth.explore import cam as cam_sweep
from synth.explore.point import design_columns, start_of_row
from synth.optimise.nlp import structure_of
from synth.optimise.solve import RECHECK_S_PER_POINT, START_S, dense_points
from synth.optimise.variables import names_of
from synth.problem.axes import GROUPS, point_values
from synth.problem.types import Problem, SweepSpec, Tolerances
from synth.requirements import DEFAULT, Registry
from synth.units import si_text

CAP = "objective.spring_energy_max"


def problem_key(problem: Problem) -> str:
    """A hash of a problem's content (the tables it writes)."""
    text = json.dumps(problem.to_dict(), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def with_objective(problem, **changes):
    """A copy of a problem with ``[objective]`` fields changed (a cam problem's through its tables, which it is
    read from: its content and its hash follow)."""
    if cam_sweep.is_cam(problem):
        values = {
            f"objective.{k}": (None if v is None else si_text(v, "energy") if k == "spring_energy_max" else v)
            for k, v in changes.items()
        }
        return problem.with_values(values)
    return problem.replace(objective=dataclasses.replace(problem.objective, **changes))


def synthesis_only(problem: Problem) -> Problem:
    """The problem without what the synthesis does not read (scenarios, plant, tolerances, sweep, duty):
    what a sweep's points are solved from (smaller to send to a worker, quicker to validate). The
    ``[dynamics]``, ``[controller]`` and ``[verification]`` stay: the registry's model-loop
    requirements (:mod:`synth.loop`) read them, so a point is solved and re-checked against the loop
    exactly as ``synth solve`` solves the whole file; so do the closed-loop fixed-end scenarios of a problem
    that co-designs its controller (``[objective] controller = "free"``: their static error bounds the
    controller's DC gain, :class:`synth.loop.FreeSpec`). ``[duty]`` goes too (the fatigue checks of
    ``synth export`` read it, and the scenario it may name is left out). A cam problem is kept whole (what its
    solve reads is its own), so that a point is the file's problem with the point's values."""

    if cam_sweep.is_cam(problem):
        return problem
    free = problem.objective.controller == "free"
    return problem.replace(
        scenarios=tuple(s for s in problem.scenarios if free and s.kind == "fixed_end" and s.controller),
        duty=None,
        plant=None,
        tolerances=Tolerances(),
        sweep=SweepSpec(),
        extras={},
    )


def _point_problem(synthesis: Problem, axes, combo) -> Problem:
    """The problem of a grid point, validated as a loaded file is: a point that some axis value makes
    invalid is refused before anything is solved, naming that axis and its value (the whole point when
    no single value is to blame)."""

    try:
        return synthesis.with_values(point_values(synthesis, axes, combo))
    except ProblemError as err:
        for ax, v in zip(axes, combo, strict=True):
            try:
                synthesis.with_values(point_values(synthesis, [ax], [v]))
            except ProblemError as alone:
                raise ax.refuse(v, alone) from None
        raise axes[0].refuse(combo[0], err, list(zip(axes[1:], combo[1:], strict=True))) from None


#: Measured sweep time over the cost model's terms on this project's (shared) machines: about 3.
SWEEP_MARGIN = 3.0


@dataclass
class Group:
    """A grid point: its inputs, its problem and (with a front) its caps."""

    index: int
    inputs: dict
    problem: Problem
    caps: tuple | None = None
    anchors: dict = field(default_factory=dict)  # "lo"/"hi" -> anchor record


@dataclass(frozen=True)
class Chain:
    """Points solved one after another: ids, problems, the program's build problem and key, and the
    design the first point starts from (None: the multistart)."""

    ids: tuple
    problems: tuple
    build: Problem
    build_key: str
    start: tuple | None = None


class Plan:
    """The points, anchors and chains of a sweep (see the module docstring)."""

    def __init__(self, problem: Problem, spec: SweepSpec, registry: Registry = DEFAULT):
        self.problem = problem
        self.spec = spec
        self.registry = registry
        self.axes = tuple(spec.vary)
        self.cam = cam_sweep.is_cam(problem)
        self._builds: dict = {}
        self.groups = []
        values = [ax.values for ax in self.axes]
        keys = {ax.key: ax for ax in self.axes}
        if GROUPS in keys and "springs.count" in keys:
            ax = keys["springs.count"]
            raise ProblemError(
                ax.origin[0],
                ax.origin[1],
                f"springs.count or {GROUPS}, not both (a layout sets the count: the springs of its groups)",
                f"{ax.name} and {keys[GROUPS].name}",
            )
        synthesis = synthesis_only(problem)
        for i, combo in enumerate(itertools.product(*values) if values else [()]):
            inputs = {ax.key: ax.cell(v) for ax, v in zip(self.axes, combo)}
            p = _point_problem(synthesis, self.axes, combo) if combo else synthesis
            if spec.front and p.objective.minimise != "force_error":
                p = with_objective(p, minimise="force_error")
            self.groups.append(Group(i, inputs, p))
        if spec.front and spec.front_range is not None:
            for g in self.groups:
                g.caps = tuple(np.linspace(spec.front_range[0], spec.front_range[1], spec.front).tolist())

    # -- ids and counts ---------------------------------------------------------------------------
    @property
    def n_groups(self) -> int:
        """The most spring groups of any point (the table has a design column per group of these; a cam: 1)."""
        if self.cam:
            return 1
        return max((len(g.problem.springs.group_counts) for g in self.groups), default=1)

    def shape_of(self, pid: str) -> tuple | None:
        """(variables, spring groups) of a task's problem by its id (``g3``, ``g3.f1``, ``g3.lo``): what its
        journalled design, row and warm start must fit; None for an id that is not of this plan."""
        head = pid.partition(".")[0]
        if not head.startswith("g") or not head[1:].isdigit() or int(head[1:]) >= len(self.groups):
            return None
        p = self.groups[int(head[1:])].problem
        if self.cam:
            return len(cam_sweep.names_of(p)), cam_sweep.CamShape(cam_sweep.knots_of(p))
        return len(names_of(p)), len(p.springs.group_counts)

    def design_columns(self) -> tuple:
        """The table's design columns: the springs' (:func:`synth.explore.point.design_columns` of the most
        groups), or a cam's (:func:`synth.explore.cam.design_columns` of the most knots)."""
        if self.cam:
            return cam_sweep.design_columns(max(cam_sweep.knots_of(g.problem) for g in self.groups))
        return design_columns(self.n_groups)

    @property
    def metric_columns(self) -> tuple:
        """The figures a point's row has besides the objectives (a cam's: :data:`synth.explore.cam.METRICS`)."""
        return cam_sweep.METRICS if self.cam else ()

    def point_ids(self, group: Group) -> list:
        if not self.spec.front:
            return [f"g{group.index}"]
        return [f"g{group.index}.f{j}" for j in range(self.spec.front)]

    @property
    def needs_anchors(self) -> bool:
        return bool(self.spec.front) and self.spec.front_range is None

    @property
    def total(self) -> int:
        """Tasks of the whole sweep (points and anchors)."""
        per = self.spec.front or 1
        return len(self.groups) * (per + (2 if self.needs_anchors else 0))

    def estimate_seconds(self) -> float:
        """The sweep's wall time on this project's machines, s, from the solver's cost model
        (:mod:`synth.optimise.solve`): each chain's first point solved with the multistart, every other
        point one warm start, every point its dense re-check, spread over the local workers (one per
        chain at most; a Dask cluster is not counted), times :data:`SWEEP_MARGIN` (a cam's:
        :func:`synth.explore.cam.estimate_seconds`)."""
        s = self.problem.solver
        if self.cam:
            heads = -(-self.total // max(1, self.spec.chain))
            workers = max(1, min(self.spec.workers or os.cpu_count() or 1, heads))
            return cam_sweep.estimate_seconds(self.problem, self.total, heads, workers)
        start = START_S[0] + START_S[1] * s.samples**1.5
        heads = -(-self.total // max(1, self.spec.chain))
        work = heads * s.multistart * start + (self.total - heads) * start
        work += self.total * RECHECK_S_PER_POINT * dense_points(self.problem)
        workers = max(1, min(self.spec.workers or os.cpu_count() or 1, heads))
        return SWEEP_MARGIN * work / workers

    def rows(self) -> list:
        """(id, group, inputs) of every row of the table, in table order."""
        out = []
        for g in self.groups:
            for j, pid in enumerate(self.point_ids(g)):
                inputs = dict(g.inputs)
                if self.spec.front:
                    inputs[CAP] = g.caps[j] if g.caps is not None else math.nan
                out.append((pid, g, inputs))
        return out

    # -- programs ---------------------------------------------------------------------------------
    def build_of(self, problem: Problem) -> tuple[Problem, str]:
        """The build problem of a problem's structure (the first met) and its key."""
        key = self.structure_key(problem)
        if key not in self._builds:
            self._builds[key] = (problem, problem_key(problem))
        return self._builds[key]

    def structure_key(self, problem: Problem):
        if self.cam:  # each point builds its own program: its structure cuts the chains
            return cam_sweep.structure_of(problem)
        return (structure_of(problem, self.registry), problem.solver.samples, problem.solver.tolerance)

    def known_builds(self) -> list:
        """(build problem, key) of every structure known before any solve: the anchors', and the
        grid's (a front's own structure is known once its caps are); none of a cam's (built per point)."""
        out: list = []
        if self.cam:
            return out
        if self.needs_anchors:
            for g in self.groups:
                out += [self.build_of(p) for p in self.anchor_problems(g).values()]
        elif not self.spec.front:
            out += [(c.build, c.build_key) for c in self.chains()]
        return list({key: (b, key) for b, key in out}.values())

    # -- anchors ----------------------------------------------------------------------------------
    def anchor_problems(self, group: Group) -> dict:
        """The two anchors of a group's front: lo (least spring energy), hi (least force error, no cap)."""
        p = group.problem
        return {
            "lo": with_objective(p, minimise="spring_energy", spring_energy_max=None),
            "hi": with_objective(p, spring_energy_max=None),
        }

    def set_anchors(self, group: Group, anchors: dict) -> None:
        """Give a group its anchors' records; the caps follow when both are optimal."""
        group.anchors = dict(anchors)
        lo, hi = anchors["lo"], anchors["hi"]
        if lo["status"] == hi["status"] == "optimal":
            e_lo, e_hi = lo["spring_energy_max"], max(hi["spring_energy_max"], lo["spring_energy_max"])
            group.caps = tuple(np.linspace(e_lo, e_hi, self.spec.front).tolist())

    def anchor_status(self, group: Group) -> str | None:
        """Why a group has no front (its anchors' status), or None."""
        if group.caps is not None:
            return None
        lo, hi = group.anchors.get("lo"), group.anchors.get("hi")
        if lo is None or hi is None:
            return None
        return "infeasible" if "infeasible" in (lo["status"], hi["status"]) else "failed"

    # -- chains -----------------------------------------------------------------------------------
    def _point_problem(self, group: Group, j: int) -> Problem:
        if not self.spec.front:
            return group.problem
        assert group.caps is not None  # a front's points are asked for once its caps are known
        return with_objective(group.problem, spring_energy_max=float(group.caps[j]))

    def chains(self, groups=None) -> list:
        """The chains of the given groups (default: all); a front's only once its caps are known."""
        groups = self.groups if groups is None else groups
        L = self.spec.chain
        out = []
        if self.spec.front:
            for g in groups:
                if g.caps is None:
                    continue
                ids = self.point_ids(g)
                probs = [self._point_problem(g, j) for j in range(len(ids))]
                segments = np.array_split(np.arange(len(ids)), math.ceil(len(ids) / L))
                for s, seg in enumerate(segments):
                    order, start = list(seg), None
                    if g.anchors:
                        if len(segments) == 1 or s == len(segments) - 1:
                            order, start = order[::-1], tuple(g.anchors["hi"]["design"])
                        elif s == 0:
                            start = tuple(g.anchors["lo"]["design"])
                    out.append(self._chain([ids[j] for j in order], [probs[j] for j in order], start))
            return out
        # a grid: runs along the last axis with one structure, cut at the chain length
        run: list[tuple[str, Problem]] = []
        last = len(self.axes[-1].values) if self.axes else 1
        for g in groups:
            pid = self.point_ids(g)[0]
            if run and (
                g.index % last == 0 or len(run) == L or self.structure_key(run[-1][1]) != self.structure_key(g.problem)
            ):
                out.append(self._chain([r[0] for r in run], [r[1] for r in run], None))
                run = []
            run.append((pid, g.problem))
        if run:
            out.append(self._chain([r[0] for r in run], [r[1] for r in run], None))
        return out

    def _chain(self, ids, problems, start) -> Chain:
        build, key = self.build_of(problems[0])
        return Chain(tuple(ids), tuple(problems), build, key, start)


def next_step(chain: Chain, records: dict):
    """The next point of a chain to solve, given the finished records: (index, warm, start), or None.

    The point after a finished one starts warm from its raw result; when that result cannot seed a
    warm start (its solve was refined or started afresh), from its design; after a point that did
    not solve, with the multistart.
    """
    for k, pid in enumerate(chain.ids):  # noqa: B007 (k: the first unfinished point, used after the loop)
        if pid not in records:
            break
    else:
        return None
    if k == 0:
        return 0, None, chain.start
    prev = records[chain.ids[k - 1]]
    if prev.get("warm"):
        return k, prev["warm"], None
    row = prev.get("row") or {}
    if row.get("status") == "optimal":
        return k, None, start_of_row(row, chain.problems[k])
    return k, None, None
