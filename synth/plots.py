"""Figures of the static analysis, one function per figure, labelled with units.

Angles are shown in degrees, forces in N, energies in J. Every function returns a
matplotlib Figure; :mod:`synth.outputs` saves them as PNG (:data:`EVALUATION_PLOTS` names the
evaluation's files).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from synth.model import cam, lsm


def subplots(*args, figsize, **kwargs):
    """A figure of its own and its axes, as ``pyplot.subplots`` gives them, but outside pyplot: the
    library never chooses a backend or keeps figures in pyplot's state (a notebook shows them inline,
    ``synth.io.figure_png`` draws them to PNG)."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kwargs)


def _window(ax, evaluation):
    w = np.degrees(evaluation.problem.requirements.control_window)
    ax.axvspan(-w, w, color="tab:green", alpha=0.12, label=f"control window ±{w:g}°")


def force_and_error(evaluation):
    """F_LSM(q) and FE(q) over the stroke with the control window marked (paper Fig. 16); with more spring
    groups a third panel: each group's share of the spring torque against the torsion bar's increment T' q."""
    c = evaluation.curve
    qd = np.degrees(c["q"])
    n_groups = evaluation.design.n_groups
    if n_groups > 1:
        fig, (a1, a2, a3) = subplots(3, 1, figsize=(7, 8.5), sharex=True)
        _group_shares(a3, evaluation)
    else:
        fig, (a1, a2) = subplots(2, 1, figsize=(7, 6), sharex=True)
    a1.plot(qd, c["force"], color="tab:blue", label="F_LSM")
    h = c.get("hysteresis")
    built = evaluation.problem.hinges is not None and h is not None and np.any(h > 0)
    if built:  # the built unit's band: F_LSM +- H, the sign by the direction of motion
        label = f"built unit, {evaluation.problem.hinges.bearing} hinges: F_LSM ± H"
        a1.fill_between(qd, c["force"] - h, c["force"] + h, color="tab:blue", alpha=0.2, label=label)
    a1.axhline(evaluation.metrics["required_force"], color="k", ls="--", lw=0.8, label="F_st")
    _window(a1, evaluation)
    a1.set_ylabel("sling force F (N)")
    a1.legend(loc="best")
    a1.set_title(f"{evaluation.problem.name}: force over the stroke")
    a2.plot(qd, c["force_error"], color="tab:red")
    if built:
        a2.fill_between(qd, c["force_error"] - h, c["force_error"] + h, color="tab:red", alpha=0.2, label="FE ± H")
        mb = evaluation.metrics["max_force_error_built"]
        a2.axhline(mb, color="tab:purple", ls="--", lw=0.8)
        a2.axhline(-mb, color="tab:purple", ls="--", lw=0.8, label=f"built max |FE| + H = {mb:.3g} N")
    _window(a2, evaluation)
    m = evaluation.metrics["max_force_error"]
    a2.axhline(m, color="tab:red", ls=":", lw=0.8)
    a2.axhline(-m, color="tab:red", ls=":", lw=0.8, label=f"max |FE| = {m:.3g} N")
    a2.set_xlabel("LSM angle q (deg)" if n_groups == 1 else "")
    a2.set_ylabel("force error F − F_st (N)")
    a2.legend(loc="best")
    for a in fig.axes:
        a.grid(True, alpha=0.3)
    return fig


def _group_shares(ax, evaluation) -> None:
    """Each spring group's share of the spring torque, less its value at q = 0 (what cancels T' q), N*m."""
    c, d = evaluation.curve, evaluation.design
    qd = np.degrees(c["q"])
    zero = int(np.argmin(np.abs(c["q"])))
    total = np.zeros_like(c["q"])
    for i, g in enumerate(d.groups, start=1):
        share = c[f"spring_torque_{i}"] - c[f"spring_torque_{i}"][zero]
        total += share
        label = f"group {i}: {int(g.count)} springs, e {g.e * 1e3:.1f} mm, r {g.r * 1e3:.1f} mm"
        label += f", phi {np.degrees(g.phi):.1f}°"
        ax.plot(qd, share, label=label)
    ax.plot(qd, total, color="k", lw=1.2, label="all springs")
    ax.plot(qd, d.T_prime * c["q"], color="k", ls="--", lw=0.8, label="torsion bar T′q")
    ax.set_xlabel("LSM angle q (deg)")
    ax.set_ylabel("spring torque − its value at 0 (N·m)")
    ax.legend(loc="best", fontsize=7)


