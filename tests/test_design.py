"""workbench.design.optimize against closed forms, Den Hartog's bounds and a brute-force grid.

The classical absorber: primary m1 = k1 = 1 (undamped) under a force F, absorber of mass
mu, tuning f = w_a / w_1 (w_a = sqrt(k2 / m2)) and damping ratio zeta = c2 / (2 m2 w_a);
output the primary displacement x1. Minimising the H2 norm (mean-square x1 under white
force noise; the norm's normalisation does not move the optimum) gives
f = sqrt(1 + mu/2) / (1 + mu), zeta = sqrt(mu (4 + 3 mu) / (8 (1 + mu)(2 + mu)))
(Warburton 1982, Earthq. Eng. Struct. Dyn. 10, Table I, force on an undamped primary;
Asami, Nishihara & Baz 2002, J. Vib. Acoust. 124, eq. (43)). For the peak |x1 k1 / F| Den
Hartog's fixed points give the lower bound sqrt(1 + 2/mu) for every damped absorber; his
design f = 1/(1 + mu), zeta = sqrt(3 mu / (8 (1 + mu)^3)) is a feasible upper bound.
Reference routes in this file use numpy on matrices built here, not the optimiser's code.
"""
from __future__ import annotations

import inspect
import itertools

import casadi as ca
import numpy as np
import pytest
import scipy.linalg

from workbench import Model, ParameterError
from workbench.design import DesignError, DesignResult, optimize

BOX = {"f": (0.5, 1.2), "zeta": (0.005, 0.5)}


def absorber(mu: float, f: float = 1.0, zeta: float = 0.1, c1: float = 0.0) -> Model:
    m = Model("absorber")
    mu_, f_, z_ = m.param("mu", mu), m.param("f", f), m.param("zeta", zeta)
    c1_ = m.param("c1", c1, "N s/m")
    m.input("F")
    k2, c2 = mu_ * f_ ** 2, 2 * z_ * mu_ * f_
    m.coordinates("x1 x2")
    M = ca.diag(ca.vertcat(1, mu_))
    K = ca.vertcat(ca.horzcat(1 + k2, -k2), ca.horzcat(-k2, k2))
    C = ca.vertcat(ca.horzcat(c1_ + c2, -c2), ca.horzcat(-c2, c2))
    q = m.second_order(M, C, K, B=ca.vertcat(1, 0))
    m.output("x1", q[0])
    m.output("stroke", q[1] - q[0])
    return m


# ------------------------------------------- every returned design meets its margin exactly
_OPTIONS = set(inspect.signature(optimize).parameters) - {"fixed"}


def _margin_checked(fn):
    """``optimize`` that checks each successful result: every root of every vertex, at 40
    digits (mpmath), has Re s < -margin."""
    def run(model, over, objective, **kw):
        res = fn(model, over, objective, **kw)
        if res.success:
            fixed = {k: v for k, v in kw.items() if k not in _OPTIONS}
            robust = kw.get("robust") or {}
            for vertex in itertools.product(*robust.values()):
                vals = {**fixed, **dict(zip(robust, vertex)), **res.values}
                worst = max(float(r.real) for r in _roots_mp(model, **vals))
                assert worst < -res.margin, f"{vals}: a root at Re s = {worst} >= -{res.margin}"
        return res
    return run


@pytest.fixture(autouse=True)
def _every_design_meets_its_margin(monkeypatch):
    import importlib

    pareto_module = importlib.import_module("workbench.design.pareto")   # the package's `pareto` is the function
    monkeypatch.setitem(globals(), "optimize", _margin_checked(optimize))
    monkeypatch.setattr(pareto_module, "optimize", _margin_checked(pareto_module.optimize))


