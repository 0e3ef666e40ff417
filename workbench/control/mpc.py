"""Constrained nonlinear MPC in CasADi, with readable solver status at every step and a safe fallback.

:class:`ShootingMPC` solves, at each sampling instant,

    min_U  sum_k |r(x_k, u_k, p)|^2 + |r_N(x_N, p)|^2  [+ w sum_k 1'(s_k) for soft constraints]
    s.t.   x_{k+1} = f(x_k, u_k, p),  x_0 = measured state,
           u_min <= u_k <= u_max,  |u_k - u_{k-1}| <= du_max (optional rate limit),
           g_min <= g(x_k, u_k, p) <= g_max       (optional; hard, or soft: g_min - s_k <= g <= g_max + s_k,
                                                    s_k >= 0, exact L1 penalty of weight w),

by single shooting over the inputs (``nu x N`` decision variables; for seed 000 the coil current
over the horizon, 0 <= i <= 2 A, with the nonlinear k(i), c(i) inside ``f``). ``p`` is a parameter
vector (a reference, a measured disturbance preview, a model parameter) given at every call
``solve(x0, p=...)``: it enters ``f``, the residuals and the constraints without any rebuild.
Two routes:

* ``method="gn-qp"`` (default, fast): Gauss-Newton SQP. One CasADi function gives the condensed
  QP of an iteration (``H = J'J``, ``J'r``, the linearised constraint rows and their bounds);
  each iteration solves it with a CasADi ``conic`` plugin (``"qpoases"``, ``"osqp"``,
  ``"hpipm"``, ``"daqp"``, ``"proxqp"``, ``"highs"``, ``"qrqp"``, ...). ``iterations=1`` is a
  real-time iteration. With ``fused=True`` (the default with ``codegen=True`` and a plugin that
  can be C-code generated: ``"daqp"``, ``"qrqp"``) the whole step -- the warm start, every
  Gauss-Newton iteration, linearisation, condensed QP and its solution -- is *one* generated and
  compiled function called through persistent buffers (no per-step allocation in CasADi, ~3 us
  of Python per step). Its Gauss-Newton data H = J'J, g = J'r come from a backward condensing
  recursion over the one-step Jacobians (O(N^2 nx nu + N nx^3); J itself is never formed, and
  the tests check H, g against J'J of the AD Jacobian); inputs are checked for shape and dtype
  in Python and for finiteness by a probe the compiled function computes (the full check runs
  only when the probe trips, so bad input still raises before any state changes). Its QP
  answers are accepted only after an explicit check of their KKT conditions (primal
  feasibility, stationarity, complementarity, each entry relative to its own scale), since a
  fused call returns no solver flag; the unfused route applies the same check after the
  plugin's flag.

Soft constraints enter the QP with their rows and slacks in units of each constraint's scale
(its largest finite |bound|) and a slack regularisation ``1e-6 w s_ref`` (the marginal penalty
at a violation s is ``w (1 + 2e-6 s / s_ref)``: exact to that).
* ``method="nlp"``: the same NLP handed to a CasADi ``nlpsol`` plugin (``"ipopt"``,
  ``"sqpmethod"``, ``"fatrop"``, ``"blocksqp"``, ...), built once and warm-started with the
  shifted solution (and, for Ipopt, its multipliers).

Both warm-start from the previous plan shifted by one step. Every call returns an
:class:`MPCStep` with a readable status; when the solver fails (infeasible rate limits or hard
constraints, iteration limit, non-finite output, a hard constraint left violated) the step
applies the safe ``fallback`` input instead and is counted in :attr:`ShootingMPC.stats` --
never hidden. With a linear model, quadratic residuals, a terminal weight equal to the discrete
Riccati solution (:func:`~workbench.control.discrete.dare`) and inactive constraints, the first
move equals the discrete LQR input (the tests check this, with and without parameters).
"""
from __future__ import annotations

import atexit
import inspect
import os
import re
import shutil
import subprocess
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from numbers import Integral, Real

import casadi as ca
import numpy as np

from ..params import ParameterError, check_nonnegative
from .lqr import ControlError

__all__ = ["ShootingMPC", "MPCStep", "MPCStats", "available_solvers"]

_QP_PLUGINS = ("qpoases", "osqp", "hpipm", "daqp", "proxqp", "highs", "qrqp", "superscs", "fatrop")
_NLP_PLUGINS = ("ipopt", "sqpmethod", "fatrop", "blocksqp", "feasiblesqpmethod")
_CODEGEN_QP = ("daqp", "qrqp")          # conic plugins whose calls CasADi can generate as C code
_BIG = 1e20                             # |bound| treated as infinite in the KKT check
_KKT_TOL = 1e-6                         # scaled KKT residual and primal violation accepted from a fused QP
_SOFT_REG = 1e-6                        # slack Hessian of a soft constraint: _SOFT_REG * w_i / (its bound scale)
_DAQP_FLAGS = {1: "optimal", 2: "optimal (soft constraints)", -1: "infeasible", -2: "cycling detected",
               -3: "unbounded", -4: "iteration limit", -5: "non-convex problem",
               -6: "initial working set overdetermined"}


def available_solvers() -> dict[str, list[str]]:
    """The QP (``conic``) and NLP (``nlpsol``) plugins this CasADi build can load."""
    return {"qp": [s for s in _QP_PLUGINS if ca.has_conic(s)],
            "nlp": [s for s in _NLP_PLUGINS if ca.has_nlpsol(s)]}


class MPCStep:
    """One MPC step.

    Attributes:
        u: the input applied now (first move, or the fallback) (nu,).
        U: the whole planned input sequence (nu x N).
        status: readable status, e.g. ``"daqp: optimal"``, ``"qpoases: successful return"``,
            ``"ipopt: Solve_Succeeded"``, ``"hard constraints violated by 0.012 (infeasible)"``.
        success: the solver reported success (and the checks passed).
        fallback: the fallback input was applied instead of the solution.
        iterations: SQP iterations (gn-qp) or solver iterations (nlp).
        time_s: wall time of the call [s].
        cost: sum of squared residuals of the returned plan at the measured state (no penalty).
        violation: largest violation max(g_min - g, g - g_max, 0) of the constraints over the
            planned trajectory (units of g; 0 without constraints; NaN when the step failed).
        raw_status: the solver's own return code/text (formatted when first read).

    ``u`` and ``U`` are the step's own arrays: the controller's next step does not overwrite them.
    """

    __slots__ = ("u", "U", "status", "success", "fallback", "iterations", "time_s", "cost", "violation",
                 "_raw")

    def __init__(self, u: np.ndarray, U: np.ndarray, status: str, success: bool, fallback: bool,
                 iterations: int, time_s: float, cost: float, violation: float = 0.0,
                 raw_status: str | tuple = "") -> None:
        self.u, self.U, self.status, self.success, self.fallback = u, U, status, success, fallback
        self.iterations, self.time_s, self.cost, self.violation = iterations, time_s, cost, violation
        self._raw = raw_status          # a str, or (format string, values) formatted on first read

    @property
    def raw_status(self) -> str:
        r = self._raw
        if not isinstance(r, str):
            r = self._raw = r[0].format(*r[1:])
        return r

    def __repr__(self) -> str:
        return (f"MPCStep(u={self.u!r}, status={self.status!r}, success={self.success}, "
                f"fallback={self.fallback}, iterations={self.iterations}, time_s={self.time_s:.3g}, "
                f"cost={self.cost:.6g}, violation={self.violation:.3g}, raw_status={self.raw_status!r})")


