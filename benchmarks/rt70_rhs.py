"""RT-70 seven-body plant (seed 002 eq. 9): one evaluation of A(q), B(q, q') and the
right-hand side, symbolic vs CasADi virtual machine vs generated C, side by side.

Routes:
  symbolic   substitute numbers into the SX expressions and fold them (ca.evalf(ca.substitute))
  vm         casadi.Function evaluated by CasADi's virtual machine
  generated  CodeGenerator C compiled with gcc (-O1), loaded with casadi.external
             (skipped, with the reason, when no compiler is found)
plus 1000 right-hand sides in one call (Function.map) and a 0.2 s free RK4 simulation. Then the
two forms of ``Plant.rhs_function`` on the virtual machine:
  matrix   A(q) and B(q, q') formed as matrices, b = Q - B q', solve with the plant's linsol
  vector   B q' = S (Theta_C (S'^T q') + Phi_C Theta_C V0) as products of vectors, A from its
           upper triangle, common subexpressions shared, LDL^T solve
(SX instructions, one call, a map over 1000 points, the construction of a CVODES integrator,
which builds the Jacobian of the right-hand side, and the largest difference: rounding).

Run: .venv/bin/python benchmarks/rt70_rhs.py
"""
from __future__ import annotations

import tempfile
import time

import casadi as ca
import numpy as np

from cases import _rt70 as rt
from workbench import multibody as mb


def per_call(f, *args, repeats=200) -> float:
    f(*args)
    t0 = time.perf_counter()
    for _ in range(repeats):
        f(*args)
    return (time.perf_counter() - t0) / repeats


def main() -> None:
    plant = rt.build(friction=False)
    s = plant.system
    n, nu = plant.n, plant.n_inputs
    q0 = rt.pointing_configuration(plant)
    rng = np.random.default_rng(0)
    q = q0 + rng.normal(scale=1e-3, size=n)
    qd = rng.normal(scale=1e-2, size=n)
    x, u = np.concatenate([q, qd]), np.zeros(nu)
    fA, fB, frhs = plant.functions()
    print(f"RT-70 plant: {n} coordinates, {nu} inputs; SX instructions A {fA.n_instructions()}, "
          f"B {fB.n_instructions()}")

    # symbolic: substitution into the expression graph
    def sym_A():
        return ca.evalf(ca.substitute(s.A, s.q, ca.DM(q)))

    def sym_B():
        return ca.evalf(ca.substitute(ca.substitute(s.B, s.q, ca.DM(q)), s.qd, ca.DM(qd)))

    def sym_rhs():
        A = ca.evalf(ca.substitute(s.A, s.q, ca.DM(q)))
        b = plant.force - ca.mtimes(s.B, s.qd)
        b = ca.evalf(ca.substitute(ca.substitute(ca.substitute(b, s.q, ca.DM(q)), s.qd, ca.DM(qd)),
                                   plant.u, ca.DM(u)))
        return np.linalg.solve(np.array(A), np.array(b))

    t_sym = {"A": per_call(sym_A, repeats=3), "B": per_call(sym_B, repeats=3), "rhs": per_call(sym_rhs, repeats=3)}
    t_vm = {"A": per_call(fA, q), "B": per_call(fB, q, qd), "rhs": per_call(frhs, x, u)}
    with tempfile.TemporaryDirectory() as tmp:
        gen = mb.load_generated(plant.functions(), "rt70_bench", tmp, flags=("-O1",))
        if gen.compiled:
            t_gen = {"A": per_call(gen["A"], q), "B": per_call(gen["B"], q, qd), "rhs": per_call(gen["rhs"], x, u)}
            err = float(np.abs(np.array(gen["rhs"](x, u)) - np.array(frhs(x, u))).max())
            print(f"generated C compiled in {gen.compile_seconds:.1f} s; max |rhs difference| {err:.2g}")
        else:
            t_gen = None
            print(f"generated C not compiled: {gen.reason}")

        print(f"\n{'function':8s} {'symbolic [us]':>14s} {'vm [us]':>10s} {'generated [us]':>15s} "
              f"{'sym/vm':>8s} {'vm/gen':>8s}")
        for k in ("A", "B", "rhs"):
            g = t_gen[k] * 1e6 if t_gen else float("nan")
            print(f"{k:8s} {t_sym[k] * 1e6:14.0f} {t_vm[k] * 1e6:10.1f} {g:15.1f} "
                  f"{t_sym[k] / t_vm[k]:8.0f} {t_vm[k] * 1e6 / g:8.2f}")

        N = 1000
        X = np.tile(x[:, None], (1, N)) + rng.normal(scale=1e-4, size=(2 * n, N))
        U = np.zeros((nu, N))
        m_vm = frhs.map(N, "serial")
        tb_vm = per_call(m_vm, X, U, repeats=3) / N
        line = f"\nbatched rhs (map over {N} points), per point: vm {tb_vm * 1e6:.1f} us"
        if gen.compiled:
            m_gen = gen["rhs"].map(N, "serial")
            tb_gen = per_call(m_gen, X, U, repeats=3) / N
            line += f", generated {tb_gen * 1e6:.1f} us, ratio vm/gen {tb_vm / tb_gen:.2f}"
        print(line)

        # a 0.2 s free simulation with fixed-step RK4 (1 ms steps: rhs evaluations only; CVODES
        # would ask for the Jacobian of the external function at set-up)
        opts = {"number_of_finite_elements": 200}
        xs, ps = ca.MX.sym("x", 2 * n), ca.MX.sym("p", nu)
        routes = [("vm", frhs)] + ([("generated", gen["rhs"])] if gen.compiled else [])
        times = {}
        for name, f in routes:
            F = ca.integrator("sim", "rk", {"x": xs, "p": ps, "ode": f(xs, ps)}, 0.0, 0.2, opts)
            t0 = time.perf_counter()
            xf = np.array(F(x0=x, p=u)["xf"])
            times[name] = time.perf_counter() - t0
            if not np.all(np.isfinite(xf)):
                raise RuntimeError(f"RK4 simulation ({name}) returned non-finite states")
        print("free simulation 0.2 s (RK4, 200 steps): " + ", ".join(f"{k} {v:.2f} s" for k, v in times.items())
              + (f", ratio vm/gen {times['vm'] / times['generated']:.2f}" if "generated" in times else ""))
    print()
    forms(plant, x, rng)


def forms(plant, x: np.ndarray, rng: np.random.Generator) -> None:
    """The matrix and the vector form of ``Plant.rhs_function`` on the virtual machine: instructions,
    one call, a map over 1000 points, a CVODES integrator's construction, their largest difference."""
    n, nu = plant.n, plant.n_inputs
    u = rng.normal(scale=1e4, size=nu)
    N = 1000
    X = np.tile(x[:, None], (1, N)) + rng.normal(scale=1e-4, size=(2 * n, N))
    U = np.tile(u[:, None], (1, N))
    fA, fQ = plant.mass_function(), plant.force_function()
    f_ab = plant._mass_and_force_vector()
    print(f"the two forms of the right-hand side: SX instructions matrix form "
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
