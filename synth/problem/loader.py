"""Load a problem: a TOML (or JSON) file, TOML text or a dict, into a validated :class:`Problem`.

The reader (:mod:`synth.problem.reader`) reads values (types, units, unknown keys) and completes the
design; the ranges and the rules between keys are checked by the Problem itself on construction
(:mod:`synth.problem.validate`), so a problem built or changed in Python is checked just as a file is.
"""

from __future__ import annotations

import os

from synth.errors import ProblemError
from synth.problem.cam import CamProblem, is_cam, read_cam
from synth.problem.reader import MAX_FILE_BYTES, parse_text, read_file, sections_of  # noqa: F401 (re-exported)
from synth.problem.types import Problem
from synth.problem.values import suggest  # noqa: F401 (re-exported)


def load_problem(path) -> Problem:
    """Read, validate and complete a problem file.

    Parameters
    ----------
    path : str or path
        The problem file (TOML).

    Returns
    -------
    Problem
        All values SI; ``design`` completed as described in the README.

    Raises
    ------
    ProblemError
        Naming the file, the key, what was expected and what was found.

    Examples
    --------
    >>> from synth.problem import load_problem
    >>> load_problem("problems/liu2018_example.toml").design.n_springs
    8
    """
    return parse(read_file(path), path)


def load(source) -> Problem | CamProblem:
    """A validated Problem from a file path, TOML text or a dict of tables (``synth.load``).

    A string holding a newline or starting with ``[`` is TOML text; any other string or a
    :class:`~pathlib.Path` is a file.
    """
    if isinstance(source, (Problem, CamProblem)):
        return source
    if isinstance(source, dict):
        return parse(source, "<dict>")
    if isinstance(source, str) and ("\n" in source or source.lstrip().startswith("[")):
        return parse(parse_text(source, "<text>"), "<text>")
    if isinstance(source, (str, os.PathLike)):
        return load_problem(source)
    raise ProblemError("<python>", None, "a path, TOML text or a dict of tables", type(source).__name__)


def parse(data: dict, path="<dict>"):
    """A validated Problem from the tables of a problem file (relative paths from ``path``'s folder); a
    :class:`~synth.problem.cam.CamProblem` for ``[mechanism] kind = "cam"``."""
    if is_cam(data):
        return read_cam(data, path, sections_of, Problem)
    return Problem(**sections_of(data, path))
