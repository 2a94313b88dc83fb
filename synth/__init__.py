"""synth: optimisation-driven synthesis of low-stiffness mechanisms for active constant-force systems.

The pipeline, as a Python API (:mod:`synth.api`)::

    import synth
    problem = synth.load("problems/liu2018.toml")     # a validated Problem (file, TOML text or dict)
    solution = synth.solve(problem)                   # CasADi/IPOPT NLP -> Solution
    evaluation = synth.evaluate(problem, solution.design)
    verdict = synth.verify(problem, solution.design)  # bandwidth check + closed-loop scenarios
    front = synth.sweep(problem, front=50)            # Pareto front (DataFrame); synth.pick(front, knee=True)

Attributes are imported on first use, so ``import synth`` (and the command line) start fast.
"""

from __future__ import annotations

import importlib

__version__ = "0.2.0"

_EXPORTS = {
    "load": "synth.api",
    "evaluate": "synth.api",
    "solve": "synth.api",
    "simulate": "synth.api",
    "verify": "synth.api",
    "tune": "synth.api",
    "identify": "synth.api",
    "design_for": "synth.api",
    "suggest": "synth.api",
    "swept_sine": "synth.api",
    "export": "synth.api",
    "calibrate": "synth.api",
    "sweep": "synth.api",
    "pick": "synth.api",
    "load_problem": "synth.problem.loader",
    "Problem": "synth.problem.types",
    "Design": "synth.model.design",
    "Evaluation": "synth.evaluation",
    "Solution": "synth.optimise.solution",
    "Check": "synth.checks",
    "Requirement": "synth.requirements",
    "Registry": "synth.requirements",
    "ProblemError": "synth.errors",
    "InfeasibleError": "synth.errors",
    "SolverFailure": "synth.errors",
}
__all__ = sorted([*_EXPORTS, "examples"]) + ["__version__"]


def __getattr__(name):
    if name == "examples":  # the shipped problems (a subpackage): synth.examples.load("liu2018")
        return importlib.import_module("synth.examples")
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'synth' has no attribute {name!r}")


def __dir__():
    return __all__