def energies(evaluation):
    """Energy of torsion bar, springs and LSM over the stroke, with the ideal bound (Fig. 2, 7)."""
    c = evaluation.curve
    qd = np.degrees(c["q"])
    fig, ax = subplots(figsize=(7, 4.5))
    ax.plot(qd, c["torsion_energy"], label="torsion bar V_tor")
    ax.plot(qd, c["spring_energy"], label="springs V_spr")
    ax.plot(qd, c["torsion_energy"] + c["spring_energy"], label="LSM V_tor + V_spr")
    ax.axhline(
        evaluation.metrics["ideal_spring_energy"], color="k", ls="--", lw=0.8, label="ideal spring energy T′q_H²/2"
    )
    ax.set_xlabel("LSM angle q (deg)")
    ax.set_ylabel("elastic energy (J)")
    ax.set_title(f"{evaluation.problem.name}: energies")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    return fig


def _force_axes(ax, title: str) -> None:
    """Labels, grid and legend of a figure of sling-force curves over the LSM angle."""
    ax.set_xlabel("LSM angle q (deg)")
    ax.set_ylabel("sling force F (N)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def force_settings(evaluation, count: int = 5):
    """Force curves for several pre-twists q_st between the min and design settings (Fig. 10)."""
    ev, d = evaluation, evaluation.design
    q = ev.curve["q"]
    fig, ax = subplots(figsize=(7, 4.5))
    for q_st in np.linspace(ev.adjustment["q_st_for_min"], ev.adjustment["q_st_for_design"], count):
        f = lsm.curves(d.replace(q_st=float(q_st)), q)["force"]
        ax.plot(np.degrees(q), f, label=f"q_st = {np.degrees(q_st):.1f}° (F_st = {d.T_prime * q_st / d.R:.0f} N)")
    _force_axes(ax, f"{ev.problem.name}: force settings by pre-twist (FE unchanged)")
    return fig


def installed_lengths(evaluation):
    """Force curves for several installed spring lengths l_st (Fig. 12)."""
    ev, d = evaluation, evaluation.design
    q = ev.curve["q"]
    l_zero = ev.adjustment["l_st_zero_stiffness"]
    span = max(abs(d.l_st - l_zero), 0.5e-3)
    lengths = sorted({l_zero - span, l_zero, d.l_st, l_zero + 2 * span})
    fig, ax = subplots(figsize=(7, 4.5))
    for l_st in lengths:
        dd = lsm.with_installed_shift(d, float(l_st) - d.l_st)  # every group's by the same
        c = lsm.curves(dd, q)
        k0 = float(lsm.stiffness(dd, 0.0)) * np.pi / 180
        which = "l_st" if d.n_groups == 1 else "l_st_1 (all groups shifted alike)"
        ax.plot(np.degrees(q), c["force"], label=f"{which} = {l_st * 1e3:.2f} mm (K(0) = {k0:+.3f} N/deg)")
    _force_axes(ax, f"{ev.problem.name}: force by installed spring length")
    return fig


def cam_figure(solution):
    """The cam LSM: its force error over the stroke, and the cam's outline (a lobe per follower, the stroke's
    part drawn) with the pitch curve and every follower's roller at q = 0, to scale."""
    prof = solution.profile(361)
    q = prof["angle"]
    fig, (a1, a2) = subplots(1, 2, figsize=(11, 4.5))
    fe = np.asarray(cam.force_error(solution.design, q), float).ravel()
    a1.plot(np.degrees(q), fe, color="tab:red")
    a1.set_xlabel("LSM angle q (deg)")
    a1.set_ylabel("force error F − F_st (N)")
    a1.set_title(f"{solution.problem.name}: cam LSM force error (max {np.max(np.abs(fe)):.3g} N)")
    a1.grid(True, alpha=0.3)
    n = int(solution.design.followers)
    for k in range(n):
        c, s_ = np.cos(2 * np.pi * k / n), np.sin(2 * np.pi * k / n)
        a2.plot(1e3 * (c * prof["cam_x"] - s_ * prof["cam_y"]), 1e3 * (s_ * prof["cam_x"] + c * prof["cam_y"]), "k")
        a2.plot(
            1e3 * (c * prof["pitch_x"] - s_ * prof["pitch_y"]),
            1e3 * (s_ * prof["pitch_x"] + c * prof["pitch_y"]),
            "tab:blue",
            ls="--",
            lw=0.8,
        )
    t = np.linspace(0, 2 * np.pi, 361)
    rb = float(solution.design.base_radius) * 1e3
    a2.plot(rb * np.cos(t), rb * np.sin(t), color="0.6", lw=0.8, label="base circle")
    mid = len(q) // 2  # q = 0 (the profile's angles are symmetric, an odd count)
    rr = float(solution.design.roller_radius) * 1e3
    for k in range(n):  # every follower's roller, on its lobe
        c, s_ = np.cos(2 * np.pi * k / n), np.sin(2 * np.pi * k / n)
        x, y = 1e3 * prof["pitch_x"][mid], 1e3 * prof["pitch_y"][mid]
        a2.plot(
            c * x - s_ * y + rr * np.cos(t),
            s_ * x + c * y + rr * np.sin(t),
            "tab:orange",
            label=f"rollers at q = 0 ({n})" if k == 0 else "_nolegend_",
        )
    a2.set_aspect("equal")
    a2.set_xlabel("x (mm)")
    a2.set_ylabel("y (mm)")
    a2.set_title("cam outline over the stroke (solid), pitch curve (dashed)")
    a2.legend(loc="best", fontsize=8)
    a2.grid(True, alpha=0.3)
    return fig


EVALUATION_PLOTS = {
    "force.png": force_and_error,
    "energy.png": energies,
    "force_settings.png": force_settings,
    "installed_lengths.png": installed_lengths,
}


def scenario_figure(result, problem):
    """Sling force, LSM angle and motor speed of one simulated scenario, with the limits marked."""
    t, s, sc = result.t, result.series, result.scenario
    fig, (a1, a2, a3) = subplots(3, 1, figsize=(8, 8), sharex=True)
    key = "lsm_force" if sc.kind == "impulse" else "force"
    a1.plot(t, s[key], lw=0.9, label="LSM force" if key == "lsm_force" else "sling force")
    a1.plot(t, s["reference"], "k--", lw=0.8, label="reference")
    a1.axvspan(t[0], result.metrics["settle"], color="0.85", label="transient (excluded)")
    a1.set_ylabel("force (N)")
    a1.legend(loc="best", fontsize=8)
    a1.set_title(f"{problem.name}: {sc.name} ({sc.kind})")
    w = np.degrees(problem.requirements.control_window)
    a2.plot(t, np.degrees(s["q"]), lw=0.9, color="tab:purple")
    for sign in (-1, 1):
        a2.axhline(sign * w, color="tab:green", ls=":", lw=0.8)
    a2.set_ylabel("LSM angle q (deg)")
    a3.plot(t, s["omega1"], lw=0.9, color="tab:orange", label="input speed")
    lim = problem.dynamics.speed_limit
    a3.axhline(lim, color="tab:red", ls=":", lw=0.8, label="speed limit")
    a3.axhline(-lim, color="tab:red", ls=":", lw=0.8)
    a3.set_ylim(-1.2 * max(np.max(np.abs(s["omega1"])), 1e-3), 1.2 * max(np.max(np.abs(s["omega1"])), 1e-3))
    a3.set_ylabel("LSM input speed (rad/s)")
    a3.set_xlabel("time (s)")
    a3.legend(loc="best", fontsize=8)
    for a in (a1, a2, a3):
        a.grid(True, alpha=0.3)
    return fig


def excitation_grid_figure(result, problem):
    """Force-error amplitude and phase lag over the excitation grid (paper Fig. 27-28)."""
    cells = result.grid
    amps = sorted({c["amplitude"] for c in cells})
    fig, (a1, a2) = subplots(2, 1, figsize=(7, 7), sharex=True)
    for a in amps:
        row = sorted((c for c in cells if c["amplitude"] == a), key=lambda c: c["frequency_hz"])
        f = [c["frequency_hz"] for c in row]
        a1.plot(f, [c["force_error_max"] for c in row], "o-", label=f"{a * 1e3:.1f} mm/s")
        a2.plot(f, [c["phase_lag_deg"] for c in row], "o-", label=f"{a * 1e3:.1f} mm/s")
    a1.set_ylabel("max force error (N)")
    a1.set_title(f"{problem.name}: sinusoidal velocity excitation of the sling end")
    a1.legend(fontsize=8, title="velocity amplitude")
    a2.set_ylabel("phase lag of the force error (deg)")
    a2.set_xlabel("excitation frequency (Hz)")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    return fig


def bode_loop(result, title: str):
    """Bode plot of the open loop L(s) with both margins marked (paper Fig. 21)."""
    import control as ct  # lazy: python-control (start-up time)

    w = np.logspace(-2, 3, 2000) * 2 * np.pi
    resp = ct.frequency_response(result.loop, w)
    mag, phase = np.abs(resp.complex).ravel(), np.degrees(np.unwrap(np.angle(resp.complex).ravel()))
    f = w / (2 * np.pi)
    fig, (a1, a2) = subplots(2, 1, figsize=(7, 6.5), sharex=True)
    a1.semilogx(f, 20 * np.log10(mag), color="tab:blue")
    a1.axhline(0, color="k", lw=0.7)
    a2.semilogx(f, phase, color="tab:blue")
    a2.axhline(-180, color="k", lw=0.7)
    if result.gain_crossover_hz:
        fc = result.gain_crossover_hz
        a1.axvline(fc, color="tab:green", ls=":", lw=0.8)
        ph_c = np.interp(fc, f, phase)
        a2.vlines(fc, -180, ph_c, color="tab:green", lw=2, label=f"PM = {result.phase_margin_deg:.3g}° at {fc:.3g} Hz")
    if result.phase_crossover_hz and result.gain_margin_db is not None:
        fp = result.phase_crossover_hz
        a2.axvline(fp, color="tab:red", ls=":", lw=0.8)
        a1.vlines(
            fp,
            -result.gain_margin_db,
            0,
            color="tab:red",
            lw=2,
            label=f"GM = {result.gain_margin_db:.3g} dB at {fp:.3g} Hz",
        )
    a1.set_ylabel("|L| (dB)")
    a2.set_ylabel("arg L (deg)")
    a2.set_xlabel("frequency (Hz)")
    a1.set_title(title)
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(loc="best", fontsize=8)
    return fig


def bode_fit(freq_hz, measured, identification, title: str):
    """Bode plot of measured frequency-response data against a fitted transfer function (Fig. 18), or of the
    data alone when ``identification`` is None. Gain in dB of N per rad/s of the speed command."""
    fig, (a1, a2) = subplots(2, 1, figsize=(7, 6.5), sharex=True)
    a1.semilogx(freq_hz, 20 * np.log10(np.abs(measured)), "o", ms=4, label="data")
    a2.semilogx(freq_hz, np.degrees(np.unwrap(np.angle(measured))), "o", ms=4)
    if identification is not None:
        ff = np.logspace(np.log10(min(freq_hz)), np.log10(max(freq_hz)), 400)
        fit = identification.response(ff)
        error = getattr(identification, "fit_error", None)
        a1.semilogx(
            ff, 20 * np.log10(np.abs(fit)), label="fit" + (f" (error {error:.2%})" if error is not None else "")
        )
        a2.semilogx(ff, np.degrees(np.unwrap(np.angle(fit))))
    a1.set_ylabel("gain (dB re 1 N per rad/s)")
    a2.set_ylabel("phase (deg)")
    a2.set_xlabel("frequency (Hz)")
    a1.set_title(title)
    a1.legend(fontsize=8)
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
    return fig
