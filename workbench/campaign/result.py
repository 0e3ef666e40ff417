"""The result of a campaign: the samples table and the statistics a designer asks for.

:class:`CampaignResult` holds the table (pandas DataFrame: ``sample``, the sampled
parameters, the outputs, ``error``), the yield of a condition with its Wilson score
interval (Wilson 1927; Agresti & Coull 1998, eq. 2), quantiles, a sensitivity ranking by
Spearman rank correlation, and the plots (histograms; the two most influential
parameters coloured by the verdict).
"""
from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from .interrupts import interrupt_count, interrupted_since

__all__ = ["CampaignResult", "YieldEstimate", "Sensitivity", "wilson_interval", "load_parts", "DamagedPartWarning",
           "condition_mask", "DAMAGED_SUFFIX", "read_parts", "damaged_part"]

DAMAGED_SUFFIX = ".damaged"
"""Suffix given to a Parquet part that cannot be read when it is set aside."""


class DamagedPartWarning(UserWarning):
    """A Parquet part of a campaign folder cannot be read (truncated or damaged)."""


def load_parts(parts_dir: str | os.PathLike, set_aside: bool = False) -> list:
    """The finished batches of a campaign folder, one DataFrame per Parquet part.

    Unfinished temporary files (``.part-*.tmp``) are ignored. A part that cannot be read
    (truncated by a crash, damaged on disk) or lacks the ``sample`` and ``error`` columns is
    named in a :class:`DamagedPartWarning` and left out, so its samples count as missing.

    Parameters
    ----------
    parts_dir : path-like
        The ``parts`` folder of a campaign folder.
    set_aside : bool
        Rename each damaged part to ``NAME.parquet.damaged`` (kept, never deleted), so that
        a resumed run recomputes its samples and no later read trips on it again. Only for
        a caller that holds the folder's lock (a running campaign).

    Returns
    -------
    list of pandas.DataFrame
        The parts that read, in the order of their names (by first sample).
    """
    return [df for _, df in read_parts(parts_dir, set_aside)]


def read_parts(parts_dir: str | os.PathLike, set_aside: bool = False) -> list:
    """:func:`load_parts` with each part's path: a list of ``(path, DataFrame)``.

    Parameters
    ----------
    parts_dir : path-like
        The ``parts`` folder of a campaign folder.
    set_aside : bool
        As for :func:`load_parts`.

    Returns
    -------
    list of (pathlib.Path, pandas.DataFrame)
    """
    import pandas as pd
    import pyarrow as pa

    frames = []
    for path in sorted(Path(parts_dir).glob("part-*.parquet")):
        sigints = interrupt_count()
        try:
            df = pd.read_parquet(path)
            problem = None if {"sample", "error"} <= set(df.columns) else "no 'sample' and 'error' columns"
        except (OSError, ValueError, pa.ArrowException) as exc:
            if interrupted_since(sigints, exc):   # a read cut short by Ctrl-C: the part is sound
                raise KeyboardInterrupt from exc
            problem = f"{type(exc).__name__}: {exc}"
        if problem is None:
            frames.append((path, df))
            continue
        damaged_part(path, problem, set_aside, "its samples are computed again", stacklevel=2)
    return frames


def damaged_part(path: Path, problem: str, set_aside: bool, consequence: str, what: str = "campaign part",
                 stacklevel: int = 2) -> None:
    """Report a part that cannot be read (a :class:`DamagedPartWarning` naming it) and,
    with ``set_aside``, rename it to ``NAME.damaged`` (kept, never deleted).

    Parameters
    ----------
    path : pathlib.Path
        The part.
    problem : str
        Why it cannot be read.
    set_aside : bool
        Rename it (only for the holder of the folder's lock).
    consequence : str
        What happens to its content (``"its samples are computed again"``).
    what : str
        What the file is, for the message.
    stacklevel : int
        Passed to :func:`warnings.warn`.
    """
    note = "left out"
    if set_aside:
        target = _free_name(path.with_name(path.name + DAMAGED_SUFFIX))
        os.replace(path, target)
        note = f"set aside as {target.name}; {consequence}"
    warnings.warn(f"{what} {path} cannot be read ({problem}): {note}", DamagedPartWarning, stacklevel=stacklevel + 1)


def _free_name(path: Path) -> Path:
    k, cand = 1, path
    while os.path.lexists(cand):
        k += 1
        cand = path.with_name(f"{path.name}.{k}")
    return cand


