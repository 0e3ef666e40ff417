"""cases/dynamic_absorber/design.py: the passive absorber's optima against closed forms written
here (Warburton / Asami et al. H2, Den Hartog's receptance on a dense grid), not the module's."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import cases.dynamic_absorber as case
from cases.dynamic_absorber import build
from cases.dynamic_absorber import design as sec
from workbench.design import optimize


def _receptance(m, C1, mG, CG, bG, w):
    """|xi / Q| of load + absorber (Den Hartog), dimensional."""
    Z = CG - mG * w ** 2 + 1j * w * bG
    den = (C1 - m * w ** 2) * Z - mG * w ** 2 * (CG + 1j * w * bG)
    return np.abs(Z / den)


@pytest.fixture(scope="module")
def analysis():
    return case.analyse()


@pytest.fixture(scope="module")
def nominal(analysis):
    return sec.study(analysis, {}, quick=True)


def test_h2_optimum_matches_warburton(nominal):
    v = nominal.values
    mu, w1 = v["m_G"] / v["m"], np.sqrt(v["C1"] / v["m"])
    f = np.sqrt(1 + mu / 2) / (1 + mu)
    z = np.sqrt(mu * (4 + 3 * mu) / (8 * (1 + mu) * (2 + mu)))
    assert nominal.h2.success, nominal.h2.status
    assert nominal.h2.values["C_G"] == pytest.approx(v["m_G"] * (f * w1) ** 2, rel=1e-4)
    assert nominal.h2.values["b_G"] == pytest.approx(2 * z * v["m_G"] * f * w1, rel=1e-4)
    # the norm against the frequency integral (1/pi) int |G|^2 dw (the model's one-sided convention)
    w = np.concatenate([np.linspace(0, 3 * w1, 400001), np.geomspace(3 * w1, 3e3 * w1, 20001)[1:]])
    g2 = _receptance(v["m"], v["C1"], v["m_G"], nominal.h2.values["C_G"], nominal.h2.values["b_G"], w) ** 2
    assert nominal.h2.objective == pytest.approx(np.sqrt(np.trapezoid(g2, w) / np.pi), rel=1e-4)


def test_peak_between_den_hartog_bounds(nominal):
    v = nominal.values
    mu, w1 = v["m_G"] / v["m"], np.sqrt(v["C1"] / v["m"])
    w = np.linspace(0.5 * w1, 1.5 * w1, 200001)
    f, z = 1 / (1 + mu), np.sqrt(3 * mu / (8 * (1 + mu) ** 3))
    upper = _receptance(v["m"], v["C1"], v["m_G"], v["m_G"] * (f * w1) ** 2, 2 * z * v["m_G"] * f * w1, w).max()
    lower = np.sqrt(1 + 2 / mu) / v["C1"]
    p = nominal.peak
    assert p.success, p.status
    mine = _receptance(v["m"], v["C1"], v["m_G"], p.values["C_G"], p.values["b_G"], w).max()
    print(f"fixed points {lower:.6g} <= optimum {p.objective:.6g} (grid {mine:.6g}) <= Den Hartog {upper:.6g} m/N")
    assert lower * (1 - 1e-9) <= p.objective <= upper
    assert mine == pytest.approx(p.objective, rel=1e-6)
    assert nominal.peak_dh == pytest.approx(upper, rel=1e-6)


def test_claims_agree_and_servo_claim_flips(nominal):
    verdicts = {c.id: c.verdict for c in nominal.claims()}
    assert set(verdicts) == {"design_h2_C_G", "design_h2_b_G", "design_h2_norm", "design_peak_bounds",
                             "design_servo_vs_passive"}
    assert all(v == "agree" for v in verdicts.values()), verdicts
    # servo off in the nominal loop: it is Den Hartog's (rounded) passive absorber, worse than the peak optimum
    off = sec.study(case.analyse(**sec.PASSIVE), {}, quick=True)
    c = {c.id: c for c in off.claims()}["design_servo_vs_passive"]
    assert c.verdict == "disagree"
    v = off.values
    w1 = np.sqrt(v["C1"] / v["m"])
    grid = _receptance(v["m"], v["C1"], v["m_G"], v["C_G"], v["b_G"], np.linspace(0.5 * w1, 1.5 * w1, 200001)).max()
    assert c.workbench == pytest.approx(grid, rel=1e-6)


def test_failed_solve_is_reported(monkeypatch, analysis):
    # a stalled solve is polished to the optimum now: the failure is made by hand
    def failing(*args, **kwargs):
        res = optimize(*args, **kwargs)
        return dataclasses.replace(res, success=False, objective=float("nan"),
                                   status="Maximum_Iterations_Exceeded (made to fail)")

    monkeypatch.setattr(sec, "optimize", failing)
    res = sec.study(analysis, {}, quick=True)
    assert not res.h2.success and "Maximum_Iterations" in res.h2.status
    s = res.summary()["design_absorber"]["h2"]
    assert s["success"] is False and s["objective_m_per_N"] is None
    verdicts = {c.id: c.verdict for c in res.claims()}
    assert verdicts["design_h2_C_G"] == "disagree" and verdicts["design_h2_norm"] == "disagree"


def test_report_layout(nominal, tmp_path):
    from workbench.report.writer import Report

    rep = Report("t", tmp_path)
    nominal.report(rep)
    rep.write()
    assert (tmp_path / "design_absorber_response.png").exists() or list(tmp_path.glob("**/design_absorber*"))