@dataclass
class MPCStats:
    """Per-controller counters: steps, failed steps (fallback applied), statuses (by kind: the
    numbers of each step's status, e.g. a violation or a KKT residual, replaced by "#"), step
    times [s], steps whose plan violates the (soft) constraints and the largest violation."""

    n_steps: int = 0
    n_failed: int = 0
    statuses: Counter = field(default_factory=Counter)
    times: list = field(default_factory=list)
    n_violated: int = 0
    violation_max: float = 0.0

    def time_ms(self, q: float) -> float:
        """Percentile ``q`` (0-100) of the step time [ms]."""
        return float(np.percentile(np.asarray(self.times) * 1e3, q)) if self.times else float("nan")

    @property
    def median_ms(self) -> float:
        return self.time_ms(50)

    @property
    def p99_ms(self) -> float:
        return self.time_ms(99)

    def as_dict(self) -> dict:
        return {"n_steps": self.n_steps, "n_failed": self.n_failed, "statuses": dict(self.statuses),
                "median_ms": self.median_ms, "p99_ms": self.p99_ms, "n_violated": self.n_violated,
                "violation_max": self.violation_max}


class ShootingMPC:
    """Single-shooting nonlinear MPC over a box-(and rate-)constrained input sequence, with
    optional hard or soft state/output constraints and run-time parameters.

    Args:
        f: discrete dynamics ``x_next = f(x, u)`` or ``f(x, u, p)`` (a CasADi SX Function or a
            callable on SX); must return an nx-vector.
        stage: stage residual ``r(x, u[, p])`` (cost |r|^2), a non-empty vector.
        horizon: N, a positive integer number of steps.
        u_min, u_max: input bounds (scalars or nu-vectors), u_min < u_max.
        terminal: terminal residual ``r_N(x[, p])`` (optional).
        du_max: rate limit per step (optional; scalar or nu-vector, > 0).
        method: ``"gn-qp"`` or ``"nlp"``.
        solver: conic plugin (gn-qp) or nlpsol plugin (nlp).
        iterations: Gauss-Newton iterations per step (gn-qp); the unfused route stops early
            when the step is below ``tol`` (inf-norm), the fused one always does all of them.
        fallback: the safe input applied when a step fails (default ``u_min``); with a rate
            limit it is approached at that rate from a previous input inside the bounds.
        solver_options: passed to the plugin (merged over quiet defaults).
        codegen: C-code generate and compile the step's functions (gn-qp).
        nx, nu: state and input sizes (inferred from a Function ``f``).
        constraint: ``g(x, u[, p])`` -> ng-vector, imposed at k = 0..N-1 (optional).
        g_min, g_max: its bounds (scalars or ng-vectors; +-inf for one-sided), g_min <= g_max.
        soft: impose ``g`` through slacks with the exact L1 penalty ``soft_weight * sum(s)``
            (scalar or ng-vector, > 0, units of cost per unit of g) instead of as hard rows.
            The penalty is exact: the plan violates ``g`` only where the constraint's
            multiplier would exceed the weight (its slope grows by a relative 2e-6 per
            violation of the constraint's bound scale: the QP's regularisation).
        n_p: number of run-time parameters (inferred from a 3-input Function ``f``).
        fused: one compiled function for the whole Gauss-Newton step (see module docstring);
            default: ``codegen and solver in ("daqp", "qrqp")``.
        g_tol: a hard constraint left violated by more than ``g_tol * max(1, |its bounds|)``
            (each constraint by its own bounds: a 1 mm limit beside a 100 V one is not
            judged on the 100 V scale) makes the step fail.
        name: prefix of the CasADi function names.
    """

    def __init__(self, f, stage, horizon: int, u_min, u_max, terminal=None, du_max=None,
                 method: str = "gn-qp", solver: str = "qpoases", iterations: int = 1, tol: float = 1e-8,
                 fallback=None, solver_options: dict | None = None, codegen: bool = False,
                 nx: int | None = None, nu: int | None = None, name: str = "mpc", *,
                 constraint=None, g_min=None, g_max=None, soft: bool = False, soft_weight=None,
                 n_p: int | None = None, fused: bool | None = None, g_tol: float = 1e-6) -> None:
        self.N = _positive_int("horizon", horizon, "steps")
        if isinstance(f, ca.Function):
            if f.n_in() not in (2, 3) or f.n_out() < 1:
                raise ParameterError(f"f must be a Function f(x, u) or f(x, u, p), got {f.n_in()} inputs")
            nx = f.size1_in(0) if nx is None else nx
            nu = f.size1_in(1) if nu is None else nu
            if f.n_in() == 3 and n_p is None:
                n_p = f.size1_in(2)
        elif not callable(f):
            raise TypeError(f"f must be a casadi.Function or a callable, got {type(f).__name__}")
        if nx is None or nu is None:
            raise ParameterError("give nx and nu when f is not a casadi.Function")
        self.nx = _positive_int("nx", nx, "states")
        self.nu = _positive_int("nu", nu, "inputs")
        self.n_p = 0 if n_p is None else _positive_int("n_p", n_p, "parameters", allow_zero=True)
        self.u_min = _vec("u_min", u_min, self.nu)
        self.u_max = _vec("u_max", u_max, self.nu)
        if np.any(self.u_max <= self.u_min):
            raise ParameterError(f"input bounds are empty: u_max {self.u_max} must exceed u_min {self.u_min}")
        self.du_max = None if du_max is None else _vec("du_max", du_max, self.nu)
        if self.du_max is not None and np.any(self.du_max <= 0):
            raise ParameterError("du_max must be positive")
        self.fallback = self.u_min.copy() if fallback is None else _vec("fallback", fallback, self.nu)
        if np.any(self.fallback < self.u_min) or np.any(self.fallback > self.u_max):
            raise ParameterError("the fallback input must lie inside [u_min, u_max]")
        if method not in ("gn-qp", "nlp"):
            raise ParameterError(f"method {method!r} unknown; use 'gn-qp' or 'nlp'")
        avail = available_solvers()
        if method == "gn-qp" and solver not in avail["qp"]:
            raise ParameterError(f"QP solver {solver!r} is not available in this casadi build; "
                                 f"available: {', '.join(avail['qp'])}")
        if method == "nlp" and solver not in avail["nlp"]:
            raise ParameterError(f"NLP solver {solver!r} is not available in this casadi build; "
                                 f"available: {', '.join(avail['nlp'])}")
        self.method, self.solver, self.name = method, solver, name
        self.iterations = _positive_int("iterations", iterations, "iterations")
        self.tol = float(tol)
        self.soft = bool(soft)
        # review2: NaN passed every hard constraint on the scan paths (viol > NaN is False)
        self.g_tol = check_nonnegative("g_tol", g_tol)
        self._constraint = constraint
        self._g_min_arg, self._g_max_arg, self._soft_weight_arg = g_min, g_max, soft_weight
        if constraint is None and (g_min is not None or g_max is not None or soft or soft_weight is not None):
            raise ParameterError("g_min, g_max, soft and soft_weight need a constraint function")
        self.fused = bool(fused) if fused is not None else bool(codegen and method == "gn-qp"
                                                                and solver in _CODEGEN_QP)
        if self.fused and method != "gn-qp":
            raise ParameterError("fused=True needs method='gn-qp'")
        self.stats = MPCStats()
        self.codegen_used = False
        # the warm start (previous plan) and the last applied input, updated in place (the fused
        # step's input buffers are these arrays)
        self._U = np.zeros(self.nu * self.N)
        self._u_prev = np.zeros(self.nu)
        self._build(f, stage, terminal, solver_options or {}, codegen)
        self.reset()

    # ------------------------------------------------------------------ public
    def reset(self) -> None:
        """Forget the warm start and the previous input; keep nothing but the statistics."""
        self._U[:] = np.tile(self.fallback, self.N)
        self._lam_x = None
        self._lam_g = None
        self._u_prev[:] = self.fallback

    def reset_stats(self) -> None:
        self.stats = MPCStats()

    def cost(self, x0, U, p=None) -> float:
        """Sum of squared residuals of the input plan ``U`` (nu x N) from state ``x0``."""
        return float(self._cost_fn(_vec("x0", x0, self.nx), self._plan(U), self._p(p)))

    def predict(self, x0, U, p=None) -> np.ndarray:
        """Predicted states (N+1 x nx) of the plan ``U`` (nu x N) from ``x0``."""
        return np.asarray(self._traj_fn(_vec("x0", x0, self.nx), self._plan(U), self._p(p))).T

    def constraint_values(self, x0, U, p=None) -> np.ndarray:
        """g(x_k, u_k, p) along the plan (N x ng); an empty (N x 0) array without constraints."""
        G = np.asarray(self._g_fn(_vec("x0", x0, self.nx), self._plan(U), self._p(p))).ravel()
        return G.reshape(self.N, self.ng)

    def violation(self, x0, U, p=None) -> float:
        """Largest violation max(g_min - g, g - g_max, 0) along the plan (units of g); NaN when a
        constraint value is not a number."""
        return self._violations(x0, U, p)[0]

    def _violations(self, x0, U, p=None) -> tuple[float, float]:
        """(largest violation in units of g, largest violation of a constraint over
        max(1, |its bounds|): what g_tol bounds); NaN when a constraint value is not a number."""
        if not self.ng:
            return 0.0, 0.0
        G = self.constraint_values(x0, U, p)                   # N x ng against the ng bounds
        V = np.maximum(self._glo - G, G - self._ghi)
        v, vs = float(np.max(V)), float(np.max(V / self._gscale))
        return (v, vs) if np.isnan(v) else (max(0.0, v), max(0.0, vs))

    def solve(self, x0, u_prev=None, p=None) -> MPCStep:
        """One MPC step from the measured state ``x0``.

        Args:
            x0: measured state (nx,).
            u_prev: the previous input (for the rate limit); default the last applied one.
            p: run-time parameters (n_p,), required when the controller has parameters.
        """
        t0 = time.perf_counter()
        if self.fused:
            return self._step_fused(t0, x0, u_prev, p)
        x0 = _vec("x0", x0, self.nx)
        u_prev = self._u_prev if u_prev is None else _vec("u_prev", u_prev, self.nu)
        pv = self._p(p)
        # warm start: previous plan shifted by one step, clipped into the bounds
        U = np.concatenate([self._U[self.nu:], self._U[-self.nu:]])
        np.clip(U, self._lbU, self._ubU, out=U)
        if self.method == "gn-qp":
            U, ok, status, raw, iters = self._solve_gn(x0, u_prev, U, pv)
        else:
            U, ok, status, raw, iters = self._solve_nlp(x0, u_prev, U, pv)
        viol = viol_s = None
        if ok and not np.all(np.isfinite(U)):
            ok, status = False, f"{status}, but the solution is not finite"
        if ok:
            np.clip(U, self._lbU, self._ubU, out=U)   # remove round-off outside the box
            viol, viol_s = self._violations(x0, U, pv)
            if np.isnan(viol):
                ok, status = False, f"{status}, but the constraint values are not finite"
            elif not self.soft and viol_s > self.g_tol:
                ok, status = False, f"hard constraints violated by {viol:.3g} after {status} (infeasible)"
        cost = float(self._cost_fn(x0, U, pv)) if ok else float("nan")
        if ok and not np.isfinite(cost):
            ok, status = False, f"{status}, but the cost is not finite"
        if ok:
            u = U[:self.nu].copy()
            self._U[:] = U
        else:
            viol, cost = float("nan"), float("nan")
            u = self._fallback_input(u_prev)
        self._u_prev[:] = u
        return self._finish(t0, u, ok, status, raw, iters, cost, viol, viol_s)

    # ------------------------------------------------------------------ step helpers
    def _fallback_input(self, u_prev: np.ndarray) -> np.ndarray:
        """The fallback input (headed for at the rate limit from a valid previous input); resets
        the warm start to it."""
        u = self.fallback.copy()
        if self.du_max is not None and np.all(np.isfinite(u_prev)) and \
                np.all(u_prev >= self.u_min) and np.all(u_prev <= self.u_max):
            # head for the safe input as fast as the rate limit allows
            u = np.clip(u, u_prev - self.du_max, u_prev + self.du_max)
        self._U[:] = np.tile(u, self.N)
        self._lam_x = self._lam_g = None
        return u

    def _finish(self, t0, u, ok, status, raw, iters, cost, viol, viol_s=float("nan")) -> MPCStep:
        """Count the step in the statistics and return it (its own copies of the plan)."""
        dt = time.perf_counter() - t0
        st = self.stats
        st.n_steps += 1
        st.statuses[_NUMBER.sub("#", status)] += 1      # by kind: the step's own status has the numbers
        st.times.append(dt)
        if ok:
            if viol_s > self.g_tol:
                st.n_violated += 1
            if viol > st.violation_max:
                st.violation_max = viol
        else:
            st.n_failed += 1
        return MPCStep(u, self._U.reshape(self.N, self.nu).T.copy(), status, ok, not ok, iters, dt, cost,
                       viol, raw)

    def _check_inputs(self, x0, p) -> None:
        """Raise the ParameterError of a non-finite x0 or p (the values the step was given)."""
        _vec("x0", x0, self.nx)
        if self.n_p:
            _vec("p", p, self.n_p)

    def _step_fused(self, t0, x0, u_prev, p) -> MPCStep:
        """The fused step: inputs written into the compiled function's buffers (validated: shape
        and dtype here, finiteness by a probe the function computes, with the full check only
        when the probe is not finite), one call, the KKT check of its QP answers."""
        bx, bp, bu = self._b_in[0], self._b_in[2], self._u_prev
        if u_prev is not None:          # validate everything before the state (u_prev) is touched
            x0, u_prev, p = _vec("x0", x0, self.nx), _vec("u_prev", u_prev, self.nu), self._p(p)
        if type(x0) is np.ndarray and x0.dtype == np.float64 and x0.shape == self._x_shape:
            bx[:] = x0
        else:
            bx[:] = _vec("x0", x0, self.nx)
        if self.n_p:
            if type(p) is np.ndarray and p.dtype == np.float64 and p.shape == self._p_shape:
                bp[:] = p
            else:
                bp[:] = self._p(p)
        elif p is not None:
            self._p(p)                  # raises unless p is empty
        if u_prev is not None:
            bu[:] = u_prev
        try:
            self._step_eval()
        except RuntimeError as exc:     # the uncompiled step: a plugin refusing NaN data raises
            self._check_inputs(bx, bp)
            u = self._fallback_input(bu.copy())
            bu[:] = u
            return self._finish(t0, u, False, f"{self.solver}: error {str(exc).splitlines()[-1][:120]}", "error",
                                0, float("nan"), float("nan"))
        ret = self._buf.ret()
        if ret:                         # the compiled step failed (e.g. DAQP on an infeasible QP): its
            self._check_inputs(bx, bp)  # outputs are not written, the buffers hold the last step's
            u = self._fallback_input(bu.copy())
            bu[:] = u
            return self._finish(t0, u, False, f"{self.solver}: the compiled step failed (return code {ret}; "
                                "the QP solver reported a failure, e.g. an infeasible QP)", f"ret={ret}",
                                self.iterations, float("nan"), float("nan"))
        kkt, prim, viol, cost, probe, probe_in, viol_s = self._b_out[1].tolist()
        if not probe_in - probe_in == 0.0:          # NaN/inf (or huge) x0 or p: the full check
            self._check_inputs(bx, bp)
        tol = _KKT_TOL
        if kkt <= tol and prim <= tol and probe - probe == 0.0 and (self.soft or viol_s <= self.g_tol):
            Un = self._b_out[0]
            self._U[:] = Un
            bu[:] = Un[:self.nu]
            return self._finish(t0, Un[:self.nu].copy(), True, self._fused_ok, ("kkt={:.3g}", kkt),
                                self.iterations, cost, viol, viol_s)
        if not probe - probe == 0.0:
            st = f"{self.solver}: the step is not finite (KKT residual {kkt:.2g}, primal violation {prim:.2g})"
        elif not (kkt <= tol and prim <= tol):
            what = "infeasible" if not prim <= tol else "not optimal"
            st = f"{self.solver}: QP {what} (KKT residual {kkt:.2g}, primal violation {prim:.2g})"
        else:
            st = f"hard constraints violated by {viol:.3g} after {self._fused_ok} (infeasible)"
        raw = f"kkt={kkt:.3g}, primal={prim:.3g}"
        u = self._fallback_input(bu.copy())
        bu[:] = u
        return self._finish(t0, u, False, st, raw, self.iterations, float("nan"), float("nan"))

    # ------------------------------------------------------------------ build
    def _build(self, f, stage, terminal, solver_options, codegen) -> None:
        nx, nu, N, n_p = self.nx, self.nu, self.N, self.n_p
        x0 = ca.SX.sym("x0", nx)
        Uv = ca.SX.sym("U", nu * N)
        up = ca.SX.sym("u_prev", nu)
        pp = ca.SX.sym("p", n_p)
        x = x0
        res, traj, gs = [], [x0], []
        for k in range(N):
            uk = Uv[k * nu:(k + 1) * nu]
            res.append(_evaluate("stage", stage, (x, uk, pp), None, check=k == 0))
            if self._constraint is not None:
                gs.append(_evaluate("constraint", self._constraint, (x, uk, pp), None, check=k == 0))
            x = _evaluate("f", f, (x, uk, pp), nx, check=k == 0)
            traj.append(x)
        if terminal is not None:
            res.append(_evaluate("terminal", terminal, (x, pp), None, check=True))
        R = ca.vertcat(*res)
        G = ca.vertcat(*gs) if gs else ca.SX(0, 1)
        self.ng = gs[0].numel() if gs else 0
        # one-step functions with their Jacobians, for the fused step's sensitivity recursion
        xs, us = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
        fe = _evaluate("f", f, (xs, us, pp), nx, check=False)
        se = _evaluate("stage", stage, (xs, us, pp), None, check=False)
        d = ca.densify
        self._jf = ca.Function(f"{self.name}_jf", [xs, us, pp], [fe, d(ca.jacobian(fe, xs)), d(ca.jacobian(fe, us))])
        self._js = ca.Function(f"{self.name}_js", [xs, us, pp], [se, d(ca.jacobian(se, xs)), d(ca.jacobian(se, us))])
        self._jg = self._jt = None
        if self._constraint is not None:
            ge = _evaluate("constraint", self._constraint, (xs, us, pp), None, check=False)
            self._jg = ca.Function(f"{self.name}_jg", [xs, us, pp], [ge, d(ca.jacobian(ge, xs)), d(ca.jacobian(ge, us))])
        if terminal is not None:
            te = _evaluate("terminal", terminal, (xs, pp), None, check=False)
            self._jt = ca.Function(f"{self.name}_jt", [xs, pp], [te, d(ca.jacobian(te, xs))])
        self._back = self._backward_step(se.numel()) if self.fused else None
        self._glo, self._ghi, self._w, self._sref = self._constraint_data()
        #: a hard constraint fails the step beyond g_tol * max(1, |its bounds|)
        self._gscale = np.maximum(1.0, self._sref)
        cost = ca.dot(R, R)
        args = [x0, Uv, pp]
        self._cost_fn = ca.Function(f"{self.name}_cost", args, [cost])
        self._traj_fn = ca.Function(f"{self.name}_traj", args, [ca.horzcat(*traj)])
        self._g_fn = ca.Function(f"{self.name}_g", args, [G])
        self._lbU, self._ubU = np.tile(self.u_min, N), np.tile(self.u_max, N)
        # rate constraints as a constant matrix: rows u_k - u_{k-1} (u_{-1} = u_prev)
        nU = nu * N
        Dm = np.eye(nU) - np.eye(nU, k=-nu) if self.du_max is not None else np.zeros((0, nU))
        self._Dm = Dm
        du = np.tile(self.du_max, N) if self.du_max is not None else np.zeros(0)
        up_full = ca.vertcat(up, ca.DM.zeros(nU - nu)) if self.du_max is not None else ca.SX(0, 1)
        rate_lo, rate_hi = up_full - du, up_full + du
        nG = G.numel()
        nS = nG if self.soft else 0
        if self.method == "gn-qp":
            J = ca.densify(ca.jacobian(R, Uv))
            Jg = ca.densify(ca.jacobian(G, Uv)) if nG else ca.SX(0, nU)
            H, g, A, lba, uba, lbx, ubx = self._assemble(ca.mtimes(J.T, J), ca.mtimes(J.T, R), G, Jg, Uv,
                                                         rate_lo, rate_hi)
            self._nV, self._nA = nU + nS, A.shape[0]
            self._qpdata = ca.Function(f"{self.name}_qpdata", [x0, Uv, pp, up], [H, g, A, lba, uba, lbx, ubx])
            opts = _quiet_qp(self.solver)
            if self.solver == "hpipm":   # one dense stage: no states, all inputs, the constraint rows
                opts.update({"N": 1, "nx": [0, 0], "nu": [self._nV, 0], "ng": [self._nA, 0]})
            opts.update(solver_options)
            a_sp = ca.Sparsity.dense(self._nA, self._nV) if self._nA else ca.Sparsity(0, self._nV)
            self._qp = ca.conic(f"{self.name}_qp", self.solver,
                                {"h": ca.Sparsity.dense(self._nV, self._nV), "a": a_sp}, opts)
            # the KKT check of a QP answer (the fused step has it inside; the unfused route calls it)
            nV, nA = self._nV, self._nA
            Hs, gs, As_ = ca.SX.sym("H", nV, nV), ca.SX.sym("g", nV), ca.SX.sym("A", nA, nV)
            lbas, ubas = ca.SX.sym("lba", nA), ca.SX.sym("uba", nA)
            lbxs, ubxs = ca.SX.sym("lbx", nV), ca.SX.sym("ubx", nV)
            ds, lxs, las = ca.SX.sym("d", nV), ca.SX.sym("lx", nV), ca.SX.sym("la", nA)
            self._slacks = (nU, self._Dm.shape[0], nG) if nS else None
            self._kkt_fn = ca.Function(f"{self.name}_kkt", [Hs, gs, As_, lbas, ubas, lbxs, ubxs, ds, lxs, las],
                                       list(_qp_kkt(Hs, gs, As_, lbas, ubas, lbxs, ubxs, ds, lxs, las, nA,
                                                    self._slacks)))
            if self.fused:
                self._build_fused(codegen)
            elif codegen:
                self._qpdata = self._compile(self._qpdata)
        else:
            s = ca.SX.sym("s", nS)
            Gr = ca.mtimes(ca.DM(Dm), Uv) if Dm.shape[0] else ca.SX(0, 1)
            cons = [Gr]
            lbg, ubg = [rate_lo], [rate_hi]
            obj = cost
            if nG and nS:
                w = np.tile(self._w, N)
                obj = cost + ca.dot(ca.DM(w), s)
                cons += [G + s, G - s]
                lbg += [np.tile(self._glo, N), -ca.DM.inf(nG)]
                ubg += [ca.DM.inf(nG), np.tile(self._ghi, N)]
            elif nG:
                cons.append(G)
                lbg.append(np.tile(self._glo, N))
                ubg.append(np.tile(self._ghi, N))
            self._nS = nS
            nlp = {"x": ca.vertcat(Uv, s), "p": ca.vertcat(x0, up, pp), "f": obj, "g": ca.vertcat(*cons)}
            self._nlp_bounds = ca.Function(f"{self.name}_nlpb", [up], [ca.vertcat(*lbg), ca.vertcat(*ubg)])
            opts = _quiet_nlp(self.solver)
            for key, val in solver_options.items():
                if isinstance(val, dict) and isinstance(opts.get(key), dict):
                    opts[key] = {**opts[key], **val}
                else:
                    opts[key] = val
            self._nlp = ca.nlpsol(f"{self.name}_nlp", self.solver, nlp, opts)

    def _assemble(self, Hu, gu, G, Jg, Uv, rate_lo, rate_hi):
        """Condensed QP of one Gauss-Newton iteration in the step d (and slacks s), SX or MX:
        min 1/2 d'Hu d + gu'd [+ w/2 1's] (Hu = J'J, gu = J'r) under the shifted box, rate and
        constraint rows."""
        N, nU, nG = self.N, self.nu * self.N, G.numel()
        nS = nG if self.soft else 0
        Dm = self._Dm
        Dms = ca.DM(Dm)
        # constraint rows in units of each constraint's scale s_ref (its largest finite |bound|):
        # the QP solver's absolute tolerances then mean the same for a stroke in m as for a current in A
        rs = np.tile(1.0 / self._sref, N) if nG else np.zeros(0)
        Jgs = ca.mtimes(ca.diag(ca.DM(rs)), Jg) if nG else Jg
        glo, ghi = np.tile(self._glo, N) * rs, np.tile(self._ghi, N) * rs
        Gs = G * ca.DM(rs) if nG else G
        if nS:
            # slacks sigma = s / s_ref, with the exact L1 penalty w s_ref sigma (half: the QP is half
            # the cost) and a regularisation relative to the constraint's scale, _SOFT_REG w s_ref
            # sigma^2 / 2 (the marginal penalty at a violation s is w (1 + 2 _SOFT_REG s / s_ref));
            # an absolute 1e-9 max(w) made DAQP return 'optimal' answers infeasible by ~1e-5 (and
            # cycle) on the isolator's 1e6 /m
            wv, sr = np.tile(self._w, N), np.tile(self._sref, N)
            H = ca.diagcat(Hu, ca.DM(np.diag(_SOFT_REG * wv * sr)))
            g = ca.vertcat(gu, ca.DM(wv * sr / 2))
            I = ca.DM.eye(nS)
            A = ca.vertcat(ca.horzcat(Dms, ca.DM.zeros(Dm.shape[0], nS)), ca.horzcat(Jgs, I),
                           ca.horzcat(Jgs, -I))
            lba = ca.vertcat(rate_lo - ca.mtimes(Dms, Uv), glo - Gs, -ca.DM.inf(nG))
            uba = ca.vertcat(rate_hi - ca.mtimes(Dms, Uv), ca.DM.inf(nG), ghi - Gs)
            lbx = ca.vertcat(self._lbU - Uv, ca.DM.zeros(nS))
            ubx = ca.vertcat(self._ubU - Uv, ca.DM.inf(nS))
        else:
            H, g = Hu, gu
            A = ca.vertcat(Dms, Jgs) if nG else (Dms if Dm.shape[0] else ca.DM(0, nU))
            lba = ca.vertcat(rate_lo - ca.mtimes(Dms, Uv), glo - Gs)
            uba = ca.vertcat(rate_hi - ca.mtimes(Dms, Uv), ghi - Gs)
            lbx, ubx = self._lbU - Uv, self._ubU - Uv
        H = ca.densify(H)
        A = ca.densify(A) if A.shape[0] else A
        # objective scaled to max |Hu_ij| = 1 (the solution is unchanged; DAQP's absolute
        # tolerances otherwise return bound violations ~1e-4 with 'optimal' on H ~ 1e-6). The
        # input block sets the scale, not the slacks' regularisation: scaled by max |H| instead,
        # DAQP returned answers infeasible by 3e-4 on the isolator's soft stroke limit.
        sc = 1.0 / ca.fmax(ca.fmax(ca.mmax(ca.fabs(Hu)), 1e-12 * ca.mmax(ca.fabs(H))), 1e-300)
        return H * sc, g * sc, A, lba, uba, lbx, ubx

    def _constraint_data(self):
        ng = self.ng
        if not ng:
            return np.zeros(0), np.zeros(0), np.zeros(0), np.ones(0)
        lo = np.full(ng, -np.inf) if self._g_min_arg is None else _vec("g_min", self._g_min_arg, ng, allow_inf=True)
        hi = np.full(ng, np.inf) if self._g_max_arg is None else _vec("g_max", self._g_max_arg, ng, allow_inf=True)
        if self._g_min_arg is None and self._g_max_arg is None:
            raise ParameterError("constraint given without g_min or g_max")
        if np.any(lo > hi):
            raise ParameterError(f"constraint bounds are empty: g_min {lo} must not exceed g_max {hi}")
        w = np.zeros(ng)
        if self.soft:
            if self._soft_weight_arg is None:
                raise ParameterError("soft constraints need soft_weight (> 0, cost per unit of g)")
            w = _vec("soft_weight", self._soft_weight_arg, ng)
            if np.any(w <= 0):
                raise ParameterError("soft_weight must be positive")
        # each constraint's scale: its largest finite |bound| (1 where that is 0)
        sref = np.maximum(np.abs(np.where(np.isfinite(lo), lo, 0.0)), np.abs(np.where(np.isfinite(hi), hi, 0.0)))
        sref[sref == 0] = 1.0
        return lo, hi, w, sref

    def _backward_step(self, nr: int) -> ca.Function:
        """One step k of the backward condensing recursion (dense SX, small matrices):
        (P_{k+1}, l_{k+1}, A_k, B_k, C_k, D_k, r_k) -> (P_k, l_k, L_k, H_kk, g_k) with
        P_k = A'PA + C'C, l_k = A'l + C'r, L_k = B'PA + D'C, H_kk = B'PB + D'D, g_k = B'l + D'r."""
        nx, nu = self.nx, self.nu
        P, l, A, B = ca.SX.sym("P", nx, nx), ca.SX.sym("l", nx), ca.SX.sym("A", nx, nx), ca.SX.sym("B", nx, nu)
        C, D, r = ca.SX.sym("C", nr, nx), ca.SX.sym("D", nr, nu), ca.SX.sym("r", nr)
        PA, PB = ca.mtimes(P, A), ca.mtimes(P, B)
        Pk, Hkk = ca.mtimes(A.T, PA) + ca.mtimes(C.T, C), ca.mtimes(B.T, PB) + ca.mtimes(D.T, D)
        return ca.Function(f"{self.name}_back", [P, l, A, B, C, D, r],
                           [(Pk + Pk.T) / 2, ca.mtimes(A.T, l) + ca.mtimes(C.T, r),    # symmetric to the bit
                            ca.mtimes(B.T, PA) + ca.mtimes(D.T, C), (Hkk + Hkk.T) / 2,
                            ca.mtimes(B.T, l) + ca.mtimes(D.T, r)])

    def _rollout(self, x0, U, pp, jacobians: bool = True):
        """MX rollout of the plan ``U`` from ``x0``: the residuals, constraint values and (with
        ``jacobians``) the one-step Jacobians A_k, B_k (of f), C_k, D_k (of r), Cg_k, Dg_k (of g)
        and C_N (of r_N), as lists."""
        nu, N = self.nu, self.N
        X = x0
        out = {key: [] for key in ("r", "C", "D", "A", "B", "g", "Cg", "Dg")}
        for k in range(N):
            uk = U[k * nu:(k + 1) * nu]
            r, Cr, Dr = self._js(X, uk, pp)
            out["r"].append(r), out["C"].append(Cr), out["D"].append(Dr)
            if self._jg is not None:
                gk, Cg, Dg = self._jg(X, uk, pp)
                out["g"].append(gk), out["Cg"].append(Cg), out["Dg"].append(Dg)
            X, Ax, Bu = self._jf(X, uk, pp)
            out["A"].append(Ax), out["B"].append(Bu)
        out["CN"] = None
        if self._jt is not None:
            rN, CN = self._jt(X, pp)
            out["r"].append(rN)
            out["CN"] = CN
        return out

    def _condense(self, x0, U, pp):
        """Gauss-Newton data of the plan ``U`` in MX: (R, H = J'J, g = J'R, G, Jg), with J the
        Jacobian of all residuals R in U and Jg that of the constraint values G.

        H and g come from a backward recursion (condensing in O(N^2 nx nu + N nx^3) instead of
        forming J, O(N^3 nr nu^2) for J'J): with P_N = C_N'C_N, l_N = C_N'r_N and the step k of
        :meth:`_backward_step`, H_kk and g_k are the diagonal blocks and the gradient, and the
        blocks below the diagonal are H_kj = L_k S_k[:, j] (j < k), S_k = dx_k/du_{0..k-1} from
        the forward recursion S_{k+1} = [A_k S_k, B_k], which gives Jg_k = [Cg_k S_k, Dg_k, 0]."""
        nx, nu, N = self.nx, self.nu, self.N
        nU = nu * N
        o = self._rollout(x0, U, pp)
        R = ca.vertcat(*o["r"])
        G = ca.vertcat(*o["g"]) if o["g"] else ca.MX(0, 1)
        if o["CN"] is not None:
            CN, rN = o["CN"], o["r"][N]
            P, lam = ca.mtimes(CN.T, CN), ca.mtimes(CN.T, rN)
        else:
            P, lam = ca.MX(ca.DM.zeros(nx, nx)), ca.MX(ca.DM.zeros(nx, 1))
        Lk, Hkk, gk = [None] * N, [None] * N, [None] * N
        for k in reversed(range(N)):
            P, lam, Lk[k], Hkk[k], gk[k] = self._back(P, lam, o["A"][k], o["B"][k], o["C"][k], o["D"][k],
                                                     o["r"][k])
        rows, Jgs, S = [], [], None
        ng = self.ng
        for k in range(N):
            right = ca.MX(nu, nU - (k + 1) * nu)
            if k == 0:
                rows.append(ca.horzcat(Hkk[0], right))
                if ng:
                    Jgs.append(ca.horzcat(o["Dg"][0], ca.MX(ng, nU - nu)))
            else:
                rows.append(ca.horzcat(ca.mtimes(Lk[k], S), Hkk[k], right))
                if ng:
                    Jgs.append(ca.horzcat(ca.mtimes(o["Cg"][k], S), o["Dg"][k], ca.MX(ng, nU - (k + 1) * nu)))
            if k < N - 1:
                S = o["B"][0] if k == 0 else ca.horzcat(ca.mtimes(o["A"][k], S), o["B"][k])
        Lo = ca.vertcat(*rows)                      # the lower block triangle with the diagonal
        H = Lo + Lo.T - ca.diagcat(*Hkk)
        Jg = ca.densify(ca.vertcat(*Jgs)) if ng else ca.MX(0, nU)
        return R, H, ca.vertcat(*gk), G, Jg

    def _build_fused(self, codegen: bool) -> None:
        """One MX function of (x0, previous plan, p, u_prev): the warm start (the previous plan
        shifted by one step, clipped), ``iterations`` Gauss-Newton steps, each a condensed QP
        (:meth:`_condense`) solved by the conic, the plan clipped into the box, and as outputs
        the plan and [KKT residual, primal violation of the QP answers, constraint violation and
        cost of the plan, a probe that is finite only when every step, multiplier, residual and
        constraint value is, a probe that is finite only when x0 and p are]."""
        nx, nu, nU, n_p, nA = self.nx, self.nu, self.nu * self.N, self.n_p, self._nA
        x0, Up, pp, up = ca.MX.sym("x0", nx), ca.MX.sym("U", nU), ca.MX.sym("p", n_p), ca.MX.sym("up", nu)
        lbU, ubU = ca.DM(self._lbU), ca.DM(self._ubU)
        U = ca.fmin(ca.fmax(ca.vertcat(Up[nu:], Up[nU - nu:]), lbU), ubU)
        kkt, prim, probe = ca.MX(0), ca.MX(0), ca.MX(0)
        if self.du_max is not None:
            up_full = ca.vertcat(up, ca.DM.zeros(nU - nu))
            du = ca.DM(np.tile(self.du_max, self.N))
            rlo, rhi = up_full - du, up_full + du
        else:
            rlo = rhi = ca.MX(0, 1)
        for _ in range(self.iterations):
            R, Hu, gu, G, Jg = self._condense(x0, U, pp)
            H, g, A, lba, uba, lbx, ubx = self._assemble(Hu, gu, G, Jg, U, rlo, rhi)
            sol = self._qp(h=H, g=g, a=A, lba=lba, uba=uba, lbx=lbx, ubx=ubx)
            d, lx, la = sol["x"], sol["lam_x"], sol["lam_a"]
            probe = probe + ca.dot(d, d) + ca.dot(lx, lx) + (ca.dot(la, la) if nA else 0)
            # and the QP data: CasADi's fmax/mmax drop NaN, so a NaN in H, g, A or the rows' bounds
            # (a model Jacobian NaN at the plan) would otherwise pass the KKT check as 'optimal'
            probe = probe + ca.sumsqr(H) + ca.dot(g, g) + (ca.sumsqr(A) if nA else 0) + \
                (ca.dot(G, G) if self.ng else 0)
            kq, pq = _qp_kkt(H, g, A, lba, uba, lbx, ubx, d, lx, la, nA, self._slacks)
            kkt, prim = ca.fmax(kkt, kq), ca.fmax(prim, pq)
            U = U + d[:nU]
        probe = probe + ca.dot(U, U)                # before the clip, which would hide a NaN
        U = ca.fmin(ca.fmax(U, lbU), ubU)           # round-off outside the box
        o = self._rollout(x0, U, pp, jacobians=False)
        R = ca.vertcat(*o["r"])
        if self.ng:
            G = ca.vertcat(*o["g"])
            V = ca.fmax(ca.DM(np.tile(self._glo, self.N)) - G, G - ca.DM(np.tile(self._ghi, self.N)))
            viol = ca.fmax(ca.mmax(V), 0)
            viol_s = ca.fmax(ca.mmax(V / ca.DM(np.tile(self._gscale, self.N))), 0)
            probe = probe + ca.dot(G, G)
        else:
            viol = viol_s = ca.MX(0)
        cost = ca.dot(R, R)
        info = ca.vertcat(kkt, prim, viol, cost, probe + cost, ca.dot(x0, x0) + ca.dot(pp, pp), viol_s)
        fn = ca.Function(f"{self.name}_step", [x0, Up, pp, up], [U, info])
        if codegen:
            fn = self._compile(fn)
        self._step_fn = fn
        buf, self._step_eval = fn.buffer()
        # inputs: x0, the warm start (self._U, updated in place), p, the last input (self._u_prev)
        self._b_in = [np.zeros(nx), self._U, np.zeros(n_p), self._u_prev]
        self._b_out = [np.zeros(nU), np.zeros(7)]
        for i, a in enumerate(self._b_in):
            buf.set_arg(i, memoryview(a))
        for i, a in enumerate(self._b_out):
            buf.set_res(i, memoryview(a))
        self._buf = buf                         # keep the buffer (and its views) alive
        self._x_shape, self._p_shape = (nx,), (n_p,)
        self._fused_ok = f"{self.solver}: optimal (KKT checked)"

    def _solve_gn(self, x0, u_prev, U, pv):
        status, raw, iters = "not solved", "", 0
        nU = self.nu * self.N
        for it in range(self.iterations):
            H, g, A, lba, uba, lbx, ubx = self._qpdata(x0, U, pv, u_prev)
            # the KKT check cannot see NaN (CasADi's fmax/mmax drop it): refuse NaN/inf QP data here
            if not (all(np.all(np.isfinite(np.asarray(M))) for M in (H, g, A))
                    and not any(np.any(np.isnan(np.asarray(b))) for b in (lba, uba, lbx, ubx))):
                return U, False, (f"{self.solver}: the QP data are not finite (NaN or inf in the model's "
                                  "residuals, constraints or Jacobians at the plan)"), "not solved", it
            try:
                sol = self._qp(h=H, g=g, a=A, lbx=lbx, ubx=ubx, lba=lba, uba=uba, x0=np.zeros(self._nV))
            except RuntimeError as exc:  # some plugins raise on failure
                return U, False, f"{self.solver}: error {str(exc).splitlines()[0][:80]}", "error", it
            st = self._qp.stats()
            raw = str(st.get("return_status", st.get("unified_return_status", "?")))
            status = _readable(self.solver, raw, st)
            iters = it + 1
            if not st.get("success", False):
                return U, False, status, raw, iters
            kkt, prim = (float(v) for v in self._kkt_fn(H, g, A, lba, uba, lbx, ubx, sol["x"], sol["lam_x"],
                                                        sol["lam_a"]))
            if not (kkt <= _KKT_TOL and prim <= _KKT_TOL):     # 'optimal' but not a KKT point
                return U, False, (f"{status}, but the answer fails the KKT check (residual {kkt:.2g}, "
                                  f"primal violation {prim:.2g})"), raw, iters
            d = np.asarray(sol["x"]).ravel()[:nU]
            U = U + d
            if np.max(np.abs(d)) <= self.tol:
                break
        # the GN iterate must also be feasible for the rate limits
        if self._Dm.shape[0]:
            lba, uba = self._rate_bounds(u_prev)
            AU = self._Dm @ U
            viol = max(np.max(lba - AU), np.max(AU - uba))
            if viol > 1e-6 * max(1.0, float(np.max(np.abs(self.du_max)))):
                return U, False, f"{status}, but rate limits violated by {viol:.3g}", raw, iters
        return U, True, status, raw, iters

    def _rate_bounds(self, u_prev):
        du = np.tile(self.du_max, self.N)
        off = np.zeros(self.nu * self.N)
        off[:self.nu] = u_prev
        return off - du, off + du

    def _solve_nlp(self, x0, u_prev, U, pv):
        nU = self.nu * self.N
        lbg, ubg = (np.asarray(v).ravel() for v in self._nlp_bounds(u_prev))
        if self._nS:   # slacks start at the violation of the warm start
            G = np.asarray(self._g_fn(x0, U, pv)).ravel()
            s0 = np.maximum(0, np.maximum(np.tile(self._glo, self.N) - G, G - np.tile(self._ghi, self.N)))
        else:
            s0 = np.zeros(0)
        lbx = np.concatenate([self._lbU, np.zeros(self._nS)])
        ubx = np.concatenate([self._ubU, np.full(self._nS, np.inf)])
        args = dict(x0=np.concatenate([U, s0]), p=np.concatenate([x0, u_prev, pv]), lbx=lbx, ubx=ubx,
                    lbg=lbg, ubg=ubg)
        if self.solver == "ipopt" and self._lam_x is not None:
            args.update(lam_x0=self._lam_x, lam_g0=self._lam_g)
        try:
            sol = self._nlp(**args)
        except RuntimeError as exc:
            return U, False, f"{self.solver}: error {str(exc).splitlines()[0][:80]}", "error", 0
        st = self._nlp.stats()
        raw = str(st.get("return_status", "?"))
        ok = bool(st.get("success", False))
        iters = int(st.get("iter_count", st.get("iterations", {}).get("iter", [0])[-1]
                    if isinstance(st.get("iterations"), dict) else 0) or 0)
        if ok:
            self._lam_x = np.asarray(sol["lam_x"]).ravel()
            self._lam_g = np.asarray(sol["lam_g"]).ravel()
        return np.asarray(sol["x"]).ravel()[:nU], ok, _readable(self.solver, raw, st), raw, iters

    def _p(self, p) -> np.ndarray:
        if self.n_p == 0:
            if p is not None and np.size(p) != 0:
                raise ParameterError("p given but this controller has no parameters (n_p = 0)")
            return np.zeros(0)
        if p is None:
            raise ParameterError(f"p is required: this controller has {self.n_p} parameters")
        return _vec("p", p, self.n_p)

    def _plan(self, U) -> np.ndarray:
        try:
            a = np.asarray(U, float)
        except (TypeError, ValueError):
            raise ParameterError("U is not numeric") from None
        if a.size != self.nu * self.N:
            raise ParameterError(f"U has {a.size} entries, expected nu x N = {self.nu} x {self.N}")
        return (a.reshape(self.nu, self.N) if a.ndim == 2 else a.reshape(self.N, self.nu).T).ravel(order="F")

    def _compile(self, fn: ca.Function) -> ca.Function:
        """C-code generate ``fn`` and load the shared library (falls back to ``fn`` on failure,
        and where ``WORKBENCH_NO_JIT`` is set). The C is written into its own temporary folder
        (no change of the working directory: safe beside other threads)."""
        if os.environ.get("WORKBENCH_NO_JIT"):
            return fn
        try:
            d = tempfile.mkdtemp(prefix="wb_mpc_")
            atexit.register(shutil.rmtree, d, True)
            cname = f"{fn.name()}.c"
            cg = ca.CodeGenerator(cname)
            cg.add(fn)
            cg.generate(d + os.sep)
            so = os.path.join(d, f"{fn.name()}.so")
            cdir = os.path.dirname(ca.__file__)
            cmd = ["-O3", "-fPIC", "-shared", os.path.join(d, cname), "-I", os.path.join(cdir, "include"), "-o", so]
            if self.fused and self.solver == "daqp":
                cmd += [os.path.join(cdir, "libdaqpstat.a")]
            try:
                subprocess.run(["gcc", "-march=native", *cmd, "-lm"], check=True, capture_output=True)
            except subprocess.CalledProcessError:          # a compiler or CPU without -march=native
                subprocess.run(["gcc", *cmd, "-lm"], check=True, capture_output=True)
            out = ca.external(fn.name(), so)
            self.codegen_used = True
            return out
        except (OSError, subprocess.CalledProcessError, RuntimeError):
            return fn


