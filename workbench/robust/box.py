"""Robust stability of a Model over a box of parameters: a certificate or a counterexample.

The characteristic polynomial of the model (``model.charpoly()``, SX coefficients that are
polynomials in the parameters) is expanded exactly into
:class:`~workbench.symbolic.polynomials.Poly` coefficients (with their rounding bounds) in the
boxed parameters (the others fixed). For ``margin > 0`` the polynomial
is replaced by P(s - margin), whose Hurwitz stability means Re s < -margin for P.

Per box (a branch and bound, breadth first, bisecting the side on which the coefficients depend
most, see ``_Problem.split_axis``):

1. the range of every coefficient a_k(q) over the box is enclosed by its Bernstein
   coefficients, widened by the rounding bound of :mod:`.bernstein`;
2. proof, route A (degree <= 8): the Lienard-Chipart conditions a_0, a_n, a_{n-2}, ...,
   Delta_{n-1}, Delta_{n-3}, ... > 0 are expanded as polynomials in the box parameters (the
   Hurwitz minors by a division-free cofactor expansion of the coefficient polynomials) and
   each is proven positive by its Bernstein enclosure; route B (any degree): the interval
   hull of the coefficient enclosures is an interval polynomial that contains every plant
   of the box; it is Hurwitz by Kharitonov's theorem if its four Kharitonov polynomials
   pass the exact rational Routh test (tried up to degree 6: beyond, near-repeated roots make
   the hull fail on any box); route C (any degree, the one that proves 12th-order loops):
   zero exclusion (boundary-crossing theorem, Bhattacharyya, Chapellat & Keel 1995, ch. 1):
   the centre is Hurwitz (Kharitonov test of its rigorous coefficient enclosure), a_0 > 0 on
   the box, and P(j w, q) != 0 for 0 <= w <= R (Fujiwara's root bound) and every q of the
   box, shown per frequency cell by a direction that separates 0 from all Bernstein
   coefficients of (Re P, Im P) over (cell x box) (their convex hull holds the value set).
   Any of these proofs is a certificate for the box.
3. refutation: an upper enclosure of some a_k (or of a Lienard-Chipart condition) that is
   <= 0 shows the whole box unstable; the box centre is always tried; an unstable point is
   reported only when the eigenvalues of the model's state matrix (``model.numeric``)
   confirm it (max Re >= -margin).

Rigour: the model is taken with its float parameter values as exact (the expansion starts
from the model's own SX with fixed values as exact inputs); every rounding of the expansion and of the Bernstein transformation is bounded (Higham's gamma_k model), and the
Kharitonov test is exact, so "stable" never rests on an unbounded rounding error.
"""
from __future__ import annotations

import itertools
import time
from collections import deque
from typing import Mapping

import casadi as ca
import numpy as np

from ..memo import BoundedCache
from ..params import ParameterError, check_instance, check_integer, check_nonnegative, check_number
from ..spectra import spectral_abscissa
from ..symbolic.charpoly import cofactor_det
from ..symbolic.polynomials import NotPolynomial, Poly, gamma, shift, shift_exact, sx_vector_to_poly_subs
from ..threads import single_thread_blas
from .bernstein import _axis_matrix, bernstein_coefficients
from .kharitonov import _PATTERNS, hurwitz_exact, kharitonov_polynomials
from .result import RobustResult

__all__ = ["robust_stability", "prepare"]

_LC_MAX_DEGREE = 8          # route A only up to this degree of the characteristic polynomial
_LC_MAX_GRID = 200_000      # and only if the minors' Bernstein tensors stay this small
_HULL_MAX_DEGREE = 6        # the Kharitonov hull is tried up to this degree (beyond it, it rarely passes)
_ZE_TURNS = np.array([0.0, -0.4, 0.4, -0.8, 0.8])   # trial directions around the mean value [rad]
_ZE_MAX_CELLS = 120         # frequency cells per box for the zero-exclusion proof (then the box is split)
_MAX_CORNER_PARAMETERS = 6  # every corner is probed up to this many free parameters (64 corners)
_SAMPLED_VERTICES = 64      # random vertices probed beyond that


