"""``verify(problem)``: both loops and every scenario against ``[verification]``; one verdict.

Two loops are checked side by side with the same controller: the one around the identified
``[plant]`` (what the rig measured, Eq. 60) and the one around the model's G1 (what is simulated:
``[dynamics]`` and the design, Eq. 53 or its servo-drive form). Each must be stable and meet
bandwidth_min, gain_margin_min, phase_margin_min and settling_time_max; their disagreement over the
crossover band is reported. The simulation (of the model) is checked per scenario.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from synth.checks import Check, checks_table
from synth.errors import ProblemError
from synth.frequency.margins import BandwidthResult, disagreement, loops
from synth.problem.types import Problem
from synth.report import fmt, table

if TYPE_CHECKING:
    from synth.dynamics.simulate import Simulation

#: The loops in the order they are reported; "identified" leads (the top level of the JSON describes it).
LOOP_NAMES = ("identified", "model")


@dataclass(frozen=True)
class LoopVerdict:
    """One loop: its margins and its checks."""

    name: str
    bandwidth: BandwidthResult
    checks: tuple

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    def to_json(self, simulation=None) -> dict:
        return {
            "bandwidth": self.bandwidth.to_json(),
            "simulation": simulation,
            "requirements": [c.to_json() for c in self.checks],
            "passed": self.passed,
        }


def loop_checks(name: str, bw: BandwidthResult, ver) -> tuple:
    """The requirements of one loop as Checks (SI: Hz, dB, rad, s, 1/s)."""
    where = f"{name} loop"
    slowest = bw.slowest_pole
    worst = slowest.real if slowest is not None else -math.inf
    unstable = [p for p in bw.poles if p.real >= 0]
    note = (
        ""
        if bw.stable
        else "unstable: closed-loop poles with non-negative real part: "
        + ", ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in unstable)
    )
    out = [Check("stable", float(worst), 0.0, "<=", "1/s", "closed-loop poles of L / (1 + L)", note, where=where)]
    if ver.bandwidth_min is not None:
        crossover, note = bw.crossover_hz, ""
        if crossover is None and bw.loop is not None and abs(complex(bw.loop(1e-6j))) < 1:
            crossover, note = 0.0, "|L| < 1 at every frequency: the loop has no gain crossover"
        out.append(
            Check(
                "bandwidth",
                crossover,
                ver.bandwidth_min,
                ">=",
                "Hz",
                "Fig. 21: gain crossover of L",
                note,
                where=where,
                key="verification.bandwidth_min",
            )
        )
    if ver.gain_margin_min is not None:
        out.append(
            Check(
                "gain_margin",
                bw.gain_margin_db,
                ver.gain_margin_min,
                ">=",
                "dB",
                "Fig. 21",
                where=where,
                key="verification.gain_margin_min",
            )
        )
    if ver.phase_margin_min is not None:
        pm = None if bw.phase_margin_deg is None else math.radians(bw.phase_margin_deg)
        out.append(
            Check(
                "phase_margin",
                pm,
                ver.phase_margin_min,
                ">=",
                "rad",
                "Fig. 21",
                where=where,
                key="verification.phase_margin_min",
            )
        )
    if ver.settling_time_max is not None:
        p = bw.slowest_pole
        note = "" if p is None else f"slowest closed-loop pole {p.real:.4g}{p.imag:+.4g}j 1/s"
        out.append(
            Check(
                "settling_time",
                bw.settling_time,
                ver.settling_time_max,
                "<=",
                "s",
                "4 / |Re p| of the slowest closed-loop pole",
                note,
                where=where,
                key="verification.settling_time_max",
            )
        )
    return tuple(out)


#: Simulated forces are checked within this (N): the simulation's own accuracy (2 to 8 RK4 substeps move
#: a force error by up to 2e-3 N through Karnopp's stick events) and the optimiser's round-off in a design.
FORCE_TOLERANCE = 0.01


def simulation_checks(sim, ver) -> tuple:
    """steady_state_error_max on fixed-end scenarios; dynamic_force_error_max where the end moves or a
    payload hangs (not the controller-off self-recovery); peak_q_max on every scenario."""
    out = []
    tol = FORCE_TOLERANCE
    for r in sim.results:
        m, kind, name = r.metrics, r.scenario.kind, r.scenario.name
        if kind == "fixed_end" and ver.steady_state_error_max is not None:
            out.append(
                Check(
                    f"steady_state_error:{name}",
                    m["steady_state_error"],
                    ver.steady_state_error_max,
                    "<=",
                    "N",
                    "Fig. 24",
                    tolerance=tol,
                    where=name,
                    key="verification.steady_state_error_max",
                )
            )
        if kind not in ("fixed_end", "impulse") and ver.dynamic_force_error_max is not None:
            out.append(
                Check(
                    f"dynamic_force_error:{name}",
                    m["max_force_error"],
                    ver.dynamic_force_error_max,
                    "<=",
                    "N",
                    "Fig. 27",
                    tolerance=tol,
                    where=name,
                    key="verification.dynamic_force_error_max",
                )
            )
        if ver.peak_q_max is not None:
            out.append(
                Check(
                    f"peak_q:{name}",
                    m["peak_q"],
                    ver.peak_q_max,
                    "<=",
                    "rad",
                    "Eq. 43: the linear window",
                    where=name,
                    key="verification.peak_q_max",
                )
            )
    return tuple(out)


@dataclass(frozen=True, repr=False)
class Verdict:
    """Both loops, the simulation and every requirement of one design.

    ``bandwidth`` is the identified loop's (the model's when the file has no [plant]), as the top
    level of the JSON has always described it; ``loops`` holds each loop.
    """

    problem: Problem
    loops: dict
    simulation: Simulation | None
    simulation_checks: tuple = ()
    disagreement: dict | None = field(default=None)

    @property
    def bandwidth(self) -> BandwidthResult:
        return next(self.loops[n].bandwidth for n in LOOP_NAMES if n in self.loops)

    @property
    def requirements(self) -> tuple:
        return tuple(c for n in LOOP_NAMES if n in self.loops for c in self.loops[n].checks) + self.simulation_checks

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.requirements)

    @property
    def failures(self) -> list:
        return [c for c in self.requirements if not c.passed]

    def __repr__(self) -> str:
        b = self.bandwidth
        bad = ", ".join(f"{c.where + ': ' if c.where else ''}{c.name}" for c in self.failures)
        return (
            f"<Verdict {self.problem.name}: {'passed' if self.passed else 'FAILED ' + bad}; crossover "
            f"{b.crossover_hz or 0:.4g} Hz, GM {b.gain_margin_db or float('nan'):.4g} dB, PM "
            f"{b.phase_margin_deg or float('nan'):.4g} deg ({b.plant}); {len(self.loops)} loops"
            f"{', ' + str(len(self.simulation.results)) + ' scenarios' if self.simulation else ''}>"
        )

    def to_pandas(self):
        """Every requirement checked (both loops and the scenarios), one row each, SI."""
        import pandas as pd  # lazy: pandas (start-up time)

        return pd.DataFrame([c.to_json() for c in self.requirements])

    def plot(self) -> dict:
        """A Bode plot per loop (``bode_<loop>``) and a figure per scenario."""
        from synth.plots import bode_loop  # lazy: matplotlib (start-up time)

        figs = {
            f"bode_{name}": bode_loop(loop.bandwidth, f"{self.problem.name}: open loop ({name} plant)")
            for name, loop in self.loops.items()
        }
        if self.simulation is not None:
            figs.update(self.simulation.plot())
        return figs

    def to_json(self) -> dict:
        sim = None if self.simulation is None else self.simulation.to_json()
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
        }

    def summary(self) -> str:
        if self.passed:
            return "every requirement passes"
        return "FAILED: " + "; ".join(
            f"{c.where}: {c.describe()}" + (f" ({c.note})" if c.note else "") for c in self.failures
        )

    def report(self) -> str:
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
        lines.append("")
        by_name = {n: {c.name: c for c in self.loops[n].checks} for n in names}
        rows = []
        for req in dict.fromkeys(c.name for n in names for c in self.loops[n].checks):
            cells = [req]
            limit = None
            for n in names:
                c = by_name[n].get(req)
                cells += ["-", "-"] if c is None else [c.cells()[1], c.status]
                limit = limit or (None if c is None else c.cells()[2])
            rows.append(cells[:1] + [limit] + cells[1:])
        headers = ["requirement", "limit"] + [h for n in names for h in (n, "result")]
        lines += [table(headers, rows), ""]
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
            lines += [self.simulation.report(), ""]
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


def verify(problem: Problem, design=None, skip_simulation: bool = False, on_result=None, note=None) -> Verdict:
    """Check both loops (and, unless skipped, simulate every scenario) against ``[verification]``.

    The identified loop needs a [plant]; the model loop needs [dynamics] and a design (``design`` or
    the problem's). Closed-loop stability is always required of each loop.
    """

    check_arguments(problem, skip_simulation)
    design = design if design is not None else problem.design
    ver = problem.verification
    found = loops(problem, design)
    if not found:
        raise ProblemError(
            problem.path, "[plant]", "an identified [plant], or [dynamics] and a design for G1", "neither"
        )
    verdicts = {n: LoopVerdict(n, bw, loop_checks(n, bw, ver)) for n, bw in found.items()}
    gap = disagreement(found["identified"], found["model"]) if len(found) == 2 else None
    sim, sim_checks = None, ()
    if not skip_simulation:
        from synth.dynamics import simulate  # lazy: scipy (start-up time)

        sim = simulate(problem, design, on_result=on_result, note=note)
        sim_checks = simulation_checks(sim, ver)
    return Verdict(problem, verdicts, sim, sim_checks, gap)
