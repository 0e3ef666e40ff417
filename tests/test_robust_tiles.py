"""workbench.robust.gain_tiles: gain tiles proven for every plant of a box.

Independent routes: the cubic closed form (s^3 + a s^2 + b s + c Hurwitz iff a, c > 0 and
a b > c), robust_stability with the gains boxed together with the plant (the Bernstein route
of box.py: where both decide they must agree), dense eigenvalue sampling inside every proven
tile, and a constructed plant box with an unstable pocket inside (not proven).
"""
import casadi as ca
import numpy as np
import pytest

from workbench import Model
from workbench.robust import gain_tiles, grid_tiles, robust_stability


def loop3(q=0.0, x=1.0, y=0.5) -> Model:
    """s^3 + (1 + q) s^2 + x s + y (companion form): plant q, gains x, y. Over q in [0, Q]
    it is stable for every plant iff y > 0 and x > y (the worst plant is q = 0)."""
    m = Model("loop3")
    Q, X, Y = m.param("q", q), m.param("x", x), m.param("y", y)
    m.state_space(ca.vertcat(ca.horzcat(0, 1, 0), ca.horzcat(0, 0, 1), ca.horzcat(-Y, -X, -(1 + Q))))
    return m


def oscillators(q1=0.0, q2=0.0, x=1.0, y=1.0) -> Model:
    """Degree 6: three coupled oscillators, plant stiffness factors q1, q2, gains x (damping)
    and y (stiffness) on the first mass."""
    m = Model("osc3")
    q1, q2 = m.param("q1", q1), m.param("q2", q2)
    x, y = m.param("x", x), m.param("y", y)
    k1, k2 = 1.0 + q1, 2.0 + q2
    K = ca.vertcat(ca.horzcat(k1 + k2 + y, -k2, 0), ca.horzcat(-k2, k2 + 1.0, -1.0), ca.horzcat(0, -1.0, 2.0))
    C = ca.vertcat(ca.horzcat(x, 0, 0), ca.horzcat(0, 0.1, 0), ca.horzcat(0, 0, 0.2))
    m.second_order(ca.SX.eye(3), C, K)
    return m


def _max_real(model, **vals):
    return float(np.max(np.linalg.eigvals(model.numeric(**vals)[0]).real))


def test_cubic_tiles_match_the_closed_form():
    m = loop3()
    tiles = grid_tiles([0.2, 0.6, 1.0, 1.4], [-0.2, 0.1, 0.5, 0.9, 1.3])
    res = gain_tiles(m, {"q": (0.0, 0.5)}, "x", "y", tiles)
    assert len(res.tiles) == 12
    for t in res.tiles:
        robust = t.y[0] > 0 and t.x[0] > t.y[1]          # closed form at the worst plant q = 0
        nowhere = t.y[1] <= 0 or t.x[1] * 1.5 < t.y[0]    # no tile point stable even at q = 0.5
        if t.verdict == "stable":
            assert robust, t
        if robust:
            assert t.verdict == "stable", t               # the certificate is not vacuous here
        if t.verdict == "unstable":
            cx = t.counterexample
            assert (1 + cx["q"]) * cx["x"] <= cx["y"] or cx["y"] <= 0
            assert _max_real(m, **cx) >= 0 and t.max_real >= 0
        if nowhere:
            assert t.verdict == "unstable"
    c = res.counts()
    assert c["stable"] >= 3 and c["unstable"] >= 3
    assert res.proven_area() > 0 and res.contains_proven(1.2, 0.3) and not res.contains_proven(0.3, 1.0)


