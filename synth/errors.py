"""Error types of synth; only :mod:`synth.cli` turns them into messages and exit codes.

Exit codes: 0 success, 1 a check failed, 2 bad input (:class:`ProblemError`),
3 infeasible problem (:class:`InfeasibleError`), 4 solver failure (:class:`SolverFailure`).
"""

from __future__ import annotations

#: The "file" an error in an argument of a call names (its key is the argument, e.g. ``band_hz``); the
#: command line shows such an error with the argument's option (``<command line>: --band``).
ARGUMENT = "<python>"


class SynthError(Exception):
    """Base class of the errors a user can act on."""

    exit_code = 1


class ProblemError(SynthError):
    """A problem file (or a command-line argument) is wrong.

    Parameters
    ----------
    file : str
        The file the error is in (or :data:`ARGUMENT` for an argument of a call).
    key : str or None
        The dotted key, for example ``"requirements.stroke"``; None for the whole file.
    expected : str
        What was expected there.
    found : str
        What was found there.

    Examples
    --------
    >>> str(ProblemError("p.toml", "requirements.stroke", "an angle", "'fast'"))
    "p.toml: requirements.stroke: expected an angle, found 'fast'"
    """

    exit_code = 2

    def __init__(self, file, key, expected, found):
        self.file = str(file)
        self.key = key
        self.expected = expected
        self.found = found
        where = f"{self.file}: {key}" if key else self.file
        message = f"{where}: expected {expected}, found {found}"
        super().__init__(" ".join(message.split()))


class InfeasibleError(SynthError):
    """The requirements cannot be met together (the solver's phase one says which).

    Examples
    --------
    >>> InfeasibleError("no controller passes").exit_code
    3
    """

    exit_code = 3


class SolverFailure(SynthError):
    """The NLP solver failed for a reason other than infeasibility.

    Examples
    --------
    >>> SolverFailure("IPOPT: Restoration_Failed").exit_code
    4
    """

    exit_code = 4
