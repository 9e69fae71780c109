"""Verdicts of the thesis claims (screwdq.claims) from synthetic run data: each verdict is
reachable and follows the numbers; the errata in docs/errata.md are the report's."""
from __future__ import annotations

import os
import re

import pytest

from screwdq.claims import ERRATA, OSCILLATION, VERDICTS, thesis_claims
from screwdq.codegen.ops import thesis_fk, thesis_jacobian

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _by_key(claims):
    return {c.key: c for c in claims}


def _cts(dq: dict, conv: dict, durations=(1.5,), task="cts-abs-translation"):
    base = {f"{s}_{k}_{a}": 1.0 for s in ("abs", "rel") for k in ("position_m", "orientation_rad")
            for a in ("rms", "max", "oscillation")}
    out = {}
    for T in durations:
        out[f"{task}/dq/{T:g}s"] = {**base, **dq}
        out[f"{task}/conventional/{T:g}s"] = {**base, **conv}
    return out


@pytest.mark.parametrize("dq, conv, verdict", [
    ({"rel_position_m_rms": 1.0, "rel_orientation_rad_rms": 1.0}, {"rel_position_m_rms": 2.0,
                                                                   "rel_orientation_rad_rms": 2.0}, "reproduced"),
    ({"rel_position_m_rms": 2.0, "rel_orientation_rad_rms": 2.0}, {"rel_position_m_rms": 1.0,
                                                                   "rel_orientation_rad_rms": 1.0}, "contradicted"),
    ({"rel_position_m_rms": 1.0, "rel_orientation_rad_rms": 2.0}, {"rel_position_m_rms": 2.0,
                                                                   "rel_orientation_rad_rms": 1.0}, "not reproduced"),
    ({"rel_position_m_rms": 1.0, "rel_orientation_rad_rms": 1.0}, {"rel_position_m_rms": 1.02,
                                                                   "rel_orientation_rad_rms": 1.02}, "not reproduced"),
])
def test_cts_relative_task_space_verdict(dq, conv, verdict):
    c = _by_key(thesis_claims(exps=_cts(dq, conv, (8.0, 4.5, 1.5))))["claim-abs-translation-rel"]
    assert c.verdict == verdict, c
    assert "8 s" in c.ours and "1.5 s" in c.ours


def test_cts_absolute_claim_and_oscillation():
    # conventional better in the absolute space -> the thesis' "conventional slightly better" holds
    c = _by_key(thesis_claims(exps=_cts({"abs_position_m_rms": 3.0, "abs_orientation_rad_rms": 3.0},
                                        {"abs_position_m_rms": 2.0, "abs_orientation_rad_rms": 2.0})))
    assert c["claim-abs-translation-abs"].verdict == "reproduced"
    # the relative rotation's absolute claim needs 8 and 4.5 s: a 1.5 s run is not enough
    c = _by_key(thesis_claims(exps=_cts({}, {}, (1.5,), "cts-rel-rotation")))
    assert c["claim-rel-rotation-abs"].verdict == "not checked"
    hi, lo = OSCILLATION + 1.0, OSCILLATION / 2
    cases = [(lo, hi, "reproduced"), (hi, lo, "contradicted"), (lo, lo, "not reproduced"), (hi, hi, "not reproduced")]
    for od, oc, verdict in cases:
        dq = {"rel_position_m_oscillation": od, "rel_orientation_rad_oscillation": 0.0}
        cv = {"rel_position_m_oscillation": oc, "rel_orientation_rad_oscillation": 0.0}
        claim = _by_key(thesis_claims(exps=_cts(dq, cv)))["claim-abs-translation-oscillation"]
        assert claim.verdict == verdict, (od, oc, claim)


def test_rac_and_planner_verdicts():
    rac = {"position_m_rms": 1e-5, "orientation_rad_rms": 1e-5, "torque_rate_rms": 1.0}
    exps = {"rac-screw/dq": rac, "rac-screw/conventional": {**rac, "orientation_rad_rms": 2e-5,
                                                            "torque_rate_rms": 3.0, "position_m_rms": 5e-4}}
    c = _by_key(thesis_claims(exps=exps))
    assert c["claim-rac-orientation"].verdict == "reproduced"
    assert c["claim-rac-torque"].verdict == "reproduced"
    assert c["claim-rac-position"].verdict == "not reproduced"        # 0.49 mm apart: not identical
    foam = {f"{s}_{k}": v for s in ("abs", "rel") for k, v in (("position_m_max", 0.004), ("orientation_rad_max", 0.01))}
    rope = dict(foam, rel_position_m_max=0.03)
    c = _by_key(thesis_claims(exps={"foam-bc/dq": foam, "foam-boc/dq": dict(foam, rel_position_m_max=0.02),
                                    "rope-u/dq": rope, "rope-s/dq": foam}))
    assert c["claim-foam-error"].verdict == "not reproduced"         # 20 mm > 1.5 x 7 mm
    assert c["claim-rope-u"].verdict == "reproduced"                 # 3 cm ~ 2.5 cm
    assert c["claim-rope-stable"].verdict == "not reproduced"        # 3 cm > 2 cm
    assert c["claim-foam-bend"].verdict == "not checked"


def test_cost_claims_follow_the_counts():
    def records(extra=0):
        out = []
        for n in range(1, 11):
            for fn, f in (("fk", thesis_fk), ("fk_jacobian", thesis_jacobian)):
                t = f(n)
                out.append({"model": f"generic_n{n}", "function": fn, "mode": "generic_home_identity", "n": n,
                            "mul": t["mul"] + (extra if n == 3 else 0), "add": t["add"], "trig": 2 * n})
        return out
    assert _by_key(thesis_claims(count=records()))["claim-cost-fk"].verdict == "reproduced"
    c = _by_key(thesis_claims(count=records(1)))
    assert c["claim-cost-fk"].verdict == c["claim-cost-jacobian"].verdict == "not reproduced"
    assert "n = 3" in c["claim-cost-fk"].reason
    m = [{"model": "baxter_right", "function": "fk", "mode": mode, "n": 7, "mul": mul, "add": 100, "trig": 14}
         for mode, mul in (("specialised", 100), ("matrix", 200))]
    # the arm is the one the experiments recorded (metrics.json model + arm), not a name in the code
    exps = {"rac-screw/dq": {"model": "baxter", "arm": "right"}}
    assert _by_key(thesis_claims(count=m, exps=exps))["claim-htm-fk"].verdict == "reproduced"
    other = {"rac-screw/dq": {"model": "dual_panda", "arm": "right"}}
    assert _by_key(thesis_claims(count=m, exps=other))["claim-htm-fk"].verdict == "not checked"


def test_every_claim_has_a_verdict_without_data():
    claims = thesis_claims()
    assert len(claims) >= 25 and len({c.key for c in claims}) == len(claims)
    assert all(c.verdict in VERDICTS and c.evidence.startswith("#") for c in claims)
    assert {c.verdict for c in claims} == {"not checked", "reproduced"}   # the DQ product is counted


def test_docs_errata_state_the_report_errata():
    text = open(os.path.join(ROOT, "docs", "errata.md"), encoding="utf-8").read()
    heads = dict(re.findall(r"^## (E\d+) — (.+)$", text, re.M))
    assert heads == ERRATA