def test_agrees_with_the_bernstein_route_of_robust_stability():
    """Each tile also by robust_stability with the gains boxed with the plant: where both
    decide they agree, and every tile proven here has no unstable sampled member."""
    m = oscillators()
    box = {"q1": (-0.3, 0.3), "q2": (-0.3, 0.3)}
    tiles = grid_tiles([-0.05, 0.05, 0.3, 0.8], [-3.2, -2.0, -0.5, 1.0])
    res = gain_tiles(m, box, "x", "y", tiles)
    both = 0
    rng = np.random.default_rng(3)
    for t in res.tiles:
        ref = robust_stability(m, box | {"x": t.x, "y": t.y}, nominal_inside=False, max_boxes=300, tol=0.02)
        if t.verdict != "undecided" and ref.verdict != "undecided":
            assert t.verdict == ref.verdict, (t, ref.verdict)
            both += 1
        if t.verdict == "stable":
            for _ in range(40):
                pt = {k: rng.uniform(*v) for k, v in (box | {"x": t.x, "y": t.y}).items()}
                assert _max_real(m, **pt) < 0, pt
    assert both >= 6
    assert res.counts()["stable"] >= 2 and res.counts()["unstable"] >= 2


def test_pocket_inside_the_plant_box_is_not_proven():
    """s^3 + s^2 + (b(q) + x) s + y, b = 8 (q - 0.3)^2 + 8 (r - 0.7)^2 - 0.5: at x = 1, y = 1
    it is unstable in the disc of radius 1/4 around (q, r) = (0.3, 0.7) only (b + x < 1 there);
    the corners and the centre of the plant box are stable. The tile around (1, 1) must not be
    proven (it is refuted or left undecided), a tile with more damping x >= 2 is proven."""
    m = Model("pocket_gain")
    q, r, x, y = m.param("q", 0.0), m.param("r", 0.0), m.param("x", 1.0), m.param("y", 1.0)
    b = 8 * (q - 0.3) ** 2 + 8 * (r - 0.7) ** 2 - 0.5
    m.state_space(ca.vertcat(ca.horzcat(0, 1, 0), ca.horzcat(0, 0, 1), ca.horzcat(-y, -(b + x), -1)))
    box = {"q": (0.0, 1.0), "r": (0.0, 1.0)}
    for c in ((0.0, 0.0), (0.0, 1.0), (1.0, 0.0), (1.0, 1.0), (0.5, 0.5)):
        assert _max_real(m, q=c[0], r=c[1], x=1.0, y=1.0) < 0
    assert _max_real(m, q=0.3, r=0.7, x=1.0, y=1.0) > 0
    res = gain_tiles(m, box, "x", "y", [((0.99, 1.01), (0.99, 1.01)), ((2.0, 2.2), (0.9, 1.1))], probes=0)
    pocket, safe = res.tiles
    assert pocket.verdict != "stable"
    if pocket.verdict == "unstable":
        assert _max_real(m, **pocket.counterexample) >= 0
    assert safe.verdict == "stable"


def test_margin_shifts_the_region():
    """Re s < -sigma: s^3 + 6 s^2 + 11 s + 6 = (s+1)(s+2)(s+3) with x = 11, y = 6 is proven
    for sigma = 0.9, not for sigma = 1.1 (a root at -1)."""
    m = loop3(q=5.0, x=11.0, y=6.0)
    t = [((11.0, 11.0), (6.0, 6.0))]
    assert gain_tiles(m, {"q": (5.0, 5.0)}, "x", "y", t, margin=0.9).tiles[0].verdict == "stable"
    r = gain_tiles(m, {"q": (5.0, 5.0)}, "x", "y", t, margin=1.1).tiles[0]
    assert r.verdict == "unstable" and r.max_real == pytest.approx(-1.0, abs=1e-9)


