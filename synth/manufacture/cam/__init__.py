"""The cam LSM made for manufacture (issue 22): ``synth export`` of a cam problem with a design.

From a cam design (a hand design in ``[cam]``, or the ``solution.json`` of ``synth solve``) export makes what a
workshop needs to cut the cam and assemble the unit, writes nothing itself (:func:`synth.outputs.write_export`
writes the files) and passes only when every check passes and the built units' yield is at least ``[tolerances]
yield_min`` (:data:`~synth.manufacture.cam.sheet.VERDICT_RULE`).

One module per part and stage, in the order export runs them (:func:`~synth.manufacture.cam.pipeline.export`):

- :mod:`~synth.manufacture.cam.geometry`: the outline (lobes, end-stop fillets, dwell arcs), ``cam_profile.csv``'s
  rows and the outline's checks;  :mod:`~synth.manufacture.cam.dxf`: the drawing, ``cam.dxf``
- :mod:`~synth.manufacture.cam.spring`: the follower spring to EN 13906-1 and the cam realised with it
- :mod:`~synth.manufacture.cam.inertia`: the moving parts in the two-inertia model;
  :mod:`~synth.manufacture.cam.fatigue`: the parts' fatigue under ``[duty]``;
  :mod:`~synth.manufacture.cam.envelope`: the follower assembly's envelope
- :mod:`~synth.manufacture.cam.tolerances`: the drawn bands;  :mod:`~synth.manufacture.cam.population`: the built
  units evaluated;  :mod:`~synth.manufacture.cam.montecarlo`: the Monte Carlo, the adjustment and the yield
- :mod:`~synth.manufacture.cam.sheet`: ``sheet.json``;  :mod:`~synth.manufacture.cam.sheet_md`: ``sheet.md`` (of
  :func:`~synth.manufacture.cam.sheet_md.document`, the sheet once, which :mod:`~synth.manufacture.cam.xlsx` writes
  as ``sheet.xlsx`` and :mod:`~synth.manufacture.cam.pdf` as ``sheet.pdf``: matplotlib, imported where it is used)
- :mod:`~synth.manufacture.cam.pipeline`: the stage that ties them (:func:`export`, :class:`CamExport`) and
  ``buildable.json`` (:func:`buildable_file`)

Every public name of the single module this package was is importable from it as before (``from
synth.manufacture.cam import export, outline, CamExport``); ``__all__`` names the entry points. (The modules are
not named after the functions they hold, ``outline``, ``drawing``, ``markdown`` and ``export``, so that those
names stay the functions.)

Not for the cam yet: a ``sheet.csv``, a spring catalogue, ``redesign``, a stock torsion bar (the bar is ground to the
given diameter: rounding it changes T', which the profile cancels) and the closed-loop verification within export
(``synth verify buildable.json`` does it); the sheet's notes say so.
"""

from __future__ import annotations