def robust_stability(model, box: Mapping[str, tuple[float, float]], *, margin: float = 0.0,
                     max_boxes: int = 5000, tol: float = 1e-3, nominal_inside: bool = True,
                     **fixed: float) -> RobustResult:
    """Prove or refute Hurwitz stability of ``model`` for every parameter point of ``box``.

    Parameters
    ----------
    model
        a :class:`~workbench.model.Model` whose characteristic polynomial is
        polynomial in the boxed parameters (division-free charpoly).
    box
        {parameter name: (lo, hi)} in the parameters' SI units; lo <= hi (lo == hi fixes
        the parameter at that value).
    margin
        proves Re s < -margin [1/s] for every plant (the conditions of P(s - margin)).
    max_boxes
        budget of boxes to examine; when it runs out the verdict is "undecided".
    tol
        resolution limit, relative to each side of ``box``: a box whose sides are all
        below tol times the original sides is not split further (it is left undecided).
    nominal_inside
        require the model's nominal values (with ``fixed``) to lie in the box.
    **fixed
        values of other parameters (default: their nominal values).

    Returns
    -------
    RobustResult
        (verdict, counterexample, undecided/stable/unstable boxes, time).

    Raises
    ------
    ValueError
        unknown parameter, empty/reversed/NaN interval, a parameter both boxed and
        fixed, a nominal point outside the box, a charpoly that is not polynomial in the
        box parameters, a leading coefficient that changes sign in the box (the degree
        drops), a non-finite or negative margin.
    """
    with single_thread_blas():
        return _robust_stability(model, box, margin, max_boxes, tol, nominal_inside, fixed)


def _robust_stability(model, box, margin, max_boxes, tol, nominal_inside, fixed) -> RobustResult:
    t0 = time.perf_counter()
    max_boxes = check_integer("max_boxes", max_boxes, 1)
    tol = check_fraction("tol", tol)
    prob = prepare(model, box, margin=margin, nominal_inside=nominal_inside, **fixed)
    names, lo0, hi0 = prob.names, prob.lo, prob.hi
    width0 = hi0 - lo0
    res = RobustResult("undecided", box={n: (float(a), float(b)) for n, a, b in zip(names, lo0, hi0)},
                       margin=float(margin), method={"lienard-chipart/bernstein": 0, "kharitonov hull": 0,
                                                      "zero exclusion/bernstein": 0})

    def as_box(lo, hi):
        return {n: (float(a), float(b)) for n, a, b in zip(names, lo, hi)}

    def finish(verdict, detail=""):
        res.verdict = verdict
        res.detail = detail
        res.time_s = time.perf_counter() - t0
        return res

    # quick refutation at the centre, the corners (<= 64) or, for more parameters, the
    # Kharitonov-like vertices and sampled vertices
    for pt in prob.probe_points():
        cex = prob.confirm(pt)
        if cex is not None:
            res.counterexample, res.max_real = cex
            res.unstable_boxes.append(as_box(lo0, hi0))
            return finish("unstable", "a probe point (corner or centre) is unstable")

    queue = deque([(lo0.copy(), hi0.copy())])
    proven_unstable = False
    while queue:
        if res.boxes_examined >= max_boxes:
            res.undecided_boxes.extend(as_box(a, b) for a, b in queue)
            return finish("undecided", f"max_boxes={max_boxes} reached with {len(queue)} boxes open")
        lo, hi = queue.popleft()
        res.boxes_examined += 1
        status = prob.decide(lo, hi)
        if status in res.method:
            res.method[status] += 1
            res.stable_boxes.append(as_box(lo, hi))
            continue
        centre = 0.5 * (lo + hi)
        cex = prob.confirm(centre)
        if cex is not None:
            res.counterexample, res.max_real = cex
            res.unstable_boxes.append(as_box(lo, hi))
            res.undecided_boxes.extend(as_box(a, b) for a, b in queue)
            return finish("unstable", "an interior point is unstable (eigenvalues confirm)")
        if status == "unstable":
            # a necessary condition fails on the whole box (boundary cases the eigenvalues
            # cannot confirm, e.g. a coefficient that is exactly 0)
            res.unstable_boxes.append(as_box(lo, hi))
            proven_unstable = True
            continue
        rel = np.where(width0 > 0, (hi - lo) / np.where(width0 > 0, width0, 1.0), 0.0)
        if np.all(rel <= tol):
            rng = np.random.default_rng(res.boxes_examined)
            for _ in range(8):
                pt = lo + (hi - lo) * rng.random(lo.size)
                cex = prob.confirm(pt)
                if cex is not None:
                    res.counterexample, res.max_real = cex
                    res.unstable_boxes.append(as_box(lo, hi))
                    return finish("unstable", "a point of a box at the resolution limit is unstable")
            res.undecided_boxes.append(as_box(lo, hi))
            continue
        j = prob.split_axis(lo, hi, rel, tol)
        mid = 0.5 * (lo[j] + hi[j])
        hi1 = hi.copy()
        hi1[j] = mid
        lo2 = lo.copy()
        lo2[j] = mid
        queue.append((lo, hi1))
        queue.append((lo2, hi))
    if proven_unstable:
        return finish("unstable", "a necessary condition (a coefficient or minor > 0) fails on a whole box")
    if res.undecided_boxes:
        return finish("undecided", f"{len(res.undecided_boxes)} boxes at the resolution limit tol={tol}")
    return finish("stable", "every box proven")


