"""The SIMD grid kernels of ``grid_eval`` and the stability map built on them.

Independent routes: CasADi's own virtual machine (``Function.map`` on the meshgrid, no
code written by workbench) for every operation the kernel writer translates, bit for bit
and special values included; eigenvalues and 60-digit roots (mpmath) for the counts; the
kernel cache's behaviour (changed expression, second process, corrupt, unwritable or
foreign files, ``WORKBENCH_NO_JIT``) as in tests/test_kernel_cache.py.
"""
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from _hard_polynomials import OFF_AXIS, affine_model, polynomials, reference
from workbench import Model, native, stability_map
from workbench.symbolic import evaluate as ev

pytestmark = pytest.mark.skipif(not ev.jit_available(), reason="no C compiler")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(tmp_path))
    ev.clear_memory_cache()
    yield tmp_path / "kernels"
    ev.clear_memory_cache()


@pytest.fixture
def jit_everywhere(monkeypatch):
    """Small maps (the tests' sizes) through the compiled grid kernel too."""
    monkeypatch.setattr(ev, "JIT_MIN_POINTS", 0)


def _all_ops() -> ca.Function:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    outs = [x + y, x - y, x * y, x / y, -x, ca.fabs(x), x * x, 2 * y, 1 / x, ca.sign(x), ca.sign(x * y),
            x < y, x <= y, x == y, x != y, ca.logic_or(x, y), ca.logic_and(x, y), ca.logic_not(x),
            ca.if_else(x > 0, y, 3 * y), ca.copysign(x, y), ca.sqrt(x), ca.exp(y), ca.log(x), ca.sin(x),
            ca.cos(y), ca.tan(x), ca.atan(x), ca.tanh(y), ca.floor(x), ca.ceil(y), ca.erf(x), x ** y, x ** 3,
            ca.atan2(x, y), ca.fmin(x, y), ca.fmax(x, y), ca.fmod(x, y), ca.hypot(x, y), ca.log1p(x),
            ca.expm1(y), ca.SX(-0.0) * x, ca.SX(np.inf) + 0 * y, ca.sinh(x), ca.asinh(y)]
    return ca.Function("all_ops", [x, y], outs)


SPECIAL = np.array([-np.inf, -3.5, -1.0, -0.0, 0.0, 5e-324, 1e-300, 0.5, 1.0, 2.0, 7.25, 1e300, np.inf, np.nan])


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.all((a == b) & (np.signbit(a) == np.signbit(b)) | (np.isnan(a) & np.isnan(b))))


@pytest.mark.parametrize("nx", [len(SPECIAL), 8, 3])         # rows padded to whole vectors, or not
def test_every_translated_operation_matches_the_virtual_machine_bit_for_bit(cache, nx):
    f = _all_ops()
    xs, ys = SPECIAL[:nx], SPECIAL[::-1]
    with np.errstate(all="ignore"):
        got = ev.grid_eval(f, xs, ys, jit=True)
    gx, gy = np.meshgrid(xs, ys)
    vm = f.map(gx.size)(gx.ravel()[None, :], gy.ravel()[None, :])
    assert len(list(cache.glob("grid_*.so"))) == 1
    for k, (g, r) in enumerate(zip(got, vm)):
        r = np.array(r, dtype=float).reshape(gx.shape)
        assert g.shape == gx.shape
        assert _same_bits(g, r), (k, f.name_out(k), g, r)


