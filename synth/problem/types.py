"""The problem: one frozen dataclass of the sections (:mod:`synth.problem.sections`), all in SI.

A :class:`Problem` validates itself on construction (:mod:`synth.problem.validate`), whether it
was read from a file, built from a dict or changed in Python (``problem.replace(...)``,
``problem.with_values(...)``), and it keeps no copy of the file's text: :meth:`Problem.to_dict`
writes the file's content from the values (:mod:`synth.problem.serialise`), which the reader
(:mod:`synth.problem.reader`) reads back.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from synth.errors import ProblemError
from synth.model.design import Design
from synth.problem.reader import sections_of
from synth.problem.schema import SECTIONS
from synth.problem.sections import (  # noqa: F401 (the sections are imported from here too)
    TOLERANCED,
    ControllerSpec,
    Duty,
    Dynamics,
    Envelope,
    Hinges,
    IdentifiedPlant,
    Objective,
    Requirements,
    Scenario,
    SolverOptions,
    SpringSpec,
    SweepSpec,
    ToleranceBand,
    Tolerances,
    TorsionBarSpec,
    Uncertainty,
    Verification,
)
from synth.problem.serialise import set_key, to_dict
from synth.problem.validate import shown_as, validate
from synth.problem.values import shown


@dataclass(frozen=True, repr=False)
class Problem:
    """A validated problem.

    Construction validates every value (ranges, cross-section rules) and raises
    :class:`~synth.errors.ProblemError` naming ``path`` and the key.

    Attributes
    ----------
    path : the file it came from (``"<dict>"``, ``"<text>"`` or ``"<python>"`` otherwise); errors name it
    name, title : ``[problem]``
    requirements, envelope, torsion_bar, springs : their sections
    design : ``[design]`` completed (q_st, T_prime, d, L_tor derived where absent), or None
    design_given : the [design] keys the file gave
    variables : ``[variables]`` as (min, max, init) per listed parameter, SI, None where not given
    objective, solver : ``[objective]``, ``[solver]``
    dynamics, controller, scenarios : ``[dynamics]`` (or None), ``[controller]``, ``[[scenarios]]``
    plant, verification : ``[plant]`` (or None), ``[verification]``
    tolerances : ``[tolerances]`` (synth export)
    sweep : ``[sweep]`` (synth sweep)
    hinges : ``[hinges]`` (the bearings of the springs' pins; the built unit's friction), or None
    duty : ``[duty]`` (the service life of fatigue and relaxation, synth export), or None
    uncertainty : ``[uncertainty]`` (the posterior spread of calibrated [dynamics] values: the bands of
        simulate and verify), or None
    extras : sections read by later commands, as tables (``[priors]``: synth calibrate's priors)
    as_written : how the file wrote its dimensional values: dotted key -> :class:`~synth.problem.values.Written`
        (the unit, and for a value given at the sling, such as a stroke as a sling travel or a stiffness in
        N/mm, that form); errors show limits in these units, and :meth:`to_dict` writes a value given at the
        sling back in its form, so that a changed reel radius converts it anew. Not part of the comparison
        of two problems (it says how values are shown, not what they are).

    Examples
    --------
    >>> import synth
    >>> problem = synth.load("problems/liu2018.toml")
    >>> problem.requirements.rated_force
    500.0
    """

    path: str
    name: str
    title: str
    requirements: Requirements
    envelope: Envelope
    torsion_bar: TorsionBarSpec
    springs: SpringSpec
    design: Design | None = None
    design_given: tuple[str, ...] = ()
    variables: dict = field(default_factory=dict)
    objective: Objective = field(default_factory=Objective)
    solver: SolverOptions = field(default_factory=SolverOptions)
    dynamics: Dynamics | None = None
    controller: ControllerSpec = field(default_factory=ControllerSpec)
    scenarios: tuple = ()
    plant: IdentifiedPlant | None = None
    uncertainty: Uncertainty | None = None
    verification: Verification = field(default_factory=Verification)
    tolerances: Tolerances = field(default_factory=Tolerances)
    sweep: SweepSpec = field(default_factory=SweepSpec)
    hinges: Hinges | None = None
    duty: Duty | None = None
    extras: dict = field(default_factory=dict)
    as_written: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        validate(self)

    def __repr__(self) -> str:
        parts = [
            "a [design]" if self.design is not None else "no [design]",
            f"{self.springs.count} springs"
            + (f" in groups of {', '.join(map(str, self.springs.groups))}" if self.springs.groups else ""),
            f"{len(self.variables)} [variables]",
            "[dynamics]" if self.dynamics is not None else "no [dynamics]",
            "[plant]" if self.plant is not None else "no [plant]",
            f"{len(self.scenarios)} scenarios",
        ]
        return f"<Problem {self.name} ({self.path}): {', '.join(parts)}>"

    def fitted(self, design):
        """``design`` with this problem's spring counts (``[springs]``: count or groups) and reel radius; a
        design of another number of spring groups is a ProblemError."""
        counts = self.springs.group_counts
        if design.n_groups != len(counts):
            raise ProblemError(
                self.path,
                "springs.groups",
                f"a design of {len(counts)} spring group{'s' if len(counts) != 1 else ''}",
                f"a design of {design.n_groups}",
            )
        return design.with_counts(counts).replace(R=self.envelope.reel_radius)

    def replace(self, **changes) -> Problem:
        """A validated copy with some fields (whole sections) changed."""
        return dataclasses.replace(self, **changes)

    def with_values(self, values: dict | None = None, **sections) -> Problem:
        """A validated copy with problem-file keys changed, values as a problem file writes them (the keys
        not changed keep the units the file gave them in errors; a value given at the sling, such as a stroke
        as a sling travel, follows a changed reel radius).

        ``problem.with_values({"envelope.torsion_bar_length_max": "450 mm"})`` or
        ``problem.with_values(envelope={"torsion_bar_length_max": "450 mm"})``; a value of None
        removes the key.
        """
        data = self.to_dict()
        if values is not None and not isinstance(values, dict):
            raise ProblemError("<python>", "with_values(values)", "a dict {'section.key': value}", shown(values))
        items = list((values or {}).items())
        for section, table in sections.items():
            if not isinstance(table, dict):
                raise ProblemError(
                    "<python>", f"with_values({section}=...)", f"a dict {{key: value}} of [{section}]", shown(table)
                )
            items += [(f"{section}.{key}", value) for key, value in table.items()]
        for key, value in items:
            try:
                set_key(data, key, value)
            except (KeyError, TypeError, AttributeError, IndexError, ValueError) as err:
                raise ProblemError(
                    self.path,
                    str(key)[:80],
                    "a problem-file key like 'envelope.e_max' or 'scenarios.<name>.<key>'",
                    str(err.args[0] if isinstance(err, KeyError) and err.args else err)[:160] or repr(key)[:80],
                ) from None
        return Problem(**sections_of(data, self.path, self.as_written))

    def in_units_written(self, key: str, value: float, kind: str | None = None) -> str:
        """An SI value of a problem-file key as text in the unit (and form) the file wrote the key in, so
        that a report shows a limit as its user wrote it: ``"100 mm"`` for a stroke given as a sling
        travel, ``"15 deg"``; a key the file gave as a bare number in SI (an angle in deg). ``kind``: the
        units kind of the value (default: the key's, from the schema)."""
        if kind is None:
            section, _, name = key.partition(".")
            spec = SECTIONS.get(section, {}).get(name)
            kind = spec.units_kind if spec is not None else None
        if kind is None:
            return f"{value:g}"
        return shown_as(self, key, value, kind)

    def to_dict(self) -> dict:
        """The problem as a problem file's tables (values with SI units); :func:`synth.load` reads it back."""
        return to_dict(self)
