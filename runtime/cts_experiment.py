"""Chapter-2 experiments: DQ vs conventional cooperative control of Baxter in MuJoCo (SPEC §6 rows 1–2).

Set-up (§2.4.3): the hands face each other 0.30 m apart in front of the robot,
with virtual sticks of 0.15 m along each gripper axis so that the tips meet at
the mid-point with the same orientation (relative pose = identity), the
VS-tip frames aligned with the base (z up, x forward).  Tasks
(Table 2.6), each with the linear profile (2.38):

* ``cts-abs-translation``: the absolute frame moves 0.20 m along z of the
  initial absolute frame; the relative pose is held;
* ``cts-rel-rotation``: the relative pose rotates 40° about x of the initial
  right VS-tip frame; the absolute pose is held.

Controllers: the ``cts`` laws of :mod:`screwdq.models.laws`, gains of Table 2.5 —
``dq`` (default): exact absolute Jacobian (E6), (2.20), (A.73), λ = 250;
``dq_as_printed``: the same with (2.33) as printed, the thesis' controller (on
these two tasks the two agree to ~1e-5 in every metric: the relative rotation
keeps its axis); ``conventional``: (2.34), (2.35), (2.36) with E11, λ_abs =
300/300, λ_rel = 100 (position) / 500 (orientation).  Each 100 Hz cycle reads q from MuJoCo, evaluates the
whole control step in the generated C (J, ξ, poses), resolves redundancy with
OSQP (damped least squares, joint position and velocity limits) and sends
``q_cmd = q + Δt q̇`` to the position servos — the thesis' integrator.  E12:
with an ideal servo that integrator is unstable for λΔt > 2 (here 2.5–5); the
simulated servos (kp/kv of :data:`~screwdq.models.mjcf.BAXTER_SERVO`) lag
like Baxter's, which is what makes the thesis' gains usable; the effective
first-order gain is about ``λ Δt kp/kv`` (see the report in metrics.json).
"""
from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from screwdq import models
from screwdq.codegen.clib import load_target_library
from screwdq.errors import InputError
from screwdq.models import laws
from screwdq.models.mjcf import baxter_mjcf, baxter_servo
from screwdq.models.se3 import dq_to_se3, se3_to_dq
from screwdq.symbolic.screw import screw_error
from screwdq.symbolic.trajectory import setpoint_functions

from .output import save_figure, write_metrics
from .progress import Progress
from .redundancy import RedundancySolver
from .sim import Scene

EXPERIMENTS = ("cts-abs-translation", "cts-rel-rotation")
CONTROLLERS = laws.names("cts")
DURATIONS = (8.0, 4.5, 1.5)
RATE = 100.0

#: Table 2.5 gains of each controller, :class:`~screwdq.symbolic.kinematic_control.CTSGains`.
GAINS = {law.name: law.gains for law in laws.laws("cts")}

HAND_GAP = 0.30          # distance between the hands [m]
STICK = HAND_GAP / 2     # virtual stick length [m]
MIDPOINT = (0.75, 0.0, 0.25)
SETTLE = 1.0             # extra simulated time after the task [s]


def _pose(R, p) -> np.ndarray:
    return se3_to_dq(pin.SE3(np.asarray(R, float), np.asarray(p, float)))


def _ik(arm, x_d, q):
    for _ in range(1000):
        e = np.array(screw_error(x_d, arm.fk(q))).reshape(6)
        if np.linalg.norm(e) < 1e-12:
            return q
        J = arm.jacobian(q)
        q = np.clip(q + 0.5 * J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), e),
                    arm.lower + 0.05, arm.upper - 0.05)
    raise RuntimeError("initial-pose IK did not converge")


def initial_configuration(dual) -> tuple[np.ndarray, np.ndarray]:
    """Joint vector with the hands facing each other, and the sticks meeting at the mid-point."""
    mx, my, mz = MIDPOINT
    # gripper z axes point at each other (±y), x axes forward: the tip frames' x is the
    # forward axis, so the relative task of Table 2.6 turns the hands like a steering wheel.
    R_r = np.column_stack([[1, 0, 0], [0, 0, -1], [0, 1, 0]])   # z_r = +y_b, x_r = +x_b
    R_l = np.column_stack([[1, 0, 0], [0, 0, 1], [0, -1, 0]])   # z_l = −y_b, x_l = +x_b
    q_r = _ik(dual.ref, _pose(R_r, [mx, my - STICK, mz]), np.array([0.3, -0.55, 0, 1.2, 0, 0.9, 0]))
    q_t = _ik(dual.tool, _pose(R_l, [mx, my + STICK, mz]), np.array([-0.3, -0.55, 0, 1.2, 0, 0.9, 0]))
    q = np.r_[q_r, q_t]
    tip = _pose(np.eye(3), MIDPOINT)   # VS-tip frames aligned with the base: z up, x forward
    return q, np.stack(dual.sticks_to_frame(q, tip))