def test_integer_outputs_and_validation(cache):
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("ints", [x, y], [ca.floor(x) - ca.floor(y), x > y])
    xs, ys = np.linspace(-5.0, 5.0, 21), np.linspace(-3.0, 3.0, 13)
    a, b = ev.grid_eval(f, xs, ys, dtypes=[np.int8, np.int32], jit=True)
    gx, gy = np.meshgrid(xs, ys)
    assert a.dtype == np.int8 and b.dtype == np.int32
    np.testing.assert_array_equal(a, np.floor(gx) - np.floor(gy))
    np.testing.assert_array_equal(b, gx > gy)
    with pytest.raises(ValueError, match="dtypes"):
        ev.grid_eval(f, xs, ys, dtypes=[np.uint8, np.int8])
    with pytest.raises(ValueError, match="2 outputs, got 1 dtypes"):
        ev.grid_eval(f, xs, ys, dtypes=[np.int8])
    with pytest.raises(ValueError, match="1-D"):
        ev.grid_eval(f, gx, ys)
    with pytest.raises(ValueError, match="two scalars"):
        ev.grid_eval(ca.Function("one", [x], [x]), xs, ys)


def test_grid_kernel_cache(cache, monkeypatch):
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    xs, ys = np.linspace(-2.0, 2.0, 50), np.linspace(1.0, 3.0, 40)
    gx, gy = np.meshgrid(xs, ys)

    def poly(c):
        return ca.Function("poly", [x, y], [x * x + c * y])

    (a,) = ev.grid_eval(poly(2.0), xs, ys, jit=True)
    (f2,) = cache.glob("grid_*.so")
    (b,) = ev.grid_eval(poly(3.0), xs, ys, jit=True)     # same name and shape, other constant
    (f3,) = set(cache.glob("grid_*.so")) - {f2}
    np.testing.assert_array_equal(a, gx * gx + 2.0 * gy)
    np.testing.assert_array_equal(b, gx * gx + 3.0 * gy)

    ev.clear_memory_cache()                                # as a new process would start
    real_build = native.compile_c

    def no_compile(*args, **kwargs):
        raise AssertionError("compiled again although the disk cache holds the kernel")

    monkeypatch.setattr(native, "compile_c", no_compile)
    (a,) = ev.grid_eval(poly(2.0), xs, ys, jit=True)
    np.testing.assert_array_equal(a, gx * gx + 2.0 * gy)
    monkeypatch.setattr(native, "compile_c", real_build)

    # another expression's kernel and its record under poly(2)'s file names: refused by the
    # record's key, compiled again (in a fresh folder: the dynamic loader reuses a library
    # already loaded by path)
    fresh = cache.parent / "fresh"
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(fresh))
    ev.clear_memory_cache()
    (fresh / "kernels").mkdir(parents=True)
    (fresh / "kernels" / f2.name).write_bytes(f3.read_bytes())
    (fresh / "kernels" / f2.with_suffix(".json").name).write_bytes(f3.with_suffix(".json").read_bytes())
    with pytest.warns(RuntimeWarning, match="cannot be loaded .*another key"):
        (a,) = ev.grid_eval(poly(2.0), xs, ys, jit=True)
    np.testing.assert_array_equal(a, gx * gx + 2.0 * gy)

    # a corrupt file: a warning, compiled again, and the rewritten file loads
    corrupt = cache.parent / "corrupt"
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(corrupt))
    ev.clear_memory_cache()
    (corrupt / "kernels").mkdir(parents=True)
    (corrupt / "kernels" / f2.name).write_bytes(b"not a shared library")
    with pytest.warns(RuntimeWarning, match="cannot be loaded"):
        (a,) = ev.grid_eval(poly(2.0), xs, ys, jit=True)
    np.testing.assert_array_equal(a, gx * gx + 2.0 * gy)
    assert (corrupt / "kernels" / f2.name).read_bytes() != b"not a shared library"


def test_unwritable_cache_and_no_jit(tmp_path, monkeypatch):
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("poly", [x, y], [x * x + 5.0 * y])
    xs, ys = np.linspace(-2.0, 2.0, 30), np.linspace(1.0, 3.0, 20)
    gx, gy = np.meshgrid(xs, ys)
    blocker = tmp_path / "a_file"
    blocker.write_text("the cache folder cannot be created under a file")
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(blocker))
    ev.clear_memory_cache()
    with pytest.warns(RuntimeWarning, match="cannot write"):
        (a,) = ev.grid_eval(f, xs, ys, jit=True)
    np.testing.assert_array_equal(a, gx * gx + 5.0 * gy)
    ev.clear_memory_cache()

    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(tmp_path / "c"))
    monkeypatch.setenv("WORKBENCH_NO_JIT", "1")
    assert not ev.jit_available()
    (a,) = ev.grid_eval(f, xs, ys, jit=True)
    np.testing.assert_array_equal(a, gx * gx + 5.0 * gy)
    assert not list((tmp_path / "c").rglob("*.so"))


