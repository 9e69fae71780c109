"""Shared joints (models/shared_joints.py, DualArmModel n_shared): random tree URDFs with k = 0..3
joints on both arms' paths, checked against Pinocchio's full model of the URDF (joint values set by
name) and central differences; the shipped whole-body robots; bad robot files."""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yaml

from screwdq import models
from screwdq.errors import InputError
from screwdq.models.shared_joints import arm_indices, selection
from screwdq.verify.cts import check_dual_arm

from conftest import dq_to_se3


def _origin(rng) -> str:
    xyz = " ".join(f"{v:.6f}" for v in rng.uniform(-0.3, 0.3, 3))
    rpy = " ".join(f"{v:.6f}" for v in rng.uniform(-np.pi, np.pi, 3))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _joint(rng, name, parent, child, kind) -> str:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    limit = '<limit lower="-2" upper="2" effort="10" velocity="2"/>' if kind == "revolute" else \
        '<limit lower="-0.4" upper="0.4" effort="10" velocity="0.5"/>'
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'{_origin(rng)}<axis xyz="{" ".join(f"{v:.6f}" for v in axis)}"/>{limit}</joint>')


def tree_urdf(rng, k: int, n_a: int = 3, n_b: int = 2) -> tuple[str, list[str]]:
    """A tree: root → k shared joints (random revolute/prismatic, a fixed joint among them) →
    two branches of n_a and n_b joints, each ending in a fixed tip link.  Returns the URDF text
    and the joint names in the dual order [shared; a's own; b's own]."""
    links, joints, names = ["root"], [], []

    def add(parent, name, kind):
        child = f"{name}_link"
        links.append(child)
        joints.append(_joint(rng, name, parent, child, kind) if kind != "fixed" else
                      f'<joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
                      f'{_origin(rng)}</joint>')
        if kind != "fixed":
            names.append(name)
        return child

    kinds = ["revolute", "prismatic"]
    last = "root"
    for i in range(k):
        last = add(last, f"torso{i}", kinds[i % 2] if i < 2 else rng.choice(kinds))
        if i == 0:
            last = add(last, "torso_fixed", "fixed")
    for arm, n in (("a", n_a), ("b", n_b)):
        p = last
        for i in range(n):
            p = add(p, f"{arm}{i}", rng.choice(kinds) if i else "revolute")
        add(p, f"{arm}_tip", "fixed")
    body = "".join(f'<link name="{l}"><inertial><mass value="1"/><origin xyz="0 0 0"/>'
                   f'<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'
                   for l in links)
    return f'<?xml version="1.0"?><robot name="tree">{body}{"".join(joints)}</robot>', names


def write_robot(tmp_path, urdf_text, arms=None, **top):
    (tmp_path / "tree.urdf").write_text(urdf_text)
    data = {"name": "tree", "urdf": "tree.urdf",
            "arms": arms or [{"name": "a", "base": "root", "tip": "a_tip_link"},
                             {"name": "b", "base": "root", "tip": "b_tip_link"}],
            "dual": {"reference": "a", "tool": "b"}}
    data.update(top)
    p = tmp_path / "tree.yaml"
    p.write_text(yaml.safe_dump(data))
    return str(p)


def pinocchio_tips(urdf, names, q, tips):
    """Tip SE3s and WORLD-frame [v; ω] Jacobians on ``q`` (joints by name) of the full model."""
    m = pin.buildModelFromUrdf(urdf)
    d = m.createData()
    qp = pin.neutral(m)
    cols = []
    for name, v in zip(names, q):
        jm = m.joints[m.getJointId(name)]
        qp[jm.idx_q] = v
        cols.append(jm.idx_v)
    pin.computeJointJacobians(m, d, qp)
    pin.framesForwardKinematics(m, d, qp)
    out = []
    for tip in tips:
        f = m.getFrameId(tip)
        out.append((d.oMf[f], np.reshape(pin.getFrameJacobian(m, d, f, pin.WORLD), (6, m.nv))[:, cols]))
    return out


