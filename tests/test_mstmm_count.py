"""The Wittrick-Williams count (workbench/mstmm/count.py) and its use in solve_frequencies.

Every check is against an independent route: the beam's exact dynamic stiffness against
the dynamic condensation of a fine frame-element mesh (fem.beam_element) and against the
transfer matrix of Beam.transfer_at (Krylov functions, seed 000 eqs 2-4); the clamped count
against brute-force roots of cos x cosh x = 1 and n pi; the structure's count against the
eigenvalues of finite-element models (fe_model, converging from above), of M and K built
here by hand, and closed forms sqrt(k/m)."""
import math
import warnings

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spl
from scipy import optimize

import workbench.mstmm.count as C
import workbench.mstmm.frequencies as F
from workbench.params import ParameterError
from workbench.mstmm import (Absorber, Beam, Chain, Feedback, Hinge, Point, RigidBodyElement, SpringDamper,
                             SpringSet, Tree, beam_element, fe_model, solve_frequencies)
from workbench.mstmm.count import (DynamicStiffness, beam_dynamic_stiffness, clamped_beam_count,
                                   dynamic_stiffness, mode_count, unsupported)

L, EA, EIY, EIZ, GJ, M, RJ = 1.0, 2e8, 3e5, 1.5e5, 1e5, 10.0, 0.02
TWO_PI = 2 * np.pi


# --------------------------------------------------------------------------- independent routes
def _fe_condensed(beam: Beam, w: float, n: int) -> np.ndarray:
    """K - w^2 M of ``n`` frame elements (fem.beam_element, consistent mass), the interior
    nodes condensed out: D = Dbb - Dbi Dii^-1 Dib on the 12 end DOFs (sparse LU)."""
    Ke, Me = beam_element(beam, beam.length / n)
    De = Ke - w * w * Me
    N = 6 * (n + 1)
    r, c = (a.ravel() for a in np.meshgrid(np.arange(12), np.arange(12), indexing="ij"))
    rows = np.concatenate([6 * i + r for i in range(n)])
    cols = np.concatenate([6 * i + c for i in range(n)])
    D = sp.csr_matrix((np.tile(De[r, c], n), (rows, cols)), shape=(N, N))
    b, i = np.r_[0:6, N - 6:N], np.r_[6:N - 6]
    Dbb, Dbi = D[b][:, b].toarray(), D[b][:, i]
    Dib, Dii = D[i][:, b].toarray(), D[i][:, i].tocsc()
    return Dbb - Dbi @ spl.splu(Dii).solve(Dib)


def _transfer_stiffness(beam: Beam, w: float) -> np.ndarray:
    """Dynamic stiffness from the transfer matrix Z_O = U Z_I of Beam.transfer_at (state:
    6 displacements d, then [M; Q]: what the downstream part exerts on the upstream one).
    The end loads on the beam (DOF order force, moment) are F_I = -P f_I, F_O = P f_O with
    P swapping [M; Q] to [Q; M]; d_O = Udd d_I + Udf f_I, f_O = Ufd d_I + Uff f_I solved for
    the loads."""
    U = beam.transfer_at(w, beam.length)[0]
    Udd, Udf, Ufd, Uff = U[:6, :6], U[:6, 6:], U[6:, :6], U[6:, 6:]
    P = np.zeros((6, 6))
    P[0:3, 3:6] = P[3:6, 0:3] = np.eye(3)
    X = np.linalg.inv(Udf)
    return np.block([[P @ X @ Udd, -P @ X], [P @ (Ufd - Uff @ X @ Udd), P @ Uff @ X]])


def _w_of_lambda(lam: float, EI: float, m: float, length: float) -> float:
    """omega [rad/s] at which the bending argument lambda = (m w^2 / EI)^(1/4) L."""
    return lam ** 2 * math.sqrt(EI / m) / length ** 2


