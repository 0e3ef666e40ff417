"""RT-70 pointing case (cases/rt70_pointing/; seed 002 secs 1, 4): reduction within the
balanced-truncation bounds, Kalman covariance convergence, sidereal tracking error -> 0,
stationary RMS against Lyapunov and the gust lines, steady tracking on the nonlinear model,
claims through analyse() with changed parameters, bad input."""
import numpy as np
import pytest
import scipy.integrate as si
import scipy.linalg as sla

from cases import rt70_pointing as pt
from workbench.analysis import davenport_gust, davenport_psd
from workbench.params import ParameterError


@pytest.fixture(scope="module")
def quick():
    return pt.analyse(quick=True)


@pytest.fixture(scope="module")
def plant(quick):
    return quick.plant


def _claims(r):
    return {c.id: c for c in pt.claims(r)}


def test_reduced_design_model_within_balanced_truncation_bounds(plant):
    for e in pt.truncation_errors(plant, orders=(0, 4, 8, 10), w=np.geomspace(0.05, 2000.0, 1500)):
        assert e["within_bound"], e
        assert e["hinf_error"] >= 0.99 * e["lower_bound"]        # no truncation beats sigma_{r+1}
    hsv = plant.balanced(None).hsv
    assert np.sum(hsv > 1e-9 * hsv[0]) == 14                     # 7 azimuth modes (6 structural + gear)


def test_elevation_drive_and_horizontal_wind_do_not_reach_the_pointing_azimuth(plant):
    assert plant.coupling_elevation < 1e-12


def test_closed_loop_is_the_separation_of_regulator_and_estimator(quick, plant):
    """Poles of the full loop = poles of (A - B K) on the reduced model's image and of the
    estimator error only when the model is exact: check the order-14 (minimal) design."""
    c = quick.ctrls[14]
    Acl, _, _ = c.closed_loop(plant)
    # the loop from observer_closed_loop, assembled by hand: [[A, -B0 Kz], [L C0, Az - Bz Kz - L Cz]]
    S = plant.scaled()
    ref = np.block([[S.A, -S.B[:, :1] @ c.Kz], [c.L @ S.C[:1], c.Az - c.Bz @ c.Kz - c.L @ c.Cz]])
    assert np.allclose(Acl, ref)
    assert quick.stable[14] and quick.max_re[14] == pytest.approx(np.linalg.eigvals(ref).real.max(), rel=1e-9)


def test_kalman_covariance_converges_riccati_ode_and_monte_carlo(plant):
    c = pt.design(plant, 2)
    A, G, C = c.Az, c.Gz, c.Cz
    Qn, Rn, P = c.Qn, c.Rn, c.P
    n = A.shape[0]

    def ric(t, p):   # route 1: the Riccati differential equation from P(0) = 0 converges to the ARE solution
        Pm = p.reshape(n, n)
        return (A @ Pm + Pm @ A.T + G @ Qn @ G.T - Pm @ C.T @ np.linalg.solve(Rn, C @ Pm)).ravel()

    slowest = -np.max(np.linalg.eigvals(A - c.L @ C).real)
    sol = si.solve_ivp(ric, (0.0, 15.0 / slowest), np.zeros(n * n), method="LSODA", rtol=1e-9, atol=1e-14)
    assert np.abs(sol.y[:, -1].reshape(n, n) - P).max() < 1e-4 * np.abs(P).max()
    # route 2: simulated error covariance of e' = (A - L C) e + G w - L v (exact discretisation)
    L = c.L
    F = A - L @ C
    Wn = G @ Qn @ G.T + L @ Rn @ L.T
    h = 2e-3
    M = sla.expm(np.block([[-F, Wn], [np.zeros((n, n)), F.T]]) * h)      # Van Loan
    Phi = M[n:, n:].T
    Qd = Phi @ M[:n, n:]
    Lq = np.linalg.cholesky(0.5 * (Qd + Qd.T) + 1e-30 * np.eye(n))
    rng = np.random.default_rng(0)
    e = np.zeros((n, 4000))
    for _ in range(int(8.0 / slowest / h)):                  # >> the slowest error pole
        e = Phi @ e + Lq @ rng.standard_normal(e.shape)
    cd = np.hstack([c.Cdish, [[0.0]]])
    assert float(np.var(cd @ e)) == pytest.approx(float((cd @ P @ cd.T)[0, 0]), rel=0.08)
    assert np.max(np.linalg.eigvals(F).real) < 0


