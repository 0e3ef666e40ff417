"""Electrodynamic isolator (seed 001): three repeated computations, before and after, side by side.

1. The robustness section's stability radii (quick bisection, both designs, both parameter
   groups): the Lienard-Chipart minors expanded symbolically at every bisection trial (before)
   against once per coefficient set (after, the memo of ``workbench.robust.box``).
2. ``Model.numeric`` of the 7th-order model: the mass-matrix check building its CasADi
   functions at every call (before, emulated by dropping them from the model's cache) against
   reusing them (after).
3. The saturation section's amplifier limiter on recorded numeric points: CasADi's fmin/fmax on
   floats (before) against the float path (after).

Each prints CPU seconds of both routes (``time.process_time``, the machine may be shared), their
ratio, and whether the results are identical.

    python benchmarks/electrodynamic_isolator_speed.py [ROUNDS]   (default 3: the best round of each)
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import workbench.robust.box as box  # noqa: E402
from cases.electrodynamic_isolator import build  # noqa: E402
from cases.electrodynamic_isolator import saturation as sat  # noqa: E402
from cases.electrodynamic_isolator.robust import radii  # noqa: E402

OPTIMUM = {"K1": 134.22028963216098, "K0": 999.9999984527633}   # the design section's quick optimum


def _best(fn, rounds):
    best, out = float("inf"), None
    for _ in range(rounds):
        t = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t)
    return best, out


def _print(label, before, after, same):
    print(f"{label:<46s} before {before:8.3f} s   after {after:8.3f} s   ratio {before / after:6.2f}   "
          f"identical: {same}")


def radius_rows(mdl):
    rows = radii(mdl, "nominal", tol=0.2, max_boxes=30) + radii(mdl, "optimum", tol=0.2, max_boxes=30, **OPTIMUM)
    return [(float(r.radius), r.radius.bracket, r.radius.counterexample) for r in rows]


def main(rounds: int = 3) -> None:
    mdl = build(m1=45.0)
    cached = box._lienard_chipart_cached

    def before():
        box._lienard_chipart_cached = box._lienard_chipart_polys
        try:
            return radius_rows(mdl)
        finally:
            box._lienard_chipart_cached = cached

    def after():
        box._LC_CACHE.clear()             # every round starts without memo: each set is expanded once
        return radius_rows(mdl)

    tb, rb = _best(before, rounds)
    ta, ra = _best(after, rounds)
    _print("stability radii (4 bisections)", tb, ta, rb == ra)

    pts = [dict(K0=1000.0, K1=10.0 + k, c3=100.0 + k) for k in range(400)]

    def numeric_before():
        out = []
        for p in pts:
            mdl._cache.pop("mass_fn", None)
            mdl._cache.pop("lhs_fn", None)
            out.append(mdl.numeric(**p)[0])
        return out

    tb, nb = _best(numeric_before, rounds)
    ta, na = _best(lambda: [mdl.numeric(**p)[0] for p in pts], rounds)
    _print(f"Model.numeric x {len(pts)}", tb, ta, all(np.array_equal(a, b) for a, b in zip(nb, na)))

    rng = np.random.default_rng(0)
    c = rng.normal(0.0, 30.0, 20000)
    lo, hi = rng.normal(-10.0, 5.0, c.size), rng.normal(10.0, 5.0, c.size)
    U = 24.0

    def clip_casadi():
        return [float(ca.fmin(ca.fmax(ca.fmin(ca.fmax(a, b), d), -U), U)) for a, b, d in zip(c, lo, hi)]

    def clip_float():
        return [sat._fmin(sat._fmax(sat._fmin(sat._fmax(a, b), d), -U), U) for a, b, d in zip(c, lo, hi)]

    tb, cb = _best(clip_casadi, rounds)
    ta, cf = _best(clip_float, rounds)
    _print(f"amplifier limiter x {c.size}", tb, ta, cb == cf)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