# ------------------------------------------------------------- independent reference routes
def _abcd(mu, f, z):
    """State matrices of the absorber, built directly (x = [x1, x2, x1', x2']); for arrays f, z
    (one shape) A is a stack of matrices, one per point."""
    f, z = np.asarray(f, dtype=float), np.asarray(z, dtype=float)
    k2, c2 = mu * f ** 2, 2 * z * mu * f
    Minv = np.diag([1.0, 1.0 / mu])
    K = np.stack([np.stack([1 + k2, -k2], -1), np.stack([-k2, k2], -1)], -2)
    C = np.stack([np.stack([c2, -c2], -1), np.stack([-c2, c2], -1)], -2)
    A = np.zeros(k2.shape + (4, 4))
    A[..., :2, 2:] = np.eye(2)
    A[..., 2:, :2] = -Minv @ K
    A[..., 2:, 2:] = -Minv @ C
    B = np.array([[0.0], [0.0], [1.0], [0.0]])
    Cy = np.array([[1.0, 0.0, 0.0, 0.0]])
    return A, B, Cy


def _x1_gain(mu, f, z, w):
    """|X1 / F| of the 2-DOF absorber in closed form (Den Hartog)."""
    k2, c2 = mu * f ** 2, 2 * z * mu * f
    num = k2 - mu * w ** 2 + 1j * w * c2
    den = (1 - w ** 2) * (k2 - mu * w ** 2 + 1j * w * c2) - mu * w ** 2 * (k2 + 1j * w * c2)
    return np.abs(num / den)


def _grid_peak(mu, f, z):
    w = np.linspace(0.3, 2.0, 200001)
    return float(_x1_gain(mu, f, z, w).max())


# ------------------------------------------------------------------------ H2 closed form
@pytest.mark.parametrize("mu", [0.01, 0.05, 0.2])
def test_h2_matches_closed_form(mu):
    res = optimize(absorber(mu), BOX, "h2", output="x1", input="F")
    assert isinstance(res, DesignResult) and res.success, res.status
    f_opt = np.sqrt(1 + mu / 2) / (1 + mu)
    z_opt = np.sqrt(mu * (4 + 3 * mu) / (8 * (1 + mu) * (2 + mu)))
    print(f"mu={mu}: f {res.values['f']:.8f} (closed form {f_opt:.8f}), "
          f"zeta {res.values['zeta']:.8f} (closed form {z_opt:.8f})")
    assert res.values["f"] == pytest.approx(f_opt, rel=1e-4)
    assert res.values["zeta"] == pytest.approx(z_opt, rel=1e-4)
    # the reported norm against the frequency integral (1/pi) int_0^inf |G|^2 dw
    w = np.concatenate([np.linspace(0, 3, 300001), np.geomspace(3, 3e3, 20001)[1:]])
    g2 = _x1_gain(mu, res.values["f"], res.values["zeta"], w) ** 2
    h2 = np.sqrt(np.trapezoid(g2, w) / np.pi)
    assert res.objective == pytest.approx(h2, rel=1e-4)
    assert res.abscissa < 0
    # the nominal design (f = 1, zeta = 0.1) is worse
    assert res.nominal_objective > res.objective


# ------------------------------------------------------------------------ peak: Den Hartog
@pytest.mark.parametrize("mu", [0.05, 0.2])
def test_peak_between_den_hartog_bounds(mu):
    res = optimize(absorber(mu), BOX, "peak", output="x1", input="F")
    assert res.success, res.status
    lower = np.sqrt(1 + 2 / mu)
    f_dh, z_dh = 1 / (1 + mu), np.sqrt(3 * mu / (8 * (1 + mu) ** 3))
    upper = _grid_peak(mu, f_dh, z_dh)
    mine = _grid_peak(mu, res.values["f"], res.values["zeta"])
    print(f"mu={mu}: fixed-point bound {lower:.6f} <= optimum {res.objective:.6f} "
          f"(grid {mine:.6f}) <= Den Hartog design {upper:.6f}")
    assert lower * (1 - 1e-9) <= res.objective <= upper
    # the reported peak is the true peak (a 2e5-point grid below it, to its resolution)
    assert mine <= res.objective * (1 + 1e-9)
    assert mine == pytest.approx(res.objective, rel=1e-6)


