"""What one campaign sample computes: picklable evaluators run on the workers.

An evaluator maps a batch of samples (their indices and sampled parameter values) to a
:class:`BatchResult`: the columns ``sample``, the parameters, the outputs as arrays and the
errors of the samples that raised (a table is built only where one is written or joined,
so that a worker returns a few arrays, not one object per sample). The kinds:

* :class:`FunctionEvaluator`: a function of the parameter values ``fn(**params) -> dict``
  (per sample), or a :func:`batched` one that takes arrays and returns arrays;
* the evaluations of a :class:`~workbench.model.Model` (:func:`model_evaluator`, named as on
  the command line's ``--evaluate``):

  - ``stability`` (:class:`ModelStability`, the default): the verdict by the eigenvalues of
    A(p) and by the exact Routh count of the characteristic polynomial
    (:func:`workbench.stability.routh_counts`), vectorised over the batch;
  - ``abscissa`` (:class:`ModelAbscissa`): the spectral abscissa and the smallest damping
    ratio of the poles, from the eigenvalues alone (vectorised);
  - ``critical:PARAM`` or ``critical:PARAM:LO:HI`` (:class:`ModelCritical`): per sample, the
    values of PARAM in [LO, HI] where the sampled plant gains or loses stability
    (:func:`workbench.stability.critical_values`) nearest below and above its own value.

  The compiled functions of the model (``casadi.Function`` of the sampled parameters,
  evaluated by :func:`workbench.symbolic.evaluate.map_eval` on numpy buffers) travel to each
  worker once, with the evaluator; the model itself (for ``critical``) travels by value, so
  a worker never imports the file that built it.

A function of a user's file loaded by :func:`workbench.registry.load_target` travels as a
reference (the file's path, its private module name, the function's name) and is found
again on the worker by loading the file by path under the same name, never as
``__main__``.

A raising sample is recorded (``error`` = exception type and text), never dropped; values
outside a parameter's admissible range (``Param.check``) are recorded the same way. An
interrupt is not a sample's error: a KeyboardInterrupt (Ctrl-C), an exception caused by
one, or any outcome of a batch during which a SIGINT arrived, stops the run as a
KeyboardInterrupt (:mod:`workbench.campaign.interrupts`).
"""
from __future__ import annotations

import inspect
import math
import threading
import time
from typing import Callable, Mapping, Sequence

import numpy as np

from ..memo import BoundedCache
from ..params import Param
from .interrupts import interrupt_count, interrupted_since
from .sampling import sample_seed

__all__ = ["batched", "BatchResult", "FunctionEvaluator", "ModelStability", "ModelAbscissa", "ModelCritical",
           "model_evaluator", "parse_model_evaluation", "MODEL_EVALUATIONS", "MODEL_OUTPUTS"]

MODEL_EVALUATIONS = ("stability", "abscissa", "critical:PARAM[:LO:HI]")
"""What a sample of a Model can compute (``evaluate=`` and ``--evaluate``)."""

_batch = threading.local()  # the interrupt count when the thread's current batch began

MODEL_OUTPUTS = ("stable", "spectral_abscissa", "n_unstable", "verdicts_agree")


def _stop_if_interrupt(exc: BaseException | None = None) -> None:
    """Raise KeyboardInterrupt if ``exc`` came from one, or a SIGINT arrived during this
    batch (it must stop the run, not be recorded as a sample's error)."""
    if interrupted_since(getattr(_batch, "interrupts", interrupt_count()), exc):
        raise KeyboardInterrupt from exc


def batched(fn: Callable) -> Callable:
    """Mark a function as evaluating a whole batch at once.

    Parameters
    ----------
    fn : callable
        ``fn(**{name: array}) -> {output: array}`` (arrays of the batch length).

    Returns
    -------
    callable
        ``fn`` itself, marked.
    """
    fn.batched = True
    return fn