def condition_mask(table, condition: "str | Callable") -> tuple[np.ndarray, str]:
    """Which rows of a samples table meet a yield condition.

    Parameters
    ----------
    table : pandas.DataFrame
        A samples table (``sample``, parameters, outputs, ``error``).
    condition : str or callable
        An output column (a row passes where it is > 0.5, e.g. ``stable``), a pandas query
        text over the columns (``"spectral_abscissa < -1"``), or a function of the table
        returning a boolean Series.

    Returns
    -------
    mask : numpy.ndarray of bool
        One entry per row (NaN never passes).
    label : str
        The condition's name for reports.

    Raises
    ------
    ValueError
        The query names a column the table does not have (the message lists the columns),
        or is not a valid query.
    TypeError
        ``condition`` is neither a text nor a function.
    """
    t = table
    if callable(condition):
        return np.asarray(condition(t), dtype=bool), getattr(condition, "__name__", "condition")
    if not isinstance(condition, str):
        raise TypeError(f"condition must be a column name, a query text or a function, got {condition!r}")
    if condition in t.columns:
        return t[condition].to_numpy(dtype=float) > 0.5, condition
    from pandas.errors import UndefinedVariableError

    columns = ", ".join(map(str, t.columns))
    try:
        res = t.eval(condition)
    except UndefinedVariableError as exc:
        name = str(exc).split("'")[1] if str(exc).count("'") >= 2 else str(exc)
        raise ValueError(f"condition {condition!r}: unknown column {name!r}; the columns are {columns}") from None
    except (SyntaxError, ValueError, TypeError, KeyError, AttributeError) as exc:
        raise ValueError(f"condition {condition!r} is not a valid query over the columns {columns} "
                         f"({type(exc).__name__}: {exc})") from None
    mask = np.asarray(res, dtype=bool)
    if mask.shape != (len(t),):
        raise ValueError(f"condition {condition!r} must give one truth value per sample, got shape {mask.shape}")
    return mask, condition


