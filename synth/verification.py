"""``verify(problem)``: both loops and every scenario against ``[verification]``; one verdict.

Two loops are checked side by side with the same controller: the one around the identified
``[plant]`` (what the rig measured, Eq. 60) and the one around the model's G1 (what is simulated:
``[dynamics]`` and the design, Eq. 53 or its servo-drive form). Each must be stable and meet
bandwidth_min, gain_margin_min, phase_margin_min and settling_time_max; their disagreement over the
crossover band is reported. The model loop always decides; the identified loop decides only for a
design within 5 % of the K_ACFS(0) the plant was identified at (``plant.identified_at_stiffness``,
default: that of the file's [design]), else it is reported "not applicable"
(:func:`synth.frequency.margins.judge_loops`). The simulation (of the model) is checked per scenario,
a limit reached failing it or warning of it as ``[verification] limits`` says, the rule ``synth
simulate`` applies too (:func:`synth.dynamics.simulate.simulation_checks`).

With ``[uncertainty]`` (the posterior spread of calibrated [dynamics] values) each requirement is checked
on the nominal and on a band (:mod:`synth.dynamics.posterior`): the model loop's figures on every parameter
sample's G1 (cheap; an identified [plant] is measured, not sampled: its loop keeps its one value), the
scenarios' as ``band_method`` says: "linearised" (the default) the first-order band of each requirement
from runs one standard deviation along each principal axis of the posterior (one batch on the cores,
:func:`synth.dynamics.simulate.run_directions`), "samples" every sample's simulation (one batch,
:func:`synth.dynamics.simulate.run_samples`), the check of the first. Each requirement then has a band (the
``[uncertainty] band`` percentiles) and a verdict: "passed" when the band's adverse side (and the nominal)
passes, "failed" when its favourable side (and the nominal) fails, "uncertain" when it straddles the limit;
the verdict passes only when every requirement that decides has passed. The JSON says how each band was
computed (``band_method``).

The verdict is :attr:`Verdict.passed` of :func:`verify`; its report has one Result line.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import control as ct
import numpy as np

from synth.checks import checks_table
from synth.dynamics.controller import controller_tf
from synth.dynamics.posterior import Posterior, banded, posterior, resolve_band_method
from synth.errors import ProblemError
from synth.frequency.margins import (  # noqa: F401 (loop_checks, LoopVerdict and LOOP_NAMES: this module's API)
    LOOP_NAMES,
    Applicability,
    BandwidthResult,
    LoopJudgement,
    LoopVerdict,
    analyse,
    disagreement,
    judge_loops,
    loop_checks,
)
from synth.frequency.transfer import g1_coefficients, torsional_stiffness
from synth.problem.types import Problem
from synth.report import fmt, table
from synth.result import ResultMixin, json_result, pick_frame

if TYPE_CHECKING:
    from synth.dynamics.simulate import Simulation

#: Simulated forces are checked within this (N); see :data:`synth.dynamics.simulate.FORCE_TOLERANCE`.
FORCE_TOLERANCE = 0.01
#: A simulated force's margin is shown as it is beyond this (N), and as 0 ("active") only within it: the
#: simulation's own accuracy (RK4 substeps move a force error by up to 2e-3 N,
#: :data:`synth.dynamics.simulate.FORCE_TOLERANCE`), finer than the pass allowance :data:`FORCE_TOLERANCE`,
#: which also covers the optimiser's round-off in a design and so decides the verdict alone.
FORCE_RESOLUTION = 2e-3


def simulation_checks(sim, ver) -> tuple:
    """The scenarios' requirements as Checks (:func:`synth.dynamics.simulate.simulation_checks`):
    steady_state_error_max on fixed-end scenarios; dynamic_force_error_max where the end moves or a
    payload hangs (not the controller-off self-recovery); peak_q_max on every scenario; the limits a
    scenario reached that fail it under ``[verification] limits``. A force's check passes within
    :data:`FORCE_TOLERANCE` of its limit and shows its margin as simulated beyond :data:`FORCE_RESOLUTION`
    (``Check.resolution``: 0.49018 N against 0.5 N is "margin 0.0098 N, ok", not "0 N, active")."""
    from synth.dynamics.simulate import simulation_checks as checks  # lazy: scipy (start-up time)

    return tuple(
        c.replace(resolution=FORCE_RESOLUTION) if c.unit == "N" and c.tolerance >= FORCE_RESOLUTION else c
        for c in checks(sim, ver)
    )


@dataclass(frozen=True, repr=False)
class Verdict(ResultMixin):
    """Both loops, the simulation and every requirement of one design.

    ``loops`` holds each loop (each says whether it ``decides``); ``judgement`` which loops decide and
    why (:class:`synth.frequency.margins.LoopJudgement`). ``bandwidth`` is the first deciding loop's
    (the identified loop's when it applies, as the top level of the JSON has always described it; else
    the model's). ``requirements`` are what decides: the deciding loops' checks and the scenarios';
    ``informative`` the checks of a loop that does not decide (reported, not counted). With
    ``[uncertainty]``: ``posterior`` the parameter samples and ``loop_bands`` the bands of each sampled
    loop's figures (:func:`sampled_loops`); every requirement is then a
    :class:`~synth.dynamics.posterior.BandedCheck`.

    Examples
    --------
    >>> import synth
    >>> verdict = synth.verify("problems/liu2018_example.toml", skip_simulation=True)  # doctest: +SKIP
    >>> verdict.passed  # doctest: +SKIP
    True
    """

    problem: Problem
    loops: dict
    simulation: Simulation | None
    simulation_checks: tuple = ()
    disagreement: dict | None = field(default=None)
    judgement: LoopJudgement | None = field(default=None)
    posterior: Posterior | None = field(default=None)
    loop_bands: dict = field(default_factory=dict)

    def _judgement(self) -> LoopJudgement:
        return self.judgement if self.judgement is not None else LoopJudgement(self.loops, None)

    @property
    def deciding(self) -> tuple:
        """The names of the loops that decide the verdict.

        Examples
        --------
        >>> verdict.deciding  # doctest: +SKIP
        ('identified', 'model')
        """
        return self._judgement().deciding

    @property
    def applicability(self) -> Applicability | None:
        """Whether the identified [plant] applies to the design (None without a [plant]).

        Examples
        --------
        >>> verdict.applicability.status  # doctest: +SKIP
        'applicable'
        """
        return self._judgement().applicability

    @property
    def bandwidth(self) -> BandwidthResult:
        """The first deciding loop's bandwidth check (the identified loop's when it applies, else the model's).

        Examples
        --------
        >>> verdict.bandwidth.crossover_hz  # doctest: +SKIP
        3.1
        """
        names = self.deciding or tuple(n for n in LOOP_NAMES if n in self.loops)
        return self.loops[names[0]].bandwidth

    @property
    def requirements(self) -> tuple:
        """What decides: the deciding loops' checks and the scenarios'.

        Examples
        --------
        >>> [c.name for c in verdict.requirements][:1]  # doctest: +SKIP
        ['bandwidth_min']
        """
        return self._judgement().checks + self.simulation_checks

    @property
    def informative(self) -> tuple:
        """The checks of a loop that does not decide (reported, not counted).

        Examples
        --------
        >>> verdict.informative  # doctest: +SKIP
        ()
        """
        return self._judgement().informative

    @property
    def passed(self) -> bool:
        """True when every requirement that decides passes.

        Examples
        --------
        >>> verdict.passed  # doctest: +SKIP
        True
        """
        return all(c.passed for c in self.requirements)

    @property
    def verdict(self) -> str:
        """ "passed", "failed" (a requirement that decides fails) or "uncertain" (none fails, but the band
        of one straddles its limit: with ``[uncertainty]`` only).

        Examples
        --------
        >>> verdict.verdict  # doctest: +SKIP
        'uncertain'
        """
        if self.passed:
            return "passed"
        states = {getattr(c, "verdict", "failed") for c in self.failures}
        return "failed" if "failed" in states else "uncertain"

    @property
    def failures(self) -> list:
        """The requirements that fail.

        Examples
        --------
        >>> verdict.failures  # doctest: +SKIP
        []
        """
        return [c for c in self.requirements if not c.passed]

    @property
    def warnings(self) -> list:
        """The scenarios that reached a limit that ``[verification] limits = "warn"`` makes a warning.

        Examples
        --------
        >>> verdict.warnings  # doctest: +SKIP
        []
        """
        return [] if self.simulation is None else self.simulation.warned

    def __repr__(self) -> str:
        b = self.bandwidth
        bad = ", ".join(f"{c.where + ': ' if c.where else ''}{c.name}" for c in self.failures)
        return (
            f"<Verdict {self.problem.name}: {'passed' if self.passed else 'FAILED ' + bad}; crossover "
            f"{b.crossover_hz or 0:.4g} Hz, GM {b.gain_margin_db or float('nan'):.4g} dB, PM "
            f"{b.phase_margin_deg or float('nan'):.4g} deg ({b.plant}); {len(self.loops)} loops, deciding "
            f"{'+'.join(self.deciding) or 'none'}"
            f"{', ' + str(len(self.simulation.results)) + ' scenarios' if self.simulation else ''}>"
        )

    def _summary(self) -> tuple:
        figures = []
        for name, loop in self.loops.items():
            b = loop.bandwidth
            g = lambda x, u: "none" if x is None else f"{x:.4g} {u}"  # noqa: E731
            figures.append(
                (
                    f"{name} loop" + ("" if loop.decides else " (not counted)"),
                    f"crossover {g(b.crossover_hz, 'Hz')}, GM {g(b.gain_margin_db, 'dB')}, "
                    f"PM {g(b.phase_margin_deg, 'deg')}, {'stable' if b.stable else 'UNSTABLE'}",
                )
            )
        if self.simulation is not None:
            figures.append(("scenarios", f"{len(self.simulation.results)} simulated"))
        if self.posterior is not None:
            figures.append(("bands", self._loop_bands_text() or self.posterior.describe()))
        failing = [(f"{c.where + ': ' if c.where else ''}{c.name}", c.describe()) for c in self.failures]
        status = "passed" if self.passed else ("FAILED" if self.verdict == "failed" else "FAILED (uncertain)")
        return f"Verdict {self.problem.name}", status, self.passed, figures, failing

    def to_pandas(self, what: str = "requirements"):
        """The verdict as a table.

        Parameters
        ----------
        what : {"requirements", "loops"}
            ``"requirements"``: every requirement checked (the loops and the scenarios), one row each, SI,
            ``decides`` False for the rows of a loop that does not decide; ``"loops"``: each loop's
            bandwidth figures, one row per loop.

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
        >>> verdict.to_pandas()["passed"].all()  # doctest: +SKIP
        True
        """
        import pandas as pd  # lazy: pandas (start-up time)

        def requirements():
            rows = [dict(c.to_json(), decides=True) for c in self.requirements]
            rows += [dict(c.to_json(), decides=False) for c in self.informative]
            return pd.DataFrame(rows)

        def loops():
            rows = {n: dict(self.loops[n].bandwidth.to_json(), decides=self.loops[n].decides) for n in self.loops}
            return pd.DataFrame(rows).T

        return pick_frame(what, {"requirements": requirements, "loops": loops})

    def plot(self) -> dict:
        """A Bode plot per loop (``bode_<loop>``) and a figure per scenario.

        Returns
        -------
        dict of str to matplotlib.figure.Figure
            Figures of their own (not pyplot's).

        Examples
        --------
        >>> sorted(verdict.plot())  # doctest: +SKIP
        ['bode_identified', 'bode_model']
        """
        from synth.plots import bode_loop  # lazy: matplotlib (start-up time)

        figs = {
            f"bode_{name}": bode_loop(loop.bandwidth, f"{self.problem.name}: open loop ({name} plant)")
            for name, loop in self.loops.items()
        }
        if self.simulation is not None:
            figs.update(self.simulation.plot())
        return figs

    @json_result
    def to_json(self) -> dict:
        """The ``synth verify --json`` object.

        Returns
        -------
        dict
            JSON-able (non-finite numbers as null): bandwidth, simulation, requirements, passed, loops, ...

        Examples
        --------
        >>> verdict.to_json()["passed"]  # doctest: +SKIP
        True
        """
        sim = None if self.simulation is None else self.simulation.to_json()
        app = self.applicability
        return {
            "bandwidth": self.bandwidth.to_json(),
            "simulation": sim,
            "requirements": [c.to_json() for c in self.requirements],
            "passed": self.passed,
            "loops": {
                n: (self.loops[n].to_json(sim if n == "model" else None) if n in self.loops else None)
                for n in LOOP_NAMES
            },
            "disagreement": self.disagreement,
            "bandwidth_loop": self.bandwidth.plant,
            "deciding_loops": list(self.deciding),
            "decision": self._judgement().decision(),
            "identified_applicability": None if app is None else app.to_json(),
            "not_counted": [c.to_json() for c in self.informative],
            "limits": self.problem.verification.limits or "fail",
            "warnings": self.warnings,
            "summary": self.summary(),
            **self._bands_json(),
        }

    def _bands_json(self) -> dict:
        """With ``[uncertainty]``: verdict, uncertain (the requirements whose band straddles the limit),
        uncertainty (the samples; its band_method the scenarios', loop_band_method the loops', always
        "samples"), loop_bands and band_method (the scenarios' bands': "linearised" or "samples", None
        without the simulation); {} without (the JSON of a problem without it is unchanged)."""
        if self.posterior is None:
            return {}
        sim = self.simulation
        method = None if sim is None else sim.band_method
        return {
            "verdict": self.verdict,
            "uncertain": [c.to_json() for c in self.failures if getattr(c, "verdict", "") == "uncertain"],
            "uncertainty": dict(self.posterior.to_json(), band_method=method, loop_band_method="samples"),
            "loop_bands": self.loop_bands,
            "band_method": method,
        }

    def _loop_bands_text(self) -> str:
        """The sampled loops' bands in words ("" without)."""
        out = []
        for name, b in self.loop_bands.items():
            span = lambda x, u: "-" if x is None else f"{x[0]:.4g}-{x[1]:.4g} {u}"  # noqa: E731
            out.append(
                f"{name} loop: crossover {span(b['crossover_hz'], 'Hz')}, "
                f"gain margin {span(b['gain_margin_db'], 'dB')}, phase margin {span(b['phase_margin_deg'], 'deg')}, "
                f"settling {span(b['settling_time_s'], 's')}, "
                f"stable in {b['samples_stable']} of {b['samples']} samples"
            )
        return "; ".join(out)

    def summary(self) -> str:
        """The verdict in words (the text of the Result line and of the failure line).

        Returns
        -------
        str
            One line.

        Examples
        --------
        >>> verdict.summary()  # doctest: +SKIP
        'every requirement passes'
        """
        if self.passed:
            text = "every requirement passes"
            if self.posterior is not None:
                text += f" on every band ({self.posterior.describe()}"
                sim = self.simulation
                if sim is not None and sim.linear is not None:
                    text += f"; the scenarios' {sim.describe_bands()}"
                text += ")"
        else:
            # the limits the nominal reaches are told by the simulation; a band's are told as the others
            limits = [
                c for c in self.failures if c.key == "verification.limits" and not getattr(c, "nominal_passed", False)
            ]
            parts = [
                f"{c.where}: {c.describe()}" + (f" ({c.note})" if c.note else "")
                for c in self.failures
                if c not in limits
            ]
            if limits:
                assert self.simulation is not None  # the limits' checks are the simulation's
                parts.append(self.simulation.limits_text())
            text = "FAILED: " + "; ".join(parts)
        if "identified" in self.loops and self.deciding and "identified" not in self.deciding:
            text += " (on the model loop; the identified loop does not decide: " + (
                "not applicable to this design)"
                if self.applicability is not None and self.applicability.status == "not applicable"
                else "its applicability is unknown)"
            )
        if self.warnings:
            sim = self.simulation
            assert sim is not None  # warnings come from the simulation
            text += "; warning: " + sim.limits_text(warned=True) + ' ([verification] limits = "warn")'
        return text

    def report(self) -> str:
        """The loops, every requirement, the loops' decision, the scenarios and the Result line.

        Returns
        -------
        str
            Text whose tables are Markdown.

        Examples
        --------
        >>> print(verdict.report())  # doctest: +SKIP
        synth verify: liu2018_example ...
        """
        names = [n for n in LOOP_NAMES if n in self.loops]
        lines = [f"synth verify: {self.problem.name} (loops: {', '.join(names)})", ""]
        f = lambda x, u: "-" if x is None else f"{x:.4g} {u}"  # noqa: E731
        for n in names:
            b = self.loops[n].bandwidth
            lines.append(
                f"{n} loop: crossover (bandwidth) {f(b.crossover_hz, 'Hz')}, gain margin "
                f"{f(b.gain_margin_db, 'dB')} at {f(b.phase_crossover_hz, 'Hz')}, phase margin "
                f"{f(b.phase_margin_deg, 'deg')}, closed-loop -3 dB {f(b.closed_loop_bandwidth_hz, 'Hz')}, "
                f"settling {fmt(b.settling_time, 's', 4) if math.isfinite(b.settling_time) else '-'}, "
                f"{'stable' if b.stable else 'UNSTABLE'}"
            )
        if self.posterior is not None:
            lines.append(f"bands: {self.posterior.describe()}")
            if self.loop_bands:
                lines.append(self._loop_bands_text())
            if self.simulation is not None and self.simulation.linear is not None:
                lines.append(f"scenario bands: {self.simulation.describe_bands()}")
        lines.append("")
        by_name = {n: {c.name: c for c in self.loops[n].checks} for n in names}
        rows = []
        for req in dict.fromkeys(c.name for n in names for c in self.loops[n].checks):
            cells = [req]
            limit = None
            for n in names:
                c = by_name[n].get(req)
                status = None if c is None else (c.status if self.loops[n].decides else f"({c.status})")
                cells += ["-", "-"] if c is None else [c.cells()[1], status]
                limit = limit or (None if c is None else c.cells()[2])
            rows.append(cells[:1] + [limit] + cells[1:])
        headers = ["requirement", "limit"] + [
            h for n in names for h in ((n if self.loops[n].decides else f"{n} (not counted)"), "result")
        ]
        lines += [table(headers, rows), ""]
        judgement = self._judgement()
        lines.append(f"Loops: {judgement.decision()}:")
        for n in names:
            if self.loops[n].why:
                lines.append(
                    f"- {n} loop: {'decides' if self.loops[n].decides else 'not counted'}; {self.loops[n].why}"
                )
        if judgement.extra:
            lines += ["", checks_table(judgement.extra)]
        lines.append("")
        if self.disagreement is not None:
            d = self.disagreement
            lines += [
                f"model against identified plant over the crossover band {d['band_hz'][0]:.3g}-"
                f"{d['band_hz'][1]:.3g} Hz: gain within {d['max_gain_error']:.1%}, phase within "
                f"{d['max_phase_error_deg']:.3g} deg",
                "",
            ]
        if self.simulation_checks:
            lines += ["simulation of the model:", checks_table(self.simulation_checks), ""]
        if self.simulation is not None:
            lines += [self.simulation.report(result=False), ""]
        lines.append(f"Result: {self.summary()}")
        return "\n".join(lines)


def check_arguments(problem: Problem, skip_simulation: bool = False) -> None:
    """What :func:`verify` needs, checked before any work: a loop to check (a [plant] or [dynamics]),
    and [dynamics] for the scenarios unless ``skip_simulation``. A one-line ProblemError otherwise."""

    if not isinstance(skip_simulation, bool):
        raise ProblemError("<python>", "skip_simulation", "True or False", repr(skip_simulation)[:40])
    if problem.plant is None and problem.dynamics is None:
        raise ProblemError(
            problem.path, "[plant]", "an identified [plant] or a [dynamics] section for the loop", "neither"
        )
    if not skip_simulation and problem.dynamics is None:
        raise ProblemError(
            problem.path, "[dynamics]", "a [dynamics] section for the scenarios (or skip_simulation=True)", "nothing"
        )


def sampled_loops(problem: Problem, design, post: Posterior) -> tuple:
    """The model loop of every parameter sample: C Gc G1 with each sample's [dynamics] (the problem's
    controller), a :class:`~synth.frequency.margins.BandwidthResult` each (no closed-loop -3 dB bandwidth)."""
    c = controller_tf(problem.controller)
    c_num, c_den = np.asarray(c.num[0][0], float), np.asarray(c.den[0][0], float)
    k_t, R = torsional_stiffness(design), design.R
    out = []
    for dyn in post.samples:
        g_num, g_den = g1_coefficients(dyn, k_t, R)
        loop = ct.tf(np.polymul(c_num, g_num), np.polymul(c_den, g_den))
        out.append(analyse(loop, "model", None, closed_loop_bandwidth=False))
    return tuple(out)


def _figure_band(post: Posterior, values, sense: str) -> list | None:
    """[low, high] of a loop figure over the samples (None without samples)."""
    band = post.band(values, sense)
    return None if band is None else [band[0], band[1]]


def banded_judgement(problem: Problem, design, judgement: LoopJudgement, post: Posterior) -> tuple:
    """``judgement`` with every check a :class:`~synth.dynamics.posterior.BandedCheck`: the model loop's with
    the band of its parameter samples (:func:`sampled_loops`), the identified loop's (a measured [plant])
    and the extra ones without; and the model loop's bands of its figures ({"model": ...}, or {})."""
    ver, pct = problem.verification, post.percentiles
    loops, bands = {}, {}
    for name, lv in judgement.loops.items():
        values = None
        if name == "model":
            samples = sampled_loops(problem, design, post)
            per = [loop_checks(name, bw, ver) for bw in samples]
            values = [[p[i].value for p in per] for i in range(len(lv.checks))]
            bands[name] = {
                "crossover_hz": _figure_band(post, [b.crossover_hz for b in samples], ">="),
                "gain_margin_db": _figure_band(post, [b.gain_margin_db for b in samples], ">="),
                "phase_margin_deg": _figure_band(post, [b.phase_margin_deg for b in samples], ">="),
                "settling_time_s": _figure_band(post, [b.settling_time for b in samples], "<="),
                "samples_stable": sum(b.stable for b in samples),
                "samples": len(samples),
                "band_percentiles": list(pct),
                "band_method": "samples",
            }
        checks = tuple(banded(c, None if values is None else values[i], pct) for i, c in enumerate(lv.checks))
        loops[name] = replace(lv, checks=checks)
    extra = tuple(banded(c, None, pct) for c in judgement.extra)
    return LoopJudgement(loops, judgement.applicability, extra), bands


def verify(
    problem: Problem,
    design=None,
    skip_simulation: bool = False,
    on_result=None,
    note=None,
    controller=None,
    bands: bool = True,
    scenario_samples: int | None = None,
    band_method: str | None = None,
) -> Verdict:
    """Check both loops (and, unless skipped, simulate every scenario) against ``[verification]``.

    The identified loop needs a [plant]; the model loop needs [dynamics] and a design (``design`` or
    the problem's). Closed-loop stability is always required of each loop. Which loops decide:
    :func:`synth.frequency.margins.judge_loops`. ``controller`` (a ControllerSpec) replaces the
    problem's [controller] in the loops and the scenarios (a tuner's candidate). With ``[uncertainty]``
    (and ``bands``) every requirement is checked on a band too (the module's description): the loops' of
    every parameter sample, the scenarios' as ``band_method`` says ("linearised", the default, or "samples");
    ``scenario_samples`` (which implies "samples") simulates only the first so many samples (the loops take
    them all). The verdict is :attr:`Verdict.passed`.
    """

    check_arguments(problem, skip_simulation)
    band_method = resolve_band_method(band_method, scenario_samples)
    if controller is not None:
        problem = problem.replace(controller=controller)
    design = design if design is not None else problem.design
    post = posterior(problem) if bands else None  # refuses what cannot be sampled before any work
    judgement = judge_loops(problem, design)
    found = {n: v.bandwidth for n, v in judgement.loops.items()}
    if not found:
        raise ProblemError(
            problem.path, "[plant]", "an identified [plant], or [dynamics] and a design for G1", "neither"
        )
    gap = disagreement(found["identified"], found["model"]) if len(found) == 2 else None
    loop_bands: dict = {}
    sim, sim_checks = None, ()
    # the samples' loops (Python) beside the scenarios (the compiled loop, without the GIL): one thread each
    pool = ThreadPoolExecutor(1) if post is not None and not skip_simulation else None
    try:
        later = None
        if post is not None and pool is not None:
            later = pool.submit(banded_judgement, problem, design, judgement, post)
        elif post is not None:
            judgement, loop_bands = banded_judgement(problem, design, judgement, post)
        if not skip_simulation:
            from synth.dynamics import simulate  # lazy: scipy (start-up time)

            sim = simulate(
                problem,
                design,
                on_result=on_result,
                note=note,
                bands=post is not None,
                scenario_samples=scenario_samples,
                band_method=band_method,
            )
            sim_checks = simulation_checks(sim, problem.verification)
        if later is not None:
            judgement, loop_bands = later.result()
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    return Verdict(problem, judgement.loops, sim, sim_checks, gap, judgement, post, loop_bands)