class Evaluator:
    """The control step and the set-points in generated C (``backend="c"``) or the CasADi VM."""

    def __init__(self, dual, kind: str, backend: str = "c"):
        self.kind = f"cts_step_{kind}"
        self.backend = backend
        if backend == "c":
            self.lib = load_target_library(dual.name)
        elif backend == "casadi":
            self.f = dual.control_functions[self.kind]
            self.sp = setpoint_functions()["setpoint_linear"]
        else:
            raise InputError(f"unknown backend {backend!r} (c or casadi)")

    def __call__(self, q, s_r, s_t, xad, xrd, gains):
        if self.backend == "c":
            J, xi, xa, xr = self.lib.call(self.kind, q, s_r, s_t, xad, xrd, gains)
        else:
            J, xi, xa, xr = (np.array(o) for o in self.f(q, s_r, s_t, xad, xrd, gains))
        return J, xi.reshape(-1), xa.reshape(8), xr.reshape(8)

    def setpoint(self, line, frame, x0, theta_f, d_f, t, t_f) -> np.ndarray:
        """Desired pose of the linear screw profile (2.38) at time t."""
        if self.backend == "c":
            return self.lib.call("setpoint_linear", line, frame, x0, theta_f, d_f, t, t_f)[0].reshape(8)
        return np.array(self.sp(line, frame, x0, theta_f, d_f, t, t_f)[0]).reshape(8)


def servo_time_constants(joint_names, lag: float = 1.0) -> np.ndarray:
    """``τ = kv/kp`` of each joint's simulated position servo [s] (first-order lag of the servo)."""
    servo = baxter_servo(lag)
    out = []
    for name in joint_names:
        kp, kv = next(g for suffix, g in servo.items() if name.endswith(suffix))
        out.append(kv / kp)
    return np.array(out)


def command_velocity_limits(dual, dt, lag: float = 1.0) -> np.ndarray:
    """Limits on the commanded rate ``q̇`` of ``q_cmd = q + Δt q̇`` (E12 mapping).

    A servo with lag τ driven ``Δt q̇`` ahead of the joint moves it at about
    ``(Δt/τ) q̇``, so the URDF velocity limit ``v_max`` on the joint is
    ``v_max τ/Δt`` on the command (never less than ``v_max``).
    """
    v = np.r_[dual.ref.table.velocity_limits, dual.tool.table.velocity_limits]
    tau = servo_time_constants(dual.joint_names, lag)
    return v * np.maximum(1.0, tau / dt)


def pose_errors(x_d, x_c) -> tuple[float, float]:
    """Position error ‖t_d − t_c‖ [m] and orientation error angle of q_d q_c* [rad]."""
    Md, Mc = dq_to_se3(x_d), dq_to_se3(x_c)
    return (float(np.linalg.norm(Md.translation - Mc.translation)),
            float(np.linalg.norm(pin.log3(Md.rotation @ Mc.rotation.T))))


