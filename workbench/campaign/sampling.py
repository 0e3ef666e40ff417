"""Points of the unit cube for a campaign: scrambled Sobol (default), Latin hypercube, or
pseudo-random, reproducible from a seed.

Row ``i`` of :func:`unit_samples` is sample ``i`` of the campaign whatever the batching,
the number of workers or an interruption, which is what makes a resumed or distributed
campaign equal to a serial one. :class:`SampleRule` gives the parameter values of any rows
(on a worker: only its batch's rows of the Sobol sequence are drawn), so that a task carries
sample indices, not values.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .interrupts import deferred

__all__ = ["SAMPLERS", "SampleRule", "unit_samples", "sample_seed"]

SAMPLERS = ("sobol", "lhs", "random")


def unit_samples(n: int, d: int, seed: int, sampler: str = "sobol", rows: np.ndarray | None = None) -> np.ndarray:
    """Points of the unit cube [0, 1)^d for a campaign.

    ``sobol``: scrambled Sobol (scipy.stats.qmc), the first n points of the sequence
    (balance properties hold for powers of two; any n is accepted). Ctrl-C is held back
    until the points are drawn (scipy's Sobol, interrupted while it loads its tables,
    would return identical points).

    Parameters
    ----------
    n : int
        Number of points of the campaign.
    d : int
        Dimension (the number of sampled parameters).
    seed : int
        Seed of the scrambling or of the generator.
    sampler : {"sobol", "lhs", "random"}
        Scrambled Sobol, Latin hypercube or pseudo-random.
    rows : numpy.ndarray, optional
        Row indices in [0, n): only those points, in that order (for ``sobol`` only the
        points from the smallest to the largest index are drawn). Default: all n.

    Returns
    -------
    numpy.ndarray
        Shape (n, d), or (len(rows), d); row i is sample i whatever the batching.

    Raises
    ------
    ValueError
        An unknown sampler, or ``rows`` outside [0, n).
    """
    if sampler not in SAMPLERS:
        raise ValueError(f"sampler must be one of {', '.join(SAMPLERS)}, got {sampler!r}")
    if rows is not None:
        rows = np.asarray(rows)
        if rows.ndim != 1 or (rows.size and (not np.issubdtype(rows.dtype, np.integer) or rows.min() < 0
                                             or rows.max() >= n)):
            raise ValueError(f"rows must be sample indices in [0, {n}), a 1-D integer array")
        rows = rows.astype(np.int64, copy=False)
    count = n if rows is None else len(rows)
    if d == 0:
        return np.zeros((count, 0))
    from scipy.stats import qmc

    with deferred():
        if sampler != "sobol":
            u = qmc.LatinHypercube(d, seed=seed).random(n) if sampler == "lhs" else np.random.default_rng(seed).random((n, d))
            return u if rows is None else u[rows]
        if count == 0:
            return np.zeros((0, d))
        first = 0 if rows is None else int(rows.min())
        last = n - 1 if rows is None else int(rows.max())
        engine = qmc.Sobol(d, scramble=True, seed=seed)
        if first:
            u = engine.fast_forward(first).random(last - first + 1)
        else:   # the first point alone, so that scipy's power-of-two warning does not apply
            u = np.vstack([engine.random(1), engine.random(last)])
        return u if rows is None else u[rows - first]


@dataclass(frozen=True)
class SampleRule:
    """How a campaign's parameter values follow from the sample indices: the unit points of
    :func:`unit_samples` mapped through each parameter's tolerance (its inverse CDF).

    Picklable and small: sent to every worker once, it gives each batch its values there.

    Parameters
    ----------
    samples : int
        Number of samples of the campaign.
    seed : int
        The campaign seed.
    sampler : str
        As for :func:`unit_samples`.
    names : sequence of str
        The sampled parameters (columns of the values).
    tolerances : sequence of Distribution
        Their bound distributions, in the order of ``names``.
    nominal : sequence of float
        Their nominal values [the parameters' units].
    """

    samples: int
    seed: int
    sampler: str
    names: tuple
    tolerances: tuple
    nominal: tuple
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    def values(self, rows: np.ndarray | None = None) -> np.ndarray:
        """The sampled parameter values of ``rows`` (sample indices; default all).

        Parameters
        ----------
        rows : numpy.ndarray, optional
            Sample indices in [0, samples).

        Returns
        -------
        numpy.ndarray
            Shape (len(rows), len(names)), in the parameters' units.
        """
        if self.sampler != "sobol":   # the whole set is one draw: kept after the first batch
            if "all" not in self._cache:
                self._cache["all"] = self._map(unit_samples(self.samples, len(self.names), self.seed, self.sampler))
            return self._cache["all"].copy() if rows is None else self._cache["all"][rows]
        return self._map(unit_samples(self.samples, len(self.names), self.seed, self.sampler, rows))

    def _map(self, u: np.ndarray) -> np.ndarray:
        if not self.names:
            return u
        return np.column_stack([d.values(u[:, c], v) for c, (d, v) in enumerate(zip(self.tolerances, self.nominal))])

    def __getstate__(self):
        return {k: getattr(self, k) for k in ("samples", "seed", "sampler", "names", "tolerances", "nominal")}

    def __setstate__(self, state):
        for k, v in state.items():
            object.__setattr__(self, k, v)
        object.__setattr__(self, "_cache", {})


def sample_seed(seed: int, index: int) -> int:
    """An independent 32-bit seed for the random excitation of one sample.

    Parameters
    ----------
    seed : int
        The campaign seed.
    index : int
        The sample index.

    Returns
    -------
    int
        ``SeedSequence(seed, spawn_key=(index,))``'s first 32-bit word.
    """
    return int(np.random.SeedSequence(seed, spawn_key=(int(index),)).generate_state(1)[0])
