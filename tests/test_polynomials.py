"""Polynomial arithmetic (workbench/symbolic/polynomials.py) against numpy's polyadd / polysub /
polymul (highest power first) and a determinant expanded two ways."""
import casadi as ca
import numpy as np
import pytest

from workbench.symbolic.polynomials import agree_term_by_term, compare_terms, padd, pmul, pneg, psub


def _num(v):
    return np.array([float(ca.evalf(ca.SX(x))) for x in v])


@pytest.mark.parametrize("a, b", [([1.0, 2.0, 3.0], [4.0, 5.0]), ([2.0], [1.0, 0.0, -1.0, 7.0]), ([0.5, -1.0], [3.0, 1.0])])
def test_arithmetic_matches_numpy_highest_first(a, b):
    np.testing.assert_allclose(padd(a, b), np.polyadd(a, b))
    np.testing.assert_allclose(psub(a, b), np.polysub(a, b))
    np.testing.assert_allclose(pmul(a, b), np.polymul(a, b))
    np.testing.assert_allclose(pneg(a), -np.array(a))
    # SX entries give the same numbers
    sa, sb = [ca.SX(x) for x in a], [ca.SX(x) for x in b]
    np.testing.assert_allclose(_num(padd(sa, sb)), np.polyadd(a, b))
    np.testing.assert_allclose(_num(psub(sa, sb)), np.polysub(a, b))
    # lowest power first: numpy.polynomial.polynomial order
    P = np.polynomial.polynomial
    n = max(len(a), len(b))
    trim = lambda v: np.pad(v, (0, n - len(v)))  # noqa: E731  (numpy drops trailing zeros)
    np.testing.assert_allclose(padd(a, b, lowest_first=True), trim(P.polyadd(a, b)))
    np.testing.assert_allclose(psub(a, b, lowest_first=True), trim(P.polysub(a, b)))


def test_determinant_by_cofactors_equals_casadi_det_term_by_term():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    # 2x2 polynomial matrix in s, entries highest power first
    m11, m12, m21, m22 = [ca.SX(1), x, y], [x * y], [ca.SX(2)], [ca.SX(1), y]
    det = psub(pmul(m11, m22), pmul(m12, m21))
    # independent: det at three values of s, then the interpolating quadratic... by sampling
    s = ca.SX.sym("s")
    M = ca.vertcat(ca.horzcat(s ** 2 + x * s + y, x * y), ca.horzcat(2, s + y))
    d = ca.det(M)
    ref = [ca.substitute(ca.jacobian(ca.jacobian(ca.jacobian(d, s), s), s), s, 0) / 6,
           ca.substitute(ca.jacobian(ca.jacobian(d, s), s), s, 0) / 2,
           ca.substitute(ca.jacobian(d, s), s, 0), ca.substitute(d, s, 0)]
    assert agree_term_by_term(ca.vertcat(*det), ca.vertcat(*ref), [x, y])
    diffs = compare_terms(ca.vertcat(*det), ca.vertcat(*ref[:-1], ref[-1] + x), [x, y])
    assert [bool(p.terms) for p in diffs] == [False, False, False, True]
    assert diffs[-1].terms == {(1, 0): -1.0}


def test_bad_input():
    with pytest.raises(ValueError, match="3 derived vs 2 printed"):
        compare_terms(ca.SX([1, 2, 3]), ca.SX([1, 2]), [])
    with pytest.raises(TypeError, match="sequence of coefficients"):
        padd(1.0, [1.0])


def test_univariate_coefficients_against_numpy():
    from workbench.symbolic.polynomials import univariate_coefficients

    x = ca.SX.sym("x")
    expr = (x - 1) * (x + 2) ** 3 - x ** 4 + ca.SX(3.0) / 2 * x
    want = np.polyadd(np.polysub(np.polymul([1, -1], np.poly([-2, -2, -2])), [1, 0, 0, 0, 0]), [1.5, 0])
    got = univariate_coefficients(expr, x)
    assert got == pytest.approx(np.trim_zeros(want, "f"), rel=1e-14)
    assert univariate_coefficients(ca.sqrt(x), x) is None            # not a polynomial
    assert univariate_coefficients(1 / (x + 1), x) is None
    assert univariate_coefficients((x + 1e8) - 1e8 - x, x).tolist() == [0.0]   # cancelled to residue
    with pytest.raises(ValueError, match="sym"):
        univariate_coefficients(x, x + 1)


# ---------------------------------------------------------------- Poly: rounding bounds, folding
def test_fixed_values_inside_a_function_fold_into_bounded_constants():
    """sqrt(k m), exp and 1/x of fixed values enter as constants whose error bound holds
    against 50-digit mpmath values; a function of a free symbol is still not polynomial."""
    import mpmath

    from workbench.symbolic.polynomials import NotPolynomial, gamma, sx_to_poly, sx_vector_to_poly_subs

    k, m, z = ca.SX.sym("k"), ca.SX.sym("m"), ca.SX.sym("z")
    kv, mv = 0.1, 1.0 / 3.0
    exprs = ca.vertcat(2 * z * ca.sqrt(k * m), ca.exp(k) * z + 1 / m, ca.sin(k * m) * z ** 2)
    polys = sx_vector_to_poly_subs(exprs, [k, m, z], [2], [kv, mv, 0.0])
    mpmath.mp.dps = 50
    K, Mv = mpmath.mpf(kv), mpmath.mpf(mv)
    exact = [{(1,): 2 * mpmath.sqrt(K * Mv)}, {(1,): mpmath.exp(K), (0,): 1 / Mv}, {(2,): mpmath.sin(K * Mv)}]
    for p, want in zip(polys, exact):
        for key, v in want.items():
            err = abs(mpmath.mpf(p.terms[key]) - v)
            assert err <= gamma(p.depth) * p.mag[key], (key, float(err))
    with pytest.raises(NotPolynomial):
        sx_to_poly(ca.sqrt(z), [z])


