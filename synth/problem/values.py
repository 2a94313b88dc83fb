"""Values as the problem package shows and reads them: bounded reprs, finite numbers, units, "did you mean".

The lowest module of :mod:`synth.problem` (it imports only :mod:`synth.units`), so that the validator,
the sweep axes and the reader share one way to show a value in an error and one unit reader.
"""

from __future__ import annotations

import difflib
import math
import reprlib

from synth import units
from synth.units import UnitParseError, describe


def suggest(word, choices) -> str:
    """`` (did you mean 'x'?)`` for the closest choice, or nothing."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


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
