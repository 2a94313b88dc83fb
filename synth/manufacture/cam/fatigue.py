"""The built cam's fatigue under ``[duty]``.

**Fatigue under** ``[duty]`` (:func:`cam_fatigue`, the sheet's ``fatigue``, as the springs' export's:
:mod:`synth.manufacture.fatigue`): the follower springs by EN 13906-1, their force k_f (c0 + s(q)) over the duty's q
history counted by rainflow (:func:`~synth.manufacture.fatigue.force_fatigue`; every follower sees the same
history, its lobe the same lift), the stress range against the permissible stroke of the wire's Goodman-type line;
the torsion bar as the springs' LSM's (:func:`~synth.manufacture.fatigue.bar_fatigue`: the same part). A check
each (``follower_spring_fatigue``, ``torsion_bar_fatigue``) fails export when the part cannot survive the duty,
naming it, its safety factor and its life; the block stress is the follower spring's own check.
"""

from __future__ import annotations

from synth.manufacture import fatigue
from synth.manufacture.cam.common import column
from synth.manufacture.fatigue import FatigueResult
from synth.manufacture.springs import SpringDesign, block_check, is_cyclic
from synth.model import cam as cam_model
from synth.problem.cam import CamProblem

#: How a follower spring counts its load cycles (the sheet's ``fatigue.springs.spring_cycles_per``).
FOLLOWER_CYCLES_PER = (
    "per repetition of the duty (a q cycle is two load cycles of a follower spring: its compression is largest at "
    "q = 0, on the lobe's crest, and least at the cycle's ends)"
)


def cam_fatigue(problem: CamProblem, design: cam_model.CamDesign, spring: SpringDesign) -> FatigueResult:
    """The built cam's fatigue under the problem's ``[duty]`` (:mod:`synth.manufacture.fatigue`; an empty result
    without one): the follower springs by EN 13906-1, their force k_f (c0 + s(q)) over the duty's q history counted
    by rainflow (:func:`~synth.manufacture.fatigue.force_fatigue`: every follower sees the same history, its lobe
    the same lift), and the torsion bar as the springs' LSM's (:func:`~synth.manufacture.fatigue.bar_fatigue`: the
    same part, T'(q + q_st) at the design force, the smallest h9 diameter, K_f at the heads)."""
    base = problem.base
    if not is_cyclic(base):
        return FatigueResult()
    history = fatigue.duty_history(problem, design, duty=base.duty)
    forces = float(spring.rate) * column(cam_model.compression(design, history.q))
    springs = fatigue.force_fatigue(
        base.duty,
        spring,
        (("every follower", forces),),
        history,
        part="follower springs",
        name="follower_spring_fatigue",
        cycles_per=FOLLOWER_CYCLES_PER,
    )
    return FatigueResult(springs, fatigue.bar_fatigue(base, design, history), block_check(spring), history)
