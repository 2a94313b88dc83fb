"""The cam's built units as a population: drawn (:func:`sample_drawn`), made a design matrix
(:func:`built_designs`) and evaluated, each column by the cam registry's own requirements, in one mapped CasADi
function (:func:`evaluate_units`)."""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from synth.jit import call_buffered, compiled
from synth.jit import enabled as jit_enabled
from synth.manufacture.cam.tolerances import SCALARS, CamToleranceSpec
from synth.manufacture.tolerances import _unit_draws as unit_draws
from synth.model import cam as cam_model
from synth.model import torsion_bar
from synth.optimise import cam as cam_opt
from synth.requirements import CamContext, Registry


def sample_drawn(spec: CamToleranceSpec, n: int | None = None, seed: int | None = None, scale=None) -> np.ndarray:
    """The drawn deviations, (rows of :attr:`CamToleranceSpec.names` x n), each within its band as the springs'
    analysis draws them ("normal": centred in the band, sigma = half band / 3, truncated at it; "uniform"),
    reproducible by ``seed``; ``scale`` (rows,): each row's deviation times it."""
    n = spec.samples if n is None else int(n)
    rng = np.random.default_rng(spec.seed if seed is None else seed)
    lo, hi = spec.lower[:, None], spec.upper[:, None]
    u = 0.5 * (lo + hi) + 0.5 * (hi - lo) * unit_draws(rng, (len(lo), n), spec.distribution)
    return u if scale is None else u * np.asarray(scale, float)[:, None]


def built_designs(spec: CamToleranceSpec, u: np.ndarray) -> tuple:
    """The as-built units of drawn deviations ``u``: the design matrix (:attr:`CamToleranceSpec.variables` x n,
    SI) and each unit's shear modulus G (n,) (:data:`TOLERANCE_MODEL`)."""
    u = np.atleast_2d(np.asarray(u, float))
    n, f = u.shape[1], spec.form_points
    d = spec.design
    names = spec.variables
    at = {k: i for i, k in enumerate(names)}
    P = np.tile(cam_opt.values_of(names, d)[:, None], (1, n))
    dev = dict(zip(SCALARS, u[f:]))
    first = at["lift_0"]
    P[first : first + spec.knots] += spec.form_map @ u[:f] + spec.secant[:, None] * dev["roller_radius"]
    P[at["roller_radius"]] += dev["roller_radius"]
    P[at["follower_rate"]] += dev["k"]
    P[at["follower_preload"]] += dev["roller_radius"] + dev["preload_setting"]
    g0 = spec.problem.torsion_bar.shear_modulus
    G = g0 + dev["G"]
    bar_d, bar_l = float(d.d) + dev["d"], float(d.L_tor) + dev["L_tor"]
    P[at["d"]], P[at["L_tor"]] = bar_d, bar_l
    # T' of the unit's bar: the design's scaled (exact at no deviation)
    P[at["T_prime"]] = float(d.T_prime) * (
        torsion_bar.rate_from_geometry(G, bar_d, bar_l) / torsion_bar.rate_from_geometry(g0, float(d.d), float(d.L_tor))
    )
    return P, G


