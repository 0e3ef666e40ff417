"""Natural frequencies from det(U_bar(omega)) = 0 (seed 000 eq. 29 and Fig. 3).

The paper scans the band in steps and bisects where det changes sign. Done naively
this has three failure modes, handled here:

* **poles**: det(U_bar) of a transfer-matrix system can pass through infinity (an
  element's dynamic stiffness, e.g. an :class:`~workbench.mstmm.elements.Absorber`),
  which is a sign change without a root. Every bracketed sign change is refined
  (Brent) and kept only if |det| there is far *below* |det| at the bracket ends;
* **double roots** (symmetric structures) do not change sign. The smallest singular
  value sigma_min of the reduced matrix vanishes at every root whatever its
  multiplicity, and the true log|det| has a -inf dip there whatever the scaling of the
  matrix: local minima of either on the grid are refined (zoom search) and tested
  the same way; the parity of det across the refined point tells a double root from
  two close simple roots (which are then bracketed separately);
* **rigid-body modes**: with f_lo = 0 the zero frequency is listed with its multiplicity,
  the nullity of U_bar(0) (det ~ omega^(2 nullity) there, no sign change);
* **overflow**: the entries grow like cosh(lambda L); the matrix comes column-scaled
  from the assembly, det is taken as ``slogdet`` plus the logarithms of the scales;
* **how many roots** (:mod:`workbench.mstmm.count`): where it applies, the
  Wittrick-Williams count J(f_hi) - J(f_lo) gives the exact number of natural
  frequencies in the band before the scan; the roots found must match it (their
  multiplicities add up to it; a root found without a sign change of det is confirmed by
  J on both sides), which proves the scan complete on a grid of a few points per mode, and
  the cells whose roots do not match their own count are scanned again (nested) until
  they do;
* **roots hidden by the scan** (every route, :func:`solve_frequencies`): a root without
  sign change within a cell of a sign change (double roots beside simple ones, symmetric
  branches) is searched on det with the found roots divided out
  (:func:`_beside_sign_changes`); a mode exactly at an absorber's own frequency, where it
  cancels the pole of det, from the order of the zero of det * prod (k_i - m omega^2)
  there (:func:`_absorber_modes`); det exactly 0 on a grid point keeps its multiplicity
  and the cells beside it are scanned again; a scan point on an absorber frequency (a
  pole) is evaluated PARITY_STEP beside it.

Routes (``method``). ``"compiled"`` (the default where available, via ``"auto"``): det
U_bar at every grid and trial frequency by the compiled kernel of
:mod:`workbench.mstmm.kernel` (the same products, re-orthonormalisation and scalings as
the numpy route, a few microseconds per frequency), the same grid, the same candidates
and the same root tests (pole rejection, parity, rigid modes, closed band), with three
differences, each kept by a check: (1) the grid candidates use the estimate
||b|| / ||A^-1 b|| >= sigma_min of the kernel's LU in place of the SVD's sigma_min (both
vanish exactly at a root whatever its multiplicity; the log|det| minima are used as
before); (2) the multiplicity is the order of the zero of det measured on probes beside
the root (:class:`_OrderTest`: nullity <= order, so an order equal to the parity settles
it), and where that order is not the parity's the numpy route's singular values decide as
before; (3) a frequency where the kernel's matrix is not finite (a pole, an overflow) is
evaluated by the numpy route, which flags or raises there as on its own. The refinement is
vectorised over all brackets and cells (:func:`_scan_compiled`).

``"batched"``: the grid evaluation is vectorised: one batched propagation and one batched
SVD / slogdet over all grid frequencies. The refinement is batched too: all sign-change brackets and all minimum candidates advance together, each
step one vectorised evaluation of every trial frequency (bracketing secant steps with
equal sections; a zoom on fitted V / parabola vertices), and the root tests of all of
them share one evaluation; the SVD is taken only where sigma is needed. The earlier
route (brentq and a zoom per bracket, one propagation per trial frequency, on
:meth:`Tree._reduced_matrix_reference`) is ``method="scalar"``; both apply the same root
tests. A trial point exactly on a pole of det (an infinite matrix) is flagged and
rejected as that pole instead of raising.
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy import optimize

from ..params import ArgumentTypeError, ParameterError, check_positive
from .elements import Absorber
from .assembly import Tree
from .kernel import _fingerprint

__all__ = ["natural_frequencies", "solve_frequencies", "FrequencyResult", "Root", "BandError"]

#: largest memory [bytes] the vectorised grid scan may take (estimate, see _scan_bytes)
GRID_MEMORY_LIMIT = 2 * 1024 ** 3

#: a refined candidate is a root if |det| there is below |det| at its bracket ends by this factor
ROOT_DROP = 1e-3
#: relative step used to test whether det changes sign across a refined root
PARITY_STEP = 1e-8
#: a singular value that drops at a root below this fraction of its value at the bracket
#: ends vanishes there (multiplicity = their number, with the parity of the sign test)
NULL_DROP = 1e-4
NULL_DROP_LOOSE = 1e-2
#: singular values of U_bar(0) below this fraction of the largest count as rigid-body modes
RIGID_NULL_TOL = 1e-10
#: with f_lo = 0 the first cell is judged from RIGID_OFFSET * (first grid step) instead of 0
RIGID_OFFSET = 1e-6
#: a root refined within this relative distance outside [f_lo, f_hi] lies on the band edge
EDGE_RTOL = 1e-9
#: the Wittrick-Williams count of the band is taken at f_lo (1 - COUNT_EDGE), f_hi (1 + COUNT_EDGE)
COUNT_EDGE = EDGE_RTOL
#: n_grid=None with the count: COUNT_GRID_PER_MODE points per counted mode, + 8, at least COUNT_GRID_MIN
COUNT_GRID_PER_MODE = 4
COUNT_GRID_MIN = 16
#: n_grid=None without the count (active feedback, ``count=False``)
DEFAULT_GRID = 1000
#: complete=True also requires that the count confirm every root at this relative distance:
#: J(f (1 - d)) and J(f (1 + d)) differ by its multiplicity (d at most 0.45 of the gaps to
#: its neighbours): a root that is not within d of a natural frequency is not proven
LOCATE_RTOL = 1e-8
#: a cell whose roots do not match its count is scanned again on this many points
COUNT_CELL_POINTS = 16
#: ... at most this many times nested (each level shrinks the cell 15 x)
COUNT_MAX_DEPTH = 6


class BandError(ParameterError):
    """The frequency band is empty, negative or not finite."""


@dataclass(frozen=True)
class Root:
    """One natural frequency.

    Attributes:
        frequency: [Hz].
        multiplicity: 1 for a simple root, 2 for a double root, ... (listed that many times
            by :func:`natural_frequencies`); at 0 Hz the number of rigid-body modes (the
            nullity of U_bar(0), 6 for a free system).
        how: "sign change", "singular-value minimum", "rigid-body modes (nullity at 0 Hz)",
            "exact zero", "singular-value minimum (beside a sign change)", "order of the zero
            at an absorber frequency", ...
    """

    frequency: float
    multiplicity: int
    how: str


@dataclass
class FrequencyResult:
    """Roots of det(U_bar) in a band, with the grid data to plot them.

    Attributes:
        roots: the natural frequencies found (sorted).
        poles: sign changes of det rejected as poles [Hz].
        grid: the scan frequencies [Hz].
        det: det of the scaled reduced matrix, Hadamard-normalised to [-1, 1] (same sign
            and zeros as det U_bar).
        sigma: smallest singular value of the scaled reduced matrix over the largest (with
            ``method="compiled"`` computed by the numpy route on first access: the compiled
            scan does not need it).
        seconds: wall time of the computation [s].
        f_lo, f_hi: the band [Hz].
        sigma_estimate: ``method="compiled"`` only: ||b|| / ||A^-1 b|| (a fixed b) of the
            scaled matrix A on the grid, an upper bound of sigma_min that vanishes exactly
            at the roots (what that route scans instead of sigma; from its LU factors).
        method: the route that computed it ("compiled", "batched" or "scalar").
        mode_count: the number of natural frequencies in the band by the Wittrick-Williams
            count (:mod:`workbench.mstmm.count`; None where it does not apply).
        complete: True if the roots match that count (their multiplicities add up to it,
            and the count between consecutive roots confirms each one's multiplicity: no
            root missed, none taken twice), and the count confirms each root within
            LOCATE_RTOL (1e-8, relative) of where it was found; False if they do not (a
            warning was given); None without the count.
    """

    roots: list[Root]
    poles: np.ndarray
    grid: np.ndarray
    det: np.ndarray
    sigma_: np.ndarray | None
    seconds: float
    f_lo: float
    f_hi: float
    sigma_estimate: np.ndarray | None = None
    method: str = "batched"
    mode_count: int | None = None
    complete: bool | None = None
    _sigma_of: Callable | None = field(default=None, repr=False, compare=False)

    @property
    def sigma(self) -> np.ndarray:
        """sigma_min / sigma_max of the scaled reduced matrix on the grid."""
        if self.sigma_ is None and self._sigma_of is not None:
            self.sigma_ = self._sigma_of(self.grid)
        return self.sigma_

    @property
    def frequencies(self) -> np.ndarray:
        """Natural frequencies [Hz], sorted, a root of multiplicity k listed k times."""
        out = [r.frequency for r in self.roots for _ in range(r.multiplicity)]
        return np.array(sorted(out))

    def plot(self, ax=None, title: str = ""):
        """Draw det (normalised, signed) and sigma_min over the band with the roots marked.

        ``ax``: None (a new figure with two axes) or a pair of axes. Returns the axes.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
        a1, a2 = ax
        d = self.det
        n_pow = np.sign(d) * np.abs(d) ** 0.25
        a1.plot(self.grid, n_pow, lw=1, color="C0")
        a1.axhline(0, color="k", lw=0.5)
        a1.set_ylabel("sign(det) |det|^(1/4)\n(scaled, normalised)")
        a2.semilogy(self.grid, np.maximum(self.sigma, 1e-18), lw=1, color="C1")
        a2.set_ylabel(r"$\sigma_{min}/\sigma_{max}$")
        a2.set_xlabel("frequency [Hz]")
        for r in self.roots:
            for a in (a1, a2):
                a.axvline(r.frequency, color="C3", lw=0.8, ls="--")
            a1.plot([r.frequency], [0], "o", color="C3", ms=5,
                    label="root" if r is self.roots[0] else None)
        for p in self.poles:
            a1.plot([p], [0], "x", color="k", ms=7, label="pole (rejected)" if p == self.poles[0] else None)
        if len(self.roots) or len(self.poles):
            a1.legend(loc="upper right", fontsize=8)
        if title:
            a1.set_title(title)
        return ax


def natural_frequencies(system, f_lo: float, f_hi: float, **kwargs) -> np.ndarray:
    """Sorted natural frequencies [Hz] of ``system`` in [f_lo, f_hi], a double root listed twice.

    ``system`` is a :class:`~workbench.mstmm.Chain` / :class:`~workbench.mstmm.Tree` (anything
    with ``reduced_matrix(omega) -> (A, logscale)``). Keyword arguments go to
    :func:`solve_frequencies`.
    """
    return solve_frequencies(system, f_lo, f_hi, **kwargs).frequencies


