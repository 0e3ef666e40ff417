"""The native toolchain (workbench/native.py): compiler and flags, the disk cache and its
records, validation of cached libraries (truncated, corrupted, unrecorded files, in real
processes), concurrent writers, atomic writes, fork safety and ``WORKBENCH_NO_JIT``.

References: numpy and closed forms for the numbers the compiled code returns, SHA-256 of
the files for the records, the mode ``open()`` gives a plain file for the atomic writes.
"""
import ctypes
import hashlib
import json
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from workbench import native

pytestmark = pytest.mark.skipif(not native.jit_available(), reason="no C compiler")

ROOT = Path(__file__).resolve().parents[1]
TWICE = "double wb_twice(double x) { return 2.0 * x; }\n"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(tmp_path))
    native.clear_memory_cache()
    yield tmp_path / "kernels"
    native.clear_memory_cache()


def _twice(path: Path):
    lib = ctypes.CDLL(str(path))
    lib.wb_twice.restype = ctypes.c_double
    lib.wb_twice.argtypes = [ctypes.c_double]
    return lib.wb_twice


def _record_ok(so: Path) -> bool:
    """The record beside ``so`` holds its size and SHA-256 (recomputed here)."""
    rec = json.loads(so.with_suffix(".json").read_text())
    data = so.read_bytes()
    return rec["size"] == len(data) and rec["sha256"] == hashlib.sha256(data).hexdigest()


# ------------------------------------------------------------------ compiler and flags
def test_the_compiler_is_cc_if_set(monkeypatch, tmp_path):
    gcc = native.find_compiler(("gcc", "cc", "clang"))
    monkeypatch.setenv("CC", gcc)
    assert native.compiler() == gcc
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.warns(RuntimeWarning, match="not a command on the PATH: compiled kernels are off"):
        assert native.find_compiler() is None
    with pytest.raises(native.NativeUnavailable, match="no C compiler found .*no-such-cc"):
        native.compiler()
    assert not native.jit_available() and not native.may_compile()
    with pytest.raises(native.NativeUnavailable, match="no-such-cc-xyz"):
        native.compiler("no-such-cc-xyz")


def test_cc_with_arguments_is_a_command_line(monkeypatch, tmp_path):
    """CC="gcc -O0" (or "ccache gcc") is a command with words after it, as make takes it: the
    compiler is found, the words reach every compile, and they are part of its identity (a
    kernel built with other words is another kernel)."""
    gcc = native.find_compiler(("gcc", "cc", "clang"))
    monkeypatch.setenv("CC", f"{gcc} -O0 -DWB_FROM_CC=7")
    assert native.find_compiler() == gcc
    src = tmp_path / "k.c"
    src.write_text("double wb_twice(double x) { return WB_FROM_CC * x; }\n")
    so = native.compile_c(src, tmp_path / "k.so", ("-O2",))
    lib = ctypes.CDLL(str(so))
    lib.wb_twice.restype, lib.wb_twice.argtypes = ctypes.c_double, [ctypes.c_double]
    assert lib.wb_twice(2.0) == 14.0
    assert "-DWB_FROM_CC=7" in native._compiler_identity(gcc)


def test_flags_are_the_base_and_what_the_compiler_takes(cache, monkeypatch):
    monkeypatch.setattr(native, "_PROBES", {})                    # as a new process
    base = native.compile_flags(native.KERNEL_FLAGS, native=False)
    assert base == ("-O3", "-ffp-contract=off", "-fno-math-errno")
    full = native.compile_flags(native.KERNEL_FLAGS, native=True, openmp=True)
    assert full[:3] == base and set(full[3:]) <= {"-march=native", "-fopenmp"}
    probes = json.loads((cache / "probes.json").read_text())        # remembered for the next process
    (entry,) = probes.values()
    assert set(entry) >= {"-march=native", "-fopenmp"}
    assert ("-march=native" in full) == entry["-march=native"] and ("-fopenmp" in full) == entry["-fopenmp"]
    monkeypatch.setenv("WORKBENCH_NO_OPENMP", "1")
    assert "-fopenmp" not in native.compile_flags(native=True, openmp=True)
    assert not native.openmp_available()


