"""The :class:`Campaign`: samples drawn over tolerances, evaluated in batches on a Dask
cluster (or serially), each finished batch written at once as a Parquet part, resumable.

Batch sizes, from measured costs. Serially: pilot batches in this process, doubling until
one takes :data:`_PILOT_SECONDS` (they are real samples, kept), then batches of about half
a second each. On a cluster the client computes nothing: the evaluator and the
:class:`~workbench.campaign.sampling.SampleRule` are sent to every worker once
(``scatter(broadcast=True)``: the compiled functions travel once per worker, not with each
task), a task carries sample indices only (the worker draws their values, of the Sobol
sequence only its batch's rows, and returns them with the outputs: a copy of a few arrays
costs the client less than drawing them again on the cores the workers use), and every
task is pinned to a worker (loosely: a lost worker's tasks run elsewhere), two queued on
each from the start: a probe (the same doubling, on the
worker), which measures the time per sample there, and a second probe that takes about
twice :data:`_PILOT_SECONDS` of work in one batch sized from that measurement, so that no
worker waits for the client's answer to its first probe. Then batches are handed out
largest first, each ``remaining / (2 x workers)`` samples (guided self-scheduling), never
below the size at which the overhead is :data:`OVERHEAD_TARGET` of the work (nor below
an eighth of a worker's share, so that every worker gets several batches), nor above
about 10 s of work (an interruption loses little); the last ones are cut so that every
worker, at its own measured time per sample, is predicted to finish with the others.
A batch comes back as a few arrays (:class:`~workbench.campaign.evaluators.BatchResult`),
not one object per sample.

Faults: every argument is checked before any work (a campaign too large for the memory
says how many samples fit; a yield condition naming an unknown column is refused on the
first batch, before it is written); Ctrl-C stops the run as a KeyboardInterrupt, even
when it arrives inside compiled code, and never becomes a sample's error; the folder
(:mod:`workbench.campaign.folder`) is locked for the run, and written part by part, so a
run killed at any moment resumes with every sample computed once.
"""
from __future__ import annotations

import contextlib
import math
import os
import sys
import time
from types import ModuleType
from typing import Mapping, Sequence

import numpy as np

from ..params import Param, ParameterError, param_dict
from .distributions import Distribution, parse_tolerance
from .cluster import connect, local_client, worker_count
from .evaluators import BatchResult, FunctionEvaluator, model_evaluator, parse_model_evaluation
from .folder import CampaignFolder
from .interrupts import counting_interrupts, interrupt_count, interrupted_since, is_interrupt
from .result import CampaignResult, condition_mask, load_parts
from .sampling import SAMPLERS, SampleRule
from .targets import target_label

__all__ = ["Campaign", "OVERHEAD_TARGET", "load_parts", "progress_bar"]

OVERHEAD_TARGET = 0.05
"""Target ratio of per-task scheduling overhead to the work of the task."""

_PILOT_SECONDS = 0.05
_MAX_BATCH = 200_000
_PART_SECONDS = 10.0  # cluster runs: at most about this much work per part (beyond the overhead bound)
_SERIAL_PART_SECONDS = 0.5  # serial runs: one part about every half second
_TAIL_SECONDS = 0.02  # cluster runs: no batch of the balanced tail below about this much work
# peak bytes held per sample: unit points (Sobol draws up to 2n), values and their columns,
# the frames of the batches and the joined, sorted table (8 B per number, the error text)
_BYTES_PER_SAMPLE = 160
_BYTES_PER_SAMPLE_AND_PARAMETER = 48


