"""Chapter 3 experiments on the MuJoCo AR10-like hand (thesis §3.3), self-contained.

The controller is the thesis' discrete kinematic IK (§3.3): at every control
tick (rate ``rate`` Hz) the slider lengths are read from the simulator, the
joint angles follow from (3.1) (and the DIP from (3.2)), the pose error
``e = 2 ln(x_d x_c*)`` ((3.6)–(3.7); ``ln(x_c x_d*) = −ln(x_d x_c*)``) gives
the displacement ``Δβ = λ J⁺ e`` (J: (3.5) for the finger, (3.8)–(3.9) for
index–thumb, the position-only relative Jacobian for the reduced task), and
the new slider commands are the inverse of (3.1) at ``β + Δβ``.  λ is a
gain per tick (λ = 1: a full Gauss–Newton step).

The servo model (E12): each lead screw is a MuJoCo position actuator
(``ar10.yaml``: kp, kv, reflected rotor inertia) whose set-point moves toward
the command at most ``SLIDER_SPEED`` (8 mm/s, a small lead-screw actuator's
no-load speed), so a finger needs about a second for a large move — longer
than the 0.5 s tick at 2 Hz.  Gravity is on (−z of the hand frame).

Outputs per experiment: ``metrics.json`` (all numbers finite) and PNG plots in
the output folder.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import os  # noqa: E402

from screwdq.codegen import TARGETS, library_files, target_files  # noqa: E402
from screwdq.codegen.clib import CFunctions, CLibrary  # noqa: E402
from screwdq.errors import InputError  # noqa: E402
from screwdq.models.ar10 import PARAMS_FILE, Hand, load_params  # noqa: E402
from screwdq.models.ar10.mjcf import SLIDERS, hand_mjcf  # noqa: E402
from screwdq.symbolic import hand as sh  # noqa: E402
from screwdq.symbolic.dual_quaternion import dq_mul, dq_translation  # noqa: E402
from screwdq.symbolic.screw import screw_error  # noqa: E402

from .output import save_figure, write_metrics  # noqa: E402

SLIDER_SPEED = 0.008           # m/s, lead-screw set-point rate limit
MAX_STEP = 0.10                # rad, largest joint change commanded per tick (step clamp)
INDEX_START = np.array([0.15, 0.20])
INDEX_TARGET = np.array([0.75, 0.95])          # pre-identified reachable configuration
THUMB_START = np.array([0.20, 0.20])
REL_INDEX_START = np.array([0.40, 0.60])        # relative task: start 0.4 rad from the pinch
REL_THUMB_START = np.array([0.40, 0.65])        # (inside the basin of the 6-D Gauss–Newton step)
PINCH_INDEX = np.array([0.80, 1.00])            # a pinch-like configuration (relative task target)
PINCH_THUMB = np.array([0.80, 1.05])


_HAND_LIBS: dict = {}


def hand_library(hand_file: str | None = None) -> CLibrary:
    """The generated C of a hand file's functions: the library named after the file
    (``screwdq generate``'s, for the shipped hand file), else generated in memory."""
    path = os.path.abspath(hand_file or PARAMS_FILE)
    if path not in _HAND_LIBS:
        name = os.path.splitext(os.path.basename(path))[0]
        if os.path.exists(PARAMS_FILE) and os.path.samefile(path, PARAMS_FILE) and name in TARGETS:
            files = target_files(name)
        else:
            hand = Hand(load_params(path))
            files = library_files(name, [(k, f, f"hand function {k} ({path})") for k, f in sorted(hand.functions.items())])
        _HAND_LIBS[path] = CLibrary(files)
    return _HAND_LIBS[path]


def make_hand(backend: str = "c", hand_file: str | None = None) -> Hand:
    """The hand of a hand file (default the shipped AR10-like hand, ``models/ar10/ar10.yaml``)
    whose functions run in the generated C (``"c"``) or the CasADi VM."""
    hand = Hand(load_params(hand_file))
    if backend == "c":
        hand.__dict__["functions"] = CFunctions(hand_library(hand_file))
    elif backend != "casadi":
        raise InputError(f"unknown backend {backend!r} (c or casadi)")
    return hand


class HandSim:
    """The MuJoCo hand with rate-limited slider servos and the (3.1) joint read-out."""

    def __init__(self, hand: Hand | None = None, slider_speed: float | None = None):
        self.hand = hand or Hand()
        self.speed = SLIDER_SPEED if slider_speed is None else slider_speed
        self.m = mujoco.MjModel.from_xml_string(hand_mjcf(self.hand.params))
        self.d = mujoco.MjData(self.m)
        self.adr = [self.m.joint(n).qposadr[0] for n in SLIDERS]
        self.act = [self.m.actuator(n).id for n in SLIDERS]
        self.ranges = np.array([self.hand.triangles[k].slider_range
                                for k in ("index_1", "index_2", "thumb_1", "thumb_2")])
        self.target = np.array(self.d.qpos[self.adr])
        self.F = self.hand.functions
        br = self.hand.beta_ranges()
        keys = ("index_1", "index_2", "thumb_1", "thumb_2")
        self.beta_lo = np.array([br[k][0] for k in keys])      # joint-command anti-windup
        self.beta_hi = np.array([br[k][1] for k in keys])

    def site(self, name) -> np.ndarray:
        """Position of a fingertip site as MuJoCo has it (includes the loops' deflection)."""
        return np.array(self.d.site_xpos[self.m.site(name).id])

    def sliders(self) -> np.ndarray:
        return np.array(self.d.qpos[self.adr])

    def joints(self) -> tuple[np.ndarray, np.ndarray]:
        s = self.sliders()
        return (np.array(self.F["hand_index_sliders_to_joints"](s[:2])).ravel(),
                np.array(self.F["hand_thumb_sliders_to_joints"](s[2:])).ravel())

    def command_joints(self, beta_i=None, beta_t=None):
        """Slider commands from joint displacements by the inverse of (3.1), clipped to the ranges."""
        if beta_i is not None:
            self.target[:2] = np.array(self.F["hand_index_joints_to_sliders"](beta_i)).ravel()
        if beta_t is not None:
            self.target[2:] = np.array(self.F["hand_thumb_joints_to_sliders"](beta_t)).ravel()
        self.target = np.clip(self.target, self.ranges[:, 0], self.ranges[:, 1])

    def settle_at(self, beta_i, beta_t, seconds: float = 1.5):
        """Servo set-points straight to a configuration (no rate limit); let the loops settle."""
        self.command_joints(beta_i, beta_t)
        self.d.ctrl[self.act] = self.target
        for _ in range(int(seconds / self.m.opt.timestep)):
            mujoco.mj_step(self.m, self.d)

    def run(self, seconds: float):
        dt = self.m.opt.timestep
        step = self.speed * dt
        for _ in range(int(round(seconds / dt))):
            c = np.array(self.d.ctrl[self.act])
            self.d.ctrl[self.act] = c + np.clip(self.target - c, -step, step)
            mujoco.mj_step(self.m, self.d)


def _clamp_step(dq, max_step=MAX_STEP) -> np.ndarray:
    """Scale a joint step so that no joint moves more than ``max_step`` (rad) in one tick (None: no clamp)."""
    m = float(np.max(np.abs(dq)))
    return dq * (max_step / m) if max_step is not None and m > max_step else dq


def _translation(x) -> np.ndarray:
    return np.array(dq_translation(x)).ravel()


def _check_duration(duration) -> None:
    if not (isinstance(duration, (int, float)) and np.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be a positive number of seconds, got {duration}")


def finger_ik(out: str, gains=(0.1, 0.5, 1.0), rate: float = 2.0, duration: float = 20.0,
              command: str = "measured", max_step: float | None = None,
              slider_speed: float | None = None, backend: str = "c", hand_file: str | None = None) -> dict:
    """Index fingertip IK to a reachable target (§3.3, Figs 3.2–3.3, Table 3.1).

    ``command``: ``"measured"`` (default, the thesis' scheme) — the measured
    joints plus ``λ J⁺ e`` (re-based each tick; a P-only servo under load
    stalls where ``λ Δs`` equals its droop); ``"integrated"`` — the previous
    *command* plus ``λ J⁺ e`` (an integrator: no droop error, but it winds up
    when the servo is slower than the tick).  Steps are clamped to
    :data:`MAX_STEP` per joint and tick.
    """
    _check_duration(duration)
    hand = make_hand(backend, hand_file)
    x_d = hand.index_fk(INDEX_TARGET)
    p_d = _translation(x_d)
    runs = {}
    for lam in gains:
        sim = HandSim(hand, slider_speed)
        sim.settle_at(INDEX_START, THUMB_START)
        T, P, E = [], [], []
        t = 0.0
        ticks = int(round(duration * rate))
        for k in range(ticks + 1):
            bi, _ = sim.joints()
            x_c = hand.index_fk(bi)
            e = np.array(screw_error(x_d, x_c)).ravel()
            T.append(t)
            P.append(_translation(x_c))
            E.append(float(sh.screw_error_euclidean_norm(e)))
            if k == ticks:
                break
            J = hand.index_jacobian(bi)
            base = bi if (command == "measured" or k == 0) else base_cmd
            step = _clamp_step(lam * np.linalg.pinv(J) @ e, max_step)
            base_cmd = np.clip(base + step, sim.beta_lo[:2], sim.beta_hi[:2])
            sim.command_joints(base_cmd, None)
            sim.run(1.0 / rate)
            t += 1.0 / rate
        P = np.array(P)
        err = (P[-1] - p_d) * 1e3
        runs[f"{lam:g}"] = {"t": T, "tip": P, "norm": E, "final_error_mm": err,
                            "site_error_mm": (sim.site("index_tip") - p_d) * 1e3,
                            "final_screw_error_norm": E[-1],
                            "t_below_1mm": next((tt for tt, pp in zip(T, P)
                                                 if np.linalg.norm(pp - p_d) < 1e-3), duration)}
    fig, ax = plt.subplots(1, 2, figsize=(9, 4), layout="constrained")
    for lam, r in runs.items():
        ax[0].plot(r["tip"][:, 0] * 1e3, r["tip"][:, 1] * 1e3, ".-", label=f"λ = {lam}")
        ax[1].semilogy(r["t"], np.maximum(r["norm"], 1e-9), label=f"λ = {lam}")
    ax[0].plot(p_d[0] * 1e3, p_d[1] * 1e3, "k*", ms=12, label="target")
    ax[0].set(xlabel="x [mm]", ylabel="y [mm]", title="index fingertip XY path (Fig. 3.2)")
    ax[0].axis("equal")
    ax[1].set(xlabel="t [s]", ylabel="screw-error norm (3.10)", title=f"convergence, {rate:g} Hz")
    for a in ax:
        a.legend()
        a.grid(alpha=0.3)
    save_figure(fig, out, "finger_ik" + ("_integrated" if command == "integrated" else "")
                + (f"_{sim.speed * 1e3:g}mm_s" if sim.speed != SLIDER_SPEED else ""))
    metrics = {"experiment": "finger-ik", "command": command, "rate_hz": rate, "duration_s": duration,
               "slider_speed_m_s": sim.speed, "max_step_rad": -1.0 if max_step is None else max_step, "start_beta": INDEX_START, "target_beta": INDEX_TARGET,
               "target_position_m": p_d,
               "table_3_1": {lam: {"x_error_mm": r["final_error_mm"][0], "y_error_mm": r["final_error_mm"][1],
                                   "z_error_mm": r["final_error_mm"][2],
                                   "screw_error_norm": r["final_screw_error_norm"],
                                   "mujoco_site_error_mm": np.linalg.norm(r["site_error_mm"]),
                                   "time_to_1mm_s": r["t_below_1mm"],
                                   # control steps where the screw-error norm grows (> 0.1 % of its start): oscillation
                                   "norm_rises": int(np.sum(np.diff(r["norm"]) > 1e-3 * r["norm"][0])),
                                   **convergence(r["t"], r["norm"])}
                             for lam, r in runs.items()}}
    write_metrics(out, metrics)
    return metrics


def convergence(t, norm) -> dict:
    """How far a run's screw-error norm has settled, and its exponential rate.

    ``norm_change_last_fifth``: |norm(T) − norm(0.8 T)| / norm(0) (converged when small against
    ``norm_final_over_start``, norm(T) / norm(0));
    ``norm_min``: the smallest norm of the run; ``log_fit_rate_per_s`` and ``log_fit_r2``: a
    least-squares line through log(norm) while the norm is above 1e-8 of its start (Fig. 3.3's
    exponential convergence: r² near 1, rate > 0); ``settle_time_s``: first time below 1 %
    (``settled`` False and the run's end when it never gets there).

    >>> c = convergence(np.linspace(0, 10, 101), np.exp(-np.linspace(0, 10, 101)))
    >>> round(c["log_fit_rate_per_s"], 6), round(c["log_fit_r2"], 6), c["norm_change_last_fifth"] < 1e-3
    (1.0, 1.0, True)
    """
    t, e = np.asarray(t, float), np.asarray(norm, float)
    e0 = max(float(e[0]), 1e-300)
    k = int(round(0.8 * (len(e) - 1)))
    below = np.flatnonzero(e <= 1e-8 * e0)
    settled = bool(np.any(e <= 0.01 * e0))
    out = {"norm_change_last_fifth": float(abs(e[-1] - e[k]) / e0), "norm_min": float(np.min(e)),
           "norm_final_over_start": float(e[-1] / e0),
           "settled": settled, "settle_time_s": float(t[np.argmax(e <= 0.01 * e0)] if settled else t[-1])}
    n = int(below[0]) if below.size else len(e)      # fit until the norm first drops below 1e-8 of its start
    if n >= 3:
        y = np.log(np.maximum(e[:n], 1e-300))
        A = np.column_stack([np.ones(n), t[:n]])
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        ss = float(np.sum((y - y.mean()) ** 2))
        out["log_fit_rate_per_s"] = float(-coef[1])
        out["log_fit_r2"] = float(1 - np.sum((A @ coef - y) ** 2) / ss) if ss > 0 else 1.0
    return out


def _relative_target(hand: Hand, rot_offset_deg: float):
    """Relative pose of a pinch configuration, optionally turned about the thumb-tip x axis.

    The turn leaves the thumb-tip position unchanged (the position task stays reachable)."""
    x_rel = np.array(sh.relative_pose(hand.index_fk(PINCH_INDEX), hand.thumb_fk(PINCH_THUMB))).ravel()
    if rot_offset_deg:
        a = np.radians(rot_offset_deg) / 2
        turn = [np.cos(a), np.sin(a), 0, 0, 0, 0, 0, 0]     # rotation about x through the index tip
        x_rel = np.array(dq_mul(x_rel, turn)).ravel()       # turn in the thumb-tip frame: same position
    return x_rel


def thumb_index(out: str, gains=(0.5, 0.6, 0.8), rates=(2.0, 10.0), duration: float = 20.0,
                position_only: bool = False, rot_offset_deg: float = 0.0, command: str = "measured",
                write: bool = True, max_step: float | None = MAX_STEP, slider_speed: float | None = None,
                backend: str = "c", hand_file: str | None = None) -> dict:
    """Index–thumb relative pose IK (§3.3, Figs 3.4–3.6, Table 3.2), or its position-only task.

    ``rot_offset_deg`` ≠ 0 turns the (reachable) target by that angle about the
    thumb-tip x axis (position unchanged): a 6-D target outside the 4-dof image,
    whose residual the position-only task removes.  ``command``: see :func:`finger_ik`.
    """
    _check_duration(duration)
    hand = make_hand(backend, hand_file)
    F = hand.functions
    x_rd = _relative_target(hand, rot_offset_deg)
    p_rd = _translation(x_rd)
    runs = {}
    for rate in rates:
        for lam in gains:
            sim = HandSim(hand, slider_speed)
            sim.settle_at(REL_INDEX_START, REL_THUMB_START)
            T, P, E = [], [], []
            t = 0.0
            ticks = int(round(duration * rate))
            for k in range(ticks + 1):
                bi, bt = sim.joints()
                x_rel = np.array(F["hand_relative_pose"](bi, bt)).ravel()
                e = np.array(screw_error(x_rd, x_rel)).ravel()
                T.append(t)
                P.append(_translation(x_rel))
                E.append(float(sh.screw_error_euclidean_norm(e)))
                if k == ticks:
                    break
                if position_only:
                    J = np.array(F["hand_relative_position_jacobian"](bi, bt))
                    dq = lam * np.linalg.pinv(J) @ (p_rd - P[-1])
                else:
                    J = np.array(F["hand_relative_jacobian"](bi, bt))
                    dq = lam * np.linalg.pinv(J) @ e
                base = np.r_[bi, bt] if (command == "measured" or k == 0) else base_cmd
                base_cmd = np.clip(base + _clamp_step(dq, max_step), sim.beta_lo, sim.beta_hi)
                sim.command_joints(base_cmd[:2], base_cmd[2:])
                sim.run(1.0 / rate)
                t += 1.0 / rate
            P = np.array(P)
            err = (P[-1] - p_rd) * 1e3
            rot = float(np.degrees(np.linalg.norm(np.array(screw_error(x_rd, x_rel)).ravel()[0:3])))
            qf = np.r_[bi, bt]
            runs[(rate, lam)] = {"t": T, "p": P, "norm": E, "final_error_mm": err, "final_norm": E[-1],
                                 "final_rotation_error_deg": rot, "final_joints": qf,
                                 "joints_at_limit": int(np.sum((qf < sim.beta_lo + 1e-3)
                                                               | (qf > sim.beta_hi - 1e-3)))}
    fig, ax = plt.subplots(1, 2, figsize=(9, 4), layout="constrained")   # no overlapping labels
    for (rate, lam), r in runs.items():
        ls = "-" if rate == rates[0] else "--"
        ax[0].plot(r["p"][:, 0] * 1e3, r["p"][:, 1] * 1e3, ls, label=f"{rate:g} Hz, λ = {lam:g}")
        ax[1].semilogy(r["t"], np.maximum(r["norm"], 1e-9), ls, label=f"{rate:g} Hz, λ = {lam:g}")
    ax[0].plot(p_rd[0] * 1e3, p_rd[1] * 1e3, "k*", ms=12, label="target")
    ax[0].set(xlabel="x [mm] (index-tip frame)", ylabel="y [mm]",
              title="thumb tip relative to the index tip (Fig. 3.4)")
    ax[1].set(xlabel="t [s]", ylabel="screw-error norm (3.10)",
              title=("position-only task" if position_only else "relative pose task")
              + (f", target turned {rot_offset_deg:g}°" if rot_offset_deg else ""))
    for a in ax:
        a.legend(fontsize=7, numpoints=1)
        a.grid(alpha=0.3)
    name = ("thumb_index" + ("_position_only" if position_only else "")
            + (f"_rot{rot_offset_deg:g}" if rot_offset_deg else "") + ("_integrated" if command == "integrated" else ""))
    save_figure(fig, out, name)
    metrics = {"experiment": "thumb-index", "command": command, "position_only": position_only, "duration_s": duration,
               "target_rotation_offset_deg": rot_offset_deg, "slider_speed_m_s": sim.speed,
               "max_step_rad": -1.0 if max_step is None else max_step,
               "target_relative_position_m": p_rd,
               "table_3_2": {f"{rate:g}Hz": {f"{lam:g}": {"x_error_mm": r["final_error_mm"][0],
                                                          "y_error_mm": r["final_error_mm"][1],
                                                          "z_error_mm": r["final_error_mm"][2],
                                                          "screw_error_norm": r["final_norm"],
                                                          "rotation_error_deg": r["final_rotation_error_deg"],
                                                          "final_joints_rad": r["final_joints"],
                                                          "joints_at_limit": r["joints_at_limit"],
                                                          # position-only: the position error converges
                                                          **convergence(r["t"], np.linalg.norm(r["p"] - p_rd, axis=1) if position_only else r["norm"])}
                                             for (rt, lam), r in runs.items() if rt == rate}
                             for rate in rates}}
    metrics["plot"] = f"{name}.png"
    if write:
        write_metrics(out, metrics)
    return metrics
