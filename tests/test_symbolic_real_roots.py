"""Certified positive-root isolation and the integer polynomial arithmetic against known roots."""
from fractions import Fraction

import numpy as np
import pytest

from workbench.symbolic.real_roots import (int_gcd, int_mul, int_resultant, int_sign_at, positive_roots,
                                           to_int_polys)


def _ints(roots, lead=1):
    p = [lead]
    for r in roots:                      # integer roots only: exact
        p = int_mul(p, [1, -r])
    return p


def test_simple_roots_certified():
    w = _ints([1, 3, 7, -2, -5])
    got = positive_roots(w)
    assert [r.value for r in got] == pytest.approx([1, 3, 7], rel=1e-14)
    for r in got:
        assert r.lo < r.value < r.hi or r.lo == r.hi
        assert int_sign_at(w, r.lo) * int_sign_at(w, r.hi) <= 0
    assert [r.slope_sign for r in got] == [1, -1, 1]     # degree 5, leading +: signs alternate


def test_clustered_roots_separated_by_exact_bisection():
    """(u - 1)(u - (1 + 2^-40))(u - 2): the float guesses cannot be certified apart; the Sturm
    bisection separates them."""
    a = Fraction(1) + Fraction(1, 2 ** 40)
    p = [1, -(a + 3), 2 * a + 2 + a, -2 * a]          # (u - 1)(u - a)(u - 2) expanded with rationals
    p = [Fraction(c) for c in p]
    den = 2 ** 40
    w = [int(c * den) for c in p]
    got = positive_roots(w)
    assert len(got) == 3
    assert got[0].hi <= got[1].lo
    assert got[1].value == pytest.approx(float(a), rel=1e-15)


def test_multiple_roots_reported():
    w = int_mul(_ints([2, 2, 2]), _ints([5]))
    got = positive_roots(w)
    assert [(round(r.value, 12), r.multiplicity) for r in got] == [(2.0, 3), (5.0, 1)]
    assert got[0].slope_sign != 0                     # odd multiplicity: a sign change
    even = positive_roots(int_mul(_ints([3, 3]), _ints([1])))
    assert [(round(r.value, 12), r.multiplicity, r.slope_sign) for r in even] == [(1.0, 1, 1), (3.0, 2, 0)]


def test_to_int_polys_is_exact_and_common():
    a, b = to_int_polys([0.1, 0.25], [3.0])
    assert Fraction(a[0], a[1]) == Fraction(0.1) / Fraction(0.25)
    assert Fraction(b[0], a[1]) == Fraction(3.0) / Fraction(0.25)


def test_resultant_of_linear_polynomials():
    """Res_z(a0 + a1 z, b0 + b1 z) = a1 b0 - a0 b1 (constants in s)."""
    f = [[2], [3]]          # 2 + 3 z
    g = [[5], [7]]          # 5 + 7 z
    assert int_resultant(f, g) == [3 * 5 - 2 * 7]


def _sturm_count(w):
    from workbench.symbolic.real_roots import _positive_count
    from workbench.symbolic.sturm import _chain

    return _positive_count(_chain(w, [c * (len(w) - 1 - i) for i, c in enumerate(w[:-1])]))


@pytest.mark.parametrize("seed", range(6))
def test_descartes_count_and_cells_against_the_sturm_count(seed):
    from workbench.symbolic.modular import squarefree_mod_p
    from workbench.symbolic.real_roots import descartes_cells, descartes_count
    from workbench.symbolic.sturm import _primitive

    rng = np.random.default_rng(seed)
    for _ in range(25):
        n = int(rng.integers(2, 26))
        roots = list(rng.uniform(0.01, 100, n // 2) * rng.choice([-1, 1], n // 2))
        while len(roots) < n:
            z = complex(rng.normal(), rng.normal()) * 10 ** rng.uniform(-2, 2)
            roots += [z, z.conjugate()]
        (w,) = to_int_polys(np.real(np.poly(roots)))
        w = _primitive(w)
        if not squarefree_mod_p(w):
            continue
        k, cells = descartes_cells(w)
        assert descartes_count(w) == len(cells) == _sturm_count(w)
        for j, d, exact in cells:            # each cell's ends have opposite signs (or hold the root)
            lo, hi = j * 2.0 ** (k - d), (j + 1) * 2.0 ** (k - d)
            if exact:
                assert int_sign_at(w, lo) == 0
            else:
                assert int_sign_at(w, lo) * int_sign_at(w, hi) < 0


def test_descartes_with_roots_on_the_bisection_points():
    from workbench.symbolic.real_roots import descartes_count

    w = [1]
    for r in (Fraction(1, 2), Fraction(1, 4), Fraction(3, 4), Fraction(1), Fraction(2), Fraction(-1, 2)):
        w = int_mul(w, [r.denominator, -r.numerator])
    assert descartes_count(w) == 5 == _sturm_count(w)


def test_high_degree_roots_without_float_overflow():
    """A degree-71 polynomial whose float scaling overflowed (the companion matrix became
    NaN): 70 roots (64 + k) / 64 and a negative one."""
    p = [1, 3 ** 400]
    for k in range(1, 71):
        p = int_mul(p, [64, -(64 + k)])
    roots = positive_roots(p)
    assert len(roots) == 70
    for r, k in zip(roots, range(1, 71)):
        assert r.value == pytest.approx((64 + k) / 64, rel=1e-15) and r.lo <= r.value <= r.hi


def test_a_root_refined_from_a_wide_cell_to_rounding():
    """Float guesses that cannot be certified (a complex pair within 1e-8 of the real axis
    counts as real) leave the exact bisection one cell (0, bound] with bound ~ 2^103: the root
    2^33 + 1 must still come out to rounding, not to 2^(103 - 80)."""
    R = 2 ** 33 + 1
    w = int_mul([1, -R], [1, -6 * R, 9 * R * R + 7378])
    (r,) = positive_roots(w)
    assert r.value == pytest.approx(R, rel=1e-15) and r.lo <= R <= r.hi


def test_the_positive_root_bound_holds_against_60_digit_roots():
    """The local-max bound 2^k of the bisection's first interval lies above every positive
    root (mpmath's 60-digit roots), on polynomials with huge negative roots, clustered
    positive ones and complex pairs; None only where there is no positive root."""
    import random

    import mpmath

    from workbench.symbolic.real_roots import _positive_bound_exponent

    rng = random.Random(3)
    for trial in range(50):
        w = [rng.choice([1, -2, 3])]
        for _ in range(rng.randint(1, 6)):
            kind = rng.randrange(3)
            if kind == 0:                                         # a real root, possibly huge
                b = rng.randint(-10 ** 6, 10 ** 6) * 3 ** rng.randint(0, 60)
                w = int_mul(w, [rng.choice([1, 7, 3 ** rng.randint(1, 80)]), b or 1])
            elif kind == 1:                                       # a complex pair
                w = int_mul(w, [1, rng.randint(-100, 100), rng.randint(2500, 10 ** 8)])
            else:                                                 # a positive root near 1
                w = int_mul(w, [64, -(64 + rng.randint(1, 70))])
        k = _positive_bound_exponent(w)
        with mpmath.workdps(60):
            roots = mpmath.polyroots([mpmath.mpf(c) for c in w[::-1]], maxsteps=400, extraprec=400, asc=True)
        pos = [r.real for r in roots if abs(r.imag) <= 1e-40 * (1 + abs(r)) and r.real > 0]
        if k is None:
            assert not pos, w
        else:
            assert all(x < mpmath.mpf(2) ** k for x in pos), (w, k)
            assert len(positive_roots(w)) == len({mpmath.nstr(x, 12) for x in pos})
