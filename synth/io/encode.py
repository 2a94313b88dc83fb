"""Encoders of results: JSON without non-finite numbers, CSV, TOML (through tomli-w) and PNG figures."""

from __future__ import annotations

import csv
import io
import json
import math
import sys

import tomli_w


def jsonable(obj, path="", nulled=None):
    """A copy of ``obj`` that JSON can hold: numpy scalars and arrays as floats and lists, tuples as
    lists, non-finite floats as None (their dotted paths appended to ``nulled``)."""
    if nulled is None:
        nulled = []
    if isinstance(obj, dict):
        return {str(k): jsonable(v, f"{path}.{k}" if path else str(k), nulled) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [
            v if type(v) is float and math.isfinite(v) else jsonable(v, f"{path}[{i}]", nulled)
            for i, v in enumerate(obj)
        ]  # a finite float as it is: a curve's thousands of points need no path each
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):
        return jsonable(obj.tolist(), path, nulled)
    if isinstance(obj, str):  # lone surrogates (undecodable file names) cannot be encoded: replaced
        return obj.encode("utf-8", "surrogateescape").decode("utf-8", "replace")
    if isinstance(obj, bool) or obj is None or isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        if math.isfinite(obj):
            return obj
        nulled.append(path)
        return None
    try:
        return jsonable(float(obj), path, nulled)
    except (TypeError, ValueError):
        return str(obj)


def _plain(obj):
    """json's ``default``: numpy scalars and arrays, tuples."""
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def dumps_json(obj, indent=None) -> str:
    """JSON text of an object; non-finite numbers become null and a top-level ``"non_finite"`` list
    names where (a note for the reader)."""
    try:  # the common case: everything finite
        return json.dumps(obj, indent=indent, allow_nan=False, default=_plain)
    except (ValueError, TypeError):
        pass
    nulled: list = []
    clean = jsonable(obj, "", nulled)
    if nulled and isinstance(clean, dict):
        clean["non_finite"] = {"note": "non-finite values (NaN or infinity) written as null", "keys": nulled[:100]}
    return json.dumps(clean, indent=indent, allow_nan=False)


def figure_png(fig) -> bytes:
    """A matplotlib figure as PNG bytes (drawn on its own Agg canvas: no backend is chosen; a figure of
    pyplot's, if given one, is closed there)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None and pyplot.fignum_exists(getattr(fig, "number", -1)):
        pyplot.close(fig)
    return buf.getvalue()


def csv_text(rows, fieldnames=None) -> str:
    """CSV text of a list of dicts (header from the first row) or of a header and rows."""
    buf = io.StringIO()
    if fieldnames is None:
        dw = csv.DictWriter(buf, fieldnames=list(rows[0]) if rows else [])
        dw.writeheader()
        dw.writerows(rows)
    else:
        w = csv.writer(buf)
        w.writerow(fieldnames)
        w.writerows(rows)
    return buf.getvalue()


def toml_text(data: dict) -> str:
    """TOML text through tomli-w (never string formatting): quotes, backslashes and newlines escaped."""

    return tomli_w.dumps(jsonable(data))
