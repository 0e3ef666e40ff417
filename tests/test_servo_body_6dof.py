"""Servo-constrained 6-DOF body (seed 001 eqs 9-17): closed loop vs eigenvalues, Hurwitz
conditions vs hand closed forms, exact robust boundaries vs eigenvalues, forced response."""
import casadi as ca
import numpy as np
import pytest

import cases.servo_body_6dof as case
import cases.servo_body_6dof.robust as rob
from workbench import hurwitz_minors, lienard_chipart
from workbench.mechanics import mount_matrices

NOM = {p.name: p.value for p in case.PARAMS}


def max_real(mdl, **ov):
    return float(np.max(np.linalg.eigvals(mdl.numeric(**ov)[0]).real))


@pytest.fixture(scope="module")
def mdl():
    return case.build()


def test_nominal_closed_loop_roots_are_the_six_quadratics(mdl):
    rng = np.random.default_rng(0)
    over = {g[0]: g[1] * rng.uniform(0.2, 2) for g in case.GAINS} | {g[2]: g[3] * rng.uniform(0.2, 2) for g in case.GAINS}
    ev = np.sort_complex(np.linalg.eigvals(mdl.numeric(**over)[0]))
    masses = [NOM["m"]] * 3 + [NOM["Ix"], NOM["Iy"], NOM["Iz"]]
    roots = np.concatenate([np.roots([a, over[g[0]], over[g[2]]]) for a, g in zip(masses, case.GAINS)])
    assert np.allclose(ev, np.sort_complex(roots), rtol=1e-8)
    # the derived (14) has the same roots
    loop, cancelled = case.derived_loop()
    assert cancelled == {"M": 30, "C": 30, "K": 30}
    ov = {k: v for k, v in over.items() if k in loop.params}
    ev2 = np.sort_complex(np.linalg.eigvals(loop.numeric(**ov)[0]))
    assert np.allclose(ev2, np.sort_complex(roots), rtol=1e-8)


def test_channel_hurwitz_conditions_equal_hand_closed_forms():
    for i in range(1, 7):
        ch = case.channel_model(i)
        a = ch.charpoly()
        syms = list(ch.symbols.values())
        f = ca.Function("h", syms, [hurwitz_minors(a), ca.vertcat(*[c.value for c in lienard_chipart(a)])])
        for mass, k1, k2 in [(3.0, 2.0, 5.0), (1.5, -1.0, 4.0), (7.0, 0.3, -2.0)]:
            hm, lc = (np.array(x).ravel() for x in f(mass, k1, k2))
            assert np.allclose(hm, [k1, k1 * k2])          # Delta_1 = k_i1, Delta_2 = k_i1 k_i2
            assert np.allclose(lc, [mass, k2, k1])         # a_0, a_2, Delta_1  -> eq. (17)


@pytest.mark.parametrize("i", [1, 4, 6])
def test_eq17_boundaries_agree_with_eigenvalues(mdl, i):
    g1, k1n, g2, k2n = case.GAINS[i - 1]
    eps = 1e-3
    assert max_real(mdl, **{g1: eps * k1n}) < 0 < max_real(mdl, **{g1: -eps * k1n})
    assert max_real(mdl, **{g2: eps * k2n}) < 0 <= max_real(mdl, **{g2: -eps * k2n})


def test_robust_boundary_on_nominal_k1_line_agrees_with_eigenvalues(mdl):
    """The exact crossing k_i2 from a corner's D-curve separates stable/unstable eigenvalues."""
    i = 3
    g1, k1n, g2, k2n = case.GAINS[i - 1]
    corner = {f: (0.8 if f.startswith("f_C") else 1.2) for f in case.FACTORS}
    coeff = mdl.function(mdl.charpoly(), free=list(case.FACTORS) + [g1, g2])
    P0, Q = rob._affine_parts(coeff, [corner])
    k2c = rob._k2_min_on_line(P0[0], Q[0], k1n)
    assert k2c > 0
    assert max_real(mdl, **corner, **{g2: k2c * 1.001}) < 0 < max_real(mdl, **corner, **{g2: k2c * 0.999})
    # and P0 + (k1 s + k2) Q is the characteristic polynomial there (affine split is exact)
    a = np.array(coeff(*corner.values(), k1n, k2c)).ravel()
    pred = P0[0] + k1n * np.append(Q[0], 0) + k2c * np.append(0, Q[0])
    scale = np.abs(P0[0]) + np.abs(k2c * np.append(0, Q[0])) + np.abs(k1n * np.append(Q[0], 0))
    assert np.all(np.abs(a - pred) <= 1e-9 * scale)