# ---------------------------------------------------------------------------- private
#: a number in a status text (MPCStats counts statuses by kind)
_NUMBER = re.compile(r"(?<![\w.])[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(?![\w.])")


def _qp_kkt(H, g, A, lba, uba, lbx, ubx, d, lx, la, nA: int, slacks: tuple | None = None):
    """(KKT residual, primal violation) of a QP answer (d, lam_x, lam_a) in MX or SX, every entry
    relative to its own scale: stationarity H d + g + lam_x + A'lam_a over 1 + |g| + |H d| +
    |lam_x| + |A'lam_a| (per component), bound and row violations over 1 + |bound|,
    complementarity lam * gap over (1 + |lam|)(1 + |bound|). CasADi signs: lam > 0 at an upper,
    < 0 at a lower bound. Infinite bounds are capped at _BIG (no violation, zero multiplier).
    (Scaling by the largest entry instead hides a 1e-5 infeasibility next to an infinite slack
    bound or the 1e8 gradient of a soft constraint's slack.)

    ``slacks = (nU, nR, nG)``: the QP of soft constraints (nU inputs, then nG slacks; rows: nR rate
    rows, then the nG rows g + s >= g_min, then the nG rows g - s <= g_max). The plan uses only the
    input step, and DAQP at times returns slacks off a bound it holds active (by up to ~1e-3 of
    the constraint's scale, with an input step equal to qpOASES's to 1e-13): the answer is then
    also checked with the least slacks its input step needs, max(g_min - g, g - g_max, 0) (the
    optimum's for that step), and the better of the two certificates counts."""
    kkt, prim = _kkt_terms(H, g, A, lba, uba, lbx, ubx, d, lx, la, nA)
    if slacks is None:
        return kkt, prim
    nU, nR, nG = slacks
    du = d[:nU]
    Jd = ca.mtimes(A[nR:nR + nG, :nU], du)
    dc = ca.vertcat(du, ca.fmax(ca.fmax(lba[nR:nR + nG] - Jd, Jd - uba[nR + nG:nR + 2 * nG]), 0))
    kc, pc = _kkt_terms(H, g, A, lba, uba, lbx, ubx, dc, lx, la, nA)
    raw_better = ca.fmax(kkt, prim) <= ca.fmax(kc, pc)
    return ca.if_else(raw_better, kkt, kc), ca.if_else(raw_better, prim, pc)