def solve_frequencies(system, f_lo: float, f_hi: float, n_grid: int | None = None,
                      xtol: float = 1e-13, method: str = "auto", count: str | bool = "auto") -> FrequencyResult:
    """Scan [f_lo, f_hi] Hz on ``n_grid`` points, bracket and refine every root of det (eq. 29).

    Args:
        system: a Chain or Tree.
        f_lo, f_hi: the band [Hz], 0 <= f_lo < f_hi.
        n_grid: number of grid frequencies (vectorised evaluation). None (default): with
            the Wittrick-Williams count (below) COUNT_GRID_PER_MODE points per counted mode
            + 8 (at least COUNT_GRID_MIN), else DEFAULT_GRID (1000).
        xtol: relative tolerance on the refined roots.
        method: "auto" (default): "compiled" where it is available (a Tree or Chain of the
            kernel's elements, a C compiler, ``WORKBENCH_NO_JIT`` unset), else "batched".
            "compiled": the batched refinement below on the compiled kernel of
            :mod:`workbench.mstmm.kernel` (det U_bar at all trial frequencies in one C call:
            the same products, re-orthonormalisation and scalings as the numpy route, the
            same root tests, a leaner vectorised refinement: :func:`_scan_compiled`), with
            the estimate ||b|| / ||A^-1 b|| in place of sigma on the grid and
            the multiplicity from the order of the zero of det (:class:`_OrderTest`;
            singular values of the numpy route where that order is not the parity's);
            raises ParameterError where the kernel is not available.
            "batched": all brackets and all sigma-minimum candidates are
            refined together, every iteration one vectorised evaluation of the reduced
            matrix at all their trial frequencies (bracketing secant/bisection steps,
            multi-point zoom); "scalar": the earlier route, scipy's brentq and a zoom per
            bracket, one propagation per trial frequency (kept for comparison, see
            benchmarks/mstmm.py). Both apply the same root tests (pole rejection,
            multiplicities, rigid modes, closed band).
        count: "auto" (default): where the Wittrick-Williams count applies
            (:mod:`workbench.mstmm.count`: conservative systems of beams, rigid bodies,
            spring sets, hinges, absorbers), the number of natural frequencies in the band
            is counted exactly first (``FrequencyResult.mode_count``) and the roots found
            are checked against it (``FrequencyResult.complete``): where they match, the
            searches for roots a scan cannot see (beside sign changes, at absorber
            frequencies) are skipped, as the count proves that none is missing; where they
            do not, those searches run, then every grid cell whose roots differ from its own
            count is scanned again, nested (:func:`_refine_by_count`), and a RuntimeWarning
            says if a difference remains. True: require the count (ParameterError where it
            does not apply); False: the scan alone, as before the count existed.
    """
    if method not in ("auto", "compiled", "batched", "scalar"):
        raise ParameterError(f"method must be 'auto', 'compiled', 'batched' or 'scalar', got {method!r}")
    for nm, v in (("f_lo", f_lo), ("f_hi", f_hi)):
        if not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(float(v)):
            raise BandError(f"band: {nm} must be a finite number, got {v!r}")
    f_lo, f_hi = float(f_lo), float(f_hi)
    if f_lo < 0:
        raise BandError(f"band: f_lo must not be negative, got {f_lo:g} Hz")
    if f_lo >= f_hi:
        raise BandError(f"band: f_lo ({f_lo:g} Hz) must be below f_hi ({f_hi:g} Hz), the band is empty")
    if n_grid is not None:
        if isinstance(n_grid, (bool, np.bool_)) or not isinstance(n_grid, (int, float, np.integer, np.floating)):
            raise ArgumentTypeError(f"n_grid must be an integer or None, got {type(n_grid).__name__} {n_grid!r}")
        if not math.isfinite(float(n_grid)) or float(n_grid) != int(n_grid):
            raise BandError(f"band: n_grid must be a whole number, got {n_grid!r}")
        if int(n_grid) < 3:
            raise BandError(f"band: n_grid must be at least 3, got {n_grid}")
    xtol = check_positive("xtol", xtol)
    t0 = time.perf_counter()
    fp = _fingerprint(system) if isinstance(system, Tree) else None
    counter = _counter(system, count, fp)
    n_count = edges = n_est = None
    if counter is not None:
        # the band's count is taken after the scan, in one call with the roots' location
        # checks, where the grid can be sized from an estimate (no factorisation)
        n_est = counter.estimate(f_lo, f_hi)
    if counter is not None and n_est is None:
        # the band [f_lo, f_hi] is closed: count just beyond both edges (J counts below),
        # moving an undecided edge outwards only
        pts, js = counter.counts_near(np.array([f_lo * (1 - COUNT_EDGE), f_hi * (1 + COUNT_EDGE)]), side=[-1, 1])
        if np.all(js >= 0):
            edges = ((float(pts[0]), int(js[0])), (float(pts[1]), int(js[1])))
            n_count = edges[1][1] - edges[0][1]
        else:
            _undecided_edges(counter, f_lo, f_hi, count)
            counter = None
    grid_given = n_grid is not None
    if n_grid is None:
        n_modes = n_count if n_count is not None else n_est
        n_grid = DEFAULT_GRID if n_modes is None else max(COUNT_GRID_MIN, COUNT_GRID_PER_MODE * n_modes + 8)
    need = _scan_bytes(system, int(n_grid))
    if need > GRID_MEMORY_LIMIT:
        per = need / int(n_grid)
        raise BandError(f"band: n_grid = {int(n_grid):.4g} would need about {need / 1024 ** 3:.3g} GiB for the "
                        f"vectorised scan ({per:.3g} bytes per grid point; the limit is "
                        f"{GRID_MEMORY_LIMIT / 1024 ** 3:.3g} GiB, i.e. n_grid <= {int(GRID_MEMORY_LIMIT // per):d}); "
                        f"split the band into sub-bands and call solve_frequencies on each, or use a "
                        f"coarser grid (roots are refined to xtol whatever the grid)")
    ev = _Evaluator(system, reference=method == "scalar")
    grid = np.linspace(f_lo, f_hi, int(n_grid))
    # the band is closed: scan one cell beyond each edge (not below 0) so that a root on an
    # edge is bracketed inside the scan, then keep the roots within EDGE_RTOL of the band
    step = grid[1] - grid[0]
    # (not down to 0 Hz itself, where the rigid-body nullity would be computed for nothing)
    lo_ext = [max(f_lo - step, 0.5 * f_lo)] if f_lo > 0 else []
    scan = np.concatenate([lo_ext, grid, [f_hi + step]])
    for f_p in _absorber_frequencies(system):
        # a scan point on an absorber's own frequency is on a pole of det (an infinite
        # matrix: the scan raised "not finite"): evaluate it PARITY_STEP beside instead
        hit = np.abs(scan - f_p) <= 8 * np.finfo(float).eps * f_p
        scan[hit] = f_p + PARITY_STEP * max(f_p, step)
    route, kern = _route(system, method, float(scan[-1]) * (1 + 1e-6), fp)
    if route == "compiled":
        # the numpy evaluator's fixed row scaling is set on its first use: from points
        # spread over the scan, as the batched route sets it from the whole grid, not from
        # the first root it tests (a row scaling taken at a root hides its vanishing
        # singular values: review-mstmm, a triple root on a grid point listed once)
        ev.rowscale_from = scan
        kev = _KernelEvaluator(kern, ev)
    fev = kev if route == "compiled" else ev

    def find(pts: np.ndarray, stp: float, lean: bool = False):
        """The scan on ``pts`` (grid step ``stp``), again beside exact zeros on grid points.
        ``lean`` (the compiled route, where the count will check the result): every root's
        multiplicity is its parity, without the order test's probes."""
        order = (_ParityOnly(ev) if lean else _OrderTest(ev, stp)) if route == "compiled" else None
        if route == "compiled":
            run = lambda q: _scan_compiled(kev, q, xtol, order)          # noqa: E731
        else:
            run = lambda q: (_scan if route == "scalar" else _scan_batched)(ev, q, xtol)   # noqa: E731
        found, pls, data = run(pts)
        sg_pts, ld_pts = data[0], data[3]
        zeros = [r.frequency for r in found if r.how == "exact zero"]
        if zeros:
            # det exactly 0 on a grid point hides the sign changes of the two cells beside it
            # (review-mstmm: a root in a neighbouring cell was missed): scan again with points
            # PARITY_STEP beside every exact zero (the grid data returned stay the first scan's)
            hz = np.array([PARITY_STEP * max(z, stp) for z in zeros])
            extra = np.concatenate([np.array(zeros) - hz, np.array(zeros) + hz])
            extra = extra[(extra > pts[0]) & (extra < pts[-1])]
            pts = np.unique(np.concatenate([pts, extra]))
            found, pls, (sg_pts, _, _, ld_pts) = run(pts)

        def searches(lo: float, hi: float) -> list[Root]:
            """The searches for roots the scan cannot see (beside sign changes, at absorber
            frequencies): not needed where the count proves that none is missing."""
            return (_beside_sign_changes(fev, pts, sg_pts, ld_pts, found, xtol, order)
                    + _absorber_modes(system, fev, lo, hi, stp))

        return found, pls, data, searches

    roots, poles, (sgn, log_hadamard, sig, ld_scan), searches = find(scan, step, lean=counter is not None)
    lo_tol, hi_tol = (f_lo * (1 - EDGE_RTOL), f_hi * (1 + EDGE_RTOL)) if edges is None else (edges[0][0],
                                                                                          edges[1][0])
    complete = None
    located = None                       # the roots whose location the count has confirmed
    deferred = counter is not None and edges is None
    if deferred:
        roots = _merge(roots, xtol, counter)
        edges, located = _edges_and_location(counter, f_lo, f_hi, roots)
        if edges is None:
            _undecided_edges(counter, f_lo, f_hi, count)
            if not grid_given:
                # the grid was sized for the count, which is not decided at an edge: the scan
                # alone, on its own default grid (as where the count does not apply)
                res = solve_frequencies(system, f_lo, f_hi, None, xtol, method, False)
                res.seconds = time.perf_counter() - t0          # this call's time, the first scan included
                return res
            counter = None
        else:
            n_count = edges[1][1] - edges[0][1]
            lo_tol, hi_tol = edges[0][0], edges[1][0]
    if counter is None:
        roots = roots + searches(f_lo, f_hi)
    else:
        if not deferred:
            roots = _merge(roots, xtol, counter)
        complete = _count_agrees(counter, roots, edges)
        if not complete and route != "compiled":
            roots = _merge(roots + searches(f_lo, f_hi), xtol, counter)
            complete = _count_agrees(counter, roots, edges)
        if not complete:
            # the cells whose roots differ from their own count, scanned again with every test
            # and search (the lean compiled scan's roots stand where they match)
            def cell(lo: float, hi: float) -> list[Root]:
                # one point beyond each end, as the band's scan has: a root on an end of the
                # cell (a double root on f_lo, by a singular-value minimum) is then inside the
                # scan (review2: it was lost with complete=False); the caller keeps [lo, hi)
                q = np.linspace(lo, hi, COUNT_CELL_POINTS)
                h = float(q[1] - q[0])
                q = np.concatenate([[max(lo - h, 0.5 * lo)], q, [hi + h]])
                found, _, _, more = find(q, h)
                return _merge(found + more(lo, hi), xtol, counter)

            gap = 1e-3 * step                  # no sliver cells at the count's edges (f_lo (1 - 1e-9) ...)
            cells = np.concatenate([[edges[0][0]], scan[(scan > edges[0][0] + gap) & (scan < edges[1][0] - gap)],
                                    [edges[1][0]]])
            roots, complete = _refine_by_count(counter, cell, roots, cells, xtol)
        if complete and located is not roots:
            # the counts above prove how many roots each cell holds, not where they are: an
            # ill-conditioned det (1e-3 N/m beside 1e3 N m/rad hinges) has sign changes 2 % away
            # from the natural frequencies, as many as the count (review2: complete=True)
            complete = _located(counter, [r for r in roots if edges[0][0] <= r.frequency < edges[1][0]])
            if not complete:
                # the count agrees, the det's roots are not where the count puts the modes:
                # locate those by bisection on the count itself
                roots, complete = _relocate_by_count(counter, roots, edges)
        if not complete:
            warnings.warn(f"solve_frequencies: the roots found in {f_lo:g}-{f_hi:g} Hz do not match the "
                          f"Wittrick-Williams count of {n_count} natural frequencies there "
                          f"(FrequencyResult.complete is False); a finer n_grid may help",
                          RuntimeWarning, stacklevel=2)
    inside = slice(len(lo_ext), len(lo_ext) + grid.size)
    sgn, log_hadamard, sig = sgn[inside], log_hadamard[inside], sig[inside]
    roots = [r for r in _merge(roots, xtol, counter) if lo_tol <= r.frequency <= hi_tol]
    poles = [p for p in poles if lo_tol <= p <= hi_tol]
    seconds = time.perf_counter() - t0
    det_norm = sgn * np.exp(np.clip(log_hadamard, -745, 0))
    counted = dict(mode_count=n_count, complete=complete)
    if route == "compiled":
        return FrequencyResult(roots, np.array(sorted(poles)), grid, det_norm, None, seconds, f_lo, f_hi,
                               sigma_estimate=sig, method=route,
                               _sigma_of=lambda g: _grid_sigma(system, scan)[inside], **counted)
    return FrequencyResult(roots, np.array(sorted(poles)), grid, det_norm, sig, seconds, f_lo, f_hi,
                           method=route, **counted)


