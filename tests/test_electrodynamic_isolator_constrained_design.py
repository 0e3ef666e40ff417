"""cases/electrodynamic_isolator/constrained_design.py against routes written here: the RMS under a
band-limited flat PSD in closed form (modal partial fractions, checked against scipy's Lyapunov
solver on a wide band and a fine trapezoid), eigenvalues for the margin, a brute-force grid."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

import cases.electrodynamic_isolator as case
from cases.electrodynamic_isolator import constrained_design as sec
from workbench.params import ParameterError
from workbench.report import Report

NOMINAL = {p.name: p.value for p in sec.PARAMS}


def _band_integral(A, b, c, w1, w2):
    """int_{w1}^{w2} |c (jw I - A)^-1 b|^2 dw exactly: G = sum r_k / (s - l_k), and each term
    r_k conj(r_l) / ((jw - l_k)(-jw - conj l_l)) splits into two logarithms (Re l < 0)."""
    return _band_integrals(A, b, [c], w1, w2)[0]


def _band_integrals(A, b, cs, w1, w2):
    """:func:`_band_integral` for several output rows ``cs`` (one eigendecomposition of A)."""
    lam, V = np.linalg.eig(A)
    Vb = np.linalg.solve(V, b)
    Ik = -1j * (np.log(1j * w2 - lam) - np.log(1j * w1 - lam))
    Jl = 1j * (np.log(-1j * w2 - lam.conj()) - np.log(-1j * w1 - lam.conj()))
    out = []
    for c in cs:
        r = (c @ V) * Vb
        num = np.outer(r, r.conj()) * (Ik[:, None] + Jl[None, :])
        out.append(float(np.real(np.sum(num / -(lam[:, None] + lam.conj()[None, :])))))
    return out


def _exact(mdl, values=NOMINAL, **design):
    """(RMS of R [N], stroke [m], current [A], largest Re lambda [1/s]) under the section's PSD."""
    A, B, C, _ = mdl.numeric(K0=sec.K0_FIG6, **design)
    ab = float(np.linalg.eigvals(A).real.max())
    if ab >= 0:
        return np.inf, np.inf, np.inf, ab
    w1, w2 = 2 * np.pi * np.array(sec.BAND_HZ)
    rows = [C[mdl.output_names.index(n)] for n in ("R", "stroke", "i")]
    out = [np.sqrt(values["psd_F"] / (2 * np.pi) * v) for v in _band_integrals(A, B[:, 0], rows, w1, w2)]
    return (*out, ab)


@pytest.fixture(scope="module")
def mdl():
    return case.build()


@pytest.fixture(scope="module")
def results():
    # the section reads the model and the K1 operating point, the same in a quick analysis
    return case.analyse(quick=True)


@pytest.fixture(scope="module")
def quick(results):
    return sec.study(results, {}, quick=True)


def test_the_closed_form_integral_against_lyapunov_and_a_trapezoid(mdl):
    A, B, C, _ = mdl.numeric(K0=1000.0, K1=20.0, c3=200.0)
    b, c = B[:, 0], C[mdl.output_names.index("stroke")]
    P = scipy.linalg.solve_continuous_lyapunov(A, -np.outer(b, b))
    assert _band_integral(A, b, c, 0.0, 1e9) == pytest.approx(np.pi * c @ P @ c, rel=1e-7)
    w = np.linspace(2 * np.pi, 200 * np.pi, 400001)
    n = A.shape[0]
    H = np.empty(w.size, dtype=complex)
    for k in range(0, w.size, 20000):      # in blocks: one 400001-matrix stack costs more than its solves
        wk = w[k:k + 20000]
        X = np.linalg.solve(1j * wk[:, None, None] * np.eye(n) - A, np.broadcast_to(b[:, None], (wk.size, n, 1)))
        H[k:k + wk.size] = X[..., 0] @ c
    assert _band_integral(A, b, c, w[0], w[-1]) == pytest.approx(np.trapezoid(np.abs(H) ** 2, w), rel=1e-6)


def _grid(fn, k1s, c3s):
    vals = np.array([[fn(a, b) for b in c3s] for a in k1s])
    return vals, np.unravel_index(np.argmin(vals), vals.shape)


def test_the_design_against_a_brute_force_grid(quick, mdl):
    """No grid point of (K1, c3) that meets both bounds (closed form) and the margin
    (eigenvalues) beats the section's design; the grid comes within 1e-3 of it. The grid: the
    box on a log grid, then a fine grid over the cells next to its feasible points (the stroke
    bound leaves a thin band of K1), then three zooms around the best point."""
    d = quick.design
    assert d.success, d.status
    R, s, i, ab = _exact(mdl, **d.values)
    assert ab < -NOMINAL["decay_min"]
    assert s <= NOMINAL["stroke_rms_max"] * (1 + 1e-4) and i <= NOMINAL["i_rms_max"]
    assert d.objective == pytest.approx(R, rel=1e-4)

    def feasible(K1, c3):
        r, st, cu, a = _exact(mdl, K1=K1, c3=c3)
        ok = a < -NOMINAL["decay_min"] and st <= NOMINAL["stroke_rms_max"] and cu <= NOMINAL["i_rms_max"]
        return r if ok else np.inf

    k1s = np.concatenate([[0.0], np.geomspace(1e-3, 1e3, 61)])
    c3s = np.geomspace(10.0, 2000.0, 41)
    vals, _ = _grid(feasible, k1s, c3s)
    rows, cols = np.nonzero(np.isfinite(vals))
    assert rows.size
    k1s = np.linspace(k1s[max(rows.min() - 1, 0)], k1s[min(rows.max() + 1, k1s.size - 1)], 41)
    c3s = np.linspace(c3s[max(cols.min() - 1, 0)], c3s[min(cols.max() + 1, c3s.size - 1)], 41)
    best = np.inf
    for _ in range(4):
        vals, (j, k) = _grid(feasible, k1s, c3s)
        if vals[j, k] < best:
            best, arg = vals[j, k], (k1s[j], c3s[k])
        k1s = np.linspace(k1s[max(j - 2, 0)], k1s[min(j + 2, k1s.size - 1)], 17)
        c3s = np.linspace(c3s[max(k - 2, 0)], c3s[min(k + 2, c3s.size - 1)], 17)
    assert R <= best * (1 + 1e-4)
    assert R >= best * (1 - 1e-3)
    assert arg[1] == pytest.approx(d.values["c3"], rel=5e-2)     # the force is flat along the stroke bound


