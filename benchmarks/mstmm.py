"""MSTMM vs the finite-element route at equal accuracy on the SIMU tree (seed 000 Table 1).

The paper claims MSTMM is 169.9x faster than its "ordinary dynamics method" (0.775 s vs
131.672 s). Here the ordinary route is an FE model of the same system (beam meshed,
M and K assembled, dense generalized eigensolver); its mesh is refined until its first six
frequencies agree with MSTMM within 0.1 %, then both are timed (best of several runs).
Also timed: the FE route with a converged mesh (32 beam elements).

Side by side, in this process, on the case's 400-point scan of 5-150 Hz: the earlier MSTMM
route (``method="scalar"``: scipy brentq and a zoom per bracket), the numpy-batched one
(``method="batched"``) and the compiled one (``method="compiled"``: det U_bar by the C kernel of
workbench/mstmm/kernel.py, vectorised refinement), all without the mode count
(``count=False``: the 400-point scan and the searches for hidden roots are what guards
against a missed mode); then the default route (``solve_frequencies(tree, lo, hi)``): the
Wittrick-Williams count of workbench/mstmm/count.py gives the number of modes in the band
first, the compiled scan runs on 4 points per mode + 8, and the roots must match the count
(FrequencyResult.complete: proven, not hoped). The compiled kernel is generic (compiled once
per machine, not per system); the default route's cost is printed three ways:

* cold: the first call in a fresh process with an empty kernel cache (compiling the C
  library included), in a child process;
* disk-cached: the first call in a second fresh process (the library loaded from the cache);
* warm: repeated calls in this process (what the README's performance table refers to).

Run: .venv/bin/python benchmarks/mstmm.py (BLAS pinned to one thread for stable timings).
The 50-mode beam-tree row is benchmarks/mstmm_beam50.py.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")    # single-threaded BLAS: stable timings on a shared machine

import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cases.simu_mstmm import BAND_HZ, N_MODES, build, equal_accuracy_mesh, time_fe  # noqa: E402
from workbench.mstmm import solve_frequencies  # noqa: E402

F_HI = 150.0

_CHILD = """
import os, sys, time
sys.path.insert(0, {root!r})
t0 = time.perf_counter()
from cases.simu_mstmm import build
from workbench.mstmm import solve_frequencies
tree = build()
t1 = time.perf_counter()
res = solve_frequencies(tree, {lo!r}, {hi!r}, method="compiled")
t2 = time.perf_counter()
print(t2 - t1, res.frequencies.size)
"""


def time_route(tree, n_grid: int | None, method: str, repeat: int, count) -> tuple[np.ndarray, float, object]:
    """First N_MODES frequencies [Hz], best wall time [s] and the result of one MSTMM route."""
    best, res = np.inf, None
    for _ in range(repeat):
        res = solve_frequencies(tree, BAND_HZ[0], F_HI, n_grid=n_grid, method=method, count=count)
        best = min(best, res.seconds)
    return res.frequencies[:N_MODES], best, res


def first_call(cache: str) -> float:
    """Wall time [s] of the first compiled call in a fresh process with WORKBENCH_CACHE_DIR=cache."""
    env = dict(os.environ, WORKBENCH_CACHE_DIR=cache)
    env.pop("WORKBENCH_NO_JIT", None)
    out = subprocess.run([sys.executable, "-c", _CHILD.format(root=str(ROOT), lo=BAND_HZ[0], hi=F_HI)],
                         capture_output=True, text=True, env=env, check=True)
    return float(out.stdout.split()[0])


def main() -> None:
    tree = build()
    with tempfile.TemporaryDirectory() as cache:
        t_cold = first_call(cache)
        t_disk = first_call(cache)
    rows = []
    for n_grid, method, rep, count in ((400, "scalar", 3, False), (400, "batched", 5, False),
                                       (400, "compiled", 30, False), (None, "compiled", 50, "auto")):
        f, t, res = time_route(tree, n_grid, method, rep, count)
        label = {"scalar": "earlier (scalar)", "batched": "numpy batched", "compiled": "compiled, warm"}[method]
        if count:
            name = f"MSTMM default: count + {res.grid.size}-point compiled scan, warm"
            if res.complete is not True:
                raise RuntimeError(f"the default route's roots do not match the count ({res.mode_count})")
        else:
            name = f"MSTMM {label}, {n_grid}-point scan, no count"
        rows.append((name, t, f))
    f_ref = rows[1][2]
    n_eq = equal_accuracy_mesh(tree, f_ref)
    f_eq, t_eq = time_fe(tree, n_eq, repeat=30)
    f_32, t_32 = time_fe(tree, 32, repeat=5)
    f_d = rows[3][2]
    rows.append(("MSTMM default, cold (1st process, compile included)", t_cold, f_d))
    rows.append(("MSTMM default, disk-cached (2nd process, 1st call)", t_disk, f_d))
    print("SIMU tree, first six natural frequencies (one BLAS thread, best of several runs)")
    print(f"{'route':56s} {'time [ms]':>10s} {'max |f/f_ref - 1|':>18s} {'FE(0.1%)/t':>11s} {'FE(conv)/t':>11s}")
    for name, t, f in rows:
        print(f"{name:56s} {1e3 * t:10.3f} {np.max(np.abs(f / f_ref - 1)):18.1e} {t_eq / t:11.3g} {t_32 / t:11.3g}")
    print(f"{f'FE, {n_eq} beam element(s) (equal accuracy, 0.1 %)':56s} {1e3 * t_eq:10.3f} "
          f"{np.max(np.abs(f_eq / f_ref - 1)):18.1e}")
    print(f"{'FE, 32 beam elements (converged)':56s} {1e3 * t_32:10.3f} {np.max(np.abs(f_32 / f_ref - 1)):18.1e}")
    print("(f_ref: the numpy-batched route, 400 points)")
    t_s, t_b, t_c, t_d = (rows[k][1] for k in range(4))
    print(f"speed-up default / compiled 400-point scan without the count: {t_c / t_d:.3g}x; / numpy batched: "
          f"{t_b / t_d:.3g}x; / earlier route: {t_s / t_d:.3g}x")
    print(f"ratio t_FE(0.1 %) / t_MSTMM (default, warm): {t_eq / t_d:.3g}   (target >= 1; paper: 169.9)")
    print(f"ratio t_FE(converged) / t_MSTMM (default, warm): {t_32 / t_d:.3g}   (target >= 10)")


if __name__ == "__main__":
    main()