# --------------------------------------------------------------------------- internals
def _scan_bytes(system, n_grid: int) -> float:
    """Estimated peak memory [bytes] of the batched scan: a few complex 12x12 (or n x n
    reduced) matrices per element and grid point."""
    n_el = len(getattr(system, "elements", {}) or {}) or 1
    return float(n_grid) * (n_el + 8) * 12 * 12 * 16 * 2
class _Deflated:
    """sign and log|det| of det U_bar / prod (f - r)^m over found roots r (f, r > 0) [Hz]:
    the same zeros except those (review-mstmm, :func:`_beside_sign_changes`)."""

    def __init__(self, ev, roots: list[Root]) -> None:
        self.ev = ev
        self.r = np.array([x.frequency for x in roots if x.frequency > 0], float)
        self.m = np.array([x.multiplicity for x in roots if x.frequency > 0], float)

    def adjust(self, f: np.ndarray, sgn: np.ndarray, ld: np.ndarray):
        d = np.asarray(f, float)[:, None] - self.r[None, :]
        on = np.any(d == 0, axis=1)
        d = np.where(d == 0, 1.0, d)
        sg = sgn * np.prod(np.sign(d) ** self.m[None, :], axis=1)
        with np.errstate(invalid="ignore"):
            ldd = ld - (self.m[None, :] * np.log(np.abs(d))).sum(axis=1)
        sg = np.where(on, np.nan, sg)                # on a found root: treated as a pole
        ldd = np.where(on | np.isnan(ldd), np.inf, ldd)
        return sg, ldd

    def full(self, f, hadamard: bool = False, svd=None, flag: bool = False):
        f = np.atleast_1d(np.asarray(f, float))
        out = self.ev.full(f, flag=flag)
        return self.adjust(f, out[0], out[1]) + tuple(out[2:4])


def _beside_sign_changes(ev, grid: np.ndarray, sgn: np.ndarray, ld: np.ndarray, roots: list[Root],
                         xtol: float, order: "_OrderTest | None" = None) -> list[Root]:
    """Roots without a sign change in a cell beside a sign change of det (review-mstmm).

    The scans take minimum candidates only at grid points whose cells show no sign change,
    so a double root (symmetric branches) within a cell of a simple root was missed. Here
    the roots found are divided out (:class:`_Deflated`), and the minima of the deflated
    log|det| at those grid points are zoomed (:func:`_zoom_cells`) and tested as in the
    scans (|det| far below the cell ends, parity, multiplicity: the order of the zero on
    the compiled route, else the singular values). A cell whose zoom meets a sign change
    of the deflated det (two more simple roots there) is not refined here."""
    dev = _Deflated(ev, roots)
    n = grid.size
    if dev.r.size == 0 or n < 3:
        return []
    sg_d, ld_d = dev.adjust(grid, sgn, ld)
    change = sgn[:-1] * sgn[1:] < 0
    change_d = ~(sg_d[:-1] * sg_d[1:] > 0)           # a sign change, or NaN / 0: not quiet
    inner = np.arange(1, n - 1)
    was_quiet = ~(change[inner - 1] | change[inner] | (sgn[inner] == 0))
    quiet_d = ~(change_d[inner - 1] | change_d[inner])
    cand = inner[~was_quiet & quiet_d & (ld_d[inner] < ld_d[inner - 1]) & (ld_d[inner] <= ld_d[inner + 1])]
    if cand.size == 0:
        return []
    za, zb = grid[cand - 1], grid[cand + 1]
    zr, zsplit = _zoom_cells(dev, za, zb, sg_d[cand - 1].copy(), sg_d[cand + 1].copy(), ld_d[cand - 1].copy(),
                             ld_d[cand + 1].copy(), xtol)
    out: list[Root] = []
    for i in range(cand.size):
        if i in zsplit:
            continue
        x, k = float(zr[i]), int(cand[i])
        if any(abs(x - r.frequency) <= 1e3 * xtol * max(x, 1.0) for r in roots + out):
            continue
        h = PARITY_STEP * max(x, zb[i] - za[i])
        g, lg = dev.full(np.array([x, x - h, x + h]), flag=True)[:2]
        if not _is_root_ld(lg[0], ld_d[k - 1], ld_d[k + 1]):
            continue
        parity = 2 if g[1] == g[2] else 1
        if order is not None:
            x, mult = order.multiplicity(x, parity, dev.full(np.array(order.probes(x)), flag=True)[1],
                                         float(za[i]), float(zb[i]), xtol)
        else:
            s = ev.full(np.array([za[i], zb[i], x]))[3]
            x, mult = _multiplicity(ev, x, s[0], s[1], parity, float(za[i]), float(zb[i]), xtol, s_r=s[2])
        out.append(Root(x, mult, "singular-value minimum (beside a sign change)"))
    return out


def _absorber_terms(system) -> list[tuple[float, float]]:
    """(mass [kg], stiffness [N/m]) of every absorber direction of ``system``."""
    elements = getattr(system, "elements", None) or {}
    return [(float(el.mass), float(k)) for el in elements.values() if isinstance(el, Absorber)
            for k in el.stiffness]


def _absorber_frequencies(system) -> np.ndarray:
    """The absorbers' own frequencies sqrt(k / m) / (2 pi) [Hz] (poles of det U_bar), sorted."""
    return np.unique(np.array([math.sqrt(k / m) / (2 * math.pi) for m, k in _absorber_terms(system)]))


def _absorber_modes(system, ev, f_lo: float, f_hi: float, step: float) -> list[Root]:
    """Modes exactly at an absorber's own frequency sqrt(k_i / m) (review-mstmm).

    There det U_bar has a simple pole per absorber direction (det is affine in the
    direction's dynamic stiffness), which a mode at that frequency cancels: det shows no
    sign change and no dip, and the scan misses the mode. The characteristic function of
    the system with the absorber masses, g = det U_bar * prod_i (k_i - m omega^2), is pole
    free; the order of its zero at each absorber frequency in the band, measured on probes
    at ORDER_STEP grid steps on both sides (as :class:`_OrderTest`), is the number of modes
    there (0: a pole, no mode). An order that is not an integer on both sides (a root
    within a few probe steps) adds nothing: the scan's own root there stands."""
    terms = _absorber_terms(system)
    if not terms:
        return []
    fp = _absorber_frequencies(system)
    fp = fp[(fp >= f_lo) & (fp <= f_hi)]
    out: list[Root] = []
    h = ORDER_STEP * step
    for f in fp:
        if f - 2 * h <= 0:
            continue
        x = np.array([f + h, f + 2 * h, f - h, f - 2 * h])
        _, ld = ev.full(x, flag=True)[:2]
        w2 = (2 * np.pi * x) ** 2
        lg = ld + sum(np.log(np.abs(k - m * w2)) for m, k in terms)
        ks = [(lg[1] - lg[0]) / math.log(2.0), (lg[3] - lg[2]) / math.log(2.0)]
        if not all(np.isfinite(ks)):
            continue
        k0 = round(ks[0])
        if k0 >= 1 and all(abs(k - k0) <= ORDER_TOL for k in ks):
            out.append(Root(float(f), int(k0), "order of the zero at an absorber frequency"))
    return out


class _Evaluator:
    """det and singular values of the scaled reduced matrix at frequencies in Hz."""

    def __init__(self, system, reference: bool = False) -> None:
        if not hasattr(system, "reduced_matrix"):
            raise ParameterError(f"natural_frequencies needs a Chain or Tree, got {type(system).__name__}")
        self.system = system
        # the earlier propagation for method="scalar" (today's route, for the benchmark)
        self._rm = getattr(system, "_reduced_matrix_reference", None) if reference else None
        if self._rm is None:
            self._rm = system.reduced_matrix
        self.rowscale = None
        #: frequencies [Hz] to take the fixed row scaling from on first use (33 spread over them;
        #: else the first call's)
        self.rowscale_from: np.ndarray | None = None
        self.calls = 0

    def matrices(self, f: np.ndarray, flag: bool = False):
        if self.rowscale is None and self.rowscale_from is not None:
            pts, self.rowscale_from = self.rowscale_from, None
            self.matrices(pts[np.unique(np.linspace(0, pts.size - 1, 33).round().astype(int))], flag=True)
        A, logscale = self._rm(2 * np.pi * np.asarray(f, float))
        if np.iscomplexobj(A):
            if np.max(np.abs(A.imag)) > 0:
                raise ParameterError("natural_frequencies: the reduced matrix is complex (damping or "
                                     "velocity feedback); natural frequencies are those of the undamped system")
            A = A.real
        if A.shape[1] != A.shape[2]:
            raise ParameterError(f"the reduced matrix is {A.shape[1]}x{A.shape[2]}, not square")
        if self.rowscale is None:
            rn = np.max(np.abs(A), axis=2)                     # (N, n)
            med = np.median(np.where(rn > 0, rn, np.nan), axis=0)
            med = np.where(np.isfinite(med) & (med > 0), med, 1.0)
            self.rowscale = 1.0 / med
        self.calls += A.shape[0]
        A = A * self.rowscale[None, :, None]
        logscale = logscale.sum(axis=1) - np.log(self.rowscale).sum()
        bad = ~np.all(np.isfinite(A), axis=(1, 2))
        if np.any(bad):
            if not flag:
                raise ParameterError("the reduced matrix is not finite in the band (overflow)")
            A = A.copy()
            A[bad] = np.eye(A.shape[1])
            logscale = np.where(bad, np.inf, logscale)
        return (A, logscale, bad) if flag else (A, logscale)

    def full(self, f: np.ndarray, hadamard: bool = False, svd: np.ndarray | None = None,
             flag: bool = False):
        """(sign, true log|det|, sigma_min/sigma_max, singular values) at frequencies f
        (and the log of the product of the row norms of the scaled matrix if ``hadamard``).
        ``svd``: optional boolean mask of the frequencies that need the singular values
        (the others get NaN there: the SVD is the dearest step). ``flag``: a trial point
        exactly on a pole (the matrix not finite) gets sign NaN, log|det| = +inf and
        sigma = +inf instead of raising (the refinement treats it as the pole it is)."""
        if flag:
            A, ls, bad = self.matrices(np.atleast_1d(f), flag=True)
        else:
            A, ls = self.matrices(np.atleast_1d(f))
            bad = None
        sgn, ld = np.linalg.slogdet(A)
        if svd is None or np.all(svd):
            s = np.linalg.svd(A, compute_uv=False)
        else:
            s = np.full(A.shape[:2], np.nan)
            if np.any(svd):
                s[svd] = np.linalg.svd(A[svd], compute_uv=False)
        ratio = np.divide(s[:, -1], s[:, 0], out=np.full(s.shape[0], np.nan), where=s[:, 0] > 0)
        ratio[s[:, 0] == 0] = 0.0
        ld = ld + ls
        if bad is not None and np.any(bad):
            sgn = np.where(bad, np.nan, sgn)
            ratio[bad] = np.inf
            s[bad] = np.nan
        out = (sgn, ld, ratio, s)
        if hadamard:
            rn = np.log(np.maximum(np.linalg.norm(A, axis=2), 1e-300)).sum(axis=1)
            out = out + (ld - rn,)
        return out

    def sign(self, f: float) -> float:
        return float(self.full(np.array([f]))[0][0])

    def logdet(self, f: float) -> float:
        return float(self.full(np.array([f]))[1][0])

    def fn_det(self, f: float, ref: float) -> float:
        sgn, ld, _, _ = self.full(np.array([f]))
        return float(sgn[0] * math.exp(max(min(ld[0] - ref, 700.0), -700.0)))

    def sigma(self, f: float) -> float:
        return float(self.full(np.array([f]))[2][0])


def _counter(system, count, fingerprint: tuple | None = None):
    """The Wittrick-Williams counter of ``system`` (:mod:`workbench.mstmm.count`) or None:
    ``count`` "auto" (where it applies), True (required: ParameterError where it does not
    apply) or False. A system whose nodal assembly is refused (two rigid bodies joined
    directly: valid for the transfer matrices) is one where it does not apply."""
    if isinstance(count, np.bool_):
        count = bool(count)                  # review-countreview: np.True_ was taken as "auto"
    if not isinstance(count, (bool, str)):
        raise ArgumentTypeError(f"count must be 'auto', True or False, got {type(count).__name__} {count!r}")
    if count not in ("auto", True, False):
        raise ParameterError(f"count must be 'auto', True or False, got {count!r}")
    if count is False:
        return None
    from . import count as _count

    why = _count.unsupported(system)
    if why is not None:
        if count is True:
            raise ParameterError(f"count=True: the Wittrick-Williams count does not apply here: {why}")
        return None
    try:
        return _count.dynamic_stiffness(system, fingerprint)
    except ParameterError as exc:
        # review-countreview: count="auto" raised this for systems the scan solves
        if count is True:
            raise ParameterError(f"count=True: the Wittrick-Williams count does not apply here: {exc}") from exc
        return None