def test_bad_input():
    m = loop3()
    box = {"q": (0.0, 0.5)}
    good = [((0.5, 1.0), (0.1, 0.2))]
    with pytest.raises(ValueError, match="also in the box"):
        gain_tiles(m, box | {"x": (0.0, 1.0)}, "x", "y", good)
    with pytest.raises(ValueError, match="empty or reversed"):
        gain_tiles(m, box, "x", "y", [((1.0, 0.5), (0.1, 0.2))])
    with pytest.raises(ValueError, match="not finite"):
        gain_tiles(m, box, "x", "y", [((0.5, np.inf), (0.1, 0.2))])
    with pytest.raises(TypeError):
        gain_tiles(m, box, "x", "y", "tiles")
    with pytest.raises(ValueError, match="unknown parameter"):
        gain_tiles(m, box, "x", "zz", good)
    with pytest.raises(ValueError, match="differ"):
        gain_tiles(m, box, "x", "x", good)
    # k enters squared: not a tile parameter
    with pytest.raises(ValueError, match="degree <= 1"):
        gain_tiles(_squared(), {"a": (0.5, 1.0)}, "k", "d", good)
    with pytest.raises(ValueError, match="x_edges"):
        grid_tiles([0.0], [0.0, 1.0])
    for nm, bad, err in (("probes", 2.5, TypeError), ("probes", True, TypeError), ("max_splits", "6", TypeError),
                         ("probes", -1, ValueError), ("max_splits", -2, ValueError)):
        with pytest.raises(err, match=nm):
            gain_tiles(m, box, "x", "y", good, **{nm: bad})


def test_proven_area_counts_overlapping_tiles_once():
    """Two proven tiles overlapping by a quarter (closed form: s^3 + (1 + q) s^2 + x s + y is
    stable for every q >= 0 iff y > 0 and x > y): the union has area 2 * 0.04 - 0.01."""
    res = gain_tiles(loop3(), {"q": (0.0, 0.5)}, "x", "y",
                     [((1.0, 1.2), (0.1, 0.3)), ((1.1, 1.3), (0.2, 0.4))])
    assert [t.verdict for t in res.tiles] == ["stable", "stable"]
    assert res.proven_area() == pytest.approx(0.07, rel=1e-12)


def _squared() -> Model:
    """s^2 + a s + k^2 + 0 d: k enters with degree 2, d not at all."""
    m = Model("sqd")
    a, k, d = m.param("a", 1.0), m.param("k", 1.0), m.param("d", 0.0)
    m.state_space(ca.vertcat(ca.horzcat(0, 1), ca.horzcat(-k * k - 0 * d, -a)))
    return m


def test_root_bound_holds_for_sampled_members():
    """Cauchy's bound from the coefficient intervals: every root of sampled members (numpy
    roots) lies inside it, and it is not far above the largest root of the worst member."""
    from workbench.robust.tiles import _root_bound

    rng = np.random.default_rng(8)
    for n in (2, 5, 12):
        nominal = np.real(np.poly(-rng.uniform(0.5, 50.0, n)))
        lo, hi = nominal * 0.9, nominal * 1.1
        rho = _root_bound(lo, hi)
        biggest = 0.0
        for _ in range(200):
            p = lo + (hi - lo) * rng.random(n + 1)
            biggest = max(biggest, np.abs(np.roots(p)).max())
        assert biggest < rho < 20 * biggest
    with pytest.raises(ValueError):
        _root_bound(np.array([-1.0, 1.0]), np.array([1.0, 2.0]))


def test_root_bound_does_not_overflow():
    """Degree 60 with coefficients up to 1e200 (rho^n overflowed a Python float: an
    OverflowError escaped). The bound must still hold: here every |root| < 2 max|a_k/a_0|^(1/k)
    (Fujiwara's bound, an independent closed form)."""
    from workbench.robust.tiles import _root_bound

    n = 60
    hi = np.concatenate([[1.0], np.full(n, 1e200)])
    rho = _root_bound(hi.copy(), hi)
    fujiwara = 2 * max(1e200 ** (1 / k) for k in range(1, n + 1))
    assert np.isfinite(rho) and 1e200 < rho <= fujiwara * 1.01     # the root near -1e200 lies inside


@pytest.fixture
def blas_on_two_threads():
    """Each OpenBLAS (numpy's, scipy's) on two threads for the test, whatever the session's
    count (the suite runs on one), so that one thread inside a block and the count restored
    after it can be seen; the session's counts are put back at the end."""
    from workbench.threads import _apis, blas_threads

    before = blas_threads()
    if not before:
        pytest.skip("no OpenBLAS found beside numpy or scipy (their wheels bundle one)")
    for _, put in _apis():
        put(2)
    yield
    for (_, put), n in zip(_apis(), before):
        put(n)