def test_robust_plane_corners_stable_where_claimed(mdl):
    rp = rob.robust_plane(mdl, 4, n=15, samples=4)
    K1, K2 = np.meshgrid(rp.k1, rp.k2)
    idx = np.argwhere(rp.robust_stable)
    j, k = idx[len(idx) // 2]
    pt = {"k41": K1[j, k], "k42": K2[j, k]}
    assert all(max_real(mdl, **c, **pt) < 0 for c in rob.corners()[::7])
    assert not rp.robust_stable[0].any()          # the lowest row (k42 < 0) is never robustly stable


def test_forced_response_against_direct_solve(mdl):
    Om = np.array([2 * np.pi * 12.0, 2 * np.pi * 5.0])
    plant = case.build_plant()
    body, mounts = case.nominal_body()
    mm = mount_matrices(body, mounts)
    lv = {p.name: p.value for p in case.LOADS}
    F = np.array([lv[q] * np.exp(1j * lv[f"psi{k}"]) for k, q in enumerate(("Q1", "Q2", "Q3", "M1", "M2", "M3"), 1)])
    X = case.forced_response(plant, Om)
    for j, w in enumerate(Om):
        ref = np.linalg.solve(mm.K - w ** 2 * mm.M + 1j * w * mm.C, F)
        assert np.allclose(X[:, j], ref, rtol=1e-9)
    assert np.allclose(case.forced_response(mdl, Om), 0.0)     # ff = 1: the load is cancelled
    X9 = case.forced_response(mdl, Om, ff=0.9)
    X0 = case.forced_response(mdl, Om, ff=0.0)
    assert np.allclose(X9, 0.1 * X0, rtol=1e-9)


@pytest.mark.parametrize("kw, word", [(dict(m=-1.0), "'m'"), (dict(Ix=float("nan")), "Ix"),
                                      (dict(Ixy=7.0), "inertia tensor"), (dict(Cz_2=-5.0), "Cz_2"),
                                      (dict(nope=1.0), "nope")])
def test_bad_input_raises(kw, word):
    with pytest.raises(ValueError, match=word):
        case.build(**kw)


#: softer z-mounts: the parameter change of the written report the tests below read
SOFTER = dict(Cz_1=1.0e5, Cz_2=1.1e5, Cz_3=0.9e5, Cz_4=1.05e5)


@pytest.fixture(scope="module")
def softer_run(tmp_path_factory):
    """The case quick under softer z-mounts through analyse_case, its report written once (the
    claims and the eq. (12) table are read from the same report)."""
    from workbench.report import Report
    from workbench.report.sections import analyse_case

    out = tmp_path_factory.mktemp("servo_softer")
    analysis = analyse_case(case, quick=True, overrides=SOFTER)   # the case with its sections
    rep = Report("t", out)
    analysis.report(rep)
    rep.claims(analysis.claims())
    rep.write()
    return analysis, out


@pytest.fixture(scope="module")
def quick_nominal():
    return case.analyse(quick=True)


def test_claims_follow_the_parameters(softer_run, mdl):
    """Softer z-mounts change the passive frequencies and the robust margins (with less stiffness to
    cancel, rotational channels at 8 Hz survive the box too); the eq. (17) claim is the largest real
    part, checked here by eigenvalues."""
    analysis, out = softer_run
    softer = SOFTER
    r = analysis.results
    s = analysis.summary()
    assert s["char16_matches"] is True
    assert s["unstable_corners"] == 0 and s["unstable_corners_rotations_at_8Hz"] == 0
    for k, v in s["k2_min_robust"].items():
        assert 0 < v < s["k2_nominal"][k]
    # the same 8 Hz rotational gains at the nominal mounts: some corner is unstable (eigenvalues)
    nominal = mdl
    slow = {g1: 2 * 0.7 * 2 * np.pi * 8.0 * I for (g1, _, _, _), I in zip(case.GAINS[3:], (5.2, 8.0, 10.0))}
    slow |= {g2: (2 * np.pi * 8.0) ** 2 * I for (_, _, g2, _), I in zip(case.GAINS[3:], (5.2, 8.0, 10.0))}
    assert any(nominal.spectral_abscissa(**corner, **slow) >= 0 for corner in rob.corners())
    c = {c.id: c for c in analysis.claims()}
    assert c["eq17_sufficient"].workbench < 0 and c["eq17_sufficient"].verdict == "agree"
    assert c["eq17_sufficient"].workbench >= r.model.spectral_abscissa(acc=0.0)
    assert c["eq14_decoupled"].verdict == "agree" and c["eq12_K"].verdict == "disagree"
    body, mounts = case.nominal_body(**softer)
    M, K = mount_matrices(body, mounts).M, mount_matrices(body, mounts).K
    ref = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * np.pi)
    np.testing.assert_allclose(r.passive_hz, ref, rtol=1e-9)
    assert (out / "robust_maps.png").exists() and "Seed claims" in (out / "report.md").read_text()
    # the card: four statements computed from these results (the mounts changed, the gains did not)
    card = s["card"]
    assert list(card) == ["hurwitz_determinants", "k1_region", "gain_region", "saturated_mpc"]
    assert card["hurwitz_determinants"].startswith("12 Hurwitz determinants of the six channel factors")
    assert "degree-12" in card["hurwitz_determinants"]
    assert card["k1_region"].count("* = 0 (complex") == 6 and "k_11* = 0 (complex" in card["k1_region"]
    assert f"{r.maps[1].x.size} x {r.maps[1].y.size} points" in card["gain_region"]
    sat = analysis.sections["saturation"].summary()["mpc"]
    assert "limits_N = [100, 100, 100, 100]" in card["saturated_mpc"]
    assert f"{sat['mpc_steps']} MPC steps, {sat['failed_steps']} failed" in card["saturated_mpc"]


