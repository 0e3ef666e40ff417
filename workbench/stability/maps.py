"""Stability maps: the number of characteristic roots with Re >= 0 over a plane of two
parameters (gains K0, K1; stiffnesses; feedback coefficients k1, k2).

The count comes from the Routh first column, compiled once into a ``casadi.Function``
and evaluated over the whole grid by a compiled kernel (no Python loop per point): a map
over two axes goes through :func:`workbench.symbolic.evaluate.grid_eval` (SIMD and
OpenMP, the grid never built, one int8 per point: the count, or -1 where it is not
proven), other point sets through ``map_eval`` (``Function.map``). Beside
each entry the function propagates a first-order rounding-error bound; where a sign is
not certain (a point on or next to a boundary, a zero in the first column) the count
falls back to the exact count of the polynomial at that point (integer Sturm sequences,
:mod:`workbench.stability.sturm`). Points whose coefficients are NaN or infinite, or all
zero, get no count: they are flagged in ``StabilityMap.invalid`` and counted apart.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..memo import BoundedCache
from ..plotting import axis_label, engineering_ticks

from ..symbolic.evaluate import grid_eval, map_eval
from .routh import routh_sign_changes_sx
from .scaled_charpoly import ReducedPoly, check_grid_size, parse_axis, reduce_charpoly
from .sturm import exact_unstable_count

__all__ = ["stability_map", "StabilityMap", "unstable_count_function", "evaluate_counts", "grid_counts",
           "INVALID"]

#: value of ``StabilityMap.unstable`` at an invalid point (never 0, the "stable" count)
INVALID = -1
# count Functions by the serialized scaled polynomial: a second map of the same model
# reuses the Function object, and with it the compiled kernel found by its key
_COUNT_FUNCTIONS = BoundedCache(64)
_CODE_FUNCTIONS = BoundedCache(64)
#: peak bytes per grid point of a map evaluation (grids, flat copies, outputs, counts)
_MAP_BYTES_PER_POINT = 80

@dataclass
class StabilityMap:
    """Result of :func:`stability_map`.

    Attributes
    ----------
    x, y
        Grid values of the two parameters (1-D arrays).
    unstable
        int array, shape (len(y), len(x)): roots with Re >= 0 at each point; ``INVALID``
        (-1) where the polynomial is undefined (see ``invalid``).
    x_name, y_name
        The parameters on the axes.
    nominal
        (x, y) of the nominal parameter values.
    fixed
        Values of every other parameter.
    fallback_points
        How many points were counted exactly (the float Routh signs were not proven there).
    invalid
        bool array like ``unstable``: True where a coefficient is NaN or infinite, or every
        coefficient is zero; such points have no verdict.
    invalid_reason
        Why the flagged points have no verdict, in the words of the plot's legend (a delayed
        model's map: the crossing analysis did not decide).
    x_unit, y_unit
        The parameters' units.
    model
        The model mapped (for :meth:`boundaries`).
    """

    x: np.ndarray
    y: np.ndarray
    unstable: np.ndarray
    x_name: str
    y_name: str
    nominal: tuple[float, float]
    fixed: dict[str, float]
    fallback_points: int
    invalid: np.ndarray | None = None
    x_unit: str = ""
    y_unit: str = ""
    model: object = field(default=None, repr=False)
    invalid_reason: str = "NaN/inf or zero polynomial"
    _boundaries: list | None = field(default=None, repr=False)

    def __post_init__(self):
        if self.invalid is None:
            self.invalid = np.zeros(self.unstable.shape, bool)

    @property
    def stable(self) -> np.ndarray:
        """Boolean array: True where every root has Re < 0 (False at invalid points)."""
        return (self.unstable == 0) & ~self.invalid

    @property
    def invalid_points(self) -> int:
        """Number of points without a verdict (see ``invalid_reason``)."""
        return int(np.count_nonzero(self.invalid))

    @property
    def stable_fraction(self) -> float:
        """Fraction of all grid points that are stable (invalid points count as not stable)."""
        return float(np.mean(self.stable))

    def boundaries(self):
        """The exact D-decomposition curves over this map's box (computed once).

        Returns
        -------
        list of BoundaryCurve
            As :func:`~workbench.stability.boundary.stability_boundary` gives them.
        """
        if self._boundaries is None:
            from .boundary import stability_boundary

            self._boundaries = stability_boundary(
                self.model, (self.x_name, self.x[0], self.x[-1]), (self.y_name, self.y[0], self.y[-1]),
                **{k: v for k, v in self.fixed.items() if k in self.model.params})
        return self._boundaries

    def plot(self, ax=None, boundaries: bool = True, nominal: bool = True, legend: bool = True):
        """Shade the regions by the number of unstable roots, overlay the exact boundary
        curves (real, complex, infinite) and mark the nominal point.

        Points without a verdict are grey, their legend entry "not decided" with
        ``invalid_reason``.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw (default: a new figure).
        boundaries : bool, optional
            Overlay the exact boundary curves (real, complex, infinite).
        nominal : bool, optional
            Mark the nominal point (when inside the box).
        legend : bool, optional
            Draw a legend.

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.
        """
        import matplotlib.pyplot as plt
        from matplotlib.colors import BoundaryNorm, ListedColormap

        if ax is None:
            _, ax = plt.subplots(figsize=(6.4, 4.8))
        valid = ~self.invalid
        top = int(self.unstable[valid].max()) if np.any(valid) else 0
        colors = ["#cfe8cf"] + [plt.cm.Reds(0.25 + 0.6 * k / max(top, 1)) for k in range(1, top + 1)]
        cmap = ListedColormap(colors)
        norm = BoundaryNorm(np.arange(-0.5, top + 1.5), cmap.N)
        # cells around the grid points; the outer cells reach 10 % beyond the grid, outside the
        # limits set below, so that limits widened later (room for a marker on the edge) show
        # the edge's verdict and no white strip
        xe, ye = _cell_edges(self.x), _cell_edges(self.y)
        mesh = ax.pcolormesh(xe, ye, np.ma.masked_where(self.invalid, self.unstable), cmap=cmap,
                             norm=norm, shading="flat")
        cbar = ax.figure.colorbar(mesh, ax=ax, ticks=range(top + 1))
        cbar.set_label("roots with Re ≥ 0")
        if np.any(self.invalid):
            ax.pcolormesh(xe, ye, np.ma.masked_where(valid, np.ones(self.unstable.shape)),
                          cmap=ListedColormap(["#9e9e9e"]), shading="flat")
            ax.plot([], [], marker="s", ms=9, ls="none", color="#9e9e9e",
                    label=f"not decided: {self.invalid_reason} ({self.invalid_points} points)")
        if boundaries:
            styles = {"real": ("tab:blue", "--", "real root (s = 0)"),
                      "complex": ("k", "-", "complex pair (s = ±jω)"),
                      "infinite": ("tab:purple", ":", "infinite root (a₀ = 0)")}
            seen = set()
            for c in self.boundaries():
                color, ls, lab = styles[c.kind]
                ax.plot(c.points[:, 0], c.points[:, 1], color=color, ls=ls, lw=1.6,
                        label=None if c.kind in seen else lab)
                seen.add(c.kind)
        if nominal:
            x0, y0 = self.nominal
            if self.x[0] <= x0 <= self.x[-1] and self.y[0] <= y0 <= self.y[-1]:
                ax.plot([x0], [y0], marker="*", ms=13, color="gold", mec="k", ls="none", label="nominal",
                        clip_on=False, zorder=6)
        ax.set_xlim(self.x[0], self.x[-1])
        ax.set_ylim(self.y[0], self.y[-1])
        ax.set_xlabel(axis_label(self.x_name, self.x_unit))
        ax.set_ylabel(axis_label(self.y_name, self.y_unit))
        engineering_ticks(ax)
        if legend and ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=8, framealpha=0.85)
        return ax


def _cell_edges(v: np.ndarray) -> np.ndarray:
    """Edges of the cells around the grid points ``v`` (midpoints between them), the outer
    two 10 % of the grid's span beyond its ends."""
    v = np.asarray(v, float)
    if len(v) < 2:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    span = v[-1] - v[0]
    return np.concatenate([[v[0] - 0.1 * span], (v[1:] + v[:-1]) / 2, [v[-1] + 0.1 * span]])