# ------------------------------------------------------------------------ brute-force grid
def test_grid_agrees_with_margin_constrained_optimum():
    """H2 of x1 for mu = 0.2 with margin 0.1 1/s (active: the free optimum decays at 0.076 1/s).
    Grid: eigenvalues for feasibility, a Kronecker-form Lyapunov solve for the norm."""
    mu, margin = 0.2, 0.1
    res = optimize(absorber(mu), BOX, "h2", output="x1", input="F", margin=margin)
    assert res.success, res.status
    fs, zs = np.linspace(0.75, 0.95, 201), np.linspace(0.15, 0.35, 201)
    F, Z = np.meshgrid(fs, zs, indexing="ij")
    A, B, _ = _abcd(mu, F.ravel(), Z.ravel())
    abscissa = np.linalg.eigvals(A).real.max(axis=1)
    n = 4
    I = np.eye(n)
    L = np.einsum("ij,bkl->bikjl", I, A).reshape(-1, n * n, n * n) + \
        np.einsum("bij,kl->bikjl", A, I).reshape(-1, n * n, n * n)
    BB = (B @ B.T).ravel()
    P = np.linalg.solve(L, np.broadcast_to(-BB, (len(A), n * n))[..., None])[..., 0].reshape(-1, n, n)
    J = np.sqrt(P[:, 0, 0])
    J[abscissa > -margin] = np.inf
    k = int(np.argmin(J))
    f_g, z_g = F.ravel()[k], Z.ravel()[k]
    print(f"optimizer f={res.values['f']:.5f} zeta={res.values['zeta']:.5f} H2={res.objective:.6f}; "
          f"grid f={f_g:.5f} zeta={z_g:.5f} H2={J[k]:.6f}")
    step_f, step_z = fs[1] - fs[0], zs[1] - zs[0]
    assert abs(res.values["f"] - f_g) <= 1.5 * step_f
    assert abs(res.values["zeta"] - z_g) <= 1.5 * step_z
    assert res.objective <= J[k] * (1 + 1e-9)
    assert J[k] - res.objective < 1e-3 * res.objective
    # the optimizer's point is feasible by eigenvalues, on the margin (the constraint is active)
    ab = np.linalg.eigvals(_abcd(mu, res.values["f"], res.values["zeta"])[0]).real.max()
    assert -margin - 1e-4 <= ab <= -margin + 1e-7
    assert min(res.stability_conditions.values()) >= -1e-8


# ------------------------------------------------------------------------ robust, multistart, rest
def test_robust_vertices_hold_and_worst_vertex_is_reported():
    res = optimize(absorber(0.05, c1=0.02), {"f": (0.7, 1.2), "zeta": (0.02, 0.4)}, "h2", output="x1",
                   input="F", robust={"c1": (0.0, 0.04)}, margin=0.005)
    assert res.success, res.status
    f, z = res.values["f"], res.values["zeta"]
    worst = 0.0
    for c1 in (0.0, 0.04):
        A, B, C = _abcd(0.05, f, z)
        A[2, 2] -= c1
        assert np.linalg.eigvals(A).real.max() <= -0.005 + 1e-7
        P = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
        worst = max(worst, float(np.sqrt((C @ P @ C.T)[0, 0])))
    assert res.objective == pytest.approx(worst, rel=1e-8)
    assert any(k.endswith("@v1") for k in res.stability_conditions)


def test_multistart_and_lhs_find_the_same_optimum():
    a = optimize(absorber(0.05), BOX, "h2", output="x1", input="F", starts=4)
    b = optimize(absorber(0.05), BOX, "h2", output="x1", input="F", starts=3, sampler="lhs")
    assert a.success and b.success
    assert len(a.starts) == 4
    assert a.values["f"] == pytest.approx(b.values["f"], rel=1e-6)


def test_expression_objective_and_rms_against_h2():
    mdl = absorber(0.05)
    f, z = mdl.symbol("f"), mdl.symbol("zeta")
    r = optimize(mdl, BOX, (f - 0.9) ** 2 + (z - 0.3) ** 2, output="x1", input="F")
    assert r.success and r.values["f"] == pytest.approx(0.9, abs=1e-6)
    assert r.values["zeta"] == pytest.approx(0.3, abs=1e-6)
    # rms under a flat one-sided PSD 1/pi over a wide band tends to the H2 norm
    h2 = optimize(mdl, BOX, "h2", output="x1", input="F")
    rms = optimize(mdl, BOX, "rms", output="x1", input="F", psd=lambda w: np.full_like(w, 1 / np.pi),
                   band=(1e-3, 1e3), n_freq=800)
    assert rms.success, rms.status
    assert rms.objective == pytest.approx(h2.objective, rel=1e-2)
    assert rms.values["f"] == pytest.approx(h2.values["f"], rel=1e-2)


