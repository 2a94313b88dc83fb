"""Values as the problem package shows and reads them: bounded reprs, finite numbers, units, "did you mean".

The lowest module of :mod:`synth.problem` (it imports only :mod:`synth.units`), so that the validator,
the sweep axes and the reader share one way to show a value in an error and one unit reader.
"""

from __future__ import annotations

import difflib
import math
import re
import reprlib
from dataclasses import dataclass

from synth import units
from synth.units import UnitParseError, describe

#: Names a user may reach for that the problem file spells otherwise (the model's symbols, other
#: spellings): word -> key. Used only where the key is one of the choices.
ALIASES = {
    "n": "count",
    "n_springs": "count",
    "number": "count",
    "springs": "count",
    "R": "reel_radius",
    "reel": "reel_radius",
    "q_h": "stroke",
    "half_stroke": "stroke",
    "travel": "stroke",
    "f_st": "rated_force",
    "force": "rated_force",
    "k_acfs": "min_stiffness",
    "kp": "P",
    "k_p": "P",
    "kd": "D",
    "k_d": "D",
    "G": "shear_modulus",
    "modulus": "shear_modulus",
    "tau_p": "allowable_shear_stress",
    "spring_rate": "k",
    "rate": "k",
    "stiffness": "k",
    "t": "T_prime",
    "tprime": "T_prime",
    "t_prime": "T_prime",
    "minimize": "minimise",
    "samples_count": "samples",
}

_TOKENS = re.compile(r"[^a-z0-9]+")


def _tokens(word: str) -> set:
    return {t for t in _TOKENS.split(word.lower()) if t}


def closest(word, choices) -> str | None:
    """The choice a mistyped ``word`` most likely meant, or None: an alias of :data:`ALIASES`, the same
    name in another case, a close spelling (difflib), or a choice that is a word of it (``spring_count``
    -> ``count``) or that it is a word of (``energy`` -> ``spring_energy``)."""
    w = str(word)[:100]
    cs = [str(c) for c in choices]
    if not w or not cs:
        return None
    lower = {c.lower(): c for c in cs}
    for candidate in (ALIASES.get(w), ALIASES.get(w.lower()), lower.get(w.lower())):
        if candidate in cs:
            return candidate
    close = difflib.get_close_matches(w, cs, n=1, cutoff=0.6) or difflib.get_close_matches(
        w.lower(), list(lower), n=1, cutoff=0.6
    )
    if close:
        return lower.get(close[0], close[0])
    words = _tokens(w)
    related = [
        c
        for c in cs
        if c.lower() in words or (words and words <= _tokens(c)) or (len(w) > 2 and c.lower().startswith(w.lower()))
    ]
    if not related:
        return None
    return max(related, key=lambda c: (difflib.SequenceMatcher(None, w.lower(), c.lower()).ratio(), -len(c)))


def suggest(word, choices) -> str:
    """`` (did you mean 'x'?)`` for the closest choice (:func:`closest`), or nothing."""
    close = closest(word, choices)
    return f" (did you mean {close!r}?)" if close else ""


@dataclass(frozen=True)
class Written:
    """How a problem file wrote one dimensional value: errors show the key's limits in this unit, and
    while the problem holds the value read, it is written back as the file wrote it.

    Attributes
    ----------
    text : the text written (``"15 deg"``, ``"100 mm"``): it reads back to exactly ``held``
    unit : the unit errors show it in: the text's (``"deg"``, ``"mm"``, ``"N/mm"``), or an earlier record's
    kind : the units kind it was read as (``"length"`` for a stroke given as a sling travel)
    value : its SI value in that kind (the travel in m)
    held : the SI value the problem holds for the key (the stroke in rad)
    power : the power of the reel radius R that turns ``value`` into ``held``: -1 for a sling travel or
        a torque per angle (divided by R), 1 for a sling force per sling travel (N/mm, times R), 0 for a
        value of the key's own kind
    reel_radius : R of that conversion (None when ``power`` is 0)
    """

    text: str
    unit: str
    kind: str
    value: float
    held: float
    power: int = 0
    reel_radius: float | None = None

    @property
    def at_sling(self) -> bool:
        """True for a value given at the sling (converted with the reel radius)."""
        return self.power != 0

    def form(self, held: float, reel_radius: float | None) -> float:
        """A held SI value in the written form (the stroke in rad as a sling travel in m, with ``reel_radius``)."""
        if not self.power or not reel_radius:
            return float(held)
        return float(held) / reel_radius**self.power

    def show(self, held: float, reel_radius: float | None = None, digits: int = 6) -> str:
        """A held SI value as text in the written unit and form (``"95.4930 deg"``, ``"100 mm"``)."""
        return units.text_in(self.form(held, reel_radius), self.unit, self.kind, digits)

    def current(self, held: float, reel_radius: float | None) -> bool:
        """True when the record still describes ``held`` (the value is the one read, and a value given at
        the sling was converted with this reel radius)."""
        return held == self.held and (not self.power or reel_radius == self.reel_radius)


def written(text, kind: str, value: float, held: float | None = None, power: int = 0, reel_radius=None, hint=None):
    """The :class:`Written` record of a value read from ``text`` (None for a bare number, or a text in the
    kind's SI unit as :func:`synth.units.si_text` writes it): the unit of the text; for a text in SI, the
    unit of ``hint`` (an earlier record of the key of the same kind and form: the user's "mm" where a changed
    copy of the problem gives the value in SI, "0.06 m")."""
    unit = units.unit_of(text)
    if unit is None:
        return None
    if unit == units.KINDS[kind].si:  # written back in SI by a program (si_text), or by the user
        if isinstance(hint, Written) and hint.kind == kind and hint.power == power:
            unit = hint.unit  # the unit the user gave the key in
        elif not power:  # as a bare number: nothing to remember
            return None
    return Written(text, unit, kind, float(value), float(value if held is None else held), power, reel_radius)


_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxstring, _REPR.maxother, _REPR.maxlong = 3, 76, 76, 40
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 8


def finite_number(value) -> bool:
    """A real number (not a bool) that is finite as a float: an integer of hundreds of digits is not."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    return math.isfinite(value) if isinstance(value, float) else abs(value) <= 1.7e308


def _int_text(value: int) -> str:
    if abs(value) < 10**16:
        return str(value)
    return f"a whole number of {int(math.log10(abs(value))) + 1} digits"


def shown(value, limit: int = 80) -> str:
    """A value as an error message shows it: its repr cut to ``limit`` characters, bounded in depth (a
    deeply nested list or table) and in digits (an integer of hundreds of digits)."""
    if isinstance(value, int) and not isinstance(value, bool):
        return _int_text(value)
    if value is None or isinstance(value, (bool, float, str)):
        return repr(value)[:limit]
    try:
        return _REPR.repr(value)[:limit]
    except (RecursionError, ValueError, OverflowError):  # a repr of its own that fails, an int beyond str()
        return f"a {type(value).__name__}"


def to_si(value, kind: str) -> float:
    """:func:`synth.units.to_si`, a value that is neither a string nor a number refused first with its repr
    bounded (a deeply nested list)."""
    if not isinstance(value, (str, int, float)):
        raise UnitParseError(describe(kind), f"a {type(value).__name__} ({shown(value, 60)})")
    return units.to_si(value, kind)


def check_si(value, kind: str) -> float:
    """:func:`synth.units.check_si`, a value that is not a number refused first with its repr bounded."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise UnitParseError(describe(kind), f"a {type(value).__name__} ({shown(value, 60)})")
    return units.check_si(value, kind)
