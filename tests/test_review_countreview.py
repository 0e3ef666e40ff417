"""Review of the Wittrick-Williams count in solve_frequencies (branch countreview, commit 9a2f4d5).

Every reference is independent of the count and of the transfer matrices: closed forms
(cantilever frequency equations, two-mass chains), the finite-element route
(workbench.mstmm.fem, exact for bodies on springs) or a physically equivalent model."""
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy import optimize

import workbench.mstmm.kernel as K
from workbench.params import ParameterError
from workbench.mstmm import (Beam, Chain, Hinge, RigidBodyElement, fe_frequencies, natural_frequencies,
                             solve_frequencies)
from workbench.mstmm.count import clamped_beam_count, dynamic_stiffness

ROUTES = ["batched"] + (["compiled"] if K.kernel_available() else [])
ROOT = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------- large lambda
def _clamped_clamped_lambdas(lam_max: float) -> np.ndarray:
    """Roots of cos x cosh x = 1 below lam_max (as cos x - 1/cosh x, no overflow)."""
    g = lambda x: math.cos(x) - 1 / math.cosh(x) if x < 700 else math.cos(x)   # noqa: E731
    xs = np.arange(1.0, lam_max + 1.0, 0.05)
    v = np.array([g(x) for x in xs])
    return np.array([optimize.brentq(g, xs[i], xs[i + 1], xtol=1e-14)
                     for i in np.nonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0]])


def _cantilever_lambdas(lam_max: float) -> np.ndarray:
    """Roots of 1 + cos x cosh x = 0 below lam_max."""
    g = lambda x: math.cos(x) + 1 / math.cosh(x) if x < 700 else math.cos(x)   # noqa: E731
    xs = np.arange(0.5, lam_max + 1.0, 0.05)
    v = np.array([g(x) for x in xs])
    return np.array([optimize.brentq(g, xs[i], xs[i + 1], xtol=1e-14)
                     for i in np.nonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0]])


LONG = dict(length=100.0, EA=2e8, EIy=3e5, EIz=1.5e5, GJ=1e5, mass_per_length=10.0, polar_inertia_per_length=0.02)


