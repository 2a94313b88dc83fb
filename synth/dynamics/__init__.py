"""Time-domain closed-loop simulation of the ACFS (the verification stage of the pipeline)."""

from synth.dynamics.plant import Plant
from synth.dynamics.simulate import ScenarioResult, Simulation, Simulator, simulate

__all__ = ["Plant", "Simulation", "Simulator", "ScenarioResult", "simulate"]