@pytest.mark.parametrize("r", [0, 6, 14])
def test_linear_sidereal_tracking_error_goes_to_zero(plant, r):
    c = pt.design(plant, r)
    assert c.max_real_pole(plant) < 0
    t, err = pt.tracking_error_linear(plant, c, t_end=40.0, points=81)
    assert np.abs(err).max() > 1e-2                        # started at rest: a real transient
    assert abs(err[-1]) < 1e-4 and abs(err[-1]) < 1e-3 * np.abs(err).max()


def test_gust_of_the_case_is_the_library_davenport_gust(plant):
    v = plant.values
    t = np.arange(0.0, 3.0, 1e-3)
    u = pt.gust_speed(t, v, seed=3)
    ref = davenport_gust(t, v["wind_speed"], v["surface_drag"], v["gust_f_min"], v["gust_f_max"], seed=3).u
    assert np.array_equal(u, ref)
    assert pt.gust_speed(t, v, seed=3) is u                   # remembered: the preload and the runs share it


def test_nonlinear_steady_tracking_without_wind(plant):
    c = pt.design(plant, 2)
    run = pt.simulate(plant, c, wind=False, noise=False, duration=0.4)
    run.settle = 0.0
    assert run.peak() < 0.05                                # arcsec, with friction and backlash
    assert np.all(np.abs(run.gear_gap) > 0.5 * 10.0 / 2)     # gear stays on its driving flank


def test_measurement_noise_intensity_set_by_encoder_period_not_dt(plant):
    c = pt.design(plant, 2)
    v = plant.values
    assert c.Rn[0, 0] == pytest.approx((v["encoder_noise"] / pt.ARCSEC) ** 2 * v["encoder_sample_period"], rel=1e-12)
    c2 = pt.design(pt.build(dt=5e-4), 2)
    assert c2.Rn[0, 0] == pytest.approx(c.Rn[0, 0], rel=1e-12)
    assert np.abs(c2.L - c.L).max() < 1e-9 * np.abs(c.L).max()
    c3 = pt.design(pt.build(encoder_sample_period=4e-3), 2)
    assert c3.Rn[0, 0] == pytest.approx(4 * c.Rn[0, 0], rel=1e-12)


def test_noise_robustness_recommended_order_and_low_order_fragility(quick, plant):
    assert all(val < 0 for val in quick.robust[14].values())
    # with half the encoder noise (R_n / 4) the lowest order loses stability: a plant REBUILT with that
    # noise (independent of the in-place redesign) has the same unstable pole
    P_half = pt.build(encoder_noise=0.5 * plant.values["encoder_noise"])
    ev = np.linalg.eigvals(pt.design(P_half, 0).closed_loop(P_half)[0])
    assert ev.real.max() > 0
    assert quick.robust[0][0.5] == pytest.approx(ev.real.max(), rel=1e-6)


