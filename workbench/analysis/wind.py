"""Wind-gust spectra and gust synthesis (seed 002 sec. 4: the RT-70 under Davenport gusts).

* :func:`davenport_psd`: Davenport's (1961) one-sided spectrum of the along-wind gust speed,
  ``f S(f) = 4 kappa V10^2 x^2 / (1 + x^2)^(4/3)``, ``x = 1200 f / V10`` (f in Hz, V10 the
  mean speed at 10 m [m/s], kappa the surface drag coefficient).
* :func:`davenport_variance`: its exact integral over a band, ``6 kappa V10^2 [(1 + x1^2)^(-1/3)
  - (1 + x2^2)^(-1/3)]`` (``6 kappa V10^2`` over all frequencies).
* :func:`synthesize_gust` / :func:`davenport_gust`: a gust-speed time history as a sum of
  cosines with random phases on log-spaced lines (Shinozuka), each line carrying ``S df``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..params import ParameterError, check_positive

__all__ = ["davenport_psd", "davenport_variance", "Gust", "synthesize_gust", "davenport_gust"]


def davenport_psd(f, wind_speed: float, surface_drag: float) -> np.ndarray:
    """Davenport one-sided PSD of the gust speed, ``S(f) = 4 kappa V10^2 x^2 / (f (1 + x^2)^(4/3))``.

    With ``x = 1200 f / V10`` (Davenport 1961; seed 002 sec. 4).

    Parameters
    ----------
    f : array_like
        Frequencies [Hz] (> 0).
    wind_speed : float
        Mean wind speed at 10 m, V10 [m/s] (> 0).
    surface_drag : float
        Surface drag coefficient kappa (> 0).

    Returns
    -------
    ndarray
        PSD [(m/s)^2/Hz], the shape of ``f``.

    Raises
    ------
    ParameterError
        For a frequency <= 0 or NaN, or a non-positive speed or drag coefficient.
    """
    f = np.asarray(f, float)
    if np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise ParameterError("davenport_psd: frequencies f must be finite and > 0 Hz")
    V = check_positive("wind_speed", wind_speed)
    k = check_positive("surface_drag", surface_drag)
    x = 1200.0 * f / V
    return 4.0 * k * V ** 2 * x ** 2 / (f * (1.0 + x ** 2) ** (4.0 / 3.0))


def davenport_variance(wind_speed: float, surface_drag: float, f_min: float = 0.0,
                       f_max: float = np.inf) -> float:
    """Gust-speed variance in the band ``f_min..f_max``, in closed form.

    ``6 kappa V10^2 [(1 + x1^2)^(-1/3) - (1 + x2^2)^(-1/3)]`` with ``x = 1200 f / V10``.

    Parameters
    ----------
    wind_speed : float
        Mean wind speed at 10 m, V10 [m/s] (> 0).
    surface_drag : float
        Surface drag coefficient kappa (> 0).
    f_min, f_max : float, optional
        The band [Hz] (default: all frequencies, ``6 kappa V10^2``).

    Returns
    -------
    float
        The variance [(m/s)^2].

    Raises
    ------
    ParameterError
        Unless ``0 <= f_min < f_max``, or for a non-positive speed or drag coefficient.
    """
    V = check_positive("wind_speed", wind_speed)
    k = check_positive("surface_drag", surface_drag)
    if not (f_min >= 0 and f_max > f_min) or np.isnan(f_max):
        raise ParameterError(f"band must satisfy 0 <= f_min < f_max, got {f_min!r}..{f_max!r} Hz")
    g = lambda f: 0.0 if np.isinf(f) else (1.0 + (1200.0 * f / V) ** 2) ** (-1.0 / 3.0)  # noqa: E731
    return float(6.0 * k * V ** 2 * (g(f_min) - g(f_max)))


@dataclass
class Gust:
    """A synthesised gust speed and the spectral lines it is made of.

    Attributes
    ----------
    t
        Times [s].
    u
        Gust speed [m/s] at ``t``.
    f
        Line frequencies [Hz].
    S
        The PSD at the lines [(m/s)^2/Hz].
    df
        Line widths [Hz].
    """

    t: np.ndarray
    u: np.ndarray
    f: np.ndarray
    S: np.ndarray
    df: np.ndarray

    @property
    def variance_lines(self) -> float:
        """``sum S df``: the variance the lines carry (the band integral of the spectrum)."""
        return float(np.sum(self.S * self.df))

    def plot(self, ax=None, **kwargs):
        """The gust speed against time.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw (default: a new figure).
        **kwargs
            Passed to ``ax.plot``.

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 3))
        ax.plot(self.t, self.u, **kwargs)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("gust speed [m/s]")
        ax.grid(True, alpha=0.3)
        return ax


