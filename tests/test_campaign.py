"""Campaigns (workbench.campaign): cluster = serial, kill + resume, raising samples, early
refusal of bad tolerances, Wilson intervals against Newcombe (1998), the model verdict
against the closed-form Hurwitz conditions, the cluster and chunked stability maps = the
local map point for point, and campaigns of a user's own model file from the command
line (with and without a main guard; a script without one on a LocalCluster)."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
import types
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from workbench import Model, Param, ParameterError, cli, stability_map
from workbench.campaign import run as campaign_run
from workbench.campaign import (Campaign, CampaignFolderError, ChunkedStabilityMap, batched, chunked_stability_map,
                                cluster_stability_map, load_parts, normal, parse_tolerance, table, uniform,
                                wilson_interval)

HERE = Path(__file__).resolve().parent


# ---------------------------------------------------------------- sample functions (module level:
# the workers import them by reference)
def oscillator_model() -> Model:
    """m x'' + g x' + k x = 0 with a velocity-feedback gain g that may be negative."""
    m = Model("osc")
    mass, g, k = m.param("m", 1.0, "kg"), m.param("g", 0.05, "N s/m"), m.param("k", 4.0, "N/m")
    m.second_order([[mass]], [[g]], [[k]])
    return m


def closed_loop(m: float, k: float, c: float, seed: int) -> dict:
    """A short random-force run of a damped oscillator (explicit, seed-driven): RMS of x."""
    rng = np.random.default_rng(seed)
    dt, n = 1e-3, 400
    f = rng.standard_normal(n)
    x = v = 0.0
    acc = 0.0
    for i in range(n):
        a = (f[i] - c * v - k * x) / m
        v += dt * a
        x += dt * v
        acc += x * x
    return {"rms": math.sqrt(acc / n), "peak_force": float(np.max(np.abs(f)))}


def picky(a: float, b: float) -> dict:
    if a > 1.05:
        raise RuntimeError(f"cannot judge a = {a:.4f}")
    return {"y": a + b, "ok": a < 1.0}


def slow(a: float, b: float) -> dict:
    time.sleep(0.004)
    return {"y": a * b, "z": a - b}


@batched
def vector_fn(a, b):
    return {"y": 3.0 * a + 0.1 * b, "w": np.exp(a)}


@pytest.fixture(scope="module")
def client():
    """The LocalCluster Campaign.run starts (this process's environment left as it was)."""
    from workbench.campaign.cluster import local_client

    c, owned = local_client(2)
    yield c
    for o in owned:
        o.close()


# ---------------------------------------------------------------- cluster = serial
def test_cluster_equals_serial_model(client):
    camp = Campaign(oscillator_model(), {"g": uniform(abs=0.1), "k": normal(rel_sigma=0.1)}, samples=3000, seed=7)
    serial = camp.run(serial=True)
    dist = camp.run(client=client, batch_size=400)
    pd.testing.assert_frame_equal(serial.table, dist.table)
    assert dist.stats["batches"] > 2
    # independent route: m s^2 + g s + k is Hurwitz iff g > 0 and k > 0 (m > 0)
    t = serial.table
    assert np.array_equal(t["stable"].to_numpy() > 0.5, (t["g"] > 0).to_numpy() & (t["k"] > 0).to_numpy())
    assert (t["verdicts_agree"] == 1).all()
    # spectral abscissa of the underdamped pair = -g / 2m
    under = (t["g"] ** 2 < 4 * t["k"]).to_numpy()
    assert np.allclose(t["spectral_abscissa"][under], -t["g"][under] / 2, rtol=1e-9, atol=1e-12)


def test_cluster_equals_serial_function_with_seed(client):
    camp = Campaign(closed_loop, {"m": uniform(rel=0.1), "k": uniform(rel=0.1)}, samples=60, seed=3,
                    params={"m": 1.0, "k": 40.0, "c": 0.5})
    serial = camp.run(serial=True)
    dist = camp.run(client=client, batch_size=7)
    pd.testing.assert_frame_equal(serial.table, dist.table)
    assert serial.table["rms"].nunique() == 60  # every sample its own excitation
    # the excitation of sample i depends only on (seed, i)
    one = Campaign(closed_loop, {"m": uniform(rel=0.1), "k": uniform(rel=0.1)}, samples=60, seed=3,
                   params={"m": 1.0, "k": 40.0, "c": 0.5}).run(serial=True, batch_size=1)
    pd.testing.assert_frame_equal(serial.table, one.table)


