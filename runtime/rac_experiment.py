"""Chapter-4 experiment: resolved-acceleration control of one torque-driven Baxter arm (thesis §4.4).

Task (§4.4): the right hand turns π/2 about a vertical base-frame line 0.25 m
from it, its x axis (which points at the line) kept pointing at the line — a
rigid screw motion about that line, so the set-point is ``exp(θ(t)/2 ŝ) x0``
with the cubic profile (4.42)–(4.43) over 18 s; pose, twist and twist-rate
set-points come from the generated C (``setpoint_cubic``).  The controllers
run at 200 Hz on MuJoCo's torque-actuated arm (1 kHz physics), the left arm
held by a PD + gravity torque: ``dq`` — (4.39), (4.6), (4.7) with Table 4.1's
190/6; ``conventional`` — (4.44)–(4.45) with ω̇_d (E3), 270/7.5.  The whole
step (FK, J, J̇, law, damped pseudo-inverse with a null-space posture term,
H and C q̇ + G) is the generated C ``rac_<controller>_step``.

``mismatch=True`` runs the same controllers on a plant that differs from
their model: every link mass and rotational inertia scaled by a factor drawn
in [0.9, 1.1] (seeded) and joint damping of 1 N·m·s/rad the controller does
not know.
"""
from __future__ import annotations

import time
import xml.etree.ElementTree as ET

import numpy as np

from screwdq import models
from screwdq.codegen.clib import load_target_library
from screwdq.errors import InputError
from screwdq.models import laws
from screwdq.models.mjcf import baxter_mjcf
from screwdq.models.se3 import dq_to_se3
from screwdq.symbolic.dual_quaternion import IDENTITY

from .cts_experiment import _ik, _pose, pose_errors
from .output import save_figure, write_metrics
from .progress import Progress
from .sim import Scene

CONTROLLERS = laws.names("rac")
RATE = 200.0
DURATION = 18.0
SETTLE = 1.0
START = (0.75, -0.50, 0.20)        # hand position at the start [m]
RADIUS = 0.25                      # distance of the line from the hand [m]
ANGLE = -np.pi / 2                 # rotation about the (vertical) line
HOLD_KP, HOLD_KD = 200.0, 20.0     # the other arm's PD hold


def perturbed_mjcf(seed: int = 0, spread: float = 0.1, damping: float = 1.0) -> str:
    """Torque-actuated Baxter with link masses/inertias scaled by U[1−spread, 1+spread] and extra damping."""
    root = ET.fromstring(baxter_mjcf("motor"))
    rng = np.random.default_rng(seed)
    for inertial in root.iter("inertial"):
        f = rng.uniform(1 - spread, 1 + spread)
        inertial.set("mass", f"{float(inertial.get('mass')) * f:.12g}")
        fi = [float(v) * f for v in inertial.get("fullinertia").split()]
        inertial.set("fullinertia", " ".join(f"{v:.12g}" for v in fi))
    for joint in root.iter("joint"):
        if joint.get("type") in ("hinge", "slide"):
            joint.set("damping", f"{float(joint.get('damping', 0)) + damping:g}")
    return ET.tostring(root, encoding="unicode")


def _task(arm):
    R = np.column_stack([[0, 1, 0], [1, 0, 0], [0, 0, -1]])   # tool x → +y (at the line), z down
    x0 = _pose(R, START)
    q0 = _ik(arm, x0, np.array([0.3, -0.55, 0, 1.2, 0, 0.9, 0]))
    c = np.array(START) + RADIUS * R[:, 0]
    line = np.r_[0.0, 0.0, 1.0, np.cross(c, [0.0, 0.0, 1.0])]
    return q0, x0, line, c