@functools.lru_cache(maxsize=8)
def _population_function(key: tuple, registry: Registry) -> tuple:
    """Per unit (a column of the design matrix, with its context): every requirement of ``registry`` reduced over
    its domain (the worst by its sense; the RMS too where it may take one), and the curves the adjustment and the
    worst case read: K_ACFS and dK/dc0 over the window, the force error, one follower's force and the contact
    pressure over the stroke. ``key``: (the design vector's fields, the design's other fields as (name, value)
    pairs, the stroke's and the window's angles). Its body compiled (:func:`synth.jit.compiled`) where that works.
    Returns (function, {name: row of the worst}, {name: row of the RMS})."""
    names, fixed, q_s, q_w = key
    n_var = len(names)
    x = ca.SX.sym("p", n_var)
    c = ca.SX.sym("c", 5)
    v = dict(zip(names, [x[i] for i in range(n_var)]))
    lift = tuple(v[n] for n in names if n.startswith("lift_"))
    scalars = {k: val for k, val in v.items() if not k.startswith("lift_")}
    design = cam_model.CamDesign(**dict(fixed), **scalars, lift=lift)  # every other field the realised design's
    ctx = CamContext(c[0], c[1], c[2], c[3], c[4])
    where = {"stroke": np.array(q_s), "window": np.array(q_w), "point": np.zeros(1)}
    worst: list = []
    rms: list = []
    rows_worst: dict = {}
    rows_rms: dict = {}
    for r in registry:
        values = ca.vertcat(r.value(design, where[r.where], ctx))
        hi, lo = ca.mmax(values), ca.mmin(values)
        rows_worst[r.name] = len(worst)
        worst.append({"<=": hi, ">=": lo}.get(r.sense, ca.if_else(ca.fabs(hi) > ca.fabs(lo), hi, lo)))
        if r.where != "point" and r.aggregate != "worst":
            rows_rms[r.name] = len(rms)
            rms.append(ca.sqrt(ca.sumsqr(values) / values.numel()))
    K = ca.vertcat(cam_model.stiffness(design, where["window"]))
    curves = [
        ca.vertcat(*worst, *rms),
        K,
        ca.jacobian(K, v["follower_preload"]),
        ca.vertcat(cam_model.force_error(design, where["stroke"])),
        ca.vertcat(cam_model.follower_forces(design, where["stroke"])),
        ca.vertcat(cam_model.contact_stress(design, where["stroke"])),
    ]
    f = ca.Function(f"cam_population_{n_var}", [x, c], curves, {"cse": True})
    base = compiled(f) if jit_enabled() else None
    rows_rms = {k: len(worst) + i for k, i in rows_rms.items()}
    return base if base is not None else f, rows_worst, rows_rms


@dataclass(frozen=True)
class Population:
    """A population of units evaluated (SI): ``values`` {requirement: the registry's value per unit, (n,)} (the
    worst over its domain by its sense, or the RMS where the problem asks that aggregate), and the curves: ``K``,
    ``dK`` (K_ACFS and dK/dc0 over the window, (window x n)), ``force_error``, ``follower_force`` and
    ``contact_stress`` over the stroke, (stroke x n)."""

    values: dict = field(repr=False)
    K: np.ndarray = field(repr=False)
    dK: np.ndarray = field(repr=False)
    force_error: np.ndarray = field(repr=False)
    follower_force: np.ndarray = field(repr=False)
    contact_stress: np.ndarray = field(repr=False)


def evaluate_units(spec: CamToleranceSpec, P: np.ndarray, G: np.ndarray) -> Population:
    """The units of a design matrix (with each one's G) evaluated by the registry's requirements in one mapped
    CasADi call."""
    P = np.atleast_2d(np.asarray(P, float))
    n = P.shape[1]
    d = spec.design
    a = spec.angles
    fixed = tuple(
        (f.name, getattr(d, f.name)) for f in dataclasses.fields(d) if f.name != "lift" and f.name not in spec.variables
    )
    key = (spec.variables, fixed, tuple(float(x) for x in a["stroke"]), tuple(float(x) for x in a["window"]))
    f, rows_worst, rows_rms = _population_function(key, spec.registry)
    ctx = CamContext.of(spec.problem)
    C = np.array([[float(x)] for x in (ctx.q_H, ctx.window, ctx.Q_C, 0.0, ctx.min_radius)])  # type: ignore[arg-type]
    C = np.repeat(C, n, axis=1)
    C[3] = np.broadcast_to(np.asarray(G, float), (n,))
    V, K, dK, fe, ff, cs = call_buffered(f.map(n), [P, C])
    values = {}
    for r in spec.registry:
        rms = r.name in rows_rms and r.aggregate_for(spec.problem) == "rms"
        values[r.name] = np.array(V[rows_rms[r.name] if rms else rows_worst[r.name]])
    return Population(values, K, dK, fe, ff, cs)
