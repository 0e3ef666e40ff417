"""electrodynamic_isolator robust section: stability radii against eigenvalue sampling of the proven
boxes, the counterexample beyond against eigenvalues, and a design near its critical K1."""
import types

import numpy as np
import pytest

import cases.electrodynamic_isolator as case
from cases.electrodynamic_isolator import design
from cases.electrodynamic_isolator import robust as rb


@pytest.fixture(scope="module")
def mdl():
    return case.build()


@pytest.fixture(scope="module")
def sec(mdl):
    # the section reads only the design section's ``gains`` (its nominal (K1, K0) optimum)
    return rb.study(case.analyse(quick=True), {"design": types.SimpleNamespace(gains=design.optimum(mdl))}, quick=True)


def max_real(mdl, **ov):
    return float(np.max(np.linalg.eigvals(mdl.numeric(**ov)[0]).real))


def test_dense_sampling_inside_proven_boxes_finds_no_unstable_plant(mdl, sec):
    rng = np.random.default_rng(2)
    for row in sec.rows:
        proven = row.radius.proven
        assert proven is not None and proven.verdict == "stable"
        box = proven.box
        # the proven box is nominal x (1 +- r)
        vals = mdl.values()
        for n in row.params:
            assert box[n][0] == pytest.approx(vals[n] * (1 - float(row.radius)))
        pts = [{n: lo + (hi - lo) * rng.random() for n, (lo, hi) in box.items()} for _ in range(200)]
        pts += [{n: (lo, hi)[b] for (n, (lo, hi)), b in zip(box.items(), rng.integers(0, 2, len(box)))}
                for _ in range(20)]
        for pt in pts:
            assert max_real(mdl, **pt) < 0, (row.group, pt)


def test_coil_counterexample_is_unstable_and_beyond_the_radius(mdl, sec):
    row = next(r for r in sec.rows if r.group == "coil constants")
    cx = row.radius.counterexample
    assert cx is not None
    assert max_real(mdl, **cx) >= 0 and row.counterexample_max_real == pytest.approx(max_real(mdl, **cx))
    vals = mdl.values()
    dist = max(abs(cx[n] / vals[n] - 1) for n in row.params)
    assert dist > float(row.radius)


def test_claims_and_a_design_near_its_critical_gain(mdl, sec):
    """At K1 = 8500, just below the critical K1 (~8770 by critical_values), a small coil error
    destabilises: the radius drops below 20 % and the claim's verdict changes."""
    c = {x.id: x for x in sec.claims()}
    assert c["radius_mech"].verdict == "agree" and c["radius_coil"].verdict == "agree"
    first, stable0, _ = case.critical_k1(mdl)
    assert 8500 < first.value < 9000
    rows = rb.radii(mdl, "hot", tol=0.2, max_boxes=20, groups={"coil constants": ("Bl", "L", "R")}, K1=8500.0)
    r = float(rows[0].radius)
    assert r < rb.TOLERANCE
    st = rb.RobustStudy(rows=rows)
    assert st.claims()[0].verdict == "disagree"
    # eigenvalues: somewhere at +-20 % of the coil constants the K1 = 8500 design is unstable
    vals = mdl.values()
    worst = max(max_real(mdl, K1=8500.0, **{n: vals[n] * (1 + s * 0.2) for n, s in zip(("Bl", "L", "R"), sg)})
                for sg in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T)
    assert worst >= 0


def test_summary_and_report(tmp_path, sec):
    from workbench.report import Report

    s = sec.summary()
    assert set(s["stability_radius"]) >= {"nominal/masses and springs", "nominal/coil constants"}
    rep = Report("t", tmp_path)
    sec.report(rep)
    rep.write()
    assert (tmp_path / "stability_radius.png").exists()
