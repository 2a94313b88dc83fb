"""The protocol every public result type follows, and the helpers that implement its common parts.

Every result of the pipeline (:class:`~synth.evaluation.Evaluation`, :class:`~synth.optimise.Solution`,
:class:`~synth.dynamics.simulate.Simulation`, :class:`~synth.verification.Verdict`,
:class:`~synth.frequency.tune.Tuning`, :class:`~synth.frequency.identify.Identification`,
:class:`~synth.frequency.calibrate.Calibration`, :class:`~synth.explore.SweepResult`,
:class:`~synth.manufacture.ExportResult`) has:

- a short ``repr``: the status first, then the key figures in engineering units;
- ``_repr_html_()``: a compact HTML table (status, key figures, the failing checks first) that Jupyter shows;
- ``report()``: the readable report (text whose tables are Markdown);
- ``to_json()``: a JSON-able dict (``json.loads(json.dumps(x)) == x``; a non-finite number is null, and a
  top-level ``"non_finite"`` note names where, as ``synth <command> --json`` writes it; a dict that is
  JSON as it is comes back as it is, the same objects);
- ``to_pandas(what=...)``: a DataFrame (pandas imported on first use);
- ``plot()``: ``{name: matplotlib Figure}``, figures of their own (never pyplot's state).

This module imports nothing heavy: the results import it at import time.
"""

from __future__ import annotations

import functools
import html
import math
import threading
from collections.abc import Callable, Iterable
from typing import Any, Protocol, runtime_checkable

from synth.io.encode import jsonable

__all__ = ["Result", "ResultMixin", "html_summary", "json_result", "pick_frame"]


@runtime_checkable
class Result(Protocol):
    """What every public result type offers (see the module's description).

    Examples
    --------
    >>> import synth
    >>> ev = synth.evaluate("problems/liu2018_example.toml")  # doctest: +SKIP
    >>> isinstance(ev, Result)  # doctest: +SKIP
    True
    """

    def report(self) -> str: ...

    def to_json(self) -> dict: ...

    def to_pandas(self, what: str = ...) -> Any: ...

    def plot(self) -> dict: ...

    def _repr_html_(self) -> str: ...


_depth = threading.local()


def json_result(method: Callable[..., dict]) -> Callable[..., dict]:
    """Make a ``to_json`` method's dict JSON-able: numpy values as floats and lists, tuples as lists, a
    non-finite number as None with a top-level ``"non_finite"`` note naming where (the text
    :func:`synth.io.dumps_json` wrote from the raw dict). A ``to_json`` called inside another (a nested
    result) returns its raw dict: only the outermost is cleaned, so the note stays at the top.

    Parameters
    ----------
    method : callable
        A ``to_json`` method returning a dict.

    Returns
    -------
    callable
        The method, cleaning its answer.

    Examples
    --------
    >>> class R:
    ...     @json_result
    ...     def to_json(self):
    ...         return {"x": float("nan"), "y": (1, 2)}
    >>> R().to_json()["y"]
    [1, 2]
    """

    @functools.wraps(method)
    def to_json(self, *args, **kwargs):
        depth = getattr(_depth, "n", 0)
        _depth.n = depth + 1
        try:
            raw = method(self, *args, **kwargs)
        finally:
            _depth.n = depth
        if depth or _plain(raw):  # already JSON as it is: the same objects (a caller may hold them)
            return raw
        nulled: list = []
        clean = jsonable(raw, "", nulled)
        if nulled and isinstance(clean, dict):
            clean["non_finite"] = {"note": "non-finite values (NaN or infinity) written as null", "keys": nulled[:100]}
        return clean

    return to_json


def _plain(obj) -> bool:
    """True when ``obj`` survives a JSON round trip unchanged: dicts with str keys, lists, str, bool, int,
    finite floats and None only (no tuples, numpy values or non-finite numbers)."""
    if obj is None or isinstance(obj, (str, bool, int)) and type(obj) in (str, bool, int):
        return True
    if isinstance(obj, float):
        return math.isfinite(obj)
    if type(obj) is dict:
        return all(type(k) is str and _plain(v) for k, v in obj.items())
    if type(obj) is list:
        return all(_plain(v) for v in obj)
    return False


def html_summary(title: str, status: str, passed: bool | None, figures: Iterable, failing: Iterable = ()) -> str:
    """A compact HTML table of a result: its status, the failing checks first, then its key figures.

    Parameters
    ----------
    title : str
        What the result is (e.g. ``"Evaluation liu2018"``).
    status : str
        The status in words ("passed", "optimal", "FAILED", ...).
    passed : bool or None
        Colours the status (green, red; None: neither).
    figures : iterable of (str, str)
        The key figures: label and value with its engineering unit.
    failing : iterable of (str, str)
        The failing checks: name and what fails.

    Returns
    -------
    str
        HTML, every text escaped.

    Examples
    --------
    >>> "<table" in html_summary("Evaluation p", "passed", True, [("K(0)", "0.45 N/deg")])
    True
    """
    e = html.escape
    colour = "" if passed is None else (' style="color:#1a7f37"' if passed else ' style="color:#cf222e"')
    rows = [f"<tr><th>status</th><td{colour}><b>{e(str(status))}</b></td></tr>"]
    rows += [
        f'<tr><th>fails: {e(str(name))}</th><td style="color:#cf222e">{e(str(text))}</td></tr>'
        for name, text in failing
    ]
    rows += [f"<tr><th>{e(str(label))}</th><td>{e(str(value))}</td></tr>" for label, value in figures]
    return (
        f'<table class="synth-result"><caption style="text-align:left"><b>{e(title)}</b></caption>'
        + "".join(rows)
        + "</table>"
    )


def pick_frame(what: str, frames: dict[str, Callable[[], Any]]):
    """The DataFrame ``frames[what]()`` of a ``to_pandas(what=...)``.

    Parameters
    ----------
    what : str
        The table asked for.
    frames : dict of str to callable
        The tables a result offers, each made on demand.

    Returns
    -------
    pandas.DataFrame
        The table.

    Raises
    ------
    ValueError
        When ``what`` is none of ``frames``.

    Examples
    --------
    >>> pick_frame("a", {"a": lambda: 1})
    1
    """
    if not isinstance(what, str) or what not in frames:  # a list or dict is unhashable: the same clear error
        raise ValueError(f"what must be one of {', '.join(map(repr, frames))}, not {what!r}")
    return frames[what]()


class ResultMixin:
    """The parts of the protocol shared by every result: ``_repr_html_`` from :meth:`_summary`.

    A result implements ``_summary()`` returning ``(title, status, passed, figures, failing)`` as
    :func:`html_summary` takes them.

    Examples
    --------
    >>> class R(ResultMixin):
    ...     def _summary(self):
    ...         return "R", "passed", True, [("x", "1 mm")], []
    >>> "1 mm" in R()._repr_html_()
    True
    """

    def _summary(self) -> tuple:
        raise NotImplementedError

    def _repr_html_(self) -> str:
        """The result as a compact HTML table (Jupyter's rich display).

        Returns
        -------
        str
            HTML: status, failing checks first, key figures.

        Examples
        --------
        >>> html = result._repr_html_()  # doctest: +SKIP
        """
        return html_summary(*self._summary())
