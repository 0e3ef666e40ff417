"""cases/electrodynamic_isolator/design.py against eigenvalues and a brute-force grid written here
(numpy frequency sweep, no workbench.design code)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import cases.electrodynamic_isolator as case
from cases.electrodynamic_isolator import build
from cases.electrodynamic_isolator import design as sec


def _peak_and_abscissa(mdl, n=6000, **vals):
    A, B, C, D = mdl.numeric(**vals)
    iy, iu = mdl.output_names.index("R"), mdl.input_names.index("F")
    w = np.geomspace(2 * np.pi, 200 * np.pi, n)
    k = A.shape[0]
    X = np.linalg.solve(1j * w[:, None, None] * np.eye(k) - A, np.broadcast_to(B[:, [iu]], (w.size, k, 1)))
    return float(np.abs(C[iy] @ X[..., 0].T + D[iy, iu]).max()), float(np.linalg.eigvals(A).real.max())


@pytest.fixture(scope="module")
def quick():
    # the section reads the model and the K1 operating point, the same in a quick analysis
    return sec.study(case.analyse(quick=True), {}, quick=True)


@pytest.fixture(scope="module")
def optimum(quick):
    """The nominal (K1, K0) optimum: :func:`sec.optimum` of the case's nominal model, which the
    quick study has solved (its model is ``build()``'s, checked here)."""
    assert quick.model.values() == build().values()
    return quick.results["(K1, K0), nominal"]


def test_optimum_is_feasible_by_eigenvalues(optimum):
    mdl = build()
    r = optimum
    assert r.success, r.status
    pk, ab = _peak_and_abscissa(mdl, **r.values)
    assert ab <= -sec.MARGIN + 1e-6
    assert pk <= r.objective * (1 + 1e-6)                  # a 6000-point sweep stays below the true peak
    assert pk == pytest.approx(r.objective, rel=1e-3)


def test_optimum_against_a_grid_along_the_active_bound(optimum):
    """K0 sits on its upper bound; along it, a K1 grid (eigenvalues for the margin, numpy sweep
    for the peak) has its best feasible point next to the optimizer's K1."""
    mdl = build()
    r = optimum
    assert r.values["K0"] == pytest.approx(sec.OVER_GAINS["K0"][1], rel=1e-6)
    K1 = np.linspace(50.0, 300.0, 126)
    J = []
    for k1 in K1:
        pk, ab = _peak_and_abscissa(mdl, n=1500, K1=k1, K0=sec.OVER_GAINS["K0"][1])
        J.append(pk if ab <= -sec.MARGIN else np.inf)
    k = int(np.argmin(J))
    print(f"optimizer K1 = {r.values['K1']:.4f}, peak {r.objective:.6g}; grid K1 = {K1[k]:.4f}, peak {J[k]:.6g}")
    assert abs(K1[k] - r.values["K1"]) <= 1.5 * (K1[1] - K1[0])
    assert r.objective <= J[k] * (1 + 1e-3)


def test_section_numbers_and_claims(quick):
    s = quick.summary()["design_isolator"]
    assert s["results"]["(K1, K0), nominal"]["success"]
    verdicts = {c.id: c.verdict for c in quick.claims()}
    assert verdicts["design_vs_paper_K0_0"] == "agree"
    assert verdicts["design_optimum_stable"] == "agree"
    # the paper's K1 = 500, K0 = 1000 is unstable in the chosen reading (eigenvalues)
    mdl = build()
    assert np.linalg.eigvals(mdl.numeric(K1=500.0, K0=1000.0)[0]).real.max() > 0
    assert verdicts["design_vs_paper_K0_1000"] == "disagree"
    # the paper's K0 = 0 design's peak, by the sweep here
    pk, ab = _peak_and_abscissa(mdl, K1=500.0, K0=0.0, n=20000)
    assert ab < 0
    assert quick.paper["K1 = 500, K0 = 0 (paper)"][0] == pytest.approx(pk, rel=1e-3)
    # robust design: its own vertices keep the margin (eigenvalues), the full-box check is reported
    rb = quick.results["(K1, K0), robust"]
    assert rb.success, rb.status
    v = mdl.values()
    for f in (1 - sec.DELTA, 1 + sec.DELTA):
        assert mdl.spectral_abscissa(**rb.values, c2=f * v["c2"]) <= -sec.MARGIN + 1e-6
    chk = quick.checks["(K1, K0), robust"]
    assert chk.n == 64
    fails = sum(mdl.spectral_abscissa(**rb.values, **dict(zip(sec.FULL_BOX, c))) > -sec.MARGIN + 1e-6
                for c in __import__("itertools").product(*[((1 - sec.DELTA) * v[n], (1 + sec.DELTA) * v[n])
                                                           for n in sec.FULL_BOX]))
    assert chk.failing == fails
    assert verdicts["design_robust_full_box"] == ("agree" if fails == 0 else "disagree")


def test_claim_verdict_follows_the_values(quick):
    worse = dataclasses.replace(quick, paper={"K1 = 500, K0 = 0 (paper)": (0.5 * quick.gains.objective, -1.0)})
    c = {c.id: c for c in worse.claims()}["design_vs_paper_K0_0"]
    assert c.verdict == "disagree"


def test_report_and_map(quick, tmp_path):
    import matplotlib.pyplot as plt

    from workbench.report.writer import Report

    rep = Report("t", tmp_path)
    quick.report(rep)
    _, ax = plt.subplots()
    quick.mark_map(ax)
    assert len(ax.collections) >= 3
    plt.close("all")


def test_very_wide_gain_box_is_not_called_infeasible():
    """K0 up to 1e6: a Lienard-Chipart condition that grows like a power of K0 was ~1e-13 of its
    scale at feasible points, so phase 1 called the box infeasible although the eigenvalues said
    Re s < -0.33 there. Feasibility is judged by the eigenvalues and tiny conditions are rescaled."""
    from workbench.design import optimize

    mdl = build()
    kw = dict(output="R", input="F", band=sec.BAND, margin=sec.MARGIN, starts=4)
    wide = optimize(mdl, {"K1": (0.0, 1000.0), "K0": (0.0, 1.0e6)}, "peak", **kw)
    assert wide.success, wide.status
    pk, ab = _peak_and_abscissa(mdl, **wide.values)
    assert ab <= -sec.MARGIN + 1e-6
    assert pk == pytest.approx(wide.objective, rel=1e-3)
    narrow = optimize(mdl, sec.OVER_WIDE, "peak", **kw)    # a subset of the wide box
    assert wide.objective <= narrow.objective * (1 + 1e-6)