def unstable_count_function(rp: ReducedPoly) -> ca.Function:
    """The compiled count of roots with Re > 0 from the Routh first column of the scaled polynomial.

    Sign changes are summed in CasADi; the function is cached by the serialized polynomial.

    Parameters
    ----------
    rp : ReducedPoly
        The scaled characteristic polynomial in the free parameters.

    Returns
    -------
    casadi.Function
        (free parameters) -> (``n_unstable``, ``degenerate``): the count and a flag where the
        count is not proven (see :func:`~workbench.stability.routh.routh_sign_changes_sx`).
    """
    def make() -> ca.Function:
        changes, bad = routh_sign_changes_sx(rp.coeffs)
        return ca.Function("unstable_count", rp.syms, [changes, bad], rp.names, ["n_unstable", "degenerate"])

    return _COUNT_FUNCTIONS.get(ca.Function("c", rp.syms, [rp.coeffs]).serialize(), make)


def _count_code_function(rp: ReducedPoly) -> ca.Function:
    """(two free params) -> one code per point: the Routh count where every sign is proven,
    -1 where the point is degenerate (the same two quantities as
    :func:`unstable_count_function`, joined as ``changes - (changes + 1) * degenerate``:
    exact in floating point, the degenerate flag being 0 or 1)."""
    def make() -> ca.Function:
        changes, bad = routh_sign_changes_sx(rp.coeffs)
        return ca.Function("unstable_code", rp.syms, [changes - (changes + 1) * bad], rp.names, ["code"])

    return _CODE_FUNCTIONS.get(ca.Function("c", rp.syms, [rp.coeffs]).serialize(), make)