def test_stationary_rms_against_lyapunov_and_gust_lines(plant):
    c = pt.design(plant, 2)
    st = pt.pointing_rms(plant, c)
    v = plant.values
    Acl, _, Bw = c.closed_loop(plant)
    S = plant.scaled()
    n, nx = Acl.shape[0], S.A.shape[0]
    cd = np.zeros(n)
    cd[:nx] = S.C[1]
    # encoder noise (white, two-sided intensity R_n) enters the estimator through L: Lyapunov by hand
    Bv = np.zeros((n, 1))
    Bv[nx:, 0] = c.L[:, 0]
    X = sla.solve_continuous_lyapunov(Acl, -Bv @ c.Rn @ Bv.T)
    assert st["noise"] == pytest.approx(np.sqrt(cd @ X @ cd), rel=1e-6)
    # wind: variance of the linear response to the synthesised gust lines, H by a direct solve
    g = davenport_gust(np.zeros(1), v["wind_speed"], v["surface_drag"], v["gust_f_min"], v["gust_f_max"])
    Mz, _ = plant.gust_torque_gain()
    b = Bw[:, 0] * Mz / 1e6
    H = np.array([cd @ np.linalg.solve(2j * np.pi * fk * np.eye(n) - Acl, b) for fk in g.f])
    assert st["wind"] == pytest.approx(np.sqrt(np.sum(np.abs(H) ** 2 * g.S * g.df)), rel=0.02)
    assert st["total"] == pytest.approx(np.hypot(st["wind"], st["noise"]), rel=1e-12)


def test_preloaded_nonlinear_run_continues_the_linear_closed_loop(plant):
    """Without friction, backlash and noise the nonlinear run started from the linear preload
    follows the linear closed loop (exact discretisation, same gust) from t = 0 on."""
    c = pt.design(plant, 2)
    v = plant.values
    seed = pt.SEEDS[0]                        # the module study's gust: its 30 s preload is synthesised once
    run = pt.simulate(plant, c, friction=False, backlash=False, noise=False, duration=0.5, seed=seed)
    Acl, _, Bw = c.closed_loop(plant)
    Mz, _ = plant.gust_torque_gain()
    n = Acl.shape[0]
    E = sla.expm(np.block([[Acl, Bw * Mz / 1e6], [np.zeros((1, n + 1))]]) * v["dt"])
    S = plant.scaled()
    cd = np.zeros(n)
    cd[:S.A.shape[0]] = S.C[1]
    x = pt.linear_preload(plant, c, seed)
    e = [cd @ x]
    for uk in pt.gust_speed(run.t[:-1], v, seed=seed):
        x = E[:n, :n] @ x + E[:n, n] * uk
        e.append(cd @ x)
    e = np.array(e)
    assert np.abs(e).max() > 1.0                               # arcsec: a loaded start, not at rest
    assert np.abs(run.dish_error - e).max() < 2e-3 * np.abs(e).max()


def test_no_wind_with_encoder_noise_recommended_order_has_no_backlash_limit_cycle(quick, plant):
    run14, run0 = quick.calm[14], quick.calm[0]
    half = plant.rt_values["backlash_gap"] / pt.ARCSEC / 2
    lo, hi = run14.gap_range()
    assert not run14.rattles and lo > 0.5 * half               # stays on its driving flank
    assert run0.rattles and run0.gap_range()[0] < -half        # the detector sees the other order's cycle
    assert run0.torque_std() > 5 * run14.torque_std()
    assert run14.peak() < 1.0                                   # arcsec
    assert quick.recommended == 14 and quick.limit_cycle_orders == [quick.ctrls[0].n_estimator]


def test_claims_are_data_and_summary_keys(quick):
    cl = pt.claims(quick)
    assert [c.id for c in cl] == ["pointing_accuracy", "accuracy_required", "order_compromise",
                                  "backlash_limit_cycle", "sidereal_tracking", "pointing_angles",
                                  "balanced_truncation_bounds"]
    c = _claims(quick)
    assert c["pointing_accuracy"].paper == 4.0 and c["pointing_accuracy"].verdict == "disagree"
    assert c["pointing_accuracy"].workbench == pytest.approx(quick.psd[0]["total"])   # r = 0 is the best
    assert c["accuracy_required"].verdict == "agree"
    assert c["accuracy_required"].workbench == pytest.approx(quick.calm[14].peak())
    assert c["sidereal_tracking"].verdict == "agree" and c["balanced_truncation_bounds"].verdict == "agree"
    s = quick.summary()
    for k in ("pointing_error_arcsec", "recommended_order", "limit_cycle_orders_no_wind", "hankel_singular_values",
              "hankel_singular_values_units", "truncation", "modal_ranking_hz", "closed_loop_stable",
              "linear_tracking_error_end_arcsec", "elevation_coupling", "claim_arcsec", "seconds"):
        assert k in s
    assert s["claim_arcsec"] == c["pointing_accuracy"].paper


