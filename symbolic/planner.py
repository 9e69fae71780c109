"""Cooperative task planner with virtual mechanisms (VM), thesis chapter 5 (§5.2, Algorithms 1–4).

A virtual mechanism is a serial chain *between the two end-effectors*: its base
is the reference EE frame ``r`` (Baxter's right hand, or its VS tip) and its
"end-effector" is the tool EE.  It is described like any chain of
:mod:`screwdq.symbolic.chain`: joint screws ``ŝ_i = l_i + ε p_i × l_i`` in the
``r`` frame at the initial configuration, joint types (revolute / prismatic,
A.52) and the home pose ``ʳx_vm^init = ʳx_t^init`` (Algorithm 1, line 2).
Its FK is the same screw product (A.51) ``ʳx_vm = δ_1 ⋯ δ_n ʳx_vm^init``.
Algorithm 1, line 4: the n joints divide the relative segment (``r`` origin →
tool origin) into n + 1 links (:func:`vm_screws_on_segment`).

Algorithm 1 (``VM based CTS task planning``), each control cycle at time
fraction ``f = t/T`` (clamped to [0, 1]):

* line 8:  ``q̂_now = f q̂_total``;
* line 9:  ``ʳx_vm^now = FKM(q̂_now, ʳx_vm^init, n)`` (:func:`vm_forward_kinematics`);
* line 10: ``ʳx_abs^now = FKM(q̂_now, ʳx_abs^init, n/2 + 1)`` — the absolute frame is
  rigidly attached to the middle link (link ``n/2 + 1`` counted from 1, i.e. moved by
  the first ``n/2`` joints; for odd n the middle joint acts with half its
  displacement, which for the one-joint foam VM is the CTS absolute frame of the
  two sticks: half the relative rotation about the stick tips);
* line 11: ``[θ, d]_now = f [θ, d]_total`` of the absolute screw;
* line 12: ``ᵇx_abs^des = ᵇx_abs^init exp(½ θ̂_now ŝ^abs)`` (screw given in the initial
  absolute frame, hence the right product);
* line 13: the sticks from ``ᵇx_abs^des`` and ``ʳx_vm^now`` (Algorithm 3), with the
  absolute frame in the ``r`` frame taken from line 10 (:func:`sticks_from_vm`).

Erratum E5: as printed, lines 9, 10 use ``q̂_total`` and line 12 the *total*
absolute screw, so the set-points jump to the final state at t = 0 and stay
there; here they use the current, time-scaled values (``as_printed=True``
reproduces the printed lines for comparison).  The desired *relative* pose of
the stick tips is always the identity (§5.2: the tips and the absolute frame
coincide); the task lives in the sticks, recomputed every cycle.

Fig. 5.3 mechanisms: :func:`peg_in_hole_vm` (one prismatic joint),
:func:`bolt_vm` (revolute + prismatic on one axis, ``d = h θ``) and
:func:`planar_contact_vm` (two prismatic + one revolute, 3 dof).
"""
from __future__ import annotations

import math
from typing import Sequence

import casadi as ca

from ._types import as_casadi, column, cross
from .chain import PRISMATIC, REVOLUTE, forward_kinematics, partial_displacements
from .cts import absolute_pose_in_reference_frame
from .dual_quaternion import IDENTITY, dq_conj, dq_mul, dq_translation, point_transform
from .screw import exp_screw


def _mat(x):
    return x if isinstance(x, (ca.SX, ca.MX, ca.DM)) else ca.DM(x)


