"""servo_body_6dof robust section: the proofs (chosen gains, gain tiles, radius) against dense
eigenvalue sampling inside what they prove, their counterexamples against eigenvalues, and the
claim's verdict when the rotational channels are placed at 8 Hz (corners unstable)."""
import types

import numpy as np
import pytest

import cases.servo_body_6dof as case
import cases.servo_body_6dof.robust as rob
from workbench.robust import GainTileMap, Tile


@pytest.fixture(scope="module")
def mdl():
    return case.build()


@pytest.fixture(scope="module")
def sec(mdl):
    """The quick robust study at the case's parameters (the study reads only the case's model)."""
    return rob.study(types.SimpleNamespace(model=mdl), {}, quick=True)


def max_real(mdl, **ov):
    return float(np.max(np.linalg.eigvals(mdl.numeric(**ov)[0]).real))


def _sample(box, rng, n):
    return [{k: lo + (hi - lo) * rng.random() for k, (lo, hi) in box.items()} for _ in range(n)]


def test_dense_sampling_inside_the_design_proof_finds_no_unstable_plant(mdl, sec):
    assert sec.proof.verdict == "stable" and sec.proof.stable_boxes
    rng = np.random.default_rng(4)
    A = mdl.function(mdl.A, free=list(case.FACTORS))
    pts = [p for b in sec.proof.stable_boxes for p in _sample(b, rng, 40)]
    fm = A.map(len(pts))
    As = np.array(fm(*[np.array([[p[f] for p in pts]]) for f in case.FACTORS]), dtype=float)
    n = mdl.n_states
    ev = np.linalg.eigvals(As.reshape(n, len(pts), n).transpose(1, 0, 2))
    assert ev.real.max() < 0


def test_proven_gain_tile_has_no_unstable_plant_by_eigenvalues(mdl, sec):
    """The study's tile proven for every plant of the box (gain_tiles, the one around the chosen
    gains); 150 random (gains, plant) points inside tile x box have no eigenvalue in Re s >= 0,
    and the tile's points are stable at all 64 plant corners (the necessary check the proof must
    not contradict)."""
    g1, _, g2, _ = case.GAINS[3]
    t = sec.tiles
    proven = [(x, y) for x, y, res in t.tiles if res.verdict == "stable"]
    assert len(proven) == 1, [res.detail for _, _, res in t.tiles]
    tile, = proven
    v = mdl.values()
    assert tile[0][0] <= v[g1] <= tile[0][1] and tile[1][0] <= v[g2] <= tile[1][1]
    assert t.corner_violations == 0 and t.points_checked == 5
    rng = np.random.default_rng(5)
    box = rob.factor_box() | {g1: tile[0], g2: tile[1]}
    pts = _sample(box, rng, 150)
    A = mdl.function(mdl.A, free=list(box))
    As = np.array(A.map(len(pts))(*[np.array([[p[k] for p in pts]]) for k in box]), dtype=float)
    n = mdl.n_states
    ev = np.linalg.eigvals(As.reshape(n, len(pts), n).transpose(1, 0, 2))
    assert ev.real.max() < 0


def test_refuted_tile_counterexample_is_unstable_by_eigenvalues(mdl, sec):
    refuted = [(t1, t2, r) for t1, t2, r in sec.tiles.tiles if r.verdict == "unstable"]
    assert refuted
    (a1, b1), (a2, b2), res = refuted[0]
    cx = res.counterexample
    assert cx is not None and max_real(mdl, **cx) >= 0
    assert a1 <= cx["k41"] <= b1 and a2 <= cx["k42"] <= b2
    assert all(0.8 - 1e-12 <= cx[f] <= 1.2 + 1e-12 for f in case.FACTORS)
    c = {x.id: x for x in sec.claims()}
    assert c["eq17_tiles_inside_corner_region"].verdict == "agree"


def test_radius_box_sampled_and_counterexample_beyond(mdl, sec):
    r = float(sec.radius)
    assert r >= 0.2 and sec.radius.proven.verdict == "stable"
    rng = np.random.default_rng(6)
    box = {f: (1 - r, 1 + r) for f in case.FACTORS}
    for p in _sample(box, rng, 60):
        assert max_real(mdl, **p) < 0
    cx = sec.radius.counterexample
    assert cx is not None and max_real(mdl, **cx) >= 0
    assert max(abs(cx[f] - 1) for f in case.FACTORS) > r
    c = {x.id: x for x in sec.claims()}
    assert c["eq17_model_error"].verdict == "agree" and c["eq17_model_error_radius"].verdict == "agree"
    s = sec.summary()
    assert s["nominal_design_robust"] is True and s["robust_proof"]["verdict"] == "stable"