def test_bounds_hold_the_inactive_bound_changes_nothing_and_the_curve_is_monotone(quick, mdl):
    d, w = quick.design, quick.without_current
    assert d.constraints["stroke RMS"].active and not d.constraints["current RMS"].active
    assert w.success and w.objective == pytest.approx(d.objective, rel=1e-9)
    for k in d.values:
        assert w.values[k] == pytest.approx(d.values[k], rel=1e-6)
    curve = quick.curve
    J = curve.objective
    ok = np.isfinite(J)
    assert ok.sum() >= 3 and np.all(np.diff(J[ok]) >= -1e-9 * J[ok][:-1])
    for b, r in zip(curve.bounds, curve.results):
        if r is not None and r.success:
            R, s, i, ab = _exact(mdl, **r.values)
            assert s <= b * (1 + 1e-4) and i <= NOMINAL["i_rms_max"] and ab < -NOMINAL["decay_min"]
            assert r.objective == pytest.approx(R, rel=1e-4)
    assert quick.free.success and quick.free.objective < d.objective


def test_claims_agree_and_summary_keys(quick):
    claims = quick.claims()
    assert {c.id for c in claims} >= {"cd_margin_exact", "cd_stroke_bound", "cd_current_bound",
                                      "cd_objective_second_route", "cd_inactive_bound_changes_nothing",
                                      "cd_pareto_monotone", "cd_beats_passive"}
    assert all(c.verdict == "agree" for c in claims), [(c.id, c.reading) for c in claims if c.verdict != "agree"]
    s = quick.summary()["constrained_design"]
    assert s["parameters"] == NOMINAL and s["design"]["constraints"]["stroke RMS"]["active"]
    assert len(s["pareto"]["bounds"]) == 4


def test_overrides_reach_the_bounds(mdl, results):
    """A looser stroke bound (3 mm) from the overrides: the design uses it, meets it and says so."""
    res = sec.study(results, {}, quick=True, overrides={"stroke_rms_max": 3e-3, "m1": 50.0})
    d = res.design
    assert res.values["stroke_rms_max"] == 3e-3
    assert d.success and d.constraints["stroke RMS"].upper == 3e-3
    R, s, _, _ = _exact(mdl, dict(NOMINAL, stroke_rms_max=3e-3), **d.values)
    assert s <= 3e-3 * (1 + 1e-4) and d.objective < 3.0
    assert "3 mm" in next(c.reading for c in res.claims() if c.id == "cd_stroke_bound")
    with pytest.raises(ParameterError, match="i_rms_max"):
        sec.study(results, {}, quick=True, overrides={"i_rms_max": -1.0})


def test_report_block(quick, tmp_path):
    rep = Report("constrained design", tmp_path)
    quick.report(rep)
    rep.write()
    md = (tmp_path / "report.md").read_text()
    assert (tmp_path / "constrained_design_pareto.png").exists()
    assert "Pareto curve" in md and f"{NOMINAL['stroke_rms_max'] * 1e3:.4g} mm" in md
    assert f"{quick.design.objective:.4g} N" in md


def test_settings_without_a_design_are_said_so(results, quick, tmp_path):
    """A margin no point of the box meets (50 1/s): no design, said in the claims, the summary
    and the report, nothing raises. A failed solve (the design's result marked failed) gives
    disagreeing claims and a report that says so."""
    res = sec.study(results, {}, quick=True, overrides={"decay_min": 50.0})
    assert res.error and "infeasible" in res.error and res.design is None
    assert [c.verdict for c in res.claims()] == ["disagree"]
    assert res.summary()["constrained_design"]["error"] == res.error
    failed = dataclasses.replace(quick, design=dataclasses.replace(quick.design, success=False,
                                                                  objective=float("nan"), status="stopped"))
    verdicts = {c.id: c.verdict for c in failed.claims()}
    assert verdicts["cd_margin_exact"] == verdicts["cd_objective_second_route"] == "disagree"
    assert failed.summary()["constrained_design"]["design"]["R_rms"] is None
    for k, r in enumerate((res, failed)):
        rep = Report("constrained design", tmp_path / str(k))
        r.report(rep)
        rep.write()
        md = (tmp_path / str(k) / "report.md").read_text()
        assert ("No design at these settings" in md) == (k == 0)
        assert ("The constrained design failed: stopped" in md) == (k == 1)