def _kkt_terms(H, g, A, lba, uba, lbx, ubx, d, lx, la, nA: int):
    def side(lam, v, lo, hi):
        lo_c, hi_c = ca.fmax(lo, -_BIG), ca.fmin(hi, _BIG)
        slo, shi = 1 + ca.fabs(lo_c), 1 + ca.fabs(hi_c)
        pv = ca.mmax(ca.vertcat((lo_c - v) / slo, (v - hi_c) / shi, 0))
        sl = 1 + ca.fabs(lam)
        cp = ca.mmax(ca.vertcat(ca.fmax(lam, 0) * (hi_c - v) / (sl * shi),
                                ca.fmax(-lam, 0) * (v - lo_c) / (sl * slo), 0))
        return pv, cp
    Hd = ca.mtimes(H, d)
    stat, den = Hd + g + lx, 1 + ca.fabs(g) + ca.fabs(Hd) + ca.fabs(lx)
    pv, cp = side(lx, d, lbx, ubx)
    if nA:
        Al = ca.mtimes(A.T, la)
        stat, den = stat + Al, den + ca.fabs(Al)
        pa, ca_ = side(la, ca.mtimes(A, d), lba, uba)
        pv, cp = ca.fmax(pv, pa), ca.fmax(cp, ca_)
    return ca.fmax(ca.mmax(ca.fabs(stat) / den), cp), pv


