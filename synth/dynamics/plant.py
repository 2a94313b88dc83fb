"""Time-domain model of the ACFS (model.md section 5, Eq. 44-52) as a compiled CasADi step.

Bodies: the input side J1 (motor, brake, reducer, coupling, LSM input terminal; Eq. 44) at angle
theta1, and the reel J2 (LSM output terminal) at theta2; q = theta1 - theta2. The LSM torque is the
nonlinear :func:`synth.model.mechanism.torque` of the design: the springs' (:func:`synth.model.lsm.torque`) or the
cam's (:func:`synth.model.cam.torque`, its spline evaluated piecewise at the symbolic q).

The drive (two models, chosen by ``[dynamics] speed_loop_gain``):

- ``"ideal"`` (no speed_loop_gain: the paper's Eq. 52-53): a speed source. The reference filter
  Tm^2 w'' + 2 xi_m Tm w' + w = Km sat(u, speed limit) (Eq. 52) gives w; the drive supplies the
  torque tau = J1 (w' + (w - w1)/Tm) + load that makes w1 track w (computed torque), clipped to the
  torque limit, so J1, mu1 and the input friction act only at the limit.
- ``"servo"`` (speed_loop_gain k_v given): a proportional speed loop acting on the real inertia
  through Eq. 47. With the same reference filter,

      tau = sat(k_v (w - w1), torque limit)
      J1 w1' = tau - mu1 w1 - f1 - T_LSM(q) - mu2 (w1 - w2) - f_rel                 (Eq. 47)

  The drive yields under load: a steady LSM torque T needs a standing speed error T / k_v. With the
  reel held, G1(s) = k_v Gm(s) (mu2 s + K_t) / (R (J1 s^2 + (k_v + mu1 + mu2) s + K_t)): four poles
  and one zero like the identified Eq. 60, and Eq. 53 as k_v -> infinity (synth.frequency.transfer).

  With a compliant element (``coupling_stiffness`` k_c, ``coupling_damping`` c_c; :attr:`Structure.coupled`)
  the input side is two bodies: the drive body J_d = J1 - J_i (motor, brake, reducer) at theta_d, on which
  the speed loop acts, and the LSM input body J_i = ``coupling_inertia`` at theta1, joined by the coupling
  torque T_c = k_c (theta_d - theta1) + c_c (omega_d - omega1):

      tau = sat(k_v (w - omega_d), torque limit)
      J_d omega_d' = tau - mu1 omega_d - f1 - T_c
      J_i omega1'  = T_c - T_LSM(q) - mu2 (omega1 - omega2) - f_rel

  (a two-mass mode; G1 in :func:`synth.loop.g1_polynomials`). The input-ground friction f1 acts on the
  drive body, the relative pair's on the input body. (theta_d, omega_d) are the last two plant states, so
  the first two stay the LSM input terminal's.

The sling: "prescribed" (theta2 given: fixed end or an excitation source; the sling force is what
holds the reel, F = [T_LSM + mu2 (w1 - w2) + f_rel - mu3 w2 - f3 - J2 a2] / R, Eq. 48) or "free" (the
reel carries a load F_app(t) and an optional payload mass m on the sling:
(J2 + m R^2) a2 = T_LSM + mu2 (w1 - w2) + f_rel - mu3 w2 - f3 - R (F_app - F_g), sling force
F = F_app - F_g + m R a2, with F_g a compressive ground contact under the payload).

Coulomb friction on the three pairs (input-ground f1, relative f_rel, reel-ground f3), F_C sgn(v)
while a pair slides (Eq. 45-46). The relative pair's F_C is ``coulomb_relative`` plus, with
``[hinges]`` (:attr:`Structure.hinges`), the friction torque of the springs' pins and guides
T_f(q) = :func:`synth.model.friction.friction_torque` (a function of q through the spring loads and
the pins' swing rates: the same expression as the force law's hysteresis, H = T_f / R, taken at the
start of each servo period and held over its substeps), so the pair's magnitude changes with q in both
friction models:

- ``"stick_slip"`` (Karnopp): inside the stick band |v| < v_s a pair transmits the torque that keeps
  it locked (with a correction that brings v to zero in 2 substeps), up to F_C. A sliding pair adds
  a constant torque and no damping, so the small-signal model is the linear one; a stuck pair locks.
  Where two pairs could both hold (the drive side and the LSM at a fixed end), the drive-side pair
  takes the torque first: it sits between the motor and the input terminal; with a coupling the drive
  body's pair sees only its own torques and J_d, the relative pair J_i in place of J1. The prescribed
  reel's pair holds nothing inside its band (the sling does). With the ideal drive the input cannot stick
  (its speed is imposed): f1 and f_rel then follow F_C clip(v / v_s, -1, 1).
- ``"smooth"``: F_C tanh(v / v_s) on every pair. Near v = 0 it acts as a damper of F_C / v_s.

Each servo period: measure the force (noise, the sensor's filter, quantisation, optional one-period
delay), run the discrete controller, hold the command, integrate with RK4 substeps. The step is one
CasADi Function whose numeric inputs are the state, the per-period inputs and a parameter vector
(``PARAMS``: the drive, friction, controller and scenario values), so one compiled function serves
every controller and every [dynamics] value of the same structure (:class:`Structure`); ``mapaccum``
runs it over the horizon in compiled code.

The force sensor's first-order filter (``sensor_time_constant`` tau_s) runs at the servo rate on the noisy
force before quantisation: m_f[k] = a m_f[k-1] + (1 - a) (F[k] + noise[k]), a = exp(-T / tau_s) (the
parameter ``sensor_filter``; a = 0 without a filter, a pass-through with the same numbers). Against the
continuous 1 / (tau_s s + 1) of G1 it leads by about (omega T / 2) / (1 + (omega tau_s)^2), which the
zero-order hold of the command (a lag of omega T / 2) about cancels. The output "measured" is what the
controller sees (filtered, quantised); "force" the true sling force.

State vector: the plant's (theta1, omega1, w, w', [theta2, omega2 when free], [theta_d, omega_d when
coupled]), the controller's two, the filter's m_f, the last measurement.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from dataclasses import dataclass

import casadi as ca
import numpy as np

from synth.dynamics.controller import discrete_controller
from synth.jit import compiled
from synth.model import mechanism
from synth.model.mechanism import Mechanism, friction_torque
from synth.problem.types import ControllerSpec, Dynamics

#: Rows of the per-step input matrix (see Plant.simulate).
N_INPUTS = 9
#: Per-step outputs of the simulation, in order.
OUTPUTS = ("force", "lsm_force", "q", "omega1", "motor_torque", "command", "theta2", "omega2", "measured")
#: The parameter vector of the compiled step, in order (SI).
PARAMS = (
    "mass",
    "enabled",
    "ground_stiffness",
    "ground_damping",
    "q_st",
    "brake",
    "J1",
    "J2",
    "mu1",
    "mu2",
    "mu3",
    "coulomb_input",
    "coulomb_relative",
    "coulomb_output",
    "friction_velocity",
    "motor_gain",
    "motor_time_constant",
    "motor_damping",
    "speed_loop_gain",
    "speed_limit",
    "torque_limit",
    "sensor_resolution",
    "ctrl_A11",
    "ctrl_A12",
    "ctrl_A21",
    "ctrl_A22",
    "ctrl_B1",
    "ctrl_B2",
    "ctrl_C1",
    "ctrl_C2",
    "ctrl_D",
    "pin_friction",
    "guide_friction",
    "coupling_stiffness",
    "coupling_damping",
    "coupling_inertia",
    "sensor_filter",
)
#: States of the discrete controller C(s) Gc(s) (Eq. 61-62 make it second order).
N_CTRL = 2


def fastest_rate(dyn: Dynamics) -> tuple[float, str]:
    """The fastest rate of the drive's linear dynamics, 1/s, and what it is (RK4 needs rate x substep well
    below 2.8): the speed loop and the viscous terms on the drive body (k_v + mu1 (+ mu2 when rigid)) / J_d,
    and with a compliant element the two-mass mode sqrt(k_c (1 / J_d + 1 / J_i)) and the input body's damping
    (c_c + mu2) / J_i (the reel held: mu2 acts on J_i alone). (0, "") for the ideal drive."""
    if dyn.speed_loop_gain is None:
        return 0.0, ""
    j_d = dyn.drive_inertia
    if not dyn.coupled:
        return (dyn.speed_loop_gain + dyn.mu1 + dyn.mu2) / j_d, "(speed_loop_gain + mu1 + mu2) / J1"
    k_c, j_i = dyn.coupling_stiffness or 0.0, dyn.coupling_inertia or 1.0
    rates = [
        ((dyn.speed_loop_gain + dyn.mu1) / j_d, "(speed_loop_gain + mu1) / (J1 - coupling_inertia)"),
        (math.sqrt(k_c * (1 / j_d + 1 / j_i)), "the coupling's mode sqrt(k_c (1 / (J1 - J_i) + 1 / J_i))"),
        ((dyn.coupling_damping + dyn.mu2) / j_i, "(coupling_damping + mu2) / coupling_inertia"),
    ]
    return max(rates)


def _sat(x, limit):
    return ca.fmin(ca.fmax(x, -limit), limit)


@dataclass(frozen=True)
class Structure:
    """What fixes the compiled graph: everything else is a parameter.

    Attributes
    ----------
    mode : "prescribed" (the sling end's motion is given) or "free" (a load on the sling)
    coulomb : Coulomb friction on (False: the paper's linear analysis)
    friction : "stick_slip" or "smooth"
    drive : "ideal" or "servo"
    delay : one servo period of delay in the loop
    quantise : the force sensor quantises (sensor_resolution > 0)
    substeps : RK4 steps per servo period
    servo_period : s
    hinges : the relative pair carries the hinge friction T_f(q) of the pins and guides (``[hinges]``
        with a friction above zero; the parameters pin_friction and guide_friction give its numbers)
    coupled : a compliant element between the drive body and the LSM input body (``coupling_stiffness``
        given; servo drive only): two more plant states, theta_d and omega_d
    """

    mode: str
    coulomb: bool
    friction: str
    drive: str
    delay: bool
    quantise: bool
    substeps: int
    servo_period: float
    hinges: bool = False
    coupled: bool = False

    @classmethod
    def of(cls, dyn: Dynamics, mode: str, coulomb: bool = True, hinges: bool = False) -> Structure:
        """The structure of a run; ``hinges``: the hinges have friction (only counted with ``coulomb``)."""
        hinges = bool(coulomb and hinges)
        has_coulomb = bool(coulomb and (dyn.coulomb_input or dyn.coulomb_output or dyn.coulomb_relative or hinges))
        return cls(
            mode,
            has_coulomb,
            dyn.friction_model,
            "ideal" if dyn.speed_loop_gain is None else "servo",
            bool(dyn.delay),
            dyn.sensor_resolution > 0,
            int(dyn.substeps),
            float(dyn.servo_period),
            hinges,
            bool(dyn.coupled),
        )


def parameters(
    dyn: Dynamics,
    ctrl: ControllerSpec,
    q_st: float,
    mass: float = 0.0,
    enabled: bool = True,
    ground_stiffness: float = 0.0,
    ground_damping: float = 0.0,
    brake: bool = False,
    pin_friction: float = 0.0,
    guide_friction: float = 0.0,
) -> np.ndarray:
    """The parameter vector (``PARAMS`` order) of one run; ``pin_friction`` (mu r_p, m) and ``guide_friction``
    (mu_g c_t) are the hinges' (:class:`synth.materials.HingeFriction`), used where :attr:`Structure.hinges`.

    The coupling's stiffness, damping and inertia are 0 for a rigid input (unused by its step); the
    sensor filter's ``sensor_filter`` = exp(-servo_period / sensor_time_constant), 0 without a filter."""
    A, B, C, D = discrete_controller(ctrl, dyn.servo_period)
    if A.shape != (N_CTRL, N_CTRL):
        raise ValueError(f"the controller has {A.shape[0]} states, the compiled step {N_CTRL}")
    tau_s = dyn.sensor_time_constant or 0.0
    values = {
        "mass": mass,
        "enabled": 1.0 if enabled else 0.0,
        "ground_stiffness": ground_stiffness,
        "ground_damping": ground_damping,
        "q_st": q_st,
        "brake": 1.0 if brake else 0.0,
        "speed_loop_gain": dyn.speed_loop_gain or 0.0,
        "ctrl_A11": A[0, 0],
        "ctrl_A12": A[0, 1],
        "ctrl_A21": A[1, 0],
        "ctrl_A22": A[1, 1],
        "ctrl_B1": B[0, 0],
        "ctrl_B2": B[1, 0],
        "ctrl_C1": C[0, 0],
        "ctrl_C2": C[0, 1],
        "ctrl_D": D[0, 0],
        "pin_friction": pin_friction,
        "guide_friction": guide_friction,
        "coupling_stiffness": dyn.coupling_stiffness if dyn.coupled else 0.0,
        "coupling_damping": dyn.coupling_damping if dyn.coupled else 0.0,
        "coupling_inertia": dyn.coupling_inertia if dyn.coupled else 0.0,
        "sensor_filter": math.exp(-dyn.servo_period / tau_s) if tau_s > 0 else 0.0,
    }
    for name in PARAMS:
        if name not in values:
            values[name] = getattr(dyn, name)
    return np.array([float(values[n]) for n in PARAMS])


class Plant:
    """The compiled closed-loop step of one design for one :class:`Structure`.

    Build with :func:`plant_for` (cached): the numeric values come with each run (:func:`parameters`).
    """

    #: Servo periods per compiled chunk: the horizon runs as repeated calls of one compiled loop.
    CHUNK = 1000

    def __init__(self, design: Mechanism, structure: Structure, jit: bool = True):
        self.design = design  # its q_st becomes the parameter's symbol in the step
        self.structure = structure
        self.mode = structure.mode
        if structure.coupled and structure.drive != "servo":
            raise ValueError("a compliant element (coupling_stiffness) needs the servo drive (speed_loop_gain)")
        self.n_plant = (6 if self.mode == "free" else 4) + (2 if structure.coupled else 0)
        self.n_ctrl = N_CTRL
        self.n_state = self.n_plant + self.n_ctrl + 2  # and the sensor filter's state, the last measurement
        self.step = self._build_step()
        self.compiled = False
        self.chunk = self._build_chunk(jit)

    # -- continuous dynamics -----------------------------------------------------------------
    def _ground(self, p, th2, w2):
        """Ground contact under the payload (y = R theta2 < 0): a compressive spring-damper, N."""
        R = self.design.R
        y, v = R * th2, R * w2
        return ca.if_else(y < 0, ca.fmax(0, -p["ground_stiffness"] * y - p["ground_damping"] * v), 0)

    def _rhs(self, p, x, u, end, f_app, h, t_f=0):
        """State derivative, drive torque and sling force at one instant.

        ``end`` = (theta2, omega2, alpha2) of the reel in prescribed mode (None in free mode); ``t_f`` the
        hinges' friction torque T_f (with :attr:`Structure.hinges`). Returns (dx, tau, F, F_lsm).
        """
        st, R = self.structure, self.design.R
        free = self.mode == "free"
        coupled = st.coupled
        th1, w1, w, a = x[0], x[1], x[2], x[3]
        th2, w2, a2 = (x[4], x[5], None) if free else end
        m = p["mass"]
        J1, J2e = p["J1"], p["J2"] + m * R * R
        if coupled:  # the drive body (theta_d, omega_d) and the LSM input body J_i beyond the coupling
            thd, wd = x[-2], x[-1]
            Ji = p["coupling_inertia"]
            Jd = J1 - Ji
            Tc = p["coupling_stiffness"] * (thd - th1) + p["coupling_damping"] * (wd - w1)
        T = mechanism.torque(self.design, th1 - th2)
        vr = w1 - w2
        visc = p["mu2"] * vr
        brake = p["brake"]
        tm = p["motor_time_constant"]
        wc = _sat(p["motor_gain"] * u, p["speed_limit"])
        da = (wc - w - 2 * p["motor_damping"] * tm * a) / tm**2
        tc = 2 * h  # Karnopp: a stuck pair's residual speed decays in two substeps
        vs = p["friction_velocity"]
        fc1, fcr, fc3 = p["coulomb_input"], p["coulomb_relative"], p["coulomb_output"]
        if st.hinges:  # the pins' and guides' friction torque (>= 0), besides coulomb_relative
            fcr = fcr + t_f
        A2 = None
        if free:
            A2 = T + visc - p["mu3"] * w2 - R * (f_app - self._ground(p, th2, w2))
        servo = st.drive == "servo"
        if coupled:  # A_d: the drive body's torques but its friction; A1: the input body's but the relative pair's
            tau = _sat(p["speed_loop_gain"] * (w - wd), p["torque_limit"])
            Ad = tau - p["mu1"] * wd - Tc
            A1 = Tc - T - visc
        elif servo:
            tau = _sat(p["speed_loop_gain"] * (w - w1), p["torque_limit"])
            A1 = tau - p["mu1"] * w1 - T - visc
        a1_ref = a + (w - w1) / tm  # the ideal drive's acceleration

        # -- Coulomb friction ---------------------------------------------------------------
        if not st.coulomb:
            f1 = fr = f3 = 0
        elif st.friction == "smooth":
            f1 = fc1 * ca.tanh((wd if coupled else w1) / vs)
            fr, f3 = fcr * ca.tanh(vr / vs), fc3 * ca.tanh(w2 / vs)
        else:
            b1, br, b3 = ca.fabs(w1) < vs, ca.fabs(vr) < vs, ca.fabs(w2) < vs
            k1, kr, k3 = fc1 * ca.sign(w1), fcr * ca.sign(vr), fc3 * ca.sign(w2)
            fr0 = ca.if_else(br, 0, kr)  # the relative pair before it is resolved: kinetic, or nothing held yet
            if coupled:  # the drive body's pair: its own torques (the coupling's is a state's), J_d
                f1 = ca.if_else(ca.fabs(wd) < vs, _sat(Ad + Jd * wd / tc, fc1), fc1 * ca.sign(wd))
                A1_net, J1_rel = A1, Ji  # the relative pair sees the input body alone
            elif servo:
                f1 = ca.if_else(b1, _sat(A1 - fr0 + J1 * w1 / tc, fc1), k1)
                A1_net, J1_rel = A1 - f1, J1
            else:
                f1 = fc1 * _sat(w1 / vs, 1.0)
            if free:
                f3 = ca.if_else(b3, _sat(A2 + fr0 + J2e * w2 / tc, fc3), k3)
                if servo:  # both bodies move together while the pair holds
                    c1 = ca.if_else(brake > 0.5, 0, J2e / (J1_rel + J2e))
                    need = c1 * A1_net - (1 - c1) * (A2 - f3) + J2e * (1 - c1) * vr / tc
                else:  # the ideal drive imposes the input's motion
                    a1 = ca.if_else(brake > 0.5, 0, a1_ref)
                    need = J2e * a1 - (A2 - f3) + J2e * vr / tc
                fr = ca.if_else(br, _sat(need, fcr), kr)
            else:
                f3 = ca.if_else(b3, 0, k3)  # inside its band the sling holds the reel
                if servo:
                    fr = ca.if_else(br, _sat(A1_net - J1_rel * a2 + J1_rel * vr / tc, fcr), kr)
                else:
                    fr = fcr * _sat(vr / vs, 1.0)

        # -- the input side -------------------------------------------------------------------
        if coupled:
            dw1 = (A1 - fr) / Ji
        elif servo:
            dw1 = (A1 - f1 - fr) / J1
        else:
            load = p["mu1"] * w1 + f1 + T + visc + fr
            tau = _sat(J1 * a1_ref + load, p["torque_limit"])
            dw1 = (tau - load) / J1
        held = brake > 0.5  # the brake holds the input side (with a coupling: both of its bodies)
        dx = ca.vertcat(ca.if_else(held, 0, w1), ca.if_else(held, 0, dw1), a, da)
        if free:
            dw2 = (A2 + fr - f3) / J2e
            dx = ca.vertcat(dx, w2, dw2)
            F = f_app - self._ground(p, th2, w2) + m * R * dw2
        else:
            F = (T + visc + fr - p["mu3"] * w2 - f3 - p["J2"] * a2) / R
        if coupled:
            dx = ca.vertcat(dx, ca.if_else(held, 0, wd), ca.if_else(held, 0, (Ad - f1) / Jd))
        return dx, tau, F, T / R

    # -- one servo period ---------------------------------------------------------------------
    def _build_step(self) -> ca.Function:
        st = self.structure
        T = st.servo_period
        n_sub = st.substeps
        h = T / n_sub
        X = ca.SX.sym("x", self.n_state)
        # per-step inputs: theta2, omega2, alpha2 at t_k and theta2, omega2 at t_k+1; F_app; F_ref; noise;
        # an external speed command added to the controller's (swept-sine identification)
        U = ca.SX.sym("u", N_INPUTS)
        Pv = ca.SX.sym("p", len(PARAMS))
        p = {name: Pv[i] for i, name in enumerate(PARAMS)}
        self.design = self.design.replace(q_st=p["q_st"])
        xp = X[: self.n_plant]
        xc = X[self.n_plant : self.n_plant + self.n_ctrl]
        prev_filtered = X[self.n_plant + self.n_ctrl]
        prev_meas = X[-1]
        th2a, w2a, a2a, th2b, w2b, f_app, f_ref, noise, u_ext = (U[i] for i in range(N_INPUTS))

        def end_at(s):
            """Cubic Hermite interpolation of the prescribed reel angle, speed and acceleration, s in [0, 1]."""
            h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
            th = h00 * th2a + h10 * T * w2a + h01 * th2b + h11 * T * w2b
            d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
            w = (d00 * th2a + d01 * th2b) / T + d10 * w2a + d11 * w2b
            e00, e10, e01, e11 = 12 * s - 6, 6 * s - 4, -12 * s + 6, 6 * s - 2
            acc = (e00 * th2a + e01 * th2b) / T**2 + (e10 * w2a + e11 * w2b) / T
            return th, w, acc

        free = self.mode == "free"
        # The hinges' friction torque T_f(q) at the period's start, held over its substeps: q moves by about
        # 1e-4 rad in a period and T_f by less than 1e-4 of itself; this adds about a tenth to the step's cost
        # (T_f at every RK4 stage: a fifth)
        t_f = 0
        if st.hinges:
            q_k = xp[0] - (xp[4] if free else th2a)
            t_f = friction_torque(self.design, q_k, p["pin_friction"], p["guide_friction"])
        _, _, F, F_lsm = self._rhs(p, xp, 0, None if free else (th2a, w2a, a2a), f_app, h, t_f)
        af = p["sensor_filter"]  # 0: no filter, and the same numbers (0 * m + 1 * x is x)
        filtered = af * prev_filtered + (1 - af) * (F + noise)
        meas = filtered
        if st.quantise:
            res = p["sensor_resolution"]
            meas = ca.floor(meas / res + 0.5) * res
        used = prev_meas if st.delay else meas
        e = f_ref - used
        Ad = ca.vertcat(ca.horzcat(p["ctrl_A11"], p["ctrl_A12"]), ca.horzcat(p["ctrl_A21"], p["ctrl_A22"]))
        Bd = ca.vertcat(p["ctrl_B1"], p["ctrl_B2"])
        Cd = ca.horzcat(p["ctrl_C1"], p["ctrl_C2"])
        u = p["enabled"] * (ca.mtimes(Cd, xc) + p["ctrl_D"] * e) + u_ext
        xc_next = ca.mtimes(Ad, xc) + Bd * e
        _, tau, _, _ = self._rhs(p, xp, u, None if free else (th2a, w2a, a2a), f_app, h, t_f)
        x = xp
        for k in range(n_sub):
            s0 = k / n_sub

            def f(xx, s):
                return self._rhs(p, xx, u, None if free else end_at(s), f_app, h, t_f)[0]

            k1 = f(x, s0)
            k2 = f(x + h / 2 * k1, s0 + 0.5 / n_sub)
            k3 = f(x + h / 2 * k2, s0 + 0.5 / n_sub)
            k4 = f(x + h * k3, s0 + 1.0 / n_sub)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        th2_now = xp[4] if free else th2a
        w2_now = xp[5] if free else w2a
        y = ca.vertcat(F, F_lsm, xp[0] - th2_now, xp[1], tau, u, th2_now, w2_now, meas)
        X_next = ca.vertcat(x, xc_next, filtered, meas)
        outs = [ca.cse(X_next), ca.cse(y)]  # the two spring halves and the RK4 stages share terms
        return ca.Function("acfs_step", [X, U, Pv], outs, ["x", "u", "p"], ["x_next", "y"])

    def _build_chunk(self, jit: bool) -> ca.Function:
        """CHUNK steps as one function (mapaccum), compiled to C when a compiler is at hand."""
        loop = self.step.mapaccum("acfs_chunk", self.CHUNK, [0], [0])
        X, U, P = ca.MX.sym("x", self.n_state), ca.MX.sym("u", N_INPUTS, self.CHUNK), ca.MX.sym("p", len(PARAMS))
        outs = loop.call([X, U, ca.repmat(P, 1, self.CHUNK)])  # both outputs, as a list
        vm = ca.Function("acfs_chunk_vm", [X, U, P], outs)
        if not jit:
            return vm

        f = compiled(ca.Function("acfs_chunk_c", [X, U, P], outs))
        if f is None:
            return vm
        self.compiled = True
        return f

    def simulate(self, x0: np.ndarray, inputs: np.ndarray, params: np.ndarray) -> dict:
        """Run the closed loop over all columns of ``inputs`` (N_INPUTS x N); OUTPUTS arrays of length N, and
        ``states``.

        Inputs per column: theta2, omega2, alpha2 at t_k; theta2, omega2 at t_k+1 (prescribed mode);
        F_app (free mode: the load on the sling, m g - F_ext for a payload); F_ref; sensor noise;
        an external speed command (rad/s) added to the controller's. ``params``: :func:`parameters`.

        The compiled chunk (CHUNK servo periods a call; the last input column repeated to fill the last chunk) reads
        its inputs from and writes its states and outputs into time-major buffers, each chunk a slice of them
        (nothing copied per chunk; a chunk's last state is the next one's start where it lies). The buffers are
        the calling thread's, kept for its next run up to :data:`REUSE_STEPS`: the cells of a grid and the runs of
        a batch do not allocate (and fault in) fresh ones each. The returned arrays are the run's own.
        """
        n, c = inputs.shape[1], self.CHUNK
        rows = -(-n // c) * c
        if n == 0:
            return {**{name: np.empty(0) for name in OUTPUTS}, "states": np.empty((self.n_state, 0))}
        kept = _SCRATCH.__dict__.setdefault("buffers", {})
        held = kept.get(self.n_state)
        if held is not None and held[0].shape[0] >= rows:
            u, xs, ys = held
        else:
            u, xs, ys = (np.empty((rows, width)) for width in (N_INPUTS, self.n_state, len(OUTPUTS)))
            if rows <= REUSE_STEPS:
                kept[self.n_state] = (u, xs, ys)
        u[:n] = inputs.T
        u[n:rows] = inputs[:, -1]
        x, p = np.array(x0, float), np.array(params, float)
        buf, run = self.chunk.buffer()
        # the ignores: casadi's stub asks for the byte size that its SWIG wrapper takes from the memoryview itself,
        # and numpy's stub gives ndarray the buffer protocol only for Python >= 3.12
        buf.set_arg(2, memoryview(p))  # type: ignore[call-arg, arg-type]  # wrong stubs: see above
        for k in range(rows // c):
            chunk = slice(k * c, (k + 1) * c)
            buf.set_arg(0, memoryview(x))  # type: ignore[call-arg, arg-type]  # wrong stubs: see above
            buf.set_arg(1, memoryview(u[chunk]))  # type: ignore[call-arg]  # wrong stub: see above
            buf.set_res(0, memoryview(xs[chunk]))  # type: ignore[call-arg]  # wrong stub: see above
            buf.set_res(1, memoryview(ys[chunk]))  # type: ignore[call-arg]  # wrong stub: see above
            run()
            x = xs[(k + 1) * c - 1]
        y = ys[:n].T.copy()
        out = {name: y[i] for i, name in enumerate(OUTPUTS)}
        out["states"] = xs[:n].T.copy()
        return out

    def initial_state(
        self, params: np.ndarray, q0: float = 0.0, theta2: float = 0.0, omega2: float = 0.0, f_ref: float = 0.0
    ) -> np.ndarray:
        """Rest at LSM angle q0 (theta1 = theta2 + q0), the loop in equilibrium there.

        With the servo drive the drive already holds the LSM torque T(q0): its reference is
        w = T / k_v and the controller sits at the constant output u = w / Km, i.e. at the error
        e0 = u / (C Gc)(0); the last measurement is F_ref - e0. With the ideal drive (or the
        controller off) everything starts at zero and the last measurement is F_ref. A coupling carries
        T(q0) at rest: theta_d = theta1 + T(q0) / k_c, omega_d = 0 (the drive body then holds it as the
        rigid input does). The sensor filter's state is the last measurement (before quantisation).
        """
        p = dict(zip(PARAMS, np.asarray(params, float)))
        x = np.zeros(self.n_state)
        x[0] = theta2 + q0
        if self.mode == "free":
            x[4], x[5] = theta2, omega2
        x[-1] = f_ref
        t_lsm = float(mechanism.torque(self.design.replace(q_st=p["q_st"]), q0))
        if self.structure.coupled:
            x[self.n_plant - 2] = x[0] + t_lsm / p["coupling_stiffness"]
        if self.structure.drive == "servo" and p["brake"] < 0.5:
            w0 = t_lsm / p["speed_loop_gain"]
            x[2] = w0
            if p["enabled"] > 0.5:
                A = np.array([[p["ctrl_A11"], p["ctrl_A12"]], [p["ctrl_A21"], p["ctrl_A22"]]])
                B = np.array([p["ctrl_B1"], p["ctrl_B2"]])
                C = np.array([p["ctrl_C1"], p["ctrl_C2"]])
                xs_per_e = np.linalg.solve(np.eye(N_CTRL) - A, B)  # steady controller state per unit error
                e0 = w0 / p["motor_gain"] / (C @ xs_per_e + p["ctrl_D"])
                x[self.n_plant : self.n_plant + N_CTRL] = xs_per_e * e0
                x[-1] = f_ref - e0
        x[self.n_plant + N_CTRL] = x[-1]  # the filter at rest on the last measurement
        return x


_CACHE: dict = {}


#: Servo periods up to which :meth:`Plant.simulate` keeps a thread's chunk buffers for its next run (at most about
#: 8 MB a thread and state size); a longer run allocates its own.
REUSE_STEPS = 1 << 15
_SCRATCH = threading.local()  # .buffers: {state size: (inputs, states, outputs)}, each time-major


def plant_for(design: Mechanism, structure: Structure, jit: bool = True) -> Plant:
    """The compiled plant of a design and structure, built once per process (the pre-twist is a parameter)."""
    key = (dataclasses.replace(design, q_st=0.0), structure, jit)
    plant = _CACHE.get(key)
    if plant is None:
        if len(_CACHE) >= 32:
            _CACHE.pop(next(iter(_CACHE)))
        plant = _CACHE[key] = Plant(design, structure, jit)
    return plant