class Campaign:
    """Monte Carlo over parameter tolerances (and per-sample random excitation).

    Every check (unknown parameter, negative spread, a positive-only parameter reaching
    zero, a campaign too large for the memory) runs here, before any work.

    Parameters
    ----------
    case_or_model : module, Model or callable
        A case module (its ``PARAMS`` and optional ``CAMPAIGN`` dict, see
        :mod:`workbench.campaign`), a :class:`~workbench.model.Model`, or a function
        ``fn(**params) -> dict`` (then ``params`` gives the nominal values).
    tolerances : mapping of str to Distribution or str
        Parameter name -> :class:`Distribution` (``uniform(rel=0.1)``, ...) or its text as on
        the command line (``"rel:0.1"``, ``"sigma:0.03"``, ``"table:48,50,52"``).
    evaluate : None, str or callable
        What a sample computes: ``None`` (the case's first ``CAMPAIGN`` entry; for a Model
        or a case without one, the stability verdict), a ``CAMPAIGN`` key, an evaluation
        of the Model (``"stability"``, ``"abscissa"``, ``"critical:PARAM"`` or
        ``"critical:PARAM:LO:HI"``, see :mod:`workbench.campaign.evaluators`), or a
        function of the parameter values returning a flat dict.
    samples : int
        Number of samples N (>= 1).
    seed : int
        Seed (>= 0) of the sampler and of the per-sample excitation seeds.
    sampler : {"sobol", "lhs", "random"}
        Scrambled Sobol, Latin hypercube or pseudo-random points.
    fixed : mapping of str to float, optional
        Values of other parameters for every sample (``--set``), SI units.
    params : mapping of str to float, or sequence of Param, optional
        Nominal values when ``case_or_model`` is a function.

    Raises
    ------
    TypeError
        ``samples`` or ``seed`` is not an integer, a tolerance is not a Distribution, or
        ``case_or_model`` is none of the accepted kinds.
    ValueError
        An argument out of range, or more samples than fit in memory (the message says
        how many fit).
    ParameterError
        A tolerance or a fixed value on an unknown parameter, or a tolerance that draws a
        parameter outside its admissible range.
    """

    def __init__(self, case_or_model, tolerances: Mapping[str, "Distribution | str"], evaluate=None, samples: int = 1000,
                 seed: int = 0, sampler: str = "sobol", fixed: Mapping[str, float] | None = None,
                 params: "Mapping[str, float] | Sequence[Param] | None" = None) -> None:
        samples = _whole("samples", samples, 1)
        seed = _whole("seed", seed, 0)
        if sampler not in SAMPLERS:
            raise ValueError(f"sampler must be one of {', '.join(SAMPLERS)}, got {sampler!r}")
        if not isinstance(tolerances, Mapping) or not tolerances:
            raise ValueError("tolerances must be a non-empty mapping of parameter name -> distribution")
        _check_memory(samples, len(tolerances))
        self.samples, self.seed, self.sampler = samples, seed, sampler
        self.fixed = {str(k): float(v) for k, v in (fixed or {}).items()}
        self.target = case_or_model
        self.param_defs, self.evaluate_name, self.evaluator_factory = _resolve(case_or_model, evaluate, params,
                                                                             self.fixed)
        tolerances = {n: (parse_tolerance(f"{n}={d}")[1] if isinstance(d, str) else d) for n, d in tolerances.items()}
        self.names = list(tolerances)
        known = self.param_defs
        for n, d in tolerances.items():
            if n not in known:
                raise ParameterError(f"tolerance on unknown parameter {n!r}; known: {', '.join(known) or 'none'}")
            if n in self.fixed:
                raise ParameterError(f"parameter {n!r} is both fixed (--set) and given a tolerance")
            if not isinstance(d, Distribution):
                raise TypeError(f"tolerance of {n!r} must be a Distribution (uniform, normal, table), "
                                f"got {type(d).__name__}")
        for n in self.fixed:
            if n not in known:
                raise ParameterError(f"unknown fixed parameter {n!r}; known: {', '.join(known)}")
            known[n].check(self.fixed[n])
        self.nominal = {n: self.fixed.get(n, known[n].value) for n in self.names}
        bound = {n: known[n].with_value(self.nominal[n]) for n in self.names}
        self.tolerances = {n: d.bind(bound[n]) for n, d in tolerances.items()}
        self.rule = SampleRule(samples, seed, sampler, tuple(self.names),
                               tuple(self.tolerances[n] for n in self.names), tuple(self.nominal[n] for n in self.names))
        self._evaluator = None

    # ------------------------------------------------------------------ samples
    def values(self) -> np.ndarray:
        """The sampled parameter values.

        Returns
        -------
        numpy.ndarray
            Shape (samples, len(tolerances)); row i is sample i, whatever the batching.
        """
        return self.rule.values()

    def evaluator(self):
        """The picklable evaluator sent to the workers (built once).

        Returns
        -------
        FunctionEvaluator, ModelStability, ModelAbscissa or ModelCritical
            Maps a batch (sample indices, values) to its :class:`BatchResult`.

        Raises
        ------
        ValueError
            The model refuses the evaluation (``critical:P`` of a parameter whose nominal
            is 0, without an interval).
        """
        if self._evaluator is None:
            self._evaluator = self.evaluator_factory(self.names, self.param_defs, self.fixed, self.seed)
        return self._evaluator

    def meta(self) -> dict:
        """What identifies this campaign (written to ``DIR/campaign.json``, checked on resume).

        Returns
        -------
        dict
            ``target``, ``evaluate``, ``samples``, ``seed``, ``sampler``, ``fixed``,
            ``tolerances`` (their descriptions) and ``nominal``.
        """
        if isinstance(self.target, ModuleType):
            name = target_label(self.target)
        else:
            name = getattr(self.target, "__name__", None) or getattr(self.target, "name", type(self.target).__name__)
        return {"target": str(name), "evaluate": self.evaluate_name, "samples": self.samples, "seed": self.seed,
                "sampler": self.sampler, "fixed": self.fixed,
                "tolerances": {n: d.describe() for n, d in self.tolerances.items()},
                "nominal": self.nominal}

    # ------------------------------------------------------------------ running
    def run(self, client=None, out: str | os.PathLike | None = None, resume: bool = False,
            workers: int | None = None, serial: bool = False, progress: bool | None = None,
            batch_size: int | None = None, condition: "str | None" = None) -> CampaignResult:
        """Evaluate every (missing) sample.

        Parameters
        ----------
        client : dask.distributed.Client or str, optional
            A client or a scheduler address (used as it is; an address is connected to
            before any work). None starts a ``LocalCluster`` of ``workers``
            single-threaded worker processes when the pilot batches leave work, closed at
            the end.
        out : path-like, optional
            Folder for ``campaign.json`` and ``parts/part-*.parquet`` (one per batch,
            written atomically as it finishes), locked for the run. None keeps the table
            in memory only.
        resume : bool
            Continue the campaign in ``out``: only samples without a part are evaluated.
            Without it, a folder that already holds parts is refused.
        workers : int, optional
            Worker processes of the LocalCluster (>= 1; default one per core).
        serial : bool
            Evaluate in this process (no Dask), same batches, same table.
        progress : bool, optional
            Draw a tqdm bar (default: when stderr is a terminal, or ``WORKBENCH_PROGRESS=1``).
        batch_size : int, optional
            Fix the batch size (>= 1) instead of measuring it.
        condition : str, optional
            A yield condition (as for :meth:`CampaignResult.yield_`) to be computed from the
            result: its column names are checked on the first batch that has outputs,
            before that batch is written, so a misspelt name stops the run at once.

        Returns
        -------
        CampaignResult
            The table of every sample (those of earlier runs included), sorted.

        Raises
        ------
        TypeError
            ``batch_size`` or ``workers`` is not an integer, ``condition`` not a text.
        ValueError
            An argument out of range, ``client`` with ``serial``, ``resume`` without
            ``out``, or a ``condition`` naming an unknown column.
        CampaignFolderError
            The folder is in use by another run, or its content refuses the run (a
            ValueError; see :mod:`workbench.campaign.folder`).
        ConnectionError
            The scheduler at the address ``client`` cannot be reached.
        KeyboardInterrupt
            Ctrl-C (the parts written so far are kept for ``resume``).
        """
        batch_size = None if batch_size is None else _whole("batch_size", batch_size, 1)
        workers = None if workers is None else _whole("workers", workers, 1)
        if serial and client is not None:
            raise ValueError("give either client= or serial=True, not both")
        if resume and out is None:
            raise ValueError("resume=True needs out= (the folder of the interrupted campaign)")
        if condition is not None and not isinstance(condition, str):
            raise TypeError(f"condition must be a column name or a query text, got {type(condition).__name__}")
        self.evaluator()   # an evaluation the model refuses (critical:P without an interval) stops here
        try:
            folder = CampaignFolder(out, self.meta(), resume) if out is not None else contextlib.nullcontext()
            with counting_interrupts(), folder:
                return self._run(client, folder if out is not None else None, workers, serial, progress,
                                 batch_size, condition)
        except BaseException as exc:
            if is_interrupt(exc) and not isinstance(exc, KeyboardInterrupt):
                raise KeyboardInterrupt from exc
            raise

    def _run(self, client, folder, workers, serial, progress, batch_size, condition) -> CampaignResult:
        t0, sigints = time.perf_counter(), interrupt_count()

        def checkpoint():  # a SIGINT that compiled code swallowed still stops the run
            if interrupted_since(sigints):
                raise KeyboardInterrupt

        done_parts = folder.load() if folder is not None else []
        checkpoint()
        pending = [condition] if condition is not None else []   # the condition, until it is checked
        for df in done_parts:
            _check_condition(pending, df, self.names)
        done = np.concatenate([p["sample"].to_numpy() for p in done_parts]) if done_parts else np.zeros(0, int)
        missing = np.ones(self.samples, dtype=bool)
        missing[done] = False
        todo = np.flatnonzero(missing)
        frames = list(done_parts)
        ev = self.evaluator()
        stats = {"batches": 0, "batch_size": None, "task_overhead_s": None, "sample_time_s": None,
                 "workers": 1, "resumed_from": int(done.size), "evaluation_cpu_s": 0.0}
        own = []
        if isinstance(client, str) and todo.size:
            client = connect(client)
            own.append(client)
        bar = progress_bar(self.samples, int(done.size), progress)

        def finish(res):
            checkpoint()
            _check_condition(pending, res, self.names)
            if folder is not None:
                folder.write(res)
            frames.append(res)
            bar.update(len(res))
            stats["batches"] += 1
            stats["evaluation_cpu_s"] += res.cpu_seconds
            checkpoint()

        try:
            pos, values = 0, None
            if client is None and todo.size:    # serial, or a cluster only if the pilot leaves work
                values = self.values()
                pos, t_sample = self._pilot(ev, todo, values, batch_size, finish, stats)
                if serial and pos < todo.size:
                    B = batch_size or int(min(math.ceil(_SERIAL_PART_SECONDS / max(t_sample, 1e-9)), _MAX_BATCH))
                    stats["batch_size"] = max(B, stats["batch_size"] or 0)
                    while pos < todo.size:
                        idx = todo[pos:pos + B]
                        finish(ev.run(idx, values[idx]))
                        pos += idx.size
            if pos < todo.size:
                if client is None:
                    t = time.perf_counter()
                    client, owned = local_client(workers)
                    own[:0] = owned
                    stats["cluster_start_s"] = time.perf_counter() - t
                _Scheduler(client, ev, self.rule, todo[pos:], batch_size, finish, stats).run()
        finally:
            bar.close()
            for o in own:
                o.close()
        stats["wall_s"] = time.perf_counter() - t0
        result = CampaignResult.from_frames(frames, self.names, self.meta(), stats)
        checkpoint()
        return result

    @staticmethod
    def _pilot(ev, todo, values, batch_size, finish, stats):
        """Batches in the client, doubling until one (after a warm-up batch) takes
        ``_PILOT_SECONDS`` (they are real samples and are kept): (position, time per sample)."""
        pos = 0
        size = 64 if getattr(ev, "batched", False) else 1
        t_sample, warm = None, True
        while pos < todo.size:
            idx = todo[pos:pos + (batch_size or size)]
            res = ev.run(idx, values[idx])
            finish(res)
            pos += idx.size
            t_sample = res.seconds / idx.size
            stats["batch_size"] = int(idx.size)
            if batch_size is not None or (not warm and res.seconds >= _PILOT_SECONDS):
                break
            if res.seconds < _PILOT_SECONDS:
                size *= 2
            warm = False
        stats["sample_time_s"] = t_sample
        return pos, t_sample