def test_rotational_channels_at_8Hz_flip_the_claim(mdl):
    """With the rotational channels at 8 Hz the proof refutes the box (a corner is unstable by
    eigenvalues, as the corner count says) and the claim's verdict becomes 'disagree'."""
    w = 2 * np.pi * 8.0
    v = mdl.values()
    slow = {}
    for (g1, _, g2, _), inertia in zip(case.GAINS[3:], ("Ix", "Iy", "Iz")):
        slow |= {g1: 2 * 0.7 * w * v[inertia], g2: w ** 2 * v[inertia]}
    sec = rob.study(types.SimpleNamespace(model=case.build(**slow)), {}, quick=True)
    assert sec.proof.verdict == "unstable"
    assert max_real(mdl, **slow, **sec.proof.counterexample) >= 0
    assert sec.unstable_corners > 0
    c = {x.id: x for x in sec.claims()}
    assert c["eq17_model_error"].verdict == "disagree" and c["eq17_model_error_radius"].verdict == "disagree"


def test_report_has_the_tile_map(tmp_path, sec):
    from workbench.report import Report

    rep = Report("t", tmp_path)
    sec.report(rep)
    rep.write()
    assert (tmp_path / "robust_tiles.png").exists() and (tmp_path / "robust_maps.png").exists()


def test_k2_min_proven_follows_the_column_without_gaps():
    """The proven extent read from the tiles: down from the tile that holds the chosen gains,
    through touching proven tiles only (a refuted or undecided tile ends it)."""
    from workbench.robust import GainTileMap, Tile

    def col(verdicts, edges):
        ts = [Tile((0.9, 1.1), (a, b), verdict=v) for v, a, b in zip(verdicts, edges[:-1], edges[1:])]
        return rob.GainTiles(i=4, k1n=1.0, k2n=1.0, map=GainTileMap("k41", "k42", {}, 0.0, ts))

    e = [0.0, 0.2, 0.5, 0.8, 1.2]
    assert col(["unstable", "stable", "stable", "stable"], e).k2_min_proven() == 0.2
    assert col(["stable", "undecided", "stable", "stable"], e).k2_min_proven() == 0.5
    assert col(["stable", "stable", "stable", "undecided"], e).k2_min_proven() is None
    assert col(["stable", "stable", "stable", "stable"], e).k2_min_proven() == 0.0


def _fake_study(verdicts, edges, k2_min_robust):
    ts = [Tile((0.9, 1.1), (a, b), verdict=v) for v, a, b in zip(verdicts, edges[:-1], edges[1:])]
    gt = rob.GainTiles(i=4, k1n=1.0, k2n=1.0, map=GainTileMap("k41", "k42", {}, 0.0, ts))
    gt.points_checked = 5 * sum(v == "stable" for v in verdicts)
    plane = types.SimpleNamespace(i=4, k2_min_robust=k2_min_robust, k1n=1.0)
    return types.SimpleNamespace(tiles=gt, _plane4=lambda: plane)


def test_servo_tile_claims_do_not_vanish_when_nothing_is_proven():
    """eq17_tiles_extent stays among the claims (and disagrees) when the tile holding the
    chosen gains is not proven, and eq17_tiles_inside_corner_region does not agree on zero
    checked points."""
    ok = {c.id: c for c in rob.RobustStudy._tile_claims(_fake_study(["unstable", "stable", "stable"],
                                                                     [0.0, 0.3, 0.7, 1.2], 0.25))}
    assert ok["eq17_tiles_extent"].verdict == "agree" and ok["eq17_tiles_extent"].workbench == 0.3
    assert ok["eq17_tiles_inside_corner_region"].verdict == "agree"
    lost = {c.id: c for c in rob.RobustStudy._tile_claims(_fake_study(["unstable", "undecided", "undecided"],
                                                                       [0.0, 0.3, 0.7, 1.2], 0.25))}
    assert "eq17_tiles_extent" in lost and lost["eq17_tiles_extent"].verdict == "disagree"
    assert lost["eq17_tiles_inside_corner_region"].verdict == "disagree"