def _positive_int(name: str, v, what: str, allow_zero: bool = False) -> int:
    if isinstance(v, bool) or not isinstance(v, (Integral, Real)):
        raise ParameterError(f"{name} must be a positive integer number of {what}, got {v!r}")
    if not float(v).is_integer():
        raise ParameterError(f"{name} must be a positive integer number of {what}, got {v!r} (not whole)")
    n = int(v)
    if n < (0 if allow_zero else 1):
        raise ParameterError(f"{name} must be >= {0 if allow_zero else 1} {what}, got {v!r}")
    return n


def _vec(name: str, v, n: int, allow_inf: bool = False) -> np.ndarray:
    if np.iscomplexobj(v):              # np.asarray(v, float) would drop the imaginary part
        if np.any(np.imag(v) != 0):
            raise ParameterError(f"{name} is complex (imaginary part not zero)")
        v = np.real(v)
    try:
        a = np.asarray(v, float).ravel()
    except (TypeError, ValueError):
        raise ParameterError(f"{name} is not numeric") from None
    if a.size == 1 and n > 1:
        a = np.full(n, a[0])
    if a.size != n:
        raise ParameterError(f"{name} has {a.size} entries, expected {n}")
    if np.any(np.isnan(a)) or (not allow_inf and not np.all(np.isfinite(a))):
        raise ParameterError(f"{name} contains NaN or infinity")
    return a


