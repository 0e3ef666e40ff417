"""Exact root counts against 60-digit roots (mpmath), on the hard polynomial families:
near-axis pairs, repeated roots, split clusters, widely scaled spectra.

The reference is independent of the code under test: mpmath's Durand-Kerner roots of the
very floats passed in, at 60 digits, started from numpy's float roots (from mpmath's own
start where those do not converge). Only polynomials whose roots all lie off the imaginary
axis by more than 1e-9 relative are compared (where a float verdict is meaningful), plus
textbook cases with exact axis roots.
"""
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from workbench import Model, is_hurwitz, routh_table, stability_map
from workbench.stability.routh import root_counts, routh_counts
from workbench.stability.sturm import exact_counts

from _hard_polynomials import OFF_AXIS, affine_model, polynomials, reference

SETTINGS = dict(deadline=None, derandomize=True)


def _off_axis_reference(a):
    ref = reference(a)
    assume(ref is not None and ref[2] > OFF_AXIS)
    return ref[0], ref[1]


@settings(max_examples=150, **SETTINGS)
@given(polynomials())
def test_routh_table_counts_match_60_digit_roots(a):
    rhp, jw = _off_axis_reference(a)
    t = routh_table(a)
    assert (t.rhp, t.jw) == (rhp, jw)


@settings(max_examples=80, **SETTINGS)
@given(polynomials())
def test_is_hurwitz_matches_60_digit_roots(a):
    rhp, jw = _off_axis_reference(a)
    assert is_hurwitz(a) == (rhp == 0 and jw == 0)
    assert is_hurwitz(-a) == (rhp == 0 and jw == 0)


@settings(max_examples=30, **SETTINGS)
@given(st.lists(polynomials(), min_size=1, max_size=6), st.integers(1, 12))
def test_routh_counts_match_60_digit_roots(polys, n):
    rows, want = [], []
    for a in polys:
        if len(a) != n + 1:
            continue
        rhp, jw = _off_axis_reference(a)
        rows.append(a)
        want.append(rhp + jw)
    assume(rows)
    assert list(routh_counts(np.array(rows))) == want


@settings(max_examples=8, **SETTINGS)
@given(polynomials(), st.integers(0, 2 ** 32 - 1))
def test_stability_map_matches_60_digit_roots(a, seed):
    assume(len(a) >= 2)
    p = a / a[0]
    rng = np.random.default_rng(seed)
    e, f = (rng.standard_normal(len(p)) * np.abs(p) * 10.0 ** rng.uniform(-9, -5) for _ in range(2))
    e[0] = f[0] = 0.0
    m = affine_model(p, e, f)
    smap = stability_map(m, ("x", -1.0, 1.0, 5), ("y", -1.0, 1.0, 4))
    from workbench.stability.scaled_charpoly import reduce_charpoly

    rp = reduce_charpoly(m, ["x", "y"], {}, box=[(-1.0, 1.0), (-1.0, 1.0)])
    checked = 0
    for i, yv in enumerate(smap.y):
        for j, xv in enumerate(smap.x):
            ref = reference(rp.coefficients(xv, yv))
            if ref is None or ref[2] <= OFF_AXIS:
                continue
            checked += 1
            assert smap.unstable[i, j] == ref[0] + ref[1], (xv, yv)
    assume(checked)


# ------------------------------------------------------------------ exact axis roots
@pytest.mark.parametrize("a,want", [
    ([1, 0, 2, 0, 1], (0, 4)),                                      # (s^2 + 1)^2
    (np.polymul([1, 7], np.polymul([1, 0, 2], [1, 0, 4])), (0, 4)),  # Nise 6.4
    ([1, 2, -1, -2], (1, 0)),                                       # (s^2 - 1)(s + 2)
    ([1, 0, 0, 0], (0, 3)),                                         # s^3
    ([1, 0, 0, 0, -2, 0, 0, 0, 1, 0], (2, 5)),                      # s (s^2+1)^2 (s^2-1)^2
    ([1, 0, 3, 0, 6, 2, 9, 4, 7, 2, 2], (2, 4)),
    (np.poly([2, 2, -1, -1, 3j, -3j]).real, (2, 2)),                # 2 is double, +-3j
    ([0, 0, 1, -1], (1, 0)),                                        # leading zeros: roots at infinity
])
def test_exact_axis_roots_and_special_cases(a, want):
    assert exact_counts(a) == want
    assert root_counts(a) == want
    t = routh_table(a)
    assert (t.rhp, t.jw) == want


def test_issue_cases_clustered_near_axis_pairs():
    # degree 8, four roots at Re/|r| = 5.8e-5 (two close pairs): the old 1e-9 snapping
    # gave rhp 0, jw 6
    r = []
    for w in (1.0, 1.0 + 1e-6):
        z = w * (-5.8e-5 + 1j)
        r += [z, np.conj(z)]
    r += [-1, -2, -3, -4]
    a = np.poly(r).real
    ref = reference(a)
    assert ref[2] > OFF_AXIS
    assert root_counts(a) == (ref[0], 0)
    # double pairs at Re/|r| ~ 1e-5 are stable
    a = np.poly([-1e-5 + 1j, -1e-5 - 1j] * 2).real
    ref = reference(a)
    assert ref[0] == 0 and is_hurwitz(a)


# ------------------------------------------------------------------ adversarial cases
def test_tiny_first_column_entries_still_count_their_sign_change():
    """Two consecutive Routh entries of 1e-170 and -1e-170: their product underflows to -0.0, so the
    sign change must be decided from the signs (mpmath-free check: the exact integer count)."""
    import casadi as ca

    from workbench import Model, stability_map
    from workbench.stability import routh_counts
    from workbench.stability.sturm import exact_counts

    row = np.array([[6.166804153171366e-40, -8.325380092968866e-91, -9.160698204776427e+73, -2.2877474981502076e-99]])
    assert routh_counts(row).tolist() == [exact_counts(row[0])[0]] == [1]
    assert routh_counts(np.array([[4.597678660101802e-93, -1.2005490729315621e+137, -1.4191934617300489e+221]]))[0] == 1
    m = Model("tiny")
    x, y = m.param("x", 0.5), m.param("y", 0.5)
    m.coordinates("q")
    m.second_order(ca.SX(x), ca.SX(y), ca.SX(x))          # x s^2 + y s + x
    mp = stability_map(m, ("x", 1e-170, 1.0, 3), ("y", -1e-170, 1.0, 3))
    assert mp.unstable[0, 0] == exact_counts([1e-170, -1e-170, 1e-170])[0] == 2


def test_subnormal_rows_are_counted_exactly():
    from workbench.stability import root_counts, routh_counts

    b = np.array([1, 3, 1001, 3001, 800.0]) * 2.0 ** -1074     # roots ~ 2e-4 +- 31.6j (and two stable)
    assert routh_counts(b[None, :])[0] == root_counts(b)[0] == 2


def test_coefficients_no_float_represents_are_refused():
    """Counts are exact for float coefficients; an integer beyond 2**53 or a non-dyadic fraction would be
    rounded first (a marginal (s + a)(s^2 + a) would then pass as stable), so they are refused."""
    from fractions import Fraction

    from workbench import is_hurwitz

    a = 2 ** 27 + 1
    with pytest.raises(ValueError, match="2\\*\\*53"):
        is_hurwitz([1, a, a, a * a])
    with pytest.raises(ValueError, match="no float represents"):
        is_hurwitz([Fraction(1), Fraction(1, 10), Fraction(10), Fraction(1)])
    assert is_hurwitz([Fraction(1), Fraction(1, 2), 3, 1])     # dyadic fractions are floats exactly
