"""Robustness of the servo law of seed 001 eq. (13) to plant errors: proven, not sampled.

The law is built from a NOMINAL model; the plant's mass, inertia and mount stiffnesses may
be off by up to +-DELTA (six plant factors, a 12th-order characteristic polynomial). This
section

* proves the chosen gains stable for EVERY plant of the box (``workbench.robust.
  robust_stability``: Bernstein enclosures and zero exclusion with bounded rounding; a
  certificate) and bisects their stability radius (``stability_radius``);
* tiles the (k_41, k_42) gain plane (the rotational channel where the +-20 % box cuts the
  nominal region most) and proves or refutes each tile for every plant of the box
  (``workbench.robust.gain_tiles``: all tiles in one pass, the plant box's Bernstein transform
  and the frequency cells shared): green tiles are stable for every gain of the tile and every
  plant, red tiles hold an unstable plant (eigenvalues confirm), grey are undecided at the
  budget; the proven tiles are checked against the 64-corner map (they must lie inside it);
* keeps the exact D-decomposition boundaries of the box corners in all six planes (a corner
  that is unstable refutes a gain point; stability at all corners is only necessary).

Cost (benchmarks/robust.py --tile prints it against robust_stability per tile): a proven
+-10 % tile takes about a second on an idle machine (5-7 plant sub-boxes, ~400 frequency cells),
a refuted one well under a second, so a column of the channel-4 plane through the chosen gains
and a row just below them (k42 at 0.75-1 of the chosen value, k41 at 0.6-1.7 of it) are tiled;
tiles with k41 below 0.6 of the chosen value stay undecided at this budget.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from workbench import Model, stability_boundary
from workbench.mechanics import mount_matrices
from workbench.report import figures
from workbench.report.claims import Claim
from workbench.robust import (GainTileMap, RobustResult, StabilityRadius, gain_tiles, grid_tiles, robust_stability,
                              stability_radius)
from workbench.stability import routh_counts

from .model import DELTA, FACTORS, GAINS, PLANE_BOX, nominal_body, perturbed

__all__ = ["RobustPlane", "GainTiles", "RobustStudy", "corners", "robust_plane", "grid_tiles", "prove_tiles", "factor_box",
           "TILES", "study"]


@dataclass(kw_only=True)
class RobustPlane:
    """Stability over the +-DELTA box in one (k_i1, k_i2) plane (gains as multiples of nominal)."""

    i: int
    k1: np.ndarray
    k2: np.ndarray
    nominal_stable: np.ndarray      # (len(k2), len(k1)) bool
    robust_stable: np.ndarray       # stable at every corner
    sample_violations: int          # grid points stable at all corners but unstable at a random sample (0 samples: 0)
    active: list                    # [(corner dict, P0, Q)] corners that cut the nominal region most
    k2_min_robust: float            # smallest k_i2 at the nominal k_i1 stable at every corner
    k1n: float
    k2n: float

    boundaries: list = field(default_factory=list)   # (corner, [BoundaryCurve]) of the active corners

    def plot(self, ax):
        """Draw the nominal and corner-robust regions, the corners' boundaries and the chosen gains.

        Parameters
        ----------
        ax : matplotlib.axes.Axes
            Where to draw.

        Returns
        -------
        matplotlib.axes.Axes
            ``ax``.
        """
        figures.region(ax, self.k1, self.k2, self.nominal_stable, color="#cfe8cf", label="stable, nominal plant")
        figures.region(ax, self.k1, self.k2, self.robust_stable, color="#4c9a4c", alpha=0.6,
                       label="stable at every corner")
        for n, (corner, curves) in enumerate(self.boundaries):
            for c in curves:
                figures.polyline(ax, c.points, color=f"C{n}",
                                 label=f"exact boundary, corner {n + 1} of the {len(self.boundaries)} that cut most")
        figures.mark(ax, x=0.0, paper=False)
        figures.mark(ax, y=0.0, paper=False)
        figures.point(ax, self.k1n, self.k2n, label="chosen gains")
        figures.limits(ax, x=(self.k1[0], self.k1[-1]), y=(self.k2[0], self.k2[-1]))
        _gain_labels(ax, self.i)
        figures.legend(ax, loc="upper right")
        return ax


def corners(delta: float = DELTA) -> list[dict]:
    """The 2^6 corners of the mismatch box.

    Parameters
    ----------
    delta : float, optional
        Relative half-width of the mismatch box of every factor.

    Returns
    -------
    list of dict
        Each a dict factor -> 1 +- delta.
    """
    return [dict(zip(FACTORS, c)) for c in itertools.product((1 - delta, 1 + delta), repeat=len(FACTORS))]


def robust_plane(mdl: Model, i: int, n: int = 61, samples: int = 0, delta: float = DELTA,
                 seed: int = 0, n_boundaries: int = 3) -> RobustPlane:
    """Stable sets in the (k_i1, k_i2) plane for the nominal plant and every corner of the box.

    Stability at every corner of the +-delta box is a necessary condition; ``samples`` random
    interior plants may be checked too.

    Parameters
    ----------
    mdl : Model
        The case's model.
    i : int
        The channel, 1..6.
    n : int, optional
        Grid points per axis.
    samples : int, optional
        Random interior plants checked against the corner-robust set.
    delta : float, optional
        Relative half-width of the mismatch box of every factor.
    seed : int, optional
        Seed of the interior plants.
    n_boundaries : int, optional
        How many of the corners that cut the nominal region most get their exact boundaries
        traced (for the plot).

    Returns
    -------
    RobustPlane
        The grids, the stable sets, the corners that cut most and their exact boundaries.
    """
    g1, k1n, g2, k2n = GAINS[i - 1]
    lo1, hi1, lo2, hi2 = PLANE_BOX
    k1 = np.linspace(lo1 * k1n, hi1 * k1n, n)
    k2 = np.linspace(lo2 * k2n, hi2 * k2n, n)
    K1, K2 = np.meshgrid(k1, k2)
    coeff = mdl.function(mdl.charpoly(), free=list(FACTORS) + [g1, g2])
    cs = corners(delta)
    rng = np.random.default_rng(seed)
    rand = [dict(zip(FACTORS, 1 + delta * (2 * rng.random(len(FACTORS)) - 1))) for _ in range(samples)]
    pts = [dict.fromkeys(FACTORS, 1.0)] + cs + rand
    P0, Q = _affine_parts(coeff, pts)
    stable = np.empty((len(pts),) + K1.shape, dtype=bool)
    for j in range(len(pts)):
        a = P0[j][None, :] + K1.reshape(-1, 1) * np.append(Q[j], 0.0)[None, :] \
            + K2.reshape(-1, 1) * np.append(0.0, Q[j])[None, :]
        stable[j] = (routh_counts(a) == 0).reshape(K1.shape)
    nominal = stable[0]
    robust = np.all(stable[1:1 + len(cs)], axis=0)
    viol = int(np.sum(robust & ~np.all(stable[1 + len(cs):], axis=0))) if samples else 0
    cut = [(int(np.sum(nominal & ~stable[1 + j])), j) for j in range(len(cs))]
    cut.sort(reverse=True)
    active = [(cs[j], P0[1 + j], Q[1 + j]) for c, j in cut[:4] if c > 0]
    k2min = max(_k2_min_on_line(P0[1 + j], Q[1 + j], k1n) for j in range(len(cs)))
    box = ((g1, k1[0], k1[-1]), (g2, k2[0], k2[-1]))
    curves = [(corner, stability_boundary(mdl, *box, **corner)) for corner, _, _ in active[:n_boundaries]]
    return RobustPlane(i=i, k1=k1, k2=k2, nominal_stable=nominal, robust_stable=robust, sample_violations=viol,
                       active=active, k2_min_robust=k2min, k1n=k1n, k2n=k2n, boundaries=curves)




def factor_box(delta: float = DELTA) -> dict:
    """The plant box {factor: (1 - delta, 1 + delta)}.

    Parameters
    ----------
    delta : float, optional
        Relative half-width of the mismatch box of every factor.

    Returns
    -------
    dict
        Factor name -> interval.
    """
    return {f: (1 - delta, 1 + delta) for f in FACTORS}


@dataclass(kw_only=True)
class GainTiles:
    """Gain tiles of one (k_i1, k_i2) plane, each proven/refuted for every plant of the box.

    Attributes
    ----------
    i : int
        The channel.
    k1n, k2n : float
        The chosen gains.
    map : workbench.robust.GainTileMap
        The tiles with their verdicts and counterexamples.
    plane : RobustPlane or None
        The corner map of the same plane (nominal region and corner-robust region).
    time_s : float
        Wall time of the tile proofs [s].
    corner_violations : int
        Points of proven tiles (their corners and centres) that are unstable at one of the 64
        corners of the plant box (exact Routh count): a proof inside the corner-check region
        must have none.
    points_checked : int
        How many such points were checked.
    """

    i: int
    k1n: float
    k2n: float
    map: GainTileMap
    plane: RobustPlane | None = None
    time_s: float = 0.0
    corner_violations: int = 0
    points_checked: int = 0

    @property
    def tiles(self) -> list:
        """[((k1 lo, k1 hi), (k2 lo, k2 hi), Tile)]."""
        return [(t.x, t.y, t) for t in self.map.tiles]

    def counts(self) -> dict:
        """Number of tiles per verdict.

        Returns
        -------
        dict
            ``{"stable": n, "unstable": n, "undecided": n}``.
        """
        return self.map.counts()

    def k2_min_proven(self) -> float | None:
        """How far down the proven tiles reach in k_i2 through the chosen k_i1.

        The smallest k_i2 down to which the proven tiles of the column through the chosen k_i1
        reach without a gap from the tile that holds the chosen gains.

        Returns
        -------
        float or None
            The gain (None: that tile is not proven).
        """
        col = [t for t in self.map.tiles if t.x[0] <= self.k1n <= t.x[1]]
        home = [t for t in col if t.y[0] <= self.k2n <= t.y[1] and t.verdict == "stable"]
        if not home:
            return None
        low = min(t.y[0] for t in home)
        while True:
            below = [t for t in col if t.verdict == "stable" and t.y[0] < low <= t.y[1]]
            if not below:
                return float(low)
            low = min(t.y[0] for t in below)

    def plot(self, ax):
        """The nominal region, the corner-robust region and the tiles.

        Nominal region (light green), corner-robust region (outline) and the tiles (green =
        proven, red = refuted with its counterexample's gains as a cross, grey = undecided).

        Parameters
        ----------
        ax : matplotlib.axes.Axes
            Where to draw.

        Returns
        -------
        matplotlib.axes.Axes
            ``ax``.
        """
        if self.plane is not None:
            figures.region(ax, self.plane.k1, self.plane.k2, self.plane.nominal_stable, color="#e3f1e3",
                           label="stable, nominal plant")
            figures.region(ax, self.plane.k1, self.plane.k2, self.plane.robust_stable, color="#2f6f2f", outline=True,
                           label="stable at all 64 corners (necessary)")
        self.map.plot(ax=ax)
        figures.point(ax, self.k1n, self.k2n, label="chosen gains")
        figures.mark(ax, y=0.0, paper=False)
        if self.plane is not None:
            figures.limits(ax, x=(self.plane.k1[0], self.plane.k1[-1]), y=(self.plane.k2[0], self.plane.k2[-1]))
        _gain_labels(ax, self.i)
        figures.legend(ax, fontsize=7, loc="upper right")
        return ax


def prove_tiles(mdl: Model, i: int, tiles, *, delta: float = DELTA, max_splits: int = 4,
                plane: RobustPlane | None = None) -> GainTiles:
    """Prove or refute each gain tile of channel i for every plant of the +-delta box.

    All tiles in one :func:`workbench.robust.gain_tiles` pass (the plant box bisected up to
    ``max_splits`` levels per tile, else the tile is undecided); then the proven tiles' corners
    and centres are checked against the 64 plant corners (the necessary check that the proof
    must not contradict).

    Parameters
    ----------
    mdl : Model
        The case's model.
    i : int
        The channel, 1..6.
    tiles : sequence
        ``((k1 lo, k1 hi), (k2 lo, k2 hi))`` per tile (gains in N s/m, N/m or N m s/rad,
        N m/rad; see :func:`workbench.robust.grid_tiles`).
    delta : float, optional
        Relative half-width of the mismatch box of every factor.
    max_splits : int, optional
        Bisection levels of the plant box per tile.
    plane : RobustPlane, optional
        The plane drawn under the tiles.

    Returns
    -------
    GainTiles
        The verdicts, the time and the corner check.
    """
    import time

    g1, _, g2, _ = GAINS[i - 1]
    vals = mdl.values()
    t0 = time.perf_counter()
    tm = gain_tiles(mdl, factor_box(delta), g1, g2, tiles, max_splits=max_splits)
    elapsed = time.perf_counter() - t0
    pts = [p for t in tm.tiles if t.verdict == "stable"
           for p in [(x, y) for x in t.x for y in t.y] + [(0.5 * sum(t.x), 0.5 * sum(t.y))]]
    viol = 0
    if pts:
        coeff = mdl.function(mdl.charpoly(), free=list(FACTORS) + [g1, g2])
        cs = corners(delta)
        F = np.array([[c[f] for f in FACTORS] + [a, b] for a, b in pts for c in cs]).T
        a_ = np.array(coeff.map(F.shape[1])(*[F[k][None, :] for k in range(F.shape[0])]), dtype=float).T
        bad = (routh_counts(a_) > 0).reshape(len(pts), len(cs))
        viol = int(np.sum(np.any(bad, axis=1)))
    return GainTiles(i=i, k1n=float(vals[g1]), k2n=float(vals[g2]), map=tm, plane=plane, time_s=elapsed,
                     corner_violations=viol, points_checked=len(pts))


def _meff(mdl: Model, corner: dict) -> np.ndarray:
    body, mounts = nominal_body()
    pb, _ = perturbed(body, mounts, corner)
    M = mount_matrices(pb, mounts).M
    N = mount_matrices(body, mounts).M
    return M - (N - np.diag(np.diag(N)))


def _affine_parts(coeff, pts: list[dict]) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """P(s) = P0(s) + (k1 s + k2) Q(s): P0 at k = (0, 0), Q = P(0, 1) - P0 (exact: P is affine)."""
    F = np.array([[p[f] for f in FACTORS] for p in pts]).T
    n = len(pts)
    fm = coeff.map(n)
    rows = [F[i][None, :] for i in range(F.shape[0])]
    a0 = np.array(fm(*rows, np.zeros((1, n)), np.zeros((1, n))), dtype=float)
    a1 = np.array(fm(*rows, np.zeros((1, n)), np.ones((1, n))), dtype=float)
    P0 = [a0[:, j] for j in range(n)]
    Q = []
    for j in range(n):
        q = a1[:, j] - a0[:, j]
        Q.append(q[1:])           # degree n - 2 cofactor (leading entry is 0)
    return P0, Q


def _k2_min_on_line(P0: np.ndarray, Q: np.ndarray, k1: float) -> float:
    """The largest crossing value of k2 along the line k_i1 = k1 (real or complex), i.e. the
    smallest k2 above which this plant has no further crossing."""
    from scipy.optimize import brentq

    cands = [-P0[-1] / Q[-1]]
    scale = _root_scale(P0)
    w = np.geomspace(scale * 1e-3, scale * 1e3, 6000)

    def g(wv):
        G = -np.polyval(P0, 1j * wv) / np.polyval(Q, 1j * wv)
        return G.imag / wv - k1

    gv = g(w)
    for j in np.flatnonzero(np.sign(gv[:-1]) * np.sign(gv[1:]) < 0):
        if not (np.isfinite(gv[j]) and np.isfinite(gv[j + 1])) or abs(gv[j] - gv[j + 1]) > 1e3 * (abs(k1) + 1):
            continue  # a pole of G (Q(jw) = 0), not a crossing
        ws = brentq(g, w[j], w[j + 1], xtol=1e-14)
        cands.append(float((-np.polyval(P0, 1j * ws) / np.polyval(Q, 1j * ws)).real))
    return float(max(cands))


def _root_scale(a: np.ndarray) -> float:
    r = np.abs(np.roots(a))
    r = r[r > 0]
    return float(np.exp(np.mean(np.log(r)))) if r.size else 1.0


def _stable_at_corners_point(rp: RobustPlane) -> bool:
    return rp.k2n > rp.k2_min_robust


def _corner_label(c: dict) -> str:
    return "".join("+" if v > 1 else "-" for v in c.values())


@dataclass(kw_only=True)
class RobustStudy:
    """The +-DELTA plant box: the proof at the chosen gains, the radius, proven gain tiles,
    corner eigenvalues and the corners' exact boundaries in the gain planes."""

    min_meff_eig: float
    unstable_corners: int
    unstable_corners_slow: int
    k42_slow: float
    K44: float
    planes: list[RobustPlane]
    proof: RobustResult                 # the chosen gains over the +-DELTA factor box
    radius: StabilityRadius             # relative half-width of the factor box proven stable
    radius_max_real: float | None       # largest Re of the counterexample beyond the radius [1/s]
    tiles: GainTiles
    radius_tol: float = 0.5

    @property
    def nominal_design_robust(self) -> bool:
        """The chosen gains are PROVEN stable for every plant of the box (certificate)."""
        return self.proof.verdict == "stable"

    def summary(self) -> dict:
        """This section's keys of summary.json.

        Returns
        -------
        dict
            JSON-ready values in SI units, merged into ``summary.json``.
        """
        return {"unstable_corners": int(self.unstable_corners),
                "unstable_corners_rotations_at_8Hz": int(self.unstable_corners_slow),
                "k2_min_robust": {f"k{rp.i}2": rp.k2_min_robust for rp in self.planes},
                "k2_nominal": {f"k{rp.i}2": rp.k2n for rp in self.planes},
                "nominal_design_robust": bool(self.nominal_design_robust),
                "robust_area_ratio": {f"channel{rp.i}": float(np.mean(rp.robust_stable) / np.mean(rp.nominal_stable))
                                      for rp in self.planes},
                "robust_proof": {"verdict": self.proof.verdict, "boxes": self.proof.boxes_examined,
                                 "time_s": self.proof.time_s, "delta": DELTA},
                "stability_radius": float(self.radius), "stability_radius_bracket": list(self.radius.bracket),
                "stability_radius_counterexample": self.radius.counterexample,
                "proven_tiles": {f"channel{self.tiles.i}": self.tiles.counts() | {"time_s": self.tiles.time_s}},
                "proven_region": {f"channel{self.tiles.i}": {
                    "k2_min_proven": self.tiles.k2_min_proven(), "k2_min_corners": self._plane4().k2_min_robust,
                    "proven_points_unstable_at_a_corner": self.tiles.corner_violations,
                    "proven_points_checked": self.tiles.points_checked}}}

    def _plane4(self) -> RobustPlane:
        return next(rp for rp in self.planes if rp.i == self.tiles.i)

    def claims(self) -> list[Claim]:
        """This section's claims, verdicts computed from its numbers.

        Returns
        -------
        list of Claim
            Each with its reference (paper, target or self-check).
        """
        why = ("the law cancels the NOMINAL stiffness, the mismatch acts as a negative stiffness; robust_stability "
               f"over the six plant factors in [{1 - DELTA:g}, {1 + DELTA:g}] ({self.proof.boxes_examined} boxes, "
               "Bernstein enclosures with bounded rounding)")
        return [Claim("eq17_model_error", f"(17) under a +-{DELTA:.0%} plant error: the chosen gains are stable for "
                      "every plant of the box (beyond the paper)", "the chosen gains of eq. (17) under a plant error",
                      "stable", self.proof.verdict, comparison="identity", reference="target",
                      reading=f"target: stability over the +-{DELTA:.0%} box the case chose for the plant/nominal "
                              f"mismatch; {why}"),
                Claim("eq17_model_error_radius", "stability radius of the chosen gains in the plant factors "
                      f"(relative half-width) reaches the +-{DELTA:.0%} asked for (beyond the paper)",
                      "the chosen gains of eq. (17) under a plant error", DELTA, float(self.radius), "", "ge",
                      reference="target",
                      reading=f"target: the +-{DELTA:.0%} the case chose for the plant/nominal mismatch (the paper "
                              f"gives none); stability_radius by bisection, bracket {self.radius.bracket[0]:.3g} .. "
                              f"{self.radius.bracket[1]:.3g} (coarse: bisection tolerance {self.radius_tol:g} of "
                              "r_max, to keep the report fast)")] + self._tile_claims()

    def _tile_claims(self) -> list[Claim]:
        t, rp = self.tiles, self._plane4()
        # no proven point checked: nothing is shown (None disagrees, never a vacuous 0 == 0)
        viol = t.corner_violations if t.points_checked > 0 else None
        out = [Claim("eq17_tiles_inside_corner_region", f"channel {t.i}: the gain tiles proven for every plant of the "
                     f"+-{DELTA:.0%} box lie inside the region stable at all 64 corners (points of proven tiles "
                     "unstable at some corner; beyond the paper)", "the gain tiles proven for eq. (17)", 0, viol, "",
                     "identity", reference="self-check", reading=f"{t.points_checked} points (corners and centres of the proven tiles) against "
                     "the 64 plant corners by exact Routh counts: the corner check is necessary only, so a proof "
                     "outside it would be wrong")]
        # always present: a tile proof that is lost must show as a disagreeing claim (None), not vanish
        k2p = t.k2_min_proven()
        out.append(Claim("eq17_tiles_extent", f"channel {t.i}: the proven region (column through the chosen k_{t.i}1) "
                         "reaches down to k_{i}2 = {v} N m/rad, not below the corner bound (beyond the paper)".format(
                             i=t.i, v="(none: the tile of the chosen gains is not proven)" if k2p is None
                             else f"{k2p:.4g}"),
                         "the gain tiles proven for eq. (17)", rp.k2_min_robust, k2p, "N m/rad", "ge",
                         reference="self-check",
                         reading=f"corner bound {rp.k2_min_robust:.4g} N m/rad = exact crossings of the 64 corners "
                                 f"along k_{t.i}1 = {rp.k1n:.4g}; the tiles' lower edge can only be above it"
                                 + ("" if k2p is None else
                                    f" (ratio {k2p / rp.k2_min_robust:.3f}: the gap is the tile resolution)")))
        return out

    def report(self, rep) -> None:
        """Lay out this section's block.

        Parameters
        ----------
        rep : workbench.report.Report
            The case's report.
        """
        rep.heading(f"Law built from the nominal model, plant off by up to +-{DELTA:.0%}")
        rep.text(f"Box: the {len(FACTORS)} plant factors {', '.join(FACTORS)} in [{1 - DELTA}, {1 + DELTA}] "
                 f"({2 ** len(FACTORS)} corners; the moments of inertia are scaled together because independent "
                 "+-20 % on I_x, I_y, I_z violates the triangle inequality I_z <= I_x + I_y of this flat body at some "
                 "corners, which the library rejects as a non-physical inertia tensor). The effective mass matrix "
                 f"M - N^ stays positive definite at every corner (smallest eigenvalue {self.min_meff_eig:.4g}), so "
                 "the law with acceleration feedback stays realisable. With stiffness cancelled by the NOMINAL K^, a "
                 "softer plant leaves a negative stiffness K - K^ that the gains k_i2 must overcome, and the residual "
                 "coupling moves the complex boundary.")
        p = self.proof
        rep.text(f"**Proof at the chosen gains.** `workbench.robust.robust_stability` over the whole box (12th-order "
                 f"characteristic polynomial, six parameters): verdict **{p.verdict}** in {p.time_s:.2g} s "
                 f"({p.boxes_examined} boxes, proven by "
                 + ", ".join(f"{k} ({v})" for k, v in p.method.items() if v)
                 + "). This is a certificate for every plant of the box, not only for the corners or a sample "
                 "(non-multilinear dependence can be unstable inside a box whose corners are all stable). "
                 f"**Stability radius** of the chosen gains: every plant with all six factors within 1 +- "
                 f"{float(self.radius):.3g} is proven stable (bisection bracket {self.radius.bracket[0]:.3g} .. "
                 f"{self.radius.bracket[1]:.3g}, coarse tolerance to keep the report fast)"
                 + (f"; first unstable plant found beyond: "
                    + ", ".join(f"{k} = {v:.3g}" for k, v in self.radius.counterexample.items())
                    + f" (largest real part {self.radius_max_real:.3g} 1/s by eigenvalues)"
                    if self.radius.counterexample else "") + ".")
        rep.text(f"Eigenvalue check over the corners: with the design gains {self.unstable_corners} corners are "
                 f"unstable; with the rotational channels also placed at 8 Hz {self.unstable_corners_slow} corners are "
                 f"unstable: then k_42 = {self.k42_slow:.4g} N m/rad is below {DELTA:.0%} of the cancelled rotational "
                 f"stiffness K_44 = {self.K44:.4g} N m/rad. This is why the rotational channels are placed at 16 Hz.")
        t = self.tiles
        c = t.counts()
        with rep.axes("robust_tiles", f"Channel {t.i}: gain tiles proven stable for every gain of the tile and every "
                      f"plant of the +-{DELTA:.0%} box (green), refuted (red; cross: the unstable plant's gains, "
                      "eigenvalues confirm), undecided at the budget (grey); light green: stable for the nominal plant; "
                      "dashed: stable at all 64 corners (necessary only); star: the chosen gains.", key=True) as ax:
            t.plot(ax=ax)
        rep.table(["k_41 range", "k_42 range", "verdict", "plant sub-boxes", "how"],
                  [[f"{a1:.4g} .. {b1:.4g}", f"{a2:.4g} .. {b2:.4g}", tl.verdict, tl.pieces, tl.detail]
                   for (a1, b1), (a2, b2), tl in t.tiles],
                  f"Gain tiles of channel {t.i} ({c['stable']} proven, {c['unstable']} refuted, {c['undecided']} "
                  f"undecided; {t.time_s:.1f} s for all, {t.map.cells} frequency cells on {t.map.subboxes} plant "
                  f"sub-boxes). `workbench.robust.gain_tiles`: zero exclusion with the gains entering affinely (their "
                  "Bernstein coefficients are the tile's corners), the plant box's Bernstein transform and each "
                  "frequency cell shared by all tiles; the points of the proven tiles are all stable at the 64 plant "
                  f"corners ({t.corner_violations} of {t.points_checked} are not).")
        with rep.axes("robust_maps", f"Stable gains for the nominal plant (light) and for every corner of the "
                      f"+-{DELTA:.0%} box (dark; a necessary condition), with the exact D-decomposition boundaries of "
                      "the corners that cut the nominal region most; star: the nominal design.", nrows=2, ncols=3,
                      size=(15, 8.5),
                      titles=[f"channel {rp.i}: light = nominal, dark = every corner stable" for rp in self.planes]
                      ) as axes:
            for rp, ax in zip(self.planes, axes.ravel()):
                rp.plot(ax=ax)
        rep.table(["channel", "k_i1 nominal", "k_i2 nominal", "min k_i2 stable at all corners (at nominal k_i1)",
                   "ratio to nominal k_i2", "corner-robust area / nominal area"],
                  [[f"{rp.i}", f"{rp.k1n:.4g}", f"{rp.k2n:.4g}", f"{rp.k2_min_robust:.4g}",
                    f"{rp.k2_min_robust / rp.k2n:.3f}",
                    f"{np.mean(rp.robust_stable) / max(np.mean(rp.nominal_stable), 1e-12):.3f}"] for rp in self.planes],
                  "Necessary conditions from the corners in the gain planes (exact crossings along k_i1 = nominal from "
                  "the corners' D-curves; areas on the grid)")


ORDER = 20


#: channel 4 tiles ((k41 range), (k42 range)) as multiples of the chosen gains, full and quick runs:
#: a column through the chosen k41 (the corner bound on k42 is at 0.33 of the chosen k42) and a row
#: below the chosen gains across k41
TILES = {"full": [((0.9, 1.1), (a, b)) for a, b in zip((0.0, 0.2, 0.35, 0.5, 0.75, 1.0, 1.25),
                                                       (0.2, 0.35, 0.5, 0.75, 1.0, 1.25, 1.5))]
                 + [((a, b), (0.75, 1.0)) for a, b in ((0.6, 0.9), (1.1, 1.7))],   # a row
         "quick": [((0.9, 1.1), (0.0, 0.25)), ((0.9, 1.1), (0.9, 1.1))]}   # one refuted, one proven


def study(results, needs: dict, *, quick: bool = False, overrides: dict | None = None, wc_slow: float = 2 * np.pi * 8.0,
          zeta: float = 0.7) -> RobustStudy:
    """The section's robustness studies.

    The proof and radius at the chosen gains, the channel-4 gain tiles, the corners and the
    six corner-robust gain planes (coarser and fewer with ``quick``).

    Parameters
    ----------
    results : Results
        The case's results (its ``model``: the case's model at the parameters used).
    needs : dict
        Unused (this section needs no other section).
    quick : bool, optional
        Coarser corner planes (31 points instead of 61, the exact boundaries of the one corner
        that cuts most instead of three), two gain tiles instead of nine and a budget of 10
        boxes instead of 25 per trial of the radius bisection (a trial box not decided within
        it counts as not proven).
    overrides : dict, optional
        The case's parameter overrides (the model already carries them).
    wc_slow : float, optional
        Channel frequency [rad/s] of the slower rotational gains whose corner count is reported.
    zeta : float, optional
        Damping ratio of those slower gains.

    Returns
    -------
    RobustStudy
        The section's result (``summary``, ``claims``, ``report``).
    """
    mdl = results.model
    cs = corners()
    me = min(float(np.linalg.eigvalsh(_meff(mdl, c)).min()) for c in cs)
    vals = mdl.values()
    diag = [vals["m"]] * 3 + [vals["Ix"], vals["Iy"], vals["Iz"]]
    slow = {}
    for (g1, _, g2, _), d in list(zip(GAINS, diag))[3:]:
        slow |= {g1: 2 * zeta * wc_slow * d, g2: wc_slow ** 2 * d}
    bad_slow = sum(mdl.spectral_abscissa(**c, **slow) >= 0 for c in cs)
    bad = sum(mdl.spectral_abscissa(**c) >= 0 for c in cs)
    body, mounts = nominal_body(**{k: v for k, v in vals.items() if k in ("m", "Ix", "Iy", "Iz", "Ixy", "Ixz", "Iyz")
                                   or k.split("_")[0] in ("x", "y", "z", "Cx", "Cy", "Cz", "bx", "by", "bz")})
    K44 = float(mount_matrices(body, mounts).K[3, 3])
    planes = [robust_plane(mdl, i, n=31 if quick else 61, n_boundaries=1 if quick else 3) for i in range(1, 7)]
    proof = robust_stability(mdl, factor_box(), max_boxes=2000, tol=1e-2)
    rtol = 0.5
    radius = stability_radius(mdl, FACTORS, r_max=0.4, tol=rtol, max_boxes=10 if quick else 25)
    rmr = None
    if radius.counterexample is not None:
        rmr = float(np.max(np.linalg.eigvals(mdl.numeric(**radius.counterexample)[0]).real))
    g1, _, g2, _ = GAINS[3]
    tiles = prove_tiles(mdl, 4, [((a1 * vals[g1], b1 * vals[g1]), (a2 * vals[g2], b2 * vals[g2]))
                                 for (a1, b1), (a2, b2) in TILES["quick" if quick else "full"]], plane=planes[3])
    return RobustStudy(min_meff_eig=me, unstable_corners=int(bad), unstable_corners_slow=int(bad_slow),
                       k42_slow=slow["k42"], K44=K44, planes=planes, proof=proof, radius=radius, radius_max_real=rmr,
                       tiles=tiles, radius_tol=rtol)


def _gain_labels(ax, i: int) -> None:
    unit1, unit2 = ("N s/m", "N/m") if i <= 3 else ("N m s/rad", "N m/rad")
    figures.axes_labels(ax, f"k{i}1", unit1, f"k{i}2", unit2)