class _Scheduler:
    """The samples ``todo`` evaluated on the workers of ``client``, each task pinned to a
    worker so that two are queued on every worker from the start (a probe, then a second
    probe that sizes itself from the first's measured time per sample, on the worker: no
    worker waits for the client's answer to its probe), then guided batches, the last
    ones sized so that the workers are predicted to finish together; each finished one
    handed to ``finish``."""

    def __init__(self, client, ev, rule, todo, batch_size, finish, stats) -> None:
        self.client, self.ev, self.rule, self.fixed_size = client, ev, rule, batch_size
        self.finish, self.stats = finish, stats
        self.pool = [todo]
        self.left = int(todo.size)
        self.addresses = _worker_addresses(client)
        self.nw = max(len(self.addresses), 1)
        self.share = max(1, math.ceil(todo.size / (8 * self.nw)))   # floor of the overhead bound
        self.times: list[float] = []       # per-sample times measured by the workers [s]
        self.overheads: list[float] = []   # round trip seen by the client minus the work [s]
        self.sizes: list[int] = []
        self.queued: dict = {w: [] for w in self.addresses}   # worker -> predicted work [s] of its tasks
        self.t_worker: dict = {}           # worker -> its last measured time per sample [s]

    def run(self) -> None:
        """Evaluate every sample of ``todo``; the finished batches go to ``finish``."""
        from dask.distributed import as_completed

        stats = self.stats
        stats["workers"] = self.nw
        self.ev_f, self.rule_f = self.client.scatter([self.ev, self.rule], broadcast=True, hash=False)
        self.ac = as_completed()
        self.started: dict = {}
        if self.fixed_size is None:
            cap = min(math.ceil(self.left / (2 * self.nw)), 8192 if getattr(self.ev, "batched", False) else 4096)
            for seconds in (_PILOT_SECONDS, 2 * _PILOT_SECONDS):
                for w in self.addresses:
                    if self.left:
                        self._submit(w, _probe, self._take(cap), seconds)
        for w in self.addresses:
            self._top_up(w)
        for fut in self.ac:
            res = fut.result()
            t_back = time.perf_counter()
            fut.release()
            kind, t_sent, idx, w, work = self.started.pop(fut.key)
            if w in self.queued and work in self.queued[w]:
                self.queued[w].remove(work)
            if kind == "probe":
                res, t_sample, used = res
                if used < idx.size:
                    self._give_back(idx[used:])
            else:
                t_sample = res.seconds / len(res) if len(res) else None
            if t_sample:
                self.times.append(t_sample)
                self.t_worker[w] = t_sample
            if len(res):
                if kind != "probe":
                    self.overheads.append(max(t_back - t_sent - res.seconds, 0.0))
                self.finish(res)
            self._top_up(w)
            if self.ac.count() == 0 and self.left:    # every worker gone idle (a lost worker): any will do
                self._top_up(None)
        stats["sample_time_s"] = float(np.median(self.times)) if self.times else stats.get("sample_time_s")
        stats["task_overhead_s"] = float(min(self.overheads)) if self.overheads else None
        if self.sizes:
            stats["batch_size"] = max(self.sizes)
            stats["batch_size_min"] = min(self.sizes)

    def _top_up(self, w) -> None:
        """Submit batches to worker ``w`` until two are queued there (none before a time is measured)."""
        while self.left and len(self.queued.get(w, ())) < 2:
            size = self._next_size(w)
            if size is None:
                return
            idx = self._take(size)
            self.sizes.append(int(idx.size))
            self._submit(w, _run_batch, idx)

    def _next_size(self, w) -> int | None:
        if self.fixed_size is not None:
            return self.fixed_size
        if not self.times:
            return None
        t = max(float(np.median(self.times)), 1e-9)
        overhead = min(self.overheads) if self.overheads else 0.0
        floor = min(math.ceil(overhead / (OVERHEAD_TARGET * t)), self.share)
        ceiling = min(math.ceil(_PART_SECONDS / t), _MAX_BATCH)
        guided = math.ceil(self.left / (2 * self.nw))
        size = max(1, min(max(guided, floor), ceiling))
        balanced = self._balanced_share(w, t)
        if balanced is not None and balanced < size:
            least = math.ceil(_TAIL_SECONDS / t)   # a smaller task costs more than it evens out
            if balanced < least and self.queued.get(w):
                return None       # this worker is predicted to finish last already: the others take the rest
            size = max(balanced, min(least, self.left), 1)
        return int(size)

    def _balanced_share(self, w, t: float) -> int | None:
        """Samples for worker ``w`` such that every worker is predicted to finish together
        (each one's queued work, at its own measured time per sample, plus its share of the
        samples left); None while any worker is unmeasured or ``w`` is not one of them."""
        if w not in self.queued or len(self.t_worker) < len(self.queued):
            return None
        rate = {v: 1.0 / max(self.t_worker[v], 1e-12) for v in self.queued}       # samples per second
        busy = {v: sum(self.queued[v]) for v in self.queued}
        # the common end T (from now): sum over workers of max(T - busy, 0) * rate = left
        order = sorted(self.queued, key=busy.get)
        total_rate = total_busy = 0.0
        end = 0.0
        for k, v in enumerate(order):
            total_rate += rate[v]
            total_busy += busy[v] * rate[v]
            end = (self.left + total_busy) / total_rate
            if k + 1 == len(order) or end <= busy[order[k + 1]]:
                break
        return int(math.ceil((end - busy[w]) * rate[w]))

    def _submit(self, w, fn, idx, *args) -> None:
        t = self.t_worker.get(w) or (float(np.median(self.times)) if self.times else 0.0)
        work = float(idx.size * t) if fn is _run_batch else float(args[0])
        where = {} if w is None else {"workers": [w], "allow_other_workers": True}
        fut = self.client.submit(fn, self.ev_f, self.rule_f, idx, *args, pure=False, **where)
        self.started[fut.key] = ("probe" if fn is _probe else "batch", time.perf_counter(), idx, w, work)
        self.queued.setdefault(w, []).append(work)
        self.ac.add(fut)

    def _take(self, n: int) -> np.ndarray:
        """The next ``n`` samples not yet handed out (fewer at the end)."""
        out, need = [], n
        while need and self.pool:
            head = self.pool[0]
            out.append(head[:need])
            if head.size <= need:
                self.pool.pop(0)
            else:
                self.pool[0] = head[need:]
            need -= out[-1].size
        idx = np.concatenate(out) if len(out) > 1 else out[0]
        self.left -= int(idx.size)
        return idx

    def _give_back(self, idx: np.ndarray) -> None:
        self.pool.insert(0, idx)
        self.left += int(idx.size)