def test_pointing_accuracy_claim_follows_the_wind_speed(quick):
    """At 3 m/s mean wind the stationary RMS drops below the paper's 4 arcsec: the verdict turns."""
    r = pt.analyse(quick=True, wind_speed=3.0, duration=0.3, settle=0.1, preload=1.0)
    c0, c1 = _claims(quick)["pointing_accuracy"], _claims(r)["pointing_accuracy"]
    assert c0.verdict == "disagree" and c1.verdict == "agree"
    assert c1.workbench < 0.25 * c0.workbench
    # independent route: the response at the gust lines by direct solves, Davenport's closed-form band variance
    P = r.plant
    k = min((q for q in r.psd if r.psd[q]), key=lambda q: r.psd[q]["total"])
    v = P.values
    Acl, _, Bw = r.ctrls[k].closed_loop(P)
    n, nx = Acl.shape[0], P.A.shape[0]
    cd = np.zeros(n)
    cd[:nx] = P.scaled().C[1]
    f = np.geomspace(v["gust_f_min"], v["gust_f_max"], 1500)
    b = Bw[:, 0] * P.gust_torque_gain()[0] / 1e6
    H2 = np.array([abs(cd @ np.linalg.solve(2j * np.pi * fk * np.eye(n) - Acl, b)) ** 2 for fk in f])
    wind = np.sqrt(np.trapezoid(H2 * davenport_psd(f, 3.0, v["surface_drag"]), f))
    assert r.psd[k]["wind"] == pytest.approx(wind, rel=0.01)
    assert c1.workbench == pytest.approx(np.hypot(wind, r.psd[k]["noise"]), rel=0.01)


def test_bad_input():
    with pytest.raises(ParameterError):
        pt.build(no_such_parameter=1.0)
    with pytest.raises(ParameterError):
        pt.build(wind_speed=-3.0)
    with pytest.raises(ParameterError, match="encoder_sample_period"):
        pt.build(encoder_sample_period=0.0)


def test_set_names_every_parameter_of_the_case_and_the_structure():
    from workbench.report import validate_overrides

    validate_overrides(pt, {"wind_speed": 3.0, "m_main_dish": 1.2e5, "encoder_noise": 1e-6})   # own and structure
    with pytest.raises(ParameterError, match="zeta_pair"):
        validate_overrides(pt, {"zeta_pair": 0.1})           # set through zeta_structure here
    with pytest.raises(ParameterError):
        validate_overrides(pt, {"wind_speed": -1.0})


def test_blocked_preload_is_the_step_by_step_recursion():
    from cases.rt70_pointing._nonlinear import _zoh_final_state

    rng = np.random.default_rng(3)
    n = 12
    A = rng.normal(size=(n, n)) - 4 * np.eye(n)                # a stable continuous system
    E = sla.expm(np.block([[A, rng.normal(size=(n, 1))], [np.zeros((1, n + 1))]]) * 0.01)
    Phi, Gam = E[:n, :n], E[:n, n]
    for M, block in ((1234, 100), (500, 500), (7, 500), (1, 3)):
        u = rng.normal(size=M)
        x = np.zeros(n)
        for uk in u:
            x = Phi @ x + Gam * uk
        assert np.allclose(_zoh_final_state(Phi, Gam, u, block), x, rtol=1e-11, atol=1e-13 * np.abs(x).max())