def test_eq12_printed_against_derived_element_by_element(quick_nominal):
    """The printed eq. (12) evaluated at the case's body and mounts differs from the energy's matrices in
    exactly the entries the report's table explains; its rows 1-3 (printed right) equal the derived
    ones, a check of the encoding of the printed formulas; the claim counts the entries so found."""
    body, mounts = case.nominal_body()
    mats = mount_matrices(body, mounts)
    Mp, Kp = case.printed_eq12(body, mounts)
    np.testing.assert_allclose(Kp[:3], mats.K[:3], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(Mp[:3], mats.M[:3], rtol=1e-12)
    differing = case.eq12_differences(body, mounts)
    explained = [row[0] for row in case.printed_eq12_differences() if row[0] != "all"]
    assert differing == explained
    r = quick_nominal
    c = {c.id: c for c in case.claims(r)}
    assert c["eq12_K"].workbench == len(differing) == 11 and c["eq12_K"].verdict == "disagree"
    assert c["eq8_degree"].workbench == 12 and c["eq8_degree"].verdict == "agree"
    assert c["eq8_positive"].verdict == "agree"
    a = r.loop.charpoly_at()
    assert np.all(a > 0) and a.size == 13


def test_eq12_table_of_the_written_report_is_typeset(softer_run):
    """The eq. (12) table of report.html (the report written under softer z-mounts): every term a
    MathML formula, no LaTeX command left in the text outside the formulas; the Markdown keeps the
    terms as $...$ formulas."""
    import re

    _, out = softer_run
    html = (out / "report.html").read_text(encoding="utf-8")
    (table,) = [t for t in re.findall(r"<table>.*?</table>", html, re.S) if "printed eq. (12) differs" in t]
    rows = re.findall(r"<tr>(.*?)</tr>", table.split("<tbody>", 1)[1], re.S)
    assert len(rows) >= 3
    outside = re.sub(r"<math\b.*?</math>", "", table, flags=re.S)
    assert not re.search(r"\\[A-Za-z,]", outside), re.findall(r".{30}\\[A-Za-z,].{30}", outside)[:3]
    assert "$" not in outside
    # C_{x,i}: the x axis of mount i, not the letters of xi (which the browser check reads as a split Greek name)
    assert not re.search(r"<mrow><mi>x</mi><mi>i</mi></mrow>", table)
    for row in rows:
        cells = re.findall(r"<td>(.*?)</td>", row, re.S)
        if cells[0] != "all":                       # a printed or derived term in each of these rows
            assert "<math" in cells[1] + cells[2], cells
    md = (out / "report.md").read_text(encoding="utf-8")
    assert r"$-\sum_i C_{y,i} z_i$" in md