def test_a_compile_refused_with_march_native_is_run_again_without(tmp_path):
    """A compiler (or assembler) that does not know this CPU: the library is built without
    -march=native, and works."""
    gcc = native.find_compiler(("gcc", "cc", "clang"))
    cc = tmp_path / "picky-cc"
    cc.write_text(f'#!/bin/sh\nfor a in "$@"; do [ "$a" = -march=native ] && exit 1; done\nexec {gcc} "$@"\n')
    cc.chmod(0o755)
    src = tmp_path / "twice.c"
    src.write_text(TWICE)
    so = native.compile_c(src, tmp_path / "twice.so", ("-O2", "-march=native"), compiler=str(cc))
    assert _twice(so)(1.25) == 2.5
    src.write_text("not C at all\n")
    with pytest.raises(native.CompileError, match="compiling twice.c failed"):
        native.compile_c(src, tmp_path / "bad.so", ("-O2",), compiler=str(cc))


def test_a_native_library_is_keyed_by_the_cpu_it_was_compiled_for(cache, monkeypatch):
    """-march=native libraries in a cache folder shared by machines (a home directory on a
    cluster's nodes) must not be handed to another CPU (SIGILL): the key holds the CPU."""
    recipe = native.Recipe("twice", TWICE, native=True)
    if "-march=native" not in native.compile_flags(recipe.flags, native=True):
        pytest.skip("the compiler does not take -march=native")
    portable = native.Recipe("twice", TWICE, native=False)
    here, plain = native.cache_path(recipe), native.cache_path(portable)
    monkeypatch.setattr(native, "_host_cpu", lambda: "another cpu")
    assert native.cache_path(recipe) != here
    assert native.cache_path(portable) == plain                   # no -march=native: any CPU


def test_the_key_holds_source_flags_parts_and_linked_files(cache, tmp_path):
    obj = tmp_path / "extra.o"
    (tmp_path / "extra.c").write_text("double wb_extra(double x) { return x + 1.0; }\n")
    subprocess.run([native.compiler(), "-c", "-fPIC", str(tmp_path / "extra.c"), "-o", str(obj)], check=True)
    r = native.Recipe("twice", TWICE, native=False)
    paths = {native.cache_path(r),
             native.cache_path(native.Recipe("twice", TWICE + "\n", native=False)),
             native.cache_path(native.Recipe("twice", TWICE, native=False, flags=("-O2",))),
             native.cache_path(native.Recipe("twice", TWICE, native=False, key=("other",))),
             native.cache_path(native.Recipe("twice", TWICE, native=False, link=(str(obj),)))}
    assert len(paths) == 5
    with_obj = native.cache_path(native.Recipe("twice", TWICE, native=False, link=(str(obj),)))
    (tmp_path / "extra.c").write_text("double wb_extra(double x) { return x + 2.0; }\n")
    time.sleep(0.01)
    subprocess.run([native.compiler(), "-c", "-fPIC", str(tmp_path / "extra.c"), "-o", str(obj)], check=True)
    assert native.cache_path(native.Recipe("twice", TWICE, native=False, link=(str(obj),))) != with_obj


def test_include_dirs_and_linked_objects_reach_the_compiler(cache, tmp_path):
    inc = tmp_path / "inc"
    inc.mkdir()
    (inc / "extra.h").write_text("double wb_extra(double x);\n")
    (tmp_path / "extra.c").write_text("double wb_extra(double x) { return x + 1.0; }\n")
    obj = tmp_path / "extra.o"
    subprocess.run([native.compiler(), "-c", "-fPIC", str(tmp_path / "extra.c"), "-o", str(obj)], check=True)
    src = '#include "extra.h"\ndouble wb_twice(double x) { return 2.0 * wb_extra(x); }\n'
    r = native.Recipe("twice", src, include_dirs=(str(inc),), link=(str(obj),))
    assert native.build(r, _twice).value(1.5) == 5.0


