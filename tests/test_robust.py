"""workbench.robust: Kharitonov, box proofs/refutations, stability radius.

Independent routes: the cubic closed form (s^3 + a s^2 + b s + c Hurwitz iff a, c > 0 and
a b > c, so an interval box is stable iff min a > 0, min c > 0, min a min b > max c), the
root locations of (s+1)(s+2)(s+3), numpy roots / state-matrix eigenvalues of sampled
members. No printed textbook example could be verified with the available search tools
(the Kharitonov cases of Bhattacharyya, Chapellat & Keel 1995 ch. 5 and Barmish 1994 ch. 5
are not reachable here), so the interval-polynomial cases are constructed and checked by
dense sampling and by the closed form instead.
"""
import itertools

import casadi as ca
import numpy as np
import pytest

from workbench import Model
from workbench.robust import (RobustResult, hurwitz_exact, kharitonov, kharitonov_polynomials,
                              robust_stability, stability_radius)


def cubic(a=2.0, b=3.0, c=1.0) -> Model:
    """Companion form of s^3 + a s^2 + b s + c (a, b, c parameters)."""
    m = Model("cubic")
    A_, B_, C_ = (m.param(n, v) for n, v in (("a", a), ("b", b), ("c", c)))
    m.state_space(ca.vertcat(ca.horzcat(0, 1, 0), ca.horzcat(0, 0, 1), ca.horzcat(-C_, -B_, -A_)))
    return m


def pocket(q1=0.0, q2=0.0) -> Model:
    """s^3 + s^2 + b(q) s + 1, b = 0.5 + 8 (q1 - 0.3)^2 + 8 (q2 - 0.7)^2: Hurwitz iff b > 1.
    On [0, 1]^2 all four corners (b = 1.94 ... 8.34) and the centre (b = 1.14) are stable; the
    disc (q1 - 0.3)^2 + (q2 - 0.7)^2 < 1/16 around (0.3, 0.7) is not."""
    m = Model("pocket")
    x, y = m.param("q1", q1), m.param("q2", q2)
    b = 0.5 + 8 * (x - 0.3) ** 2 + 8 * (y - 0.7) ** 2
    m.state_space(ca.vertcat(ca.horzcat(0, 1, 0), ca.horzcat(0, 0, 1), ca.horzcat(-1, -b, -1)))
    return m


def _max_real(model, **vals):
    return float(np.max(np.linalg.eigvals(model.numeric(**vals)[0]).real))