class BatchResult:
    """The table of one evaluated batch, as arrays.

    Parameters
    ----------
    sample : numpy.ndarray
        Sample indices (int64), one per row.
    values : numpy.ndarray
        Sampled parameter values, shape (rows, len(names)).
    names : sequence of str
        The sampled parameters (columns of ``values``).
    outputs : dict of str to numpy.ndarray
        Output columns (float64, NaN where the sample raised).
    errors : dict of int to str
        Row position -> ``"Type: message"`` for the samples that raised (the others: none).
    seconds : float
        Time the evaluation took where it ran [s] (a worker's, for the batch size).
    cpu_seconds : float
        CPU time of the evaluating thread [s].
    """

    __slots__ = ("sample", "values", "names", "outputs", "errors", "seconds", "cpu_seconds")

    def __init__(self, sample: np.ndarray, values: np.ndarray, names: Sequence[str], outputs: Mapping[str, np.ndarray],
                 errors: Mapping[int, str], seconds: float = 0.0, cpu_seconds: float = 0.0) -> None:
        self.sample = np.asarray(sample, dtype=np.int64)
        self.values = np.asarray(values, dtype=float).reshape(len(self.sample), len(names))
        self.names = list(names)
        self.outputs = {str(k): np.asarray(v, dtype=float) for k, v in outputs.items()}
        self.errors = {int(k): str(v) for k, v in errors.items()}
        self.seconds = float(seconds)
        self.cpu_seconds = float(cpu_seconds)

    def __len__(self) -> int:
        return int(self.sample.size)

    @classmethod
    def join(cls, parts: Sequence["BatchResult"]) -> "BatchResult":
        """Batches of the same evaluator as one (rows in the given order).

        Parameters
        ----------
        parts : sequence of BatchResult
            At least one; the same parameters in each.

        Returns
        -------
        BatchResult
            Outputs missing from a part are NaN on its rows; ``seconds`` and
            ``cpu_seconds`` are the sums.
        """
        if len(parts) == 1:
            return parts[0]
        lengths = [len(p) for p in parts]
        starts = np.cumsum([0, *lengths])
        names: list[str] = []
        for p in parts:
            names += [k for k in p.outputs if k not in names]
        outputs = {}
        for k in names:
            outputs[k] = np.concatenate([p.outputs.get(k, np.full(len(p), np.nan)) for p in parts])
        errors = {int(start) + j: e for p, start in zip(parts, starts) for j, e in p.errors.items()}
        return cls(np.concatenate([p.sample for p in parts]), np.concatenate([p.values for p in parts]),
                   parts[0].names, outputs, errors, sum(p.seconds for p in parts), sum(p.cpu_seconds for p in parts))

    @property
    def columns(self) -> list[str]:
        """The table's columns: ``sample``, the parameters, the outputs, ``error``."""
        return ["sample", *self.names, *self.outputs, "error"]

    def error_column(self) -> np.ndarray:
        """The ``error`` column: an object array of texts (empty where the sample evaluated).

        Returns
        -------
        numpy.ndarray
            One text per row.
        """
        col = np.full(len(self), "", dtype=object)
        for j, e in self.errors.items():
            col[j] = e
        return col

    def to_frame(self):
        """The batch as a table (as it is written to a Parquet part).

        Returns
        -------
        pandas.DataFrame
            ``sample``, the parameters, the outputs, ``error`` (string dtype).
        """
        import pandas as pd

        data = {"sample": self.sample, **{n: self.values[:, i] for i, n in enumerate(self.names)}, **self.outputs,
                "error": pd.array(self.error_column(), dtype="string")}
        return pd.DataFrame(data)