#: roots whose ``how`` says det changed sign across them: zeros of odd order of det
_SIGN_CHANGE = ("sign change", "sign change (refined cell)")


def _count_agrees(counter, roots: list[Root], edges) -> bool:
    """True if the roots found between the count's band edges are exactly those the
    Wittrick-Williams count J proves there: their multiplicities add up to J(b) - J(a)
    (a root missed, or a multiplicity too low, fails it), and every root not found by a
    sign change of det (a minimum of |det|, an exact zero: those could be a near-root that
    is none, compensating a missed one) is confirmed by J on both sides of it, at the
    midpoints to its neighbours. A sign-change root is a zero of det of odd order (det
    changes sign there and |det| has dropped by ROOT_DROP: not a pole)."""
    (a, ja), (b, jb) = edges
    inside = [r for r in roots if a <= r.frequency < b]
    if _matches(inside, jb - ja):
        return True
    if sum(r.multiplicity for r in inside) != jb - ja:
        return False
    check = [i for i, r in enumerate(inside) if r.how not in _SIGN_CHANGE or r.multiplicity != 1]
    f = np.array([a] + [r.frequency for r in inside] + [b])
    mid = 0.5 * (f[:-1] + f[1:])
    need = sorted({i for k in check for i in (k, k + 1)})     # the midpoints beside each root checked
    need = [i for i in need if 0 < i < len(inside)]
    js = {0: ja, len(inside): jb}
    if need:
        _, jm = counter.counts_near(mid[need])
        if np.any(jm < 0):
            return False
        js.update(zip(need, (int(j) for j in jm)))
    return all(js[k + 1] - js[k] == inside[k].multiplicity for k in check)


def _undecided_edges(counter, f_lo: float, f_hi: float, count) -> None:
    """The count is not decided at a band edge (nor beside it): ParameterError where the
    system is degenerate (undecided inside the band too) or the count is required; else the
    caller goes on without it."""
    _, inner = counter.counts_near(f_lo + (f_hi - f_lo) * np.array([0.2113, 0.5, 0.7887]))
    if np.all(inner < 0):
        raise ParameterError(f"solve_frequencies: the system is degenerate: its dynamic stiffness is "
                             f"singular at every frequency tried in {f_lo:g}-{f_hi:g} Hz (a massless "
                             f"part that no spring holds, e.g. torsion of a beam without polar inertia "
                             f"and no torsional support)")
    if count is True:
        raise ParameterError(f"count=True: the Wittrick-Williams count is not decided at a band edge "
                             f"({f_lo:g} or {f_hi:g} Hz: D(omega) singular to working precision there "
                             f"and beside it)")


#: a root located by bisection on the count is within this relative width
RELOCATE_RTOL = 1e-12


def _relocate_by_count(counter, roots: list[Root], edges) -> tuple[list[Root], bool]:
    """Roots whose location the count does not confirm (:func:`_located`), found again by
    bisection on the Wittrick-Williams count: between the midpoints to its neighbours J rises
    by the root's multiplicity (the counts agree); for a simple root the interval is halved
    until it is RELOCATE_RTOL wide (or the count is undecided closer to the mode), keeping
    the half where J rises; the root is proven where the interval is within LOCATE_RTOL.
    The count is exact where
    det U_bar is ill-conditioned (stiffness ratios of 1e4 and more between the elements),
    whose sign changes can lie 1e-3 away from the natural frequencies. Returns (roots, every
    root of the band confirmed or relocated)."""
    (a, ja), (b, jb) = edges
    inside = [r for r in roots if a <= r.frequency < b and r.frequency > 0]
    if not inside:
        return roots, True
    rest = [r for r in roots if r not in inside]
    f = np.array([r.frequency for r in inside])
    m = np.array([r.multiplicity for r in inside])
    sep = np.concatenate([[a], 0.5 * (f[:-1] + f[1:]), [b]])
    # one evaluation: J at the separators, and each root's own location check (f -+ rel f)
    k, d = sep.size - 2, LOCATE_RTOL * f
    pts, js = counter._near(np.concatenate([sep[1:-1], f - d, f + d]),
                            np.concatenate([np.zeros(k), -np.ones(f.size), np.ones(f.size)]))
    if np.any(js[:k] < 0):
        return roots, False
    sep[1:-1] = pts[:k]
    J = np.concatenate([[ja], js[:k], [jb]])
    here = _confirmed((f, m), js[k:])
    out, ok = [], True
    for i, r in enumerate(inside):
        lo, hi, jlo = float(sep[i]), float(sep[i + 1]), int(J[i])
        if here[i]:
            out.append(r)
            continue
        if r.multiplicity != 1 or J[i + 1] - jlo != 1:
            out.append(r)
            ok = False
            continue
        for _ in range(200):
            if hi - lo <= RELOCATE_RTOL * hi:
                break
            (m,), (jm,) = counter._near(np.array([0.5 * (lo + hi)]), np.zeros(1))
            if jm < 0 or not lo < m < hi:
                break                   # the count is undecided this close to the mode: located as far
            lo, hi = (lo, m) if jm > jlo else (m, hi)
        ok = ok and bool(hi - lo <= 2 * LOCATE_RTOL * hi)      # within the certificate's tolerance
        out.append(Root(float(0.5 * (lo + hi)), 1, f"Wittrick-Williams bisection (det U_bar had a root at {r.frequency:.9g} "
                                             f"Hz: ill-conditioned there)"))
    return sorted(rest + out, key=lambda x: x.frequency), ok


def _location_points(roots: list[Root], rel: float = LOCATE_RTOL):
    """(f, m, points, sides) of :func:`_located`: the roots above 0 Hz, their multiplicities,
    and the points f - d, f + d (d = rel f, at most 0.45 of the gaps to the neighbours) with
    the sides they may move to; None if two roots coincide."""
    f = np.array([r.frequency for r in roots if r.frequency > 0], float)
    m = np.array([r.multiplicity for r in roots if r.frequency > 0])
    gaps = np.diff(f)
    d = np.minimum(rel * f, 0.45 * np.minimum(np.r_[np.inf, gaps], np.r_[gaps, np.inf]))
    if np.any(d <= 0):
        return None
    return f, m, np.concatenate([f - d, f + d]), np.r_[-np.ones(f.size), np.ones(f.size)]


def _edges_and_location(counter, f_lo: float, f_hi: float, roots: list[Root]):
    """The band's count edges ((point, J), (point, J)) as in solve_frequencies and the
    location check of ``roots`` (:func:`_located`) from one evaluation of the count: (edges or
    None where undecided, ``roots`` if each root inside the edges is confirmed, else None)."""
    loc = _location_points(roots)
    ep = np.array([f_lo * (1 - COUNT_EDGE), f_hi * (1 + COUNT_EDGE)])
    pts = ep if loc is None or loc[0].size == 0 else np.concatenate([ep, loc[2]])
    sides = np.r_[-1.0, 1.0] if pts.size == 2 else np.concatenate([[-1.0, 1.0], loc[3]])
    pts, js = counter._near(pts, sides)
    if js[0] < 0 or js[1] < 0:
        return None, None
    edges = ((float(pts[0]), int(js[0])), (float(pts[1]), int(js[1])))
    if loc is None:
        return edges, None
    f, m = loc[0], loc[1]
    k = f.size
    if k == 0:
        return edges, roots
    inside = (f >= edges[0][0]) & (f < edges[1][0])
    ok = bool(np.all(_confirmed(loc, js[2:]) | ~inside))
    return edges, roots if ok else None


def _located(counter, roots: list[Root], rel: float = LOCATE_RTOL) -> bool:
    """True if the Wittrick-Williams count confirms each of ``roots`` (sorted, those of the
    band; not those at 0 Hz, the nullity's) where it is: J(f - d) and J(f + d) [Hz] differ by
    its multiplicity, d = rel f at most 0.45 of the distance to each neighbouring root; the
    two points are moved outwards only where J is not decided on them."""
    loc = _location_points(roots, rel)
    if loc is None:
        return False
    if loc[0].size == 0:
        return True
    _, js = counter._near(loc[2], loc[3])
    return bool(np.all(_confirmed(loc, js)))


def _confirmed(loc, js: np.ndarray) -> np.ndarray:
    """Per root of ``loc`` (:func:`_location_points`): the counts ``js`` at its points f - d
    (first half) and f + d (second half) are decided and differ by its multiplicity."""
    k = loc[0].size
    jm, jp = js[:k], js[k:2 * k]
    return (jm >= 0) & (jp >= 0) & (jp - jm == loc[1])


def _matches(roots: list[Root], want: int) -> bool:
    """True if ``roots`` (those of one interval) are proven to be its ``want`` natural
    frequencies without a count between them: their multiplicities add up to ``want`` and
    there is at most one of them, or all are simple sign-change roots (zeros of odd order,
    so each exactly simple when the total matches)."""
    if sum(r.multiplicity for r in roots) != want:
        return False
    return len(roots) < 2 or all(r.how in _SIGN_CHANGE and r.multiplicity == 1 for r in roots)


def _refine_by_count(counter, cell, roots: list[Root], pts: np.ndarray, xtol: float,
                     depth: int = 0) -> tuple[list[Root], bool]:
    """Roots that match the Wittrick-Williams count in every cell between the ``pts`` [Hz]:
    a cell whose roots do not match its count J(hi) - J(lo) is scanned again on
    COUNT_CELL_POINTS points (``cell(lo, hi)``: the scan with every search) and its
    sub-cells checked the same way, COUNT_MAX_DEPTH levels deep; a cell that still differs
    then is halved by the count alone (:func:`_bisect_by_count`). A cell the count proves
    empty keeps none of the roots found there. Returns (roots, all cells match)."""
    pts, js = counter.counts_near(_away_from_roots(np.asarray(pts, float), roots, xtol))
    if np.any(js < 0):
        return roots, False
    out: list[Root] = []
    ok = True
    for c in range(pts.size - 1):
        lo, hi, want = float(pts[c]), float(pts[c + 1]), int(js[c + 1] - js[c])
        have = [r for r in roots if lo <= r.frequency < hi]
        if want == 0:
            # the count proves that no natural frequency lies in [lo, hi): what the scan found
            # there is none (review-countreview: det U_bar identically 0, a body clamped at both
            # ends, gave an exact zero on every point and 15^6 nested rescans of such cells)
            continue
        if _matches(have, want):
            out += have
            continue
        if depth >= COUNT_MAX_DEPTH or _tiny(lo, hi, xtol):
            r2, ok2 = _bisect_by_count(counter, lo, hi, int(js[c]), int(js[c + 1]), have, xtol)
        else:
            sub = cell(lo, hi)
            r2, ok2 = _refine_by_count(counter, cell, sub, np.linspace(lo, hi, COUNT_CELL_POINTS), xtol, depth + 1)
        out += r2
        ok &= ok2
    return _merge(out, xtol, counter), ok


def _away_from_roots(pts: np.ndarray, roots: list[Root], xtol: float) -> np.ndarray:
    """The cell boundaries ``pts`` [Hz] (sorted), the inner ones moved off the roots found: a
    boundary within the roots' tolerance of a root (a root on a grid point) leaves it on
    either side of the boundary in floating point, while J there counts it on one side (a
    triple root on a grid point was dropped by the count check). Such a boundary is moved to
    2 tolerances beside the root, on its own side, where that keeps the order."""
    out = pts.copy()
    if out.size < 3 or not roots:
        return out
    r = np.array([x.frequency for x in roots])
    for i in range(1, out.size - 1):
        tol = 1e3 * xtol * max(out[i], 1.0)
        near = r[np.abs(r - out[i]) <= tol]
        if near.size:
            x = float(near[0])
            q = x + (2 * tol if out[i] >= x else -2 * tol)
            if out[i - 1] < q < out[i + 1]:
                out[i] = q
    return out


def _tiny(lo: float, hi: float, xtol: float) -> bool:
    """[lo, hi] [Hz] is narrower than the roots' tolerance (the distance at which _merge
    takes two roots for one)."""
    return hi - lo <= 1e3 * xtol * max(hi, 1.0)