def _worker_addresses(client) -> list:
    """The addresses of the workers the scheduler knows (sorted), or ``[None]`` when it
    lists none yet (tasks then go wherever the scheduler puts them)."""
    import inspect

    try:
        takes_n = "n_workers" in inspect.signature(client.scheduler_info).parameters
    except (TypeError, ValueError):
        takes_n = False
    info = client.scheduler_info(n_workers=-1) if takes_n else client.scheduler_info()
    return sorted(info["workers"]) or [None]


def _whole(name: str, value, minimum: int) -> int:
    """``value`` as an int >= ``minimum``; TypeError (not an integer) or ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer >= {minimum}, got {type(value).__name__} {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _check_memory(samples: int, n_params: int) -> None:
    """ValueError before drawing more samples than fit in memory (the message says how many fit)."""
    from ..stability.scaled_charpoly import _MEMORY_FRACTION, _available_memory

    per = _BYTES_PER_SAMPLE + _BYTES_PER_SAMPLE_AND_PARAMETER * n_params
    need, avail = float(samples) * per, _available_memory()
    limit = _MEMORY_FRACTION * avail
    if need > limit:
        raise ValueError(f"samples={samples:,}: {n_params} sampled parameters need about {need / 1e9:.3g} GB "
                         f"({per} B per sample), more than {_MEMORY_FRACTION:.0%} of the {avail / 1e9:.3g} GB of "
                         f"memory available; at most {int(limit // per):,} samples fit. Run campaigns of fewer "
                         "samples (other seeds) and join their tables.")


def _check_condition(pending: list, df, names) -> None:
    """Check the yield condition in ``pending`` on the first batch with outputs (then clear it)."""
    if not pending or not any(c not in ("sample", "error", *names) for c in df.columns):
        return
    table = df.to_frame() if isinstance(df, BatchResult) else df
    condition_mask(table, pending[0])   # ValueError for an unknown column or a bad query
    pending.clear()


def _run_batch(ev, rule, indices) -> BatchResult:
    """On a worker: the batch's result, with the sampled values drawn there by ``rule``."""
    return ev.run(indices, rule.values(indices))