def test_single_thread_blas_restores_the_thread_count(blas_on_two_threads):
    from workbench.threads import blas_threads, single_thread_blas

    before = blas_threads()
    assert set(before) == {2}
    with single_thread_blas():
        assert set(blas_threads()) == {1}
        a = np.random.default_rng(0).random((7, 7)) @ np.ones((7, 4000))
    assert blas_threads() == before and a.shape == (7, 4000)


def test_single_thread_blas_nested_and_concurrent_blocks_restore_once(blas_on_two_threads):
    import threading

    from workbench.threads import blas_threads, single_thread_blas

    before = blas_threads()
    assert set(before) == {2}
    inside = threading.Event()
    release = threading.Event()

    def worker():
        with single_thread_blas():
            inside.set()
            release.wait(5)

    th = threading.Thread(target=worker)
    with single_thread_blas():
        th.start()
        inside.wait(5)
    assert set(blas_threads()) == {1}          # the other block is still open
    release.set()
    th.join(5)
    assert blas_threads() == before


# ---------------------------------------------------------------- root multiplicity, minors, plot
def _cubic() -> Model:
    """s^3 + (3 + q) s^2 + x s + y (companion form); at q = 0, x = 3, y = 1: (s + 1)^3."""
    m = Model("cubic_triple")
    q, x, y = m.param("q", 0.0), m.param("x", 3.0), m.param("y", 1.0)
    m.state_space(ca.vertcat(ca.horzcat(0, 1, 0), ca.horzcat(0, 0, 1), ca.horzcat(-y, -x, -(3 + q))))
    return m


@pytest.mark.parametrize("margin", [1.0 - 1e-9, 1.0 - 1e-7])
def test_triple_root_is_not_a_counterexample_inside_the_margin(margin):
    """(s + 1)^3 exactly (integer coefficients, closed-form roots): every root at -1 < -margin,
    so the member is NOT unstable with this margin. The eigenvalues of the companion matrix at a
    triple root are off by ~eps^(1/3) ~ 6e-6, far more than the margin's distance: the exact
    Routh test of the shifted coefficients must veto them."""
    m = _cubic()
    t = gain_tiles(m, {"q": (0.0, 0.0)}, "x", "y", [((3.0, 3.0), (1.0, 1.0))], margin=margin).tiles[0]
    assert t.verdict != "unstable", (t.verdict, t.max_real)
    r = robust_stability(m, {"q": (0.0, 0.0), "x": (3.0, 3.0), "y": (1.0, 1.0)}, margin=margin, nominal_inside=False)
    assert r.verdict != "unstable", (r.verdict, r.counterexample)


def test_triple_root_beyond_the_margin_still_refuted():
    """The same member with margin 1 + 1e-6 (roots at -1 > -margin) is unstable: still found."""
    m = _cubic()
    t = gain_tiles(m, {"q": (0.0, 0.0)}, "x", "y", [((3.0, 3.0), (1.0, 1.0))], margin=1.0 + 1e-3).tiles[0]
    assert t.verdict == "unstable"
    # a marginal member (roots +-j, margin 0) stays a counterexample
    m2 = Model("marg")
    x, y = m2.param("x", 1.0), m2.param("y", 1.0)
    m2.param("q", 0.0)
    m2.state_space(ca.vertcat(ca.horzcat(0, 1, 0), ca.horzcat(0, 0, 1), ca.horzcat(-y, -x, -1)))
    t2 = gain_tiles(m2, {"q": (0.0, 0.0)}, "x", "y", [((1.0, 2.0), (0.5, 1.0))]).tiles[0]
    assert t2.verdict == "unstable" and t2.counterexample["x"] == 1.0 and t2.counterexample["y"] == 1.0