def _bisect_by_count(counter, lo: float, hi: float, jlo: int, jhi: int, have: list[Root], xtol: float,
                     depth: int = 0) -> tuple[list[Root], bool]:
    """The roots in [lo, hi) [Hz] by halving it with the Wittrick-Williams count J (jlo, jhi
    at its ends) until each part's roots (``have``: those found by the scans) match its
    count, or the part is narrower than the roots' tolerance: where the scans found a root
    there, it holds one root with the count's multiplicity (two modes closer than the scans
    resolve, or a multiple root whose multiplicity the scans could not tell); where they
    found none, nothing is invented (not matched). Returns (roots, matched)."""
    want = jhi - jlo
    if want <= 0:
        return [], want == 0
    if _matches(have, want):
        return have, True
    if _tiny(lo, hi, xtol):
        if not have:            # the count alone does not make a root: det must have shown one here
            return [], False
        x = have[0].frequency if len(have) == 1 else 0.5 * (lo + hi)
        return [Root(x, want, f"Wittrick-Williams count (isolated to {hi - lo:.2g} Hz)")], True
    if depth >= 200:
        return have, False
    (mid,), (jm,) = counter.counts_near(np.array([0.5 * (lo + hi)]))
    if jm < 0 or not lo < mid < hi:
        return have, False
    left, ok_l = _bisect_by_count(counter, lo, mid, jlo, int(jm), [r for r in have if r.frequency < mid], xtol,
                                  depth + 1)
    right, ok_r = _bisect_by_count(counter, mid, hi, int(jm), jhi, [r for r in have if r.frequency >= mid], xtol,
                                   depth + 1)
    return left + right, ok_l and ok_r


def _route(system, method: str, f_top: float, fingerprint: tuple | None = None):
    """(route, kernel): the compiled kernel for "auto"/"compiled" where available."""
    if method not in ("auto", "compiled"):
        return method, None
    from . import kernel as _kernel

    why = _kernel.unsupported(system)
    if why is None and not _kernel.kernel_available():
        why = "no working C compiler, or WORKBENCH_NO_JIT is set"
    kern = None
    if why is None:
        try:
            kern = _kernel.kernel_for(system, f_top, fingerprint)
        except ValueError as exc:
            why = str(exc)
    if why is not None:
        if method == "compiled":
            raise ParameterError(f"method='compiled' is not available for this system: {why}")
        return "batched", None
    return "compiled", kern


def _grid_sigma(system, scan: np.ndarray) -> np.ndarray:
    """sigma_min / sigma_max on the scan as ``method="batched"`` computes it (same batch, so
    the same row scaling; at f = 0 the value just above 0, as there)."""
    if scan[0] == 0.0:
        s = _Evaluator(system).full(np.concatenate([scan, [RIGID_OFFSET * scan[1]]]))[2]
        return np.concatenate([s[-1:], s[1:-1]])
    return _Evaluator(system).full(scan)[2]


#: the order of a zero of det is measured on probes at ORDER_STEP grid steps from the root
ORDER_STEP = 1e-3
#: an order estimate within ORDER_TOL of the parity's (1 or 2) is taken as that order
ORDER_TOL = 0.25


class _KernelEvaluator:
    """:class:`_Evaluator`'s interface on the compiled kernel: sign, true log|det|, the
    estimate ||b|| / ||A^-1 b|| in place of sigma_min/sigma_max (and of the singular values, which the
    compiled route takes from the numpy route where it needs them: :class:`_OrderTest`).
    A frequency where the kernel's matrix is not finite is evaluated by the numpy route
    (which raises there, or flags a pole with ``flag``, as on its own)."""

    def __init__(self, kernel, ref: _Evaluator) -> None:
        self.kernel, self.ref = kernel, ref

    def full(self, f: np.ndarray, hadamard: bool = False, svd=None, flag: bool = False):
        f = np.atleast_1d(np.asarray(f, float))
        out = self.kernel(2 * np.pi * f).T            # a fresh array: its rows are ours
        sgn, ld, piv, had = out
        bad = np.isnan(sgn)
        if bad.any():
            b_sgn, b_ld, b_sig, _, b_had = self.ref.full(f[bad], hadamard=True, flag=flag)
            sgn[bad], ld[bad], piv[bad], had[bad] = b_sgn, b_ld, b_sig, b_had
        res = (sgn, ld, piv, piv[:, None])
        return res + (had,) if hadamard else res


class _OrderTest:
    """Multiplicity of a root r of det U_bar(f) from the order of its zero.

    Near a zero of order k, |det| ~ c |f - r|^k, so on probes at h and 2h from r (h =
    ORDER_STEP grid steps: far above the root's error, far below the distance to another
    root or pole resolved by the grid) (log|det(r + 2h)| - log|det(r + h)|) / log 2 = k
    up to O(h / distance). The number of vanishing singular values (the nullity) of an
    analytic matrix function never exceeds the order of the zero of its determinant, so
    an order of 1 on both sides of a sign change is a simple root, and an order of 2 at a
    root without sign change is the double root (multiplicity 2) that the numpy route
    reports there too. Otherwise (a triple root, probes disturbed by a close root) the
    numpy route's singular-value test decides (:func:`_multiplicity`)."""

    def __init__(self, ref: _Evaluator, step: float) -> None:
        self.ref, self.h = ref, ORDER_STEP * step

    def probes(self, r: float) -> list[float]:
        h = self.h
        return [r + h, r + 2 * h] + ([r - h, r - 2 * h] if r - 2 * h > 0 else [])

    def multiplicity(self, r: float, parity: int, lds, a: float, b: float, xtol: float):
        lds = np.asarray(lds, float)
        ks = [(lds[j + 1] - lds[j]) / math.log(2.0) for j in range(0, lds.size - 1, 2)]
        if ks and all(np.isfinite(k) and abs(k - parity) <= ORDER_TOL for k in ks):
            return float(r), parity
        s = self.ref.full(np.array([a, b, r]))[3]
        return _multiplicity(self.ref, r, s[0], s[1], parity, a, b, xtol, s_r=s[2])


class _ParityOnly:
    """:class:`_OrderTest`'s interface without probes: the multiplicity is the parity (for
    a first scan whose roots the Wittrick-Williams count then checks; ``ref``: the numpy
    route, for the rigid-body nullity at 0 Hz)."""

    def __init__(self, ref: _Evaluator) -> None:
        self.ref = ref

    def probes(self, r: float) -> list[float]:
        return []

    def multiplicity(self, r: float, parity: int, lds, a: float, b: float, xtol: float):
        return float(r), parity


#: interior points of one zoom step of the compiled route (the cell shrinks (ZOOM_POINTS + 1) / 2 x)
ZOOM_POINTS = 8


def _scan_compiled(ev: _KernelEvaluator, grid: np.ndarray, xtol: float, order: _OrderTest):
    """The scan of :func:`_scan_batched` (same grid, same candidates, same root tests) with a
    leaner refinement for the compiled kernel, whose evaluations cost microseconds, so
    that the Python bookkeeping must be vectorised over the brackets too:

    * every sign-change bracket is refined by Brent's method in C
      (:meth:`~workbench.mstmm.kernel.DetKernel.brackets`: one evaluation per iteration,
      scipy brentq's stopping rule with xtol = xtol * f, as the numpy routes);
    * every candidate cell without a sign change (a local minimum of the sigma estimate
      or of log|det| on the grid) is zoomed by :func:`_zoom_cells`: ZOOM_POINTS interior
      points per step; sign changes among them are bracketed (two roots in the cell), else
      the cell shrinks to the neighbours of the lowest log|det| (which dives to -inf at a
      root of any multiplicity) until it is xtol wide or stops falling (a minimum that is
      no root);
    * the root tests of :func:`_scan_batched`: |det| far below its cell ends (else a pole,
      or a minimum that is no root), the parity of det across a zoomed minimum (a double
      root, or a simple root with its partner bracketed on the side where det changes
      sign), and the multiplicity from the order of the zero (:class:`_OrderTest`)."""
    rigid = grid[0] == 0.0
    pts = np.concatenate([grid, [RIGID_OFFSET * grid[1]]]) if rigid else grid
    sgn, ld, sig, _, had = ev.full(pts, hadamard=True)
    roots: list[Root] = []
    poles: list[float] = []
    n = grid.size
    if rigid:
        s0 = order.ref.full(np.array([0.0]))[3][0]
        nullity = int(np.sum(s0 <= RIGID_NULL_TOL * s0[0])) if s0[0] > 0 else s0.size
        if nullity:
            roots.append(Root(0.0, nullity, "rigid-body modes (nullity at 0 Hz)"))
        sgn, ld, sig, had = (np.concatenate([a[-1:], a[1:-1]]) for a in (sgn, ld, sig, had))
    change = sgn[:-1] * sgn[1:] < 0
    for k in np.nonzero(sgn == 0)[0]:
        roots.append(_exact_zero(ev, float(grid[k]), float(np.max(np.diff(grid))), xtol, order))
    ks = np.nonzero(change)[0]
    inner = np.arange(1, n - 1)
    quiet = ~(change[inner - 1] | change[inner] | (sgn[inner] == 0))
    c_sig = quiet & (sig[inner] < sig[inner - 1]) & (sig[inner] <= sig[inner + 1])
    c_ld = quiet & (ld[inner] < ld[inner - 1]) & (ld[inner] <= ld[inner + 1])
    cells = inner[c_sig | c_ld]
    # zoom on the candidate cells [x_k-1, x_k+1]
    br_lo, br_hi, br_sa, br_sb, br_la, br_lb, br_ref, br_how = [], [], [], [], [], [], [], []
    done: list[float] = []
    if cells.size:
        za, zb = grid[cells - 1], grid[cells + 1]
        zr, zsplit = _zoom_cells(ev, za, zb, sgn[cells - 1], sgn[cells + 1], ld[cells - 1], ld[cells + 1], xtol)
        # cells where the zoom met sign changes: bracket each (two roots, or a root and a pole)
        for i, sp in zsplit.items():
            for (x0, x1, g0, g1, l0, l1) in sp:
                br_lo.append(x0); br_hi.append(x1); br_sa.append(g0); br_sb.append(g1)
                br_la.append(l0); br_lb.append(l1); br_ref.append(max(l0, l1)); br_how.append("sign change (refined cell)")
        # the other cells: the minimum found; test it (root? parity? order?)
        idx = [i for i in range(cells.size) if i not in zsplit]
        if idx:
            r = np.array([zr[i] for i in idx])
            w = zb[idx] - za[idx]
            h = PARITY_STEP * np.maximum(r, w)
            probes = [order.probes(float(x)) for x in r]
            tp = np.array([v for x, hh, pr in zip(r.tolist(), h.tolist(), probes) for v in (x, x - hh, x + hh, *pr)])
            t_sgn, t_ld, _, _ = ev.full(tp, flag=True)
            j = 0
            for m, i in enumerate(idx):
                k = int(cells[i])
                cnt = 3 + len(probes[m])
                g, lg = t_sgn[j:j + cnt], t_ld[j:j + cnt]
                j += cnt
                x = float(r[m])
                if any(abs(x - d) <= 1e3 * xtol * max(x, 1.0) for d in done):
                    continue
                if not _is_root_ld(lg[0], ld[k - 1], ld[k + 1]):
                    continue
                done.append(x)
                if g[1] == g[2]:
                    x, mult = order.multiplicity(x, 2, lg[3:], grid[k - 1], grid[k + 1], xtol)
                    roots.append(Root(x, mult, "singular-value minimum"))
                    continue
                roots.append(Root(x, 1, "singular-value minimum"))
                for lo, hi, slo, shi, llo, lhi in ((grid[k - 1], x - h[m], sgn[k - 1], g[1], ld[k - 1], lg[1]),
                                                  (x + h[m], grid[k + 1], g[2], sgn[k + 1], lg[2], ld[k + 1])):
                    if slo * shi < 0:
                        br_lo.append(lo); br_hi.append(hi); br_sa.append(slo); br_sb.append(shi)
                        br_la.append(llo); br_lb.append(lhi); br_ref.append(max(llo, lhi))
                        br_how.append("sign change (refined cell)")
    for k in ks:
        br_lo.append(grid[k]); br_hi.append(grid[k + 1]); br_sa.append(sgn[k]); br_sb.append(sgn[k + 1])
        br_la.append(ld[k]); br_lb.append(ld[k + 1]); br_ref.append(max(ld[k], ld[k + 1])); br_how.append("sign change")
    if br_lo:
        a0, b0 = np.array(br_lo), np.array(br_hi)
        r, its, r_ld = ev.kernel.brackets(a0, b0, np.array(br_sa), np.array(br_sb), np.array(br_la),
                                          np.array(br_lb), xtol, with_ld=True)
        if np.any(its < 0):
            bad = [(float(x), float(y)) for x, y, k in zip(a0, b0, its) if k < 0]
            raise RuntimeError(f"natural_frequencies: Brent did not converge in the brackets {bad} Hz")
        probes = [order.probes(float(x)) for x in r]
        if not any(probes) and not np.any(np.isnan(r_ld)):
            t_ld = r_ld                 # log|det| at each root from Brent's last evaluation: no call
        else:
            tp = np.array([v for x, pr in zip(r.tolist(), probes) for v in (x, *pr)])
            _, t_ld, _, _ = ev.full(tp, flag=True)
        j = 0
        for m in range(r.size):
            cnt = 1 + len(probes[m])
            lg = t_ld[j:j + cnt]
            j += cnt
            x = float(r[m])
            if _is_root_ld(lg[0], br_la[m], br_lb[m], sign_change=True):
                x, mult = order.multiplicity(x, 1, lg[1:], a0[m], b0[m], xtol)
                roots.append(Root(x, mult, br_how[m]))
            else:
                poles.append(x)
    return roots, poles, (sgn, had, sig, ld)


