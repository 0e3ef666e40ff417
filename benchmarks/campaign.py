"""Campaigns: serial vs a Dask LocalCluster, side by side in one process.

1. Stability checks: the electrodynamic isolator of seed 001 (7 states, its case's
   ``build``) with +-10 % on masses, springs, coil and gain, N = 1e5 samples, the default
   Model evaluation (eigenvalues of A(p) + exact Routh count, vectorised per batch).
2. Closed-loop runs: a two-mass isolator (machine m1 on k1, c1 over a frame m2 on k2, c2,
   an actuator force between them) with an LQR designed once for the nominal plant,
   each sample a sampled plant (+-10 % masses and springs) under its own random force
   (white, 10 s at 1 kHz, 1e4 steps of the exact zero-order-hold discretisation): RMS of
   the machine displacement and of the actuator force. N = 200.

Printed for each: serial seconds and LocalCluster seconds (the cluster started beforehand;
its start time printed apart), run side by side in rounds that alternate which route goes
first (the machine may be shared: each round's ratio is printed, then the median and the
range), the batch sizes chosen (largest .. smallest: guided batches, sized from the time
per sample measured on the workers), the measured task overhead, the per-sample
overhead = (workers x cluster time - serial time) / N, the extra worker-seconds each
sample costs on the cluster, and the CPU time per sample of the serial run, of the
workers (every thread of their processes) and of this process during the cluster run
(the client and the LocalCluster's scheduler). From those CPU times, "idle est." is the
speed-up the same runs give on idle cores: serial CPU / max(workers' CPU / workers, all
the cluster's CPU / cores); when other jobs share the cores the measured wall-time ratio
is lower (the processes of one session share one scheduling group), the estimate is not.
"ceiling" is the cores' own parallel capacity in that round, as the workers see it: the same
fixed pure-Python work timed on one worker alone, then on every worker at once (workers x
alone / together); an ideal campaign reaches it, and on a machine whose cores are shared
with other machines it is below the number of workers.

    python benchmarks/campaign.py [N_STABILITY] [N_CLOSED_LOOP] [WORKERS] [ROUNDS]   (defaults 1e5, 200, cores, 5)
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from workbench.campaign import Campaign, uniform  # noqa: E402
from workbench.campaign.cluster import local_client  # noqa: E402

NOMINAL = {"m1": 50.0, "m2": 5.0, "k1": 4.5e4, "k2": 8e3, "c1": 35.5, "c2": 6.5}


def _plant(m1, m2, k1, k2, c1, c2):
    """x = (x1, x2, v1, v2); u = actuator force (+ on m1, - on m2); w = disturbance on m1."""
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1],
                  [-k1 / m1, k1 / m1, -c1 / m1, c1 / m1],
                  [k1 / m2, -(k1 + k2) / m2, c1 / m2, -(c1 + c2) / m2]])
    B = np.array([[0.0], [0.0], [1 / m1], [-1 / m2]])
    W = np.array([[0.0], [0.0], [1 / m1], [0.0]])
    return A, B, W


def _lqr_nominal():
    import control

    A, B, _ = _plant(**NOMINAL)
    K, _, _ = control.lqr(A, B, np.diag([1e8, 1e6, 1e2, 1e2]), np.array([[1.0]]))
    return np.asarray(K)


K_NOM = _lqr_nominal()


def closed_loop_rms(m1, m2, k1, k2, c1, c2, seed, dt=1e-3, steps=10_000):
    """RMS of x1 [m] and of the actuator force [N] of the sampled plant under the nominal LQR."""
    from scipy.linalg import expm

    A, B, W = _plant(m1, m2, k1, k2, c1, c2)
    Acl = A - B @ K_NOM
    n = Acl.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n:] = Acl * dt, W * dt
    E = expm(M)
    Ad, Wd = E[:n, :n], E[:n, n]
    w = np.random.default_rng(seed).standard_normal(steps) * 100.0  # N
    x = np.zeros(n)
    s1 = su = 0.0
    k = K_NOM[0]
    for i in range(steps):
        x = Ad @ x + Wd * w[i]
        s1 += x[0] * x[0]
        u = k @ x
        su += u * u
    if not np.isfinite(s1):
        raise FloatingPointError("closed loop diverged")
    return {"stable": float(np.max(np.linalg.eigvals(Acl).real) < 0), "rms_x1": np.sqrt(s1 / steps),
            "rms_force": np.sqrt(su / steps)}


def _worker_cpu(client) -> float:
    """CPU seconds used so far by all the worker processes (every thread)."""
    return sum(client.run(time.process_time).values())


def _spin(n: int = 8_000_000) -> float:
    """A fixed amount of pure-Python work (no memory traffic); returns its wall time [s]."""
    t = time.perf_counter()
    s = 0
    for i in range(n):
        s += i
    return time.perf_counter() - t


def _ceiling(client) -> float:
    """The cores' own parallel capacity as the workers see it now: (workers) x the time of a
    fixed work on one worker alone / the longest time of the same work on every worker at
    once (each timed where it runs). An
    ideal campaign reaches it; where the machine's cores are shared it is below the number
    of workers."""
    addrs = sorted(client.scheduler_info()["workers"])
    alone = client.submit(_spin, pure=False, workers=[addrs[0]]).result()
    together = client.gather([client.submit(_spin, pure=False, workers=[a]) for a in addrs])
    return len(addrs) * alone / max(together)         # the work's own times, no round trip


def _row(label, n, serial, cluster, res, workers, cpu, ceiling):
    st = res.stats
    over = (workers * cluster - serial) / n
    sizes = f"{st.get('batch_size') or 0}..{st.get('batch_size_min') or st.get('batch_size') or 0}"
    # on idle cores the cluster needs max(workers' CPU / workers, all its CPU / cores) of wall time
    cores = os.cpu_count() or 1
    idle = cpu["serial"] / max(cpu["workers"] / workers, (cpu["workers"] + cpu["client"]) / cores)
    print(f"{label:<30} {n:>7d} {serial:>9.3f} {cluster:>9.3f} {serial / cluster:>8.2f}x {sizes:>13} "
          f"{1e3 * (st.get('task_overhead_s') or 0):>8.2f} {1e6 * over:>10.1f} {1e6 * cpu['serial'] / n:>8.2f} "
          f"{1e6 * cpu['workers'] / n:>8.2f} {1e6 * cpu['client'] / n:>8.2f} {idle:>8.2f}x {ceiling:>8.2f}x  "
          f"load {os.getloadavg()[0]:.1f}")
    return serial / cluster, idle


def _rounds(label, camp, client, n, workers, rounds):
    """Serial and cluster runs alternating (which goes first alternates too); the tables
    must be equal; each round's row printed; the ratios and the last results returned."""
    import pandas as pd

    ratios, estimates, ceilings = [], [], []
    for r in range(rounds):
        order = ("serial", "cluster") if r % 2 == 0 else ("cluster", "serial")
        times, res, cpu = {}, {}, {}
        for route in order:
            t, c, w = time.perf_counter(), time.process_time(), _worker_cpu(client)
            res[route] = camp.run(serial=True) if route == "serial" else camp.run(client=client)
            times[route] = time.perf_counter() - t
            if route == "serial":
                cpu["serial"] = time.process_time() - c
            else:
                cpu["client"], cpu["workers"] = time.process_time() - c, _worker_cpu(client) - w
        pd.testing.assert_frame_equal(res["serial"].table, res["cluster"].table)
        ceilings.append(_ceiling(client))
        ratio, idle = _row(f"{label} #{r + 1}", n, times["serial"], times["cluster"], res["cluster"], workers, cpu,
                           ceilings[-1])
        ratios.append(ratio)
        estimates.append(idle)
    return ratios, estimates, ceilings, res["serial"]


