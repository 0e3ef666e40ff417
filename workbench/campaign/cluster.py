"""The Dask cluster of a campaign or a chunked map: a LocalCluster started for the run, or a
scheduler at an address, used as it is.

A LocalCluster's worker processes are started by ``multiprocessing``'s *spawn*, which
imports the parent's ``__main__`` again in every child: a script that starts a campaign
without ``if __name__ == "__main__":`` would start it again in each worker, and Dask
reports "RuntimeError: Nanny failed to start". :func:`local_client` starts the workers with
``__main__`` hidden from them (its ``__file__`` and ``__spec__`` set aside while the
processes start), so they import the workbench, not the script; functions the script
defines still reach them (Dask sends functions of ``__main__`` by value). Where another
library re-runs a script in a child all the same, :func:`check_not_bootstrapping` stops the
nested run with one line that says what happened. The workers get one thread each and
numpy's and OpenMP's thread counts of one (Dask's settings), glibc's default allocator,
and this process's environment is left as it was (Dask's nannies write their workers'
variables into it, which would make this process's own OpenMP kernels single-threaded).
"""
from __future__ import annotations

import contextlib
import multiprocessing
import os
import sys
from typing import Iterator

__all__ = ["local_client", "connect", "worker_count", "check_not_bootstrapping", "MainGuardError", "ByValue"]


class ByValue:
    """An object holding CasADi symbols (a Model, a reduced polynomial) as it travels to a
    worker: pickled in CasADi's pickle context (plain pickling of SX is refused), so the
    worker receives the object itself, not the code that built it.

    Parameters
    ----------
    obj : object
        The object.
    """

    def __init__(self, obj) -> None:
        self.obj = obj

    def __getstate__(self) -> dict:
        import pickle

        import casadi as ca

        with ca.global_pickle_context():
            return {"data": pickle.dumps(self.obj)}

    def __setstate__(self, state: dict) -> None:
        import pickle

        import casadi as ca

        with ca.global_unpickle_context():
            self.obj = pickle.loads(state["data"])


class MainGuardError(RuntimeError):
    """A campaign or a cluster was started while a new process was importing the script
    (the script lacks ``if __name__ == "__main__":``)."""


def check_not_bootstrapping() -> None:
    """Refuse to start a cluster while this process is a child importing its parent's script.

    Raises
    ------
    MainGuardError
        This process is still starting (``multiprocessing`` is importing the parent's
        ``__main__`` in it), or it is a Dask worker (whose processes cannot start others):
        a script or model file runs its campaign when it is imported; the message says to
        put it under ``if __name__ == "__main__":``.
    """
    if getattr(multiprocessing.current_process(), "_inheriting", False):
        raise MainGuardError("a campaign was started while a new process imported the script that starts it: "
                             "put the script's work under `if __name__ == \"__main__\":`")
    if _in_dask_worker():
        raise MainGuardError("a campaign tried to start a LocalCluster inside a Dask worker (a model file that "
                             "starts a campaign when it is imported?): put that under "
                             "`if __name__ == \"__main__\":`")


def local_client(workers: int | None = None):
    """A Client of a new LocalCluster of single-threaded worker processes that do not
    import the calling script.

    Parameters
    ----------
    workers : int, optional
        Worker processes (default: one per core).

    Returns
    -------
    client : dask.distributed.Client
        Connected to the new cluster.
    owned : list
        The client and the cluster, to be closed in this order when the run ends.

    Raises
    ------
    MainGuardError
        Called while this process is importing its parent's script (see
        :func:`check_not_bootstrapping`).
    """
    import dask
    from dask.distributed import Client, LocalCluster

    check_not_bootstrapping()
    n = workers or os.cpu_count() or 1
    environ = dict(os.environ)
    try:
        # one BLAS / OpenMP thread per worker whatever this process has (its workers inherit it)
        os.environ.update({v: "1" for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")})
        with dask.config.set(_LOCAL_CONFIG), _main_hidden():
            cluster = LocalCluster(n_workers=n, processes=True, threads_per_worker=1, dashboard_address=None,
                                   silence_logs=40)
    finally:
        _restore_environ(environ)   # the nannies set their workers' variables (OMP_NUM_THREADS=1 ...) here too
    client = None
    try:
        client = Client(cluster)
        client.wait_for_workers(n, timeout=120)   # every worker counted from the first batch on
    except BaseException:
        if client is not None:
            client.close()
        cluster.close()
        raise
    return client, [client, cluster]


# the LocalCluster's settings (its processes share the cores with the work):
_LOCAL_CONFIG = {
    # glibc's default allocator for the workers: Dask's MALLOC_TRIM_THRESHOLD_ also fixes the
    # mmap threshold, so every large temporary of a batch is mapped afresh (page faults,
    # about a tenth of a vectorised batch's time)
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    # no statistical profiler in the workers (every 10 ms their event loop walks the
    # stack of the thread at work, taking the GIL from it), no work stealing (a campaign
    # places its own tasks; the balancing pass costs the scheduler's CPU every 100 ms),
    # the system monitor (a dashboard's data, disk counters included) every 2 s instead of
    # 0.5 s, the event loops' responsiveness tick every second instead of 20 ms, and the
    # nannies' memory check of their workers (in this process) every 0.5 s instead of 0.1 s
    "distributed.worker.profile.enabled": False,
    "distributed.worker.memory.monitor-interval": "500ms",
    "distributed.scheduler.work-stealing": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.admin.system-monitor.disk": False,
}


def connect(address: str):
    """A Client connected to the scheduler at ``address``.

    Parameters
    ----------
    address : str
        ``tcp://HOST:PORT`` (or any address Dask accepts).

    Returns
    -------
    dask.distributed.Client

    Raises
    ------
    ConnectionError
        The scheduler cannot be reached (one line naming the address).
    """
    from dask.distributed import Client

    try:
        return Client(address)
    except (OSError, ValueError, TypeError) as exc:
        raise ConnectionError(f"cannot reach the Dask scheduler at {address!r}: {exc}") from None


def worker_count(client) -> int:
    """The number of workers the scheduler knows (at least 1).

    Parameters
    ----------
    client : dask.distributed.Client
        The client.

    Returns
    -------
    int
    """
    import inspect

    try:
        takes_n = "n_workers" in inspect.signature(client.scheduler_info).parameters
    except (TypeError, ValueError):
        takes_n = False
    info = client.scheduler_info(n_workers=-1) if takes_n else client.scheduler_info()
    return max(len(info["workers"]), 1)


def _restore_environ(environ: dict) -> None:
    """``os.environ`` as it was (Dask's nannies update it with the variables of their workers)."""
    for k in [k for k in os.environ if k not in environ]:
        del os.environ[k]
    for k, v in environ.items():
        if os.environ.get(k) != v:
            os.environ[k] = v


def _in_dask_worker() -> bool:
    try:
        from distributed import get_worker

        get_worker()
    except (ImportError, ValueError):
        return False
    return True


@contextlib.contextmanager
def _main_hidden() -> Iterator[None]:
    """``__main__`` without ``__file__`` and ``__spec__`` for the block: processes spawned in
    it do not import the main script (``multiprocessing.spawn.get_preparation_data``)."""
    main = sys.modules.get("__main__")
    if main is None:
        yield
        return
    saved = {k: main.__dict__[k] for k in ("__file__", "__spec__") if k in main.__dict__}
    main.__dict__.pop("__file__", None)
    main.__dict__["__spec__"] = None
    try:
        yield
    finally:
        main.__dict__.pop("__spec__", None)
        main.__dict__.update(saved)