def test_a_stalled_solve_is_polished_to_the_closed_form_optimum():
    """Ipopt stopped after 2 iterations: the point is not stationary, so it is polished (a
    warm Ipopt restart, then SLSQP) and verified; the result is Warburton's closed form."""
    mu = 0.05
    res = optimize(absorber(mu), BOX, "h2", output="x1", input="F", options={"ipopt.max_iter": 2})
    assert res.success and "Maximum_Iterations" in res.status and "polished" in res.status
    assert res.values["f"] == pytest.approx(np.sqrt(1 + mu / 2) / (1 + mu), rel=1e-5)
    assert res.values["zeta"] == pytest.approx(np.sqrt(mu * (4 + 3 * mu) / (8 * (1 + mu) * (2 + mu))), rel=1e-5)


def test_an_optimum_on_the_imaginary_axis_is_not_a_stable_design():
    """min c for m x'' + c x' + k x = F over c in [0, 2], margin 0: the infimum c = 0 (roots
    +-2j) is no stable design: success is False and no objective is reported."""
    m = Model("msd")
    c = m.param("c", 0.5, "N s/m")
    m.input("F")
    q = m.second_order([[1.0]], [[c]], [[4.0]], B=[[1.0]])
    m.output("x", q[0])
    res = optimize(m, {"c": (0.0, 2.0)}, m.symbols["c"] * 1.0, output="x", input="F")
    assert not res.success and np.isnan(res.objective)
    assert "imaginary axis" in res.status


@pytest.mark.parametrize("kwargs, exc, text", [
    (dict(over={"k9": (0, 1)}), ParameterError, "k9"),
    (dict(over={"f": (1.0, 0.5)}), ParameterError, "lo"),
    (dict(over={"f": (1.1, 1.5)}), ParameterError, "nominal"),
    (dict(output="x9"), ValueError, "x9"),
    (dict(input="Q"), ValueError, "Q"),
    (dict(margin=-1.0), ValueError, "margin"),
    (dict(margin=0.5), DesignError, "infeasible"),
    (dict(f=0.9), ParameterError, "fixed"),
    (dict(objective="hinf"), ValueError, "objective"),
    (dict(objective=3.0), TypeError, "objective"),
    (dict(starts=0), ValueError, "starts"),
    (dict(objective="rms"), ValueError, "psd"),
    (dict(band=(2.0, 1.0)), ValueError, "band"),
])
def test_bad_input(kwargs, exc, text):
    args = dict(over=BOX, objective="h2", output="x1", input="F")
    args.update(kwargs)
    mdl = absorber(0.2)
    with pytest.raises(exc, match=text):
        optimize(mdl, args.pop("over"), args.pop("objective"), **args)


def test_wrong_model_type():
    with pytest.raises(TypeError, match="Model"):
        optimize("absorber", BOX, "h2", output="x1", input="F")


def test_h2_with_feedthrough_is_refused():
    m = Model("ff")
    k = m.param("k", 1.0)
    m.input("u")
    m.state_space([[-k]], [[1.0]], [[1.0]], [[0.5]])
    with pytest.raises(ValueError, match="feedthrough"):
        optimize(m, {"k": (0.5, 2.0)}, "h2", output="x1", input="u")


def test_plot_landscape_and_response():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    res = optimize(absorber(0.2), BOX, "h2", output="x1", input="F", margin=0.05)
    ax = res.plot(n=12)
    assert ax.get_xlabel() == "f [-]" and ax.get_ylabel() == "zeta [-]"        # units (dimensionless)
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    for name, (lo, hi) in BOX.items():                 # the box and the optimum inside the axes
        lim = (x0, x1) if name == "f" else (y0, y1)
        assert lim[0] < lo and hi < lim[1] and lim[0] < res.values[name] < lim[1]
    one = optimize(absorber(0.2), {"zeta": (0.01, 0.5)}, "peak", output="x1", input="F")
    assert one.success
    ax = one.plot()
    assert len(ax.get_lines()) == 2
    plt.close("all")


