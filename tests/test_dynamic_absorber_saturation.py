"""Servo-force-limit section of the dynamic absorber, each number against an independent route:

* the law (25) solved for R against the case's closed-loop Model (which solves the implicit law
  through its mass matrix (1 - g) m_G);
* the sampled loop's harmonic steady state (phasor algebra) against the simulation;
* the MPC with the limit far away against the discrete LQR of its weights from scipy's DARE;
* the force bound held by the MPC and the clipped law; R_max under --set moves the numbers;
* the study's summary and claims, also at g = 1 (the paper's law: no clipped law, the rest runs).
"""
import types

import numpy as np
import pytest
import scipy.linalg as sla

from cases import dynamic_absorber as da
from cases.dynamic_absorber import saturation as S
from workbench.control import LinearLaw, simulate
from workbench.params import ParameterError
from workbench.report import Report
from workbench.report.runner import validate_overrides

SET = {q.name: q.value for q in S.SETTINGS}
TS, SUB = SET["Ts"], int(SET["substeps"])


@pytest.fixture(scope="module")
def case():
    r = da.analyse()
    return r, S.make_plant(r.model), np.sqrt(r.values["C1"] / r.values["m"])


@pytest.fixture(scope="module")
def study(case):
    return S.study(case[0], {}, quick=True)


def test_solved_law_closes_the_case_model(case):
    r, p, _ = case
    law = S.clipped_law(r.values, p.states, 50.0)
    A, B, _, _ = r.model.numeric()
    np.testing.assert_allclose(p.A - p.B_u @ law.K, A, rtol=1e-10, atol=1e-8)
    np.testing.assert_allclose(p.B_w[:, 0] - p.B_u[:, 0] * law.feedforward[0, 0], B[:, 0], rtol=1e-10, atol=1e-12)
    assert S.clipped_law({**r.values, "g": 1.0}, p.states, 50.0) is None


def test_law_fixed_point_is_the_clip():
    """R = clip(g (R - h) + r0) has the unique fixed point clip(R_u) for g < 1 (brute force)."""
    g, Rm = 0.95, 50.0
    for h, r0 in ((10.0, 3.0), (-200.0, 40.0), (500.0, -2.0)):
        Ru = (r0 - g * h) / (1 - g)
        grid = np.linspace(-Rm, Rm, 2000001)
        res = np.abs(np.clip(g * (grid - h) + r0, -Rm, Rm) - grid)
        assert grid[np.argmin(res)] == pytest.approx(np.clip(Ru, -Rm, Rm), abs=1e-3)


def test_sampled_harmonic_steady_state_is_the_simulation(case):
    """Started at the phasor's state the unclipped sampled law's loop stays on x_k = Re(X e^{j w k Ts})
    at every sample (time stepping against linear algebra)."""
    r, p, w = case
    law = S.clipped_law(r.values, p.states, 1e9, Ts=TS)
    X, U = law.harmonic(p, [-1j * 10.0], w, TS, SUB)
    sim = simulate(p, law, lambda t: 10.0 * np.sin(w * t), 0.4, x0=X.real, substeps=SUB)
    k = np.arange(0, sim.t.size, SUB)
    want = np.real(np.outer(np.exp(1j * w * sim.t[k]), X))
    assert np.max(np.abs(sim.X[k] - want)) <= 1e-9 * np.max(np.abs(want))
    np.testing.assert_allclose(sim["R"][k[:-1]], np.real(U[0] * np.exp(1j * w * sim.t[k[:-1]])), rtol=0,
                               atol=1e-9 * abs(U[0]))


def test_mpc_with_the_limit_far_away_is_scipys_dlqr(case):
    """The MPC's weights (C1 xi / R_max)^2 + rho (R / R_max)^2 on the ZOH model, solved by scipy."""
    r, p, w = case
    far = S.make_mpc(p, 50.0, preview=False, far=True)
    d = p.c2d(TS)
    Ad, Bd = d.A, d.B[:, :1]
    c = p.signal("F_t").c[None, :]
    Q, R = c.T @ c / 50.0 ** 2, np.array([[SET["rho"] / 50.0 ** 2]])
    P = sla.solve_discrete_are(Ad, Bd, Q, R)
    K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    x0 = S.steady_state(p, None, 300.0, w, TS, SUB)
    r_m = simulate(p, far, None, 0.3, x0=x0, substeps=SUB)
    r_l = simulate(p, LinearLaw(K), None, 0.3, Ts=TS, x0=x0, substeps=SUB)
    assert r_l.max("R") > 50.0                           # the real limit would bind
    assert np.max(np.abs(r_m["F_t"] - r_l["F_t"])) <= 1e-7 * r_l.max("F_t")
    assert r_m.failed_steps == 0