def _exact_zero(ev, x: float, step: float, xtol: float, order: "_OrderTest | None" = None) -> Root:
    """The root at a grid point x [Hz] where det is exactly 0, with its multiplicity
    (review-mstmm: it was listed once, a double root there lost a mode): the parity of det
    across it, then the order of the zero (``order``: the compiled route) or the singular
    values against points half a grid ``step`` away."""
    a, b = (x - 0.5 * step if x - 0.5 * step > 0 else 0.5 * x), x + 0.5 * step
    h = PARITY_STEP * max(x, step)
    g = ev.full(np.array([x - h, x + h]), flag=True)[0]
    parity = 1 if g[0] * g[1] < 0 else 2
    if order is not None:
        r, mult = order.multiplicity(x, parity, ev.full(np.array(order.probes(x)), flag=True)[1], a, b, xtol)
    else:
        s = ev.full(np.array([a, b, x]))[3]
        r, mult = _multiplicity(ev, x, s[0], s[1], parity, a, b, xtol, s_r=s[2])
    return Root(x, mult, "exact zero")


def _zoom_cells(ev, a, b, sa, sb, la, lb, xtol: float):
    """Zoom on the minimum of log|det| in the cells [a, b] (arrays, no sign change between
    their ends), all together: ZOOM_POINTS interior points per step; the cell shrinks to
    the neighbours of the lowest point. A cell whose points show sign changes is split:
    its sign-change brackets are returned instead of a minimum. A zoom whose lowest
    log|det| gains at most _STALL in _STALL_STEPS steps in a row is a minimum that is no
    root (a root's log|det| dives by ~log((ZOOM_POINTS + 1) / 2) per step, more for a
    multiple one): it stops there (the root test rejects it).

    Returns (minimum per cell (array), dict cell index -> list of brackets
    (x0, x1, sign0, sign1, log|det|0, log|det|1))."""
    a, b = a.astype(float).copy(), b.astype(float).copy()
    va, vb = np.asarray(la, float).copy(), np.asarray(lb, float).copy()
    nz = a.size
    best_x = 0.5 * (a + b)
    best_y = np.full(nz, np.inf)
    stall = np.zeros(nz, int)
    live = np.ones(nz, bool)
    split: dict[int, list] = {}
    frac = np.arange(1, ZOOM_POINTS + 1) / (ZOOM_POINTS + 1)
    eps4 = 4 * np.finfo(float).eps
    for _ in range(_MAX_STEPS):
        w = b - a
        live &= w > np.maximum(xtol * b, eps4 * b)
        if not np.any(live):
            return best_x, split
        i = np.nonzero(live)[0]
        p = a[i][:, None] + w[i][:, None] * frac[None, :]
        g, lg, _, _ = ev.full(p.ravel(), flag=True)
        g, lg = g.reshape(p.shape), lg.reshape(p.shape)
        for m, z in enumerate(i):
            row_g = np.concatenate([[sa[z]], g[m], [sb[z]]])
            if np.any(np.isnan(row_g)) or np.any(row_g == 0):
                # a trial point on a pole or an exact zero: the minimum is there
                q = int(np.argmax(np.isnan(g[m]) | (g[m] == 0)))
                best_x[z] = p[m, q]
                live[z] = False
                continue
            ch = np.nonzero(row_g[:-1] * row_g[1:] < 0)[0]
            if ch.size:
                X = np.concatenate([[a[z]], p[m], [b[z]]])
                L = np.concatenate([[va[z]], lg[m], [vb[z]]])
                split[int(z)] = [(X[c], X[c + 1], row_g[c], row_g[c + 1], L[c], L[c + 1]) for c in ch]
                live[z] = False
                continue
            X = np.concatenate([[a[z]], p[m], [b[z]]])
            Y = np.concatenate([[va[z]], lg[m], [vb[z]]])
            q = int(np.argmin(Y))
            lo, hi = max(q - 1, 0), min(q + 1, X.size - 1)
            # the gain on the previous step's lowest point, not on the lowest ever: a point
            # that fell close to a root by chance must not stop the zoom while the cell
            # around the root is still wide (it stopped 7e-6 off a double root on a coarse grid)
            gain = best_y[z] - Y[q] if np.isfinite(best_y[z]) else np.inf
            stall[z] = stall[z] + 1 if gain <= _STALL else 0
            best_y[z] = Y[q]
            best_x[z] = X[q]
            a[z], b[z], va[z], vb[z] = X[lo], X[hi], Y[lo], Y[hi]
            sa[z], sb[z] = row_g[lo], row_g[hi]
            if stall[z] >= _STALL_STEPS:
                live[z] = False
    raise RuntimeError(f"natural_frequencies: the zoom did not converge in {_MAX_STEPS} steps")


def _scan(ev: _Evaluator, grid: np.ndarray, xtol: float):
    sgn, ld, sig, s_all, had = ev.full(grid, hadamard=True)
    roots: list[Root] = []
    poles: list[float] = []
    n = grid.size
    if grid[0] == 0.0:
        # rigid-body modes: the reduced matrix at omega = 0 is singular with nullity = their
        # number (a free system: 6). det is a function of omega^2 and ~ omega^(2 nullity)
        # near 0, so the first cell is judged from a point just above 0.
        s0 = s_all[0]
        nullity = int(np.sum(s0 <= RIGID_NULL_TOL * s0[0])) if s0[0] > 0 else s0.size
        if nullity:
            roots.append(Root(0.0, nullity, "rigid-body modes (nullity at 0 Hz)"))
        h = RIGID_OFFSET * grid[1]
        s_h, ld_h, sig_h, sa_h, had_h = ev.full(np.array([h]), hadamard=True)
        sgn, ld, sig, s_all, had = (np.concatenate([a1, a[1:]]) for a1, a in
                                    ((s_h, sgn), (ld_h, ld), (sig_h, sig), (sa_h, s_all), (had_h, had)))
    change = sgn[:-1] * sgn[1:] < 0
    # exact zeros on the grid
    for k in np.nonzero(sgn == 0)[0]:
        roots.append(_exact_zero(ev, float(grid[k]), float(np.max(np.diff(grid))), xtol))
    for k in np.nonzero(change)[0]:
        r = _brent(ev, grid[k], grid[k + 1], ld[k], xtol)
        if _is_root(ev, r, ld[k], ld[k + 1], sign_change=True):
            r, mult = _multiplicity(ev, r, s_all[k], s_all[k + 1], 1, grid[k], grid[k + 1], xtol)
            roots.append(Root(r, mult, "sign change"))
        else:
            poles.append(r)
    # Roots without a sign change across their cell (double roots, two roots in one cell):
    # local minima of sigma_min/sigma_max of the scaled matrix, and local minima of the true
    # log|det| (a k-fold root is a -inf dip k log|f - f*| whatever the column scaling; sigma
    # alone can miss it when the scaling divides the vanishing entry by itself).
    cand = []
    for k in range(1, n - 1):
        if change[k - 1] or change[k] or sgn[k] == 0:
            continue
        if sig[k] < sig[k - 1] and sig[k] <= sig[k + 1]:
            cand.append((k, 2))
        if ld[k] < ld[k - 1] and ld[k] <= ld[k + 1]:
            cand.append((k, 1))
    done: list[float] = []
    for k, which in cand:
        a, b = grid[k - 1], grid[k + 1]
        r = float(_golden(ev.sigma, a, b, xtol * b, ev, which))
        if any(abs(r - d) <= 1e3 * xtol * max(r, 1.0) for d in done):
            continue
        if not _is_root(ev, r, ld[k - 1], ld[k + 1]):
            continue
        done.append(r)
        h = PARITY_STEP * max(r, b - a)
        sl, sr = ev.sign(r - h), ev.sign(r + h)
        if sl == sr:
            r, mult = _multiplicity(ev, r, s_all[k - 1], s_all[k + 1], 2, a, b, xtol)
            roots.append(Root(r, mult, "singular-value minimum"))
            continue
        # det changes sign at r: a simple root, and another one in the bracket
        roots.append(Root(r, 1, "singular-value minimum"))
        sa, sb = sgn[k - 1], sgn[k + 1]
        for lo, hi, slo, shi in ((a, r - h, sa, sl), (r + h, b, sr, sb)):
            if slo * shi < 0:
                r2 = _brent(ev, lo, hi, ev.logdet(lo), xtol)
                if _is_root(ev, r2, ev.logdet(lo), ev.logdet(hi), sign_change=True):
                    roots.append(Root(r2, 1, "sign change (refined cell)"))
                else:
                    poles.append(r2)
    return roots, poles, (sgn, had, sig, ld)