def _probe(ev, rule, indices, seconds: float):
    """On a worker: about ``seconds`` of work from ``indices``. The first probe an evaluator
    runs on a worker doubles batches from the evaluator's first size until one (after a
    warm-up batch) takes ``seconds``, and leaves the time per sample it measured on the
    evaluator there; a later probe takes that many seconds' worth in one batch.
    Returns (the joined result, time per sample [s] of the last batch, samples used)."""
    values = rule.values(indices)
    known = getattr(ev, _MEASURED, None)
    if known:
        n = int(min(max(math.ceil(seconds / known), 1), indices.size))
        res = ev.run(indices[:n], values[:n])
        t_sample = res.seconds / max(len(res), 1)
        _remember(ev, t_sample)
        return res, t_sample, n
    size = 64 if getattr(ev, "batched", False) else 1
    parts, pos, warm, t_sample = [], 0, True, 0.0
    while pos < indices.size:
        res = ev.run(indices[pos:pos + size], values[pos:pos + size])
        parts.append(res)
        pos += len(res)
        t_sample = res.seconds / max(len(res), 1)
        if not warm and res.seconds >= seconds:
            break
        if res.seconds < seconds:
            size *= 2
        warm = False
    if not warm:
        _remember(ev, t_sample)
    return BatchResult.join(parts), t_sample, pos


