"""One check result type: a value against a limit, shared by evaluate, solve and verify.

A :class:`Check` says what was measured (``value``, SI), against what (``limit``, SI, with a
``sense``), how much room is left (``margin``, >= 0 when it holds), whether it binds (``active``)
and, for a solve, the NLP multiplier. Every report prints checks the same way, in engineering
units (:mod:`synth.report`).

Senses: ``"<="`` and ``">="``; ``"=="`` (equal within ``tolerance``); ``"|<=|"`` (``|value| <= limit``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from synth.report import fmt, table

SENSES = ("<=", ">=", "==", "|<=|")


def _finite_or_none(x):
    return None if x is None or not math.isfinite(x) else float(x)


def margin(sense: str, value, limit):
    """Room left before the limit, SI (>= 0 holds): floats and numpy arrays alike (elementwise)."""
    if sense == "<=":
        return limit - value
    if sense == ">=":
        return value - limit
    if sense == "|<=|":
        return limit - abs(value)
    if sense == "==":
        return -abs(value - limit)
    raise ValueError(f"sense must be one of {SENSES}, not {sense!r}")


def holds(room, tolerance):
    """The one rule of "meets the limit": a margin of at least minus the round-off allowance (NaN fails);
    floats and numpy arrays alike."""
    return room >= -tolerance


def meets(sense: str, value, limit, tolerance):
    """True where ``value`` meets ``limit`` in ``sense`` within ``tolerance`` (NaN fails): the rule of
    :attr:`Check.passed`, for floats and numpy arrays alike (a Monte Carlo population, say)."""
    return holds(margin(sense, value, limit), tolerance)


@dataclass(frozen=True)
class Check:
    """One requirement checked.

    Attributes
    ----------
    name : the requirement's name (``"shear_stress"``, ``"bandwidth"``, ...)
    value : what was found, SI ``unit`` (None: the quantity does not exist, e.g. an infinite gain
        margin; it passes a lower limit and fails an upper one)
    limit : what is required, SI ``unit``
    sense : ``"<="``, ``">="``, ``"=="`` or ``"|<=|"``
    unit : SI unit of value and limit (``"N"``, ``"Pa"``, ``"N/rad"``, ``"Hz"``, ``"dB"``, ...)
    equation : where the requirement comes from (``"Eq. 33"``)
    note : what it means, one line
    tolerance : absolute round-off allowance, SI: within it the check holds, shows margin 0 and reads "active"
    multiplier : the NLP multiplier of the requirement's rows (solve only), per SI unit of the limit
    where : where it was evaluated (``"stroke"``, ``"window"``, ``"point"``, a loop or a scenario)
    key : the problem-file key the limit comes from (``"envelope.torsion_bar_length_max"``)
    at : the angle of the worst sample, rad (sampled requirements)
    entry : which of a requirement's entries is the worst, in words (the two springs of a packaging check), or ""
    resolution : the margin is shown as 0 (and the check reads "active") only within this, SI (None: the
        ``tolerance``): a simulated quantity resolved more finely than its pass allowance (a margin beyond
        it below 0 but within the tolerance still reads "active": at the limit, accepted)
    fixed_by : why the limit holds by construction (a variable the program fixes, e.g. the cam's lift at its
        last knot), or "": such a check is never "active" (it binds nothing the design could change) and
        reads "fixed"

    Examples
    --------
    >>> import synth
    >>> check = synth.evaluate("problems/liu2018_example.toml").check("stability")  # doctest: +SKIP
    >>> check.passed, check.sense  # doctest: +SKIP
    (True, '>=')
    """

    name: str
    value: float | None
    limit: float
    sense: str
    unit: str
    equation: str = ""
    note: str = ""
    tolerance: float = 0.0
    multiplier: float | None = None
    where: str = ""
    key: str | None = None
    at: float | None = None
    entry: str = ""
    resolution: float | None = None
    fixed_by: str = ""

    def __post_init__(self):
        if self.sense not in SENSES:
            raise ValueError(f"sense must be one of {SENSES}, not {self.sense!r}")

    @property
    def margin(self) -> float:
        """Room left before the limit, SI (>= 0 holds; -inf/inf for a missing value)."""
        if self.value is None:
            return math.inf if self.sense == ">=" else -math.inf
        return margin(self.sense, self.value, self.limit)

    @property
    def passed(self) -> bool:
        """True when the requirement holds (within ``tolerance``): :func:`holds`, the rule :func:`meets`
        applies to arrays."""
        return bool(holds(self.margin, self.tolerance))

    ok = passed  # the name of the JSON contract

    @property
    def _shown_within(self) -> float:
        """The room within which the margin is shown as 0 (:attr:`resolution`, else the tolerance), SI."""
        return self.tolerance if self.resolution is None else self.resolution

    @property
    def active(self) -> bool:
        """True when the limit binds: the margin is within the tolerance (above 0: within :attr:`resolution`
        where given), or the NLP multiplier is not zero and the margin within a thousand tolerances (an
        interior point's residual multiplier on a limit with room left does not bind); never for a check
        fixed by construction (:attr:`fixed_by`)."""
        if self.fixed_by:
            return False
        if self.sense == "==":
            return self.multiplier is not None  # an equality binds in a solve; in a check it just holds
        m = self.margin
        if math.isfinite(m) and -self.tolerance <= m <= self._shown_within:
            return True
        near = math.isfinite(m) and abs(m) <= 1e3 * self.tolerance
        return near and self.multiplier is not None and abs(self.multiplier) * max(abs(self.limit), 1e-300) > 1e-8

    @property
    def shown_margin(self) -> float:
        """The margin as reports show it: 0 within the tolerance (or :attr:`resolution` where given; an
        equality: its deviation, 0 within round-off of 1e-9 of the limit)."""
        m = self.margin
        allowance = 1e-9 * max(abs(self.limit), 1e-300) if self.sense == "==" else self._shown_within
        return 0.0 if math.isfinite(m) and abs(m) <= allowance else m

    @property
    def status(self) -> str:
        """``"FAIL"``, ``"active"``, ``"fixed"`` (holds by construction: :attr:`fixed_by`) or ``"ok"``."""
        if not self.passed:
            return "FAIL"
        if self.fixed_by:
            return "fixed"
        return "active" if self.active else "ok"

    @property
    def lower(self) -> float | None:
        """The lower bound the sense implies (None: none)."""
        return {">=": self.limit, "==": self.limit, "|<=|": -self.limit}.get(self.sense)

    @property
    def upper(self) -> float | None:
        """The upper bound the sense implies (None: none)."""
        return {"<=": self.limit, "==": self.limit, "|<=|": self.limit}.get(self.sense)

    def replace(self, **changes) -> Check:
        """A copy with some fields changed."""

        return replace(self, **changes)

    def to_json(self) -> dict:
        """The check as JSON (SI; non-finite numbers as null)."""
        return {
            "name": self.name,
            "value": _finite_or_none(self.value),
            "limit": _finite_or_none(self.limit),
            "sense": self.sense,
            "unit": self.unit,
            "lower": _finite_or_none(self.lower),
            "upper": _finite_or_none(self.upper),
            "margin": _finite_or_none(self.shown_margin),
            "ok": self.passed,
            "active": self.active,
            "multiplier": _finite_or_none(self.multiplier),
            "where": self.where,
            "key": self.key,
            "at": _finite_or_none(self.at),
            "equation": self.equation,
            "note": self.note,
        } | {k: v for k, v in (("entry", self.entry), ("fixed_by", self.fixed_by)) if v}

    def cells(self) -> list:
        """Report cells in engineering units: name, value, limit, margin, result."""

        if self.value is None:
            value = "inf" if self.sense == ">=" else "-"
        elif self.limit == 0 and self.active and abs(self.value) <= (self.tolerance or 0.0):
            value = fmt(0.0, self.unit)  # on a zero limit within round-off (-1e-14 mm of clearance is none)
        else:
            value = fmt(self.value, self.unit)
        if self.limit is not None and not math.isfinite(self.limit):  # no limit given: shown, not checked
            return [self.name + (f" ({self.entry})" if self.entry else ""), value, "none", "-", self.status]
        return [
            self.name + (f" ({self.entry})" if self.entry else ""),
            value,
            f"{self.sense} {fmt(self.limit, self.unit)}",
            fmt(self.shown_margin, self.unit),
            self.status,
        ]

    def describe(self) -> str:
        """One line: what failed and by how much (for error messages)."""

        if self.note and self.value is None:
            return f"{self.name}: {self.note}"
        value = "none" if self.value is None else fmt(self.value, self.unit)
        short = "" if self.passed else f" (short by {fmt(-self.margin, self.unit)})"
        entry = f" between {self.entry}" if self.entry else ""
        return f"{self.name}{entry} = {value}, required {self.sense} {fmt(self.limit, self.unit)}{short}"


def checks_table(checks, multipliers: bool = False) -> str:
    """The checks as an aligned table (Markdown), engineering units."""

    headers = ["requirement", "value", "limit", "margin", "result"]
    rows = [c.cells() for c in checks]
    if multipliers:
        headers.append("multiplier")
        for row, c in zip(rows, checks):
            shown = (
                c.multiplier if c.multiplier is not None and c.active else (0.0 if c.multiplier is not None else None)
            )
            row.append("-" if shown is None else f"{shown:.4g}")
    return table(headers, rows)
