"""Plotting functions shared by the result objects' ``.plot`` methods and the report layer.

Tick formatting (:func:`engineering_ticks`, :func:`axis_label`) and what makes a figure
readable at a glance, in display pixels after the layout:

- :func:`hidden_lines` finds a labelled curve drawn under later curves that cover every
  visible pixel of it (its legend entry would name a curve nobody sees), and
  :func:`distinguish_curves` gives such curves distinct styles (the upper one dashed, the
  lower one with markers);
- :func:`place_legend` moves a legend that covers data to a free corner or outside the axes;
- :func:`include_markers` widens the limits so that every marker is drawn whole;
- :func:`mark_sparse_sweeps` puts markers on curves of a few samples (a sweep of five
  amplitudes joined by straight lines shows kinks that look like physics);
- :func:`check_figure` lists what is still wrong (hidden legend entries, legends over data,
  markers outside the axes, labels cut off or longer than their axes), and
  :func:`tidy_figure` applies the repairs; :meth:`workbench.report.Report.figure` runs both.

Analyses and the report layer share these so that analyses need not import the report layer.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

__all__ = ["engineering_ticks", "axis_label", "hidden_lines", "distinguish_curves", "place_legend",
           "include_markers", "mark_sparse_sweeps", "sweep_style", "check_figure", "tidy_figure",
           "tight_layout", "limits", "legend", "boxes", "point", "axes_labels"]

_STEP_PX = 2.0          # spacing of the samples along a curve
_MAX_SAMPLES = 4000     # per curve
_SPARSE = 12            # a curve of at most this many samples is a sparse sweep
_MARKERS = ("o", "s", "^", "v", "D", "P", "X")


def axis_label(name: str, unit: str = "") -> str:
    """``"K1 [V/m]"``; a dimensionless quantity gets no brackets.

    Parameters
    ----------
    name : str
        The quantity.
    unit : str, optional
        Its unit ("" for none).

    Returns
    -------
    str
    """
    return f"{name} [{unit}]" if unit else name


def engineering_ticks(ax, axis: str = "both", span: float = 1e3) -> None:
    """SI-prefix tick labels (``20k``, ``-100k``, ``5m``) on linear axes whose values reach
    beyond ``span`` or below ``1/span``, so that labels of wide ranges do not overlap.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    axis : {"both", "x", "y"}
        Which axis.
    span : float
        The magnitude beyond which prefixes are used.
    """
    from matplotlib.ticker import EngFormatter

    for name in ("x", "y") if axis == "both" else (axis,):
        a = ax.xaxis if name == "x" else ax.yaxis
        if (ax.get_xscale() if name == "x" else ax.get_yscale()) != "linear":
            continue
        lo, hi = (ax.get_xlim() if name == "x" else ax.get_ylim())
        m = max(abs(lo), abs(hi))
        if m >= span or 0 < m <= 1.0 / span:
            a.set_major_formatter(EngFormatter(sep=""))


def sweep_style(n_points: int) -> dict:
    """Line keywords for a sweep of ``n_points`` samples: markers on a thin line when the
    samples are few (:data:`_SPARSE` or fewer), a plain line otherwise.

    Parameters
    ----------
    n_points : int
        The number of samples of the sweep.

    Returns
    -------
    dict
        Keywords for ``ax.plot``.
    """
    return dict(marker="o", ms=4.5, lw=0.8, ls=":") if n_points <= _SPARSE else {}


# ---------------------------------------------------------------------------- pixels
def _layout_engine(fig):
    """The layout engine that places the axes at draw time, or None (``tight_layout()``
    leaves a placeholder engine behind, which places nothing)."""
    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    engine = fig.get_layout_engine()
    return None if engine is None or isinstance(engine, PlaceHolderLayoutEngine) else engine


def _renderer(fig):
    """A renderer for text extents; the figure is drawn first only when a layout engine
    places its axes at draw time (otherwise the transforms are already current)."""
    if _layout_engine(fig) is not None:
        fig.canvas.draw()
    else:
        for ax in fig.axes:            # a fixed aspect (colorbars, equal axes) shrinks the box at draw time
            ax.apply_aspect()
    return fig.canvas.get_renderer()


def _px(fig, points: float) -> float:
    return float(points) * fig.dpi / 72.0


def _display_xy(line) -> np.ndarray:
    """The vertices of a Line2D in display pixels (NaN where the data is not finite)."""
    xy = np.asarray(line.get_xydata(), dtype=float)
    if xy.size == 0:
        return np.zeros((0, 2))
    out = np.full_like(xy, np.nan)
    ok = np.all(np.isfinite(xy), axis=1)
    if line.axes is not None:
        xs, ys = line.axes.get_xscale(), line.axes.get_yscale()
        ok &= ~((xs == "log") & (xy[:, 0] <= 0)) & ~((ys == "log") & (xy[:, 1] <= 0))
    if ok.any():
        out[ok] = line.get_transform().transform(xy[ok])
    return out


def _densify(xy: np.ndarray, step: float = _STEP_PX, cap: int = _MAX_SAMPLES) -> np.ndarray:
    """Points every ``step`` pixels (at most ``cap`` points) along the finite pieces of a polyline."""
    if len(xy) == 0:
        return xy
    a, b = xy[:-1], xy[1:]
    seg = np.all(np.isfinite(a), axis=1) & np.all(np.isfinite(b), axis=1)
    a, b = a[seg], b[seg]
    length = np.hypot(*(b - a).T)
    step = max(step, float(length.sum()) / cap)
    n = np.maximum(np.ceil(length / step).astype(int), 1)
    k = np.repeat(np.arange(len(a)), n)                       # segment of each sample
    t = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n) + 1) / np.repeat(n, n)
    pts = [a[k] + t[:, None] * (b[k] - a[k]), xy[np.all(np.isfinite(xy), axis=1)]]   # and every vertex
    return np.unique(np.round(np.vstack(pts), 2), axis=0)


def _distance_to_polyline(p: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Distance in pixels of each point of ``p`` to the finite segments (and points) of ``xy``,
    to within a quarter pixel (the polyline is sampled every half pixel into a k-d tree)."""
    from scipy.spatial import cKDTree

    out = np.full(len(p), np.inf)
    dense = _densify(xy, step=0.5, cap=200_000)
    if len(dense) == 0 or len(p) == 0:
        return out
    return cKDTree(dense).query(p, k=1)[0]


