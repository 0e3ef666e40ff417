"""The compiled-kernel cache of map_eval: keyed by the expression (a changed model never
reuses a stale kernel), reused from disk by a later process, safe against a corrupt or
unwritable cache, and off under WORKBENCH_NO_JIT. Results are checked against numpy."""
import os

import casadi as ca
import numpy as np
import pytest

from workbench.symbolic import evaluate as ev

pytestmark = pytest.mark.skipif(not ev.jit_available(), reason="no C compiler")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(tmp_path))
    ev.clear_memory_cache()
    yield tmp_path / "kernels"
    ev.clear_memory_cache()


def _poly(c: float) -> ca.Function:
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    return ca.Function("poly", [x, y], [x * x + c * y, x - y])


X = np.linspace(-2.0, 2.0, 1000)
Y = np.linspace(1.0, 3.0, 1000)


def test_changed_expression_gets_its_own_kernel(cache):
    a, _ = ev.map_eval(_poly(2.0), X, Y, jit=True)
    b, _ = ev.map_eval(_poly(3.0), X, Y, jit=True)      # same name and shape, other constant
    np.testing.assert_array_equal(a, X * X + 2.0 * Y)
    np.testing.assert_array_equal(b, X * X + 3.0 * Y)
    assert len(list(cache.glob("*.so"))) == 2


def test_second_process_loads_from_disk(cache, monkeypatch):
    ev.map_eval(_poly(2.0), X, Y, jit=True)
    ev.clear_memory_cache()                                # as a new process would start

    def no_compile(*args, **kwargs):
        raise AssertionError("compiled again although the disk cache holds the kernel")

    monkeypatch.setattr(ev, "_build", no_compile)
    a, d = ev.map_eval(_poly(2.0), X, Y, jit=True)
    np.testing.assert_array_equal(a, X * X + 2.0 * Y)
    np.testing.assert_array_equal(d, X - Y)


def test_corrupt_cache_file_is_recompiled_with_a_warning(cache):
    ev.map_eval(_poly(2.0), X, Y, jit=True)
    (so,) = cache.glob("*.so")
    so.unlink()                  # a new file: the loaded library stays mapped intact
    so.write_bytes(b"not a shared library")
    ev.clear_memory_cache()
    with pytest.warns(RuntimeWarning, match="cannot be loaded"):
        a, _ = ev.map_eval(_poly(2.0), X, Y, jit=True)
    np.testing.assert_array_equal(a, X * X + 2.0 * Y)
    ev.clear_memory_cache()
    a, _ = ev.map_eval(_poly(2.0), X, Y, jit=True)        # the rewritten file loads again
    np.testing.assert_array_equal(a, X * X + 2.0 * Y)


def test_unwritable_cache_compiles_in_memory_with_a_warning(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("the cache folder cannot be created under a file")
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(blocker))
    ev.clear_memory_cache()
    with pytest.warns(RuntimeWarning, match="cannot write"):
        a, _ = ev.map_eval(_poly(5.0), X, Y, jit=True)
    np.testing.assert_array_equal(a, X * X + 5.0 * Y)
    ev.clear_memory_cache()


def test_no_jit_uses_the_virtual_machine(cache, monkeypatch):
    monkeypatch.setenv("WORKBENCH_NO_JIT", "1")
    ev.jit_available.cache_clear()
    try:
        assert not ev.jit_available()
        n = ev.JIT_MIN_POINTS + 10
        x, y = np.linspace(0, 1, n), np.linspace(1, 2, n)
        a, _ = ev.map_eval(_poly(2.0), x, y)
        np.testing.assert_allclose(a, x * x + 2.0 * y, rtol=1e-15)
        assert not cache.exists() or not list(cache.glob("*.so"))
    finally:
        monkeypatch.delenv("WORKBENCH_NO_JIT")
        ev.jit_available.cache_clear()


def test_atomic_write_leaves_no_staging_file_when_the_write_fails(tmp_path, monkeypatch):
    """One home for the caches' atomic writes (kernels, grid kernels, MSTMM library, generated C,
    compiler probes): a failure between staging and replace removes the staging file."""
    target = tmp_path / "sub" / "lib.so"
    ev.atomic_write(target, b"old")
    assert target.read_bytes() == b"old"

    def broken(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(ev.os, "replace", broken)
    with pytest.raises(OSError, match="disk full"):
        ev.atomic_write(target, b"new")
    assert target.read_bytes() == b"old" and sorted(p.name for p in target.parent.iterdir()) == ["lib.so"]


def test_atomic_write_gives_a_new_file_the_usual_mode(tmp_path):
    """The cached libraries were mode 0600 (mkstemp's), unreadable by the other users of a
    shared cache folder: a file written here gets what open() would give it (0666 less the
    umask, which os.umask reports when set and restored)."""
    import stat

    mask = os.umask(0o022)
    os.umask(mask)
    ev.atomic_write(tmp_path / "lib.so", b"x")
    plain = tmp_path / "plain"
    plain.write_bytes(b"x")
    assert stat.S_IMODE((tmp_path / "lib.so").stat().st_mode) == stat.S_IMODE(plain.stat().st_mode) == 0o666 & ~mask


def test_cache_locks_are_new_in_a_forked_child():
    """A child forked while another thread held the cache lock inherited it held and waited
    forever on its first kernel (review2): the locks are made anew after a fork."""
    if not hasattr(os, "fork"):
        pytest.skip("no fork")
    from _fork import forked_exit_code

    code = forked_exit_code(lambda: ev._LOCK.acquire(timeout=2), [ev._LOCK])   # held by "another thread"
    assert code == 0, "the forked child could not take the cache lock" if code is None else code