def _evaluate(name: str, fun, args: tuple, n_out: int | None, check: bool):
    """Call a user function on SX symbols (dropping p when it takes one input fewer) and check
    the result's shape; errors name the argument and the expected shapes."""
    shapes = ", ".join(f"{a.shape[0]} x 1" for a in args)
    if isinstance(fun, ca.Function):
        n_in = fun.n_in()
        if n_in == len(args) - 1:
            args = args[:-1]
        elif n_in != len(args):
            raise ParameterError(f"{name} takes {n_in} inputs; expected {len(args) - 1} or {len(args)} "
                                 f"(shapes {shapes})")
        for i, a in enumerate(args):
            if fun.size_in(i) != (a.shape[0], 1) and fun.numel_in(i) != a.shape[0]:
                raise ParameterError(f"{name}: input {i} has shape {fun.size_in(i)}, expected "
                                     f"({a.shape[0]}, 1) (inputs {shapes})")
    elif callable(fun):
        try:
            sig = inspect.signature(fun)
            pos = [q for q in sig.parameters.values() if q.kind in (q.POSITIONAL_ONLY, q.POSITIONAL_OR_KEYWORD)]
            var = any(q.kind == q.VAR_POSITIONAL for q in sig.parameters.values())
            if not var and len(pos) == len(args) - 1:
                args = args[:-1]
        except (TypeError, ValueError):
            pass
    else:
        raise TypeError(f"{name} must be a casadi.Function or a callable, got {type(fun).__name__}")
    try:
        out = fun(*args)
    except Exception as exc:
        raise ParameterError(f"{name} cannot be evaluated on inputs of shapes ({shapes}): "
                             f"{str(exc).splitlines()[0][:160]}") from None
    out = out[0] if isinstance(out, (list, tuple)) else out
    try:
        out = ca.SX(out) if not isinstance(out, ca.SX) else out
    except Exception:
        raise ParameterError(f"{name} must return a CasADi vector, got {type(out).__name__}") from None
    if check:
        if 1 not in out.shape or out.numel() == 0:
            raise ParameterError(f"{name} must return a non-empty vector, got shape {out.shape}")
        if n_out is not None and out.numel() != n_out:
            raise ParameterError(f"{name} must return the next state, shape ({n_out}, 1); got {out.shape}")
    return ca.vec(out)