_MEASURED = "_worker_sample_seconds"


def _remember(ev, t_sample: float) -> None:
    """Keep a worker's measured time per sample on its copy of the evaluator (for its next probe)."""
    try:
        setattr(ev, _MEASURED, t_sample)
    except AttributeError:   # an evaluator without a __dict__: every probe measures afresh
        pass


def progress_bar(total: int, initial: int, enabled: bool | None, desc: str = "campaign", unit: str = "sample"):
    """A tqdm bar for a run (a campaign's samples, a chunked map's points).

    Parameters
    ----------
    total, initial : int
        The count when done, and done already (resumed).
    enabled : bool or None
        Draw it; None: when stderr is a terminal, or ``WORKBENCH_PROGRESS=1`` (``0`` never).
    desc, unit : str
        Its label and unit.

    Returns
    -------
    tqdm.tqdm
    """
    from tqdm.auto import tqdm

    if enabled is None:
        flag = os.environ.get("WORKBENCH_PROGRESS")
        enabled = flag not in ("0", "", "false", "no") if flag is not None else sys.stderr.isatty()
    return tqdm(total=total, initial=initial, unit=unit, disable=not enabled, smoothing=0.1, desc=desc,
                dynamic_ncols=True)


def _resolve(target, evaluate, params, fixed):
    """(name -> Param, evaluate label, factory(names, params, fixed, seed) -> evaluator)."""
    from ..model import Model

    def fn_factory(fn):
        return lambda names, pd, fx, seed: FunctionEvaluator(fn, names, pd, fx, seed)

    if isinstance(target, Model):
        pd = target.params
        if callable(evaluate):
            return pd, getattr(evaluate, "__name__", "function"), fn_factory(evaluate)
        label = _model_evaluation(evaluate, pd, "a Model")
        return pd, label, lambda names, p, fx, seed: model_evaluator(target, label, names, fx)
    if isinstance(target, ModuleType):
        name = target_label(target)
        if not hasattr(target, "PARAMS"):
            raise TypeError(f"case {name} has no PARAMS; a campaign needs its parameters")
        pd = param_dict(target.PARAMS)
        table = getattr(target, "CAMPAIGN", None) or {}
        if not isinstance(table, Mapping):
            raise TypeError(f"{name}.CAMPAIGN must be a dict of name -> function")
        if callable(evaluate):
            return pd, getattr(evaluate, "__name__", "function"), fn_factory(evaluate)
        if evaluate is None and table:
            evaluate = next(iter(table))
        if evaluate in table:
            return pd, evaluate, fn_factory(table[evaluate])
        build = getattr(target, "build", None)
        if not callable(build):
            raise ValueError(f"case {name} cannot evaluate {evaluate!r}; choices: {', '.join(table) or 'none'}")
        try:
            label = _model_evaluation(evaluate, pd, f"case {name}")
        except ValueError as exc:
            raise ValueError(f"{exc}; its CAMPAIGN offers: {', '.join(table)}" if table else str(exc)) from None

        def factory(names, p, fx, seed):
            return model_evaluator(build(**fx), label, names, {})
        return pd, label, factory
    if callable(target):
        if params is None:
            raise ValueError("a campaign over a function needs params= (the nominal values)")
        if isinstance(params, Mapping) and not all(isinstance(v, Param) for v in params.values()):
            pd = {n: Param(n, float(v)) for n, v in params.items()}
        else:
            pd = param_dict(params)
        fn = evaluate if callable(evaluate) else target

        def factory(names, p, fx, seed):  # a bare function gets every value: the nominals are ours
            base = {n: q.value for n, q in p.items() if n not in names}
            return FunctionEvaluator(fn, names, p, {**base, **fx}, seed)
        return pd, getattr(fn, "__name__", "function"), factory
    raise TypeError(f"case_or_model must be a case module, a Model or a function, got {type(target).__name__}")


def _model_evaluation(evaluate, params: Mapping[str, Param], what: str) -> str:
    """The model evaluation ``evaluate`` checked (its parameter known): its label."""
    if evaluate is not None and not isinstance(evaluate, str):
        raise TypeError(f"evaluate must be a text or a function, got {type(evaluate).__name__}")
    try:
        kind, args = parse_model_evaluation(evaluate)
    except ValueError as exc:
        raise ValueError(f"{what} cannot evaluate {evaluate!r}: {exc}") from None
    if kind == "critical" and args[0] not in params:
        raise ParameterError(f"evaluate {evaluate!r}: unknown parameter {args[0]!r}; known: {', '.join(params)}")
    return "stability" if evaluate is None else str(evaluate).strip()