def run(experiment: str, controller: str = "dq", duration: float = 8.0, out: str | None = None,
        backend: str = "c", gains=None, plots: bool = True, servo_lag: float = 1.0,
        noise: float = 0.0, seed: int = 0, progress: bool = False, log: dict | None = None) -> dict:
    """Run one experiment; returns the metrics (and writes metrics.json + PNGs into ``out``).

    ``servo_lag`` scales the servos' lag τ; ``noise`` is the standard deviation [rad]
    of white noise on the joint positions the controller reads (encoders); ``log``,
    if given, receives the per-cycle time series.
    """
    if experiment not in EXPERIMENTS:
        raise InputError(f"unknown experiment {experiment!r} (known: {', '.join(EXPERIMENTS)})")
    if controller not in CONTROLLERS:
        raise InputError(f"unknown controller {controller!r} (expected one of {', '.join(CONTROLLERS)})")
    if not (np.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be a positive number of seconds, got {duration}")
    dual = models.load_dual("baxter_dual")
    q0, sticks = initial_configuration(dual)
    s_r, s_t = sticks
    dual.set_sticks(s_r, s_t)
    if not (np.isfinite(noise) and noise >= 0):
        raise InputError(f"noise must be a finite non-negative standard deviation, got {noise}")
    if not (np.isfinite(servo_lag) and servo_lag > 0):
        raise InputError(f"servo_lag must be a finite positive factor, got {servo_lag}")
    scene = Scene(baxter_mjcf("position", servo_lag), {"ref": dual.ref.joint_names,
                                                       "tool": dual.tool.joint_names}, rate=RATE)
    rng = np.random.default_rng(seed)
    scene.set_state("ref", q0[:7])
    scene.set_state("tool", q0[7:])
    dt = scene.dt
    g = np.asarray(GAINS[controller] if gains is None else gains,
                   dtype=float)
    step = Evaluator(dual, controller, backend)
    solver = RedundancySolver(dual.n, dual.lower, dual.upper, command_velocity_limits(dual, dt, servo_lag),
                              dt, mu=0.01)
    x_abs0 = dual.absolute_pose(q0)
    x_rel0 = dual.relative_pose(q0)
    ident = np.r_[1.0, 0, 0, 0, 0, 0, 0, 0]
    if experiment == "cts-abs-translation":
        spec = dict(space="absolute", line=[0, 0, 1, 0, 0, 0], frame=x_abs0, x0=x_abs0, theta=0.0, d=0.20)
    else:
        spec = dict(space="relative", line=[1, 0, 0, 0, 0, 0], frame=ident, x0=x_rel0,
                    theta=np.deg2rad(40.0), d=0.0)
    n_cycles = int(round((duration + SETTLE) / dt))
    series = {k: [] for k in ("t", "x_abs", "x_rel", "x_abs_d", "x_rel_d", "q", "step_us", "qp_us")}
    fallbacks = active = 0
    bar = Progress(n_cycles, f"{experiment} {controller} {duration:g} s", enabled=progress)
    for k in range(n_cycles):
        bar.update(k)
        t = k * dt
        x_task = step.setpoint(spec["line"], spec["frame"], spec["x0"], spec["theta"], spec["d"], t, duration)
        xad, xrd = (x_task, x_rel0) if spec["space"] == "absolute" else (x_abs0, x_task)
        q = np.r_[scene.q("ref"), scene.q("tool")]
        if noise:
            q = q + rng.normal(0.0, noise, q.shape)
        t0 = time.perf_counter()
        J, xi, xa, xr = step(q, s_r, s_t, xad, xrd, g)
        t1 = time.perf_counter()
        sol = solver.solve(J, xi, q)
        t2 = time.perf_counter()
        fallbacks += sol.fallback
        active += sol.active > 0
        q_cmd = q + dt * sol.dq
        scene.command("ref", q_cmd[:7])
        scene.command("tool", q_cmd[7:])
        # the achieved poses are logged from the true joint positions (not the noisy readings)
        if noise:
            qt = np.r_[scene.q("ref"), scene.q("tool")]
            xa, xr = dual.absolute_pose(qt), dual.relative_pose(qt)
        for key, v in (("t", t), ("x_abs", xa), ("x_rel", xr), ("x_abs_d", xad), ("x_rel_d", xrd),
                       ("q", q), ("step_us", 1e6 * (t1 - t0)), ("qp_us", 1e6 * (t2 - t1))):
            series[key].append(v)
        scene.step()
    bar.update(n_cycles)
    if progress:
        bar.__exit__(None, None, None)
    L = {k: np.array(v) for k, v in series.items()}
    L["errors"] = {sp: np.array([pose_errors(d, c) for d, c in zip(L[f"x_{sp}_d"], L[f"x_{sp}"])])
                   for sp in ("abs", "rel")}
    if log is not None:
        log.update(L)
    metrics = _metrics(L, experiment, controller, duration, backend, g, fallbacks, active, n_cycles)
    metrics.update({"servo_lag_factor": servo_lag, "encoder_noise_rad": noise,
                    "servo_time_constant_s": float(np.median(servo_time_constants(dual.joint_names,
                                                                                  servo_lag)))})
    if out:
        write_metrics(out, metrics)
        if plots:
            _plots(L, out, experiment, controller, duration)
    return metrics


def _metrics(L, experiment, controller, duration, backend, g, fallbacks, active, n_cycles) -> dict:
    moving = L["t"] <= duration
    res = {"experiment": experiment, "controller": controller, "duration_s": duration,
           "rate_hz": RATE, "backend": backend, "gains": g.tolist(), "cycles": n_cycles,
           "qp_fallbacks": int(fallbacks), "cycles_with_active_limits": int(active),
           "effective_gain_note": "q_cmd = q + dt*qdot into position servos of lag tau = kv/kp: the joint "
                                  "moves at ~(dt/tau) qdot, so the effective first-order task gain is "
                                  "lambda*dt/tau (E12); command velocity limits are v_max*tau/dt"}
    for space in ("abs", "rel"):
        e = L["errors"][space]
        for j, kind in enumerate(("position_m", "orientation_rad")):
            v = e[moving, j]
            res[f"{space}_{kind}_rms"] = float(np.sqrt(np.mean(v ** 2)))
            res[f"{space}_{kind}_max"] = float(np.max(v))
            res[f"{space}_{kind}_final"] = float(e[-1, j])
    res["control_step_us_median"] = float(np.median(L["step_us"]))
    res["control_step_us_max"] = float(np.max(L["step_us"]))
    res["qp_us_median"] = float(np.median(L["qp_us"]))
    return res


def _plots(L, out, experiment, controller, duration):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = ["r_w", "r_x", "r_y", "r_z", "d_w", "d_x", "d_y", "d_z"]
    for space, title in (("abs", "absolute"), ("rel", "relative")):
        fig, axes = plt.subplots(2, 4, figsize=(13, 5), sharex=True)
        for i, ax in enumerate(axes.ravel()):
            ax.plot(L["t"], L[f"x_{space}_d"][:, i], "k--", lw=1, label="desired")
            ax.plot(L["t"], L[f"x_{space}"][:, i], lw=1.2, label="achieved")
            ax.set_title(labels[i], fontsize=9)
        axes[0, 0].legend(fontsize=8)
        fig.suptitle(f"{experiment}, {controller}, {duration:g} s: {title} pose DQ components")
        save_figure(fig, out, f"{space}_dq_components")
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.5))
    for space in ("abs", "rel"):
        e = L["errors"][space]
        axes[0].plot(L["t"], 1e3 * e[:, 0], label=space)
        axes[1].plot(L["t"], e[:, 1], label=space)
    axes[0].set_ylabel("position error [mm]")
    axes[1].set_ylabel("orientation error [rad]")
    for ax in axes:
        ax.axvline(duration, color="gray", lw=0.8, ls=":")
        ax.set_xlabel("t [s]")
        ax.legend()
    fig.suptitle(f"{experiment}, {controller}, {duration:g} s: error norms")
    save_figure(fig, out, "error_norms")


