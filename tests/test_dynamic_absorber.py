"""Dynamic absorber case: closed forms derived by hand, and eigenvalues."""
import casadi as ca
import numpy as np
import pytest

from cases import dynamic_absorber as da
from workbench import critical_values, stability_boundary
from workbench.symbolic.latex import sx_to_poly


def _hand_cubic(m, C1, CG, bG, dm, k1, k2):
    """(m s^2 + k1 s + C1 + k2)((dm + bG) s + CG) + dm s ((bG - k1) s + CG - k2), highest first."""
    return np.array([m * (dm + bG), m * CG + bG * (k1 + dm),
                     CG * (k1 + dm) + bG * (C1 + k2) + C1 * dm, CG * (C1 + k2)])


def test_limit_cubic_equals_hand_derivation():
    mdl = da.build()
    a3 = da.limit_charpoly(mdl)
    syms = list(mdl.symbols.values())
    rng = np.random.default_rng(0)
    for _ in range(5):
        vals = {p.name: p.value * rng.uniform(0.5, 2.0) for p in da.PARAMS}
        f = ca.Function("a", [mdl.p], [a3])
        got = np.array(f([vals[n] for n in mdl.params])).ravel()
        ref = _hand_cubic(*(vals[k] for k in ("m", "C1", "C_G", "b_G", "dm", "k1", "k2")))
        np.testing.assert_allclose(got, ref, rtol=1e-12)
    # and it is a polynomial in the parameters (no division by a mass)
    assert sx_to_poly(a3[1], syms).terms


def test_hurwitz_region_matches_generalized_eigenvalues_on_both_sides():
    mdl = da.build()
    curves = stability_boundary(mdl, ("k1", -300.0, 700.0), ("k2", -1.5e5, 1e5), g=1.0, dm=50.0)
    cplx = [c for c in curves if c.kind == "complex"]
    assert cplx
    pts = cplx[0].points[:: max(1, len(cplx[0].points) // 10)]
    for k1, k2 in pts:
        inside = da.pencil_unstable(mdl, k1=k1 + 5.0, k2=k2, g=1.0, dm=50.0)
        outside = da.pencil_unstable(mdl, k1=k1 - 5.0, k2=k2, g=1.0, dm=50.0)
        assert {inside, outside} == {0, 2}


def test_critical_velocity_gain_is_minus_dm_along_k2_zero():
    mdl = da.build()
    for dm in (0.5, -0.5, 50.0):
        cv = critical_values(mdl, "k1", -1000.0, 1000.0, g=1.0, dm=dm)
        assert len(cv) == 1
        assert cv[0].value == pytest.approx(-dm, rel=1e-9)
        assert cv[0].omega == pytest.approx(np.sqrt(1e5 / 100.0), rel=1e-9)


def test_overcompensated_inertia_is_unstable_through_infinity():
    cv = critical_values(da.build(), "g", 0.5, 1.5)
    assert [c.kind for c in cv] == ["infinite"]
    assert cv[0].value == pytest.approx(1.0, rel=1e-9)


def test_unknown_override_is_rejected():
    with pytest.raises(ValueError, match="unknown parameter 'mass'"):
        da.build(mass=3.0)


def test_claims_follow_the_parameters_and_the_eigenvalues():
    """analyse(dm=2) moves the nominal critical-gain claim to k1* = -2, and the eigenvalues of the
    pencil (an independent route) change stability there."""
    r = da.analyse(dm=2.0)
    c = {c.id: c for c in da.claims(r)}
    assert c["k1_critical_nominal"].workbench == pytest.approx(-2.0, rel=1e-9)
    assert c["k1_critical_nominal"].verdict == "agree"
    mdl = da.build(dm=2.0)
    assert da.pencil_unstable(mdl, k1=-2.0 + 1e-3, k2=0.0, g=1.0) == 0
    assert da.pencil_unstable(mdl, k1=-2.0 - 1e-3, k2=0.0, g=1.0) > 0
    assert c["eq27_degree"].workbench == 3 and c["eq27_degree"].verdict == "disagree"
    assert c["eq27_factor"].verdict == "agree"
    assert 0.5 < c["eq28_exact"].workbench < 1.0 and c["eq28_exact"].verdict == "disagree"


def test_paper_law_g1_builds_and_the_design_section_runs():
    """--set g=1 (eq. 25 exactly): the model is a descriptor system (the absorber's mass vanishes); the
    case's analysis and the design section run. The design's state space of the singular loop has the
    pencil's finite eigenvalues and its frequency response (scipy and a direct solve, independent routes)."""
    import scipy.linalg

    from cases.dynamic_absorber import design

    r = da.analyse(g=1.0)
    assert r.values["g"] == 1.0 and r.nominal_stable
    E, F, G = r.model.descriptor()
    assert np.linalg.matrix_rank(E) == E.shape[0] - 1
    A, B, C, D = design.descriptor_state_space(r.model)
    ev = scipy.linalg.eigvals(F, E)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)), np.sort_complex(ev[np.isfinite(ev)]),
                               rtol=1e-9)
    for w in (5.0, 31.6, 200.0):
        x = np.linalg.solve(1j * w * E - F, G[:, 0])
        h = C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B[:, [0]]) + D[:, [0]]
        np.testing.assert_allclose(h[:, 0], x, rtol=1e-9, atol=1e-15)
    d = design.study(r, {}, quick=True)
    assert np.isfinite(d.servo_peak) and d.servo_peak == pytest.approx(float(np.max(r.responses[
        "this design (g = 1, q_ff = 1)"])), rel=0.02)
    with pytest.raises(Exception, match="mass"):
        da.build(g=1.2)          # overcompensation: a negative mass is refused as always


