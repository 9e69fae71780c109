"""Link masses and inertias are checked physically (models/physical.py; issue 24 item 8).

Before: a NaN mass in a URDF became 0 (Pinocchio) and the chain silently lost nothing or its
dynamics; a negative mass gave a COM at 1e45 m; a negative or triangle-violating inertia tensor an
indefinite joint-space inertia matrix -- all with exit 0.  The oracle of a physical body is built
independently: the inertia tensor of a random cloud of point masses (numpy), which is always a
body; its rejections are tensors with a principal moment moved past the bounds.
"""
from __future__ import annotations

import contextlib
import io
import os
import re

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from screwdq import models
from screwdq.cli import main
from screwdq.errors import InputError
from screwdq.models.dynamics import DynamicsModel, has_inertias
from screwdq.models.physical import check_body

TEST_URDF = os.path.join(os.path.dirname(models.__file__), "data", "test_chain.urdf")
CHAIN_LINKS = ("link1", "link2", "link3")     # links of test_chain.urdf moved by its joints


def cloud_inertia(masses, points):
    """Mass, COM and inertia about the COM of point masses (the textbook sums, numpy)."""
    m = float(np.sum(masses))
    c = masses @ points / m
    r = points - c
    J = sum(mi * (ri @ ri * np.eye(3) - np.outer(ri, ri)) for mi, ri in zip(masses, r))
    return m, c, J


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 6))
def test_every_cloud_of_point_masses_is_a_body(seed, k):
    rng = np.random.default_rng(seed)
    m, _, J = cloud_inertia(rng.uniform(0.01, 5, k), rng.normal(0, 0.3, (k, 3)) * rng.uniform(0, 1, 3))
    check_body(m, J, "link x")          # a point, a rod, a plate or a solid: all pass


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(["negative", "triangle"]), st.floats(1e-3, 10))
def test_tensors_past_the_bounds_are_refused(seed, how, by):
    """Principal moments (λ1 ≤ λ2 ≤ λ3) of a random body, one moved past its bound, in a random frame."""
    rng = np.random.default_rng(seed)
    _, _, J = cloud_inertia(rng.uniform(0.1, 5, 8), rng.normal(0, 0.3, (8, 3)))
    lam = np.sort(np.linalg.eigvalsh(J))
    if how == "negative":
        lam[0] = -by * lam.sum()
    else:
        lam[2] = (lam[0] + lam[1]) * (1 + by)
    R = pin.Quaternion(*(rng.normal(size=4) / 1.0)).normalized().matrix()
    with pytest.raises(InputError, match="positive semi-definite" if how == "negative" else "triangle"):
        check_body(1.0, R @ np.diag(lam) @ R.T, "link x")


@pytest.mark.parametrize("mass", [float("nan"), float("inf"), -1.0])
def test_bad_masses_are_refused(mass):
    with pytest.raises(InputError, match="link x: mass"):
        check_body(mass, np.eye(3), "link x")


def _urdf_with(tmp_path, link: str, mass=None, inertia: dict | None = None) -> str:
    text = open(TEST_URDF).read()
    start = text.index(f'<link name="{link}">')
    end = text.index("</link>", start)
    block = text[start:end]
    if mass is not None:
        block = re.sub(r'<mass value="[^"]*"/>', f'<mass value="{mass}"/>', block)
    for k, v in (inertia or {}).items():
        block = re.sub(rf'{k}="[^"]*"', f'{k}="{v}"', block)
    path = tmp_path / "arm.urdf"
    path.write_text(text[:start] + block + text[end:])
    return str(path)


def _robot(tmp_path, urdf: str) -> str:
    f = tmp_path / "r.yaml"
    f.write_text(f"name: r\nurdf: {urdf}\narms:\n  - {{name: a, base: base_link, tip: tool}}\n")
    return str(f)


