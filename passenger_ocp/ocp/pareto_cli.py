"""Command line of the Pareto fronts: ``passenger-ocp pareto CONFIG.toml`` and
``--pareto A,B`` on the design commands (:mod:`passenger_ocp.ocp.cli`).

A design TOML file (``docs/cli.md``) with a ``[pareto]`` table::

    [pareto]
    problem = "seat"                       # or "suspension"
    metrics = ["index", "seat_travel"]     # minimized, bounded
    points = 8
    warm = true                            # serially, each point from the previous one
    scheduler = "local"                    # optional: Dask ("local" or tcp://host:port)
    n_workers = 2

writes ``front.csv``, ``front.nc`` (with xarray), ``front.png`` (unless ``--no-plots``)
and ``summary.json`` in the output directory (``docs/design_studies.md``).
"""

from __future__ import annotations

import json
import sys

from .._cliutil import EXIT_FAILED, EXIT_INVALID, EXIT_OK
from ..errors import ParameterError, SolverError

__all__ = ["PARETO_KEYS", "run_pareto"]

#: Keys of the ``[pareto]`` table.
PARETO_KEYS = {"problem", "metrics", "points", "warm", "scheduler", "n_workers"}


def _metrics(text):
    names = [m.strip() for m in str(text).split(",") if m.strip()]
    if len(names) != 2:
        raise ParameterError(f"--pareto takes two metrics A,B (A minimized, B bounded), got "
                             f"{text!r}")
    return names


def run_pareto(problem, cfg, args, transcription, options, out, plots):
    """Compute and write the Pareto front of ``problem`` for the design commands; returns
    the exit code (0: every point verified, 1: some point failed, 2: an end of the front
    could not be found)."""
    from .pareto import pareto_front

    spec = dict(cfg.get("pareto", {}))
    first, second = _metrics(args.pareto)
    points = args.points if getattr(args, "points", None) is not None \
        else spec.get("points", 8)
    scheduler = spec.get("scheduler")
    n_workers = spec.get("n_workers")
    warm = spec.get("warm", True)
    print(f"Pareto front: minimize {first} with {second} bounded, {points} points", flush=True)
    try:
        front = pareto_front(problem, first, second, points=points,
                             transcription=transcription, options=options,
                             scheduler=scheduler, n_workers=n_workers, warm=warm)
    except SolverError as err:
        (out / "summary.json").write_text(json.dumps(
            {"success": False, "status": err.status, "message": str(err)}, indent=2))
        print(f"FAILED: {err}", file=sys.stderr)
        return EXIT_FAILED
    print(front.summary(), flush=True)
    front.to_csv(out / "front.csv")
    written = ["front.csv"]
    try:
        front.to_netcdf(out / "front.nc")
        written.append("front.nc")
    except ImportError:
        pass
    if plots:
        import matplotlib

        matplotlib.use("Agg")
        ax = front.plot()
        ax.figure.savefig(out / "front.png", dpi=120, bbox_inches="tight")
        written.append("front.png")
    df = front.to_pandas()
    summary = {"success": all(p.success for p in front.points), "mode": front.mode,
               "wall_time": front.wall_time,
               "metrics": [{"name": m.name, "unit": m.unit} for m in front.metrics],
               "points": json.loads(df.to_json(orient="records")),
               "optima": {k: r.to_dict() for k, r in front.optima.items()}}
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    written.append("summary.json")
    print(f"wrote {', '.join(written)} in {out}", flush=True)
    if summary["success"]:
        return EXIT_OK
    for p in front.points:
        if not p.success:
            print(f"INVALID: point {p.index}: {p.error}", file=sys.stderr)
    return EXIT_INVALID