def grid_counts(rp: ReducedPoly, xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, int, np.ndarray]:
    """Unstable-root counts on the grid ``xs`` x ``ys`` of the two free parameters of ``rp``.

    ``[j, i]`` is at ``(xs[i], ys[j])``: as :func:`evaluate_counts` on the meshgrid but without
    building it: one compiled kernel gives the proven counts and marks the other points,
    which are counted exactly (or flagged invalid).

    Parameters
    ----------
    rp : ReducedPoly
        The scaled characteristic polynomial in the free parameters.
    xs, ys : ndarray
        The axes (1-D, real).

    Returns
    -------
    tuple
        ``(counts, number of points counted exactly, invalid mask)``, shape
        ``(len(ys), len(xs))``.

    Raises
    ------
    ValueError
        Not two free parameters, or axes that are not 1-D.
    TypeError
        Complex axes.
    """
    if len(rp.syms) != 2:
        raise ValueError(f"grid_counts: the polynomial must have two free parameters, got {len(rp.syms)}")
    if np.iscomplexobj(xs) or np.iscomplexobj(ys):
        raise TypeError("grid_counts: xs and ys must be real arrays, got complex values")
    xs = np.ascontiguousarray(xs, dtype=float)
    ys = np.ascontiguousarray(ys, dtype=float)
    # int8 holds every count (-1 .. degree) of polynomials below degree 127
    dtype = np.int8 if rp.degree < 127 else np.int32
    (code,) = grid_eval(_count_code_function(rp), xs, ys, dtypes=[dtype])
    count = code.astype(int)                    # contiguous, the dtype StabilityMap documents
    flat = count.reshape(-1)
    idx = np.flatnonzero(code < 0)              # on the int8 codes: an eighth of the memory
    invalid = np.zeros(flat.shape, bool)
    if idx.size:
        nx = xs.shape[0]
        _resolve_degenerate(flat, invalid, idx, rp.coeff_function(), [xs[idx % nx], ys[idx // nx]])
    return count, int(idx.size), invalid.reshape(count.shape)


def stability_map(model, x, y, *more_axes, **fixed: float) -> StabilityMap:
    """Number of roots with Re >= 0 over a grid in two parameters.

    A model with delayed terms gets the counts of its quasi-polynomial (exact, from the
    crossing analysis of :mod:`workbench.delay`); the delay may be one of the axes.

    Parameters
    ----------
    model : Model
        A :class:`~workbench.model.Model`.
    x, y : tuple
        ``(name, lo, hi, n)`` for the horizontal and vertical axes.
    *more_axes
        Refused for a delay-free model (a map has two axes; fix a third parameter as a
        keyword).
    **fixed : float
        Values of other parameters (defaults: nominal). A grid too large for one process is
        evaluated in chunks on a Dask cluster by :func:`workbench.campaign.cluster_stability_map`
        (the same counts).

    Returns
    -------
    StabilityMap
        ``.unstable`` has shape ``(len(y), len(x))``, with ``INVALID`` and ``.invalid`` True
        where the polynomial is NaN/inf or zero.

    Raises
    ------
    ValueError
        Bad axes, or a grid too large for the memory available (the message says how many
        points fit; evaluate sub-boxes one after another instead).
    TypeError
        ``client=`` (a cluster map is :func:`workbench.campaign.cluster_stability_map`).
    """
    if "client" in fixed and "client" not in getattr(model, "params", {}):
        raise TypeError("stability_map takes no client=; evaluate the map on a Dask cluster with "
                        "workbench.campaign.cluster_stability_map(model, x, y, client)")
    if getattr(model, "has_delays", False):
        return _delay_stability_map(model, x, y, *more_axes, **fixed)
    if more_axes:
        raise ValueError(f"stability_map: a map has two axes (x, y), got {2 + len(more_axes)}; map slices of the "
                         "third parameter one by one (it is a keyword: stability_map(m, x, y, name=value)), or "
                         "sample it in a campaign")
    xn, xlo, xhi, nx = parse_axis(model, x, "x")
    yn, ylo, yhi, ny = parse_axis(model, y, "y")
    if xn == yn:
        raise ValueError(f"the x and y axes are the same parameter {xn!r}")
    check_grid_size(f"stability_map: x, y ({nx} x {ny})", nx * ny, _MAP_BYTES_PER_POINT)
    vals = model.values(**fixed)
    xs, ys = np.linspace(xlo, xhi, nx), np.linspace(ylo, yhi, ny)
    rp = reduce_charpoly(model, [xn, yn], fixed, box=[(xlo, xhi), (ylo, yhi)])
    count, nbad, invalid = grid_counts(rp, xs, ys)
    params = model.params
    return StabilityMap(xs, ys, count, xn, yn, (vals[xn], vals[yn]), rp.fixed, nbad, invalid,
                        params[xn].unit, params[yn].unit, model)


def evaluate_counts(rp: ReducedPoly, *grids: np.ndarray) -> tuple[np.ndarray, int, np.ndarray]:
    """Unstable-root counts at the points given by equally shaped arrays, one per free parameter.

    Parameters
    ----------
    rp : ReducedPoly
        The scaled characteristic polynomial in the free parameters.
    *grids : ndarray
        The free parameters' values, equally shaped.

    Returns
    -------
    tuple
        ``(counts, number of points counted exactly, invalid mask)``; counts are ``INVALID``
        where the mask is True (NaN/inf coefficients or the zero polynomial).
    """
    shape = grids[0].shape
    count, nbad, invalid = counts_from_functions(unstable_count_function(rp), rp.coeff_function(),
                                                 *[np.ascontiguousarray(g, dtype=float).ravel() for g in grids])
    return count.reshape(shape), nbad, invalid.reshape(shape)


def counts_from_functions(fcount: ca.Function, fcoef: ca.Function, *flat: np.ndarray) -> tuple[np.ndarray, int, np.ndarray]:
    """:func:`evaluate_counts` on flat point arrays, from compiled functions.

    Picklable: a cluster's workers run this with the Functions they were sent.

    Parameters
    ----------
    fcount : casadi.Function
        The count function of :func:`unstable_count_function`.
    fcoef : casadi.Function
        The characteristic coefficients at a point (for the exact count where the float
        count is not proven).
    *flat : ndarray
        One flat array of values per parameter of the map, all of one length.

    Returns
    -------
    tuple
        ``(counts, number of points counted exactly, invalid mask)``; counts are ``INVALID``
        where the mask is True (NaN/inf coefficients or the zero polynomial).
    """
    count, bad = map_eval(fcount, *flat)
    count = count.astype(int)
    invalid = np.zeros(count.shape, bool)
    idx = np.flatnonzero(bad > 0)
    if idx.size:
        _resolve_degenerate(count, invalid, idx, fcoef, [g[idx] for g in flat])
    return count, int(idx.size), invalid


def _resolve_degenerate(count: np.ndarray, invalid: np.ndarray, idx: np.ndarray, fcoef: ca.Function,
                        points: list[np.ndarray]) -> None:
    """At the points ``idx`` (parameter values ``points``) whose float count is not proven:
    flag NaN/inf and zero polynomials invalid (count ``INVALID``), count the others exactly
    (integer Sturm sequences), in place."""
    a = np.array(fcoef.map(idx.size)(*[p[None, :] for p in points]), dtype=float).T
    a = a.reshape(idx.size, -1)
    bad_rows = ~np.all(np.isfinite(a), axis=1) | ~np.any(a, axis=1)
    invalid[idx[bad_rows]] = True
    count[idx[bad_rows]] = INVALID
    ok = np.flatnonzero(~bad_rows)
    if ok.size:
        # equal polynomials (a degenerate line or region of the grid) are counted once
        uniq, inverse = np.unique(a[ok], axis=0, return_inverse=True)
        counts_u = np.array([exact_unstable_count(row) for row in uniq], dtype=int)
        count[idx[ok]] = counts_u[np.ravel(inverse)]


def _delay_stability_map(model, x, y, *more_axes, **fixed: float) -> StabilityMap:
    """:func:`stability_map` of a model with delayed terms: the roots with Re >= 0 of its
    quasi-polynomial at each point, exact (crossing analysis of :mod:`workbench.delay`, once
    per value of the non-delay axis when the delay is an axis)."""
    from ..delay.maps import delay_grid

    if more_axes:
        raise ValueError(f"stability_map: a map has two axes (x, y), got {2 + len(more_axes)}")
    g = delay_grid(model, x, y, **fixed)
    xn, yn = g["names"]
    params = model.params
    return StabilityMap(g["xs"], g["ys"], g["counts"], xn, yn, g["nominal"], g["fixed"], int(g["exact_rows"]),
                        g["invalid"], params[xn].unit, params[yn].unit, model, invalid_reason=_DELAY_UNDECIDED)


#: the legend's reason for the flagged points of a delayed model's map
_DELAY_UNDECIDED = ("no exact verdict of the crossing analysis (a tangential or multiple crossing at this delay or "
                    "below, or NaN coefficients)")