@pytest.mark.parametrize("link,mass,inertia,words", [
    ("link1", "nan", None, "finite"),
    ("link2", "-1", None, "mass is negative"),
    ("link2", None, {"ixx": "0.04"}, "triangle"),
    ("link3", None, {"ixy": "0.5"}, "positive semi-definite"),
    ("link1", "abc", None, "finite numbers"),
])
def test_a_non_physical_urdf_link_is_one_line_naming_link_and_file(tmp_path, link, mass, inertia, words):
    urdf = _urdf_with(tmp_path, link, mass, inertia)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(["generate", "--model", _robot(tmp_path, urdf), "--out", str(tmp_path / "gen")])
    lines = err.getvalue().strip().splitlines()
    assert rc == 2 and len(lines) == 1, err.getvalue()
    assert words in lines[0] and f"link {link!r}" in lines[0] and urdf in lines[0], lines[0]
    assert not (tmp_path / "gen").exists()


def test_a_bad_link_off_the_chain_does_not_matter(tmp_path):
    """``world`` sits above the chain's base: its inertia moves with no joint of the chain."""
    text = open(TEST_URDF).read().replace('<link name="world"/>',
                                          '<link name="world"><inertial><mass value="-5"/></inertial></link>')
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    assert has_inertias(models.load_table(str(path), "base_link", "tool"))


def test_a_screw_table_inertias_section_is_checked_too(tmp_path):
    t = models.load_table(TEST_URDF, "base_link", "tool")
    text = t.to_yaml() + "inertias:\n" + "".join(
        f"  - {{mass: 1.0, com: [0, 0, 0], inertia: [{'0.1, 0.1, 0.5' if k == 1 else '0.1, 0.1, 0.1'}, 0, 0, 0]}}\n"
        for k in range(t.n))
    p = tmp_path / "t.yaml"
    p.write_text(text)
    with pytest.raises(InputError, match=r"inertia #1.*triangle"):
        has_inertias(models.load_table(str(p)))


# ---- property: corrupted URDF inertias keep the promise -----------------------------------------
_VALUES = st.one_of(st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e-12", "abc", "", "1e300"]),
                    st.floats(-2, 2).map(lambda v: f"{v:.6g}"))


@st.composite
def corrupted_inertials(draw):
    changes = []
    for _ in range(draw(st.integers(1, 3))):
        link = draw(st.sampled_from(CHAIN_LINKS))
        key = draw(st.sampled_from(["mass", "ixx", "iyy", "izz", "ixy", "ixz", "iyz"]))
        changes.append((link, key, draw(_VALUES)))
    return changes


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(corrupted_inertials())
@example([("link2", "mass", "-1")])
@example([("link1", "ixy", "0.05")])
def test_property_corrupted_urdf_inertias_keep_the_promise(tmp_path, changes):
    """Either an InputError naming the link and the file, or dynamics equal to Pinocchio's on the
    same file and a joint-space inertia matrix that is not indefinite."""
    text = open(TEST_URDF).read()
    for link, key, value in changes:
        start = text.index(f'<link name="{link}">')
        end = text.index("</link>", start)
        attr = "value" if key == "mass" else key
        block = re.sub(rf'{attr}="[^"]*"', f'{attr}="{value}"', text[start:end], count=1)
        text = text[:start] + block + text[end:]
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    try:
        table = models.load_table(str(path), "base_link", "tool")
        ok = has_inertias(table)
    except InputError as exc:
        event("refused")
        assert "\n" not in str(exc) and str(path) in str(exc)
        assert any(f"link {link!r}" in str(exc) for link, _, _ in changes), str(exc)
        return
    event("accepted")
    assert ok
    chain = models.ChainModel(table)
    H = DynamicsModel(chain).mass_matrix(np.linspace(-0.5, 0.5, chain.n))
    full = pin.buildModelFromUrdf(str(path))
    keep = {full.getJointId(j) for j in table.joint_names}
    red = pin.buildReducedModel(full, [i for i in range(1, full.njoints) if i not in keep], pin.neutral(full))
    qp = pin.neutral(red)
    for name, v in zip(table.joint_names, np.linspace(-0.5, 0.5, chain.n)):
        jm = red.joints[red.getJointId(name)]
        qp[jm.idx_q:jm.idx_q + jm.nq] = (np.cos(v), np.sin(v)) if jm.nq == 2 else v
    Hp = pin.crba(red, red.createData(), qp)
    Hp = np.triu(Hp) + np.triu(Hp, 1).T
    assert np.allclose(H, Hp, atol=1e-9 * max(1.0, np.abs(Hp).max())), (H, Hp)
    assert np.linalg.eigvalsh(H).min() >= -1e-9 * max(1.0, np.abs(H).max())   # never indefinite