from synth.manufacture.cam.dxf import LAYERS as LAYERS
from synth.manufacture.cam.dxf import drawing as drawing
from synth.manufacture.cam.dxf import polyline as polyline
from synth.manufacture.cam.envelope import FOLLOWER_ASSEMBLY_MODEL as FOLLOWER_ASSEMBLY_MODEL
from synth.manufacture.cam.envelope import FollowerAssembly as FollowerAssembly
from synth.manufacture.cam.fatigue import FOLLOWER_CYCLES_PER as FOLLOWER_CYCLES_PER
from synth.manufacture.cam.fatigue import cam_fatigue as cam_fatigue
from synth.manufacture.cam.geometry import CLEARANCE_TOLERANCE as CLEARANCE_TOLERANCE
from synth.manufacture.cam.geometry import NULL_SWEEP as NULL_SWEEP
from synth.manufacture.cam.geometry import POINTS as POINTS
from synth.manufacture.cam.geometry import PROFILE_COLUMNS as PROFILE_COLUMNS
from synth.manufacture.cam.geometry import TANGENT_STEP as TANGENT_STEP
from synth.manufacture.cam.geometry import Outline as Outline
from synth.manufacture.cam.geometry import arc_dict as arc_dict
from synth.manufacture.cam.geometry import arc_points as arc_points
from synth.manufacture.cam.geometry import outline as outline
from synth.manufacture.cam.geometry import outline_checks as outline_checks
from synth.manufacture.cam.geometry import outline_samples as outline_samples
from synth.manufacture.cam.geometry import profile_rows as profile_rows
from synth.manufacture.cam.geometry import roller_clearance as roller_clearance
from synth.manufacture.cam.inertia import ARC_POINTS as ARC_POINTS
from synth.manufacture.cam.inertia import STEEL_DENSITY as STEEL_DENSITY
from synth.manufacture.cam.inertia import CamInertia as CamInertia
from synth.manufacture.cam.inertia import cam_disc as cam_disc
from synth.manufacture.cam.inertia import cam_inertia as cam_inertia
from synth.manufacture.cam.inertia import grid_stroke as grid_stroke
from synth.manufacture.cam.inertia import section as section
from synth.manufacture.cam.inertia import with_cam_inertia as with_cam_inertia
from synth.manufacture.cam.montecarlo import ADJUSTER_COVERAGE as ADJUSTER_COVERAGE
from synth.manufacture.cam.montecarlo import ADJUSTER_LOSS as ADJUSTER_LOSS
from synth.manufacture.cam.montecarlo import AS_BUILT_ASIDE as AS_BUILT_ASIDE
from synth.manufacture.cam.montecarlo import ASIDE as ASIDE
from synth.manufacture.cam.montecarlo import MEASURED as MEASURED
from synth.manufacture.cam.montecarlo import METRICS as METRICS
from synth.manufacture.cam.montecarlo import RELAXED_METRICS as RELAXED_METRICS
from synth.manufacture.cam.montecarlo import STUDY_SAMPLES as STUDY_SAMPLES
from synth.manufacture.cam.montecarlo import STUDY_SCALES as STUDY_SCALES
from synth.manufacture.cam.montecarlo import CamToleranceResult as CamToleranceResult
from synth.manufacture.cam.montecarlo import Units as Units
from synth.manufacture.cam.montecarlo import acceptance as acceptance
from synth.manufacture.cam.montecarlo import adjusted_designs as adjusted_designs
from synth.manufacture.cam.montecarlo import adjuster_range as adjuster_range
from synth.manufacture.cam.montecarlo import analyse_tolerances as analyse_tolerances
from synth.manufacture.cam.montecarlo import profile_study as profile_study
from synth.manufacture.cam.montecarlo import relaxed_designs as relaxed_designs
from synth.manufacture.cam.montecarlo import run_units as run_units
from synth.manufacture.cam.montecarlo import set_aside as set_aside
from synth.manufacture.cam.montecarlo import tolerance_notes as tolerance_notes
from synth.manufacture.cam.montecarlo import unit_metrics as unit_metrics
from synth.manufacture.cam.montecarlo import worst_case as worst_case
from synth.manufacture.cam.pipeline import NOT_YET as NOT_YET
from synth.manufacture.cam.pipeline import CamExport as CamExport
from synth.manufacture.cam.pipeline import buildable_file as buildable_file
from synth.manufacture.cam.pipeline import export as export
from synth.manufacture.cam.pipeline import problem_of as problem_of
from synth.manufacture.cam.population import Population as Population
from synth.manufacture.cam.population import built_designs as built_designs
from synth.manufacture.cam.population import evaluate_units as evaluate_units
from synth.manufacture.cam.population import sample_drawn as sample_drawn
from synth.manufacture.cam.sheet import VERDICT_RULE as VERDICT_RULE
from synth.manufacture.cam.sheet import make_sheet as make_sheet
from synth.manufacture.cam.sheet_md import METRIC_LABELS as METRIC_LABELS
from synth.manufacture.cam.sheet_md import document as document
from synth.manufacture.cam.sheet_md import markdown as markdown
from synth.manufacture.cam.sheet_md import tolerance_lines as tolerance_lines
from synth.manufacture.cam.spring import CLOSED_FORM_KNOTS as CLOSED_FORM_KNOTS
from synth.manufacture.cam.spring import DEFAULT_MATERIAL as DEFAULT_MATERIAL
from synth.manufacture.cam.spring import KEEP as KEEP
from synth.manufacture.cam.spring import KNOT_TOLERANCE as KNOT_TOLERANCE
from synth.manufacture.cam.spring import LENGTH_STEP as LENGTH_STEP
from synth.manufacture.cam.spring import MAX_LOAD_RULE as MAX_LOAD_RULE
from synth.manufacture.cam.spring import RANK_RULE as RANK_RULE
from synth.manufacture.cam.spring import REALISE_MAX as REALISE_MAX
from synth.manufacture.cam.spring import Candidate as Candidate
from synth.manufacture.cam.spring import Terms as Terms
from synth.manufacture.cam.spring import cam_problem_with as cam_problem_with
from synth.manufacture.cam.spring import choose_spring as choose_spring
from synth.manufacture.cam.spring import least_working_length as least_working_length
from synth.manufacture.cam.spring import preload_for as preload_for
from synth.manufacture.cam.spring import service_of as service_of
from synth.manufacture.cam.spring import spring_own_checks as spring_own_checks
from synth.manufacture.cam.spring import stress_max_load as stress_max_load
from synth.manufacture.cam.spring import usable_max_load as usable_max_load
from synth.manufacture.cam.spring import with_knots as with_knots
from synth.manufacture.cam.tolerances import FORM_POINTS as FORM_POINTS
from synth.manufacture.cam.tolerances import NOT_CAM_BANDS as NOT_CAM_BANDS
from synth.manufacture.cam.tolerances import PROFILE_SOURCE as PROFILE_SOURCE
from synth.manufacture.cam.tolerances import PROFILE_TOLERANCE as PROFILE_TOLERANCE
from synth.manufacture.cam.tolerances import ROLLER_SOURCE as ROLLER_SOURCE
from synth.manufacture.cam.tolerances import SCALARS as SCALARS
from synth.manufacture.cam.tolerances import SETTING_SOURCE as SETTING_SOURCE
from synth.manufacture.cam.tolerances import STROKE_POINTS as STROKE_POINTS
from synth.manufacture.cam.tolerances import TOLERANCE_KEYS as TOLERANCE_KEYS
from synth.manufacture.cam.tolerances import TOLERANCE_MODEL as TOLERANCE_MODEL
from synth.manufacture.cam.tolerances import WINDOW_POINTS as WINDOW_POINTS
from synth.manufacture.cam.tolerances import CamToleranceSpec as CamToleranceSpec
from synth.manufacture.cam.tolerances import drawn_tolerances as drawn_tolerances
from synth.manufacture.cam.tolerances import roller_it as roller_it
from synth.manufacture.cam.tolerances import tolerance_spec as tolerance_spec
from synth.manufacture.cam.xlsx import write_xlsx as write_xlsx

__all__ = [
    "LAYERS",
    "PROFILE_COLUMNS",
    "CamExport",
    "Outline",
    "buildable_file",
    "choose_spring",
    "drawing",
    "export",
    "markdown",
    "outline",
    "problem_of",
    "profile_rows",
    "write_xlsx",
]
