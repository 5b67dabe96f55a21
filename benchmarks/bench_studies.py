"""Benchmark of the passenger comfort studies: Dask on 2 workers against the machine's own
ceiling, and cases per minute, measured in one run.

The same seat-design study (``seat_hump``: a 0.02 m hump at 5 m/s, default 3.5 s drives,
smooth elements, the evaluators' default tolerances) runs, in every repetition and in this
order:

* **serial** in this process (``run_study(parallel=False)``);
* **plain pair**: the same cases split between two independent Python processes started
  side by side (``multiprocessing`` spawn, no Dask; each evaluates its half with
  ``execute_case`` after a warm-up, both start together at a barrier). Its speed-up over
  serial is the *ceiling* this machine allows two workers: two processes sharing the two
  cores, their caches and the other load;
* **Dask**: a local cluster of ``--workers`` single-threaded worker processes
  (``run_study(scheduler=client)``).

All processes are warm (models built, packages imported) before they are timed. Printed:
cases per minute of each mode, the speed-ups, the *efficiency* = Dask speed-up / ceiling
(target >= 0.9), CPU per case, and the load average. Medians over ``--repeat``
repetitions; the cluster start-up is reported separately.

    python benchmarks/bench_studies.py [--cases 96] [--duration 3.5] [--workers 2] [--repeat 5]
"""

from __future__ import annotations

import argparse
import datetime
import multiprocessing as mp
import os
import resource
import time

import numpy as np


def _study(name, n, duration, seed):
    from passenger_ocp.studies import make_study

    k = np.geomspace(30e3, 240e3, n)
    return make_study(name, "seat_hump", grid={"k_seat": k.tolist()},
                      fixed={"duration": duration}, seed=seed,
                      metrics=("index", "awz_seat", "vdvz_seat", "cushion_travel"))


def _cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _plain_worker(cases, duration, ready, go, results, slot):
    """One plain process: warm up, wait at the barrier, evaluate its cases."""
    from passenger_ocp.studies.runner import execute_case
    from passenger_ocp.threads import thread_limit

    with thread_limit(1):
        warm = _study("bench_warm_plain", 2, duration, 1)
        for c in warm.cases():
            execute_case(warm.evaluate, c.key, c.index, c.arguments, c.seed, warm.metrics)
        study = _study("bench", int(cases[0]), duration, 0)
        mine = [c for c in study.cases() if c.index in set(cases[1])]
        ready.wait()
        go.wait()
        t0, c0 = time.perf_counter(), _cpu()
        for c in mine:
            execute_case(study.evaluate, c.key, c.index, c.arguments, c.seed, study.metrics)
        results[slot] = (time.perf_counter() - t0, _cpu() - c0)


def plain_pair(n, duration, ctx):
    """(wall of the slower process, total CPU) of two plain processes running the n cases
    (even indices in one, odd in the other) side by side."""
    ready, go = ctx.Barrier(3), ctx.Barrier(3)
    with ctx.Manager() as manager:
        results = manager.dict()
        procs = [ctx.Process(target=_plain_worker,
                             args=((n, list(range(k, n, 2))), duration, ready, go, results, k))
                 for k in (0, 1)]
        for p in procs:
            p.start()
        ready.wait()
        go.wait()
        for p in procs:
            p.join()
        walls = [results[k][0] for k in (0, 1)]
        cpus = [results[k][1] for k in (0, 1)]
    return max(walls), sum(cpus), walls


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=96)
    ap.add_argument("--duration", type=float, default=3.5, help="simulated s per case")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=5, help="repetitions (medians reported)")
    args = ap.parse_args(argv)
    import distributed

    from passenger_ocp.studies import run_study
    from passenger_ocp.threads import thread_limit

    print(f"# bench_studies  {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC; "
          f"load average before {os.getloadavg()}; CPUs available "
          f"{len(os.sched_getaffinity(0))}")
    ctx = mp.get_context("spawn")
    n = args.cases
    study = _study("bench", n, args.duration, 0)
    with thread_limit(1):
        run_study(_study("bench_warm_serial", 2, args.duration, 1), parallel=False,
                  checkpoint_dir=None)
    t0 = time.perf_counter()
    cluster = distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                       processes=True, dashboard_address=":0")
    client = distributed.Client(cluster, set_as_default=False)
    t_start = time.perf_counter() - t0
    rows = {"serial": [], "plain pair": [], "Dask": []}
    try:
        run_study(_study("bench_warm_dask", 2 * args.workers, args.duration, 1),
                  scheduler=client, checkpoint_dir=None)
        for rep in range(args.repeat):
            with thread_limit(1):
                w0, c0 = time.perf_counter(), _cpu()
                serial = run_study(study, parallel=False, checkpoint_dir=None)
                rows["serial"].append((time.perf_counter() - w0, _cpu() - c0))
            wall, cpu, walls = plain_pair(n, args.duration, ctx)
            rows["plain pair"].append((wall, cpu))
            cpu0 = sum(client.run(_cpu).values())
            w0 = time.perf_counter()
            par = run_study(study, scheduler=client, checkpoint_dir=None)
            rows["Dask"].append((time.perf_counter() - w0,
                                 sum(client.run(_cpu).values()) - cpu0))
            print(f"# repetition {rep + 1}: serial {rows['serial'][-1][0]:.2f} s, plain pair "
                  f"{wall:.2f} s (the two: {walls[0]:.2f}, {walls[1]:.2f}), Dask "
                  f"{rows['Dask'][-1][0]:.2f} s; load {os.getloadavg()[0]:.2f}")
    finally:
        client.close()
        cluster.close()
    same = all(np.array_equal(serial[m].values, par[m].values) for m in study.metrics)
    med = {k: np.median(np.array(v), axis=0) for k, v in rows.items()}
    ts = med["serial"][0]
    print(f"study: {n} cases of {args.duration:g} s simulated (seat_hump, smooth, spline); "
          f"medians of {args.repeat}")
    for k in rows:
        w, c = med[k]
        print(f"{k:11s}: {w:6.2f} s wall, {60 * n / w:7.1f} cases/min, CPU {c / n * 1e3:5.0f} "
              f"ms/case, speed-up {ts / w:4.2f}x")
    ceiling = ts / med["plain pair"][0]
    speedup = ts / med["Dask"][0]
    print(f"ceiling (two plain processes) {ceiling:.2f}x; Dask {speedup:.2f}x; efficiency "
          f"{speedup / ceiling:.2f} (target >= 0.9); per-repetition efficiency "
          + ", ".join(f"{(s[0] / d[0]) / (s[0] / p[0]):.2f}" for s, p, d in
                      zip(rows["serial"], rows["plain pair"], rows["Dask"])))
    print(f"cluster start-up {t_start:.2f} s (not included); identical results serial vs "
          f"Dask: {same}")
    print(f"# load average after {os.getloadavg()}")
    return {"ceiling": ceiling, "speedup": speedup, "efficiency": speedup / ceiling,
            "serial_cpm": 60 * n / ts, "dask_cpm": 60 * n / med["Dask"][0]}


if __name__ == "__main__":
    main()