def _point_distance(p: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Distance in pixels of each point of ``p`` to the nearest of ``pts``."""
    from scipy.spatial import cKDTree

    if len(pts) == 0 or len(p) == 0:
        return np.full(len(p), np.inf)
    return cKDTree(pts).query(p, k=1)[0]


def _inside(p: np.ndarray, bbox, pad: float = 0.0) -> np.ndarray:
    return ((p[:, 0] >= bbox.x0 - pad) & (p[:, 0] <= bbox.x1 + pad) &
            (p[:, 1] >= bbox.y0 - pad) & (p[:, 1] <= bbox.y1 + pad))


def _has_marker(line) -> bool:
    return line.get_marker() not in (None, "None", "none", "", " ")


def _has_stroke(line) -> bool:
    return line.get_linestyle() not in ("None", "none", "", " ") and line.get_linewidth() > 0


def _data_lines(ax) -> list:
    """Visible Line2D of ``ax`` in data coordinates, in drawing order (zorder, then order)."""
    lines = [ln for ln in ax.get_lines() if ln.get_visible() and len(ln.get_xydata())
             and ln.get_transform().contains_branch(ax.transData)]
    return sorted(lines, key=lambda ln: ln.get_zorder())


def _visible_samples(line, ax) -> np.ndarray:
    """Pixels of a line (its stroke, or its markers) that lie inside the axes."""
    p = _densify(_display_xy(line)) if _has_stroke(line) else _marker_xy(line)
    return p[_inside(p, ax.bbox)] if len(p) else p


def _covers(upper, lower, p: np.ndarray) -> np.ndarray:
    """Which samples ``p`` of ``lower`` the line ``upper`` paints over."""
    fig = upper.figure
    xy = _display_xy(upper)
    covered = np.zeros(len(p), bool)
    lower_size = _px(fig, lower.get_markersize()) if _has_marker(lower) else _px(fig, lower.get_linewidth())
    if _has_stroke(upper) and upper.get_linestyle() in ("-", "solid"):
        reach = _px(fig, upper.get_linewidth()) / 2 - lower_size / 2 + 1.0
        if reach > 0:
            covered |= _distance_to_polyline(p, xy) <= reach
    if _has_marker(upper) and _filled(upper):      # a hollow marker hides nothing under it
        reach = _px(fig, upper.get_markersize()) / 2 - lower_size / 2 + 1.0
        pts = _marker_xy(upper)
        if reach > 0 and len(pts):
            covered |= _point_distance(p, pts) <= reach
    return covered


def _filled(line) -> bool:
    fc = line.get_markerfacecolor()
    return not (isinstance(fc, str) and fc.lower() == "none") and line.get_fillstyle() != "none"


def _marker_xy(line) -> np.ndarray:
    """Pixels of the markers a line draws (its ``markevery`` as an int or an (offset, step) pair)."""
    xy = _display_xy(line)
    every = line.get_markevery()
    if isinstance(every, (int, np.integer)) and not isinstance(every, bool) and every > 1:
        xy = xy[::every]
    elif isinstance(every, tuple) and len(every) == 2 and all(isinstance(e, (int, np.integer)) for e in every):
        xy = xy[every[0]::max(every[1], 1)]
    return xy[np.all(np.isfinite(xy), axis=1)]


def hidden_lines(ax, renderer=None) -> list[tuple]:
    """Labelled curves of ``ax`` of which no pixel shows.

    A curve is hidden when every sample of it inside the axes (every 2 px along its
    stroke, or each marker) is painted over by curves drawn after it (a solid stroke at
    least as wide, or markers at least as large, within a pixel), or when no sample of it
    lies inside the axes at all.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes (its figure is drawn to fix the layout when no ``renderer`` is given).
    renderer : optional
        A renderer of the drawn figure.

    Returns
    -------
    list of (Line2D, list of Line2D)
        Each hidden curve with the curves that cover it (empty: it lies outside the axes).
    """
    if renderer is None:
        _renderer(ax.figure)
    lines = _data_lines(ax)
    out = []
    for k, low in enumerate(lines):
        if low.get_label().startswith("_"):
            continue
        p = _visible_samples(low, ax)
        if not len(p):
            out.append((low, []))
            continue
        coarse = p[np.unique(np.linspace(0, len(p) - 1, min(len(p), 40)).astype(int))]
        by = []                      # a coarse sample first: most curves show somewhere
        covered = np.zeros(len(coarse), bool)
        for up in lines[k + 1:]:
            c = _covers(up, low, coarse)
            if c.any():
                by.append(up)
                covered |= c
        if not covered.all():
            continue
        covered, by = np.zeros(len(p), bool), []
        for up in lines[k + 1:]:
            c = _covers(up, low, p)
            if c.any():
                by.append(up)
                covered |= c
        if covered.all():
            out.append((low, by))
    return out


def distinguish_curves(ax) -> int:
    """Give hidden curves distinct styles: the covering curve dashed, the hidden one markers.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes; a legend on it is drawn again with the new styles.

    Returns
    -------
    int
        The number of curves restyled.
    """
    changed, kinds = 0, {}
    hidden = [(low, by) for low, by in hidden_lines(ax) if by]
    for low, by in hidden:
        for up in by:
            if up.get_linestyle() in ("-", "solid"):
                up.set_linestyle((0, (5, 3)))
        k = kinds.setdefault(low.get_label(), len(kinds))      # one marker per legend entry
        step = max(len(low.get_xydata()) // 12, 1)
        low.set_marker(_MARKERS[k % len(_MARKERS)])
        low.set_markevery((k * step // max(len(hidden), 1) % step, step))   # markers of coinciding curves apart
        low.set_markersize(max(low.get_markersize(), 5.0))
        low.set_markerfacecolor("none")
        changed += 1
    if changed and ax.get_legend() is not None:
        _redraw_legend(ax, ax.get_legend())
    return changed


def _redraw_legend(ax, old, **kw):
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    size = old.get_texts()[0].get_fontsize() if old.get_texts() else 8
    opts = dict(fontsize=size, ncol=getattr(old, "_ncols", 1), loc=getattr(old, "_loc", "best"))
    if old.get_title().get_text():
        opts["title"] = old.get_title().get_text()
    opts.update(kw)
    return ax.legend(list(unique.values()), list(unique.keys()), **opts)


def _data_points(ax) -> np.ndarray:
    """Pixels of the data of ``ax``: samples along its curves, its markers and scatter points."""
    pts = [_visible_samples(ln, ax) for ln in _data_lines(ax)]
    for coll in _scatters(ax):
        pts.append(_scatter_xy(coll)[0])
    pts = [p for p in pts if len(p)]
    return np.vstack(pts) if pts else np.zeros((0, 2))


def _legend_overlap(ax, legend, renderer, data: np.ndarray) -> int:
    box = legend.get_window_extent(renderer)
    return int(np.count_nonzero(_inside(data, box, pad=-1.0))) if len(data) else 0


def _collides(ax, legend, renderer) -> bool:
    """The legend reaches into another axes of the figure (a colorbar included)."""
    box = legend.get_window_extent(renderer)
    return any(other is not ax and other.get_visible() and box.overlaps(other.bbox) for other in ax.figure.axes)


def _scatters(ax) -> list:
    from matplotlib.collections import PathCollection

    return [c for c in ax.collections if isinstance(c, PathCollection) and c.get_visible()
            and c.get_offset_transform().contains_branch(ax.transData) and len(c.get_offsets())]


def _scatter_xy(coll) -> tuple[np.ndarray, np.ndarray]:
    """Centres of a scatter's markers in pixels and their radii in pixels."""
    off = np.asarray(coll.get_offsets(), float)
    ok = np.all(np.isfinite(off), axis=1)
    xy = coll.get_offset_transform().transform(off[ok]) if ok.any() else np.zeros((0, 2))
    sizes = np.asarray(coll.get_sizes(), float)
    sizes = np.resize(sizes if sizes.size else np.array([36.0]), len(off))[ok]
    return xy, np.sqrt(sizes) / 2 * coll.figure.dpi / 72.0


_INSIDE_LOCS = ("upper right", "upper left", "lower left", "lower right", "center right", "center left",
                "lower center", "upper center")


def place_legend(ax, renderer=None, **legend_kw):
    """Put the legend of ``ax`` where it covers no data: a free corner, else outside.

    The legend stays where it is when it covers no curve, marker or scatter point and
    reaches into no other axes. Else the corners and edge centres inside the axes are
    tried; then, outside the axes, its right side (for a legend at most 60 % of the axes'
    width) and the room below the x label and above the axes (in as many columns as fit the
    axes' width), where no other axes is. The axes keep their size: a figure saved with
    ``bbox_inches="tight"`` grows to hold an outside legend. Where every place covers data
    or collides, the inside place covering the fewest points is taken.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes. A legend is made from its labelled artists when it has none.
    renderer : optional
        A renderer of the laid-out figure.
    **legend_kw
        Keywords for ``ax.legend`` (``fontsize``, ``ncol``, ``title``).

    Returns
    -------
    matplotlib.legend.Legend or None
        The legend (None when nothing on ``ax`` is labelled).
    """
    leg = ax.get_legend()
    if leg is None:
        handles, labels = ax.get_legend_handles_labels()
        if not handles:
            return None
        leg = ax.legend(handles, labels, **{"fontsize": 8, **legend_kw})
    elif legend_kw:
        leg = _redraw_legend(ax, leg, **legend_kw)
    renderer = renderer or _renderer(ax.figure)
    data = _data_points(ax)

    def cost(lg) -> tuple[bool, int]:
        return _collides(ax, lg, renderer), _legend_overlap(ax, lg, renderer, data)

    if cost(leg) == (False, 0):
        return leg
    best, best_cost = None, None
    for loc in _INSIDE_LOCS:           # the legend's size does not depend on where it is
        _move(leg, ax, loc, None)
        c = cost(leg)
        if c == (False, 0):
            return leg
        if best_cost is None or c < best_cost:
            best, best_cost = loc, c
    ncol = getattr(leg, "_ncols", 1)
    if leg.get_window_extent(renderer).width <= 0.6 * ax.bbox.width:
        _move(leg, ax, "upper left", (1.02, 1.0))
        if not cost(leg)[0]:
            return leg
    tight = ax.get_tightbbox(renderer)
    below = (tight.y0 - ax.bbox.y0) / max(ax.bbox.height, 1.0) - 0.02
    above = (tight.y1 - ax.bbox.y0) / max(ax.bbox.height, 1.0) + 0.02
    wide = _fitting_columns(ax, leg, renderer)
    for loc, anchor in (("upper center", (0.5, below)), ("lower center", (0.5, above))):
        _move(wide, ax, loc, anchor)
        if not cost(wide)[0]:
            return wide
    leg = _redraw_legend(ax, wide, ncol=ncol)
    _move(leg, ax, best, None)
    return leg


def _freeze_best(leg, renderer) -> int | None:
    """Fix a legend at ``loc="best"`` at the place matplotlib picks now (one of its ten
    named places), so that later draws do not search again: the search scans every artist
    of the axes, on a log axis a mesh's every cell. Returns the place's code, or None when
    the legend was not at "best" (or its place is none of the ten: it stays at "best")."""
    if getattr(leg, "_loc", None) != 0:
        return None
    where = tuple(leg.get_window_extent(renderer).p0)
    for code in range(1, len(leg.codes)):
        leg.set_loc(code)
        if tuple(leg.get_window_extent(renderer).p0) == where:
            return code
    leg.set_loc("best")
    return None


def tight_layout(fig) -> None:
    """``fig.tight_layout()`` without searching a place for the legends at ``loc="best"``
    that fit inside their axes: every place the search may pick then lies inside the axes'
    box, so such a legend cannot change the layout, and its search (every artist of the
    axes, a mesh's every cell) is left to the draw that needs it. A legend larger than its
    axes takes part as in matplotlib.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    """
    renderer = fig.canvas.get_renderer()

    def fits(leg) -> bool:   # its size does not depend on its place: no search
        box = leg._legend_box.get_bbox(renderer)
        pad = 2 * leg.borderaxespad * renderer.points_to_pixels(leg._fontsize)
        return box.width + pad <= leg.axes.bbox.width and box.height + pad <= leg.axes.bbox.height

    held = [leg for leg in (ax.get_legend() for ax in fig.axes)
            if leg is not None and leg.get_in_layout() and getattr(leg, "_loc", None) == 0
            and getattr(leg, "_bbox_to_anchor", None) is None and fits(leg)]
    for leg in held:
        leg.set_in_layout(False)
    try:
        fig.tight_layout()
    finally:
        for leg in held:
            leg.set_in_layout(True)


def _move(leg, ax, loc: str, anchor) -> None:
    leg.set_bbox_to_anchor(anchor, transform=ax.transAxes if anchor else None)
    leg.set_loc(loc)


def _fitting_columns(ax, leg, renderer):
    """The legend in the most columns (up to its number of entries) that fit the axes' width."""
    n = len(leg.get_texts())
    for ncol in range(max(n, 1), 0, -1):
        trial = _redraw_legend(ax, leg, ncol=ncol)
        if trial.get_window_extent(renderer).width <= ax.bbox.width or ncol == 1:
            return trial
        leg = trial
    return leg


def _markers(ax) -> list[tuple]:
    """(artist, centres px, radii px) of every marker-bearing curve and scatter of ``ax``."""
    out = []
    for ln in _data_lines(ax):
        if _has_marker(ln):
            xy = _marker_xy(ln)
            r = _px(ln.figure, ln.get_markersize()) / 2 + _px(ln.figure, ln.get_markeredgewidth()) / 2
            out.append((ln, xy, np.full(len(xy), r)))
    for coll in _scatters(ax):
        xy, r = _scatter_xy(coll)
        out.append((coll, xy, r))
    return out


def _marker_overflow(ax) -> tuple[float, float, float, float]:
    """How far (px) markers whose centre is inside the axes stick out: left, right, bottom, top."""
    b = ax.bbox
    left = right = bottom = top = 0.0
    for _, xy, r in _markers(ax):
        if not len(xy):
            continue
        keep = _inside(xy, b, pad=1.0)
        xy, r = xy[keep], r[keep]
        if len(xy):
            left = max(left, float(np.max(b.x0 - (xy[:, 0] - r))))
            right = max(right, float(np.max(xy[:, 0] + r - b.x1)))
            bottom = max(bottom, float(np.max(b.y0 - (xy[:, 1] - r))))
            top = max(top, float(np.max(xy[:, 1] + r - b.y1)))
    return left, right, bottom, top


def include_markers(ax, pad_px: float = 2.0, renderer=None) -> bool:
    """Widen the limits of ``ax`` so that every marker whose centre is inside is drawn whole.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes (its figure is drawn to fix the layout).
    pad_px : float, optional
        Room left between a marker and the axes' edge, in pixels.
    renderer : optional
        A renderer of the laid-out figure.

    Returns
    -------
    bool
        Whether the limits were changed.
    """
    changed = False
    if renderer is None:
        _renderer(ax.figure)
    for _ in range(4):               # new limits change the scale, not the axes' box: no new draw
        left, right, bottom, top = _marker_overflow(ax)
        if max(left, right, bottom, top) <= 0.5:
            break
        inv, b = ax.transData.inverted(), ax.bbox
        if left > 0.5 or right > 0.5:
            x0 = inv.transform((b.x0 - (left + pad_px if left > 0.5 else 0.0), b.y0))[0]
            x1 = inv.transform((b.x1 + (right + pad_px if right > 0.5 else 0.0), b.y0))[0]
            ax.set_xlim(x0, x1)
        if bottom > 0.5 or top > 0.5:
            y0 = inv.transform((b.x0, b.y0 - (bottom + pad_px if bottom > 0.5 else 0.0)))[1]
            y1 = inv.transform((b.x0, b.y1 + (top + pad_px if top > 0.5 else 0.0)))[1]
            ax.set_ylim(y0, y1)
        changed = True
    return changed


def mark_sparse_sweeps(ax) -> int:
    """Put markers on curves of a few samples (at most 12) that have none.

    Only curves that are functions of x (strictly monotonic abscissae) with a kink are
    marked: a straight segment or a closed outline is left alone.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.

    Returns
    -------
    int
        The number of curves marked.
    """
    n = 0
    for ln in _data_lines(ax):
        xy = np.asarray(ln.get_xydata(), float)
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if _has_marker(ln) or not _has_stroke(ln) or not 3 <= len(xy) <= _SPARSE or ln.get_drawstyle() != "default":
            continue
        dx = np.diff(xy[:, 0])
        if not (np.all(dx > 0) or np.all(dx < 0)):
            continue
        slopes = np.diff(xy[:, 1]) / dx
        if np.allclose(slopes, slopes[0], rtol=1e-6, atol=1e-12 * max(np.max(np.abs(slopes)), 1e-300)):
            continue
        ln.set_marker("o")
        ln.set_markersize(4.5)
        n += 1
    if n and ax.get_legend() is not None:
        _redraw_legend(ax, ax.get_legend())
    return n


def _axes_name(k: int, ax) -> str:
    title = ax.get_title() or ax.get_ylabel()
    return f"axes {k}" + (f" ({title[:40]})" if title else "")


def _legend_problems(ax, name: str, renderer) -> list[str]:
    out = []
    leg = ax.get_legend()
    if leg is None or not leg.get_visible():
        return out
    shown = {t.get_text() for t in leg.get_texts()}
    for low, by in hidden_lines(ax, renderer):
        if low.get_label() in shown:
            where = ("under " + ", ".join(repr(u.get_label()) for u in by)) if by else "outside the axes"
            out.append(f"{name}: the legend entry {low.get_label()!r} names a curve that does not show ({where})")
    n = _legend_overlap(ax, leg, renderer, _data_points(ax))
    if n:
        out.append(f"{name}: the legend covers data ({n} points of its curves and markers)")
    if _collides(ax, leg, renderer):
        out.append(f"{name}: the legend reaches into another axes")
    return out


def _marker_problems(ax, name: str) -> list[str]:
    out = []
    b = ax.bbox
    for art, xy, r in _markers(ax):
        if not len(xy):
            continue
        inside = _inside(xy, b, pad=1.0)
        stick = inside & ((xy[:, 0] - r < b.x0 - 1) | (xy[:, 0] + r > b.x1 + 1) |
                          (xy[:, 1] - r < b.y0 - 1) | (xy[:, 1] + r > b.y1 + 1))
        label = art.get_label()
        label = f" of {label!r}" if label and not label.startswith("_") else ""
        if stick.any():
            out.append(f"{name}: {int(stick.sum())} markers{label} are cut by the axes' edge")
        if not art.get_clip_on() and (~inside).any():
            out.append(f"{name}: {int((~inside).sum())} markers{label} are drawn outside the axes")
    return out


def _text_problems(fig, axes, renderer, tight: bool) -> list[str]:
    out = []
    for k, ax in axes:
        name = _axes_name(k, ax)
        for which, lab in (("y", ax.yaxis.label), ("x", ax.xaxis.label)):
            if not lab.get_visible() or not lab.get_text():
                continue
            box = lab.get_window_extent(renderer)
            span, room = (box.height, ax.bbox.height) if which == "y" else (box.width, ax.bbox.width)
            if span > 1.02 * room:
                out.append(f"{name}: the {which} label {lab.get_text()!r} is longer than the axes")
            for j, other in enumerate(fig.axes):
                if other is not ax and other.get_visible() and other.bbox.bounds != ax.bbox.bounds \
                        and other.axison and box.overlaps(other.bbox):
                    out.append(f"{name}: the {which} label {lab.get_text()!r} runs into axes {j}")
    if not tight:
        fb = fig.bbox
        boxes = [(_axes_name(k, ax), ax.get_tightbbox(renderer)) for k, ax in axes]
        boxes += [(f"the text {t.get_text()[:40]!r}", t.get_window_extent(renderer)) for t in fig.texts
                  if t.get_visible() and t.get_text().strip()]
        for name, box in boxes:
            if box is not None and (box.x0 < fb.x0 - 1 or box.x1 > fb.x1 + 1 or box.y0 < fb.y0 - 1
                                    or box.y1 > fb.y1 + 1):
                out.append(f"{name}: labels or legend cut at the figure's edge")
    return out


def check_figure(fig, *, tight: bool = False) -> list[str]:
    """What a reader of ``fig`` would miss or misread; empty when nothing.

    The figure is drawn (its layout fixed) and checked in display pixels for:

    - a legend entry whose curve does not show: every pixel of it inside the axes is
      covered by curves drawn later (:func:`hidden_lines`), or none is inside the axes;
    - a legend that covers data (a sample of a curve, a marker or a scatter point lies
      inside the legend's box) or reaches into another axes;
    - markers whose centre is inside the axes but which the axes' edge cuts, and markers
      drawn outside the axes (``clip_on=False``);
    - an axis label longer than its axes or running into another axes, and (unless
      ``tight``) text cut off at the figure's edge.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    tight : bool, optional
        The figure will be saved with ``bbox_inches="tight"`` (which includes text beyond
        the figure's edge), so such text is not cut.

    Returns
    -------
    list of str
        One line per problem, naming the axes and the artist.

    Raises
    ------
    TypeError
        If ``fig`` is not a matplotlib Figure.
    """
    from matplotlib.figure import Figure

    if not isinstance(fig, Figure):
        raise TypeError(f"check_figure: fig must be a matplotlib Figure, got {type(fig).__name__}")
    fig.draw_without_rendering()       # axis labels take their place beside the tick labels at draw time
    renderer = fig.canvas.get_renderer()
    axes = [(k, ax) for k, ax in enumerate(fig.axes)
            if ax.get_visible() and ax.axison and ax.get_label() != "<colorbar>"]
    out = []
    for k, ax in axes:
        name = _axes_name(k, ax)
        out += _legend_problems(ax, name, renderer)
        out += _marker_problems(ax, name)
    return out + _text_problems(fig, axes, renderer, tight)


def tidy_figure(fig) -> list[str]:
    """Repair what :func:`check_figure` would find, where a repair is known.

    On every axes: hidden curves get distinct styles (:func:`distinguish_curves`), sparse
    sweeps markers (:func:`mark_sparse_sweeps`), a legend that covers data another place
    (:func:`place_legend`), and the limits room for every marker (:func:`include_markers`).
    The axes keep their places and sizes (save with ``bbox_inches="tight"`` to hold a
    legend moved outside). A legend at ``loc="best"`` is fixed at the named place
    matplotlib picks now (so that the check and the saved figure see the same place),
    except on axes whose limits were widened, where it is left at "best".

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.

    Returns
    -------
    list of str
        What was changed, one line per repair.
    """
    done = []
    axes = [(k, ax) for k, ax in enumerate(fig.axes) if ax.get_visible() and ax.get_label() != "<colorbar>"]
    for k, ax in axes:
        if mark_sparse_sweeps(ax):
            done.append(f"axes {k}: markers on sparse sweeps")
        if distinguish_curves(ax):
            done.append(f"axes {k}: distinct styles for coinciding curves")
    renderer = _renderer(fig)
    frozen = {}
    for k, ax in axes:
        old = ax.get_legend()
        if old is None:
            continue
        code = _freeze_best(old, renderer)
        box = old.get_window_extent(renderer).bounds
        leg = place_legend(ax, renderer)
        if leg is not old or leg.get_window_extent(renderer).bounds != box:
            done.append(f"axes {k}: legend moved off the data")
        elif code is not None:
            frozen[k] = leg
    widened = [k for k, ax in axes if include_markers(ax, renderer=renderer)]
    for k in widened:                  # the data moved under a frozen legend: matplotlib chooses again
        if k in frozen:
            frozen[k].set_loc("best")
    done += [f"axes {k}: limits widened to show every marker" for k in sorted(widened)]
    return done


# --------------------------------------------------------------------------- small axes builders
# (used by result objects' .plot methods of every layer and re-exported by workbench.report.figures)
def limits(ax, *, x: tuple[float, float] | None = None, y: tuple[float, float] | None = None):
    """Set the visible ranges of ``ax``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    x, y : tuple of float, optional
        ``(lo, hi)`` in the data's units; None leaves that axis alone.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.

    Raises
    ------
    ValueError
        If ``hi <= lo``.
    """
    for lim, setter in ((x, ax.set_xlim), (y, ax.set_ylim)):
        if lim is not None:
            lo, hi = (float(v) for v in lim)
            if not hi > lo:
                raise ValueError(f"limits: need lo < hi, got {lo} and {hi}")
            setter(lo, hi)
    return ax


def legend(ax, *, ncol: int = 1, fontsize: float = 8, loc: str = "best"):
    """One legend of every labelled artist on ``ax`` (duplicates merged, in drawing order).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    ncol : int, optional
        Columns of the legend.
    fontsize : float, optional
        Font size [pt].
    loc : str, optional
        matplotlib's legend location.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax`` (without a legend where nothing is labelled).
    """
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    if unique:
        ax.legend(list(unique.values()), list(unique.keys()), ncol=ncol, fontsize=fontsize, loc=loc)
    return ax


def boxes(ax, items, *, styles: Mapping[str, Mapping] | None = None, labels: Mapping[str, str] | None = None):
    """Rectangles on ``ax``, coloured by their kind, one legend entry per kind.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    items : iterable of tuple
        ``((x_lo, x_hi), (y_lo, y_hi), kind)`` in the data's units.
    styles : mapping, optional
        ``styles[kind]``: matplotlib patch keywords.
    labels : mapping of str to str, optional
        Legend text of a kind (default: the kind).

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    from matplotlib.patches import Rectangle

    styles, labels = dict(styles or {}), dict(labels or {})
    seen = set()
    for (x0, x1), (y0, y1), kind in items:
        kw = {"facecolor": "#999999", "edgecolor": "k", "lw": 0.6, "alpha": 0.6, **styles.get(kind, {})}
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, label=None if kind in seen else labels.get(kind, kind), **kw))
        seen.add(kind)
    return ax


def point(ax, px: float, py: float, *, label: str = "", marker: str = "*", color: str = "gold", size: float = 12):
    """One marked point (not clipped at the axes' edge).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    px, py : float
        Its position in the data's units.
    label : str, optional
        Legend text ("" for none).
    marker : str, optional
        matplotlib marker.
    color : str, optional
        Face colour.
    size : float, optional
        Marker size [pt].

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    ax.plot([px], [py], marker, ms=size, color=color, mec="k", ls="none", label=label or None, clip_on=False, zorder=6)
    return ax


def axes_labels(ax, xname: str, xunit: str, yname: str, yunit: str):
    """Both axis labels with their units (:func:`axis_label`).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    xname, xunit : str
        The horizontal axis's quantity and unit.
    yname, yunit : str
        The vertical axis's quantity and unit.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    ax.set_xlabel(axis_label(xname, xunit))
    ax.set_ylabel(axis_label(yname, yunit))
    return ax