def wilson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion k/n (Wilson 1927; Newcombe 1998, method 3).

    ``(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`` with ``p = k/n`` and ``z``
    the normal quantile of ``(1 + confidence) / 2``.

    Parameters
    ----------
    k : int
        Successes, 0 <= k <= n.
    n : int
        Trials (NaN bounds when n <= 0).
    confidence : float
        Confidence level in (0, 1).

    Returns
    -------
    low, high : float
        The interval, within [0, 1].

    Raises
    ------
    ValueError
        ``confidence`` outside (0, 1), or ``k`` outside 0..n.
    """
    from scipy.special import ndtri

    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    if n <= 0:
        return (float("nan"), float("nan"))
    if not 0 <= k <= n:
        raise ValueError(f"wilson_interval: k = {k} must be in 0..n = {n}")
    z = float(ndtri(0.5 + confidence / 2))
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass(frozen=True)
class YieldEstimate:
    """Fraction of samples meeting a condition, with its Wilson interval.

    Attributes
    ----------
    condition : str
        The condition's label.
    passed : int
        Samples that met it.
    n : int
        Samples judged: every sample when errors count as failures (``errors="fail"``),
        else only those that did not raise.
    errors : int
        Samples that raised.
    confidence : float
        Confidence level of the interval.
    low, high : float
        The Wilson interval of the yield.
    """

    condition: str
    passed: int
    n: int
    errors: int
    confidence: float
    low: float
    high: float

    @property
    def value(self) -> float:
        """The yield ``passed / n`` (NaN when nothing was judged)."""
        return self.passed / self.n if self.n else float("nan")

    def to_dict(self) -> dict:
        """The estimate as written to ``summary.json``.

        Returns
        -------
        dict
            ``condition``, ``yield``, ``passed``, ``n``, ``errors``, ``confidence``, ``ci``.
        """
        return {"condition": self.condition, "yield": self.value, "passed": self.passed, "n": self.n,
                "errors": self.errors, "confidence": self.confidence, "ci": [self.low, self.high]}

    def __str__(self) -> str:
        return (f"{self.condition}: {100 * self.value:.2f} % ({self.passed}/{self.n}), "
                f"{100 * self.confidence:g} % CI [{100 * self.low:.2f}, {100 * self.high:.2f}] %")


@dataclass(frozen=True)
class Sensitivity:
    """Spearman rank correlation of ``output`` with ``parameter`` over the valid samples.

    Attributes
    ----------
    parameter, output : str
        The pair.
    rho : float
        The rank correlation (NaN when either does not vary).
    pvalue : float
        Its p-value.
    """

    parameter: str
    output: str
    rho: float
    pvalue: float


class CampaignResult:
    """Samples table and statistics of a finished campaign.

    Parameters
    ----------
    table : pandas.DataFrame
        Sorted by ``sample``: ``sample``, parameters, outputs, ``error`` (empty text when
        the sample evaluated).
    parameters, outputs : sequence of str
        Column names.
    meta : dict, optional
        What identifies the campaign (tolerances, seed, sampler, fixed values).
    stats : dict, optional
        Batches, batch size, measured task overhead and time per sample [s].
    """

    def __init__(self, table, parameters: Sequence[str], outputs: Sequence[str], meta: dict | None = None,
                 stats: dict | None = None) -> None:
        self.table = table
        self.parameters = list(parameters)
        self.outputs = list(outputs)
        self.meta = dict(meta or {})
        self.stats = dict(stats or {})

    @classmethod
    def from_frames(cls, frames: list, parameters: Sequence[str], meta: dict | None = None,
                    stats: dict | None = None) -> "CampaignResult":
        """Join batch tables into one result.

        Parameters
        ----------
        frames : list of BatchResult or pandas.DataFrame
            Batch tables (any order; empty ones ignored): the arrays a batch came back as,
            or a part read from disk.
        parameters : sequence of str
            The sampled parameters; every other column but ``sample`` and ``error`` is an output.
        meta, stats : dict, optional
            As for :class:`CampaignResult`.

        Returns
        -------
        CampaignResult
            The table sorted by ``sample``: int64 ``sample``, float64 parameters and
            outputs (NaN where a batch lacks one), string ``error``.
        """
        import pandas as pd

        from .evaluators import BatchResult

        frames = [f for f in frames if len(f)]
        outputs: list[str] = []
        for f in frames:
            names = f.outputs if isinstance(f, BatchResult) else f.columns
            outputs += [c for c in names if c not in ("sample", "error", *parameters, *outputs)]

        def column(f, c):
            if isinstance(f, BatchResult):
                if c in f.names:
                    return f.values[:, f.names.index(c)]
                return f.outputs.get(c, np.full(len(f), np.nan))
            return f[c].to_numpy(dtype=float) if c in f.columns else np.full(len(f), np.nan)

        texts, codes_of = [""], {"": 0}     # the error column as codes into its few texts

        def error_codes(f):
            if isinstance(f, BatchResult):
                rows, found = list(f.errors), list(f.errors.values())
            else:
                col = f["error"].to_numpy(dtype=object, na_value="")
                rows = np.flatnonzero(col != "").tolist()
                found = col[rows].tolist()
            codes = np.zeros(len(f), dtype=np.int64)
            for j, e in zip(rows, found):
                codes[j] = codes_of.setdefault(e, len(texts))
                if codes[j] == len(texts):
                    texts.append(e)
            return codes

        if frames:
            sample = np.concatenate([np.asarray(f.sample if isinstance(f, BatchResult) else f["sample"],
                                                dtype=np.int64) for f in frames])
        else:
            sample = np.zeros(0, np.int64)
        order = np.argsort(sample, kind="stable")
        data = {"sample": sample[order]}
        for c in (*parameters, *outputs):
            data[c] = np.concatenate([column(f, c) for f in frames])[order] if frames else np.zeros(0)
        codes = np.concatenate([error_codes(f) for f in frames])[order] if frames else np.zeros(0, dtype=np.int64)
        data["error"] = pd.array(texts, dtype="string").take(codes)
        return cls(pd.DataFrame(data, copy=False), parameters, outputs, meta, stats)   # fresh arrays: no copy

    @classmethod
    def read(cls, out) -> "CampaignResult":
        """The campaign stored in a folder, complete or not (nothing is changed on disk).

        Parameters
        ----------
        out : path-like
            The campaign folder (``campaign.json`` and ``parts/``).

        Returns
        -------
        CampaignResult
            Damaged parts are left out with a :class:`DamagedPartWarning`.
        """
        import json

        out = Path(out)
        meta = json.loads((out / "campaign.json").read_text(encoding="utf-8"))
        return cls.from_frames(load_parts(out / "parts"), list(meta["tolerances"]), meta)

    # ------------------------------------------------------------------ statistics
    @property
    def n_samples(self) -> int:
        """The number of samples in the table."""
        return len(self.table)

    @property
    def errors(self):
        """The rows whose evaluation raised (parameters and error text)."""
        return self.table[self.table["error"] != ""]

    @property
    def valid(self):
        """The rows whose evaluation did not raise."""
        return self.table[self.table["error"] == ""]

    def yield_(self, condition: "str | Callable" = "stable", confidence: float = 0.95,
               errors: str = "fail") -> YieldEstimate:
        """Fraction of samples meeting ``condition``, with its Wilson interval.

        Parameters
        ----------
        condition : str or callable
            An output column (a sample passes where it is > 0.5, e.g. ``stable``), a pandas
            query text (``"spectral_abscissa < -1"``) or a function of the table returning
            a boolean Series. NaN never passes.
        confidence : float
            Confidence level of the interval.
        errors : {"fail", "exclude"}
            A raising sample counts as failed (the default: a sample that cannot be judged
            is not a good unit) or is left out.

        Returns
        -------
        YieldEstimate

        Raises
        ------
        ValueError
            A query naming an unknown column (the message lists the columns), a bad query,
            or a bad ``errors``.
        """
        if errors not in ("fail", "exclude"):
            raise ValueError(f"errors must be 'fail' or 'exclude', got {errors!r}")
        t = self.table
        ok, label = condition_mask(t, condition)
        err = (t["error"] != "").to_numpy()
        ok = ok & ~err
        n = len(t) if errors == "fail" else int((~err).sum())
        lo, hi = wilson_interval(int(ok.sum()), n, confidence)
        return YieldEstimate(label, int(ok.sum()), n, int(err.sum()), confidence, lo, hi)

    def quantiles(self, column: str | None = None, q: Sequence[float] = (0.05, 0.5, 0.95)) -> dict:
        """Quantiles of an output over the valid samples.

        Parameters
        ----------
        column : str, optional
            The output (default: every output).
        q : sequence of float
            Probabilities in [0, 1].

        Returns
        -------
        dict
            ``{"q5": ..., "q50": ...}`` for one column, else column -> that dict.

        Raises
        ------
        ValueError
            An unknown column.
        """
        cols = [column] if column is not None else self.outputs
        out = {}
        for c in cols:
            if c not in self.table.columns:
                raise ValueError(f"unknown column {c!r}; outputs: {', '.join(self.outputs)}")
            v = self.valid[c].dropna().to_numpy(dtype=float)
            out[c] = {f"q{100 * p:g}": (float(np.quantile(v, p)) if v.size else float("nan")) for p in q}
        return out[column] if column is not None else out

    def sensitivity(self, output: str | None = None) -> list[Sensitivity]:
        """Parameters ranked by |Spearman rank correlation| with an output, over the valid samples.

        Parameters
        ----------
        output : str, optional
            The output (default: the first that varies).

        Returns
        -------
        list of Sensitivity
            Strongest first (NaN correlations last).

        Raises
        ------
        ValueError
            An unknown output.
        """
        from scipy.stats import spearmanr

        output = output or self._varying_output()
        if output not in self.outputs:
            raise ValueError(f"unknown output {output!r}; outputs: {', '.join(self.outputs)}")
        v = self.valid.dropna(subset=[output])
        y = v[output].to_numpy(dtype=float)
        rows = []
        for p in self.parameters:
            x = v[p].to_numpy(dtype=float)
            if y.size < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
                rho, pv = float("nan"), float("nan")
            else:
                r = spearmanr(x, y)
                rho, pv = float(r.statistic), float(r.pvalue)
            rows.append(Sensitivity(p, output, rho, pv))
        return sorted(rows, key=lambda s: -abs(s.rho) if math.isfinite(s.rho) else 1.0)

    def summary(self, condition: "str | None" = None) -> dict:
        """The campaign's numbers, ready for ``summary.json``.

        Parameters
        ----------
        condition : str, optional
            The yield condition (default ``stable`` when it is an output).

        Returns
        -------
        dict
            ``samples``, ``errors``, ``campaign``, ``stats``, ``quantiles``, and ``yield``
            and ``sensitivity`` where they apply.
        """
        out = {"samples": self.n_samples, "errors": int(len(self.errors)), "campaign": self.meta,
               "stats": self.stats, "quantiles": self.quantiles()}
        cond = condition or ("stable" if "stable" in self.outputs else None)
        if cond is not None and self.n_samples:
            out["yield"] = self.yield_(cond).to_dict()
        if self._varying_output(required=False):
            out["sensitivity"] = [{"parameter": s.parameter, "output": s.output, "spearman_rho": s.rho,
                                   "pvalue": s.pvalue} for s in self.sensitivity()]
        return out

    # ------------------------------------------------------------------ plots
    def plot(self, ax=None, column: str | None = None, bins: int = 40):
        """Histogram of one output over the valid samples.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw (default: a new figure).
        column : str, optional
            The output (default: the first that varies).
        bins : int
            Number of bins.

        Returns
        -------
        matplotlib.axes.Axes
        """
        import matplotlib.pyplot as plt

        column = column or self._varying_output()
        if ax is None:
            _, ax = plt.subplots(figsize=(5, 3.5))
        v = self.valid[column].dropna().to_numpy(dtype=float)
        ax.hist(v, bins=bins, color="tab:blue", alpha=0.8)
        ax.set_xlabel(column)
        ax.set_ylabel("samples")
        ax.set_title(f"{column} over {v.size} samples", fontsize=9)
        return ax

    def plot_histograms(self, columns: Sequence[str] | None = None, bins: int = 40):
        """One histogram per output.

        Parameters
        ----------
        columns : sequence of str, optional
            The outputs (default: every output that varies).
        bins : int
            Number of bins.

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        cols = list(columns) if columns is not None else [c for c in self.outputs if self._varies(c)] or self.outputs
        fig, axes = plt.subplots(1, len(cols), figsize=(4 * len(cols), 3.2), squeeze=False)
        for ax, c in zip(axes[0], cols):
            self.plot(ax=ax, column=c, bins=bins)
        fig.tight_layout()
        return fig

    def plot_influence(self, ax=None, output: str | None = None, colour: str | None = None):
        """The two parameters most correlated with an output, one dot per sample.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw (default: a new figure).
        output : str, optional
            The output ranking the parameters (default: the first that varies).
        colour : str, optional
            The output colouring the dots (default ``stable``: green stable, red unstable;
            black crosses for samples that raised).

        Returns
        -------
        matplotlib.axes.Axes

        Raises
        ------
        ValueError
            Fewer than two sampled parameters.
        """
        import matplotlib.pyplot as plt

        ranked = [s.parameter for s in self.sensitivity(output)]
        if len(ranked) < 2:
            raise ValueError("plot_influence needs at least two sampled parameters")
        px, py = ranked[:2]
        colour = colour or ("stable" if "stable" in self.outputs else self._varying_output())
        if ax is None:
            _, ax = plt.subplots(figsize=(5, 4))
        t = self.table
        err = t["error"] != ""
        v = t[~err]
        if colour == "stable":
            s = v["stable"] > 0.5
            ax.scatter(v[px][s], v[py][s], s=4, c="tab:green", label=f"stable ({int(s.sum())})")
            ax.scatter(v[px][~s], v[py][~s], s=4, c="tab:red", label=f"unstable ({int((~s).sum())})")
        else:
            sc = ax.scatter(v[px], v[py], s=4, c=v[colour], cmap="viridis")
            ax.figure.colorbar(sc, ax=ax, label=colour)
        if err.any():
            ax.scatter(t[px][err], t[py][err], s=8, c="k", marker="x", label=f"raised ({int(err.sum())})")
        ax.set_xlabel(px)
        ax.set_ylabel(py)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best")
        return ax

    # ------------------------------------------------------------------ private functions
    def _varies(self, c: str) -> bool:
        v = self.valid[c].dropna().to_numpy(dtype=float)
        return v.size > 1 and np.ptp(v) > 0

    def _varying_output(self, required: bool = True) -> str | None:
        for c in self.outputs:
            if c not in ("stable", "verdicts_agree", "n_unstable") and self._varies(c):
                return c
        for c in self.outputs:
            if self._varies(c):
                return c
        if required:
            if not self.outputs:
                raise ValueError("the campaign has no outputs (every sample raised?)")
            return self.outputs[0]
        return None

    def __repr__(self) -> str:
        return (f"CampaignResult({self.n_samples} samples, {len(self.errors)} raised, "
                f"parameters={self.parameters}, outputs={self.outputs})")