# ---------------------------------------------------------------- kharitonov
def test_hurwitz_exact_matches_roots():
    rng = np.random.default_rng(1)
    for n in range(1, 11):
        for _ in range(40):
            roots = rng.normal(size=n) - 0.4 + 1j * rng.normal(size=n) * (np.arange(n) % 2)
            roots = np.concatenate([roots[: n // 2], roots[: n // 2].conj(), roots[n // 2 * 2:].real])
            a = np.real(np.poly(roots))
            assert hurwitz_exact(a) == bool(np.max(roots.real) < 0)


@pytest.mark.parametrize("amin, bmin, cmax, stable", [(1.0, 2.0, 1.99, True), (1.0, 2.0, 2.01, False),
                                                      (0.5, 4.0, 1.999, True), (0.5, 4.0, 2.001, False)])
def test_kharitonov_cubic_closed_form(amin, bmin, cmax, stable):
    lower = [1.0, amin, bmin, 0.5]
    upper = [1.0, amin + 1.0, bmin + 1.0, cmax]
    res = kharitonov(lower, upper)
    assert res.verdict == ("stable" if stable else "unstable")
    if not stable:
        p = np.array(res.counterexample["coefficients"])
        assert np.all(p >= np.array(lower) - 1e-15) and np.all(p <= np.array(upper) + 1e-15)
        assert np.max(np.roots(p).real) > 0


def test_kharitonov_sampling_agrees():
    """Constructed 5th-order interval families: 'stable' means no sampled member is unstable;
    'unstable' means the returned Kharitonov polynomial (a member) has a root in Re s > 0."""
    rng = np.random.default_rng(7)
    nominal = np.real(np.poly([-1, -2, -0.5 + 2j, -0.5 - 2j, -3]))
    for rel, expect in ((0.02, "stable"), (0.6, "unstable")):
        lo, hi = nominal * (1 - rel), nominal * (1 + rel)
        lo[0] = hi[0] = 1.0
        res = kharitonov(lo, hi)
        assert res.verdict == expect
        if expect == "stable":
            for _ in range(2000):
                p = lo + (hi - lo) * rng.random(lo.size)
                assert np.max(np.roots(p).real) < 0
        else:
            assert np.max(np.roots(res.counterexample["coefficients"]).real) > 0


def test_kharitonov_polynomial_pattern():
    k1, k2, k3, k4 = kharitonov_polynomials([1, 2, 3, 4, 5], [10, 20, 30, 40, 50])
    # ascending c0..c4 = a4..a0: K1 = lo lo hi hi lo, K2 = hi hi lo lo hi, K3 = lo hi hi lo lo, K4 = hi lo lo hi hi
    assert k1[::-1].tolist() == [5, 4, 30, 20, 1]
    assert k2[::-1].tolist() == [50, 40, 3, 2, 10]
    assert k3[::-1].tolist() == [5, 40, 30, 2, 1]
    assert k4[::-1].tolist() == [50, 4, 3, 20, 10]


def test_kharitonov_bad_input():
    with pytest.raises(ValueError, match="empty or reversed"):
        kharitonov([1, 3, 1], [1, 2, 2])
    with pytest.raises(ValueError, match="degree drops"):
        kharitonov([-1, 1, 1], [1, 2, 2])
    with pytest.raises(ValueError, match="degree >= 1"):
        kharitonov([1], [2])
    with pytest.raises(ValueError, match="NaN"):
        kharitonov([1, np.nan], [1, 2])
    with pytest.raises(TypeError):
        kharitonov("abc", [1, 2, 3])


# ---------------------------------------------------------------- boxes
@pytest.mark.parametrize("cmax, expect", [(1.99, "stable"), (2.01, "unstable")])
def test_box_cubic_closed_form(cmax, expect):
    m = cubic(a=1.5, b=2.5, c=1.0)
    res = robust_stability(m, {"a": (1.0, 2.0), "b": (2.0, 3.0), "c": (0.5, cmax)}, tol=1e-3)
    assert res.verdict == expect
    if expect == "unstable":
        cx = res.counterexample
        assert cx["a"] * cx["b"] <= cx["c"] + 1e-12          # closed form: a b <= c
        assert res.max_real >= 0 and _max_real(m, **cx) >= 0
    else:
        assert res.counterexample is None and not res.undecided_boxes


def test_box_pocket_refuted_where_corners_pass():
    m = pocket()
    box = {"q1": (0.0, 1.0), "q2": (0.0, 1.0)}
    corners = [dict(zip(box, c)) for c in itertools.product((0.0, 1.0), repeat=2)]
    assert all(_max_real(m, **c) < 0 for c in corners)             # a corner check passes
    assert _max_real(m, q1=0.5, q2=0.5) < 0                        # so does the centre
    res = robust_stability(m, box, tol=1e-3)
    assert res.verdict == "unstable"
    cx = res.counterexample
    assert (cx["q1"] - 0.3) ** 2 + (cx["q2"] - 0.7) ** 2 < 1 / 16  # inside the analytic pocket
    assert _max_real(m, **cx) >= 0
    res.plot(x="q1", y="q2")


def test_proven_boxes_are_not_vacuous():
    """Dense sampling inside every proven-stable box finds no unstable plant."""
    m = pocket()
    res = robust_stability(m, {"q1": (0.0, 1.0), "q2": (0.0, 1.0)}, tol=0.02, max_boxes=4000)
    # run to the end on the part away from the pocket too
    res2 = robust_stability(m, {"q1": (0.6, 1.0), "q2": (0.0, 1.0)}, nominal_inside=False)
    assert res2.verdict == "stable" and res2.stable_boxes
    rng = np.random.default_rng(0)
    for b in res2.stable_boxes + res.stable_boxes:
        for _ in range(30):
            pt = {k: lo + (hi - lo) * rng.random() for k, (lo, hi) in b.items()}
            assert _max_real(m, **pt) < 0


def test_margin_closed_form():
    m = cubic(a=6.0, b=11.0, c=6.0)                  # (s+1)(s+2)(s+3)
    pt = {"a": (6.0, 6.0), "b": (11.0, 11.0), "c": (6.0, 6.0)}
    assert robust_stability(m, pt, margin=0.99).verdict == "stable"
    res = robust_stability(m, pt, margin=1.01)
    assert res.verdict == "unstable" and res.max_real == pytest.approx(-1.0, abs=1e-9)
    box = {"a": (5.9, 6.1), "b": (10.9, 11.1), "c": (5.9, 6.1)}
    assert robust_stability(m, box, margin=0.8).verdict == "stable"


def test_box_bad_input():
    m = cubic()
    with pytest.raises(ValueError, match="empty or reversed"):
        robust_stability(m, {"a": (3.0, 1.0)})
    with pytest.raises(ValueError, match="unknown parameter"):
        robust_stability(m, {"zz": (1.0, 2.0)})
    with pytest.raises(ValueError, match="outside the box"):
        robust_stability(m, {"a": (2.5, 3.0)})
    with pytest.raises(ValueError, match="both in the box and fixed"):
        robust_stability(m, {"a": (1.0, 3.0)}, a=2.0)
    with pytest.raises(ValueError, match="not finite"):
        robust_stability(m, {"a": (np.nan, 3.0)})
    mm = Model("drop")
    mass, k = mm.param("mu", 1.0), mm.param("k", 1.0)
    mm.second_order([[mass]], [[1.0]], [[k]])
    with pytest.raises(ValueError, match="degree"):
        robust_stability(mm, {"mu": (-0.5, 2.0)})


# ---------------------------------------------------------------- radius
def test_radius_cubic_closed_form():
    """a = 2(1 +- r), b = 3(1 +- r), c = 1 +- r: stable iff 6 (1 - r)^2 > 1 + r, i.e. r < 1/2."""
    m = cubic(2.0, 3.0, 1.0)
    r = stability_radius(m, ["a", "b", "c"], tol=1e-3, r_max=0.9)
    assert float(r) == pytest.approx(0.5, abs=2e-3)
    assert r.bracket[0] <= 0.5 + 1e-12 <= r.bracket[1] + 1e-3
    cx = r.counterexample
    assert cx is not None and cx["a"] * cx["b"] <= cx["c"] + 1e-12
    assert isinstance(r.proven, RobustResult) and r.proven.verdict == "stable"


def test_servo_body_small_box_proven():
    """12th-order servo_body_6dof loop, six plant factors +-5 %: proven, and no sampled plant
    of the box is unstable (eigenvalues)."""
    from cases import servo_body_6dof as sb

    mdl = sb.build()
    box = {f: (0.95, 1.05) for f in sb.FACTORS}
    res = robust_stability(mdl, box, max_boxes=50)
    assert res.verdict == "stable"
    rng = np.random.default_rng(2)
    for _ in range(40):
        pt = {f: rng.uniform(0.95, 1.05) for f in sb.FACTORS}
        assert _max_real(mdl, **pt) < 0


# ---------------------------------------------------------------- enclosures
def test_poly_error_bound_against_exact_rationals():
    """The expansion's rounding bound holds: coefficients of (c1 x + c2 y - c3)^5 with
    awkward floats, against the exact expansion in Fractions (multinomial theorem)."""
    from fractions import Fraction
    from math import factorial

    from workbench.symbolic.polynomials import sx_to_poly

    c1, c2, c3 = 0.1, 1 / 3, 2.0 ** 0.5
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    p = sx_to_poly((c1 * x + c2 * y - c3) ** 5, [x, y])
    F = [Fraction(c1), Fraction(c2), Fraction(-c3)]
    bound = p.error_bound()
    for i in range(6):
        for j in range(6 - i):
            k = 5 - i - j
            exact = Fraction(factorial(5), factorial(i) * factorial(j) * factorial(k)) * F[0] ** i * F[1] ** j * F[2] ** k
            got = p.terms.get((i, j), 0.0)
            assert abs(Fraction(got) - exact) <= Fraction(bound) * Fraction(p.mag.get((i, j), 0.0))


def test_bernstein_range_encloses_samples():
    from workbench.robust import bernstein_range
    from workbench.symbolic.polynomials import sx_to_poly

    x, y, z = (ca.SX.sym(n) for n in "xyz")
    expr = x ** 3 * y - 2 * x * z ** 2 + 0.7 * y * z - 1.3
    p = sx_to_poly(expr, [x, y, z])
    lo, hi = np.array([-1.0, 0.5, -2.0]), np.array([0.5, 2.0, 1.0])
    r0, r1 = bernstein_range(p, lo, hi)
    f = ca.Function("f", [x, y, z], [expr])
    rng = np.random.default_rng(3)
    pts = lo[:, None] + (hi - lo)[:, None] * rng.random((3, 4000))
    v = np.array(f(pts[0], pts[1], pts[2])).ravel()
    assert r0 <= v.min() and v.max() <= r1


def test_zero_exclusion_route_high_degree():
    """Degree 10 (beyond the Lienard-Chipart route): five decoupled oscillators
    s^2 + 2 z w s + w^2 with w_k = k (1 + q_k) (q1, q4 uncertain); one damping z = 0.3 + d. Proven for d in
    [-0.1, 0.1] (every plant has z >= 0.2); refuted for d in [-0.5, 0.1] (z < 0 below
    d = -0.3), with the counterexample's eigenvalues."""
    m = Model("five")
    qs = [m.param(f"q{k}", 0.0) for k in range(1, 6)]
    d = m.param("d", 0.0)
    blocks = []
    for k, q in enumerate(qs, start=1):
        w = k * (1 + q)
        blocks.append(ca.vertcat(ca.horzcat(0, 1), ca.horzcat(-w * w, -2 * (0.3 + d) * w)))
    m.state_space(ca.diagcat(*blocks))
    box = {"q1": (-0.1, 0.1), "q4": (-0.1, 0.1), "d": (-0.1, 0.1)}
    res = robust_stability(m, box, max_boxes=200)
    assert res.verdict == "stable" and res.method["zero exclusion/bernstein"] > 0
    rng = np.random.default_rng(5)
    for _ in range(50):
        pt = {k: rng.uniform(*v) for k, v in box.items()}
        assert _max_real(m, **pt) < 0
    res = robust_stability(m, box | {"d": (-0.5, 0.1)}, max_boxes=400)
    assert res.verdict == "unstable" and res.counterexample["d"] <= -0.3
    assert _max_real(m, **res.counterexample) >= 0


# ---------------------------------------------------------------- fixed parameters, many parameters
def _damped_oscillator() -> Model:
    """m x'' + 2 zeta sqrt(k m) x' + k x = 0: polynomial in zeta; sqrt(k m) of the fixed k, m."""
    m = Model("zeta_osc")
    mass, k, zeta = m.param("m", 2.0, "kg"), m.param("k", 8.0, "N/m"), m.param("zeta", 0.1)
    m.second_order([[mass]], [[2 * zeta * ca.sqrt(k * mass)]], [[k]])
    return m


def test_sqrt_of_fixed_parameters_is_polynomial_in_the_box():
    """The charpoly m s^2 + 2 zeta sqrt(k m) s + k is polynomial in zeta: the fixed k, m inside
    the sqrt are constants. Closed form: stable iff zeta > 0."""
    m = _damped_oscillator()
    assert robust_stability(m, {"zeta": (0.05, 0.5)}).verdict == "stable"
    res = robust_stability(m, {"zeta": (-0.2, 0.5)})
    assert res.verdict == "unstable" and res.counterexample["zeta"] <= 0
    # a margin: roots -zeta w0 +- ..., w0 = 2 rad/s: Re s < -0.15 iff zeta > 0.075 (zeta < 1)
    assert robust_stability(m, {"zeta": (0.08, 0.5)}, margin=0.15).verdict == "stable"
    assert robust_stability(m, {"zeta": (0.07, 0.5)}, margin=0.15).verdict == "unstable"
    # a boxed parameter inside the sqrt is still refused
    with pytest.raises(ValueError, match="not polynomial"):
        robust_stability(m, {"k": (7.0, 9.0)})


def _monic(coeffs) -> Model:
    """Companion form of s^n + a1 s^(n-1) + ... + an, one parameter a_k per coefficient."""
    n = len(coeffs)
    m = Model(f"monic{n}")
    a = [m.param(f"a{k + 1}", float(c)) for k, c in enumerate(coeffs)]
    rows = [ca.horzcat(*[1 if j == i + 1 else 0 for j in range(n)]) for i in range(n - 1)]
    m.state_space(ca.vertcat(*rows, ca.horzcat(*[-a[n - 1 - j] for j in range(n)])))
    return m


def _kharitonov_margin(a: np.ndarray) -> float:
    """The largest r with the interval polynomial a_k (1 +- r) (a_0 = 1 fixed) Hurwitz, by
    bisection on the exact Kharitonov test."""
    lo, hi = 0.0, 1.0
    for _ in range(40):
        r = 0.5 * (lo + hi)
        ok = kharitonov(np.concatenate([[1.0], a * (1 - r)]), np.concatenate([[1.0], a * (1 + r)])).verdict
        lo, hi = (r, hi) if ok == "stable" else (lo, r)
    return lo


@pytest.mark.parametrize("which", ["butterworth8", "roots1to8"])
def test_eight_parameter_box_beyond_its_kharitonov_margin_is_refuted_at_a_vertex(which):
    """A relative box 1.1 times the Kharitonov stability margin of the coefficients of a
    degree-8 polynomial (8 parameters, more than the corners that are all probed): a
    Kharitonov polynomial of the box is unstable, so a vertex is. It is found before any
    subdivision, and verified independently: inside the box, numpy's roots of its polynomial
    in the right half plane."""
    import scipy.signal

    if which == "butterworth8":
        a = scipy.signal.butter(8, 1.0, analog=True)[1][1:]
    else:
        a = np.poly(-np.arange(1.0, 9.0))[1:]
    r = 1.1 * _kharitonov_margin(a)
    m = _monic(a)
    box = {f"a{k + 1}": (c * (1 - r), c * (1 + r)) for k, c in enumerate(a)}
    res = robust_stability(m, box, max_boxes=200)
    assert res.verdict == "unstable" and res.boxes_examined == 0
    cex = res.counterexample
    assert all(box[n][0] <= v <= box[n][1] for n, v in cex.items())
    roots = np.roots(np.concatenate([[1.0], [cex[f"a{k + 1}"] for k in range(8)]]))
    assert roots.real.max() > 0 and res.max_real == pytest.approx(roots.real.max(), rel=1e-6, abs=1e-9)
    # inside the margin (0.9 of it) the same box shape is not refuted
    r_in = 0.9 * r / 1.1
    box_in = {f"a{k + 1}": (c * (1 - r_in), c * (1 + r_in)) for k, c in enumerate(a)}
    assert robust_stability(m, box_in, max_boxes=1).verdict != "unstable"


@pytest.mark.parametrize("call, name", [
    (lambda m: robust_stability(m, {"a": (1.5, 2.5)}, margin="0.1"), "margin"),
    (lambda m: robust_stability(m, {"a": (1.5, 2.5)}, tol="0.01"), "tol"),
    (lambda m: robust_stability(m, {"a": (1.5, 2.5)}, max_boxes="10"), "max_boxes"),
    (lambda m: stability_radius(m, ["a"], r_max="0.5"), "r_max"),
    (lambda m: stability_radius(m, ["a"], tol="0.1"), "tol"),
    (lambda m: stability_radius("cubic", ["a"]), "model"),
    (lambda m: robust_stability("cubic", {"a": (1.5, 2.5)}), "model"),
])
def test_string_arguments_are_type_errors_naming_the_argument(call, name):
    with pytest.raises(TypeError, match=name):
        call(cubic())


def test_minors_expanded_once_per_coefficient_set_and_equal_to_the_closed_form():
    """The Lienard-Chipart polynomials of s^3 + a s^2 + b s + c are a_0 = 1, c, a and
    Delta_2 = a b - c. A second box over the same parameters reuses the expansion (a stability
    radius bisects over such boxes); another fixed c is a new coefficient set with its own minor."""
    from workbench.robust.box import prepare

    m = cubic()
    p1 = prepare(m, {"a": (1.5, 2.5), "b": (2.0, 4.0)})
    p2 = prepare(m, {"a": (1.9, 2.1), "b": (2.9, 3.1)})
    assert p2.lc is p1.lc
    p3 = prepare(m, {"a": (1.5, 2.5), "b": (2.0, 4.0)}, c=0.5)
    assert p3.lc is not p1.lc
    rng = np.random.default_rng(3)
    for prob, c in ((p1, 1.0), (p3, 0.5)):
        conds = dict(prob.lc)
        assert set(conds) == {"a_0", "a_3", "a_1", "Delta_2"}
        for a, b in rng.uniform((1.5, 2.0), (2.5, 4.0), size=(5, 2)):
            assert conds["Delta_2"]([a, b]) == pytest.approx(a * b - c, rel=1e-14)
            assert conds["a_3"]([a, b]) == pytest.approx(c, rel=1e-14)
            assert conds["a_1"]([a, b]) == pytest.approx(a, rel=1e-14)
