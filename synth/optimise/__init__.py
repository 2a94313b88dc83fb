"""Synthesis: the LSM parameters as a parametric CasADi NLP (the third stage of the pipeline)."""

from synth.optimise.nlp import LSMProgram
from synth.optimise.solution import Solution
from synth.optimise.solve import solve
from synth.optimise.variables import VariableSet, variable_set

__all__ = ["LSMProgram", "Solution", "VariableSet", "solve", "variable_set"]