def test_g1_run_says_which_section_does_not_apply_and_exits_0(tmp_path, monkeypatch, capsys):
    """The command line at g = 1 with a saturation section that cannot treat it (raising
    SectionNotApplicable): exit 0, the reason in summary.json, in the report and in the card."""
    import json

    from cases.dynamic_absorber import saturation
    from workbench import cli
    from workbench.report.sections import SectionNotApplicable

    def refuse(results, needs, *, quick=False, overrides=None):
        raise SectionNotApplicable("the law (25) has no explicit form at g = 1")

    monkeypatch.setattr(saturation, "study", refuse)
    assert cli.main(["run", "dynamic_absorber", "--quick", "--set", "g=1", "--out", str(tmp_path)]) == 0
    s = json.loads((tmp_path / "dynamic_absorber" / "summary.json").read_text())
    assert s["sections_not_applicable"] == {"saturation": "the law (25) has no explicit form at g = 1"}
    assert s["card"]["saturated_mpc"] == "not run at these parameters: the law (25) has no explicit form at g = 1"
    assert s["parameters"]["g"]["value"] == 1.0 and "design_absorber" in s
    md = (tmp_path / "dynamic_absorber" / "report.md").read_text()
    assert "not applicable at these parameters" in md and "no explicit form at g = 1" in md


def test_card_holds_its_four_items_computed_from_the_results():
    from cases.dynamic_absorber import card
    from workbench.report.sections import NotApplicable

    r = da.analyse()
    sat = NotApplicable(name="saturation", reason="skipped here")
    c = card.study(r, {"saturation": sat}).summary()["card"]
    assert list(c) == ["hurwitz_determinants", "k1_region", "gain_region", "saturated_mpc"]
    assert c["hurwitz_determinants"].startswith(f"{len(r.minors)} Hurwitz determinants of the degree-3")
    assert "dm/dt = 0.5 kg/s: k1* = -0.5 (complex)" in c["k1_region"]
    assert "(k1, k2) on [-300, 700] N s/m x [-1.5e+05, 1e+05] N/m, 241 x 201 points" in c["gain_region"]
    assert f"stable share {r.maps[50.0].stable_fraction:.3f}" in c["gain_region"]
    assert c["saturated_mpc"] == "not run at these parameters: skipped here"


def test_tuning_statement_follows_the_masses(tmp_path):
    """m_G = 20: the report states the new mass ratio and that (C_G, b_G) are no longer Den Hartog's
    tuning (his closed form, Mechanical Vibrations sec. 3.3, recomputed here)."""
    from _stale import quick_report

    nom = quick_report(da, tmp_path)
    new = quick_report(da, tmp_path, m_G=20.0)
    assert "μ = m_Γ/m = 0.1 " in nom and "are his tuning." in nom
    assert "μ = m_Γ/m = 0.2 " in new and "are not his tuning for these masses." in new
    mu, w1 = 0.2, np.sqrt(1e5 / 100.0)
    assert f"C_Γ = {20 * (w1 / (1 + mu)) ** 2:.6g} N/m" in new