# ------------------------------------------------------------------ counts through the grid kernel
def test_coil_isolator_map_agrees_with_eigenvalues_and_with_the_casadi_kernel(cache, jit_everywhere):
    from _models import coil_isolator

    from workbench.stability.maps import evaluate_counts
    from workbench.stability.scaled_charpoly import reduce_charpoly

    m = coil_isolator()
    smap = stability_map(m, ("K1", 0.0, 6000.0, 61), ("K0", -50.0, 50.0, 43))
    assert list(cache.glob("grid_*.so"))                         # the grid kernel made the map
    rp = reduce_charpoly(m, ["K1", "K0"], {}, box=[(0.0, 6000.0), (-50.0, 50.0)])
    gx, gy = np.meshgrid(smap.x, smap.y)
    counts, nbad, invalid = evaluate_counts(rp, gx, gy)          # CasADi's mapped kernel
    np.testing.assert_array_equal(smap.unstable, counts)
    assert smap.fallback_points == nbad and not invalid.any()
    f = m.function(m.A, ["K1", "K0"])
    ev_counts = np.array([[np.sum(np.linalg.eigvals(np.array(f(a, b), dtype=float)).real >= 0)
                           for a in smap.x] for b in smap.y])
    np.testing.assert_array_equal(smap.unstable, ev_counts)
    assert 0 < smap.stable_fraction < 1


def test_tiny_entries_nan_and_zero_polynomials_through_the_grid_kernel(cache, jit_everywhere):
    from workbench.stability.sturm import exact_counts

    m = Model("tiny")
    x, y = m.param("x", 0.5), m.param("y", 0.5)
    m.coordinates("q")
    m.second_order(ca.SX(x), ca.SX(y), ca.SX(x))                # x s^2 + y s + x
    mp = stability_map(m, ("x", 1e-170, 1.0, 3), ("y", -1e-170, 1.0, 3))
    assert mp.unstable[0, 0] == exact_counts([1e-170, -1e-170, 1e-170])[0] == 2

    m = Model("sqrt_damped")                                     # NaN coefficients for k < 0
    k, zeta = m.param("k", 1.0), m.param("zeta", 0.1)
    m.state_space(ca.vertcat(ca.horzcat(0, 1), ca.horzcat(-k, -2 * zeta * ca.sqrt(k))))
    smap = stability_map(m, ("k", -1.0, 1.0, 21), ("zeta", 0.05, 0.5, 5))
    neg = smap.x < 0
    assert np.all(smap.invalid[:, neg]) and not np.any(smap.invalid[:, ~neg])
    assert not np.any(smap.stable[:, neg])
    for j in np.flatnonzero(~neg):
        assert np.all(smap.unstable[:, j] == (0 if smap.x[j] > 0 else 2))

    m = Model("pq_model")                                        # p s^2 + q s: zero at p = q = 0
    p, q = m.param("p", 1.0), m.param("q", 1.0)
    m.second_order(p, q, 0.0)
    smap = stability_map(m, ("p", -1.0, 1.0, 5), ("q", -1.0, 1.0, 5))
    assert smap.invalid[2, 2] and smap.invalid_points == 1 and not smap.stable[2, 2]
    assert smap.fallback_points >= 1
    assert len(list(cache.glob("grid_*.so"))) == 3