def vm_screws_on_segment(x_rel, axes, fractions: Sequence[float] | None = None, offsets=None):
    """Initial VM joint screws in the ``r`` frame (Algorithm 1, line 4): 6×n ``[l_i; p_i × l_i]``.

    The relative segment from the ``r`` origin to the tool origin ``p = 2 d r*``
    (A.35) of ``x_rel = ʳx_t^init`` is divided at ``p_i = φ_i p``; by default
    ``φ_i = i/(n+1)`` (n joints, n + 1 equal links).  ``axes`` is n directions
    ``l_i`` (3×n or a list of 3-vectors, normalised) in the ``r`` frame;
    ``offsets`` (optional, 3×n) moves each axis point off the segment (e.g. to a
    post's axis).  The same line serves a revolute or a prismatic joint (A.52).

    >>> x_rel = [1, 0, 0, 0, 0, 0, 0, 0.3]                  # tool 0.6 m along the ref's z
    >>> show(vm_screws_on_segment(x_rel, [[1, 0, 0], [1, 0, 0]]))   # two x axes at z = 0.2, 0.4
    [[1, 1], [0, 0], [0, 0], [0, 0], [0.2, 0.4], [0, 0]]
    """
    p = dq_translation(column(x_rel, 8, "relative pose"))
    A = _mat(axes)
    if A.shape[0] != 3 and A.shape[1] == 3:
        A = A.T
    if A.shape[0] != 3:
        raise ValueError(f"axes must be 3×n (or n×3), got {A.shape}")
    n = A.shape[1]
    if fractions is None:
        fractions = [(i + 1) / (n + 1) for i in range(n)]
    if len(fractions) != n:
        raise ValueError(f"{len(fractions)} fractions for {n} joints")
    O = None if offsets is None else _mat(offsets)
    if O is not None and O.shape[0] != 3 and O.shape[1] == 3:
        O = O.T
    cols = []
    for i in range(n):
        l = A[:, i]
        l = l / ca.norm_2(l)
        pt = fractions[i] * p + (0 if O is None else O[:, i])
        cols.append(ca.vertcat(l, cross(pt, l)))
    return ca.horzcat(*cols)


def vm_forward_kinematics(screws, types: Sequence[str], home, q, joints=None):
    """VM forward kinematics ``FKM(q̂, x_home, k)`` of Algorithm 1 (lines 9–10), by (A.51).

    ``x = δ_1 ⋯ δ_k x_home`` with ``δ_i = exp(½ q_i ŝ_i)`` (revolute ``θ̂ = q_i``,
    prismatic ``θ̂ = ε q_i``, A.52): ``joints=None`` uses all n joints (line 9);
    ``joints = k`` only the first k — the pose of a frame fixed to link ``k + 1``
    (line 10 with ``k = n/2``).  A half-integer k (odd n) applies the last
    joint with half its displacement (the middle of the middle joint).

    >>> S = vm_screws_on_segment([1, 0, 0, 0, 0, 0, 0.3, 0], [[0, 0, 1], [0, 0, 1]])   # y 0.6 m
    >>> show(vm_forward_kinematics(S, ["revolute"] * 2, [1, 0, 0, 0, 0, 0, 0.3, 0], [ca.pi / 2, 0]))
    [0.707107, 0, 0, 0.707107, 0, -0.070711, 0.212132, 0]
    >>> show(vm_forward_kinematics(S, ["revolute"] * 2, [1, 0, 0, 0, 0, 0, 0.1, 0],
    ...                            [ca.pi / 2, 0], joints=0.5))     # half of joint 1
    [0.92388, 0, 0, 0.382683, 0, 0.038268, 0.092388, 0]
    """
    screws = _mat(screws)
    n = len(types)
    q = column(q, n, "VM joint displacements")
    k = n if joints is None else joints
    whole = int(math.floor(k + 1e-12))
    frac = k - whole
    if not (0 <= k <= n) or abs(frac) > 1e-12 and abs(frac - 0.5) > 1e-12:
        raise ValueError(f"joints must be a multiple of 1/2 in [0, {n}], got {k}")
    scale = [1.0] * whole + ([0.5] if frac > 1e-12 else [])
    m = len(scale)
    if m == 0:
        return column(home, 8, "home pose")
    qs = ca.vertcat(*[scale[i] * q[i] for i in range(m)])
    return forward_kinematics(screws[:, 0:m], list(types[0:m]), home, qs)


def vm_joint_points(screws, types: Sequence[str], q):
    """Current points of the VM joint axes in the ``r`` frame (for drawing the mechanism), 3×n.

    Joint i's axis point ``p_i0`` (the foot of the perpendicular from the origin,
    ``l × m``) is carried by the first ``i − 1`` joints:
    ``p_i = δ_T(i−1) p_i0`` (A.48, A.57).

    >>> S = vm_screws_on_segment([1, 0, 0, 0, 0, 0, 0.3, 0], [[0, 0, 1], [0, 0, 1]])
    >>> show(vm_joint_points(S, ["revolute"] * 2, [ca.pi / 2, 0]))   # 2nd joint swung to −x
    [[0, -0.2], [0.2, 0.2], [0, 0]]
    """
    screws = _mat(screws)
    deltas = partial_displacements(screws, types, q)
    cols = []
    for i in range(len(types)):
        l, m = screws[0:3, i], screws[3:6, i]
        p0 = cross(l, m)
        cols.append(point_transform(deltas[i], p0))
    return ca.horzcat(*cols)