# ---------------------------------------------------------------- kill and resume
def test_kill_then_resume(client, tmp_path):
    out = tmp_path / "camp"
    script = textwrap.dedent(f"""
        import sys
        sys.path[:0] = [{str(HERE)!r}, {str(HERE.parent)!r}]
        from test_campaign import slow
        from workbench.campaign import Campaign, uniform
        c = Campaign(slow, {{"a": uniform(rel=0.2), "b": uniform(rel=0.2)}}, samples=800, seed=5,
                     params={{"a": 1.0, "b": 2.0}})
        c.run(workers=2, out={str(out)!r}, batch_size=10)
        print("FINISHED")
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True, cwd=str(HERE.parent),
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env={**os.environ, "MPLBACKEND": "Agg"})
    try:
        deadline = time.time() + 120
        while time.time() < deadline and len(list((out / "parts").glob("part-*.parquet"))) < 5:
            if proc.poll() is not None:
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the campaign finished or died before it could be killed"
        import psutil

        group = [q for q in psutil.Process(proc.pid).children(recursive=True)]
        assert len(group) >= 2  # the worker processes (and their nannies' children)
        os.killpg(proc.pid, signal.SIGKILL)  # the client and its worker processes (one process group)
        proc.wait(10)
        psutil.wait_procs(group, timeout=10)
        assert not [q for q in group if q.is_running() and q.status() != psutil.STATUS_ZOMBIE]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert b"FINISHED" not in proc.stdout.read()
    partial = pd.concat(load_parts(out / "parts"))
    assert 0 < len(partial) < 800
    camp = Campaign(slow, {"a": uniform(rel=0.2), "b": uniform(rel=0.2)}, samples=800, seed=5,
                    params={"a": 1.0, "b": 2.0})
    with pytest.raises(ValueError, match="resume"):
        camp.run(out=out, serial=True)  # parts exist: refused without resume
    resumed = camp.run(client=client, out=out, resume=True, batch_size=50)
    t = resumed.table
    assert len(t) == 800 and t["sample"].is_unique and (t["sample"] == np.arange(800)).all()
    parts = pd.concat(load_parts(out / "parts"))
    assert parts["sample"].is_unique and len(parts) == 800
    ab = camp.values()                                   # every sample once, as an uninterrupted run gives it
    np.testing.assert_array_equal(t[["a", "b"]].to_numpy(), ab)
    np.testing.assert_array_equal(t["y"].to_numpy(), ab[:, 0] * ab[:, 1])
    np.testing.assert_array_equal(t["z"].to_numpy(), ab[:, 0] - ab[:, 1])
    assert (t["error"] == "").all()
    # a different campaign in the same folder is refused
    other = Campaign(slow, {"a": uniform(rel=0.2), "b": uniform(rel=0.2)}, samples=800, seed=6,
                     params={"a": 1.0, "b": 2.0})
    with pytest.raises(ValueError, match="different campaign"):
        other.run(out=out, resume=True, serial=True)


# ---------------------------------------------------------------- raising samples, yield
def test_raising_sample_recorded():
    camp = Campaign(picky, {"a": uniform(rel=0.1), "b": table([0.0, 1.0])}, samples=256, seed=1,
                    params={"a": 1.0, "b": 0.0})
    r = camp.run(serial=True)
    t = r.table
    bad = t["a"] > 1.05
    assert bad.any() and (~bad).any()
    assert (r.errors["sample"].to_numpy() == t["sample"][bad].to_numpy()).all()
    assert r.errors["error"].str.startswith("RuntimeError: cannot judge a = ").all()
    assert t.loc[bad, "y"].isna().all() and np.allclose(t.loc[~bad, "y"], t.loc[~bad, "a"] + t.loc[~bad, "b"])
    assert set(t["b"]) == {0.0, 1.0}
    y = r.yield_("ok")
    assert y.errors == int(bad.sum()) and y.n == 256 and y.passed == int((t["a"] < 1.0).sum())
    ye = r.yield_("ok", errors="exclude")
    assert ye.n == 256 - y.errors
    assert r.summary("ok")["errors"] == y.errors
    assert r.yield_("y > 1.5").passed == int(((t["y"] > 1.5) & ~bad).sum())


def test_batched_function_with_a_bad_sample_falls_back_per_sample():
    @batched
    def f(a):
        if np.any(a > 1.09):
            raise ValueError("too big")
        return {"y": 2 * a}

    r = Campaign(f, {"a": uniform(rel=0.1)}, samples=128, seed=2, params={"a": 1.0}).run(serial=True)
    t = r.table
    bad = t["a"] > 1.09
    assert bad.any() and (t.loc[bad, "error"] == "ValueError: too big").all()
    assert np.allclose(t.loc[~bad, "y"], 2 * t.loc[~bad, "a"])


def test_wilson_interval_newcombe_1998():
    # Newcombe, Stat. Med. 17 (1998) 857, Table I, method 3 (score interval)
    assert np.allclose(wilson_interval(81, 263), (0.2553, 0.3662), atol=5e-5)
    assert np.allclose(wilson_interval(15, 148), (0.0624, 0.1605), atol=5e-5)
    assert np.allclose(wilson_interval(0, 20), (0.0, 0.1611), atol=5e-5)
    assert np.allclose(wilson_interval(1, 29), (0.0061, 0.1718), atol=5e-5)


def test_sensitivity_ranking_and_quantiles():
    r = Campaign(vector_fn, {"a": uniform(rel=0.1), "b": uniform(rel=0.1)}, samples=512, seed=4,
                 params={"a": 1.0, "b": 1.0}).run(serial=True)
    s = r.sensitivity("w")
    assert s[0].parameter == "a" and s[0].rho == pytest.approx(1.0)  # monotone in a alone
    assert r.sensitivity("y")[0].parameter == "a"
    q = r.quantiles("w", q=(0.5,))
    assert q["q50"] == pytest.approx(float(np.median(np.exp(r.table["a"]))))


# ---------------------------------------------------------------- refused before any work
def test_bad_tolerances_refused_before_work():
    calls = []

    def f(m, k):
        calls.append(1)
        return {"y": m}

    params = [Param("m", 2.0, "kg"), Param("k", 100.0, "N/m")]
    with pytest.raises(ValueError, match="must not be negative"):
        uniform(rel=-0.1)
    with pytest.raises(ValueError, match="must not be negative"):
        normal(rel_sigma=-0.03)
    with pytest.raises(ParameterError, match="unknown parameter 'mass'"):
        Campaign(f, {"mass": uniform(rel=0.1)}, params=params)
    with pytest.raises(ParameterError, match=r"'m'.*positive-only.*probability"):
        Campaign(f, {"m": normal(rel_sigma=0.3)}, params=params)   # P(m <= 0) = Phi(-3.3) = 4e-4
    with pytest.raises(ParameterError, match="'m'"):
        Campaign(f, {"m": uniform(rel=1.5)}, params=params)
    with pytest.raises(ParameterError, match="'m'"):
        Campaign(f, {"m": table([1.0, 0.0, 2.0])}, params=params)
    with pytest.raises(TypeError, match="Distribution"):
        Campaign(f, {"m": 0.1}, params=params)
    with pytest.raises(ValueError, match="samples"):
        Campaign(f, {"m": uniform(rel=0.1)}, samples=0, params=params)
    # a negative stiffness is allowed (not positive-only); a small normal spread on a mass too
    Campaign(f, {"k": uniform(rel=2.0), "m": normal(rel_sigma=0.03)}, params=params)
    assert not calls
    with pytest.raises(ValueError, match="unknown kind 'tab'"):
        parse_tolerance("m=tab:1")
    assert parse_tolerance("m=sigma:0.03")[1] == normal(rel_sigma=0.03)


# ---------------------------------------------------------------- the case hook
def test_case_module_hook():
    case = types.ModuleType("fake_case")
    case.PARAMS = [Param("a", 1.0, "kg"), Param("b", 0.0)]
    case.CAMPAIGN = {"fast": lambda a, b=0.0: {"y": a}, "heavy": lambda a, b=0.0: {"z": 2 * a + b}}
    r = Campaign(case, {"a": uniform(rel=0.1)}, samples=16, fixed={"b": 1.0}).run(serial=True)
    assert r.outputs == ["y"] and r.meta["evaluate"] == "fast"
    r = Campaign(case, {"a": uniform(rel=0.1)}, evaluate="heavy", samples=16, fixed={"b": 1.0}).run(serial=True)
    assert np.allclose(r.table["z"], 2 * r.table["a"] + 1.0)
    with pytest.raises(ValueError, match="choices: fast, heavy"):
        Campaign(case, {"a": uniform(rel=0.1)}, evaluate="nope")
    with pytest.raises(ParameterError, match="both fixed"):
        Campaign(case, {"a": uniform(rel=0.1)}, fixed={"a": 1.0})


def test_case_without_campaign_uses_model_stability():
    case = types.ModuleType("fake_model_case")
    case.PARAMS = [Param("m", 1.0, "kg"), Param("g", 0.05, "N s/m"), Param("k", 4.0, "N/m")]

    def build(**ov):
        mdl = Model("osc")
        s = mdl.declare(case.PARAMS, **ov)
        mdl.second_order([[s["m"]]], [[s["g"]]], [[s["k"]]])
        return mdl

    case.build = build
    r = Campaign(case, {"g": uniform(abs=0.1)}, samples=64, fixed={"k": 9.0}).run(serial=True)
    t = r.table
    assert np.array_equal(t["stable"] > 0.5, t["g"] > 0)
    under = t["g"] ** 2 < 36
    assert np.allclose(t["spectral_abscissa"][under], -t["g"][under] / 2)


# ---------------------------------------------------------------- cluster stability map
def _two_gain_model() -> Model:
    # m s^2 ... with two feedback gains: s^3 + (2 + k2) s^2 + (1 + k1) s + k1 k2 (cubic)
    m = Model("gains")
    k1, k2 = m.param("k1", 1.0), m.param("k2", 1.0)
    import casadi as ca

    A = ca.SX(3, 3)
    A[0, 1] = 1
    A[1, 2] = 1
    A[2, 0] = -k1 * k2
    A[2, 1] = -(1 + k1)
    A[2, 2] = -(2 + k2)
    m.state_space(A, ca.SX([[0], [0], [1]]), ca.SX([[1, 0, 0]]))
    return m


def test_cluster_map_equals_local_map(client, tmp_path):
    mdl = _two_gain_model()
    x, y = ("k1", -2.0, 6.0, 61), ("k2", -3.0, 5.0, 47)
    local = stability_map(mdl, x, y)
    dist = cluster_stability_map(mdl, x, y, client, rows_per_chunk=5)
    assert np.array_equal(local.x, dist.x) and np.array_equal(local.y, dist.y)
    assert np.array_equal(local.unstable, dist.unstable) and local.fallback_points == dist.fallback_points
    assert 0 < local.stable_fraction < 1
    disk = cluster_stability_map(mdl, x, y, client, rows_per_chunk=9, out=tmp_path / "map")
    assert np.array_equal(disk.load(), local.unstable)
    assert sum(disk.points_by_count.values()) == 61 * 47
    assert disk.stable_fraction == pytest.approx(local.stable_fraction)
    with pytest.raises(TypeError, match=r"workbench\.campaign\.cluster_stability_map"):
        stability_map(mdl, x, y, client=client)                  # the local map knows no clusters


# ---------------------------------------------------------------- the command
def test_cli_campaign_writes_table_summary_report(client, tmp_path):
    import argparse
    import json

    from workbench.cli.campaign import add_parser

    p = argparse.ArgumentParser()
    add_parser(p.add_subparsers(dest="cmd"))
    out = tmp_path / "c"
    args = p.parse_args(["campaign", "electrodynamic_isolator", "--samples", "256", "--tolerance", "m1=rel:0.1",
                         "--tolerance", "c1=sigma:0.03", "--tolerance", "K1=rel:0.5", "--set", "b1=6",
                         "--evaluate", "stability",
                         "--scheduler", client.scheduler.address, "--out", str(out)])
    assert args.func(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["samples"] == 256 and "ci" in summary["yield"]
    assert (out / "report.md").exists() and (out / "campaign_histograms.png").exists()
    t = pd.read_parquet(out / "samples.parquet")
    assert len(t) == 256 and t["sample"].is_unique
    bad = p.parse_args(["campaign", "electrodynamic_isolator", "--tolerance", "m1=rel:-0.1", "--serial",
                        "--out", str(tmp_path / "bad")])
    assert bad.func(bad) == 2 and not (tmp_path / "bad").exists()


def test_output_clashing_with_a_column_is_refused_and_folder_reads_back(tmp_path):
    from workbench.campaign import CampaignResult

    with pytest.raises(ValueError, match="clashes"):
        Campaign(lambda a: {"a": 2 * a}, {"a": uniform(rel=0.1)}, samples=4, params={"a": 1.0}).run(serial=True)
    r = Campaign(vector_fn, {"a": uniform(rel=0.1), "b": uniform(rel=0.1)}, samples=100, seed=1,
                 params={"a": 1.0, "b": 1.0}).run(serial=True, out=tmp_path / "c", batch_size=30)
    pd.testing.assert_frame_equal(CampaignResult.read(tmp_path / "c").table, r.table)


def test_distributions_moments_and_sobol_balance():
    from workbench.campaign.sampling import unit_samples

    u = unit_samples(4096, 3, seed=11)
    assert u.shape == (4096, 3) and (u >= 0).all() and (u < 1).all()
    x = normal(rel_sigma=0.03).values(u[:, 0], 50.0)
    assert abs(x.mean() - 50.0) < 1e-3 * 1.5 and x.std() == pytest.approx(1.5, rel=1e-2)
    y = uniform(rel=0.1).values(u[:, 1], -8.0)   # relative to |nominal|: -8.8 .. -7.2
    assert y.min() >= -8.8 and y.max() <= -7.2 and y.mean() == pytest.approx(-8.0, abs=1e-3)
    z = table([1.0, 2.0, 3.0, 4.0]).values(u[:, 2], 0.0)
    assert [int((z == v).sum()) for v in (1.0, 2.0, 3.0, 4.0)] == [1024] * 4   # a (0, m, 1)-net per axis
    assert np.array_equal(unit_samples(100, 3, seed=11), u[:100])             # prefix of the same sequence


@pytest.mark.parametrize("sampler", ["sobol", "lhs", "random"])
def test_any_rows_are_the_rows_of_the_whole_draw(sampler):
    """A worker draws only its batch's rows: scipy's own whole sequence (random_base2 for
    Sobol) gives the same points, in any order of the rows, with gaps (a resumed campaign)."""
    import pickle

    from scipy.stats import qmc

    from workbench.campaign.sampling import SampleRule, unit_samples

    n, d = 1000, 4
    whole = unit_samples(n, d, seed=5, sampler=sampler)
    if sampler == "sobol":
        assert np.array_equal(whole, qmc.Sobol(d, scramble=True, seed=5).random_base2(10)[:n])
    rng = np.random.default_rng(0)
    for rows in (np.arange(0, 1), np.arange(0, 37), np.arange(999, 1000), np.arange(300, 700),
                 np.concatenate([np.arange(500, 520), np.arange(100, 130)]), rng.permutation(n)[:90]):
        assert np.array_equal(unit_samples(n, d, seed=5, sampler=sampler, rows=rows), whole[rows])
    camp = Campaign(lambda a, b: {"y": a + b}, {"a": uniform(rel=0.1), "b": normal(rel_sigma=0.02)}, samples=n,
                    seed=5, sampler=sampler, params={"a": 2.0, "b": -3.0})
    rule = pickle.loads(pickle.dumps(camp.rule))     # as a worker receives it
    rows = np.concatenate([np.arange(640, 700), np.arange(10, 20)])
    assert np.array_equal(rule.values(rows), camp.values()[rows])
    assert camp.values().shape == (n, 2) and np.array_equal(rule.values(), camp.values())
    camp.values()[:, 0] = 1e6                          # a caller's copy: the campaign's values stay
    assert np.array_equal(camp.values(), rule.values())
    for bad in ([n], [-1], [0.5]):
        with pytest.raises(ValueError, match="rows"):
            unit_samples(n, d, seed=5, sampler=sampler, rows=np.array(bad))


# ---------------------------------------------------------------- chunked maps
def _divided_model() -> Model:
    """x' = -(k2 / k1) x: the polynomial s + k2 / k1 is infinite at k1 = 0 (no verdict there)."""
    import casadi as ca

    m = Model("divided")
    k1, k2 = m.param("k1", 1.0), m.param("k2", 1.0)
    m.state_space(ca.SX(-k2 / k1))
    return m


def _block_max(a: np.ndarray, ky: int, kx: int) -> np.ndarray:
    """The largest entry of each ky x kx block (the last blocks partial), by padding with -1."""
    ny, nx = a.shape
    pad = np.full((-(-ny // ky) * ky, -(-nx // kx) * kx), -1)
    pad[:ny, :nx] = a
    return pad.reshape(pad.shape[0] // ky, ky, pad.shape[1] // kx, kx).max(axis=(1, 3))


def test_chunked_map_equals_the_in_memory_map_point_for_point(client, tmp_path):
    mdl = _two_gain_model()
    x, y = ("k1", -2.0, 6.0, 61), ("k2", -3.0, 5.0, 47)
    local = stability_map(mdl, x, y)
    values, counts = np.unique(local.unstable, return_counts=True)
    assert local.fallback_points > 0 and len(values) == 4      # exact counts on the line k1 = 0, 0..3 roots
    runs = {"cluster": dict(client=client), "serial": dict(serial=True)}
    for route, kw in runs.items():
        out = tmp_path / route
        res = chunked_stability_map(mdl, x, y, out, rows_per_chunk=8, picture=(13, 12), **kw)
        assert res.block == (4, 5) and len(res.files) == 6 and res.stats["chunks_computed"] == 6
        assert np.array_equal(res.load(), local.unstable), route
        assert np.array_equal(res.rows(10, 21), local.unstable[10:21])
        assert res.fallback_points == local.fallback_points and res.invalid_points == 0
        assert res.points_by_count == dict(zip(values.tolist(), counts.tolist()))
        assert res.stable_fraction == pytest.approx(local.stable_fraction, abs=0)
        assert np.array_equal(res.picture, _block_max(local.unstable, 4, 5))
        back = ChunkedStabilityMap.read(out)
        assert np.array_equal(back.picture, res.picture) and back.points_by_count == res.points_by_count
    ax = res.plot()
    assert ax.get_xlabel().startswith("k1") and "nominal" in ax.get_legend_handles_labels()[1]
    with pytest.raises(CampaignFolderError, match="already holds a finished map"):
        chunked_stability_map(mdl, x, y, tmp_path / "serial", serial=True, rows_per_chunk=8, picture=(13, 12))
    again = chunked_stability_map(mdl, x, y, tmp_path / "serial", serial=True, rows_per_chunk=8, picture=(13, 12),
                                  resume=True)
    assert again.stats["chunks_computed"] == 0 and again.stats["chunks_resumed"] == 6
    with pytest.raises(CampaignFolderError, match=r"different map \(y differ\)"):
        chunked_stability_map(mdl, x, ("k2", -3.0, 4.0, 47), tmp_path / "serial", serial=True, rows_per_chunk=8,
                              picture=(13, 12), resume=True)
    with pytest.raises(ValueError, match="multiple of the picture's 4 rows"):
        chunked_stability_map(mdl, x, y, tmp_path / "bad", serial=True, rows_per_chunk=6, picture=(13, 12))
    with pytest.raises(ValueError, match="client= or serial=True"):
        chunked_stability_map(mdl, x, y, tmp_path / "bad", serial=True, client=client)
    assert not (tmp_path / "bad").exists()


def test_chunked_map_keeps_points_without_a_verdict_apart(tmp_path):
    mdl = _divided_model()
    x, y = ("k1", -1.0, 1.0, 21), ("k2", -1.0, 2.0, 13)
    local = stability_map(mdl, x, y)
    res = chunked_stability_map(mdl, x, y, tmp_path / "m", serial=True, rows_per_chunk=3)
    assert local.invalid_points == 13 and res.invalid_points == 13      # the column k1 = 0
    assert np.array_equal(res.load(), local.unstable) and (res.load()[:, 10] == -1).all()
    assert sum(res.points_by_count.values()) + res.invalid_points == 21 * 13
    # stable iff k2 / k1 > 0, away from the invalid column
    k1, k2 = np.meshgrid(local.x, local.y)
    ok = k1 != 0
    assert np.array_equal(res.load()[ok] == 0, (k2 / np.where(ok, k1, 1.0) > 0)[ok])


# ---------------------------------------------------------------- a user's own model file
OSCILLATOR = '''
"""m x'' + (c + g) x' + k x = 0: stable iff c + g > 0 (m, k > 0); the gain g is critical at -c."""
import os

from workbench import Model
{imports}
TOLERANCES = {tolerances}


def build():
    m = Model("oscillator")
    mass, c, k = m.param("m", 1.0, "kg"), m.param("c", 0.4, "N s/m"), m.param("k", 4.0, "N/m")
    g = m.param("g", 0.0, "N s/m")
    m.second_order([[mass]], [[c + g]], [[k]])
    return m


def not_a_model():
    return 42
{tail}'''

UNGUARDED_TAIL = '''
with open(os.environ["WB_MARKER"], "a") as f:     # top-level work, no main guard
    f.write(f"{os.getpid()}\\n")
'''

GUARDED_TAIL = '''
if __name__ == "__main__":
    with open(os.environ["WB_MARKER"], "a") as f:
        f.write("main block ran\\n")
    Campaign(build(), TOLERANCES, samples=10_000).run(workers=2)
'''


def _user_file(folder: Path, name: str, tail: str, tolerances: str, imports: str = "") -> Path:
    path = folder / name
    path.write_text(OSCILLATOR.format(imports=imports, tolerances=tolerances, tail=tail))
    return path


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


def test_cli_user_model_without_a_main_guard_on_a_local_cluster(tmp_path, monkeypatch):
    """The file's top level runs once, in this process: the LocalCluster's workers neither
    import it as __main__ nor load it (the model travels by value)."""
    marker = tmp_path / "marker.txt"
    monkeypatch.setenv("WB_MARKER", str(marker))
    monkeypatch.setattr(campaign_run, "_PILOT_SECONDS", 0.0)   # the pilot leaves work for the cluster on any machine
    path = _user_file(tmp_path, "unguarded.py", UNGUARDED_TAIL, "{}")
    out = tmp_path / "c"
    assert cli.main(["campaign", "--model", f"{path}:build", "--samples", "24", "--tol", "c=uniform:10%",
                     "--tol", "k=normal:2%", "--evaluate", "critical:g:-1:1", "--workers", "2",
                     "--out", str(out)]) == 0
    assert marker.read_text().split() == [str(os.getpid())]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stats"]["workers"] == 2 and summary["campaign"]["target"] == "oscillator"
    t = pd.read_parquet(out / "samples.parquet")
    assert len(t) == 24 and (t["error"] == "").all() and (t["stable"] == 1).all()
    # closed form: the damping c + g vanishes at g = -c (a complex pair crosses at +-j sqrt(k/m))
    assert np.allclose(t["g_critical_below"], -t["c"], rtol=1e-9, atol=1e-12)
    assert t["g_critical_above"].isna().all() and (t["n_critical"] == 1).all()
    assert (out / "report.md").exists()


def test_cli_user_model_with_a_main_guard_through_a_scheduler(client, tmp_path, monkeypatch, capsys):
    marker = tmp_path / "marker.txt"
    monkeypatch.setenv("WB_MARKER", str(marker))
    monkeypatch.chdir(tmp_path)
    _user_file(tmp_path, "guarded.py", GUARDED_TAIL, '{"c": "uniform:0.5", "k": "5%"}',
               imports="from workbench.campaign import Campaign")
    assert cli.main(["campaign", "--model", "guarded.py:build", "--samples", "256", "--scheduler",
                     client.scheduler.address, "--out", "c"]) == 0          # TOLERANCES from the file
    assert not marker.exists()                                              # its main block never ran
    t = pd.read_parquet(tmp_path / "c" / "samples.parquet")
    assert t["c"].min() < 0 < t["c"].max() and t["k"].between(3.8, 4.2).all()
    assert np.array_equal(t["stable"] > 0.5, t["c"] > 0)                    # Hurwitz: c + g > 0, g = 0
    under = (t["c"] ** 2 < 4 * t["k"]).to_numpy()
    assert np.allclose(t["spectral_abscissa"][under], -t["c"][under] / 2)
    # the same file as a module on the path, serially: the first 64 samples of the same sequence
    monkeypatch.syspath_prepend(str(tmp_path))
    assert cli.main(["campaign", "--model", "guarded:build", "--samples", "64", "--serial", "--out", "m"]) == 0
    capsys.readouterr()
    t64 = pd.read_parquet(tmp_path / "m" / "samples.parquet")
    pd.testing.assert_frame_equal(t64, t.iloc[:64].reset_index(drop=True))
    assert cli.main(["campaign", "--model", "guarded:build", "--samples", "64", "--serial", "--out", "m",
                     "--resume"]) == 0
    assert json.loads((tmp_path / "m" / "summary.json").read_text())["stats"]["resumed_from"] == 64
    refusals = [(["--model", "nope.py:build"], "does not exist"),
                (["--model", "guarded.py:nobuild"], "has no 'nobuild'; its functions: build, not_a_model"),
                (["--model", "guarded.py:not_a_model"], "returned a int, not a workbench Model"),
                (["--model", "guarded.py:build", "--evaluate", "critical:nope"], "unknown parameter 'nope'"),
                (["--model", "guarded.py:build", "--evaluate", "critical:g"], "its nominal is 0"),
                (["--model", "guarded.py:build", "--tol", "c=5"], "a bare spread needs %"),
                (["oscillator", "--model", "guarded.py:build"], "one of them")]
    for extra, message in refusals:
        assert cli.main(["campaign", *extra, "--serial", "--out", "r"]) == 2, extra
        assert message in _one_line(capsys), extra
    (tmp_path / "broken.py").write_text("raise RuntimeError('no model today')\n")
    assert cli.main(["campaign", "--model", "broken.py:build", "--serial", "--out", "r"]) == 1
    assert "RuntimeError: no model today" in _one_line(capsys)
    assert not (tmp_path / "r").exists()


SCRIPT = '''
"""A user's script without `if __name__ == "__main__":` that runs a campaign on a LocalCluster."""
from workbench import Model
from workbench.campaign import Campaign, uniform

m = Model("oscillator")
mass, k, g = m.param("m", 1.0, "kg"), m.param("k", 4.0, "N/m"), m.param("g", 0.05, "N s/m")
m.second_order([[mass]], [[g]], [[k]])
print("top level ran", flush=True)
result = Campaign(m, {{"g": uniform(abs=0.1)}}, samples=400, seed=1).run(workers=2, batch_size=100)
print("workers", result.stats["workers"], "stable", result.yield_("stable").passed, "of", result.n_samples)
'''


def test_script_without_a_main_guard_runs_its_campaign_on_a_local_cluster(tmp_path):
    """The workers do not re-run the script (Dask's "Nanny failed to start" otherwise)."""
    script = tmp_path / "script.py"
    script.write_text(SCRIPT.format())
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(HERE.parent), os.environ.get("PYTHONPATH", "")]),
           "MPLBACKEND": "Agg", "WORKBENCH_PROGRESS": "0"}
    proc = subprocess.run([sys.executable, str(script)], cwd=str(tmp_path), env=env, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.count("top level ran") == 1 and "Nanny failed" not in proc.stderr
    # the pilot batch ran here, the other three on the two workers; stable iff g > 0: P = 0.075 / 0.1
    line = proc.stdout.strip().splitlines()[-1]
    assert line.startswith("workers 2 stable ") and line.endswith(" of 400")
    assert abs(int(line.split()[3]) - 300) <= 8


def test_critical_evaluation_agrees_with_the_case_s_own_crossing_route():
    """critical:K1 (critical_values: a grid, Brent on the Hurwitz minor) against the case's
    campaign route (K1 affine: the real roots of Im(P0(jw) Q(-jw)), each confirmed by counts)."""
    from workbench.registry import load_case

    case = load_case("electrodynamic_isolator")
    tol = {"m1": "rel:0.1", "c1": "rel:0.1", "Bl": "rel:0.1", "R": "rel:0.1"}
    ours = Campaign(case, tol, evaluate="critical:K1:0:20000", samples=6, seed=2).run(serial=True).table
    theirs = Campaign(case, tol, samples=6, seed=2).run(serial=True).table
    assert (ours["stable"] == 1).all() and ours["K1_critical_below"].isna().all()
    assert np.allclose(ours["K1_critical_above"], theirs["K1_critical"], rtol=1e-9)


def test_abscissa_evaluation_against_the_damped_oscillator():
    r = Campaign(oscillator_model(), {"g": uniform(abs=0.5), "k": uniform(rel=0.1)}, evaluate="abscissa",
                 samples=512, seed=3).run(serial=True, batch_size=100)
    t = r.table
    assert r.outputs == ["spectral_abscissa", "damping_ratio"] and (t["error"] == "").all()
    g, k = t["g"].to_numpy(), t["k"].to_numpy()
    under = g ** 2 < 4 * k                  # s = -g/2 +- j sqrt(k - g^2/4): zeta = g / (2 sqrt(k)), m = 1 kg
    assert under.all() and (g < 0).any()
    assert np.allclose(t["spectral_abscissa"], -g / 2, rtol=1e-9, atol=1e-12)
    assert np.allclose(t["damping_ratio"], g / (2 * np.sqrt(k)), rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match="a Model cannot evaluate 'poles'"):
        Campaign(oscillator_model(), {"g": uniform(abs=0.5)}, evaluate="poles")


def test_a_campaign_started_while_a_script_is_imported_again_is_stopped_in_one_line(client, monkeypatch):
    import multiprocessing

    from workbench.campaign import MainGuardError
    from workbench.campaign.cluster import check_not_bootstrapping

    check_not_bootstrapping()                                          # a plain process: nothing to say
    with pytest.raises(MainGuardError, match="inside a Dask worker"):  # a model file starting one on a worker
        client.submit(check_not_bootstrapping, pure=False).result()
    monkeypatch.setattr(multiprocessing.current_process(), "_inheriting", True, raising=False)
    with pytest.raises(MainGuardError, match='if __name__ == "__main__":'):   # a child importing the script
        Campaign(oscillator_model(), {"g": uniform(abs=0.1)}, samples=10_000).run(workers=2, batch_size=100)


def _worker_environ():
    return {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MALLOC_TRIM_THRESHOLD_")}


_ENVIRON_AT_IMPORT = _worker_environ()      # before the module's cluster was started


def test_local_cluster_workers_are_single_threaded_and_leave_this_process_alone(client, monkeypatch):
    assert _worker_environ() == _ENVIRON_AT_IMPORT       # the nannies' variables are not left here
    for env in client.run(_worker_environ).values():
        assert env["OMP_NUM_THREADS"] == "1" and env["OPENBLAS_NUM_THREADS"] == "1"
        assert env["MALLOC_TRIM_THRESHOLD_"] == _ENVIRON_AT_IMPORT["MALLOC_TRIM_THRESHOLD_"]   # glibc's own unless set
    # the test session itself runs on one thread (tests/conftest.py): with other counts here, the
    # workers still get one thread and this process keeps its own
    from workbench.campaign.cluster import local_client

    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        monkeypatch.setenv(var, "3")
    c, owned = local_client(1)
    try:
        for env in c.run(_worker_environ).values():
            assert env["OMP_NUM_THREADS"] == "1" and env["OPENBLAS_NUM_THREADS"] == "1"
        assert os.environ["OMP_NUM_THREADS"] == os.environ["OPENBLAS_NUM_THREADS"] == "3"
    finally:
        for o in owned:
            o.close()
