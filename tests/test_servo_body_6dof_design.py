"""cases/servo_body_6dof/design.py: the reduced design model against the case's own model, the
nominal optimum against the one-channel closed form, the robust optimum against scipy's Lyapunov
solver and eigenvalues at its vertices."""
from __future__ import annotations

import dataclasses
import itertools
import re
import types

import numpy as np
import pytest
import scipy.linalg

import cases.servo_body_6dof as case
from cases.servo_body_6dof import GAINS, build
from cases.servo_body_6dof import design as sec


@pytest.fixture(scope="module")
def quick():
    """The quick design study at the case's parameters (the study reads only the case's model)."""
    return sec.study(types.SimpleNamespace(model=build()), {}, quick=True)


def test_design_model_equals_the_case_model_at_tied_corners():
    mdl = build()
    dm = sec.design_model(mdl)
    v = mdl.values()
    for s, fM, fC in ((dict(a1=1.0, a2=1.0, b1=1.0, b2=1.0), 1.0, 1.0),
                      (dict(a1=0.6, a2=1.3, b1=0.4, b2=2.0), 1.2, 0.8)):
        gains = {}
        for i, (g1, _, g2, _) in enumerate(GAINS):
            gains[g1] = (s["a1"] if i < 3 else s["b1"]) * v[g1]
            gains[g2] = (s["a2"] if i < 3 else s["b2"]) * v[g2]
        A_case = mdl.numeric(**gains, ff=0.0, f_m=fM, f_I=fM, f_Ip=1.0, f_Cx=fC, f_Cy=fC, f_Cz=fC)[0]
        A_dm = dm.numeric(**s, fM=fM, fC=fC)[0]
        assert np.allclose(A_dm, A_case, rtol=1e-10, atol=1e-8 * np.abs(A_case).max())


def test_nominal_optimum_is_the_one_channel_closed_form(quick):
    r = quick.results["(a1, a2), nominal"]
    assert r.success, r.status
    v = quick.values
    m, k32 = v["m"], sec.BOX["a2"][0] * v["k32"]
    k31 = np.sqrt(m * k32)                       # argmin of k1/(2m) + k2/(2 k1) at fixed k2
    assert r.values["a2"] == pytest.approx(sec.BOX["a2"][0], abs=1e-7)
    assert r.values["a1"] * v["k31"] == pytest.approx(k31, rel=1e-4)
    assert r.objective == pytest.approx(np.sqrt(k31 / (2 * m) + k32 / (2 * k31)), rel=1e-6)
    verdicts = {c.id: c.verdict for c in quick.claims()}
    assert verdicts["design_servo_closed_form"] == "agree"
    assert verdicts["design_servo_h2_closed_form"] == "agree"


def test_robust_optimum_by_scipy_and_eigenvalues(quick):
    r = quick.results["(a1, a2), robust"]
    assert r.success, r.status
    dm = quick.dmodel
    iy, iu = dm.output_names.index("Fz_base"), dm.input_names.index("F_P")
    worst = 0.0
    for fM, fC in itertools.product((0.8, 1.2), repeat=2):
        A, B, C, D = dm.numeric(**r.values, fM=fM, fC=fC)
        assert np.linalg.eigvals(A).real.max() <= -sec.MARGIN + 1e-6
        assert D[iy, iu] == 0.0
        P = scipy.linalg.solve_continuous_lyapunov(A, -B[:, [iu]] @ B[:, [iu]].T)
        worst = max(worst, float(np.sqrt(C[iy] @ P @ C[iy])))
    assert r.objective == pytest.approx(worst, rel=1e-6)
    # the nominal optimum is too soft for the soft-mount vertex: the robust one has to be stiffer
    n = quick.results["(a1, a2), nominal"]
    assert dm.spectral_abscissa(**n.values, fM=1.2, fC=0.8) > -sec.MARGIN
    assert r.values["a2"] > n.values["a2"]


def test_claims_follow_their_values(quick):
    verdicts = {c.id: c.verdict for c in quick.claims()}
    assert verdicts["design_servo_vs_case_gains"] == "agree"
    fail, _ = quick.corners["(a1, a2), robust"]
    assert verdicts["design_servo_corners"] == ("agree" if fail == 0 else "disagree")
    worse = dataclasses.replace(quick, nominal_worst=0.5 * quick.results["(a1, a2), robust"].objective)
    assert {c.id: c.verdict for c in worse.claims()}["design_servo_vs_case_gains"] == "disagree"


def test_report(quick, tmp_path):
    from workbench.report.writer import Report

    rep = Report("t", tmp_path)
    quick.report(rep)
    rep.write()
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    (line,) = [ln for ln in md.splitlines() if ln.startswith("Scales on a bound of the box: ")]
    # every successful design named, each with its scales on a bound of BOX (checked here) or "none"
    for lab, r in quick.results.items():
        if not r.success:
            assert f"{lab}:" not in line
            continue
        ends = [k for k, v in r.values.items() if min(abs(v - lo) for lo in sec.BOX[k]) <= 1e-4 * np.ptp(sec.BOX[k])]
        entry = line.split(f"{lab}: ", 1)[1].split(";", 1)[0].split(".", 1)[0] if ends == [] else None
        if entry is not None:
            assert entry == "none", (lab, line)
        for k in ends:
            assert f"{k} = {r.values[k]:.3g}" in line
    assert not re.search(r":\s*[;,.]", line), line