def sticks_from_vm(x_rel, x_abs_ref):
    """Virtual sticks from the VM state (Algorithm 3, lines 3–4, with Algorithm 4): 16-vector.

    With ``ᵇx_r = ᵇx_abs (ʳx_abs)*`` and ``ᵇx_t = ᵇx_r ʳx_t`` (Algorithm 4, lines 3–4)
    the sticks ``ʳx_rVS = ᵇx_r* ᵇx_abs`` and ``ᵗx_tVS = ᵇx_t* ᵇx_abs`` reduce to
    ``[ʳx_abs; (ʳx_t)* ʳx_abs]`` — independent of ``ᵇx_abs``.  Algorithm 4,
    line 2 computes ``ʳx_abs`` by Algorithm 2 from ``ʳx_t``
    (:func:`~screwdq.symbolic.cts.sticks_from_absolute_relative`); here it is
    given: the VM middle-link pose of Algorithm 1, line 10.

    >>> x_rel = [1, 0, 0, 0, 0, 0, 0.2, 0]                  # tool 0.4 m along y
    >>> show(sticks_from_vm(x_rel, [1, 0, 0, 0, 0, 0, 0.1, 0]))   # both sticks 0.2 m to the middle
    [1, 0, 0, 0, 0, 0, 0.1, 0, 1, 0, 0, 0, 0, 0, -0.1, 0]
    """
    x_rel = column(x_rel, 8, "relative pose")
    x_abs_ref = column(x_abs_ref, 8, "absolute pose in the reference frame")
    return ca.vertcat(x_abs_ref, dq_mul(dq_conj(x_rel), x_abs_ref))


def planner_initial(x_r_init, x_t_init, x_abs_ref=None):
    """Algorithm 1, lines 2–3: ``ʳx_vm^init = ᵇx_r* ᵇx_t`` and ``ʳx_abs^init``, with ``ᵇx_abs^init``.

    ``x_abs_ref`` (the user's choice of absolute frame in the ``r`` frame, §5.2 —
    e.g. the foam's centre or 10 cm off it, E14) defaults to Algorithm 2 of the
    relative pose.  Returns the 24-vector ``[ʳx_vm^init; ʳx_abs^init; ᵇx_abs^init]``
    with ``ᵇx_abs^init = ᵇx_r ʳx_abs^init``.

    >>> out = planner_initial([1, 0, 0, 0, 0, 0, -0.1, 0], [1, 0, 0, 0, 0, 0, 0.1, 0])
    >>> show(out[0:8]); show(out[8:16]); show(out[16:24])
    [1, 0, 0, 0, 0, 0, 0.2, 0]
    [1, 0, 0, 0, 0, 0, 0.1, 0]
    [1, 0, 0, 0, 0, 0, 0, 0]
    """
    x_r = column(x_r_init, 8, "initial reference pose")
    x_t = column(x_t_init, 8, "initial tool pose")
    x_vm = dq_mul(dq_conj(x_r), x_t)
    x_ar = absolute_pose_in_reference_frame(x_vm) if x_abs_ref is None else column(x_abs_ref, 8,
                                                                                     "absolute pose")
    return ca.vertcat(x_vm, x_ar, dq_mul(x_r, x_ar))