def _scan_batched(ev: _Evaluator, grid: np.ndarray, xtol: float):
    """As :func:`_scan` (same candidates, same root tests), with every refinement batched:
    all sign-change brackets and all minimum candidates advance together, one vectorised
    evaluation per iteration, the root tests and follow-up brackets included (see
    :func:`_refine_all`)."""
    rigid = grid[0] == 0.0
    pts = np.concatenate([grid, [RIGID_OFFSET * grid[1]]]) if rigid else grid
    sgn, ld, sig, s_all, had = ev.full(pts, hadamard=True)
    roots: list[Root] = []
    poles: list[float] = []
    n = grid.size
    if rigid:
        s0 = s_all[0]
        nullity = int(np.sum(s0 <= RIGID_NULL_TOL * s0[0])) if s0[0] > 0 else s0.size
        if nullity:
            roots.append(Root(0.0, nullity, "rigid-body modes (nullity at 0 Hz)"))
        sgn, ld, sig, s_all, had = (np.concatenate([a[-1:], a[1:-1]]) for a in (sgn, ld, sig, s_all, had))
    change = sgn[:-1] * sgn[1:] < 0
    for k in np.nonzero(sgn == 0)[0]:
        roots.append(_exact_zero(ev, float(grid[k]), float(np.max(np.diff(grid))), xtol))
    ks = np.nonzero(change)[0]
    # candidates without a sign change across their cell (as in _scan)
    inner = np.arange(1, n - 1)
    quiet = ~(change[inner - 1] | change[inner] | (sgn[inner] == 0))
    c_sig = quiet & (sig[inner] < sig[inner - 1]) & (sig[inner] <= sig[inner + 1])
    c_ld = quiet & (ld[inner] < ld[inner - 1]) & (ld[inner] <= ld[inner + 1])
    cand = []
    for j in range(inner.size):
        if c_sig[j]:
            cand.append((int(inner[j]), 2))
        if c_ld[j]:
            cand.append((int(inner[j]), 1))
    # refine the sign changes and zoom on the candidates in the same evaluations; each
    # finished task queues its root test, each passed candidate test its sub-brackets
    hs: dict[int, float] = {}
    tst: dict = {}

    seen: dict[int, list] = {}          # candidate -> [(x, sign, log|det|)] sampled by its zoom
    spec: dict[int, list] = {}          # candidate -> [(key, lo, hi)] brackets started early

    def on_done(kind, key, value):
        if kind == "zs":
            # a zoom step sampled signs: two sign changes in the cell (a simple root at the
            # minimum and another one) start the other root's bracket at once, alongside the
            # zoom, instead of after it (same bracket logic, fewer sequential evaluations)
            i = key[1]
            if i in spec:
                return None
            k = cand[i][0]
            pts = seen.setdefault(i, [(grid[k - 1], sgn[k - 1], ld[k - 1]), (grid[k + 1], sgn[k + 1], ld[k + 1])])
            pts += [(float(x), float(g), float(l)) for x, g, l in zip(*value) if np.isfinite(g)]
            pts.sort()
            ch = [j for j in range(len(pts) - 1) if pts[j][1] * pts[j + 1][1] < 0]
            if len(ch) < 2:
                return None
            spec[i] = []
            new = []
            for j in ch:
                (x0, g0, l0), (x1, g1, l1) = pts[j], pts[j + 1]
                kk = ("spec", i, j)
                spec[i].append((kk, x0, x1))
                new.append(("b", kk, (x0, x1, g0, g1, l0, l1)))
            return new
        if kind == "b":
            return [("t", ("tb",) + key, [value], [key[0] == "grid"])]
        if kind == "z":
            i = key[1]
            za, zb = zm[i][0], zm[i][1]
            hs[i] = PARITY_STEP * max(value, zb - za)
            return [("t", ("tz", i), [value, value - hs[i], value + hs[i]], [True, False, False])]
        tst[key] = value
        if key[0] != "tz":
            return None
        i = key[1]
        k = cand[i][0]
        sg, lg = value[0], value[1]
        if not _is_root_ld(lg[0], ld[k - 1], ld[k + 1]) or sg[1] == sg[2]:
            return None
        r, h = r_zm[i], hs[i]
        new = []
        for side, (lo, hi, slo, shi, llo, lhi) in enumerate(
                ((grid[k - 1], r - h, sgn[k - 1], sg[1], ld[k - 1], lg[1]),
                 (r + h, grid[k + 1], sg[2], sgn[k + 1], lg[2], ld[k + 1]))):
            if slo * shi < 0 and not any(lo <= x0 and x1 <= hi for _, x0, x1 in spec.get(i, ())):
                new.append(("b", ("sub", i, side), (lo, hi, slo, shi, llo, lhi)))
        return new

    br = {("grid", int(k)): (grid[k], grid[k + 1], sgn[k], sgn[k + 1], ld[k], ld[k + 1]) for k in ks}
    zm = [(grid[k - 1], grid[k + 1], which, (None, ld, sig)[which][k - 1], (None, ld, sig)[which][k + 1])
          for k, which in cand]
    r_zm: dict[int, float] = {}

    def on_done_z(kind, key, value):
        if kind == "z":
            r_zm[key[1]] = value
        return on_done(kind, key, value)

    r_b, _ = _refine_all(ev, br, {("cand", i): z for i, z in enumerate(zm)}, xtol, on_done_z)
    for k in ks:
        r = r_b[("grid", int(k))]
        _, t_ld, _, t_s = tst[("tb", "grid", int(k))]
        if _is_root_ld(t_ld[0], ld[k], ld[k + 1], sign_change=True):
            r, mult = _multiplicity(ev, r, s_all[k], s_all[k + 1], 1, grid[k], grid[k + 1], xtol, s_r=t_s[0])
            roots.append(Root(r, mult, "sign change"))
        else:
            poles.append(r)
    done: list[float] = []
    for i, (k, which) in enumerate(cand):
        a, b = grid[k - 1], grid[k + 1]
        r = r_zm[i]
        if any(abs(r - d) <= 1e3 * xtol * max(r, 1.0) for d in done):
            continue
        t_sgn, t_ld, _, t_s = tst[("tz", i)]
        if not _is_root_ld(t_ld[0], ld[k - 1], ld[k + 1]):
            continue
        done.append(r)
        if t_sgn[1] == t_sgn[2]:
            r, mult = _multiplicity(ev, r, s_all[k - 1], s_all[k + 1], 2, a, b, xtol, s_r=t_s[0])
            roots.append(Root(r, mult, "singular-value minimum"))
            continue
        # det changes sign at r: a simple root, and another one in the bracket
        roots.append(Root(r, 1, "singular-value minimum"))
        for side in (0, 1):
            lo, hi = (a, r - hs[i]) if side == 0 else (r + hs[i], b)
            slo, shi = (sgn[k - 1], t_sgn[1]) if side == 0 else (t_sgn[2], sgn[k + 1])
            if not slo * shi < 0:
                continue
            early = [kk for kk, x0, x1 in spec.get(i, ()) if lo <= x0 and x1 <= hi]
            key = early[0] if early else ("sub", i, side)
            if key in r_b:
                r2 = r_b[key]
                llo = ld[k - 1] if side == 0 else tst[("tz", i)][1][2]
                lhi = tst[("tz", i)][1][1] if side == 0 else ld[k + 1]
                l2 = tst[("tb",) + key][1][0]
                if _is_root_ld(l2, llo, lhi, sign_change=True):
                    roots.append(Root(r2, 1, "sign change (refined cell)"))
                else:
                    poles.append(r2)
    return roots, poles, (sgn, had, sig, ld)


#: trial points of one bracketing step, relative to the bracket width, on either side of
#: the secant estimate (with the midpoint: the bracket at least halves every step)
_SECANT_SPREAD = (1e-2, 1e-5)
#: the bracket is also cut into this many equal sections (it shrinks at least that much)
_SECTIONS = 5
#: after a step that shrank a bracket by this factor, the next step only brackets the secant point
_FAST_SHRINK = 10.0
#: the same for the vertices fitted in a zoom on a minimum candidate
_VERTEX_SPREAD = (1e-2, 1e-5)
#: a zoom whose lowest value gains at most _STALL (relative for sigma, absolute for
#: log|det|) in _STALL_STEPS steps in a row stops there (sigma only if above _FLOOR_SIGMA)
_STALL = 1e-4
_STALL_STEPS = 3
_FLOOR_SIGMA = 1e-10
_MAX_STEPS = 200


def _refine_all(ev: _Evaluator, brackets, zooms, xtol: float, on_done=None):
    """Refine sign-change brackets and zoom on minimum candidates, all together.

    ``brackets``, ``zooms``: dicts key -> task (below). ``on_done(kind, key, value)`` is
    called when a bracket ("b") or zoom ("z") has converged (value: the point) and when a
    test ("t") has been evaluated (value: (sign, log|det|, sigma ratio, singular values)
    at its points); it returns new tasks, ("b", key, bracket) or ("t", key, points,
    svd_mask), which join the next evaluation: the root tests and the follow-up brackets
    of every task share the evaluations of the others instead of waiting for them.

    ``brackets``: (a, b, sign_a, sign_b, log|det|_a, log|det|_b) with a sign change; each
    step evaluates the points cutting the bracket into _SECTIONS, the secant (regula falsi)
    point and points at _SECANT_SPREAD widths beside it, and keeps the sub-bracket of the
    sign change nearest the secant point: the bracket shrinks _SECTIONS x at least, and
    near a simple root (det smooth and nearly linear) by ~1e5 per step; once a step has
    shrunk it _FAST_SHRINK x, only the secant point and two points beside it (at twice the
    last change of the secant point) are evaluated. Stops at width <= xtol * b (as brentq's
    xtol) or when the bracket cannot shrink in floating point. An end at an exact zero of
    det is returned.
    ``zooms``: (a, b, which, value_a, value_b): the minimum of ``ev.full(x)[which]`` (2: sigma
    ratio, 1: true log|det|) zoomed: every step evaluates the quartiles, the vertex of a
    V fitted through the three lowest points (a vanishing singular value is V-shaped; for
    log|det|, exp(log|det| / 2) is V-shaped at a double root) and points at
    _SECANT_SPREAD widths beside it, and keeps the neighbours of the lowest point (the
    function is unimodal in the bracket): the bracket halves at least.
    Returns (dict key -> root of each bracket, dict key -> minimum of each zoom). A bracket
    or zoom that does not finish in _MAX_STEPS steps raises RuntimeError.
    """
    B: list[list] = []
    Z: list[dict] = []
    kb: list = []
    kz: list = []
    r_b: list[float | None] = []
    prev: list[tuple[float, float] | None] = []     # (secant point, last shrink factor)
    r_z: list[float | None] = []
    tests: list[tuple] = []

    def add(tasks) -> None:
        for t in tasks or ():
            if t[0] == "b":
                B.append(list(t[2]))
                kb.append(t[1])
                r_b.append(None)
                prev.append(None)
            else:
                tests.append(t[1:])

    def finish(kind: str, i: int, r: float) -> None:
        if kind == "b":
            r_b[i] = r
            if on_done is not None:
                add(on_done("b", kb[i], r))
        else:
            r_z[i] = r
            if on_done is not None:
                add(on_done("z", kz[i], r))

    add(("b", k, v) for k, v in brackets.items())
    for k, (za, zb, w, va, vb) in zooms.items():
        Z.append(dict(a=za, b=zb, which=w, va=va, vb=vb, best=None, vertex=[], best_y=np.inf, stall=0))
        kz.append(k)
        r_z.append(None)
    for _ in range(_MAX_STEPS):
        pts, own = [], []
        for i in range(len(B)):
            if r_b[i] is not None:
                continue
            a, b, sa, sb, la, lb = B[i]
            w = b - a
            if w <= xtol * b or w <= 4 * np.finfo(float).eps * b:
                finish("b", i, _secant(a, b, sa, sb, la, lb))
                continue
            xs = _secant(a, b, sa, sb, la, lb)
            if prev[i] is not None and prev[i][1] >= _FAST_SHRINK:
                # the secant point converges (the last step shrank the bracket >= 10x): its
                # error is below the change of the secant point; three points bracket it
                e = max(2.0 * abs(xs - prev[i][0]), 4 * np.finfo(float).eps * b, 0.25 * xtol * b)
                p = [xs - e, xs, xs + e]
            else:
                p = [a + j * w / _SECTIONS for j in range(1, _SECTIONS)] + [xs] + \
                    [xs + d * w * e for e in _SECANT_SPREAD for d in (-1.0, 1.0)]
            p = np.unique(np.clip(p, a, b))
            p = p[(p > a) & (p < b)]
            if p.size == 0:
                finish("b", i, xs)
                continue
            pts.append(p)
            own.append(("b", i, p))
        for i, z in enumerate(Z):
            if r_z[i] is not None:
                continue
            a, b = z["a"], z["b"]
            w = b - a
            if w <= xtol * b or w <= 4 * np.finfo(float).eps * b:
                finish("z", i, z["best"] if z["best"] is not None else 0.5 * (a + b))
                continue
            p = [a + 0.25 * w, a + 0.5 * w, a + 0.75 * w]
            for xv in z["vertex"]:
                p += [xv] + [xv + d * w * e for e in _VERTEX_SPREAD for d in (-1.0, 1.0)]
            p = np.unique(np.clip(p, a, b))
            p = p[(p > a) & (p < b)]
            if p.size == 0:
                finish("z", i, 0.5 * (a + b))
                continue
            pts.append(p)
            own.append(("z", i, p))
        masks = [np.full(p.size, kind == "z" and Z[i]["which"] == 2) for kind, i, p in own]
        for key, tp, tm in tests:
            tp = np.asarray(tp, float)
            pts.append(tp)
            own.append(("t", key, tp))
            masks.append(np.asarray(tm, bool))
        tests.clear()
        if not pts:
            return ({k: float(r) for k, r in zip(kb, r_b)}, {k: float(r) for k, r in zip(kz, r_z)})
        x = np.concatenate(pts)
        need = np.concatenate(masks)
        v_sgn, v_ld, v_sig, v_s = ev.full(x, svd=need, flag=True)
        j = 0
        for kind, i, p in own:
            m = p.size
            sg, lg, sgm = v_sgn[j:j + m], v_ld[j:j + m], v_sig[j:j + m]
            j += m
            if kind == "t":
                add(on_done("t", i, (sg, lg, sgm, v_s[j - m:j])))
                continue
            if kind == "z":
                z = Z[i]
                if on_done is not None:
                    add(on_done("zs", kz[i], (p, sg, lg)))
                xa = np.concatenate([[z["a"]], p, [z["b"]]])
                ya = np.concatenate([[z["va"]], sgm if z["which"] == 2 else lg, [z["vb"]]])
                q = int(np.argmin(ya))
                lo, hi = max(q - 1, 0), min(q + 1, xa.size - 1)
                vert = []
                if 0 < q < xa.size - 1:
                    x3, y3 = xa[q - 1:q + 2], ya[q - 1:q + 2]
                    # vertices of the shapes the minimum can have: a V (a vanishing singular
                    # value; exp(log|det|) at a simple, exp(log|det| / 2) at a double root)
                    # and a parabola (a smooth minimum that is no root)
                    scales = [y3] if z["which"] == 2 else [np.exp(y3 - y3.max()), np.exp(0.5 * (y3 - y3.max()))]
                    vert = [v for v in [_vfit(x3, y) for y in scales] + [_parabola(x3, y3)] if v is not None]
                Z[i] = dict(z, a=xa[lo], b=xa[hi], va=ya[lo], vb=ya[hi], best=float(xa[q]), vertex=vert)
                # a minimum that stops falling while the bracket halves (steps of _STALL
                # relative gain, _STALL_STEPS in a row) is a floor (a crossing of singular
                # values, a smooth minimum) well above 0: a root would make sigma vanish
                # (ratio ~1e-16) and log|det| dive; zooming further is noise
                if not np.isfinite(z["best_y"]):
                    gain = np.inf
                elif z["which"] == 1:
                    gain = z["best_y"] - ya[q]
                else:
                    gain = (z["best_y"] - ya[q]) / max(abs(z["best_y"]), 1e-300)
                stall = z["stall"] + 1 if gain <= _STALL else 0
                Z[i]["best_y"], Z[i]["stall"] = min(z["best_y"], float(ya[q])), stall
                floor = ya[q] > _FLOOR_SIGMA if z["which"] == 2 else True
                if stall >= _STALL_STEPS and floor:
                    finish("z", i, float(xa[q]))
                continue
            a, b, sa, sb, la, lb = B[i]
            if np.any(sg == 0):
                finish("b", i, float(p[np.nonzero(sg == 0)[0][0]]))
                continue
            if np.any(np.isnan(sg)):
                # a trial point on a pole of det (the matrix is infinite there): that is
                # where this sign change is; the root test rejects it
                finish("b", i, float(p[np.nonzero(np.isnan(sg))[0][0]]))
                continue
            xa = np.concatenate([[a], p, [b]])
            xsg = np.concatenate([[sa], sg, [sb]])
            xl = np.concatenate([[la], lg, [lb]])
            ch = np.nonzero(xsg[:-1] * xsg[1:] < 0)[0]
            xs = _secant(a, b, sa, sb, la, lb)
            c = ch[int(np.argmin(np.abs(0.5 * (xa[ch] + xa[ch + 1]) - xs)))]
            B[i] = [xa[c], xa[c + 1], xsg[c], xsg[c + 1], xl[c], xl[c + 1]]
            prev[i] = (xs, (b - a) / max(xa[c + 1] - xa[c], 1e-300))
    raise RuntimeError(f"natural_frequencies: the batched refinement did not converge in {_MAX_STEPS} steps "
                       f"(brackets {[tuple(b[:2]) for b, r in zip(B, r_b) if r is None]}, "
                       f"zooms {[tuple(z[:2]) for z, r in zip(Z, r_z) if r is None]})")