def _clamped_bending_roots(x_max: float) -> np.ndarray:
    """Roots x > 0 of cos x cosh x = 1 below x_max by sign changes of cos x - 1/cosh x on a
    fine grid and brentq (no tabulated values, no asymptotic formula)."""
    g = lambda x: np.cos(x) - 1 / np.cosh(x)          # noqa: E731
    x = np.linspace(1.0, x_max, int(200 * x_max) + 2)
    v = g(x)
    i = np.nonzero(v[:-1] * v[1:] < 0)[0]
    return np.array([optimize.brentq(g, x[k], x[k + 1], xtol=1e-14) for k in i])


def _brute_clamped_count(beam: Beam, w: float) -> int:
    """Clamped-clamped frequencies below w: bending roots of cos cosh = 1 in each plane
    (its own EI), n pi for the axial and the torsional rod (z = w L sqrt(inertia/stiff))."""
    n = 0
    for EI in (beam.EIy, beam.EIz):
        lam = (beam.mass_per_length * w * w / EI) ** 0.25 * beam.length
        n += int(np.count_nonzero(_clamped_bending_roots(lam + 10.0) < lam))
    for stiff, inert in ((beam.EA, beam.mass_per_length), (beam.GJ, beam.polar_inertia_per_length)):
        z = w * beam.length * math.sqrt(inert / stiff)
        n += sum(1 for k in range(1, int(z / math.pi) + 3) if k * math.pi < z)
    return n


def _fe_count(system, f_lo: float, f_hi: float, n: int) -> int:
    """Number of FE natural frequencies (n elements per beam) in [f_lo, f_hi) Hz."""
    f = fe_model(system, n).frequencies()
    return int(np.count_nonzero((f >= f_lo) & (f < f_hi)))


def _gap_edges(f: np.ndarray, rel_gap: float = 0.03) -> np.ndarray:
    """Midpoints of the gaps between consecutive frequencies wider than ``rel_gap``: band
    edges far from any natural frequency."""
    f = np.sort(f[f > 1e-6])
    gaps = (f[1:] - f[:-1]) > rel_gap * f[1:]
    return 0.5 * (f[:-1] + f[1:])[gaps]


def _cantilever_roots(n: int) -> np.ndarray:
    """Roots of 1 + cos x cosh x = 0 (clamped-free bending), by brentq."""
    g = lambda b: 1 + np.cos(b) * np.cosh(b)          # noqa: E731
    return np.array([optimize.brentq(g, (k - 0.5) * np.pi - 0.6, (k - 0.5) * np.pi + 0.6, xtol=1e-15)
                     for k in range(1, n + 1)])


def _analytic_cantilever(f_hi: float, EIy: float = EIY, EIz: float = EIZ, rj: float = RJ) -> np.ndarray:
    """Clamped-free beam L: bending b^2 sqrt(EI/m)/L^2 (both planes), rods (2k-1) pi/(2L) c [Hz]."""
    out = [b ** 2 / L ** 2 * math.sqrt(EI / M) / TWO_PI for EI in (EIy, EIz) for b in _cantilever_roots(8)]
    for k in range(1, 10):
        out.append((2 * k - 1) * np.pi / (2 * L) * math.sqrt(EA / M) / TWO_PI)
        if rj > 0:
            out.append((2 * k - 1) * np.pi / (2 * L) * math.sqrt(GJ / rj) / TWO_PI)
    out = np.sort(out)
    return out[out <= f_hi]


def _beam(**kw) -> Beam:
    p = dict(length=L, EA=EA, EIy=EIY, EIz=EIZ, GJ=GJ, mass_per_length=M, polar_inertia_per_length=RJ)
    p.update(kw)
    return Beam(**p)


# --------------------------------------------------------------------------- 1. one beam
@pytest.mark.parametrize("lam", [0.3, 2.0, 10.0, 50.0, 300.0])
def test_beam_dynamic_stiffness_is_symmetric(lam):
    """Reciprocity (Maxwell-Betti): D = D^T for a conservative member, at any lambda."""
    beam = _beam(EIz=0.5 * EIY)
    D = beam_dynamic_stiffness(beam, _w_of_lambda(lam, beam.EIz, M, L))
    assert D.shape == (12, 12) and np.all(np.isfinite(D))
    np.testing.assert_allclose(D, D.T, rtol=0, atol=1e-13 * np.abs(D).max())