class _Evaluator:
    """Base of the evaluators: a batch of samples to its table."""

    names: list[str]
    params: dict[str, Param]

    def run(self, indices: np.ndarray, values: np.ndarray):
        """Evaluate a batch of samples.

        Parameters
        ----------
        indices : numpy.ndarray
            Sample indices (integers).
        values : numpy.ndarray
            Their parameter values, shape (len(indices), len(names)).

        Returns
        -------
        BatchResult
            ``sample``, the parameters, the outputs, and the errors (the type and text of
            what each raising sample raised).

        Raises
        ------
        KeyboardInterrupt
            A SIGINT reached the batch (in whatever form the evaluation surfaced it).
        ValueError
            An output named like a column of the table.
        """
        t0, c0 = time.perf_counter(), time.thread_time()
        _batch.interrupts = interrupt_count()
        indices = np.asarray(indices, dtype=np.int64)
        values = np.asarray(values, dtype=float).reshape(len(indices), len(self.names))
        errors = _range_errors(self.params, self.names, values)
        ok = np.ones(len(indices), dtype=bool)
        if errors:
            ok[list(errors)] = False
        outs: dict[str, np.ndarray] = {}
        if ok.any():
            pos = np.flatnonzero(ok)
            o, e2 = self._evaluate_safely(indices[ok], values[ok])
            for j, e in e2.items():
                errors[int(pos[j])] = e
            for k, col in o.items():
                if pos.size == len(indices):
                    outs[k] = np.array(col, dtype=float)
                else:
                    outs[k] = np.full(len(indices), np.nan)
                    outs[k][pos] = col
        if errors:
            rows = np.fromiter(errors, dtype=np.int64, count=len(errors))
            for col in outs.values():
                col[rows] = np.nan
        _stop_if_interrupt()   # a batch a SIGINT reached is not kept, whatever it returned
        return BatchResult(indices, values, self.names, outs, dict(sorted(errors.items())), time.perf_counter() - t0,
                           time.thread_time() - c0)

    def _evaluate(self, indices, values) -> tuple[dict[str, np.ndarray], dict[int, str]]:  # pragma: no cover
        """(outputs, errors by row position) of a batch; raising means: try sample by sample."""
        raise NotImplementedError

    def _evaluate_safely(self, indices, values):
        """``_evaluate`` on the batch; if it raises, sample by sample (errors recorded);
        outputs that clash with the table's own columns are refused."""
        try:
            outs, errors = self._evaluate(indices, values)
        except Exception as exc:
            _stop_if_interrupt(exc)
            outs, errors = {}, {}
            for j in range(len(indices)):
                try:
                    o, e = self._evaluate(indices[j:j + 1], values[j:j + 1])
                    if e:
                        errors[j] = e[0]
                except Exception as exc:
                    _stop_if_interrupt(exc)
                    o = {}
                    errors[j] = f"{type(exc).__name__}: {exc}"
                for k, v in o.items():
                    outs.setdefault(k, np.full(len(indices), np.nan))[j] = v[0]
        clash = [k for k in outs if k in ("sample", "error", *self.names)]
        if clash:
            raise ValueError(f"evaluate output {clash[0]!r} clashes with a column of the samples table "
                             f"(sample, error or a sampled parameter); rename it")
        return outs, errors


class FunctionEvaluator(_Evaluator):
    """Samples evaluated by ``fn(**fixed, **sampled) -> flat dict of numbers``.

    ``fn`` receives ``seed=`` (an independent 32-bit seed per sample, from the campaign seed
    and the sample index) when its signature has a ``seed`` parameter: the random
    excitation of that sample. A :func:`batched` ``fn`` receives arrays (and ``seed`` as an
    int array) and returns arrays of the batch length.

    Parameters
    ----------
    fn : callable
        The evaluation; it must be picklable (a module-level function) to run on workers.
    names : sequence of str
        The sampled parameters, in the order of the columns of ``values``.
    params : mapping of str to Param
        Every parameter (admissible ranges: a value outside is the sample's error).
    fixed : mapping of str to float, optional
        Keyword arguments passed to every call (the ``--set`` values).
    seed : int
        The campaign seed (for the per-sample seeds).

    Raises
    ------
    TypeError
        ``fn`` is not callable.
    """

    def __init__(self, fn: Callable, names: Sequence[str], params: Mapping[str, Param],
                 fixed: Mapping[str, float] | None = None, seed: int = 0) -> None:
        if not callable(fn):
            raise TypeError(f"evaluate must be callable, got {type(fn).__name__}")
        self.fn, self.names, self.params = fn, list(names), dict(params)
        self.fixed, self.seed = dict(fixed or {}), int(seed)
        self.batched = bool(getattr(fn, "batched", False))
        try:
            self.uses_seed = "seed" in inspect.signature(fn).parameters
        except (TypeError, ValueError):
            self.uses_seed = False

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["fn"] = _UserFunction.wrap(self.fn)
        return state

    def __setstate__(self, state: dict) -> None:
        fn = state["fn"]
        state["fn"] = fn.resolve() if isinstance(fn, _UserFunction) else fn
        self.__dict__.update(state)

    def _evaluate(self, indices, values):
        if self.batched:
            try:
                return self._call_batch(indices, values), {}
            except Exception as exc:  # one bad sample must not spoil the batch: per sample
                _stop_if_interrupt(exc)
        outs: dict[str, np.ndarray] = {}
        errors: dict[int, str] = {}
        for j, i in enumerate(indices):
            try:
                if self.batched:
                    row = {k: float(v[0]) for k, v in self._call_batch(indices[j:j + 1], values[j:j + 1]).items()}
                else:
                    kw = {**self.fixed, **{n: float(values[j, c]) for c, n in enumerate(self.names)}}
                    if self.uses_seed:
                        kw["seed"] = sample_seed(self.seed, i)
                    row = _flat_numbers(self.fn(**kw))
            except Exception as exc:  # recorded, not fatal
                _stop_if_interrupt(exc)
                row = {}
                errors[j] = f"{type(exc).__name__}: {exc}"
            for k, v in row.items():
                outs.setdefault(k, np.full(len(indices), np.nan))[j] = v
        return outs, errors

    def _call_batch(self, indices, values):
        kw = {**self.fixed, **{n: values[:, c].copy() for c, n in enumerate(self.names)}}
        if self.uses_seed:
            kw["seed"] = np.array([sample_seed(self.seed, i) for i in indices], dtype=np.int64)
        res = self.fn(**kw)
        if not isinstance(res, Mapping):
            raise TypeError(f"a batched evaluate must return a dict of arrays, got {type(res).__name__}")
        out = {}
        for k, v in res.items():
            a = np.asarray(v, dtype=float).ravel()
            if a.shape != (len(indices),):
                raise ValueError(f"output {k!r}: {a.size} values for a batch of {len(indices)}")
            out[str(k)] = a
        return out