def planner_step(screws, types: Sequence[str], q_total, x_vm_init, x_abs_ref_init, x_abs_init,
                 abs_line, theta_total, d_total, fraction, abs_joints=None, as_printed: bool = False,
                 abs_weights=None):
    """One cycle of Algorithm 1 (lines 7–13), E5 corrected: ``[ᵇx_abs^des; ʳx_rVS; ᵗx_tVS; ʳx_vm; ʳx_abs]``.

    ``fraction`` = currentTime/totalTime (line 7), clamped to [0, 1] so the end
    state holds; ``q_total`` the VM joints' total displacements; ``abs_line`` the
    absolute screw ``[l; m]`` in the initial absolute frame with totals
    ``theta_total`` [rad], ``d_total`` [m] (E5: "g_abs" means θ); ``abs_joints``
    the joints moving the absolute frame (default ``n/2``, line 10).
    ``as_printed=True`` evaluates lines 9, 10, 12 as printed (total displacement and
    total absolute screw: the set-points jump at t = 0, E5).  ``abs_weights`` (n values,
    may be symbolic; replaces ``abs_joints``): line 10 as ``FKM(w ∘ q̂_now, ʳx_abs^init, n)``
    -- ``abs_joints = k`` is the weights ``[1]*⌊k⌋ + [½ if k is half-integer] + [0]*…``
    (a zero-weight joint is the identity), so one function serves every choice of the
    absolute frame's link.  Output 40-vector.

    >>> x_vm = [1, 0, 0, 0, 0, 0, 0.3, 0]                    # tool 0.6 m along the ref's y
    >>> S = vm_screws_on_segment(x_vm, [[0, 0, 1], [0, 0, 1]])
    >>> x_ar = [1, 0, 0, 0, 0, 0, 0.15, 0]                   # middle of the middle link
    >>> q = [ca.pi / 4, ca.pi / 4]                           # a "U": two equal 45° joints
    >>> args = (S, ["revolute"] * 2, q, x_vm, x_ar, IDENTITY, [0, 0, 1, 0, 0, 0], 0, 0)
    >>> show(planner_step(*args, 0.5)[24:32])                # half-way: 22.5° per joint
    [0.92388, 0, 0, 0.382683, 0, 0, 0.284776, 0]
    >>> show(planner_step(*args, 0.5, as_printed=True)[24:32])  # printed line 9: already the end
    [0.707107, 0, 0, 0.707107, 0, 0, 0.241421, 0]
    >>> show(planner_step(*args, 0.5, abs_weights=[1, 0])[32:40])  # weights [1, 0] = abs_joints 1 (n/2)
    [0.980785, 0, 0, 0.19509, 0, 0.009755, 0.147118, 0]
    >>> show(planner_step(*args, 0.5)[32:40])
    [0.980785, 0, 0, 0.19509, 0, 0.009755, 0.147118, 0]
    """
    screws = _mat(screws)
    n = len(types)
    f = ca.fmin(ca.fmax(as_casadi(fraction), 0), 1)
    q_total = column(q_total, n, "total VM displacements")
    q_now = f * q_total                                                # line 8
    q_fk = q_total if as_printed else q_now
    x_vm = vm_forward_kinematics(screws, types, x_vm_init, q_fk)       # line 9
    if abs_weights is None:
        k = n / 2 if abs_joints is None else abs_joints
        x_ar = vm_forward_kinematics(screws, types, x_abs_ref_init, q_fk, joints=k)   # line 10
    else:
        w = column(abs_weights, n, "absolute-frame joint weights")
        x_ar = forward_kinematics(screws, list(types), x_abs_ref_init, w * q_fk)    # line 10, weighted
    g = 1 if as_printed else f                                            # line 11
    line = column(abs_line, 6, "absolute screw line")
    motion = exp_screw(g * as_casadi(theta_total), g * as_casadi(d_total), line[0:3], line[3:6])
    x_abs = dq_mul(column(x_abs_init, 8, "initial absolute pose"), motion)   # line 12
    sticks = sticks_from_vm(x_vm, x_ar)                                # line 13
    return ca.vertcat(x_abs, sticks, x_vm, x_ar)