def run_durations(experiment: str, controller: str = "dq", durations=DURATIONS, out: str | None = None,
                  progress: bool = False, **options) -> dict:
    """The experiment at each duration (Table 2.6: 8, 4.5, 1.5 s), with box plots over durations.

    Writes ``out/<duration>s/`` per run and ``out/metrics.json`` (every run's metrics) plus
    ``out/boxplots.png``: the distribution of the per-cycle error norms during the motion.
    """
    runs, logs = {}, {}
    for T in durations:
        logs[T] = {}
        sub = None if out is None else f"{out}/{T:g}s"
        runs[f"{T:g}"] = run(experiment, controller, T, out=sub, progress=progress, log=logs[T], **options)
    metrics = {"experiment": experiment, "controller": controller, "durations_s": list(durations),
               "runs": runs}
    if out:
        write_metrics(out, metrics)
        _boxplots(logs, out, experiment, controller)
    return metrics


def _boxplots(logs, out, experiment, controller):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(14, 3.6))
    Ts = list(logs)
    panels = [("abs", 0, 1e3, "absolute position error [mm]"), ("abs", 1, 1.0, "absolute orientation error [rad]"),
              ("rel", 0, 1e3, "relative position error [mm]"), ("rel", 1, 1.0, "relative orientation error [rad]")]
    for ax, (space, j, scale, title) in zip(axes, panels):
        data = [scale * logs[T]["errors"][space][logs[T]["t"] <= T, j] for T in Ts]
        ax.boxplot(data, showfliers=False)
        ax.set_xticks(range(1, len(Ts) + 1), [f"{T:g} s" for T in Ts])
        ax.set_title(title, fontsize=9)
    fig.suptitle(f"{experiment}, {controller}: error distributions over durations")
    save_figure(fig, out, "boxplots")