def _vfit(x: np.ndarray, y: np.ndarray) -> float | None:
    """Vertex of y = c |x - x*| through three points with the middle one lowest, or None."""
    if x.size != 3 or not np.all(np.isfinite(y)):
        return None
    (x0, x1, x2), (y0, y1, y2) = x, y
    out = []
    if x1 > x0 and y0 > y1:              # root right of x1, x0 and x1 on the left branch
        c = (y0 - y1) / (x1 - x0)
        xs = x1 + y1 / c
        if x1 <= xs <= x2:
            out.append(xs)
    if x2 > x1 and y2 > y1:              # root left of x1
        c = (y2 - y1) / (x2 - x1)
        xs = x1 - y1 / c
        if x0 <= xs <= x1:
            out.append(xs)
    return float(min(out, key=lambda t: abs(t - x1))) if out else None


def _parabola(x: np.ndarray, y: np.ndarray) -> float | None:
    """Vertex of the parabola through three points (middle one lowest), or None."""
    if not np.all(np.isfinite(y)):
        return None
    (x0, x1, x2), (y0, y1, y2) = x, y
    den = (x1 - x0) * (y1 - y2) - (x1 - x2) * (y1 - y0)
    if den == 0:
        return None
    xs = x1 - 0.5 * ((x1 - x0) ** 2 * (y1 - y2) - (x1 - x2) ** 2 * (y1 - y0)) / den
    return float(xs) if x0 <= xs <= x2 else None


def _secant(a: float, b: float, sa: float, sb: float, la: float, lb: float) -> float:
    """Regula-falsi point of a sign-change bracket from the signs and log|det| of its ends."""
    ref = max(la, lb)
    fa = sa * math.exp(max(la - ref, -700.0))
    fb = sb * math.exp(max(lb - ref, -700.0))
    if fb == fa:
        return 0.5 * (a + b)
    x = a - fa * (b - a) / (fb - fa)
    return float(min(max(x, a), b))


def _is_root_ld(ld: float, ld_a: float, ld_b: float, sign_change: bool = False) -> bool:
    """:func:`_is_root` from an already evaluated log|det| at the candidate."""
    ref = max(ld_a, ld_b) if sign_change else min(ld_a, ld_b)
    return bool(ld == -np.inf or ld < ref + math.log(ROOT_DROP))


def _brent(ev: _Evaluator, a: float, b: float, ref: float, xtol: float) -> float:
    """Refine a sign change of det in [a, b]. An end where det is at noise level (it sits on
    the root) may show another sign when evaluated alone: that end is returned (the caller
    tests it as any candidate). A failure of brentq is reported, never returned."""
    fa, fb = ev.fn_det(a, ref), ev.fn_det(b, ref)
    if fa == 0.0 or fb == 0.0 or fa * fb > 0:
        return float(a if abs(fa) <= abs(fb) else b)
    try:
        r, info = optimize.brentq(ev.fn_det, a, b, args=(ref,), xtol=xtol * b,
                                  rtol=4 * np.finfo(float).eps, maxiter=300, full_output=True,
                                  disp=False)
    except ValueError as exc:
        raise RuntimeError(f"natural_frequencies: refining the sign change of det in "
                           f"[{a:.12g}, {b:.12g}] Hz failed ({exc})") from exc
    if not info.converged:
        raise RuntimeError(f"natural_frequencies: Brent did not converge in [{a:.12g}, {b:.12g}] Hz "
                           f"({info.flag}, {info.iterations} iterations)")
    return float(r)


def _is_root(ev: _Evaluator, r: float, ld_a: float, ld_b: float, sign_change: bool = False) -> bool:
    """|det| at r far below |det| at the bracket ends. For a sign-change bracket the only
    alternative to a root is a pole (|det| -> inf), so there r need only lie far below the
    larger end: a bracket end that sits on the root itself (a root on a grid point or band
    edge) has a tiny |det| and must not turn the root into a "pole"."""
    ld = ev.logdet(r)
    ref = max(ld_a, ld_b) if sign_change else min(ld_a, ld_b)
    return ld == -np.inf or ld < ref + math.log(ROOT_DROP)


def _count_drops(s_r: np.ndarray, s_a: np.ndarray, s_b: np.ndarray, factor: float) -> int:
    """How many of the smallest singular values at r lie below ``factor`` times their bracket-end values."""
    ref = np.minimum(s_a, s_b)
    k = 0
    for j in range(s_r.size - 1, -1, -1):
        if s_r[j] < factor * ref[j]:
            k += 1
        else:
            break
    return k


#: a root within this fraction of its bracket width from an end lies on that end (_multiplicity)
_END_NEAR = 1e-3


def _multiplicity(ev, r, s_a, s_b, parity, a, b, xtol, s_r=None):
    """(polished root, multiplicity): the number of singular values vanishing at r, with the
    parity of the sign test (1 odd, 2 even). A multiple root bracketed by a sign change
    (triple root) is polished by minimising sigma_min, which is V-shaped there.
    ``s_r``: the singular values at r if already evaluated."""
    if s_r is None:
        s_r = ev.full(np.array([r]))[3][0]
    # a bracket end on the root itself (a root on a grid point or a band edge) has the
    # root's vanishing singular values, against which none drops: that end's reference is
    # taken half a cell away from r instead (review-mstmm: a triple root on a grid point
    # was listed once)
    w_ab = b - a
    near_a, near_b = r - a <= _END_NEAR * w_ab, b - r <= _END_NEAR * w_ab
    if w_ab > 0 and (near_a or near_b):
        pa = r - 0.5 * w_ab if near_a and r - 0.5 * w_ab > 0 else a
        pb = r + 0.5 * w_ab if near_b else b
        s_ref = ev.full(np.array([pa, pb]))[3]
        s_a = s_ref[0] if pa != a else s_a
        s_b = s_ref[1] if pb != b else s_b
    if _count_drops(s_r, s_a, s_b, NULL_DROP_LOOSE) > parity:
        w = min(1e-4 * r, b - a)
        r2 = _golden(ev.sigma, max(a, r - w), min(b, r + w), xtol * r, ev)
        s2 = ev.full(np.array([r2]))[3][0]
        if s2[-1] <= s_r[-1]:
            r, s_r = r2, s2
    k = _count_drops(s_r, s_a, s_b, NULL_DROP)
    if k <= parity:
        return float(r), parity
    return float(r), k if (k - parity) % 2 == 0 else k + 1


def _golden(fun: Callable[[float], float], a: float, b: float, tol: float, ev=None,
            which: int = 2) -> float:
    """Minimum of a unimodal (here V-shaped) function on [a, b] to ``tol``.

    With ``ev`` (an evaluator) the bracket is zoomed with one vectorised evaluation of
    11 points per step (shrink 5x) of ``ev.full(x)[which]`` (2: sigma_min/sigma_max,
    1: true log|det|); otherwise golden-section search of ``fun``.
    """
    if ev is not None:
        for _ in range(60):
            if b - a <= tol:
                break
            x = np.linspace(a, b, 11)
            y = ev.full(x)[which]
            i = int(np.argmin(y))
            a, b = x[max(i - 1, 0)], x[min(i + 1, 10)]
        return 0.5 * (a + b)
    g = (math.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = fun(c), fun(d)
    for _ in range(200):
        if b - a <= tol:
            break
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = fun(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = fun(d)
    return 0.5 * (a + b)


def _merge(roots: list[Root], xtol: float, counter=None) -> list[Root]:
    """The roots sorted, those within 1e3 xtol of each other (relative) taken as one (the same
    root found by two searches: the higher multiplicity stands). With the Wittrick-Williams
    ``counter``, such a cluster gets the multiplicity the count gives across it instead: two
    distinct modes closer than that tolerance (a split of 1e-11) are not lost. The count's
    window reaches 1e3 xtol beyond the cluster but not past half-way to the neighbouring
    roots (review2: a root 1.5 tolerances beside a cluster was counted in the cluster's
    multiplicity and kept as well: 4 modes for 3)."""
    roots = sorted(roots, key=lambda r: r.frequency)
    out: list[Root] = []
    ext: list[list[float]] = []                           # each kept root's [lowest, highest] merged
    merged: set[int] = set()
    for r in roots:
        if out and abs(r.frequency - out[-1].frequency) <= 1e3 * xtol * max(r.frequency, 1.0):
            merged.add(len(out) - 1)
            ext[-1][1] = r.frequency
            if r.multiplicity > out[-1].multiplicity:
                out[-1] = r
            continue
        out.append(r)
        ext.append([r.frequency, r.frequency])
    if counter is not None and merged:
        for i in sorted(merged):
            a, b = ext[i]
            d = 1e3 * xtol * max(b, 1.0)
            lo = max(a - d, 0.0 if i == 0 else 0.5 * (ext[i - 1][1] + a))
            hi = b + d if i == len(out) - 1 else min(b + d, 0.5 * (b + ext[i + 1][0]))
            _, js = counter.counts_near(np.array([lo, hi]))
            if np.all(js >= 0) and js[1] - js[0] > out[i].multiplicity:
                out[i] = Root(out[i].frequency, int(js[1] - js[0]),
                              f"{out[i].how}; multiplicity from the Wittrick-Williams count")
    return out