def main(n_stab: int = 100_000, n_cl: int = 200, workers: int | None = None, rounds: int = 5) -> None:
    """Run the two campaigns serially and on a LocalCluster, in alternating rounds; print the table and the ratios."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from cases import electrodynamic_isolator as ei

    workers = workers or os.cpu_count() or 1
    t = time.perf_counter()
    client, owned = local_client(workers)        # the LocalCluster Campaign.run starts
    start = time.perf_counter() - t
    print(f"LocalCluster: {workers} single-threaded worker processes, started in {start:.2f} s "
          f"(not in the times below); {os.cpu_count()} cores")
    print(f"{'campaign':<30} {'N':>7} {'serial s':>9} {'cluster s':>9} {'speed-up':>9} {'batches':>13} "
          f"{'task ms':>8} {'us/sample':>10} {'CPU us/sample: serial, workers, client':>26} {'idle est.':>9} "
          f"{'ceiling':>9}")
    try:
        tol = {n: uniform(rel=0.1) for n in ("m1", "m2", "m3", "c1", "c2", "c3", "Bl", "L", "R", "K1")}
        camp = Campaign(ei.build(), tol, samples=n_stab, seed=1)   # the Model: vectorised stability (the case's own CAMPAIGN evaluator is per sample)
        camp.evaluator()                      # build the compiled function once, outside the timing
        camp.run(client=client, batch_size=max(1, n_stab // (4 * workers)))   # the workers receive it once before
        stab, stab_idle, stab_ceil, rs = _rounds("stability checks (7 states)", camp, client, n_stab, workers, rounds)

        tol = {n: uniform(rel=0.1) for n in ("m1", "m2", "k1", "k2")}
        camp = Campaign(closed_loop_rms, tol, samples=n_cl, seed=2, params=NOMINAL)
        loop, loop_idle, loop_ceil, rs2 = _rounds("closed-loop LQR (1e4 steps)", camp, client, n_cl, workers,
                                       max(1, min(rounds, 2)))
    finally:
        for o in owned:
            o.close()
    for label, ratios, idle, ceil in (("stability checks", stab, stab_idle, stab_ceil),
                                      ("closed-loop LQR runs", loop, loop_idle, loop_ceil)):
        print(f"speed-up {label}: median {np.median(ratios):.2f}x over {len(ratios)} rounds "
              f"(min {min(ratios):.2f}x, max {max(ratios):.2f}x); from the CPU times, on idle cores: "
              f"median {np.median(idle):.2f}x; the cores' own ceiling in those rounds: median "
              f"{np.median(ceil):.2f}x (min {min(ceil):.2f}x, max {max(ceil):.2f}x)")
    print(f"tables equal (serial vs cluster): yes; stability yield {rs.yield_('stable')}; "
          f"closed loop: rms_x1 median {rs2.quantiles('rms_x1')['q50']:.3g} m, yield {rs2.yield_('stable')}")


if __name__ == "__main__":
    args = [int(float(a)) for a in sys.argv[1:]]
    main(*args)