def test_a_large_product_formed_with_arrays_is_the_loops_to_the_bit(monkeypatch):
    """Products of many terms are formed with arrays: the same terms and magnitudes as the
    plain loop, bit for bit and in the same order (so later sums add in the same order), on
    random sparse polynomials of 1 to 6 variables with cancelling and repeated keys (and the
    loop's result where the arrays cannot hold the exponents)."""
    import workbench.symbolic.polynomials as P

    rng = np.random.default_rng(3)

    def poly(nvars, n, low=0):
        keys = {tuple(int(e) for e in rng.integers(low, 4, nvars)) for _ in range(n)}
        terms = {k: float(rng.choice([1.0, -1.0, 1 / 3, -1 / 3, 0.1]) * 10.0 ** rng.integers(-3, 4)) for k in keys}
        cancelled = list(keys)[: len(keys) // 5]                 # stored magnitude, no coefficient
        terms = {k: v for k, v in terms.items() if k not in cancelled}
        return P.Poly._raw(terms, {k: abs(terms.get(k, 0.5)) for k in keys}, nvars, 2)

    def bits(d):
        return list(d), np.array(list(d.values()), dtype=float).view(np.int64).tolist()

    for _ in range(60):
        nvars = int(rng.integers(1, 7))
        a, b = poly(nvars, int(rng.integers(10, 60))), poly(nvars, int(rng.integers(10, 60)))
        monkeypatch.setattr(P, "_VECTOR_PRODUCT", 0)
        fast = a * b
        monkeypatch.setattr(P, "_VECTOR_PRODUCT", 10 ** 9)
        loop = a * b
        assert bits(fast.terms) == bits(loop.terms) and bits(fast.mag) == bits(loop.mag)
        assert fast.depth == loop.depth and fast.nvars == loop.nvars
    # negative exponents (a Poly built by hand) and exponents beyond an integer code: the loop
    huge = P.Poly._raw({(2 ** 63 - 1, 0): 1.0, (0, 1): 2.0}, {(2 ** 63 - 1, 0): 1.0, (0, 1): 2.0}, 2, 0)
    for a, b in ((poly(2, 40, low=-2), poly(2, 40, low=-2)), (huge, poly(2, 300))):
        monkeypatch.setattr(P, "_VECTOR_PRODUCT", 0)
        fast = a * b
        monkeypatch.setattr(P, "_VECTOR_PRODUCT", 10 ** 9)
        assert bits(fast.terms) == bits((a * b).terms) and bits(fast.mag) == bits((a * b).mag)


def test_poly_keeps_cancelled_terms_for_its_bound_but_not_among_its_terms():
    """x (1/3 + 1/3 - 2/3): the coefficient cancels to 0 in floating point but its exact value
    (with the float constants exact) need not: its magnitude stays for the error bound."""
    from fractions import Fraction

    from workbench.symbolic.polynomials import sx_to_poly

    x = ca.SX.sym("x")
    a = 0.1
    p = sx_to_poly(x * a + x * (0.2) - x * (0.1 + 0.2), [x])
    exact = Fraction(0.1) + Fraction(0.2) - Fraction(0.1 + 0.2)
    got = Fraction(p.terms.get((1,), 0.0))
    assert abs(got - exact) <= Fraction(p.error_bound()) * Fraction(p.mag[(1,)])
    assert p.mag[(1,)] > 0 and not p.cleaned().terms


@pytest.mark.parametrize("sigma", [0.0, 0.5, 1.7])
def test_shift_against_the_roots(sigma):
    """P(z - sigma) has the roots of P moved by +sigma (numpy roots), for floats, Fractions and
    SX entries alike."""
    from fractions import Fraction

    from workbench.symbolic.polynomials import shift, shift_exact

    a = np.poly([-1.0, -2.0 + 1j, -2.0 - 1j, -0.5]).real
    q = np.array(shift(list(a), sigma), dtype=float)
    np.testing.assert_allclose(np.sort_complex(np.roots(q)), np.sort_complex(np.roots(a) + sigma), atol=1e-9)
    qe = shift_exact(a, sigma)
    assert all(isinstance(c, Fraction) for c in qe)
    np.testing.assert_allclose([float(c) for c in qe], q, rtol=1e-14, atol=1e-14)
    qs = shift([ca.SX(c) for c in a], sigma)
    np.testing.assert_allclose([float(ca.evalf(c)) for c in qs], q, rtol=1e-14, atol=1e-14)


def test_polymul_and_pmul_are_one_function_numbers_in_numbers_out():
    from workbench.symbolic.charpoly import polymatrix_det
    from workbench.symbolic.polynomials import pmul, polymul

    assert pmul is polymul
    out = polymul([1.0, 2.0], [3.0, 0.0, 1.0])
    assert all(isinstance(v, float) for v in out) and out == list(np.polymul([1.0, 2.0], [3.0, 0.0, 1.0]))
    d = polymatrix_det([ca.SX([[2.0, 1.0], [1.0, 3.0]]), ca.SX.eye(2)])   # det(P0 + s I)
    np.testing.assert_allclose([float(ca.evalf(c)) for c in ca.vertsplit(d)], np.poly(-np.array([[2.0, 1.0], [1.0, 3.0]])))