class _UserFunction:
    """A function of a user's file (loaded by path under a private name) as it travels to a
    worker: the file, the module name, the function's name; found again there by loading
    the file by path (:func:`workbench.registry.resolve_user_object`)."""

    def __init__(self, path: str, module: str, qualname: str) -> None:
        self.path, self.module, self.qualname = path, module, qualname

    @classmethod
    def wrap(cls, fn):
        """``fn`` itself, or its reference when it comes from a user's file."""
        from ..registry import user_module_path

        module = getattr(fn, "__module__", None)
        path = user_module_path(module) if isinstance(module, str) else None
        qualname = getattr(fn, "__qualname__", "")
        if path is None or "<" in qualname:
            return fn
        return cls(str(path), module, qualname)

    def resolve(self):
        """The function, in this process."""
        from ..registry import resolve_user_object

        return resolve_user_object(self.path, self.module, self.qualname)


class _ModelEvaluator(_Evaluator):
    """Base of the evaluations of a Model: the sampled parameters checked, the others fixed
    (nominal or ``fixed``), and one compiled Function of the sampled parameters giving the
    state matrix entries (and, with ``charpoly``, the characteristic polynomial)."""

    batched = True

    def __init__(self, model, names: Sequence[str], fixed: Mapping[str, float] | None, charpoly: bool) -> None:
        self.names, self.params = list(names), model.params
        for n in self.names:
            model.symbol(n)
        fixed = {k: float(v) for k, v in dict(fixed or {}).items() if k not in self.names}
        self.n = model.n_states
        A = model.A
        exprs = {f"__A{i}_{j}": A[i, j] for j in range(self.n) for i in range(self.n)}
        if charpoly:
            a = model.charpoly()
            exprs.update({f"__a{k}": a[k] for k in range(a.shape[0])})
        self.f = model.function(exprs, self.names, **fixed)

    def __getstate__(self) -> dict:
        return {**self.__dict__, "f": self.f.serialize()}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update({**state, "f": _known_function(state["f"])})

    def _evaluate(self, indices, values):
        # blocks of _BLOCK samples: the matrices, their eigenproblems and the polynomials of a
        # block stay in the cache (a whole batch of 10^4-10^5 samples costs ~40 % more per sample)
        if len(indices) <= _BLOCK:
            return self._evaluate_block(values)
        outs: dict[str, list] = {}
        errors: dict[int, str] = {}
        for b in range(0, len(indices), _BLOCK):
            o, e = self._evaluate_block(values[b:b + _BLOCK])
            for k, v in o.items():
                outs.setdefault(k, []).append(v)
            errors.update({b + j: t for j, t in e.items()})
        return {k: np.concatenate(v) for k, v in outs.items()}, errors

    def _evaluate_block(self, values) -> tuple[dict[str, np.ndarray], dict[int, str]]:  # pragma: no cover
        raise NotImplementedError

    def _matrices(self, values):
        """(A of each sample (m, n, n), coefficients (m, degree + 1) or None, finite rows)."""
        from ..symbolic.evaluate import map_eval

        m = values.shape[0]
        # map_eval builds a mapped Function per batch length below its chunk (2^15 points):
        # lengths padded to powers of two keep them to a few per process (the padding rows
        # repeat the last sample and are dropped)
        size = m if m >= _PADDED_UP_TO else max(64, 1 << (m - 1).bit_length())
        cols = values.T if size == m else np.concatenate([values.T, np.repeat(values.T[:, -1:], size - m, 1)], 1)
        outs = [o[:m] for o in map_eval(self.f, *cols, jit=False)]
        nn = self.n * self.n
        A = np.stack(outs[:nn], axis=1).reshape(m, self.n, self.n).transpose(0, 2, 1) if nn else np.zeros((m, 0, 0))
        coeffs = np.stack(outs[nn:], axis=1) if len(outs) > nn else None
        finite = np.isfinite(A).all(axis=(1, 2))
        if coeffs is not None:
            finite &= np.isfinite(coeffs).all(axis=1)
        return A, coeffs, finite