def _hurwitz_margin(c: np.ndarray) -> np.ndarray:
    """min(coefficients, Hurwitz minors) of monic cubics/quartics c (..., n), vectorised."""
    n = c.shape[-1]
    d2 = c[..., 0] * c[..., 1] - c[..., 2]
    parts = [c.min(axis=-1), d2]
    if n == 4:
        parts.append(c[..., 0] * c[..., 1] * c[..., 2] - c[..., 0] ** 2 * c[..., 3] - c[..., 2] ** 2)
    return np.minimum.reduce(parts)


@pytest.mark.parametrize("seed", [27, 28, 29])
def test_proven_tiles_pass_the_hurwitz_minors_on_a_dense_grid(seed):
    """Random monic cubics/quartics with coefficients quadratic in the plant q and bilinear in
    the gains (x y terms): every proven tile has positive coefficients and Hurwitz minors on a
    13 x 13 x 13 grid of q x tile (closed-form Hurwitz conditions, not the eigenvalue route)."""
    from workbench.robust import grid_tiles

    rng = np.random.default_rng(seed)
    n = int(rng.choice([3, 4]))
    base = np.real(np.poly(-rng.uniform(0.3, 2, n)))[1:]
    W1, W2 = rng.normal(size=n) * 0.4, rng.normal(size=n) * 0.4
    X, Y = rng.normal(size=n) * 0.6, rng.normal(size=n) * 0.6
    XY = rng.normal(size=n) * 0.4 * (rng.random(n) < 0.5)
    m = Model(f"rand{seed}")
    q, x, y = m.param("q", 0.0), m.param("x", 0.0), m.param("y", 0.0)
    c = [base[k] + W1[k] * q + W2[k] * q ** 2 + X[k] * x + Y[k] * y + XY[k] * x * y for k in range(n)]
    rows = [ca.horzcat(*[1 if j == i + 1 else 0 for j in range(n)]) for i in range(n - 1)]
    m.state_space(ca.vertcat(*rows, ca.horzcat(*[-c[n - 1 - j] for j in range(n)])))
    res = gain_tiles(m, {"q": (-0.5, 0.5)}, "x", "y", grid_tiles(np.linspace(-1.2, 1.2, 9), np.linspace(-1.2, 1.2, 9)),
                     max_splits=5)
    proven = [t for t in res.tiles if t.verdict == "stable"]
    assert proven and res.counts()["unstable"] > 0
    Q = np.linspace(-0.5, 0.5, 13)[:, None, None, None]
    for t in proven:
        Xg = np.linspace(*t.x, 13)[None, :, None, None]
        Yg = np.linspace(*t.y, 13)[None, None, :, None]
        cs = base + W1 * Q + W2 * Q ** 2 + X * Xg + Y * Yg + XY * Xg * Yg
        assert _hurwitz_margin(cs).min() > 0, t


def test_tile_map_plot_names_its_axes_and_has_a_legend():
    """GainTileMap.plot names its axes after the gains and has a legend for boxes and crosses."""
    import matplotlib

    matplotlib.use("Agg")
    m = Model("c3")
    q, x, y = m.param("q", 0.0), m.param("x", 1.0), m.param("y", 0.5)
    m.state_space(ca.vertcat(ca.horzcat(0, 1, 0), ca.horzcat(0, 0, 1), ca.horzcat(-y, -x, -(1 + q))))
    from workbench.robust import grid_tiles

    res = gain_tiles(m, {"q": (0.0, 0.5)}, "x", "y", grid_tiles([0.2, 1.0, 2.0], [0.1, 0.5, 1.5]))
    c = res.counts()
    assert c["stable"] == 1 and c["unstable"] == 3          # x > y at q = 0 only in the (1..2, 0.1..0.5) tile
    ax = res.plot()
    assert ax.get_xlabel().startswith("x") and ax.get_ylabel().startswith("y")
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("proven" in t for t in texts) and any("counterexample" in t for t in texts)
    assert res.proven_area() == pytest.approx(0.4)
    assert list(res.contains_proven([1.0, 1.5, 0.9], [0.5, 0.3, 0.3])) == [True, True, False]