def planner_function(n: int, types: Sequence[str], as_printed: bool = False, abs_joints=None,
                     weights: bool = False) -> ca.Function:
    """A CasADi Function of :func:`planner_step` for an n-joint VM (generic: screws are inputs).

    ``planner(screws 6×n, q_total, x_vm_init, x_abs_ref_init, x_abs_init, abs_line,
    theta_total, d_total, fraction) → (x_abs_d, stick_r, stick_t, x_vm, x_abs_ref)``;
    ``weights=True`` adds the input ``abs_weights`` (n) after ``q_total`` (line 10 weighted,
    see :func:`planner_step`; the function is then named ``vm_planner_w``).

    >>> f = planner_function(1, ["revolute"])
    >>> out = f(ca.DM([0, 0, 1, 0, 0, 0]), ca.pi / 2, IDENTITY, IDENTITY, IDENTITY,
    ...         [0, 0, 1, 0, 0, 0], 0, 0, 1.0)
    >>> show(out[1])                                          # reference stick turned 45° (half)
    [0.92388, 0, 0, 0.382683, 0, 0, 0, 0]
    >>> fw = planner_function(1, ["revolute"], weights=True)
    >>> show(fw(ca.DM([0, 0, 1, 0, 0, 0]), ca.pi / 2, 0.5, IDENTITY, IDENTITY, IDENTITY,
    ...         [0, 0, 1, 0, 0, 0], 0, 0, 1.0)[1])            # weight ½ = abs_joints ½
    [0.92388, 0, 0, 0.382683, 0, 0, 0, 0]
    """
    if len(types) != n:
        raise ValueError(f"{len(types)} joint types for {n} joints")
    S = ca.SX.sym("screws", 6, n)
    q = ca.SX.sym("q_total", n)
    xv, xa, xb = ca.SX.sym("x_vm_init", 8), ca.SX.sym("x_abs_ref_init", 8), ca.SX.sym("x_abs_init", 8)
    line = ca.SX.sym("abs_line", 6)
    th, d, fr = ca.SX.sym("theta_total"), ca.SX.sym("d_total"), ca.SX.sym("fraction")
    w = ca.SX.sym("abs_weights", n) if weights else None
    out = planner_step(S, types, q, xv, xa, xb, line, th, d, fr, abs_joints, as_printed, w)
    names = ["screws", "q_total"] + (["abs_weights"] if weights else []) + [
        "x_vm_init", "x_abs_ref_init", "x_abs_init", "abs_line", "theta_total", "d_total", "fraction"]
    return ca.Function("vm_planner" + ("_w" if weights else "") + ("_as_printed" if as_printed else ""),
                       [S, q] + ([w] if weights else []) + [xv, xa, xb, line, th, d, fr],
                       [out[0:8], out[8:16], out[16:24], out[24:32], out[32:40]], names,
                       ["x_abs_d", "stick_r", "stick_t", "x_vm", "x_abs_ref"], {"cse": True})


# -- Fig. 5.3: virtual mechanisms of assembly tasks ----------------------------------

def peg_in_hole_vm(x_rel, axis):
    """Fig. 5.3 (b): peg-in-hole, one prismatic joint along the hole axis (``r`` frame).

    Returns ``(screws 6×1, types)``; insertion depth is the joint displacement.

    >>> S, types = peg_in_hole_vm([1, 0, 0, 0, 0, 0, 0, 0.1], [0, 0, 1])
    >>> show(S.T); types
    [0, 0, 1, 0, 0, 0]
    ['prismatic']
    """
    return vm_screws_on_segment(x_rel, [axis], [1.0]), [PRISMATIC]


def bolt_vm(x_rel, axis):
    """Fig. 5.3 (c): bolting, a revolute and a prismatic joint on the bolt axis (2 dof).

    The screw motion is ``q = [θ, h θ]`` (pitch h, :func:`bolt_displacements`).

    >>> S, types = bolt_vm([1, 0, 0, 0, 0, 0, 0, 0.1], [0, 0, 1])
    >>> show(S); types
    [[0, 0], [0, 0], [1, 1], [0, 0], [0, 0], [0, 0]]
    ['revolute', 'prismatic']
    """
    return vm_screws_on_segment(x_rel, [axis, axis], [1.0, 1.0]), [REVOLUTE, PRISMATIC]


def bolt_displacements(theta, pitch):
    """Joint displacements of the bolt VM for a turn θ: ``[θ, h θ]`` (Fig. 5.3 c).

    >>> show(bolt_displacements(ca.pi, 0.002))               # half a turn of a 2 mm/rad thread
    [3.14159, 0.006283]
    """
    theta = as_casadi(theta)
    return ca.vertcat(theta, pitch * theta)


def planar_contact_vm(x_rel, normal, u):
    """Fig. 5.3 (a): surface–surface contact, a 3-dof planar mechanism at the tool.

    Two prismatic joints along ``u`` and ``normal × u`` in the contact plane and a
    revolute joint about the contact ``normal`` through the tool origin
    (all in the ``r`` frame).

    >>> S, types = planar_contact_vm([1, 0, 0, 0, 0, 0, 0, 0.1], [0, 0, 1], [1, 0, 0])
    >>> show(S); types
    [[1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -0.2, 0], [0.2, 0, 0], [0, 0, 0]]
    ['prismatic', 'prismatic', 'revolute']
    """
    nrm = column(normal, 3, "normal")
    u = column(u, 3, "in-plane direction")
    v = cross(nrm, u)
    return vm_screws_on_segment(x_rel, ca.horzcat(u, v, nrm), [1.0, 1.0, 1.0]), \
        [PRISMATIC, PRISMATIC, REVOLUTE]
