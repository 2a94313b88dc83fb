"""numpydoc docstrings for every name in ``synth.__all__`` and every public method of the result types.

numpydoc's own validator (``numpydoc.validate``) checks each: GL08 (no docstring), SS01 (no summary), PR01
(a parameter not documented), RT01 (no Returns section), EX01 (no Examples section). A class documents
its constructor's parameters under Parameters or Attributes (numpydoc's PR01 reads only Parameters), and
a function or method that raises in its own body documents it under Raises. ``help(synth.solve)``
documents every argument and that an infeasible problem returns rather than raises.
"""

from __future__ import annotations

import importlib
import inspect
import re

import pytest

import synth

nv = pytest.importorskip("numpydoc.validate")
from numpydoc.docscrape import NumpyDocString  # noqa: E402

CHECKS = {"GL08", "SS01", "PR01", "RT01", "EX01"}
#: The public result types: module -> class.
RESULTS = {
    "synth.evaluation": "Evaluation",
    "synth.optimise.solution": "Solution",
    "synth.dynamics.simulate": "Simulation",
    "synth.verification": "Verdict",
    "synth.frequency.tune": "Tuning",
    "synth.frequency.identify": "Identification",
    "synth.frequency.calibrate": "Calibration",
    "synth.explore": "SweepResult",
    "synth.manufacture": "ExportResult",
}


def _exported() -> list:
    names = []
    for name in synth.__all__:
        if name == "__version__":
            continue
        obj = getattr(synth, name)
        names.append(obj.__name__ if inspect.ismodule(obj) else f"{obj.__module__}.{obj.__qualname__}")
    return names


def _methods() -> list:
    names = []
    for module, cls_name in RESULTS.items():
        cls = getattr(importlib.import_module(module), cls_name)
        fields = getattr(cls, "__dataclass_fields__", {})
        for key, value in vars(cls).items():
            if key.startswith("_") or key in fields:
                continue
            if callable(value) or isinstance(value, property):
                names.append(f"{module}.{cls_name}.{key}")
    names.append("synth.result.ResultMixin._repr_html_")  # the one private name of the protocol
    return names


EXPORTED = _exported()
METHODS = _methods()


def _resolve(path: str):
    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for p in parts[i:]:
            obj = inspect.getattr_static(obj, p) if inspect.isclass(obj) else getattr(obj, p)
        return obj
    raise ImportError(path)


def _problems(path: str) -> list:
    obj = _resolve(path)
    result = nv.validate(path)
    codes = {code for code, _ in result["errors"]} & CHECKS
    if inspect.ismodule(obj):
        codes &= {"GL08", "SS01"}
    found = [f"{code} {msg}" for code, msg in result["errors"] if code in codes]
    doc = inspect.getdoc(obj) or ""
    if inspect.isclass(obj) and not issubclass(obj, Exception):  # an error's arguments are its message's parts
        found = [f for f in found if not f.startswith("PR01")]
        parsed = NumpyDocString(doc)
        named = {n.strip() for p in parsed["Parameters"] + parsed["Attributes"] for n in p.name.split(",")}
        params = [p for p in inspect.signature(obj).parameters if p not in ("self", "args", "kwargs")]
        missing = [p for p in params if p not in named]
        if missing:
            found.append(f"PR01 constructor parameters not documented: {missing}")
    function = obj.fget if isinstance(obj, property) else obj
    if inspect.isfunction(function):
        source = inspect.getsource(function)
        body = source.split('"""', 2)[-1] if '"""' in source else source
        raises = re.search(r"^\s+raise \w", body, re.M) or "pick_frame(" in body
        if raises and not NumpyDocString(doc)["Raises"]:
            found.append("RS01 raises but documents no Raises section")
    return found


@pytest.mark.parametrize("path", EXPORTED)
def test_every_exported_name_has_a_numpydoc_docstring(path):
    assert _problems(path) == []


@pytest.mark.parametrize("path", METHODS)
def test_every_public_method_of_the_result_types_has_a_numpydoc_docstring(path):
    assert _problems(path) == []


def test_the_check_finds_what_it_looks_for():
    """A planted function without Parameters, Returns, Raises or Examples fails every check."""
    import types

    module = types.ModuleType("synth_planted_doc")

    def planted(x):
        """Do a thing."""
        if x:
            raise ValueError(x)
        return x

    planted.__module__ = module.__name__
    module.planted = planted
    import sys

    sys.modules[module.__name__] = module
    try:
        found = " ".join(_problems("synth_planted_doc.planted"))
    finally:
        del sys.modules[module.__name__]
    for code in ("PR01", "RT01", "EX01", "RS01"):
        assert code in found, code


def test_the_result_types_and_the_exports_are_all_covered():
    assert len(RESULTS) == 9 and len(METHODS) >= 80
    assert {"synth.api.solve", "synth.model.design.Design", "synth.evaluation.Evaluation"} <= set(EXPORTED)


def test_help_of_solve_documents_every_argument_and_the_infeasible_answer():
    doc = NumpyDocString(inspect.getdoc(synth.solve))
    documented = {p.name for p in doc["Parameters"]}
    assert {"problem", "registry", "program", "warm", "progress", "note"} <= documented
    assert documented == set(inspect.signature(synth.solve).parameters)
    text = inspect.getdoc(synth.solve)
    assert re.search(r'infeasible problem does not raise: it returns a Solution with ``status`` "infeasible"', text)