_GUST_BLOCK = 1024     # times per block of the synthesis


def synthesize_gust(t, psd: Callable[[np.ndarray], np.ndarray], f_min: float, f_max: float,
                    seed: int = 0, lines: int = 600) -> Gust:
    """``u(t) = sum_k sqrt(2 S(f_k) df_k) cos(2 pi f_k t + phi_k)`` (Shinozuka's sum of cosines).

    Parameters
    ----------
    t : array_like
        Times [s], finite, 1-D.
    psd : callable
        One-sided PSD ``S(f)`` [unit^2/Hz] of f [Hz].
    f_min, f_max : float
        The band [Hz], split into ``lines`` log-spaced bands (a line at each geometric centre).
    seed : int, optional
        Seed of ``numpy.random.default_rng`` for the uniform phases.
    lines : int, optional
        Number of lines (>= 1).

    Returns
    -------
    Gust
        The time history and its lines.

    Raises
    ------
    ParameterError
        For a bad band, ``lines`` or ``t``, too large a synthesis (``t.size * lines > 2e8``),
        or a ``psd`` returning negative, NaN or misshaped values.
    """
    f_min, f_max = check_positive("f_min", f_min), check_positive("f_max", f_max)
    if not f_min < f_max:
        raise ParameterError(f"gust band: f_min ({f_min:g} Hz) must be below f_max ({f_max:g} Hz)")
    if int(lines) != lines or lines < 1:
        raise ParameterError(f"lines must be a whole number >= 1, got {lines!r}")
    lines = int(lines)
    t = np.asarray(t, float)
    if t.ndim != 1 or not np.all(np.isfinite(t)):
        raise ParameterError("t must be a finite 1-D array of times [s]")
    if t.size * lines > 2e8:
        raise ParameterError(f"{t.size} times x {lines} lines is too large to synthesise at once; "
                             "split t into chunks (the same seed gives the same phases)")
    edges = np.geomspace(f_min, f_max, lines + 1)
    f = np.sqrt(edges[1:] * edges[:-1])
    df = np.diff(edges)
    S = np.asarray(psd(f), float)
    if S.shape != f.shape or np.any(~np.isfinite(S)) or np.any(S < 0):
        raise ParameterError("psd(f) must return finite values >= 0, one per frequency")
    phase = np.random.default_rng(seed).uniform(0, 2 * np.pi, lines)
    amp = np.sqrt(2 * S * df)
    u = np.empty(t.size)
    for i in range(0, t.size, _GUST_BLOCK):     # blocks of times: the same row sums, no t.size x lines array
        tb = t[i:i + _GUST_BLOCK]
        u[i:i + _GUST_BLOCK] = (amp[None, :] * np.cos(2 * np.pi * tb[:, None] * f[None, :] + phase[None, :])).sum(axis=1)
    return Gust(t, u, f, S, df)


def davenport_gust(t, wind_speed: float, surface_drag: float, f_min: float, f_max: float,
                   seed: int = 0, lines: int = 600) -> Gust:
    """Gust speed on ``t`` from Davenport's spectrum between ``f_min`` and ``f_max``.

    Parameters
    ----------
    t : array_like
        Times [s].
    wind_speed : float
        Mean wind speed at 10 m, V10 [m/s] (> 0).
    surface_drag : float
        Surface drag coefficient kappa (> 0).
    f_min, f_max : float
        The band [Hz].
    seed : int, optional
        Seed of the random phases.
    lines : int, optional
        Number of spectral lines.

    Returns
    -------
    Gust
        As :func:`synthesize_gust` with :func:`davenport_psd`.
    """
    check_positive("wind_speed", wind_speed)
    check_positive("surface_drag", surface_drag)
    return synthesize_gust(t, lambda f: davenport_psd(f, wind_speed, surface_drag), f_min, f_max, seed, lines)