class _Problem:
    """The expanded (and margin-shifted) coefficient polynomials over the boxed parameters."""

    def __init__(self, model, names, lo, hi, coeffs: list[Poly], margin: float, fixed: dict,
                 fnum: ca.Function) -> None:
        self.model, self.names, self.lo, self.hi = model, names, lo, hi
        self.coeffs, self.margin, self.fixed, self.fnum = coeffs, margin, fixed, fnum
        self.n = len(coeffs) - 1
        self._rejw = None
        self.lc = _lienard_chipart_cached(coeffs) if self.n <= _LC_MAX_DEGREE else None
        if self.lc is not None:
            grid = max(int(np.prod([d + 1 for d in p.degrees()])) for _, p in self.lc)
            if grid > _LC_MAX_GRID:
                self.lc = None

    def probe_points(self) -> list[np.ndarray]:
        """Points of the box tried for a counterexample before any subdivision: the centre and
        every corner (up to six free parameters); with more, the four vertices that push the
        coefficients of P(s - margin) towards the Kharitonov patterns and
        ``_SAMPLED_VERTICES`` random vertices."""
        pts = _corner_points(self.lo, self.hi)
        free = np.flatnonzero(self.hi > self.lo)
        if free.size > _MAX_CORNER_PARAMETERS:
            pts += self._kharitonov_vertices(free)
            rng = np.random.default_rng(0)
            for _ in range(_SAMPLED_VERTICES):
                p = self.lo.copy()
                p[free] = np.where(rng.random(free.size) < 0.5, self.lo[free], self.hi[free])
                pts.append(p)
        return pts

    def _kharitonov_vertices(self, free: np.ndarray) -> list[np.ndarray]:
        """Per Kharitonov pattern (each coefficient at its lower or upper bound), the vertex
        whose every free parameter sits at the end that moves the coefficients, weighted by
        their relative change, towards the pattern. For coefficients that are independent
        intervals these are the four Kharitonov polynomials of the box."""
        c = 0.5 * (self.lo + self.hi)
        a_c = np.array([p(c) for p in self.coeffs])
        scale = np.where(np.abs(a_c) > 0, np.abs(a_c), 1.0)
        moves = np.zeros((free.size, len(self.coeffs)))
        for i, j in enumerate(free):
            x0, x1 = c.copy(), c.copy()
            x0[j], x1[j] = self.lo[j], self.hi[j]
            moves[i] = [(p(x1) - p(x0)) for p in self.coeffs]
        moves /= scale[None, :]
        n = self.n
        out = []
        for pat in _PATTERNS:
            want = np.array([1.0 if pat[(n - k) % 4] else -1.0 for k in range(n + 1)])
            vote = moves @ want
            p = c.copy()
            p[free] = np.where(vote > 0, self.hi[free], self.lo[free])
            out.append(p)
        return out

    def decide(self, lo, hi) -> str:
        """"lienard-chipart/bernstein" or "kharitonov hull" (proven stable), "unstable" (a
        necessary condition fails everywhere in the box) or "open"."""
        enc = [_range(p, lo, hi) for p in self.coeffs]
        lows = np.array([e[0] for e in enc])
        highs = np.array([e[1] for e in enc])
        if np.any(highs <= 0):
            return "unstable"
        if self.lc is not None:
            ok = True
            for _, p in self.lc:
                a, b = _range(p, lo, hi)
                if b <= 0:
                    return "unstable"
                ok = ok and a > 0
            if ok:
                return "lienard-chipart/bernstein"
        if lows[0] > 0 and np.all(lows > 0):
            if self.n <= _HULL_MAX_DEGREE and all(hurwitz_exact(k) for k in kharitonov_polynomials(lows, highs)):
                return "kharitonov hull"
            if self._zero_exclusion(lo, hi, lows, highs):
                return "zero exclusion/bernstein"
        return "open"

    def _zero_exclusion(self, lo, hi, lows, highs) -> bool:
        """Boundary-crossing proof on the box: (i) the centre is Hurwitz (Kharitonov test of the
        rigorous enclosure of its coefficients), (ii) a_0 > 0 on the box (checked by the
        caller), (iii) P(j w, q) != 0 for 0 <= w <= R (R: Fujiwara's root bound from the
        enclosures) and q in the box: the Bernstein coefficients of (Re P, Im P) over each
        (w-interval x box) cell are points whose convex hull contains the value set; a
        direction that separates every point (minus its rounding bound) from 0 proves the cell."""
        c = 0.5 * (lo + hi)
        cen = [_range(p, c, c) for p in self.coeffs]
        if not all(hurwitz_exact(k) for k in kharitonov_polynomials([e[0] for e in cen], [e[1] for e in cen])):
            return False
        n = self.n
        amax = np.maximum(np.abs(lows), np.abs(highs))
        ratios = [(amax[k] / lows[0]) ** (1.0 / k) for k in range(1, n)] + [(amax[n] / (2 * lows[0])) ** (1.0 / n)]
        R = 2.0 * max(ratios) * (1 + 1e-9) + 1e-300
        if self._rejw is None:
            self._rejw = _jw_parts(self.coeffs)
        re_p, im_p = self._rejw
        degs = tuple(max(a, b) for a, b in zip(re_p.degrees(), im_p.degrees()))
        # the box axes are transformed once; each frequency cell only transforms the w axis
        nq = lo.size
        parts = []
        ops = max(re_p.depth, im_p.depth)
        for poly in (re_p, im_p):
            C, M = poly.dense(degs)
            for ax in range(nq):
                W, Wa = _axis_matrix(float(lo[ax]), float(hi[ax]), C.shape[ax] - 1)
                C = np.moveaxis(np.tensordot(W, C, axes=([1], [ax])), 0, ax)
                M = np.moveaxis(np.tensordot(Wa, M, axes=([1], [ax])), 0, ax)
            # (w-degree + 1, rest), contiguous: W @ X is fast where X @ W.T is not (BLAS layout)
            parts.append((np.ascontiguousarray(C.reshape(-1, C.shape[-1]).T),
                          np.ascontiguousarray(M.reshape(-1, M.shape[-1]).T)))
        ops += sum(4 * d + 8 for d in degs)
        g2 = 2.0 * gamma(ops)
        (Cr, Mr), (Ci, Mi) = parts
        dw = degs[-1]
        stack = [(0.0, R)]
        cells = 0
        while stack:
            w0, w1 = stack.pop()
            cells += 1
            if cells > _ZE_MAX_CELLS:
                return False
            W, Wa = _axis_matrix(w0, w1, dw)
            br, bi = (W @ Cr).ravel(), (W @ Ci).ravel()
            er, ei = g2 * (Wa @ Mr).ravel(), g2 * (Wa @ Mi).ravel()
            # separating direction d: <d, b_k> - |d|.e_k > 0 for every Bernstein point k
            phi0 = np.arctan2(bi.mean(), br.mean())
            done = False
            for turn in _ZE_TURNS:
                c_, s_ = np.cos(phi0 + turn), np.sin(phi0 + turn)
                if np.min(c_ * br + s_ * bi - abs(c_) * er - abs(s_) * ei) > 0:
                    done = True
                    break
            if done:
                continue
            if (w1 - w0) <= 1e-4 * R:
                return False
            m = 0.5 * (w0 + w1)
            stack.append((m, w1))
            stack.append((w0, m))
        return True

    def split_axis(self, lo, hi, rel, tol) -> int:
        """The side to bisect: the largest relative width times the coefficients' relative
        sensitivity to that parameter (each coefficient's range with only that side free,
        divided by its value at the centre)."""
        c = 0.5 * (lo + hi)
        score = np.zeros(lo.size)
        for j in range(lo.size):
            if rel[j] <= tol or hi[j] == lo[j]:
                continue
            a, b = c.copy(), c.copy()
            a[j], b[j] = lo[j], hi[j]
            tot = 0.0
            for p in self.coeffs:
                r0, r1 = _range(p, a, b)
                mid = abs(0.5 * (r0 + r1))
                tot += (r1 - r0) / mid if mid > 0 else 0.0
            score[j] = tot
        if not np.any(score > 0):
            return int(np.argmax(rel))
        return int(np.argmax(score))

    def point(self, x) -> dict:
        return {n: float(v) for n, v in zip(self.names, x)}

    def confirm(self, x):
        """(point, max Re eig) if the state matrix at x has an eigenvalue with Re >= -margin.

        Both routes must agree: the float coefficients at x, shifted by the margin EXACTLY
        (rational arithmetic), must fail the exact Routh test, and the eigenvalues of A must
        reach Re >= -margin. Eigenvalues alone are not trusted: at a multiple root they are off
        by ~eps^(1/m) (a triple root at -1 came out at -0.99999 and 'refuted' margin 1 - 1e-9),
        and a float shift of the coefficients loses their small terms altogether."""
        a = np.array(self.fnum(*[float(v) for v in x]), dtype=float).ravel()
        try:
            exactly_stable = bool(a[0] != 0) and hurwitz_exact(shift_exact(a, self.margin))
        except ValueError:
            exactly_stable = False
        if exactly_stable:
            return None
        pt = self.point(x)
        try:
            A = self.model.numeric(**self.fixed, **pt)[0]
        except ValueError:
            return None
        mr = spectral_abscissa(A)
        if mr >= -self.margin:
            return pt, mr
        return None


