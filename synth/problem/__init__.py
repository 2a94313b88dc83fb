"""Problems: schema, loading and validation (the first stage of the pipeline)."""

from synth.problem.loader import load, load_problem, parse, read_file
from synth.problem.schema import DESIGN_PARAMETERS, SECTIONS
from synth.problem.types import (
    ControllerSpec,
    Dynamics,
    Envelope,
    IdentifiedPlant,
    Objective,
    Problem,
    Requirements,
    Scenario,
    SolverOptions,
    SpringSpec,
    TorsionBarSpec,
    Verification,
)

__all__ = [
    "load",
    "load_problem",
    "parse",
    "read_file",
    "DESIGN_PARAMETERS",
    "SECTIONS",
    "ControllerSpec",
    "Dynamics",
    "Envelope",
    "IdentifiedPlant",
    "Objective",
    "Problem",
    "Requirements",
    "Scenario",
    "SolverOptions",
    "SpringSpec",
    "TorsionBarSpec",
    "Verification",
]