@pytest.mark.parametrize("k", [0, 1, 2, 3])
def test_random_tree_shared_joints_against_pinocchio(tmp_path, k):
    rng = np.random.default_rng(100 + k)
    text, names = tree_urdf(rng, k)
    robot = models.load_robot(write_robot(tmp_path, text))
    d = robot.dual
    assert d.n_shared == k and d.n == k + 3 + 2
    assert d.joint_names == names and len(set(d.joint_names)) == d.n
    assert d.ref.n == k + 3 and d.tool.n == k + 2        # arm libraries keep the full path
    urdf = str(tmp_path / "tree.urdf")
    for _ in range(5):
        q = rng.uniform(-0.35, 0.35, d.n)
        (Mr, Jr), (Mt, Jt) = pinocchio_tips(urdf, names, q, ["a_tip_link", "b_tip_link"])
        # relative Jacobian: Ad((M_r)⁻¹) (J_t − J_r) on [v; ω] → ours [ω; v]
        J_rel = Mr.inverse().toActionMatrix() @ (Jt - Jr)
        ours = d.relative_jacobian(q)
        assert np.abs(np.vstack([J_rel[3:], J_rel[:3]]) - ours).max() < 1e-10
        # conventional absolute: ½ of the tips' point-velocity Jacobians [ω; v_tip]
        def point(M, J):
            return np.vstack([J[3:], J[:3] + np.cross(J[3:].T, M.translation).T])
        assert np.abs(0.5 * (point(Mr, Jr) + point(Mt, Jt)) - d.conventional_absolute_jacobian(q)).max() < 1e-10
        # the whole CTS steps stack the same Jacobians on the dual q
        x_abs, x_rel = d.absolute_pose(q), d.relative_pose(q)
        J_conv = d.control_step("conventional", q, x_abs, x_rel, [1, 1, 1, 1])[0]
        assert np.abs(J_conv[:6] - 0.5 * (point(Mr, Jr) + point(Mt, Jt))).max() < 1e-10
        assert np.abs(J_conv[6:] - (point(Mt, Jt) - point(Mr, Jr))).max() < 1e-10
        J_dq = d.control_step("dq", q, x_abs, x_rel, [1, 1, 1, 1])[0]
        assert np.abs(J_dq[6:] - np.vstack([J_rel[3:], J_rel[:3]])).max() < 1e-10
        rel = dq_to_se3(d.relative_pose(q))
        Mrel = Mr.inverse() * Mt
        assert np.abs(rel.homogeneous - Mrel.homogeneous).max() < 1e-10
        # central differences of the relative pose along a shared joint (if any) and an own joint
        h = 1e-6
        for i in range(d.n):
            e = np.zeros(d.n)
            e[i] = h
            dM = dq_to_se3(d.relative_pose(q + e)) * dq_to_se3(d.relative_pose(q - e)).inverse()
            xi = pin.log6(dM).vector / (2 * h)        # spatial [v; ω], reference-tip frame
            assert np.abs(np.r_[xi[3:], xi[:3]] - ours[:, i]).max() < 1e-6
    checks, _ = check_dual_arm(d, samples=24, seed=k)
    failed = [(c.name, c.max_error) for c in checks if not c.passed]
    assert not failed


def test_selection_is_the_chain_rule_map():
    M = selection(3, 4, 2)
    ir, it = arm_indices(3, 4, 2)
    q = np.arange(5.0)
    assert np.array_equal(M @ q, np.r_[q[ir], q[it]])
    assert ir == [0, 1, 2] and it == [0, 1, 3, 4]


@pytest.mark.parametrize("robot, n, k", [("talos_wb", 16, 2), ("pr2_wb", 15, 1)])
def test_shipped_whole_body_robots(robot, n, k):
    d = models.load_robot(robot).dual
    assert (d.n, d.n_shared) == (n, k)
    assert len(set(d.joint_names)) == n
    assert all(name.startswith("torso") for name in d.joint_names[:k])


def test_arm_only_and_two_copies_unchanged():
    assert models.load_robot("talos").dual.n_shared == 0
    d = models.load_robot("dual_panda").dual        # one URDF placed twice: two robots
    assert (d.n, d.n_shared) == (14, 0)


def test_shared_joint_from_different_files_is_one_line_error(tmp_path):
    rng = np.random.default_rng(5)
    text, _ = tree_urdf(rng, 2)
    (tmp_path / "copy.urdf").write_text(text)
    path = write_robot(tmp_path, text, arms=[{"name": "a", "base": "root", "tip": "a_tip_link"},
                                             {"name": "b", "urdf": "copy.urdf", "base": "root",
                                              "tip": "b_tip_link"}])
    with pytest.raises(InputError) as exc:
        models.load_robot(path).dual
    msg = str(exc.value)
    assert "\n" not in msg and "tree.yaml" in msg and "different files" in msg and "torso0" in msg


def test_shared_joints_with_different_bases_is_an_error(tmp_path):
    rng = np.random.default_rng(6)
    text, _ = tree_urdf(rng, 2)
    path = write_robot(tmp_path, text, arms=[{"name": "a", "base": "root", "tip": "a_tip_link"},
                                             {"name": "b", "base": "torso0_link", "tip": "b_tip_link"}])
    with pytest.raises(InputError, match="different bases"):
        models.load_robot(path).dual


def test_generated_c_of_a_shared_joint_dual_against_pinocchio(tmp_path):
    """The dual library's C (CTS functions and steps) on a tree with 2 shared joints."""
    from screwdq.codegen.clib import c_dual

    rng = np.random.default_rng(7)
    text, names = tree_urdf(rng, 2)
    d = c_dual(models.load_robot(write_robot(tmp_path, text)).dual)
    assert d.n == 7 and d.n_shared == 2
    for _ in range(5):
        q = rng.uniform(-0.35, 0.35, d.n)
        (Mr, Jr), (Mt, Jt) = pinocchio_tips(str(tmp_path / "tree.urdf"), names, q, ["a_tip_link", "b_tip_link"])
        J_rel = Mr.inverse().toActionMatrix() @ (Jt - Jr)
        assert np.abs(np.vstack([J_rel[3:], J_rel[:3]]) - d.relative_jacobian(q)).max() < 1e-10
        J = d.control_step("dq", q, d.absolute_pose(q), d.relative_pose(q), [1, 1, 1, 1])[0]
        assert np.abs(J[6:] - np.vstack([J_rel[3:], J_rel[:3]])).max() < 1e-10


def test_locking_an_unknown_joint_is_a_one_line_error():
    from screwdq.runtime.cts_experiment import run

    with pytest.raises(InputError) as exc:
        run("cts-rel-rotation", "dq", 1.0, model="pr2_wb", locked=("torso_lift_joint", "no_such_joint"))
    assert "\n" not in str(exc.value) and "no_such_joint" in str(exc.value)