def test_design_map_boundary_is_exact_and_fills_meet_the_frame():
    """The map's boundary max Re = -margin lies on the exact boundary (eigenvalues of the
    numeric A at its vertices, not the interpolated grid line), the fills reach the axes'
    frame and the figure has nothing check_figure finds."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from workbench.plotting import check_figure, tidy_figure

    margin = 0.05
    mdl = absorber(0.2)
    res = optimize(mdl, BOX, "h2", output="x1", input="F", margin=margin)
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    res.plot(ax=ax, n=10)
    (red,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("max Re")]
    xy = red.get_xydata()
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    inside = (xy[:, 0] > BOX["f"][0]) & (xy[:, 0] < BOX["f"][1]) & (xy[:, 1] > BOX["zeta"][0]) & \
        (xy[:, 1] < BOX["zeta"][1])
    assert inside.sum() >= 5
    for f, z in xy[inside]:
        A = mdl.numeric(f=f, zeta=z)[0]
        assert abs(np.max(np.linalg.eigvals(A).real) + margin) < 1e-5
    fills = [c for c in ax.collections if hasattr(c, "get_paths") and c.get_paths()]
    ext = np.vstack([p.vertices for c in fills for p in c.get_paths() if len(p.vertices)])
    assert np.allclose([ext[:, 0].min(), ext[:, 0].max()], ax.get_xlim())
    assert np.allclose([ext[:, 1].min(), ext[:, 1].max()], ax.get_ylim())
    fig.tight_layout()
    tidy_figure(fig)
    assert check_figure(fig, tight=True) == []
    plt.close(fig)
    # with no margin the legend states the boundary Re = 0 (no "-0")
    at_zero = optimize(mdl, BOX, "h2", output="x1", input="F", margin=0.0)
    fig, ax = plt.subplots()
    at_zero.plot(ax=ax, n=6)
    labels = ax.get_legend_handles_labels()[1]
    assert not any("−0 " in lab for lab in labels), labels
    assert "max Re λ = 0 (exact)" in labels or not any(lab.startswith("max Re") for lab in labels)
    plt.close(fig)


def test_robust_peak_worst_vertex():
    """Peak with an uncertain primary damper: the reported peak is the worst vertex's
    true peak (closed-form response on a dense grid here)."""
    res = optimize(absorber(0.1, c1=0.01), BOX, "peak", output="x1", input="F", robust={"c1": (0.0, 0.02)})
    assert res.success, res.status
    f, z = res.values["f"], res.values["zeta"]
    w = np.linspace(0.3, 2.0, 200001)
    worst = 0.0
    for c1 in (0.0, 0.02):
        k2, c2 = 0.1 * f ** 2, 2 * z * 0.1 * f
        Z2 = k2 - 0.1 * w ** 2 + 1j * w * c2
        den = (1 - w ** 2 + 1j * w * c1) * Z2 - 0.1 * w ** 2 * (k2 + 1j * w * c2)
        worst = max(worst, float(np.abs(Z2 / den).max()))
    assert res.objective == pytest.approx(worst, rel=1e-6)
    # the c1 = 0 vertex is the undamped primary: Den Hartog's fixed points bound it below
    assert res.objective >= np.sqrt(1 + 2 / 0.1) * (1 - 1e-9)


# ------------------------------------------------------------------ constraints on other outputs
def _h2_ref(mu, f, z, c1=0.0):
    """H2 norms (x1, stroke) by scipy's Lyapunov solver on matrices built here, and the
    spectral abscissa by eigenvalues (c1: primary damper)."""
    A, B, Cy = _abcd(mu, f, z)
    A = A.copy()
    A[2, 2] -= c1
    P = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    Cs = np.array([[-1.0, 1.0, 0.0, 0.0]])
    return (float(np.sqrt((Cy @ P @ Cy.T)[0, 0])), float(np.sqrt((Cs @ P @ Cs.T)[0, 0])),
            float(np.linalg.eigvals(A).real.max()))


def _grid_min(box: dict, fn, n: int, zooms: int = 3):
    """min of fn over a grid of the box (NaN = infeasible), zoomed in around the best point."""
    names = list(box)
    lo = np.array([box[k][0] for k in names], float)
    hi = np.array([box[k][1] for k in names], float)
    best, arg = np.inf, None
    for _ in range(zooms):
        axes = [np.linspace(a, b, n) for a, b in zip(lo, hi)]
        for pt in itertools.product(*axes):
            v = fn(dict(zip(names, pt)))
            if np.isfinite(v) and v < best:
                best, arg = v, np.array(pt)
        if arg is None:
            break
        half = (hi - lo) / (n - 1) * 2
        lo = np.maximum(np.array([box[k][0] for k in names]), arg - half)
        hi = np.minimum(np.array([box[k][1] for k in names]), arg + half)
    return best, arg


@pytest.mark.parametrize("three", [False, True])
def test_constrained_optimum_against_a_brute_force_grid(three):
    """min H2(x1) with H2(stroke) <= U (U = 0.8 of the unconstrained optimum's stroke) and
    margin 0.02: no feasible grid point beats the optimum, the zoomed grid comes within 1e-3
    of it, and the constraint holds and is active (scipy Lyapunov, eigenvalues)."""
    mu, margin = 0.1, 0.02
    box = dict(BOX, mu=(0.05, 0.2)) if three else dict(BOX)
    free = optimize(absorber(mu), box, "h2", output="x1", input="F", margin=margin)
    assert free.success, free.status
    U = 0.8 * _h2_ref(free.values.get("mu", mu), free.values["f"], free.values["zeta"])[1]
    res = optimize(absorber(mu), box, "h2", output="x1", input="F", margin=margin,
                   constraints=[("h2", "stroke", "F", U)])
    assert res.success, res.status
    v = dict(mu=mu) | res.values
    x1, stroke, ab = _h2_ref(v["mu"], v["f"], v["zeta"])
    assert stroke <= U * (1 + 1e-6) and ab < -margin
    assert res.objective == pytest.approx(x1, rel=1e-9)
    c = res.constraints["h2(stroke/F)"]
    assert c.active and c.value == pytest.approx(stroke, rel=1e-9) and c.upper == U

    def feasible_x1(p):
        x, s, a = _h2_ref(p.get("mu", mu), p["f"], p["zeta"])
        return x if (s <= U and a < -margin) else np.nan

    grid, _ = _grid_min(box, feasible_x1, 13 if three else 41, zooms=5 if three else 3)
    assert res.objective <= grid * (1 + 1e-9)
    assert res.objective >= grid * (1 - 1e-3)


def test_an_inactive_constraint_changes_nothing():
    mdl = absorber(0.1)
    base = optimize(mdl, BOX, "h2", output="x1", input="F", margin=0.02)
    loose = optimize(mdl, BOX, "h2", output="x1", input="F", margin=0.02,
                     constraints=[("h2", "stroke", "F", 1e3), (mdl.symbol("zeta") * 1.0, 10.0)])
    assert base.success and loose.success
    for k in BOX:
        assert loose.values[k] == pytest.approx(base.values[k], rel=1e-7)
    assert loose.objective == pytest.approx(base.objective, rel=1e-9)
    assert not any(c.active for c in loose.constraints.values())


def test_several_constraints_at_once_hold_and_report_their_activity():
    """A peak bound on x1 over a band, an H2 bound on the stroke and an expression bound
    (zeta <= 0.15), each checked by its independent route (closed-form receptance on a dense
    grid, scipy Lyapunov, the value)."""
    mdl = absorber(0.1)
    z = mdl.symbol("zeta")
    band = (0.5, 1.5)
    res = optimize(mdl, BOX, "h2", output="x1", input="F", margin=0.02,
                   constraints=[("peak", "x1", "F", 5.1, {"band": band, "label": "x1 peak"}),
                                ("h2", "stroke", "F", 5.0), (z * 1.0, 0.15)])
    assert res.success, res.status
    f, zeta = res.values["f"], res.values["zeta"]
    pk = float(_x1_gain(0.1, f, zeta, np.linspace(*band, 200001)).max())
    _, stroke, ab = _h2_ref(0.1, f, zeta)
    cons = res.constraints
    assert set(cons) == {"x1 peak", "h2(stroke/F)", f"expr({str(z * 1.0)})"}
    assert cons["x1 peak"].value == pytest.approx(pk, rel=1e-6) and pk <= 5.1 * (1 + 1e-6)
    assert cons["h2(stroke/F)"].value == pytest.approx(stroke, rel=1e-9) and stroke <= 5.0 * (1 + 1e-9)
    assert zeta <= 0.15 * (1 + 1e-9) and ab < -0.02
    for c in cons.values():
        assert c.active == (c.value >= c.upper * (1 - 1e-5))


def _roots_mp(model, **values):
    """Roots of the characteristic polynomial at 40 digits (mpmath), from its float coefficients."""
    import mpmath

    c = model.charpoly_at(**values)
    c = c[np.flatnonzero(c)[0]:]
    mpmath.mp.dps = 40
    return mpmath.polyroots([mpmath.mpf(float(x)) for x in c[::-1]], maxsteps=200, extraprec=200, asc=True)


@pytest.mark.parametrize("mu, margin", [(0.05, 0.07), (0.2, 0.07), (0.05, 0.9), (0.05, 0.99), (0.05, 0.999),
                                        (0.2, 0.99)])
def test_the_returned_design_meets_the_margin_exactly(mu, margin):
    """margin < 1 is a fraction of the largest reachable decay rate sqrt(mu) / (2 sqrt(1 + mu)):
    there the margin is active (a solver stops within its tolerance of Re s = -margin, on
    either side). Every root of the returned design, at 40 digits, has Re s < -margin, and no
    grid point that is stable with the margin (eigenvalues) has a smaller H2."""
    if margin < 1 and margin != 0.07:
        margin = margin * np.sqrt(mu) / (2 * np.sqrt(1 + mu))
    res = optimize(absorber(mu), BOX, "h2", output="x1", input="F", margin=margin)
    assert res.success and res.meets_margin, res.status
    assert max(float(r.real) for r in _roots_mp(absorber(mu), **res.values)) < -margin

    def feasible(p):
        x, _, a = _h2_ref(mu, p["f"], p["zeta"])
        return x if a < -margin else np.nan

    grid, _ = _grid_min(BOX, feasible, 31)
    assert res.objective <= grid * (1 + 1e-9)


def test_peak_and_robust_designs_meet_the_margin_exactly():
    for kw in (dict(objective="peak", margin=0.05), dict(objective="h2", margin=0.03, robust={"c1": (0.0, 0.02)})):
        mdl = absorber(0.1, c1=0.01)
        res = optimize(mdl, BOX, kw.pop("objective"), output="x1", input="F", **kw)
        assert res.success, res.status
        for c1 in (kw.get("robust", {}).get("c1", (0.01,))):
            assert max(float(r.real) for r in _roots_mp(mdl, c1=c1, **res.values)) < -kw["margin"]


def test_the_same_optimum_with_and_without_compiled_kernels():
    """The designs in a fresh process with WORKBENCH_NO_JIT=1 and without: the same optimum (the
    absorber's peak, and the electrodynamic isolator's (K1, K0) over the wide box K0 <= 1e4)."""
    import json
    import os
    import subprocess
    import sys

    code = ("import json, sys; import numpy as np; sys.path.insert(0, 'tests'); from test_design import absorber, BOX; "
            "from workbench.design import optimize; from cases.electrodynamic_isolator.model import build; "
            "r = optimize(absorber(0.1), BOX, 'peak', output='x1', input='F', margin=0.02); "
            "e = optimize(build(), {'K1': (0.0, 1000.0), 'K0': (0.0, 1.0e4)}, 'peak', output='R', input='F', "
            "band=(2 * np.pi, 200 * np.pi), margin=0.2, starts=4); "
            "print(json.dumps([[r.success, r.objective, r.values], [e.success, e.objective, e.values]]))")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    outs = []
    for jit in ("", "1"):
        env = dict(os.environ, WORKBENCH_NO_JIT=jit, PYTHONPATH=root + os.pathsep + os.environ.get("PYTHONPATH", ""))
        p = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr[-2000:]
        outs.append(json.loads(p.stdout.strip().splitlines()[-1]))
    for jit, nojit in zip(*outs):
        assert jit[0] and nojit[0]
        assert jit[1] == pytest.approx(nojit[1], rel=1e-12)
        for k in jit[2]:
            assert jit[2][k] == pytest.approx(nojit[2][k], rel=1e-10)
    assert outs[0][1][1] < 1.0          # the wide box's optimum (the narrow box K0 <= 1000 gives 1.439)


def test_pareto_curve_of_the_primary_response_against_the_stroke_bound():
    """Tighter stroke bounds cost primary response (monotone curve); every point meets its
    bound (scipy Lyapunov); the bound is active once it is below the free optimum's stroke,
    and that change of the active set is marked; the table and the plot name what they show."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from workbench.design import pareto

    mu, margin = 0.1, 0.02
    free = optimize(absorber(mu), BOX, "h2", output="x1", input="F", margin=margin)
    s_free = _h2_ref(mu, free.values["f"], free.values["zeta"])[1]
    curve = pareto(absorber(mu), BOX, "h2", ("h2", "stroke", "F"), (0.6 * s_free, 1.3 * s_free), n=5,
                   output="x1", input="F", margin=margin)
    J = curve.objective
    assert np.all(np.isfinite(J)) and np.all(np.diff(J) >= -1e-9 * J[:-1])
    for b, r in zip(curve.bounds, curve.results):
        assert _h2_ref(mu, r.values["f"], r.values["zeta"])[1] <= b * (1 + 1e-6)
        assert r.constraints["h2(stroke/F)"].active == (b < s_free)
    assert curve.changes() and "h2(stroke/F)" in curve.active_sets()[-1]
    heads, rows = curve.table()
    assert heads[:3] == ["bound", "objective", "h2(stroke/F)"] and len(rows) == 5
    ax = curve.plot(xlabel="stroke H2 bound [m/N]", ylabel="x1 H2 [m/N]")
    assert ax.get_xlabel().endswith("[m/N]") and ax.get_legend() is not None
    plt.close("all")


def test_rms_and_robust_constraints_hold_at_every_vertex():
    """An RMS bound on the stroke under a band-limited white PSD and an H2 bound, with an
    uncertain primary damper: both hold at both vertices (scipy Lyapunov; the RMS by a
    trapezoid of the closed-form stroke response on a fine grid)."""
    mdl = absorber(0.1, c1=0.01)
    band = (0.2, 3.0)
    psd = (np.array([0.1, 10.0]), np.array([1.0, 1.0]))
    res = optimize(mdl, BOX, "h2", output="x1", input="F", margin=0.02, robust={"c1": (0.0, 0.02)},
                   constraints=[("rms", "stroke", "F", 6.5, {"psd": psd, "band": band}), ("h2", "stroke", "F", 4.4)])
    assert res.success, res.status
    f, z = res.values["f"], res.values["zeta"]
    w = np.linspace(*band, 400001)
    worst_rms, worst_h2 = 0.0, 0.0
    for c1 in (0.0, 0.02):
        A, B, _ = _abcd(0.1, f, z)
        A = A.copy()
        A[2, 2] -= c1
        Cs = np.array([-1.0, 1.0, 0.0, 0.0])
        H = np.array([Cs @ np.linalg.solve(1j * wk * np.eye(4) - A, B[:, 0]) for wk in w[::100]])
        worst_rms = max(worst_rms, float(np.sqrt(np.trapezoid(np.abs(H) ** 2, w[::100]))))
        worst_h2 = max(worst_h2, _h2_ref(0.1, f, z, c1)[1])
        assert _h2_ref(0.1, f, z, c1)[2] < -0.02
    assert worst_h2 <= 4.4 * (1 + 1e-9)
    assert worst_rms <= 6.5 * (1 + 1e-3)          # the optimiser's own quadrature is log-spaced
    assert res.constraints["rms(stroke/F)"].active and not res.constraints["h2(stroke/F)"].active
    assert res.constraints["h2(stroke/F)"].value == pytest.approx(worst_h2, rel=1e-9)
    assert res.constraints["rms(stroke/F)"].value == pytest.approx(worst_rms, rel=1e-3)