def test_clamped_count_of_a_beam_beyond_lambda_372_is_no_zero_division():
    """_bending took sgn(1 - cos cosh) as 1 - cos / (1 / cosh): 1/cosh underflows to 0 for
    lambda > ~372 and the count raised ZeroDivisionError (a 100 m mast at 300 Hz). Reference:
    the roots of cos cosh = 1 in both bending planes, z = n pi for the rods."""
    b = Beam(**LONG)
    w = 2 * np.pi * 300.0
    lam_y = (LONG["mass_per_length"] * w * w / LONG["EIz"]) ** 0.25 * LONG["length"]
    lam_z = (LONG["mass_per_length"] * w * w / LONG["EIy"]) ** 0.25 * LONG["length"]
    assert lam_y > 380
    ref = sum(int(np.sum(_clamped_clamped_lambdas(lam) < lam)) for lam in (lam_y, lam_z))
    for stiff, inertia in ((LONG["EA"], LONG["mass_per_length"]), (LONG["GJ"], LONG["polar_inertia_per_length"])):
        ref += int(w * LONG["length"] * math.sqrt(inertia / stiff) // math.pi)
    assert clamped_beam_count(b, w) == ref


def test_solve_frequencies_of_a_long_cantilever_by_default():
    """Default solve_frequencies (count="auto") raised ZeroDivisionError where count=False
    worked. Reference: the cantilever frequency equations (bending both planes, rods)."""
    b = Beam(**LONG)
    lo, hi = 280.0, 300.0
    ref = []
    for EI in (LONG["EIy"], LONG["EIz"]):
        c = (EI / LONG["mass_per_length"]) ** 0.5 / LONG["length"] ** 2 / (2 * np.pi)
        lam_hi = (hi / c) ** 0.5
        ref += list(c * _cantilever_lambdas(lam_hi + 1) ** 2)
    for stiff, inertia in ((LONG["EA"], LONG["mass_per_length"]), (LONG["GJ"], LONG["polar_inertia_per_length"])):
        c = math.sqrt(stiff / inertia) / (2 * LONG["length"]) / (2 * np.pi)
        ref += [(2 * k - 1) * math.pi * c for k in range(1, 50)]
    ref = np.sort([f for f in ref if lo <= f <= hi])
    res = solve_frequencies(Chain([b], "clamped", "free"), lo, hi)
    assert res.complete is True and res.mode_count == ref.size
    np.testing.assert_allclose(res.frequencies, ref, rtol=1e-7)


# --------------------------------------------------------------------------- band edge on a root
def _two_mass(k1, k2, m1, m2):
    """Both natural frequencies [Hz] of ground -k1- m1 -k2- m2 (no cancellation: the lower
    eigenvalue as det / the upper one)."""
    a, d, b = (k1 + k2) / m1, k2 / m2, k2 / math.sqrt(m1 * m2)
    hi = 0.5 * (a + d) + math.sqrt(0.25 * (a - d) ** 2 + b * b)
    lo = k1 * k2 / (m1 * m2) / hi                     # = (a d - b^2) / hi, without the cancellation
    return [math.sqrt(lo) / (2 * math.pi), math.sqrt(hi) / (2 * math.pi)]


def _stiff_pair(k2: float):
    """Hinge - body - very stiff hinge - body: six decoupled two-mass chains (closed form).
    The stiff hinge makes D(omega) ill-conditioned, so the count is undecided up to ~1e-6
    around each natural frequency."""
    m1, m2 = 2.0, 0.5
    J1, J2 = (0.01, 0.02, 0.015), (0.003, 0.004, 0.005)
    kk1, kt1 = (1e5, 2e5, 3e5), (1e3, 2e3, 3.3e3)
    ch = Chain([Hinge(kk1, kt1), RigidBodyElement(m1, J1), Hinge((k2,) * 3, (k2,) * 3), RigidBodyElement(m2, J2)])
    ref = []
    for i in range(3):
        ref += _two_mass(kk1[i], k2, m1, m2) + _two_mass(kt1[i], k2, J1[i], J2[i])
    return ch, np.sort(ref)


@pytest.mark.parametrize("method", ROUTES)
@pytest.mark.parametrize("k2, which", [(1e9, 1), (1e10, 1), (1e10, 2), (3e10, 3)])
def test_a_natural_frequency_on_f_lo_is_kept(method, k2, which):
    """The band is closed; the count is taken just below f_lo, and where D is undecided
    there counts_near moved that point *up* first (f (1 + rel 4^k) before f (1 - rel 4^k)),
    past a natural frequency sitting on f_lo: the count and the kept roots then both left
    it out, and the result said complete=True with a mode missing (count=False keeps it)."""
    ch, ref = _stiff_pair(k2)
    np.testing.assert_allclose(fe_frequencies(ch, 1, ref.size), ref, rtol=1e-7)   # FE is exact here
    f0 = float(ref[which])
    res = solve_frequencies(ch, f0, 200.0, method=method)
    want = ref[(ref >= f0 * (1 - 1e-9)) & (ref <= 200.0)]
    np.testing.assert_allclose(res.frequencies, want, rtol=1e-8)
    assert res.mode_count in (None, want.size)


# --------------------------------------------------------------------------- no DOF left
def test_a_body_clamped_at_both_ends_returns_no_mode_and_does_not_hang():
    """A rigid body clamped at both ends has no degree of freedom (count 0) while det U_bar
    is identically 0: every grid point was an exact zero, so every cell of the count's
    refinement disagreed with its count 0 and was rescanned on 16 points, nested 6 deep
    (15^6 cell scans: the call did not return in minutes). Reference: no DOF, no mode."""
    code = ("import numpy as np\n"
            "from workbench.mstmm import Chain, RigidBodyElement, solve_frequencies\n"
            "r = solve_frequencies(Chain([RigidBodyElement(2.0, (0.01, 0.02, 0.015))], 'clamped', 'clamped'),"
            " 0.0, 200.0)\n"
            "print(len(r.frequencies), r.mode_count, r.complete)\n")
    try:
        out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("solve_frequencies did not return within 60 s")
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["0", "0", "True"]


# --------------------------------------------------------------------------- count not applicable
def _joined_and_merged():
    """Hinge + two rigid bodies joined directly (valid for MSTMM; the FE assembly, and so the
    count, refuses it) and the same system with the bodies merged into one (FE accepts)."""
    hinge = Hinge((1e5, 2e5, 3e5), (1e3, 2e3, 3e3))
    m1, m2, L = 2.0, 1.0, 0.1
    J1, J2 = np.diag([0.01, 0.02, 0.015]), np.diag([0.01, 0.01, 0.01])
    b1, b2 = RigidBodyElement(m1, J1, L), RigidBodyElement(m2, J2, L)
    # b1's centre at 0, b2's at +L; merged centre c; parallel-axis terms along x
    c = m2 * L / (m1 + m2)
    J = J1 + J2.copy()
    for m, x in ((m1, -c), (m2, L - c)):
        J = J + m * x * x * np.diag([0.0, 1.0, 1.0])
    merged = RigidBodyElement(m1 + m2, J, inputs=[(-L / 2 - c, 0.0, 0.0)], output=(1.5 * L - c, 0.0, 0.0))
    return Chain([hinge, b1, b2], "clamped", "free"), Chain([hinge, merged], "clamped", "free")


@pytest.mark.parametrize("method", ROUTES)
def test_directly_joined_bodies_are_solved_without_the_count(method):
    """count="auto" is documented as "where the count applies"; for two directly joined
    rigid bodies the count's FE assembly raises ParameterError and solve_frequencies raised
    it too, for a system it solved before the count (count=False). Reference: FE of the
    equivalent merged body."""
    joined, merged = _joined_and_merged()
    ref = fe_frequencies(merged, 1, 6)
    res = solve_frequencies(joined, 1.0, 200.0, method=method)
    np.testing.assert_allclose(res.frequencies, ref[ref <= 200.0], rtol=1e-9)
    assert res.mode_count is None and res.complete is None
    with pytest.raises(ParameterError, match="count"):
        solve_frequencies(joined, 1.0, 200.0, method=method, count=True)


# --------------------------------------------------------------------------- fingerprint
class _Arr(np.ndarray):
    """An ndarray subclass (as np.matrix, np.memmap or a user's view are)."""


class _List(list):
    """A list subclass (its items are not public attributes)."""


def _hinge_body_ref(k, kt, J=(0.01, 0.02, 0.015)):
    w = np.sqrt(np.r_[np.array(k) / 2.0, np.array(kt) / np.array(J)]) / (2 * np.pi)
    return np.sort(w[w <= 150.0])


@pytest.mark.parametrize("count", ["auto", False])
@pytest.mark.parametrize("wrap", [lambda v: np.array(v).view(_Arr), _List], ids=["ndarray_subclass", "list_subclass"])
def test_in_place_change_of_a_subclass_attribute_gets_a_new_kernel(count, wrap):
    """The faster fingerprint takes arrays by ``type(v) is np.ndarray`` and sequences by
    ``type(v) is list / tuple``: an ndarray or list subclass fell through to its (empty)
    public __dict__, so its fingerprint was a constant and an in-place change of it kept
    the cached kernel and count (the old system's frequencies; the previous _freeze used
    isinstance). A Hinge (no cache of its own). Closed form sqrt(k/m), sqrt(k_t/J)."""
    k, kt = [1e5, 2e5, 3e5], (1e3, 2e3, 3e3)
    hinge = Hinge(k, kt)
    ch = Chain([hinge, RigidBodyElement(2.0, np.diag([0.01, 0.02, 0.015]))])
    hinge.stiffness = wrap(k)
    np.testing.assert_allclose(natural_frequencies(ch, 1.0, 150.0, count=count), _hinge_body_ref(k, kt), rtol=1e-9)
    hinge.stiffness[0] = 4e5
    np.testing.assert_allclose(natural_frequencies(ch, 1.0, 150.0, count=count),
                               _hinge_body_ref([4e5, 2e5, 3e5], kt), rtol=1e-9)


# --------------------------------------------------------------------------- the SIMU case
def test_simu_all_modes_claim_tests_the_scan_not_the_count_against_itself(monkeypatch):
    """The all_modes claim ("sign change and bisection find every natural frequency")
    compared the count with the roots of a scan run *with* the count, which rescans until
    its roots match it: the verdict could only be "agree". It must judge the scan alone:
    a scan without the count that misses a mode must make it disagree. Reference for the
    count: FE (32 beam elements) over the band."""
    import dataclasses

    import cases.simu_mstmm as case
    from workbench.mstmm import solve_frequencies as real

    r = case.analyse()
    c = {x.id: x for x in case.claims(r)}["all_modes"]
    assert c.paper == len(r.fe_wide) and c.verdict == "agree"

    def lossy(*args, **kwargs):              # the scan alone misses its first root
        res = real(*args, **kwargs)
        return dataclasses.replace(res, roots=res.roots[1:]) if kwargs.get("count", "auto") is False else res

    monkeypatch.setattr(case, "solve_frequencies", lossy)
    c = {x.id: x for x in case.claims(case.analyse())}["all_modes"]
    assert c.verdict != "agree"


# --------------------------------------------------------------------------- the count argument
def _feedback_chain():
    """Two bodies on a spring set with active feedback: the count does not apply."""
    from workbench.mstmm import Feedback, Point, SpringDamper, SpringSet
    ss = SpringSet([SpringDamper((0.0, sy * 0.1, sz * 0.1), (1e6, 3e5, 4e5)) for sy, sz in
                    [(1, 1), (1, -1), (-1, 1), (-1, -1)]], feedback=Feedback(Point("e0"), kd=(1e3, 0.0, 0.0)))
    return Chain([RigidBodyElement(2.0, (0.01, 0.02, 0.015)), ss, RigidBodyElement(1.0, (0.01, 0.01, 0.01))],
                 "free", "clamped")


def test_count_np_true_requires_the_count_and_wrong_types_are_type_errors():
    """count=np.True_ (from a numpy array of options) passed the check as == True but was not
    ``is True``: the requirement was silently dropped (mode_count None). Wrong types
    (1, 1.0, None) gave ValueError, not TypeError."""
    ch = _feedback_chain()
    with pytest.raises(ParameterError, match="count=True"):
        solve_frequencies(ch, 1.0, 100.0, count=np.True_)
    for bad in (1, 1.0, None):
        with pytest.raises(TypeError, match="count"):
            solve_frequencies(ch, 1.0, 100.0, count=bad)
    with pytest.raises(ValueError, match="count"):
        solve_frequencies(ch, 1.0, 100.0, count="yes")
    assert solve_frequencies(ch, 1.0, 100.0, count=np.False_).mode_count is None


# --------------------------------------------------------------------------- memory of the count
def test_count_of_a_chain_of_sixty_beams_needs_little_memory():
    """DynamicStiffness stored, per beam, its 16 dense congruences P^T pattern P on all
    n_dof^2 entries: 60 beams (n_dof 360) took ~1 GB and seconds, so solve_frequencies'
    default (count="auto") could not run on a long chain the scan solves. Peak memory of
    building the counter and counting at two points (tracemalloc traces numpy's buffers).
    Reference: the 60 equal beams are one 30 m cantilever (its frequency equations)."""
    import tracemalloc

    n, seg = 60, 0.5
    p = dict(EA=2e8, EIy=3e5, EIz=1.5e5, GJ=1e5, mass_per_length=10.0, polar_inertia_per_length=0.02)
    ch = Chain([Beam(seg, **p) for _ in range(n)], "clamped", "free")
    Lt = n * seg
    f_test = np.array([3.0, 41.0])
    ref = []
    for EI in (p["EIy"], p["EIz"]):
        c = (EI / p["mass_per_length"]) ** 0.5 / Lt ** 2 / (2 * np.pi)
        ref += list(c * _cantilever_lambdas((f_test[-1] / c) ** 0.5 + 1) ** 2)
    for stiff, inertia in ((p["EA"], p["mass_per_length"]), (p["GJ"], p["polar_inertia_per_length"])):
        c = math.sqrt(stiff / inertia) / (2 * Lt) / (2 * np.pi)
        ref += [(2 * k - 1) * math.pi * c for k in range(1, 20)]
    ref = np.array(ref)
    want = [int(np.sum(ref < f)) for f in f_test]
    tracemalloc.start()
    try:
        counts = dynamic_stiffness(ch).counts_below(f_test)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert counts.tolist() == want
    assert peak < 50e6, f"peak {peak / 1e6:.0f} MB"