def _known_function(text: str):
    """The ``casadi.Function`` serialised as ``text``: the one this process has already
    deserialised from the same text, if any, so that a worker sent the same evaluator again
    (a second run) keeps its mapped functions and their work memory (the first batch of
    each size otherwise costs up to half as much again)."""
    import hashlib

    import casadi as ca

    return _FUNCTIONS.get(hashlib.sha256(text.encode()).digest(), lambda: ca.Function.deserialize(text))


_FUNCTIONS = BoundedCache(8)
_PADDED_UP_TO = 1 << 15
_BLOCK = 4096
_NON_FINITE = "ValueError: non-finite state matrix or characteristic polynomial"


class ModelStability(_ModelEvaluator):
    """Default evaluation of a Model: ``stable`` (1 when every root has Re < 0 by both the
    eigenvalues of A and the exact Routh count of det(sE - F), else 0),
    ``spectral_abscissa`` = max Re(eig A) [1/s], ``n_unstable`` (Routh: roots with
    Re >= 0) and ``verdicts_agree`` (1 when the two routes agree). Never a false "stable":
    a sample the two routes disagree on is counted unstable and flagged.

    The model itself stays on the client: the workers get one compiled ``casadi.Function``
    of the sampled parameters (the entries of A and the characteristic-polynomial
    coefficients, the other parameters folded in), evaluated over the batch by
    :func:`~workbench.symbolic.evaluate.map_eval`.

    Parameters
    ----------
    model : Model
        The model.
    names : sequence of str
        The sampled parameters (symbols of the model).
    fixed : mapping of str to float, optional
        Values of other parameters (default: nominal).

    Raises
    ------
    ValueError
        A name that is not a parameter of the model.
    """

    def __init__(self, model, names: Sequence[str], fixed: Mapping[str, float] | None = None) -> None:
        super().__init__(model, names, fixed, charpoly=True)

    def _evaluate_block(self, values):
        from ..stability import routh_counts

        A, coeffs, finite = self._matrices(values)
        m = values.shape[0]
        absc = np.full(m, np.nan)
        count = np.full(m, np.nan)
        if finite.all():
            absc = _abscissa(A)
            count = routh_counts(coeffs).astype(float)
        elif finite.any():
            absc[finite] = _abscissa(A[finite])
            count[finite] = routh_counts(coeffs[finite])
        errors = {int(j): _NON_FINITE for j in np.flatnonzero(~finite)}
        stable_eig = absc < 0
        stable_routh = count == 0
        stable = (stable_eig & stable_routh).astype(float)
        agree = (stable_eig == stable_routh).astype(float)
        return {"stable": stable, "spectral_abscissa": absc, "n_unstable": count, "verdicts_agree": agree}, errors


class ModelAbscissa(_ModelEvaluator):
    """Evaluation ``abscissa`` of a Model, from the eigenvalues of A alone:
    ``spectral_abscissa`` = max Re(eig A) [1/s] and ``damping_ratio`` = min over the poles
    of -Re(p) / |p| (1 for a pole on the negative real axis, 0 on the imaginary axis,
    negative for an unstable pole; a pole at 0 counts 0).

    Parameters
    ----------
    model : Model
        The model.
    names : sequence of str
        The sampled parameters (symbols of the model).
    fixed : mapping of str to float, optional
        Values of other parameters (default: nominal).

    Raises
    ------
    ValueError
        A name that is not a parameter of the model.
    """

    def __init__(self, model, names: Sequence[str], fixed: Mapping[str, float] | None = None) -> None:
        super().__init__(model, names, fixed, charpoly=False)

    def _evaluate_block(self, values):
        A, _, finite = self._matrices(values)
        m = values.shape[0]
        absc, zeta = np.full(m, np.nan), np.full(m, np.nan)
        if finite.any():
            ev = np.linalg.eigvals(A[finite]) if A.shape[1] else np.zeros((int(finite.sum()), 0), complex)
            absc[finite] = ev.real.max(axis=1, initial=-np.inf)
            mag = np.abs(ev)
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio = np.where(mag > 0, -ev.real / np.where(mag > 0, mag, 1.0), 0.0)
            zeta[finite] = ratio.min(axis=1, initial=np.inf)
        errors = {int(j): "ValueError: non-finite state matrix" for j in np.flatnonzero(~finite)}
        return {"spectral_abscissa": absc, "damping_ratio": zeta}, errors