def test_recipe_arguments_are_checked():
    with pytest.raises(ValueError, match="C identifier"):
        native.Recipe("not a name", TWICE)
    with pytest.raises(TypeError, match="source"):
        native.Recipe("twice", 42)
    with pytest.raises(TypeError, match="flags must be a sequence"):
        native.Recipe("twice", TWICE, flags="-O3")
    with pytest.raises(TypeError, match="casadi.Function"):
        native.compile_function("f")


# ------------------------------------------------------------------ build, cache, records
def test_memory_then_disk_then_compile(cache, monkeypatch):
    r = native.Recipe("twice", TWICE)
    first = native.build(r, _twice)
    assert not first.cached and first.value(3.0) == 6.0 and first.seconds > 0
    assert first.path == native.cache_path(r) and _record_ok(first.path)
    rec = json.loads(first.path.with_suffix(".json").read_text())
    assert first.path.stem.endswith(rec["key"][:40])
    assert native.build(r, _twice) is first                       # memory
    native.clear_memory_cache()

    def no_compile(*a, **k):
        raise AssertionError("compiled although the disk cache holds the library")

    monkeypatch.setattr(native, "compile_c", no_compile)
    second = native.build(r, _twice)                              # disk, as a new process
    assert second.cached and second.value(3.0) == 6.0
    assert second.seconds == pytest.approx(first.seconds)


def test_a_lazy_source_is_made_only_when_compiled(cache):
    made = []

    def source():
        made.append(1)
        return TWICE

    r = native.Recipe("twice", source, key=("lazy",), source_in_key=False)
    assert native.build(r, _twice).value(2.0) == 4.0
    native.clear_memory_cache()
    assert native.build(r, _twice).cached and len(made) == 1


@pytest.mark.parametrize("use_cache", [True, False])
def test_a_rebuild_in_the_same_folder_loads_the_new_library(cache, tmp_path, use_cache):
    """Compiled in the caller's folder under the same name, a changed source must give the
    new function: the dynamic loader returns the library it loaded from a path before (the
    first build stays loaded while its function lives), not the file now at that path.
    Reference: 2 x and 3 x at 1.5."""
    folder = tmp_path / "build"
    first = native.build(native.Recipe("twice", TWICE), _twice, folder=folder, cache=use_cache, remember=False)
    thrice = TWICE.replace("2.0 * x", "3.0 * x")
    second = native.build(native.Recipe("twice", thrice), _twice, folder=folder, cache=use_cache, remember=False)
    assert first.value(1.5) == 3.0 and second.value(1.5) == 4.5
    assert (folder / "twice.c").read_text() == thrice and (folder / "twice.so").exists()