def run(controller: str = "dq", duration: float = DURATION, out: str | None = None, mismatch: bool = False,
        seed: int = 0, progress: bool = False, plots: bool = True, loop: str = "python",
        log: dict | None = None, gains=None) -> dict:
    """One run; returns metrics (and writes metrics.json + PNGs into ``out``).

    ``loop="c"``: the same run as a C program (:func:`screwdq.runtime.c_loop.run_rac`: the
    generated ``rac_cycle`` on MuJoCo's C API), with its cycle times in the metrics; ``log``,
    if given, receives the per-cycle series; ``gains``: the law's gain vector (default Table 4.1's,
    μ, k_p, k_d ours), e.g. the matched gains of the method comparison."""
    if controller not in CONTROLLERS:
        raise InputError(f"unknown controller {controller!r} (expected one of {', '.join(CONTROLLERS)})")
    if not (np.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be a positive number of seconds, got {duration}")
    if loop not in ("python", "c"):
        raise InputError(f"unknown loop {loop!r} (python or c)")
    arm, other = models.load("baxter_right"), models.load("baxter_left")
    lib, lib_l = load_target_library("baxter_right"), load_target_library("baxter_left")
    q0, x0, line, centre = _task(arm)
    xml = perturbed_mjcf(seed) if mismatch else baxter_mjcf("motor")
    scene = Scene(xml, {"arm": arm.joint_names, "other": other.joint_names}, rate=RATE)
    q_other = np.zeros(other.n)
    q_other[1], q_other[3], q_other[5] = -0.55, 1.2, 0.9
    scene.set_state("arm", q0)
    scene.set_state("other", q_other)
    gains = np.asarray(laws.get("rac", controller).gains if gains is None else gains, dtype=float)  # Table 4.1
    frame = IDENTITY                  # the set-point's screw frame: the base
    dt = scene.dt
    n = int(round((duration + SETTLE) / dt))
    keys = ("t", "x", "x_d", "xi", "xi_d", "e", "w_e", "tau", "step_us")
    L = {k: [] for k in keys}
    sat = 0
    lim = scene.model.actuator_ctrlrange[scene.arms["arm"].ctrl, 1]
    c_run = None
    if loop == "c":
        from screwdq.codegen import target_files

        from .c_loop import run_rac

        c_run = run_rac(target_files("baxter_right"), target_files("baxter_left"), xml, scene, controller, gains,
                        q0, line, frame, x0, ANGLE, 0.0, duration, q0, q_other, HOLD_KP, HOLD_KD, n)
        L = {k: list(c_run.series[k]) for k in keys}
        sat = int(np.sum(np.any(np.abs(c_run.series["tau"]) > lim, axis=1)))
    bar = Progress(n, f"rac-screw {controller}{' mismatch' if mismatch else ''}", enabled=progress and c_run is None)
    for k in range(n if c_run is None else 0):
        bar.update(k)
        t = k * dt
        q, dq = scene.q("arm"), scene.dq("arm")
        t0 = time.perf_counter()
        x_d, xi_d, xid_d = lib.call("setpoint_cubic", line, frame, x0, ANGLE, 0.0, t, duration)
        tau, ddq, a, e, w_e = lib.call(f"rac_{controller}_step", q, dq, x_d, xi_d, xid_d, gains, q0)
        t1 = time.perf_counter()
        tau = tau.reshape(-1)
        sat += int(np.any(np.abs(tau) > lim))
        scene.command("arm", tau)
        qo, dqo = scene.q("other"), scene.dq("other")
        g_o = lib_l.call("gravity", qo)[0].reshape(-1)
        scene.command("other", g_o + HOLD_KP * (q_other - qo) - HOLD_KD * dqo)
        x = lib.call("fk", q)[0].reshape(8)
        xi = lib.call("jacobian", q)[0] @ dq
        for key, v in (("t", t), ("x", x), ("x_d", x_d.reshape(8)), ("xi", xi), ("xi_d", xi_d.reshape(6)),
                       ("e", e.reshape(-1)), ("w_e", w_e.reshape(-1)), ("tau", tau), ("step_us", 1e6 * (t1 - t0))):
            L[key].append(v)
        scene.step()
    if progress:
        bar.__exit__(None, None, None)
    L = {k: np.array(v) for k, v in L.items()}
    if log is not None:
        log.update(L)
    metrics = _metrics(L, controller, duration, mismatch, sat, dt)
    if c_run is not None:
        from .c_loop import rac_loop_metrics

        metrics.update(rac_loop_metrics(c_run))
    metrics.update({"line_point_m": centre, "line_direction": [0.0, 0.0, 1.0], "angle_rad": ANGLE,
                    "gains": gains.tolist(), "plant": "mismatched (masses/inertias ±10 %, +1 N m s/rad damping)"
                    if mismatch else "exact"})
    if out:
        write_metrics(out, metrics)
        if plots:
            _plots(L, out, controller, mismatch, centre, duration)
    return metrics


def _pose_err(xd, x):
    return np.array([pose_errors(a, b) for a, b in zip(xd, x)])


def _metrics(L, controller, duration, mismatch, sat, dt) -> dict:
    pe = _pose_err(L["x_d"], L["x"])
    tw = L["xi_d"] - L["xi"]
    dtau = np.diff(L["tau"], axis=0) / dt
    m = {"experiment": "rac-screw", "controller": controller, "duration_s": duration, "rate_hz": RATE,
         "mismatch": bool(mismatch), "cycles": int(len(L["t"])), "torque_saturated_cycles": int(sat)}
    for j, name in enumerate(("position_m", "orientation_rad")):
        m[f"{name}_rms"] = float(np.sqrt(np.mean(pe[:, j] ** 2)))
        m[f"{name}_max"] = float(np.max(pe[:, j]))
        m[f"{name}_final"] = float(pe[-1, j])
    m["twist_angular_rms"] = float(np.sqrt(np.mean(np.sum(tw[:, :3] ** 2, axis=1))))
    m["twist_linear_rms"] = float(np.sqrt(np.mean(np.sum(tw[:, 3:] ** 2, axis=1))))
    m["torque_rate_rms"] = float(np.sqrt(np.mean(dtau ** 2)))
    # torque ripple: what is left of τ after a centred 0.1 s moving average (the feed-forward and
    # gravity torques vary on the motion's time scale of seconds, oscillations faster)
    w = max(3, int(round(0.1 / dt)) | 1)
    tau = L["tau"]
    if len(tau) > w:
        ker = np.ones(w) / w
        smooth = np.column_stack([np.convolve(tau[:, j], ker, mode="valid") for j in range(tau.shape[1])])
        m["torque_ripple_rms"] = float(np.sqrt(np.mean((tau[w // 2: w // 2 + len(smooth)] - smooth) ** 2)))
    # the cubic profile's (4.42)-(4.43) desired twist at the start and the end of the motion
    xi_n = np.linalg.norm(L["xi_d"], axis=1)
    k_end = int(np.argmin(np.abs(L["t"] - duration)))
    m["setpoint_twist_start"] = float(xi_n[0])
    m["setpoint_twist_end"] = float(xi_n[k_end])
    m["setpoint_twist_peak"] = float(np.max(xi_n))
    m["torque_rms"] = float(np.sqrt(np.mean(L["tau"] ** 2)))
    m["control_step_us_median"] = float(np.median(L["step_us"]))
    return m


def _plots(L, out, controller, mismatch, centre, duration):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    tag = f"{controller}{', mismatched plant' if mismatch else ''}"
    t = L["t"]
    fig, ax = plt.subplots(2, 1, figsize=(8.5, 5), sharex=True)
    ax[0].plot(t, L["e"][:, :3], label=["x", "y", "z"]); ax[0].set_ylabel("pose error, angular part [rad]")
    ax[1].plot(t, L["e"][:, 3:], label=["x", "y", "z"]); ax[1].set_ylabel("pose error, linear part [m]")
    ax[0].legend(fontsize=8, ncol=3); ax[1].legend(fontsize=8, ncol=3)
    ax[1].set_xlabel("t [s]"); fig.suptitle(f"rac-screw {tag}: pose error (Fig. 4.4)")
    save_figure(fig, out, "pose_error")
    fig, ax = plt.subplots(2, 1, figsize=(8.5, 5), sharex=True)
    ax[0].plot(t, L["w_e"][:, :3], label=["ω_x", "ω_y", "ω_z"]); ax[0].set_ylabel("twist error, angular [rad/s]")
    ax[1].plot(t, L["w_e"][:, 3:], label=["v_x", "v_y", "v_z"]); ax[1].set_ylabel("twist error, linear [m/s]")
    ax[0].legend(fontsize=8, ncol=3); ax[1].legend(fontsize=8, ncol=3)
    ax[1].set_xlabel("t [s]"); fig.suptitle(f"rac-screw {tag}: twist error (Fig. 4.5)")
    save_figure(fig, out, "twist_error")
    pe = _pose_err(L["x_d"], L["x"])
    fig, ax = plt.subplots(1, 2, figsize=(8.5, 3.4))
    ax[0].plot(t, 1e3 * pe[:, 0], label=controller); ax[0].set_ylabel("position error [mm]")
    ax[1].plot(t, pe[:, 1], label=controller); ax[1].set_ylabel("orientation error [rad]")
    for a in ax:
        a.axvline(duration, color="gray", ls=":", lw=0.8, label="end of motion"); a.set_xlabel("t [s]")
        a.legend(fontsize=8)
    fig.suptitle(f"rac-screw {tag}: error norms (Fig. 4.6)")
    save_figure(fig, out, "error_norms")
    P = np.array([dq_to_se3(x).translation for x in L["x"]])
    Pd = np.array([dq_to_se3(x).translation for x in L["x_d"]])
    fig = plt.figure(figsize=(5, 5))
    a = fig.add_subplot(111)
    a.plot(Pd[:, 0], Pd[:, 1], "k--", label="desired"); a.plot(P[:, 0], P[:, 1], label="achieved")
    a.plot(centre[0], centre[1], "r+", ms=12, label="line")
    a.set_aspect("equal", adjustable="datalim"); a.set_xlabel("x [m]"); a.set_ylabel("y [m]"); a.legend()
    a.xaxis.set_major_locator(MaxNLocator(4))          # equal aspect: a narrow panel, few x ticks
    fig.suptitle(f"rac-screw {tag}: tracked path (Fig. 4.7)")
    save_figure(fig, out, "path")
    fig, ax = plt.subplots(figsize=(8.5, 4))
    ax.plot(t, L["tau"]); ax.set_xlabel("t [s]"); ax.set_ylabel("joint torque [N m]")
    ax.legend([f"j{i + 1}" for i in range(L["tau"].shape[1])], ncol=7, fontsize=8)
    fig.suptitle(f"rac-screw {tag}: joint torques (Fig. 4.8)")
    save_figure(fig, out, "torques")
