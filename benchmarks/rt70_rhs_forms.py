"""RT-70 seven-body plant (seed 002 eq. 9): the two forms of ``Plant.rhs_function`` on CasADi's
virtual machine, side by side.

Forms:
  matrix   A(q) and B(q, q') formed as matrices, b = Q - B q', solve with the plant's linsol
  vector   B q' = S (Theta_C (S'^T q') + Phi_C Theta_C V0) as products of vectors, A from its
           upper triangle, common subexpressions shared, LDL^T solve

Printed: SX instructions, one call, 1000 right-hand sides in one call (Function.map), the
construction of a CVODES integrator (it builds the Jacobian of the right-hand side), the
largest difference of the two forms (rounding).

Run: .venv/bin/python benchmarks/rt70_rhs_forms.py
"""
from __future__ import annotations

import time

import casadi as ca
import numpy as np

from cases import _rt70 as rt


def per_call(f, *args, repeats=200) -> float:
    f(*args)
    t0 = time.perf_counter()
    for _ in range(repeats):
        f(*args)
    return (time.perf_counter() - t0) / repeats


def main() -> None:
    plant = rt.build(friction=False)
    n, nu = plant.n, plant.n_inputs
    q0 = rt.pointing_configuration(plant)
    rng = np.random.default_rng(0)
    x = np.concatenate([q0 + rng.normal(scale=1e-3, size=n), rng.normal(scale=1e-2, size=n)])
    u = rng.normal(scale=1e4, size=nu)
    N = 1000
    X = np.tile(x[:, None], (1, N)) + rng.normal(scale=1e-4, size=(2 * n, N))
    U = np.tile(u[:, None], (1, N))
    fA, fQ = plant.mass_function(), plant.force_function()
    f_ab = plant._mass_and_force_vector()
    print(f"RT-70 plant: {n} coordinates, {nu} inputs; SX instructions matrix form "
          f"{fA.n_instructions() + fQ.n_instructions()} (A {fA.n_instructions()}, Q and b {fQ.n_instructions()}), "
          f"vector form {f_ab.n_instructions()}")
    t, out = {}, {}
    for form in ("matrix", "vector"):
        f = plant.rhs_function(form)
        t[form, "call"] = per_call(f, x, u)
        m = f.map(N, "serial")
        t[form, "map"] = per_call(m, X, U, repeats=3) / N
        out[form] = np.array(m(X, U))
        xs, ps = ca.MX.sym("x", 2 * n), ca.MX.sym("p", nu)
        t0 = time.perf_counter()
        F = ca.integrator("sim", "cvodes", {"x": xs, "p": ps, "ode": f(xs, ps)}, 0.0, 0.01)
        t[form, "integrator"] = time.perf_counter() - t0
        del F
    err = float(np.abs(out["vector"] - out["matrix"]).max() / np.abs(out["matrix"]).max())
    print(f"largest difference of the forms, relative to max |xdot|: {err:.2g}\n")
    print(f"{'':28s} {'matrix':>10s} {'vector':>10s} {'matrix/vector':>14s}")
    for k, label, unit in (("call", "one call", 1e6), ("map", f"per point, map over {N}", 1e6),
                           ("integrator", "CVODES integrator built", 1.0)):
        print(f"{label + (' [us]' if unit > 1 else ' [s]'):28s} {t['matrix', k] * unit:10.2f} "
              f"{t['vector', k] * unit:10.2f} {t['matrix', k] / t['vector', k]:14.2f}")


if __name__ == "__main__":
    main()
