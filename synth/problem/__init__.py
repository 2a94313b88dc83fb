"""Problem files: schema, loading and validation (the first stage of the pipeline)."""

from synth.problem.loader import load_problem, read_file
from synth.problem.schema import DESIGN_PARAMETERS, SECTIONS
from synth.problem.types import (
    Envelope, Objective, Problem, Requirements, SolverOptions, SpringSpec, TorsionBarSpec)

__all__ = ["load_problem", "read_file", "DESIGN_PARAMETERS", "SECTIONS", "Envelope", "Objective",
           "Problem", "Requirements", "SolverOptions", "SpringSpec", "TorsionBarSpec"]