def prepare(model, box, *, margin: float = 0.0, nominal_inside: bool = True, **fixed) -> _Problem:
    """Validate the input and expand the coefficient polynomials (shared with stability_radius
    and gain_tiles).

    Parameters
    ----------
    model : Model
        The model.
    box : dict
        ``{parameter: (lo, hi)}`` (SI units).
    margin : float
        The decay rate [1/s] to prove (the coefficients are those of P(s - margin)).
    nominal_inside : bool
        Require the nominal values to lie in the box.
    **fixed : float
        Values of other parameters.

    Returns
    -------
    _Problem
        The expanded problem.

    Raises
    ------
    TypeError
        ``model`` not a Model, ``box`` not a non-empty dict, a non-number ``margin`` or bound.
    ValueError
        As :func:`robust_stability`.
    """
    check_model(model)
    if not isinstance(box, Mapping) or not box:
        raise TypeError("box must be a non-empty dict {parameter name: (lo, hi)}")
    margin = check_nonnegative("margin", margin)
    known = model.symbols
    names = list(box)
    lo, hi = [], []
    for n in names:
        if n not in known:
            raise ValueError(f"box: unknown parameter {n!r}; the model's parameters are: {', '.join(known)}")
        if n in fixed:
            raise ValueError(f"parameter {n!r} is both in the box and fixed")
        iv = box[n]
        try:
            a, b = (float(v) for v in iv)
        except (TypeError, ValueError):
            raise TypeError(f"box[{n!r}] must be a pair (lo, hi) of numbers, got {iv!r}") from None
        if not (np.isfinite(a) and np.isfinite(b)):
            raise ValueError(f"box[{n!r}] = {iv!r} is not finite")
        if a > b:
            raise ValueError(f"box[{n!r}] = ({a:g}, {b:g}) is empty or reversed (lo > hi)")
        lo.append(a)
        hi.append(b)
    for n in fixed:
        if n not in known:
            raise ValueError(f"fixed: unknown parameter {n!r}; the model's parameters are: {', '.join(known)}")
    lo, hi = np.array(lo), np.array(hi)
    vals = model.values(**fixed)
    if nominal_inside:
        for n, a, b in zip(names, lo, hi):
            if not a <= vals[n] <= b:
                raise ValueError(f"the nominal value {n} = {vals[n]:g} lies outside the box ({a:g}, {b:g}) "
                                 "(pass nominal_inside=False to examine a box that excludes it)")
    a_sx = model.charpoly()
    F = model.function(a_sx, free=names, **fixed)
    syms = [ca.SX.sym(n) for n in names]
    expr = F(*syms)
    order = list(known)
    try:
        # expand from the model's own SX with the fixed values as exact inputs, so that no
        # product of parameter values is rounded outside the error bookkeeping
        coeffs = sx_vector_to_poly_subs(a_sx, [known[n] for n in order], [order.index(n) for n in names],
                                         [vals[n] for n in order])
    except NotPolynomial as exc:
        raise ValueError(f"the characteristic polynomial is not polynomial in the box parameters "
                         f"{names}: {exc}") from None
    # structurally vanishing leading coefficients: the true degree is lower
    while len(coeffs) > 1 and not any(v != 0 for v in coeffs[0].terms.values()):
        coeffs = coeffs[1:]
    if len(coeffs) < 2:
        raise ValueError("the characteristic polynomial has degree 0 in the box: nothing to judge")
    fnum = ca.Function("coeffs", syms, [expr[expr.numel() - len(coeffs):]])
    # sign of the leading coefficient over the box: samples must agree, enclosure must exclude 0
    lead = coeffs[0]
    signs = {np.sign(lead([float(v) for v in p])) for p in _corner_points(lo, hi)}
    a_lo, a_hi = _range(lead, lo, hi)
    if 0 in signs or len(signs) > 1:
        raise ValueError(f"the leading coefficient a_0 changes sign (or vanishes) in the box: the degree of "
                         f"the characteristic polynomial drops there (a_0 ranges over [{a_lo:.4g}, {a_hi:.4g}])")
    if signs == {-1.0}:
        coeffs = [-c for c in coeffs]
        fneg = fnum
        fnum = ca.Function("coeffs", syms, [-fneg(*syms)])
    coeffs = shift(coeffs, margin) if margin > 0 else coeffs
    return _Problem(model, names, lo, hi, coeffs, float(margin), dict(fixed), fnum)


