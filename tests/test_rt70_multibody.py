"""RT-70 seven-body model (cases/_rt70, cases/rt70_telescope.py; seed 002 eqs 2-9) against the reduced model."""
import numpy as np
import pytest
import scipy.linalg as sla

from cases import _rt70 as rt
from cases import rt70_telescope as tel
from workbench import multibody as mb
from workbench import fe_reduced as red
from workbench.params import ParameterError


@pytest.fixture(scope="module")
def full():
    return rt.build(friction=False)


def test_azimuth_subspace_reproduces_reduced_spectrum(full):
    lin, modes, coupling = rt.azimuth_subspace_spectrum(full)
    ref = red.generalized_spectrum(rt.XI_R_PRINTED_TECH * rt.G_N, rt.P_R_PRINTED_TECH * rt.G_N)
    assert coupling < 1e-12
    assert np.allclose(modes.frequencies_hz, ref.frequencies_hz, rtol=1e-9, atol=1e-6)
    # the seven azimuth frequencies are eigenfrequencies of the whole 42-DOF linearisation
    f_all = lin.modes().frequencies_hz
    for f in ref.frequencies_hz[1:]:
        assert np.min(np.abs(f_all - f)) < 1e-8 * f


def test_azimuth_only_mobility_with_implied_inertias():
    plant = rt.build(mobility="azimuth", inertias="implied", friction=False, wind=False)
    assert plant.n == 7
    lin = mb.linearise(plant, rt.pointing_configuration(plant))
    rm = rt.reduced_model()
    ref = red.generalized_spectrum(rm.Xi_printed, rm.P_implied)
    assert np.allclose(lin.modes().frequencies_hz, ref.frequencies_hz, rtol=1e-9, atol=1e-6)


def test_full_model_mass_matrix_and_energy_identity(full):
    chk = tel.mass_matrix_checks(full, tel.random_configurations(4, full.n, seed=7))
    assert chk["asymmetry"] < 1e-12
    assert chk["min_eig_ratio"] > 0
    assert chk["kinetic_energy_rel_error"] < 1e-12


def test_vector_form_of_the_rhs_is_the_matrix_form(full):
    """B q' as products of vectors and the symmetric A (LDL^T) against eq. 9 with B formed as a matrix."""
    rng = np.random.default_rng(5)
    q0 = rt.pointing_configuration(full)
    fm, fv = full.rhs_function(), full.rhs_function(form="vector")
    for _ in range(4):
        x = np.concatenate([q0 + rng.normal(scale=1e-2, size=full.n), rng.normal(scale=0.1, size=full.n)])
        u = rng.normal(scale=1e5, size=full.n_inputs)
        ref, got = np.array(fm(x, u)).ravel(), np.array(fv(x, u)).ravel()
        assert np.abs(got - ref).max() < 1e-11 * np.abs(ref).max()
        assert not np.array_equal(got, ref)                  # a second route, not the same evaluation
    with pytest.raises(ValueError, match="form"):
        full.rhs_function(form="tensor")


def test_azimuth_torque_enters_alpha1_only_at_rest(full):
    s = full.system
    lin = mb.linearise(full, rt.pointing_configuration(full))
    b = lin.Bu[:, full.input_names.index("M_Dv1")]
    e = np.zeros(s.n)
    e[s.index("alpha1")] = 1.0
    assert np.allclose(b, e)
    bF = lin.Bu[:, full.input_names.index("F_Dv2")]     # drive with reaction: pair 3 only
    assert np.flatnonzero(np.abs(bF) > 1e-12).tolist() == [s.index("y3")]


def test_build_errors():
    with pytest.raises(ParameterError, match="drive"):
        rt.build(drive="hydraulic")
    with pytest.raises(ParameterError, match="unknown parameter"):
        rt.build(no_such_param=1.0)
    with pytest.raises(ParameterError, match="m_main_dish"):
        rt.build(m_main_dish=-1.0)
    with pytest.raises(ParameterError, match="inertias"):
        rt.bodies(inertias="guessed")


# ---------------------------------------------------------------- claims through analyse()
@pytest.fixture(scope="module")
def nominal():
    return tel.analyse(quick=True)


@pytest.fixture(scope="module")
def changed():
    # mode 2 of Omega_r at -70 instead of -62 1/s^2; the base twice as heavy in azimuth
    return tel.analyse(quick=True, omega2_2=-70.0, P_base=2 * rt.P_R_PRINTED_TECH[1] * rt.G_N)


def _claims(r):
    return {c.id: c for c in tel.claims(r)}


def test_summary_keys_and_claims_are_data(nominal):
    s = nominal.summary()
    for k in ("natural_frequencies_hz", "printed_frequencies_hz", "generalized_frequencies_hz",
              "generalized_frequencies_implied_hz", "stiffness_matrix", "stiffness_max_rel_error",
              "stiffness_max_error_rel_to_max", "symmetric", "asymmetry", "implied_inertias", "printed_inertias",
              "h_reconstructed", "h_mass_orthogonality_implied", "multibody"):
        assert k in s
    cl = tel.claims(nominal)
    assert len({c.id for c in cl}) == len(cl) == 14
    for c in cl:
        if c.comparison == "rtol":
            assert (c.verdict == "agree") == (abs(c.workbench / c.paper - 1) <= c.tolerance)


def test_f_from_omega_claim_follows_omega_r(nominal, changed):
    c0, c1 = _claims(nominal)["f_from_Omega"], _claims(changed)["f_from_Omega"]
    assert c0.verdict == "agree" and c0.paper == pytest.approx(1.2512)
    assert c0.workbench == pytest.approx(np.sqrt(62.0) / (2 * np.pi), rel=1e-12)       # closed form
    assert c1.verdict == "disagree" and c1.paper == c0.paper
    assert c1.workbench == pytest.approx(np.sqrt(70.0) / (2 * np.pi), rel=1e-12)


def test_seven_body_spectrum_claim_follows_the_inertias(nominal, changed):
    c0, c1 = _claims(nominal)["seven_body_spectrum"], _claims(changed)["seven_body_spectrum"]
    assert c0.verdict == c1.verdict == "agree"
    P = rt.P_R_PRINTED_TECH * rt.G_N
    P[1] *= 2
    w2 = sla.eigh(-rt.XI_R_PRINTED_TECH * rt.G_N, np.diag(P), eigvals_only=True)        # independent route
    f = np.sqrt(np.clip(np.sort(w2), 0, None)) / (2 * np.pi)
    assert np.allclose(changed.az_f[1:], f[1:], rtol=1e-9)
    assert np.min(np.abs(f - c1.workbench)) < 1e-9 * c1.workbench
    assert abs(c1.workbench - c0.workbench) > 1e-3


def test_xi_table_claim_with_the_implied_inertias():
    rm = rt.reduced_model()
    over = {"P_main_dish_base": rm.P_implied[2], "P_counterbalance": rm.P_implied[6]}
    r = rt.reduced_model(**over)
    H, om = rm.H, rm.omega
    P = rm.P.copy()
    P[2], P[6] = rm.P_implied[2], rm.P_implied[6]
    assert np.allclose(r.Xi, np.diag(P) @ H @ np.diag(om) @ np.linalg.inv(H), rtol=1e-12,
                       atol=1e-12 * np.abs(r.Xi).max())
    # rows 3 and 7 (the worst today) now agree with the printed table; the worst error drops below 10 %
    assert rm.worst_entry[0] in (2, 6) and rm.max_rel_error > 0.3
    assert r.max_rel_error < 0.1 and r.worst_entry[0] not in (2, 6)