def test_beam_dynamic_stiffness_at_low_frequency_is_k_minus_w2_m_to_order_w4():
    """As w -> 0 the exact D equals the frame element's K - w^2 M (consistent mass, one
    element over the whole beam, fem.beam_element) up to O(w^4) = O(lambda^8): halving
    lambda (w / 4) cuts the difference ~256x (lambda 1.6 -> 0.4, above the closed form's own
    switch to the element matrices at lambda = 1e-2, where rounding is not yet dominant)."""
    beam = _beam()
    K, Mm = beam_element(beam, L)
    errs = []
    for lam in (1.6, 0.8, 0.4):
        w = _w_of_lambda(lam, EIZ, M, L)           # lambda of the softer plane (EIz)
        D = beam_dynamic_stiffness(beam, w)
        errs.append(np.abs(D - (K - w * w * Mm)).max() / np.abs(K).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 200) & (ratios < 320)), (errs, ratios)
    assert errs[-1] < 1e-8


@pytest.mark.parametrize("lam, n, rtol", [(2.0, 256, 2e-8), (10.0, 512, 4e-9), (50.0, 1024, 2e-9)])
def test_beam_dynamic_stiffness_equals_the_condensed_fine_mesh(lam, n, rtol):
    """D of a fine frame-element mesh (K - w^2 M of n elements) condensed onto the end DOFs
    converges to the exact D (error O(h^4)); the rods' z = 0.32 and bending lambda as given."""
    w = _w_of_lambda(lam, EIZ, M, L)
    beam = _beam(EA=1e8 * (w / 1e3) ** 2, GJ=1e5 * (w / 1e3) ** 2)      # z = 0.32 for both rods
    D = beam_dynamic_stiffness(beam, w)
    Df = _fe_condensed(beam, w, n)
    assert np.abs(Df - D).max() <= rtol * np.abs(D).max()


def test_beam_dynamic_stiffness_at_lambda_300_by_the_mesh_error_trend():
    """lambda = 300 (near a clamped frequency: cos 300 = -0.022, large entries): the
    condensed mesh's error falls ~16x per doubling of the mesh (O(h^4)) towards the exact D,
    ending below 1e-5 of its largest entry with 4096 elements."""
    w = _w_of_lambda(300.0, EIZ, M, L)
    beam = _beam(EA=1e8 * (w / 1e3) ** 2, GJ=1e5 * (w / 1e3) ** 2)
    D = beam_dynamic_stiffness(beam, w)
    errs = [np.abs(_fe_condensed(beam, w, n) - D).max() / np.abs(D).max() for n in (1024, 2048, 4096)]
    assert 10 < errs[0] / errs[1] < 20 and 10 < errs[1] / errs[2] < 20, errs
    assert errs[-1] < 1e-5


@pytest.mark.parametrize("lam, rtol", [(0.5, 1e-12), (2.0, 1e-12), (5.0, 1e-11), (10.0, 1e-8)])
def test_beam_dynamic_stiffness_equals_the_transfer_matrix_of_seed_000(lam, rtol):
    """The end loads from Beam.transfer_at (Krylov functions, seed 000 eqs 2-4) solved for
    the end displacements (_transfer_stiffness); EIy != EIz, L != 1, every family dynamic.
    Up to lambda = 10 (beyond, the transfer matrix's cosh growth cancels)."""
    beam = _beam(length=1.3, EIy=2.3 * EIZ)
    w = _w_of_lambda(lam, EIZ, M, 1.3)
    D = beam_dynamic_stiffness(beam, w)
    np.testing.assert_allclose(_transfer_stiffness(beam, w), D, rtol=0, atol=rtol * np.abs(D).max())


