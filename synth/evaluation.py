"""Static analysis of one design: curves, metrics, checks and adjustment settings.

The second stage of the pipeline: ``evaluate(problem)`` gives an :class:`Evaluation` whose
``to_json()`` is the contract of ``synth evaluate --json`` and whose ``report()`` is the
terminal summary. The checks are the requirement registry's (:mod:`synth.requirements`) applied
on dense grids.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from synth import jit
from synth.checks import checks_table
from synth.errors import ProblemError
from synth.model import friction, lsm, torsion_bar
from synth.model.design import GROUP_FIELDS, Design, design_vector, groups_of
from synth.problem.schema import DESIGN_UNITS
from synth.problem.types import Problem
from synth.report import fmt, table
from synth.requirements import DEFAULT, Context, Registry, evaluate_checks, grid
from synth.result import ResultMixin, json_result

#: Default number of points of the dense grids.
DENSE_POINTS = 2001
#: Most angles of the curves in the JSON of an evaluation.
MAX_JSON_POINTS = 20001

#: The SI unit of each figure of a spring group (``Evaluation.groups``).
GROUP_METRIC_UNITS = {
    "count": "1",
    "spring_force_min": "N",
    "spring_force_max": "N",
    "spring_preload": "N",
    "compression_ratio_max": "1",
    "spring_torque_max": "N*m",
}
METRIC_UNITS = {
    "max_force_error": "N",
    "max_force_error_window": "N",
    "stiffness_at_zero": "N/rad",
    "min_stiffness_window": "N/rad",
    "spring_energy_at_zero": "J",
    "spring_energy_max": "J",
    "ideal_spring_energy": "J",
    "energy_ratio": "1",
    "max_shear_stress": "Pa",
    "torsion_bar_rate_from_geometry": "N*m/rad",
    "spring_force_min": "N",
    "spring_force_max": "N",
    "required_force": "N",
    "spring_preload": "N",
    "compression_ratio_max": "1",
    "rms_force_error": "N",
    "hysteresis_max": "N",
    "max_force_error_built": "N",
    "max_force_error_built_window": "N",
}
ADJUSTMENT_UNITS = {
    "q_st_for_rated": "rad",
    "q_st_for_min": "rad",
    "q_st_for_design": "rad",
    "l_st_zero_stiffness": "m",
    "l_st_for_min_stiffness": "m",
}
UNITS_LINE = (
    "units: lengths mm, angles deg, forces N, stiffness N/deg, torsional stiffness N*m/deg, stress MPa, energy J"
)


def design_table(design: Design) -> str:
    """The design as a Markdown table in engineering units; with more spring groups, one column per group
    for the springs' parameters after the mechanism's (the torsion bar, R)."""
    d = design.to_dict()
    groups = d.pop("groups", None)
    if groups is None:
        return table(["parameter", "value"], [[k, fmt(v, DESIGN_UNITS[k])] for k, v in d.items()])
    shared = [k for k in d if k not in GROUP_FIELDS and k != "n_springs"]
    blank = [""] * len(groups)
    rows = [[k, fmt(d[k], DESIGN_UNITS[k])] + blank for k in shared]  # the mechanism's: one value
    rows += [
        [k, ""] + [fmt(g[k], DESIGN_UNITS.get(k, "1")) if k != "count" else str(g[k]) for g in groups]
        for k in GROUP_FIELDS
    ]
    return table(["parameter", "every group"] + [f"group {i}" for i in range(1, len(groups) + 1)], rows)


@dataclass(frozen=True, repr=False)
class Evaluation(ResultMixin):
    """The static analysis of one design (model.md sections 1-4).

    Attributes
    ----------
    problem : Problem
        The problem it belongs to.
    design : Design
        The design, SI.
    metrics : dict
        The JSON contract's metrics, SI (:data:`METRIC_UNITS`).
    checks : tuple of Check
        The requirement checks (:class:`synth.checks.Check`), dense grids.
    adjustment : dict
        Settings of the adjustment mechanisms (section 2.3.2-2.3.3), SI.
    curve : dict
        Dense curves over the stroke (q, force, force_error, stiffness, spring_energy,
        torsion_energy, spring_force; with more spring groups each group's spring_torque_<g>), SI.
    groups : tuple of dict
        Each spring group's figures (:data:`GROUP_METRIC_UNITS`) when there is more than one, else empty.

    Examples
    --------
    >>> import synth
    >>> ev = synth.evaluate("problems/liu2018_example.toml")
    >>> ev.passed, round(ev.metrics["max_force_error"], 1)  # doctest: +SKIP
    (False, 12.0)
    """

    problem: Problem
    design: Design
    metrics: dict
    checks: tuple
    adjustment: dict
    curve: dict = field(repr=False)
    groups: tuple = ()

    @property
    def passed(self) -> bool:
        """True when every check holds.

        Examples
        --------
        >>> ev.passed  # doctest: +SKIP
        True
        """
        return all(c.passed for c in self.checks)

    @property
    def failed(self) -> list:
        """The checks that fail, in the registry's order.

        Examples
        --------
        >>> [c.name for c in ev.failed]  # doctest: +SKIP
        []
        """
        return [c for c in self.checks if not c.passed]

    def check(self, name: str):
        """The check of a requirement, by name.

        Parameters
        ----------
        name : str
            The requirement's name (``"stability"``, ``"shear_stress"``, ...).

        Returns
        -------
        Check
            Its check on the dense grid.

        Raises
        ------
        StopIteration
            When no check has that name.

        Examples
        --------
        >>> ev.check("stability").passed  # doctest: +SKIP
        True
        """
        return next(c for c in self.checks if c.name == name)

    def _summary(self) -> tuple:
        m = self.metrics
        figures = [
            ("max force error (stroke)", fmt(m["max_force_error"], "N", 4)),
            ("max force error (window)", fmt(m["max_force_error_window"], "N", 4)),
        ]
        if self.problem.hinges is not None:
            figures += [
                (f"hysteresis (max, {self.problem.hinges.bearing} hinges)", fmt(m["hysteresis_max"], "N", 4)),
                ("built force error |FE| + H (stroke)", fmt(m["max_force_error_built"], "N", 4)),
                ("built force error |FE| + H (window)", fmt(m["max_force_error_built_window"], "N", 4)),
            ]
        figures += [
            ("stiffness K(0)", fmt(m["stiffness_at_zero"], "N/rad", 4)),
            ("min stiffness (window)", fmt(m["min_stiffness_window"], "N/rad", 4)),
            ("spring energy (max)", fmt(m["spring_energy_max"], "J", 4)),
            ("max shear stress", fmt(m["max_shear_stress"], "Pa", 4)),
        ]
        failing = [(c.name, c.describe()) for c in self.failed]
        status = "passed" if self.passed else "FAILED"
        return f"Evaluation {self.problem.name}", status, self.passed, figures, failing

    def __repr__(self) -> str:
        m = self.metrics
        status = "passed" if self.passed else "FAILED " + ",".join(c.name for c in self.failed)
        return (
            f"<Evaluation {self.problem.name}: {status}; max force error {fmt(m['max_force_error'], 'N')}, "
            f"K(0) {fmt(m['stiffness_at_zero'], 'N/rad')}, spring energy {fmt(m['spring_energy_max'], 'J')}>"
        )

    @json_result
    def to_json(self) -> dict:
        """The ``synth evaluate --json`` object (all SI; stiffness in N/rad, angles in rad).

        The curves are on at most :data:`MAX_JSON_POINTS` angles (every k-th of a denser grid, the ends kept).

        Returns
        -------
        dict
            JSON-able: keys problem, design, metrics, checks, adjustment, curve, passed.

        Examples
        --------
        >>> ev.to_json()["passed"]  # doctest: +SKIP
        True
        """
        n = len(self.curve["q"])
        k = max(1, -(-(n - 1) // (MAX_JSON_POINTS - 1)))
        pick = np.unique(np.append(np.arange(0, n, k), n - 1))
        return {
            "problem": self.problem.name,
            "design": self.design.to_dict(),
            "metrics": {k: float(v) for k, v in self.metrics.items()},
            "checks": [c.to_json() for c in self.checks],
            "adjustment": {k: float(v) for k, v in self.adjustment.items()},
            "curve": {name: [float(x) for x in np.asarray(v)[pick]] for name, v in self.curve.items()},
            "passed": self.passed,
        } | ({"groups": [dict(g) for g in self.groups]} if self.groups else {})

    def to_pandas(self, what: str = "curves"):
        """The evaluation as a table.

        Parameters
        ----------
        what : {"curves", "checks", "metrics"}
            ``"curves"``: one row per angle, SI; ``"checks"``: one row per requirement;
            ``"metrics"``: value and SI unit of each metric.

        Returns
        -------
        pandas.DataFrame
            The table.

        Raises
        ------
        ValueError
            For any other ``what``.

        Examples
        --------
        >>> ev.to_pandas("metrics").loc["max_force_error", "unit"]  # doctest: +SKIP
        'N'
        """
        import pandas as pd  # lazy: pandas (start-up time)

        if what == "curves":
            return pd.DataFrame(self.curve).set_index("q")
        if what == "checks":
            return pd.DataFrame([c.to_json() for c in self.checks]).set_index("name")
        if what == "metrics":
            return pd.DataFrame({"value": self.metrics, "unit": {k: METRIC_UNITS[k] for k in self.metrics}})
        raise ValueError(f"what must be 'curves', 'checks' or 'metrics', not {what!r}")

    def plot(self) -> dict:
        """The evaluation figures, by file name.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            ``force.png`` and the others of :data:`synth.plots.EVALUATION_PLOTS`: figures of their own
            (not pyplot's), shown inline in a notebook.

        Examples
        --------
        >>> sorted(ev.plot())  # doctest: +SKIP
        ['energies.png', 'force.png', ...]
        """
        from synth.plots import EVALUATION_PLOTS  # lazy: matplotlib (start-up time)

        return {name: make(self) for name, make in EVALUATION_PLOTS.items()}

    def report(self) -> str:
        """A readable summary in engineering units (mm, deg, N, N/deg, N*m/deg, MPa, J).

        Returns
        -------
        str
            Text whose tables are Markdown, ending with the Result line.

        Examples
        --------
        >>> print(ev.report())  # doctest: +SKIP
        synth evaluate: liu2018_example ...
        """
        lines = [
            f"synth evaluate: {self.problem.name}" + (f" ({self.problem.title})" if self.problem.title else ""),
            UNITS_LINE,
            "",
        ]
        lines += ["Design", design_table(self.design), ""]
        lines += [
            "Metrics",
            table(["metric", "value"], [[k, fmt(v, METRIC_UNITS[k])] for k, v in self.metrics.items()]),
            "",
        ]
        if self.groups:
            keys = [k for k in self.groups[0] if k != "count"]
            lines += [
                "Spring groups",
                table(
                    ["group", "springs"] + keys,
                    [
                        [str(i), str(g["count"])] + [fmt(g[k], GROUP_METRIC_UNITS[k]) for k in keys]
                        for i, g in enumerate(self.groups, start=1)
                    ],
                ),
                "",
            ]
        lines += ["Checks", checks_table(self.checks), ""]
        lines += [
            "Adjustment",
            table(["setting", "value"], [[k, fmt(v, ADJUSTMENT_UNITS[k])] for k, v in self.adjustment.items()]),
            "",
        ]
        verdict = "all checks pass" if self.passed else "FAILED: " + ", ".join(c.name for c in self.failed)
        lines.append(f"Result: {verdict}")
        return "\n".join(lines)


#: Fewest angles for which :func:`curves` runs the compiled body (below it CasADi's virtual machine is as fast).
COMPILED_CURVES_MIN = 64


@functools.lru_cache(maxsize=16)
def _compiled(which: str, n_groups: int):
    """:func:`synth.model.lsm.curve_function` or :func:`~synth.model.lsm.stiffness_function` compiled (synth.jit,
    the private cache), or None (no compiler)."""
    f = lsm.curve_function(n_groups) if which == "curves" else lsm.stiffness_function(n_groups)
    return jit.compiled(f)


@functools.lru_cache(maxsize=128)
def _mapped_compiled(which: str, n: int, n_groups: int):
    base = _compiled(which, n_groups)
    return None if base is None else base.map(n)


def _run_compiled(which: str, design: Design, q):
    """The outputs of the compiled function ``which`` over the angles ``q``, or None where it does not run (too few
    angles for it to pay, compilation off or failing)."""
    qa = np.atleast_1d(np.asarray(q, dtype=float))
    if qa.size < COMPILED_CURVES_MIN or not jit.enabled():
        return None
    F = _mapped_compiled(which, qa.size, groups_of(design))
    if F is None:
        return None
    return jit.call_buffered(F, [qa.reshape(1, -1), np.asarray(design_vector(design), float)])


def curves(design: Design, q) -> dict:
    """:func:`synth.model.lsm.curves` (the same function of the model), its body compiled to C when compilation is
    on (``SYNTH_JIT``) and ``q`` holds at least :data:`COMPILED_CURVES_MIN` angles: about 7x faster on a dense
    grid, the same numbers. SI, as :func:`synth.model.lsm.curves`."""
    outs = _run_compiled("curves", design, q)
    if outs is None:
        return lsm.curves(design, q)
    return {name: np.asarray(v).ravel() for name, v in zip(lsm.curve_names(groups_of(design)), outs)}


def stiffness(design: Design, q):
    """:func:`synth.model.lsm.stiffness` of a numeric design at the angles ``q`` (numpy), compiled as
    :func:`curves`, N/rad."""
    outs = _run_compiled("stiffness", design, q)
    return lsm.stiffness(design, q) if outs is None else np.asarray(outs[0]).reshape(np.shape(q))


def evaluate(
    problem: Problem, design: Design | None = None, points: int = DENSE_POINTS, registry: Registry = DEFAULT
) -> Evaluation:
    """Analyse a design against its problem's requirements.

    Parameters
    ----------
    problem : Problem
        The problem (its ``design`` is used unless ``design`` is given).
    design : Design, optional
        The design to analyse, SI.
    points : int
        Points of the dense grids over the stroke and the control window (2001 by default).
    registry : Registry
        The requirements to check (default: :data:`synth.requirements.DEFAULT`).

    Returns
    -------
    Evaluation
    """

    design = design if design is not None else problem.design
    if design is None:
        raise ProblemError(problem.path, "[design]", "a [design] to evaluate", "nothing")
    design = problem.fitted(design)
    req, env, bar = problem.requirements, problem.envelope, problem.torsion_bar
    q = grid(problem, "stroke", points)
    c = curves(design, q)
    cw = curves(design, grid(problem, "window", points))
    c0 = lsm.curves(design, np.array([0.0]))
    n_groups = design.n_groups
    names = (
        [("spring_force_plus", "spring_force_minus")]
        if n_groups == 1
        else [(f"spring_force_plus_{g}", f"spring_force_minus_{g}") for g in range(1, n_groups + 1)]
    )
    lows = [np.minimum(c[a], c[b]) for a, b in names]  # per group: its least loaded half at each angle
    highs = [np.maximum(c[a], c[b]) for a, b in names]
    f_lo, f_hi = np.min(lows, axis=0), np.max(highs, axis=0)
    ideal = 0.5 * design.T_prime * req.stroke**2
    ctx = Context.of(problem)  # the hinge friction of [hinges] (zero without): the built unit's band
    mu = float(ctx.pin_friction), float(ctx.guide_friction)  # type: ignore[arg-type]
    h = friction.hysteresis_curve(design, q, *mu)
    hw = friction.hysteresis_curve(design, grid(problem, "window", points), *mu)
    metrics = {
        "max_force_error": float(np.max(np.abs(c["force_error"]))),
        "max_force_error_window": float(np.max(np.abs(cw["force_error"]))),
        "rms_force_error": float(np.sqrt(np.mean(c["force_error"] ** 2))),
        "hysteresis_max": float(np.max(h)),
        "max_force_error_built": float(np.max(np.abs(c["force_error"]) + h)),
        "max_force_error_built_window": float(np.max(np.abs(cw["force_error"]) + hw)),
        "stiffness_at_zero": float(c0["stiffness"][0]),
        "min_stiffness_window": float(np.min(cw["stiffness"])),
        "spring_energy_at_zero": float(c0["spring_energy"][0]),
        "spring_energy_max": float(np.max(c["spring_energy"])),
        "ideal_spring_energy": ideal,
        "energy_ratio": float(c0["spring_energy"][0]) / ideal,
        "max_shear_stress": float(
            torsion_bar.shear_stress(
                torsion_bar.peak_torque(
                    lsm.design_torque(req.design_force, env.reel_radius), design.T_prime, req.stroke
                ),
                design.d,
            )
        ),
        "torsion_bar_rate_from_geometry": torsion_bar.rate_from_geometry(bar.shear_modulus, design.d, design.L_tor),
        "spring_force_min": float(np.min(f_lo)),
        "spring_force_max": float(np.max(f_hi)),
        "required_force": float(lsm.required_force(design)),
        "spring_preload": design.k * (design.l0 - design.l_st),
        "compression_ratio_max": max(float(np.max(hi)) / g.k / g.l0 for hi, g in zip(highs, design.groups)),
    }
    groups: list = []
    if n_groups > 1:  # each group's own: its springs' loads and its share of the spring torque
        groups = [
            {
                "count": int(g.count),
                "spring_force_min": float(np.min(lo)),
                "spring_force_max": float(np.max(hi)),
                "spring_preload": float(g.k * (g.l0 - g.l_st)),
                "compression_ratio_max": float(np.max(hi)) / g.k / g.l0,
                "spring_torque_max": float(np.max(np.abs(c[f"spring_torque_{i}"]))),
            }
            for i, (g, lo, hi) in enumerate(zip(design.groups, lows, highs), start=1)
        ]
    adjustment = {
        "q_st_for_rated": lsm.pretwist_for_force(design, req.rated_force),
        "q_st_for_min": lsm.pretwist_for_force(design, req.min_force),
        "q_st_for_design": lsm.pretwist_for_force(design, req.design_force),
        "l_st_zero_stiffness": lsm.installed_length_for_stiffness(design, 0.0, 0.0),
        "l_st_for_min_stiffness": lsm.installed_length_for_stiffness(
            design, grid(problem, "window", points), req.min_stiffness, stiffness
        ),
    }
    curve = {
        "q": q,
        "force": c["force"],
        "force_error": c["force_error"],
        "hysteresis": h,
        "stiffness": c["stiffness"],
        "spring_energy": c["spring_energy"],
        "torsion_energy": c["torsion_energy"],
        "spring_force": f_lo,
    }
    if n_groups > 1:
        for i in range(1, n_groups + 1):
            curve[f"spring_torque_{i}"] = c[f"spring_torque_{i}"]
    checks = evaluate_checks(problem, design, points, registry)
    return Evaluation(problem, design, metrics, checks, adjustment, curve, tuple(groups))


def fit_force_polynomial(design: Design, half_width: float, degree: int = 3, points: int = DENSE_POINTS):
    """Least-squares polynomial of F_LSM over +-half_width, q in degrees, F in N (as Eq. 41).

    Returns coefficients highest power first (numpy.polyfit order).
    """
    q = np.linspace(-half_width, half_width, points)
    return np.polyfit(np.degrees(q), lsm.curves(design, q)["force"], degree)