# ---------------------------------------------------------------- private functions
def _corner_points(lo: np.ndarray, hi: np.ndarray) -> list[np.ndarray]:
    """The centre of the box and, up to ``_MAX_CORNER_PARAMETERS`` free sides, its corners."""
    free = np.flatnonzero(hi > lo)
    pts = [0.5 * (lo + hi)]
    if free.size <= _MAX_CORNER_PARAMETERS:
        for bits in itertools.product((0, 1), repeat=free.size):
            p = lo.copy()
            p[free] = np.where(np.array(bits) == 1, hi[free], lo[free])
            pts.append(p)
    return pts


def check_model(model):
    """The argument check of every robust entry point that takes a Model.

    Parameters
    ----------
    model : Model
        The value given as ``model``.

    Returns
    -------
    Model
        ``model`` itself.

    Raises
    ------
    TypeError
        ``model`` is not a workbench Model (a string, a python-control system, ...).
    """
    from ..model import Model

    return check_instance("model", model, Model, "a workbench Model")


def check_fraction(name: str, value) -> float:
    """The argument check of a relative tolerance.

    Parameters
    ----------
    name : str
        The argument's name (for the message).
    value : float
        The value given.

    Returns
    -------
    float
        ``value``, in (0, 1).

    Raises
    ------
    TypeError
        A string or another non-number.
    ValueError
        Not in (0, 1), or not finite.
    """
    v = check_number(name, value)
    if not 0 < v < 1:
        raise ParameterError(f"{name} must be in (0, 1), got {v!r}")
    return v


