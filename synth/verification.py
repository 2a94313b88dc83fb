"""``verify(problem)``: the bandwidth check and every scenario against ``[verification]``; one verdict."""

from __future__ import annotations

import math
from dataclasses import dataclass

from synth.frequency.margins import BandwidthResult, bandwidth_check
from synth.problem.types import Problem
from synth.report import table


@dataclass(frozen=True)
class Requirement:
    """One verified requirement: ``value`` against ``limit`` (``sense`` ">=" or "<="), in ``unit``."""

    name: str
    value: float | None
    limit: float
    unit: str
    sense: str
    note: str = ""

    @property
    def ok(self) -> bool:
        if self.value is None:  # an infinite margin, or a metric that does not exist
            return self.sense == ">="
        return self.value >= self.limit if self.sense == ">=" else self.value <= self.limit

    @property
    def shortfall(self) -> float:
        if self.value is None:
            return 0.0
        return max(0.0, self.limit - self.value) if self.sense == ">=" else max(0.0, self.value - self.limit)

    def to_json(self) -> dict:
        return {"name": self.name, "value": self.value, "limit": self.limit, "unit": self.unit, "ok": self.ok}

    def describe(self) -> str:
        if self.name == "stable":
            return self.note
        v = "inf" if self.value is None else f"{self.value:.4g}"
        return f"{self.name} = {v} {self.unit}, required {self.sense} {self.limit:.4g} {self.unit} " \
               f"(short by {self.shortfall:.3g} {self.unit})"


@dataclass(frozen=True)
class Verdict:
    """Bandwidth check, simulation and requirements of one design."""

    problem: Problem
    bandwidth: BandwidthResult
    simulation: object
    requirements: tuple

    @property
    def passed(self) -> bool:
        return all(r.ok for r in self.requirements)

    @property
    def failures(self) -> list:
        return [r for r in self.requirements if not r.ok]

    def to_json(self) -> dict:
        return {"bandwidth": self.bandwidth.to_json(),
                "simulation": None if self.simulation is None else self.simulation.to_json(),
                "requirements": [r.to_json() for r in self.requirements], "passed": self.passed}

    def summary(self) -> str:
        if self.passed:
            return "every requirement passes"
        return "FAILED: " + "; ".join(r.describe() for r in self.failures)

    def report(self) -> str:
        b = self.bandwidth
        f = lambda x, u: "-" if x is None else f"{x:.4g} {u}"  # noqa: E731
        lines = [f"synth verify: {self.problem.name} (plant: {b.plant})", "",
                 f"crossover (bandwidth) {f(b.crossover_hz, 'Hz')}, gain margin {f(b.gain_margin_db, 'dB')} at "
                 f"{f(b.phase_crossover_hz, 'Hz')}, phase margin {f(b.phase_margin_deg, 'deg')}, closed-loop -3 dB "
                 f"{f(b.closed_loop_bandwidth_hz, 'Hz')}, {'stable' if b.stable else 'UNSTABLE'}", ""]
        rows = [[r.name, "inf" if r.value is None else f"{r.value:.4g}", f"{r.sense} {r.limit:.4g}", r.unit,
                 "ok" if r.ok else "FAIL"] for r in self.requirements]
        lines += [table(["requirement", "value", "limit", "unit", "result"], rows), ""]
        if self.simulation is not None:
            lines += [self.simulation.report(), ""]
        lines.append(f"Result: {self.summary()}")
        return "\n".join(lines)


def verify(problem: Problem, design=None, skip_simulation: bool = False, on_result=None) -> Verdict:
    """Run the bandwidth check and (unless skipped) the scenarios; check them against [verification].

    Requirements: closed-loop stability always; bandwidth_min, gain_margin_min, phase_margin_min on the
    loop; steady_state_error_max on fixed-end scenarios; dynamic_force_error_max on scenarios with a
    moving end or a payload (the controller-off self-recovery is not one); peak_q_max on every scenario.
    """
    ver = problem.verification
    bw = bandwidth_check(problem, design)
    reqs = []
    worst = max((p.real for p in bw.poles), default=-math.inf)
    unstable = [p for p in bw.poles if p.real >= 0]
    note = "" if bw.stable else "unstable: closed-loop poles with non-negative real part: " + ", ".join(
        f"{p.real:.4g}{p.imag:+.4g}j" for p in unstable)
    reqs.append(Requirement("stable", float(worst), 0.0, "1/s", "<=", note))
    if ver.bandwidth_min is not None:
        reqs.append(Requirement("bandwidth", bw.crossover_hz, ver.bandwidth_min, "Hz", ">="))
    if ver.gain_margin_min is not None:
        reqs.append(Requirement("gain_margin", bw.gain_margin_db, ver.gain_margin_min, "dB", ">="))
    if ver.phase_margin_min is not None:
        reqs.append(Requirement("phase_margin", bw.phase_margin_deg, math.degrees(ver.phase_margin_min), "deg", ">="))
    sim = None
    if not skip_simulation:
        from synth.dynamics import simulate

        sim = simulate(problem, design, on_result=on_result)
        for r in sim.results:
            m, kind = r.metrics, r.scenario.kind
            if kind == "fixed_end" and ver.steady_state_error_max is not None:
                reqs.append(Requirement(f"steady_state_error:{r.scenario.name}", m["steady_state_error"],
                                        ver.steady_state_error_max, "N", "<="))
            if kind not in ("fixed_end", "impulse") and ver.dynamic_force_error_max is not None:
                reqs.append(Requirement(f"dynamic_force_error:{r.scenario.name}", m["max_force_error"],
                                        ver.dynamic_force_error_max, "N", "<="))
            if ver.peak_q_max is not None:
                reqs.append(Requirement(f"peak_q:{r.scenario.name}", math.degrees(m["peak_q"]),
                                        math.degrees(ver.peak_q_max), "deg", "<="))
    return Verdict(problem, bw, sim, tuple(reqs))