def test_the_force_limit_holds_and_moves_the_numbers(case, study):
    """R_max = 50 N and 80 N: the MPC's and the clipped law's force never exceed it, reach it
    under a saturating load, and the closed-form onset scales with it."""
    r, p, w = case
    law = S.clipped_law(r.values, p.states, 50.0, Ts=TS)
    onset = S.linear_region_amplitude(p, law, 50.0, w, TS, SUB)
    assert S.linear_region_amplitude(p, law, 100.0, w, TS, SUB) == pytest.approx(2 * onset, rel=1e-12)
    out = {}
    for R_max in (50.0, 80.0):
        ctrl = {"clipped_linear": S.clipped_law(r.values, p.states, R_max, Ts=TS), "mpc": S.make_mpc(p, R_max)}
        for k, c in ctrl.items():
            sim = simulate(p, c, lambda t: 300.0 * np.sin(w * t), 0.4, substeps=SUB)
            assert sim.max("R") <= R_max * (1 + 1e-12)
            assert sim.max("R") >= R_max * (1 - 1e-6)
            out[k, R_max] = sim.rms("F_t", 0.2)
    assert out["mpc", 80.0] < out["mpc", 50.0] and out["clipped_linear", 80.0] < out["clipped_linear", 50.0]
    assert study.linear_region == pytest.approx(onset, rel=1e-12)


def test_R_max_is_a_parameter_of_the_case():
    validate_overrides(da, {"R_max": 30.0})
    with pytest.raises(ParameterError):
        validate_overrides(da, {"R_max": -1.0})
    assert da.build(R_max=30.0).values()["R_max"] == 30.0


def test_study_summary_and_claims(study):
    s = study.summary()["mpc"]
    assert {"transmitted_rms", "response_rms", "step_ms_median", "step_ms_p99", "failed_steps",
            "constraint_violation_max"} <= set(s)
    assert set(s["transmitted_rms"]) == set(s["response_rms"]) == {"passive", "clipped_linear", "mpc"}
    assert s["failed_steps"] == 0 and s["constraint_violation_max"] <= 1e-9
    assert s["R_max"] == 50.0 and s["horizon"] == SET["N_mpc"]
    j = int(np.flatnonzero(study.amplitudes > study.linear_region)[0])       # the headline: above the onset
    assert s["transmitted_rms"]["mpc"] == study.rms["mpc"][j] < s["transmitted_rms"]["clipped_linear"]
    ids = {c.id: c for c in study.claims()}
    assert ids["mpc_rms_le_clipped"].verdict == "agree" and ids["mpc_equals_lqr"].verdict == "agree"
    assert study.far_error <= 1e-9


def test_at_g_1_the_study_runs_without_the_clipped_law(case, tmp_path):
    """The paper's own law (g = 1) has no explicit force to clip: the passive absorber and the MPC
    are computed, the clipped law's entries are None and the report's text says why (laid out
    without saving its figures: only the words are read)."""
    from _stale import TextReport

    r = case[0]
    st = S.study(types.SimpleNamespace(model=r.model, values={**r.values, "g": 1.0}), {}, quick=True)
    s = st.summary()["mpc"]
    assert s["transmitted_rms"]["clipped_linear"] is None and s["transmitted_rms"]["mpc"] > 0
    assert st.controllers == ("passive", "mpc")
    ids = {c.id: c for c in st.claims()}
    assert ids["mpc_rms_le_clipped"].comparison == "reading" and "g = 1" in ids["mpc_rms_le_clipped"].reading

    rep = TextReport("t", tmp_path)
    st.report(rep)
    md = rep.markdown()
    assert "Not computed at g = 1" in md and "rms C1 ξ, clipped_linear" not in md and "rms C1 ξ, mpc" in md


def test_the_written_report_says_where_each_onset_is_or_what_happened(study, tmp_path):
    """The section's text in the written report: the onsets the study found, in N, and for an
    onset not met on the grid what the runs showed instead; no empty or None value."""
    import re

    from workbench.report.writer import text_problems

    rep = Report("t", tmp_path)
    study.report(rep)
    rep.write()
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    (line,) = [ln for ln in md.splitlines() if ln.startswith("The clipped law saturates from Q0 = ")]
    assert text_problems(line) == [] and "None" not in line
    assert f"from Q0 = {study.linear_region:.4g} N" in line
    top = f"up to Q0 = {float(np.max(study.amplitudes)):g} N"
    for name, amp in (("clipped law", study.instability_amplitude), ("MPC", study.mpc_unstable_amplitude)):
        decayed = [j for j in range(study.amplitudes.size) if study.decay[
            "clipped_linear" if name == "clipped law" else "mpc"][j] < S._DECAY_OK]
        if amp is None:     # every run of the grid decayed: said so, with the grid's top amplitude
            assert len(decayed) == study.amplitudes.size
            assert f"none for the {name} (its free motion decays after every run of the grid, {top})" in line
        else:
            assert f"the {name} from Q0 = {amp:g} N" in line
    if study.linear_limit_amplitude is None:
        assert re.search(r"\|R\| stays below the limit in steady state at every grid amplitude", line)
    else:
        assert f"at the limit in steady state is Q0 = {study.linear_limit_amplitude:g} N" in line