def _range(p: Poly, lo, hi) -> tuple[float, float]:
    if p.is_zero():
        return 0.0, 0.0
    B, err = bernstein_coefficients(p, lo, hi)
    return float(np.min(B - err)), float(np.max(B + err))


def _jw_parts(a: list[Poly]) -> tuple[Poly, Poly]:
    """Re P(j w) and Im P(j w) as Polys in (q..., w): exact (exponent shifts and signs only;
    each power of w comes from one coefficient, so no two terms are added)."""
    n = len(a) - 1
    nv = a[0].nvars
    parts = [({}, {}), ({}, {})]
    depth = max(p.depth for p in a)
    for k, p in enumerate(a):
        m = n - k                      # power of s
        which = m % 2                  # even -> real part, odd -> imaginary part
        sign = -1.0 if (m // 2) % 2 else 1.0
        t, g = parts[which]
        for e, mg in p.mag.items():
            t[e + (m,)] = sign * p.terms.get(e, 0.0)
            g[e + (m,)] = mg
    return (Poly(parts[0][0], nv + 1, parts[0][1], depth), Poly(parts[1][0], nv + 1, parts[1][1], depth))


_LC_CACHE = BoundedCache(32)


def _poly_key(p: Poly) -> tuple:
    """The full content of a Poly, in its insertion order (the order fixes the summation order
    of every product, so equal keys give bit-identical expansions)."""
    return (p.nvars, p.depth, tuple(p.terms.items()), tuple(p.mag.items()))


def _lienard_chipart_cached(a: list[Poly]) -> list[tuple[str, Poly]]:
    """:func:`_lienard_chipart_polys`, memoised on the full content of the coefficient Polys.

    A stability radius bisects over boxes of the same parameters, whose coefficient
    polynomials (and so their symbolic Hurwitz minors, the expensive part of ``prepare``) do
    not depend on the box bounds. The Polys returned are shared between calls and never
    modified."""
    return _LC_CACHE.get(tuple(_poly_key(p) for p in a), lambda: _lienard_chipart_polys(a))


def _lienard_chipart_polys(a: list[Poly]) -> list[tuple[str, Poly]]:
    """Lienard-Chipart conditions as Polys: a_0, a_n, a_{n-2}, ..., Delta_{n-1}, Delta_{n-3}, ..."""
    n = len(a) - 1
    nv = a[0].nvars
    zero = Poly.const(0.0, nv)
    conds = [("a_0", a[0])] + [(f"a_{k}", a[k]) for k in range(n, 0, -2)]

    def h(i, j):  # Hurwitz matrix entry, 0-based: a_{2j - i + 1}
        k = 2 * (j + 1) - (i + 1)
        return a[k] if 0 <= k <= n else None

    for k in range(n - 1, 0, -2):
        conds.append((f"Delta_{k}", _det([[h(i, j) for j in range(k)] for i in range(k)], zero)))
    return conds


def _det(M: list[list[Poly | None]], zero: Poly) -> Poly:
    """Division-free determinant (symbolic.charpoly.cofactor_det over Poly entries)."""
    out = cofactor_det(M, Poly.const(1.0, zero.nvars))
    return out if out is not None else zero
