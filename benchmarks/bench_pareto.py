"""Pareto fronts and multi-start on the default seat problem: serial against 2 Dask workers,
and the warm-started front against cold solves, measured in one run.

Rows (wall time, every solve verified):

* ``front warm``: an 8-point index vs seat-travel front, serial, one NLP for the sweep,
  each point warm from the previous one (``pareto_front(..., warm=True)``);
* ``front cold``: the same 8 points, serial, each a cold solve from the problem's initial
  design (``warm=False``): the baseline of the warm ratio (target >= 2);
* ``front dask``: the same front on a local Dask cluster of 2 workers (cold points);
* ``multi-start serial`` / ``multi-start dask``: 8 Sobol starts (seed 0), serially and on
  2 workers; the ratio is the speed-up of the cluster.

Both fronts also solve the single-objective travel optimum (one more solve each). The
machine's load average is printed before and after: on a shared 2-core machine the
Dask rows compete with other processes, so read the ratios with the load.

    nice -n 10 python benchmarks/bench_pareto.py [--points 8] [--starts 8]
        [--output benchmarks/results/bench_pareto.txt]
"""

from __future__ import annotations

import argparse
import datetime
import os
import time
from pathlib import Path

import numpy as np

from passenger_ocp.ocp import multi_start, pareto_front, seat_problem


def load():
    return "load average %.2f %.2f %.2f" % os.getloadavg()


def timed(fn):
    tic = time.perf_counter()
    out = fn()
    return time.perf_counter() - tic, out


def front_line(name, t, front):
    a, b = front.values("index"), front.values("seat_travel")
    ok = sum(p.success for p in front.points)
    its = [p.result.iterations if p.result is not None else -1 for p in front.points]
    return (f"{name:<20s} {t:8.1f} s  {ok}/{len(front.points)} verified, monotone="
            f"{front.is_monotone()}, index {a[0]:.6g} .. {a[-1]:.6g} J, travel "
            f"{b[0] * 1e3:.4f} .. {b[-1] * 1e3:.4f} mm, iterations {its}")


def ms_line(name, t, ms):
    return (f"{name:<20s} {t:8.1f} s  optima {[round(j, 9) for j in ms.objectives]} J, "
            f"failed {len(ms.failures)}, starts per optimum "
            f"{[len(o.starts) for o in ms.optima]}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=8)
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--output", default="benchmarks/results/bench_pareto.txt")
    args = ap.parse_args(argv)
    lines = [f"bench_pareto {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, "
             f"{os.cpu_count()} CPUs, default seat problem (paper passenger, 6 variables, "
             f"transcription 'auto' = single shooting)", f"before: {load()}"]
    print("\n".join(lines), flush=True)

    def row(text):
        lines.append(text)
        print(text, flush=True)

    pb = seat_problem()
    t_warm, f_warm = timed(lambda: pareto_front(pb, "index", "seat_travel",
                                                points=args.points, warm=True))
    row(front_line("front warm", t_warm, f_warm))
    t_cold, f_cold = timed(lambda: pareto_front(pb, "index", "seat_travel",
                                                points=args.points, warm=False))
    row(front_line("front cold", t_cold, f_cold))
    dev = float(np.max(np.abs(f_warm.values("index") / f_cold.values("index") - 1)))
    row(f"warm front vs cold solves: ratio {t_cold / t_warm:.2f} (target >= 2); largest "
        f"index difference {dev:.2e}")
    t_fd, f_dask = timed(lambda: pareto_front(pb, "index", "seat_travel", points=args.points,
                                              scheduler="local", n_workers=args.workers))
    row(front_line(f"front dask x{args.workers}", t_fd, f_dask))
    row(f"front: dask {args.workers} workers vs serial cold: ratio {t_cold / t_fd:.2f}, vs "
        f"serial warm {t_warm / t_fd:.2f}")
    t_ms, ms = timed(lambda: multi_start(pb, starts=args.starts, seed=0))
    row(ms_line("multi-start serial", t_ms, ms))
    t_md, md = timed(lambda: multi_start(pb, starts=args.starts, seed=0, scheduler="local",
                                         n_workers=args.workers))
    row(ms_line(f"multi-start dask x{args.workers}", t_md, md))
    row(f"multi-start: dask {args.workers} workers vs serial: ratio {t_ms / t_md:.2f}")
    row(f"after: {load()}")
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