def _readable(solver: str, raw: str, st: dict) -> str:
    """Readable status text from a plugin's raw return status."""
    if solver == "daqp":
        try:
            return f"daqp: {_DAQP_FLAGS.get(int(float(raw)), 'exit flag ' + raw)}"
        except ValueError:
            pass
    text = raw.replace("_", " ").strip()
    if text.isupper():
        text = text.lower()
    if text in ("?", ""):
        text = "success" if st.get("success") else "failed (no status given)"
    return f"{solver}: {text}"


def _quiet_qp(solver: str) -> dict:
    return {
        "qpoases": {"printLevel": "none", "error_on_fail": False},
        "osqp": {"osqp": {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 20000,
                          "polish": False}, "error_on_fail": False},
        "hpipm": {"hpipm": {"iter_max": 100, "mode": "robust"}, "error_on_fail": False},
        # primal_tol: DAQP measures it on rows normalised in its H-transformed space, where a soft
        # constraint's slack bound (slack Hessian 1e-6 of its gradient) shrinks ~1e3 x: its default
        # 1e-6 let slacks 1e-3 below zero through as "optimal" (MRE soft deflection limit)
        "daqp": {"daqp": {"primal_tol": 1e-10}, "error_on_fail": False},
        "proxqp": {"proxqp": {"eps_abs": 1e-10}, "error_on_fail": False},
        "highs": {"highs": {"output_flag": False, "time_limit": 0.01, "qp_iteration_limit": 2000},
                  "error_on_fail": False},
        "qrqp": {"print_iter": False, "print_header": False, "error_on_fail": False},
        "superscs": {"superscs": {"verbose": 0}, "error_on_fail": False},
        "fatrop": {"error_on_fail": False},
    }.get(solver, {"error_on_fail": False})


def _quiet_nlp(solver: str) -> dict:
    base = {"print_time": False, "error_on_fail": False}
    if solver == "ipopt":
        base["ipopt"] = {"print_level": 0, "sb": "yes", "tol": 1e-10, "warm_start_init_point": "yes",
                         "mu_strategy": "adaptive"}
    elif solver in ("sqpmethod", "feasiblesqpmethod"):
        base.update({"qpsol": "qpoases", "qpsol_options": {"printLevel": "none", "error_on_fail": False},
                     "print_header": False, "print_iteration": False, "print_status": False, "tol_pr": 1e-10,
                     "tol_du": 1e-10})
    elif solver == "fatrop":
        base.update({"structure_detection": "none", "fatrop": {"print_level": 0}})
    elif solver == "blocksqp":
        base.update({"qpsol": "qpoases", "print_header": False, "print_iteration": False})
    return base
