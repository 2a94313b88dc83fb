"""Time-domain model of the ACFS (model.md section 5, Eq. 44-52) as a compiled CasADi step.

States: theta1, omega1 (LSM input terminal), w, a (the drive's speed-loop reference and its
derivative), and, when the reel is free, theta2, omega2. The drive is a speed servo whose closed
loop is Km/(Tm^2 s^2 + 2 xi_m Tm s + 1) (Eq. 52) on the command clipped to the speed limit; it
supplies the torque that tracking needs, clipped to the torque limit, so that J1, mu1 and the
input friction load it and a saturated drive lags. The LSM torque is the nonlinear
:func:`synth.model.lsm.torque` of the design.

The sling: "prescribed" (theta2 given: fixed end or an excitation source; the sling force is what
holds the reel, F = [T_LSM + mu2 (w1 - w2) - mu3 w2 - Fc3 fr(w2) - J2 a2] / R) or "free" (the reel
carries a load F_app(t) and an optional payload mass m hanging on the sling:
(J2 + m R^2) a2 = T_LSM + friction - R (F_app - F_g), sling force F = F_app - F_g + m R a2,
with F_g a compressive ground contact under the payload).

Coulomb friction: "smooth" is F_C tanh(v / v_s); "stick_slip" is Karnopp's model on the reel to
ground pair (inside |v| < v_s the friction holds the reel up to F_C and brings it to rest) and a
saturated-linear sign, F_C clip(v / v_s, -1, 1), on the other pairs.

Each servo period: measure the force (noise, quantisation, optional one-period delay), run the
discrete controller, hold the command, integrate with RK4 substeps. The step is one CasADi
Function; ``mapaccum`` runs it over the whole horizon in compiled code.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from synth.dynamics.controller import discrete_controller
from synth.model import lsm
from synth.model.design import Design
from synth.problem.types import ControllerSpec, Dynamics

#: Rows of the per-step input matrix (see Plant.simulate).
N_INPUTS = 9
#: Per-step outputs of the simulation, in order.
OUTPUTS = ("force", "lsm_force", "q", "omega1", "motor_torque", "command", "theta2", "omega2", "measured")


def _sat(x, limit):
    return ca.fmin(ca.fmax(x, -limit), limit)


class Plant:
    """The compiled closed-loop step of one design, drive train and controller.

    Parameters
    ----------
    design : Design
    dyn : Dynamics
    ctrl : ControllerSpec
    mode : "prescribed" or "free"
    coulomb : bool
        False switches Coulomb friction off (the paper's linear analysis).
    """

    #: Servo periods per compiled chunk: the horizon runs as repeated calls of one compiled loop.
    CHUNK = 1000

    def __init__(self, design: Design, dyn: Dynamics, ctrl: ControllerSpec, mode: str, coulomb: bool = True,
                 jit: bool = True):
        self._q_st = ca.SX.sym("q_st")  # a parameter: the pre-twist is set per scenario force
        self.design = design.replace(q_st=self._q_st)
        self.dyn, self.ctrl, self.mode = dyn, ctrl, mode
        self.coulomb = coulomb
        self.n_plant = 6 if mode == "free" else 4
        self.Ad, self.Bd, self.Cd, self.Dd = discrete_controller(ctrl, dyn.servo_period)
        self.n_ctrl = self.Ad.shape[0]
        self.n_state = self.n_plant + self.n_ctrl + 1
        self.step = self._build_step()
        self.compiled = False
        self.chunk = self._build_chunk(jit)

    # -- continuous dynamics -----------------------------------------------------------------
    def _fr(self, v, f_c):
        dyn = self.dyn
        if not self.coulomb or f_c == 0:
            return 0
        if dyn.friction_model == "smooth":
            return f_c * ca.tanh(v / dyn.friction_velocity)
        return f_c * _sat(v / dyn.friction_velocity, 1.0)

    def _reel_torques(self, th1, w1, th2, w2):
        """LSM torque, relative friction, reel-ground friction (without Karnopp)."""
        dyn = self.dyn
        T = lsm.torque(self.design, th1 - th2)
        rel = dyn.mu2 * (w1 - w2) + self._fr(w1 - w2, dyn.coulomb_relative)
        return T, rel

    def _drive(self, x, u, T, rel):
        """Drive: reference filter and the input terminal. Returns d(th1, w1, w, a), torque."""
        dyn = self.dyn
        w1, w, a = x[1], x[2], x[3]
        wc = _sat(dyn.motor_gain * u, dyn.speed_limit)
        tm = dyn.motor_time_constant
        da = (wc - w - 2 * dyn.motor_damping * tm * a) / tm**2
        load = dyn.mu1 * w1 + self._fr(w1, dyn.coulomb_input) + T + rel
        tau = _sat(dyn.J1 * (a + (w - w1) / tm) + load, dyn.torque_limit)
        return ca.vertcat(w1, (tau - load) / dyn.J1, a, da), tau

    def _ground(self, th2, w2):
        """Ground contact under the payload (y = R theta2 < 0): a compressive spring-damper, N."""
        R = self.design.R
        y, v = R * th2, R * w2
        return ca.if_else(y < 0, ca.fmax(0, -self._kg * y - self._cg * v), 0)

    def _reel_free(self, th2, w2, T, rel, f_app, m, h):
        dyn, R = self.dyn, self.design.R
        j_eff = dyn.J2 + m * R * R
        other = T + rel - dyn.mu3 * w2 - R * (f_app - self._ground(th2, w2))
        if self.coulomb and dyn.coulomb_output > 0 and dyn.friction_model == "stick_slip":
            stick = ca.fabs(w2) < dyn.friction_velocity
            fr = ca.if_else(stick, _sat(other, dyn.coulomb_output) + j_eff * w2 / (2 * h),
                            dyn.coulomb_output * ca.sign(w2))
        else:
            fr = self._fr(w2, dyn.coulomb_output)
        return (other - fr) / j_eff

    def _rhs(self, x, u, end, f_app, m, h):
        """State derivative; ``end`` = (theta2, omega2) for prescribed mode."""
        if self.mode == "free":
            th2, w2 = x[4], x[5]
        else:
            th2, w2 = end
        T, rel = self._reel_torques(x[0], x[1], th2, w2)
        dx, tau = self._drive(x, u, T, rel)
        if self.mode == "free":
            a2 = self._reel_free(th2, w2, T, rel, f_app, m, h)
            dx = ca.vertcat(dx, w2, a2)
        return dx, tau

    def _force(self, x, end, a2_end, f_app, m, h):
        """Sling force and LSM force at a state."""
        dyn, R = self.dyn, self.design.R
        if self.mode == "free":
            th2, w2 = x[4], x[5]
            T, rel = self._reel_torques(x[0], x[1], th2, w2)
            a2 = self._reel_free(th2, w2, T, rel, f_app, m, h)
            return f_app - self._ground(th2, w2) + m * R * a2, T / R
        th2, w2 = end
        T, rel = self._reel_torques(x[0], x[1], th2, w2)
        if self.coulomb and dyn.coulomb_output > 0 and dyn.friction_model == "stick_slip":
            fr3 = dyn.coulomb_output * ca.if_else(ca.fabs(w2) < dyn.friction_velocity, 0, ca.sign(w2))
        else:
            fr3 = self._fr(w2, dyn.coulomb_output)
        return (T + rel - dyn.mu3 * w2 - fr3 - dyn.J2 * a2_end) / R, T / R

    # -- one servo period ---------------------------------------------------------------------
    def _build_step(self) -> ca.Function:
        dyn = self.dyn
        T = dyn.servo_period
        n_sub = dyn.substeps
        h = T / n_sub
        X = ca.SX.sym("x", self.n_state)
        # per-step inputs: theta2, omega2, alpha2 at t_k and theta2, omega2 at t_k+1; F_app; F_ref; noise;
        # an external speed command added to the controller's (swept-sine identification)
        U = ca.SX.sym("u", N_INPUTS)
        m = ca.SX.sym("m")
        enabled = ca.SX.sym("enabled")
        self._kg, self._cg = ca.SX.sym("kg"), ca.SX.sym("cg")
        xp = X[: self.n_plant]
        xc = X[self.n_plant: self.n_plant + self.n_ctrl]
        prev_meas = X[-1]
        th2a, w2a, a2a, th2b, w2b, f_app, f_ref, noise, u_ext = (U[i] for i in range(N_INPUTS))

        def end_at(s):
            """Cubic Hermite interpolation of the prescribed reel angle and speed, s in [0, 1]."""
            h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
            th = h00 * th2a + h10 * T * w2a + h01 * th2b + h11 * T * w2b
            d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
            w = (d00 * th2a + d01 * th2b) / T + d10 * w2a + d11 * w2b
            return th, w

        F, F_lsm = self._force(xp, (th2a, w2a), a2a, f_app, m, h)
        meas = F + noise
        if dyn.sensor_resolution > 0:
            meas = ca.floor(meas / dyn.sensor_resolution + 0.5) * dyn.sensor_resolution
        used = prev_meas if dyn.delay else meas
        e = f_ref - used
        Ad, Bd, Cd, Dd = (ca.DM(a) for a in (self.Ad, self.Bd, self.Cd, self.Dd))
        u = enabled * (ca.mtimes(Cd, xc) + Dd * e) + u_ext
        xc_next = ca.mtimes(Ad, xc) + Bd * e
        _, tau = self._rhs(xp, u, (th2a, w2a), f_app, m, h)
        x = xp
        for k in range(n_sub):
            s0 = k / n_sub
            def f(xx, s):  # noqa: E306
                return self._rhs(xx, u, end_at(s), f_app, m, h)[0]
            k1 = f(x, s0)
            k2 = f(x + h / 2 * k1, s0 + 0.5 / n_sub)
            k3 = f(x + h / 2 * k2, s0 + 0.5 / n_sub)
            k4 = f(x + h * k3, s0 + 1.0 / n_sub)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        th2_now = xp[4] if self.mode == "free" else th2a
        w2_now = xp[5] if self.mode == "free" else w2a
        y = ca.vertcat(F, F_lsm, xp[0] - th2_now, xp[1], tau, u, th2_now, w2_now, meas)
        X_next = ca.vertcat(x, xc_next, meas)
        params = ca.vertcat(m, enabled, self._kg, self._cg, self._q_st)
        outs = [ca.cse(X_next), ca.cse(y)]  # the two spring halves and the RK4 stages share terms
        return ca.Function("acfs_step", [X, U, params], outs, ["x", "u", "p"], ["x_next", "y"])

    def _build_chunk(self, jit: bool) -> ca.Function:
        """CHUNK steps as one function (mapaccum), compiled to C when a compiler is at hand."""
        loop = self.step.mapaccum("acfs_chunk", self.CHUNK, [0], [0])
        X, U, P = ca.MX.sym("x", self.n_state), ca.MX.sym("u", N_INPUTS, self.CHUNK), ca.MX.sym("p", 5)
        outs = loop(X, U, ca.repmat(P, 1, self.CHUNK))
        vm = ca.Function("acfs_chunk_vm", [X, U, P], outs)
        if not jit:
            return vm
        from synth.jit import compiled  # C in a private cache, no shell; None when no compiler works

        f = compiled(ca.Function("acfs_chunk_c", [X, U, P], outs))
        if f is None:
            return vm
        self.compiled = True
        return f

    def simulate(self, x0: np.ndarray, inputs: np.ndarray, mass: float = 0.0, enabled: bool = True,
                 ground_stiffness: float = 0.0, ground_damping: float = 0.0, q_st: float | None = None) -> dict:
        """Run the closed loop over all columns of ``inputs`` (N_INPUTS x N); OUTPUTS arrays of length N.

        Inputs per column: theta2, omega2, alpha2 at t_k; theta2, omega2 at t_k+1 (prescribed mode);
        F_app (free mode: the load on the sling, m g - F_ext for a payload); F_ref; sensor noise;
        an external speed command (rad/s) added to the controller's.
        ``q_st`` is the pre-twist (rad).
        """
        n = inputs.shape[1]
        c = self.CHUNK
        n_chunks = -(-n // c)
        padded = np.empty((N_INPUTS, n_chunks * c))
        padded[:, :n] = inputs
        padded[:, n:] = inputs[:, -1:]
        # zero-copy evaluation: CasADi reads and writes these (column-major) numpy buffers
        x_buf, u_buf = np.array(x0, float), np.empty(N_INPUTS * c)
        p_buf = np.array([mass, 1.0 if enabled else 0.0, ground_stiffness, ground_damping, q_st], float)
        xs_buf, ys_buf = np.empty(self.n_state * c), np.empty(len(OUTPUTS) * c)
        buf, run = self.chunk.buffer()
        for i, b in enumerate((x_buf, u_buf, p_buf)):
            buf.set_arg(i, memoryview(b))
        buf.set_res(0, memoryview(xs_buf))
        buf.set_res(1, memoryview(ys_buf))
        u_view = u_buf.reshape((N_INPUTS, c), order="F")
        xs_view = xs_buf.reshape((self.n_state, c), order="F")
        ys_view = ys_buf.reshape((len(OUTPUTS), c), order="F")
        states = np.empty((self.n_state, n_chunks * c))
        ys = np.empty((len(OUTPUTS), n_chunks * c))
        for k in range(n_chunks):
            u_view[:] = padded[:, k * c:(k + 1) * c]
            run()
            states[:, k * c:(k + 1) * c] = xs_view
            ys[:, k * c:(k + 1) * c] = ys_view
            x_buf[:] = xs_view[:, -1]
        ys = ys[:, :n]
        out = {name: ys[i].copy() for i, name in enumerate(OUTPUTS)}
        out["states"] = states[:, :n]
        return out

    def initial_state(self, q0: float = 0.0, theta2: float = 0.0, omega2: float = 0.0, f0: float = 0.0) -> np.ndarray:
        """Rest at LSM angle q0 (theta1 = theta2 + q0); the controller at rest, the last measurement f0."""
        x = np.zeros(self.n_state)
        x[0] = theta2 + q0
        if self.mode == "free":
            x[4], x[5] = theta2, omega2
        x[-1] = f0
        return x
