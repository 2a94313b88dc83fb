"""synth: optimisation-driven synthesis of low-stiffness mechanisms for active constant-force systems.

The pipeline: ``load_problem`` (problem file, SI) -> ``evaluate`` (static analysis of a design)
-> ``solve`` (CasADi NLP over the design) -> verification.
"""

from synth.evaluate import Evaluation, evaluate
from synth.model.design import Design
from synth.problem import Problem, load_problem

__all__ = ["Design", "Evaluation", "Problem", "evaluate", "load_problem"]
__version__ = "0.1.0"