class ModelCritical(_Evaluator):
    """Evaluation ``critical:PARAM[:LO:HI]`` of a Model: per sample, where along PARAM the
    sampled plant changes stability (:func:`~workbench.stability.critical_values` over
    [LO, HI], the crossings refined to rounding).

    Outputs: ``stable`` (1 when the plant at the sample's own value of PARAM has no root
    with Re >= 0, by the exact Routh count), ``PARAM_critical_below`` and
    ``PARAM_critical_above`` (the critical values of PARAM nearest below and above the
    sample's value, NaN when there is none in [LO, HI]) and ``n_critical`` (how many there
    are in [LO, HI]). PARAM may itself be sampled (its sampled value is the sample's).

    The model travels to the workers by value (pickled in CasADi's context), not by the
    code that built it.

    Parameters
    ----------
    model : Model
        The model.
    names : sequence of str
        The sampled parameters.
    fixed : mapping of str to float, optional
        Values of other parameters (default: nominal).
    param : str
        The parameter swept.
    lo, hi : float, optional
        The interval searched, in PARAM's unit (default: 0 to 10 x |nominal| for a
        positive-only parameter, else nominal -+ 10 x |nominal|).

    Raises
    ------
    ValueError
        An unknown parameter, or no interval (a nominal of 0 without LO and HI, LO >= HI).
    """

    batched = False

    def __init__(self, model, names: Sequence[str], fixed: Mapping[str, float] | None = None, *, param: str,
                 lo: float | None = None, hi: float | None = None) -> None:
        self.names, self.params = list(names), model.params
        for n in (*self.names, param):
            model.symbol(n)
        self.model, self.param = model, param
        self.fixed = {k: float(v) for k, v in dict(fixed or {}).items() if k not in self.names}
        nominal = float(self.fixed.get(param, model.values()[param]))
        if lo is None and hi is None:
            if nominal == 0:
                raise ValueError(f"evaluate critical:{param}: its nominal is 0; give the interval as "
                                 f"critical:{param}:LO:HI")
            span = 10 * abs(nominal)
            lo, hi = (0.0, span) if model.params[param].positive else (nominal - span, nominal + span)
        elif lo is None or hi is None:
            raise ValueError(f"evaluate critical:{param}: give both LO and HI (critical:{param}:LO:HI)")
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
            raise ValueError(f"evaluate critical:{param}: the interval [{lo:g}, {hi:g}] must be finite with LO < HI")
        self.lo, self.hi = float(lo), float(hi)

    def __getstate__(self) -> dict:
        from .cluster import ByValue

        return {**self.__dict__, "model": ByValue(self.model)}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update({**state, "model": state["model"].obj})

    def _evaluate(self, indices, values):
        from ..stability import critical_values, routh_counts

        m, p = len(indices), self.param
        below, above = f"{p}_critical_below", f"{p}_critical_above"
        outs = {k: np.full(m, np.nan) for k in ("stable", below, above, "n_critical")}
        errors: dict[int, str] = {}
        for j in range(m):
            point = {**self.fixed, **{n: float(values[j, c]) for c, n in enumerate(self.names)}}
            own = point.pop(p, None)
            try:
                own = float(self.fixed.get(p, self.model.values()[p])) if own is None else own
                cvs = [c.value for c in critical_values(self.model, p, self.lo, self.hi, **point)]
                a = self.model.charpoly_at(**point, **{p: own})
                outs["stable"][j] = float(routh_counts(np.atleast_2d(a))[0] == 0)
            except Exception as exc:  # recorded, not fatal
                _stop_if_interrupt(exc)
                errors[j] = f"{type(exc).__name__}: {exc}"
                continue
            outs[below][j] = max((v for v in cvs if v <= own), default=np.nan)
            outs[above][j] = min((v for v in cvs if v > own), default=np.nan)
            outs["n_critical"][j] = len(cvs)
        return outs, errors