def test_an_unwritable_cache_serves_this_process_with_a_warning(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("a file where the cache folder should be")
    monkeypatch.setenv("WORKBENCH_CACHE_DIR", str(blocker))
    native.clear_memory_cache()
    with pytest.warns(RuntimeWarning, match="cannot write"):
        built = native.build(native.Recipe("twice", TWICE), _twice)
    assert built.value(1.0) == 2.0 and built.path is None and not built.cached
    native.clear_memory_cache()


@pytest.mark.parametrize("damage", ["truncated", "corrupted", "no record", "other key"])
def test_a_damaged_library_is_compiled_again_with_one_warning(cache, damage):
    r = native.Recipe("twice", TWICE)
    so = native.build(r, _twice).path
    data = so.read_bytes()
    so.unlink()                       # a new file: the library this process loaded stays intact
    if damage == "truncated":
        so.write_bytes(data[: len(data) // 2])
    elif damage == "corrupted":
        mid = len(data) // 2
        so.write_bytes(data[:mid] + bytes(b ^ 0xFF for b in data[mid:mid + 64]) + data[mid + 64:])
    else:
        so.write_bytes(data)
        rec = so.with_suffix(".json")
        if damage == "no record":
            rec.unlink()
        else:
            rec.write_text(json.dumps({**json.loads(rec.read_text()), "key": "0" * 64}))
    native.clear_memory_cache()
    with pytest.warns(RuntimeWarning, match="cannot be loaded") as seen:
        built = native.build(r, _twice)
    assert len([w for w in seen if "cannot be loaded" in str(w.message)]) == 1
    assert not built.cached and built.value(4.0) == 8.0 and _record_ok(so)
    native.clear_memory_cache()
    assert native.build(r, _twice).cached                          # repaired


def test_a_library_that_does_not_load_is_compiled_again(cache):
    r = native.Recipe("twice", TWICE)
    native.build(r, _twice)
    native.clear_memory_cache()
    calls = []

    def picky(path):
        calls.append(path)
        if len(calls) == 1:
            raise OSError("cannot open shared object file")
        return _twice(path)

    with pytest.warns(RuntimeWarning, match="does not load"):
        built = native.build(r, picky)
    assert not built.cached and built.value(1.0) == 2.0 and _record_ok(native.cache_path(r))


def test_no_jit_refuses_to_compile(cache, monkeypatch):
    monkeypatch.setenv("WORKBENCH_NO_JIT", "1")
    assert not native.jit_available() and not native.may_compile()
    with pytest.raises(native.NativeUnavailable, match="WORKBENCH_NO_JIT"):
        native.build(native.Recipe("twice", TWICE), _twice)
    x = ca.SX.sym("x")
    with pytest.raises(native.NativeUnavailable):
        native.compile_function(ca.Function("f", [x], [2 * x]))
    assert not cache.exists() or not list(cache.glob("*.so"))


def test_compile_function_gives_the_casadi_function_cached(cache, monkeypatch):
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p")
    f = ca.Function("shaped", [x, p], [ca.sin(x) * p, ca.sumsqr(x)])
    g = native.compile_function(f)
    assert isinstance(g, ca.Function) and g.name() == "shaped"
    xv = [0.1, -0.4, 2.0]
    for a, b in zip(g(xv, 3.0), f(xv, 3.0)):
        np.testing.assert_allclose(np.array(a), np.array(b), rtol=1e-15)
    assert native.compile_function(f) is g                         # memory
    native.clear_memory_cache()
    def no_compile(*a, **k):
        raise AssertionError("compiled again")

    monkeypatch.setattr(native, "compile_c", no_compile)
    h = native.compile_function(f)                                 # disk
    np.testing.assert_allclose(np.array(h(xv, 3.0)[1]), np.array(f(xv, 3.0)[1]), rtol=1e-15)
    with pytest.raises(AssertionError, match="compiled again"):
        native.compile_function(f, key_extra=("another build",))   # another key: compiled


# ------------------------------------------------------------------ atomic writes, fork
def test_atomic_write_leaves_no_staging_file_when_the_write_fails(tmp_path, monkeypatch):
    """One home for the caches' atomic writes (libraries, records, compiler probes): a failure
    between staging and replace removes the staging file."""
    target = tmp_path / "sub" / "lib.so"
    native.atomic_write(target, b"old")
    assert target.read_bytes() == b"old"

    def broken(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(native.os, "replace", broken)
    with pytest.raises(OSError, match="disk full"):
        native.atomic_write(target, b"new")
    assert target.read_bytes() == b"old" and sorted(p.name for p in target.parent.iterdir()) == ["lib.so"]


@pytest.mark.parametrize("proc", [True, False])
def test_atomic_write_follows_the_umask_of_the_moment(tmp_path, monkeypatch, proc):
    """A new file gets the mode open() gives a plain file under the same umask (not mkstemp's
    0600), read at each write (also where /proc/self/status has no Umask line, e.g. macOS)."""
    if not proc:
        def no_proc(*a, **k):
            raise FileNotFoundError("/proc/self/status")
        monkeypatch.setattr(native, "open", no_proc, raising=False)
    for mask in (0o022, 0o077):
        old = os.umask(mask)
        try:
            native.atomic_write(tmp_path / f"lib{mask}.so", b"x")
            (tmp_path / f"plain{mask}").write_bytes(b"x")
        finally:
            os.umask(old)
        got = stat.S_IMODE((tmp_path / f"lib{mask}.so").stat().st_mode)
        assert got == stat.S_IMODE((tmp_path / f"plain{mask}").stat().st_mode) == 0o666 & ~mask


def test_locks_are_new_in_a_forked_child(cache):
    """A child forked while another thread held a cache lock would inherit it held and wait
    forever on its first library: the locks are made anew after a fork."""
    if not hasattr(os, "fork"):
        pytest.skip("no fork")
    from _fork import forked_exit_code

    def child() -> bool:
        native.clear_memory_cache()
        return native.build(native.Recipe("twice", TWICE, key=("forked",)), _twice).value(2.0) == 4.0

    code = forked_exit_code(child, [native._LOCK, native._PROBE_LOCK, native._UMASK_LOCK])
    assert code == 0, "the forked child could not take a cache lock" if code is None else code


# ------------------------------------------------------------------ real processes
_CHILD = r"""
import json, sys, warnings
warnings.simplefilter("always")
import casadi as ca, numpy as np
from workbench.symbolic import evaluate as ev
from workbench.mstmm import Beam, Chain, solve_frequencies
from _cantilever import EA, EIY, EIZ, GJ, RJ, L, M
if len(sys.argv) > 1:                        # a common start: both writers past their imports compile at once
    import os, pathlib, time
    gate = pathlib.Path(sys.argv[1])
    (gate / f"ready-{os.getpid()}").touch()
    t_end = time.time() + 120.0
    while len(list(gate.glob("ready-*"))) < int(sys.argv[2]) and time.time() < t_end:
        time.sleep(0.005)
x, y = ca.SX.sym("x"), ca.SX.sym("y")
f = ca.Function("damage_probe", [x, y], [x * x + 3 * y])
xs, ys = np.linspace(-1.0, 1.0, 64), np.linspace(0.0, 2.0, 16)
(grid,) = ev.grid_eval(f, xs, ys, jit=True)
(mapped,) = ev.map_eval(f, xs, np.full(64, 0.5), jit=True)
beam = Chain([Beam(L, EA, EIY, EIZ, GJ, M, RJ)])
res = solve_frequencies(beam, 1.0, 500.0, method="compiled")
print(json.dumps({"grid": grid.tolist(), "map": mapped.tolist(), "freq": res.frequencies.tolist()}))
"""


def _child(cache_root: Path, *args: str) -> subprocess.Popen:
    env = dict(os.environ, WORKBENCH_CACHE_DIR=str(cache_root), PYTHONPATH=f"{ROOT}{os.pathsep}{ROOT / 'tests'}")
    env.pop("WORKBENCH_NO_JIT", None)
    return subprocess.Popen([sys.executable, "-c", _CHILD, *args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _finish(p: subprocess.Popen) -> tuple[dict, str]:
    out, err = p.communicate(timeout=600)
    assert p.returncode == 0, f"child exited with {p.returncode} (negative: killed by that signal)\n{err[-3000:]}"
    return json.loads(out.strip().splitlines()[-1]), err


def _warnings(err: str, text: str) -> int:
    """How many RuntimeWarnings with ``text`` a child printed."""
    return sum("RuntimeWarning" in line and text in line for line in err.splitlines())


def _check_numbers(res: dict) -> None:
    from _cantilever import analytic_cantilever

    xs, ys = np.linspace(-1.0, 1.0, 64), np.linspace(0.0, 2.0, 16)
    np.testing.assert_array_equal(np.array(res["grid"]), xs[None, :] ** 2 + 3 * ys[:, None])
    np.testing.assert_array_equal(np.array(res["map"]), xs ** 2 + 3 * 0.5)
    np.testing.assert_allclose(res["freq"], analytic_cantilever(500.0), rtol=1e-6)


@pytest.fixture(scope="module")
def written_cache(tmp_path_factory):
    """A cache folder with the grid, map and MSTMM kernels written by another process."""
    root = tmp_path_factory.mktemp("native_written")
    res, err = _finish(_child(root))
    _check_numbers(res)
    libs = sorted((root / "kernels").glob("*.so"))
    kinds = sorted(p.name.split("_")[0].rstrip("0123456789") for p in libs)
    assert kinds in (["grid", "map", "mstmm"], ["grid", "mstmm", "ompmap"]), kinds
    assert all(_record_ok(p) for p in libs)
    return root


def test_a_damaged_cache_is_repaired_by_the_next_process(written_cache, tmp_path):
    """A truncated kernel in the cache killed every process that loaded it (SIGBUS) until the
    cache was deleted. Each kernel (grid, map, MSTMM) damaged in another way (truncated,
    code bytes changed at the same length, its record gone; one toolchain loads them all):
    a fresh process warns once per file, gets the right numbers (numpy, the closed-form
    cantilever), and leaves the cache repaired (every library matches its record again)."""
    import shutil

    root = tmp_path / "cache"
    shutil.copytree(written_cache, root)
    libs = sorted((root / "kernels").glob("*.so"))
    assert len(libs) == 3
    for so, damage in zip(libs, ("truncated", "corrupted", "no record")):
        data = so.read_bytes()
        if damage == "truncated":
            so.write_bytes(data[: len(data) // 3])
        elif damage == "corrupted":                      # same length, code bytes changed
            mid = len(data) // 2
            so.write_bytes(data[:mid] + bytes(b ^ 0xFF for b in data[mid:mid + 256]) + data[mid + 256:])
        else:
            so.with_suffix(".json").unlink()
    res, err = _finish(_child(root))
    _check_numbers(res)
    assert _warnings(err, "cannot be loaded") == len(libs), err
    assert sorted((root / "kernels").glob("*.so")) == libs and all(_record_ok(p) for p in libs)


def test_two_processes_compiling_the_same_kernels_at_once_both_succeed(tmp_path):
    root = tmp_path / "cache"
    gate = tmp_path / "gate"                             # both past their imports, then compile together
    gate.mkdir()
    procs = [_child(root, str(gate), "2"), _child(root, str(gate), "2")]
    for p in procs:
        res, err = _finish(p)
        _check_numbers(res)
        assert not _warnings(err, "cannot be loaded") and not _warnings(err, "cannot write"), err
    libs = sorted((root / "kernels").glob("*.so"))
    assert len(libs) == 3 and all(_record_ok(p) for p in libs)
    assert not list((root / "kernels").glob(".staging_*"))


@pytest.mark.parametrize("proc", [True, False])
def test_atomic_write_follows_the_umask_of_the_moment_even_without_proc(tmp_path, monkeypatch, proc):
    """The umask was read once (lru_cache) and guessed 0o022 where /proc/self/status has no
    Umask line (macOS, old kernels): under umask 0o077 a library became 0644, readable by all.
    Reference: the mode open() gives a plain file under the same umask."""
    import os
    import stat

    import workbench.symbolic.evaluate as ev

    if not proc:
        def no_proc(*a, **k):
            raise FileNotFoundError("/proc/self/status")
        monkeypatch.setattr(ev, "open", no_proc, raising=False)
    for mask in (0o022, 0o077):
        old = os.umask(mask)
        try:
            ev.atomic_write(tmp_path / f"lib{mask}.so", b"x")
            (tmp_path / f"plain{mask}").write_bytes(b"x")
        finally:
            os.umask(old)
        got = stat.S_IMODE((tmp_path / f"lib{mask}.so").stat().st_mode)
        assert got == stat.S_IMODE((tmp_path / f"plain{mask}").stat().st_mode) == 0o666 & ~mask