@settings(max_examples=8, deadline=None, derandomize=True)
@given(st.data())
def test_grid_kernel_map_matches_60_digit_roots(tmp_path_factory, data):
    from workbench.stability.scaled_charpoly import reduce_charpoly

    a = data.draw(polynomials())
    seed = data.draw(st.integers(0, 2 ** 32 - 1))
    assume(len(a) >= 2)
    p = a / a[0]
    rng = np.random.default_rng(seed)
    e, f = (rng.standard_normal(len(p)) * np.abs(p) * 10.0 ** rng.uniform(-9, -5) for _ in range(2))
    e[0] = f[0] = 0.0
    m = affine_model(p, e, f)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(ev, "JIT_MIN_POINTS", 0)
        mp.setenv("WORKBENCH_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "grid_60_digits"))
        smap = stability_map(m, ("x", -1.0, 1.0, 5), ("y", -1.0, 1.0, 4))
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


@pytest.mark.parametrize("jit", [True, False])
def test_structurally_zero_outputs_are_zeros_not_leftover_memory(cache, jit):
    """An output with no nonzero (an empty entry of a sparse state matrix) is never written by a
    kernel; map_eval once returned np.empty's leftover memory there (the benchmark's eigenvalue
    route saw A[0, 0] = 2.0 after a map had freed its counts)."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    A = ca.SX(2, 2)
    A[0, 1] = x * y
    f = ca.Function("sparse_entries", [x, y], [A[0, 0], A[0, 1], A[1, 0]])
    assert f.sparsity_out(0).nnz() == 0
    n = ev.JIT_MIN_POINTS + 17
    xs, ys = np.linspace(-1.0, 1.0, n), np.linspace(2.0, 3.0, n)
    for _ in range(3):
        junk = np.full(n + ev.CHUNK, 7.0)        # memory np.empty may hand out next
        del junk
        z0, v, z1 = ev.map_eval(f, xs, ys, jit=jit)
        assert not z0.any() and not z1.any()
        np.testing.assert_array_equal(v, xs * ys)
    junk = np.full((40, 48), 7.0)
    del junk
    z0, v, z1 = ev.grid_eval(f, xs[:40], ys[:37], jit=jit)
    assert not z0.any() and not z1.any()
    np.testing.assert_array_equal(v, xs[:40][None, :] * ys[:37][:, None])


def _child_map(q):
    from _models import coil_isolator

    smap = stability_map(coil_isolator(), ("K1", 0.0, 6000.0, 40), ("K0", -50.0, 50.0, 30))
    q.put((ev._parallel_mode(), smap.unstable.tolist()))


def test_forked_child_gets_a_serial_grid_kernel(cache, jit_everywhere):
    """libgomp's threads do not survive fork: a child of a process that ran OpenMP kernels
    compiles (or loads) the serial kernel and gets the same counts."""
    import multiprocessing as mp

    from _models import coil_isolator

    if ev._parallel_mode() != "openmp":
        pytest.skip("no OpenMP")
    parent = stability_map(coil_isolator(), ("K1", 0.0, 6000.0, 40), ("K0", -50.0, 50.0, 30))
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=_child_map, args=(q,))
    p.start()
    mode, counts = q.get(timeout=120)
    p.join(30)
    assert mode == "serial" and p.exitcode == 0
    assert counts == parent.unstable.tolist()


# ------------------------------------------------------------------ the kernel writer and its inputs
def test_a_changed_kernel_writer_does_not_load_the_old_kernel_from_disk(cache, monkeypatch):
    """The disk key hashes the kernel's C, not only the constant "workbench-grid-v1": a new
    version of the C writer (here: the translation of OP_ADD changed) must not load the
    kernel the old writer compiled and return the old writer's numbers."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("plus", [x, y], [x + y])
    assert ca.OP_ADD in [f.instruction_id(k) for k in range(f.n_instructions())]
    xs, ys = np.linspace(-2.0, 2.0, 11), np.linspace(1.0, 3.0, 5)
    gx, gy = np.meshgrid(xs, ys)
    (a,) = ev.grid_eval(f, xs, ys, jit=True)
    np.testing.assert_array_equal(a, gx + gy)
    ev.clear_memory_cache()                                  # a new process, the new writer
    monkeypatch.setitem(ev._BINARY, ca.OP_ADD, "(({a}+{b})+WB_SPLAT(1.0))")
    (b,) = ev.grid_eval(f, xs, ys, jit=True)
    np.testing.assert_array_equal(b, gx + gy + 1.0)


@pytest.mark.parametrize("jit", [True, False])
def test_non_native_byte_order_dtypes_give_the_right_numbers(cache, jit):
    """dtypes=['>f8'] passes the check (its code 'f8' is in the table): the kernel must not
    write native doubles into a big-endian array (3.0 would read back as 3e-319)."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("p", [x, y], [x * x + 2 * y, x - y])
    xs, ys = np.linspace(-1.0, 1.0, 9), np.linspace(0.0, 1.0, 3)
    gx, gy = np.meshgrid(xs, ys)
    a, b = ev.grid_eval(f, xs, ys, dtypes=[">f8", ">i4"], jit=jit)
    np.testing.assert_array_equal(a, gx * gx + 2 * gy)
    np.testing.assert_array_equal(b, np.trunc(gx - gy))


def test_complex_axes_are_refused_not_truncated(cache):
    """Complex axes are refused: dropping their imaginary part (with only numpy's
    ComplexWarning) would return the map of the real parts as the map of the given points."""
    from workbench.stability.maps import grid_counts
    from workbench.stability.scaled_charpoly import reduce_charpoly
    from _models import third_order_loop

    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("p", [x, y], [x + y])
    with pytest.raises(TypeError, match="complex"):
        ev.grid_eval(f, np.array([1.0 + 1j, 2.0]), np.array([1.0]))
    with pytest.raises(TypeError, match="complex"):
        ev.grid_eval(f, np.array([1.0]), np.array([1.0 + 0j]))
    m = third_order_loop()
    rp = reduce_charpoly(m, ["K", "a"], {}, box=[(0.0, 10.0), (1.0, 5.0)])
    with pytest.raises(TypeError, match="complex"):
        grid_counts(rp, np.array([1.0 + 2j, 3.0]), np.array([2.0]))


def test_a_broken_compiler_is_not_run_again_on_every_map(cache, tmp_path, monkeypatch):
    """With a compiler on the path that does not work, every grid_eval of JIT_MIN_POINTS
    points or more would run it again unless grid_eval asks what jit_available learnt (that
    it is broken): each stability map would pay a failed compile."""
    cc = tmp_path / "broken-cc"
    cc.write_text("#!/bin/sh\nexit 1\n")
    cc.chmod(0o755)
    calls = []
    real_build = native.compile_c

    def counting(source, *args, **kwargs):
        if Path(source).name.startswith("grid_"):       # the kernel's compile, not a probe's
            calls.append(1)
        return real_build(source, *args, **kwargs)

    monkeypatch.setenv("CC", str(cc))
    monkeypatch.setattr(native, "compile_c", counting)
    monkeypatch.setattr(ev, "JIT_MIN_POINTS", 0)
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("plus", [x, y], [x + y])
    xs, ys = np.linspace(-2.0, 2.0, 11), np.linspace(1.0, 3.0, 5)
    for _ in range(3):
        (a,) = ev.grid_eval(f, xs, ys)
        np.testing.assert_array_equal(a, xs[None, :] + ys[:, None])
    assert len(calls) == 1


def test_map_eval_refuses_complex_input_as_grid_eval_does():
    from workbench.symbolic.evaluate import map_eval

    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [2 * x])
    with pytest.raises(TypeError, match="complex"):
        map_eval(f, np.array([1.0 + 1e-3j, 2.0]))
    assert map_eval(f, np.array([1.0, 2.0]))[0].tolist() == [2.0, 4.0]