def model_evaluator(model, evaluate: str | None, names: Sequence[str], fixed: Mapping[str, float] | None = None):
    """The evaluator of a Model named as on the command line.

    Parameters
    ----------
    model : Model
        The model.
    evaluate : str or None
        ``"stability"`` (also None), ``"abscissa"``, ``"critical:PARAM"`` or
        ``"critical:PARAM:LO:HI"`` (see :data:`MODEL_EVALUATIONS`).
    names : sequence of str
        The sampled parameters.
    fixed : mapping of str to float, optional
        Values of other parameters.

    Returns
    -------
    ModelStability, ModelAbscissa or ModelCritical

    Raises
    ------
    ValueError
        An unknown evaluation, a malformed ``critical:`` text or interval, or an unknown
        parameter.
    """
    kind, label = parse_model_evaluation(evaluate)
    if kind == "stability":
        return ModelStability(model, names, fixed)
    if kind == "abscissa":
        return ModelAbscissa(model, names, fixed)
    return ModelCritical(model, names, fixed, param=label[0], lo=label[1], hi=label[2])


def parse_model_evaluation(evaluate: str | None) -> tuple[str, tuple]:
    """``"critical:K1:0:6000"`` -> ``("critical", ("K1", 0.0, 6000.0))``; ``"stability"`` ->
    ``("stability", ())``.

    Parameters
    ----------
    evaluate : str or None
        The evaluation's text (None: ``stability``).

    Returns
    -------
    kind : str
        ``stability``, ``abscissa`` or ``critical``.
    args : tuple
        ``(PARAM, LO or None, HI or None)`` for ``critical``, else empty.

    Raises
    ------
    ValueError
        An unknown evaluation or a malformed ``critical:`` text.
    """
    text = "stability" if evaluate is None else str(evaluate).strip()
    if text in ("stability", "abscissa"):
        return text, ()
    head, _, rest = text.partition(":")
    if head == "critical":
        parts = rest.split(":")
        if not parts[0].strip() or len(parts) not in (1, 3):
            raise ValueError(f"evaluate {text!r}: expected critical:PARAM or critical:PARAM:LO:HI")
        if len(parts) == 1:
            return "critical", (parts[0].strip(), None, None)
        try:
            return "critical", (parts[0].strip(), float(parts[1]), float(parts[2]))
        except ValueError:
            raise ValueError(f"evaluate {text!r}: LO and HI must be numbers") from None
    raise ValueError(f"evaluate {text!r}: a model evaluates {', '.join(MODEL_EVALUATIONS)}")


def _abscissa(A: np.ndarray) -> np.ndarray:
    """max Re(eig A) of each matrix of the stack (-inf for a model without states)."""
    if A.shape[1] == 0:
        return np.full(A.shape[0], -np.inf)
    return np.linalg.eigvals(A).real.max(axis=1)


def _flat_numbers(res) -> dict[str, float]:
    if not isinstance(res, Mapping):
        raise TypeError(f"evaluate must return a flat dict of numbers, got {type(res).__name__}")
    out = {}
    for k, v in res.items():
        if isinstance(v, (bool, np.bool_)):
            v = float(v)
        if isinstance(v, complex) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise TypeError(f"evaluate output {k!r} must be a real number, got {type(v).__name__}")
        out[str(k)] = float(v)
    return out


def _range_errors(params: Mapping[str, Param], names: Sequence[str], values: np.ndarray) -> dict[int, str]:
    """Row -> the ParameterError text of the first sampled value its Param refuses (only rows with one)."""
    errors: dict[int, str] = {}
    for c, n in enumerate(names):
        p = params.get(n)
        if p is None:
            continue
        col = values[:, c]
        bad = ~np.isfinite(col)
        if p.positive:
            bad |= col <= 0
        if p.lower is not None:
            bad |= col < p.lower
        if p.upper is not None:
            bad |= col > p.upper
        for j in np.flatnonzero(bad).tolist():
            if j not in errors:
                try:
                    p.check(col[j])
                    errors[j] = f"ParameterError: parameter {n!r}: {col[j]!r} is not admissible"
                except ValueError as exc:
                    errors[j] = f"{type(exc).__name__}: {exc}"
    return errors