def test_beam_dynamic_stiffness_stacks_over_an_array():
    """An array of omegas gives (N, 12, 12), each the same as its scalar evaluation's
    transfer-matrix route (independent check of every slice)."""
    beam = _beam(length=1.3, EIy=2.3 * EIZ)
    ws = np.array([_w_of_lambda(x, EIZ, M, 1.3) for x in (0.5, 2.0, 5.0)])
    D = beam_dynamic_stiffness(beam, ws)
    assert D.shape == (3, 12, 12)
    for k, w in enumerate(ws):
        np.testing.assert_allclose(_transfer_stiffness(beam, w), D[k], rtol=0, atol=1e-11 * np.abs(D[k]).max())


_UNDERFLOW = pytest.mark.xfail(strict=True, raises=ZeroDivisionError, reason=(
    "DEFECT count._bending: 1/cosh(lambda) = t underflows to 0 for lambda > ~372.5 "
    "(exp(-2 lambda) = 0) and 'one_minus = 1.0 - c / t' divides by zero"))


@pytest.mark.parametrize("lam", [370.0, pytest.param(373.0, marks=_UNDERFLOW), pytest.param(1e3, marks=_UNDERFLOW)])
def test_beam_dynamic_stiffness_stays_finite_at_huge_lambda(lam):
    """The closed forms are scaled by cosh lambda so that they stay finite for any lambda
    (the module's promise); the clamped count there matches the brute-force count."""
    beam = _beam(EIy=EIZ)
    w = _w_of_lambda(lam, EIZ, M, L)
    D = beam_dynamic_stiffness(beam, w)
    assert np.all(np.isfinite(D))
    assert clamped_beam_count(beam, w) == _brute_clamped_count(beam, w)


# --------------------------------------------------------------------------- 2. clamped count
def test_clamped_bending_roots_are_the_known_ones():
    """Sanity of the brute-force route: 4.7300, 7.8532, 10.9956 (Blevins, Formulas for
    natural frequency and mode shape, table 8-1, clamped-clamped)."""
    np.testing.assert_allclose(_clamped_bending_roots(12.0), [4.7300, 7.8532, 10.9956], atol=1e-4)


def test_clamped_beam_count_matches_brute_force_over_a_range():
    """EIy != EIz (two bending families), axial and torsional rods with clamped frequencies
    in range: the count at 60 frequencies up to 5 kHz against the brute-force count."""
    beam = _beam(EA=2e7, GJ=2e3)
    ws = TWO_PI * np.linspace(3.0, 5000.0, 60)
    got = clamped_beam_count(beam, ws)
    assert got.shape == ws.shape
    want = [_brute_clamped_count(beam, w) for w in ws]
    np.testing.assert_array_equal(got, want)
    assert want[-1] > 10
    assert clamped_beam_count(beam, float(ws[7])) == want[7] and isinstance(clamped_beam_count(beam, 1.0), int)


def test_clamped_beam_count_steps_by_one_across_each_clamped_frequency():
    """Just below / above (relative 1e-9) each clamped frequency of every family (bending
    roots of cos cosh = 1 in both planes, n pi of both rods) the count steps by one."""
    beam = _beam(EA=2e7, GJ=2e3)
    w_max = TWO_PI * 3000.0
    roots = []
    for EI in (beam.EIy, beam.EIz):
        lam_max = (M * w_max ** 2 / EI) ** 0.25 * L
        roots += [_w_of_lambda(x, EI, M, L) for x in _clamped_bending_roots(lam_max)]
    for stiff, inert in ((beam.EA, M), (beam.GJ, RJ)):
        c = math.sqrt(stiff / inert) / L
        roots += [k * math.pi * c for k in range(1, 50) if k * math.pi * c < w_max]
    roots = np.sort(roots)
    assert np.min(np.diff(roots) / roots[1:]) > 1e-6 and roots.size > 10
    below = clamped_beam_count(beam, roots * (1 - 1e-9))
    above = clamped_beam_count(beam, roots * (1 + 1e-9))
    np.testing.assert_array_equal(below, np.arange(roots.size))
    np.testing.assert_array_equal(above, np.arange(1, roots.size + 1))
