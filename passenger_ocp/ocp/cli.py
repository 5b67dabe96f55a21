"""Command-line entry points of the design problems.

``design_seat_main(argv)`` runs the seat design (``passenger-ocp design-seat``) and
``design_suspension_main(argv)`` the suspension (+ seat) design
(``passenger-ocp design-suspension``). Both take a TOML file (``--config``) and/or flags
(flags override the file), print the solver's progress, and write into ``--output``:

* ``summary.json`` -- status, iterations, timings, parameters before/after, objective
  (optimizer and verified), constraint margins, per-joint/direction breakdown;
* ``parameters.png`` -- the design variables before/after (relative to the start);
* ``histories.png`` -- verified time histories (initial vs optimized design);
* ``breakdown.png`` -- the index per joint and direction, before/after.

TOML layout (every key optional; unknown keys are errors)::

    [design]
    variables = ["k_seat", "b_seat"]        # or a table: k_seat = [20e3, 200e3]
    include = ["mass", "recline"]           # seat only
    travel_limit = 0.02                     # m
    form = "nonlinear"                      # or "linear"

    [[scenario]]                            # repeat for several, each with a weight
    kind = "hump"                           # "hump", "random_heave", "csv", "road"
    speed = 10.0                            # m/s
    length = 0.5                            # m
    height = 0.03                           # m
    shape = "cosine"                        # or "circular"
    duration = 2.5                          # s
    weight = 1.0
    # kind = "csv": file = "base.csv" with columns t, heave_vel, cruise_vel, pitch_vel
    # kind = "random_heave": rms, band = [1, 20], seed

    [objective]
    joints = ["L5S1", "L4L5"]
    directions = ["axial", "shear", "rotary"]

    [solver]
    transcription = "collocation"           # or "shooting"
    intervals = 50
    degree = 3
    max_iter = 200
    tol = 1e-7
    print_level = 5
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tomllib
from pathlib import Path

import numpy as np

from ..errors import PassengerOCPError, ParameterError, SolverError

__all__ = ["design_seat_main", "design_suspension_main", "build_seat_problem_from_config",
           "load_config", "plan_speed_main", "load_speed_config",
           "build_speed_problem_from_config"]

_SECTIONS = {"design", "scenario", "objective", "solver", "output"}
_DESIGN_KEYS = {"variables", "include", "travel_limit", "keep_contact", "form",
                "suspension_travel", "tyre_load_margin"}
_SCEN_KEYS = {"kind", "speed", "length", "height", "shape", "duration", "dt", "lead", "weight",
              "name", "file", "rms", "band", "seed", "channels", "road_class", "fade",
              "road_seed"}
_OBJ_KEYS = {"joints", "directions", "weights"}
_SOLVER_KEYS = {"transcription", "intervals", "degree", "substeps", "max_iter", "tol",
                "print_level", "hessian_approximation", "linear_solver", "max_wall_time"}


def _check_keys(table, valid, where):
    if not isinstance(table, dict):
        raise ParameterError(f"[{where}] must be a table, got {table!r}")
    unknown = sorted(set(table) - set(valid))
    if unknown:
        raise ParameterError(f"unknown key(s) {unknown} in [{where}]; valid keys: "
                             f"{', '.join(sorted(valid))}")


def load_config(path):
    """Read and check a TOML design file; returns the dict (sections validated)."""
    with open(path, "rb") as fh:
        cfg = tomllib.load(fh)
    _check_keys(cfg, _SECTIONS, "top level")
    _check_keys(cfg.get("design", {}), _DESIGN_KEYS, "design")
    scen = cfg.get("scenario", [])
    if isinstance(scen, dict):
        scen = [scen]
    for i, s in enumerate(scen):
        _check_keys(s, _SCEN_KEYS, f"scenario {i}")
    cfg["scenario"] = scen
    _check_keys(cfg.get("objective", {}), _OBJ_KEYS, "objective")
    _check_keys(cfg.get("solver", {}), _SOLVER_KEYS, "solver")
    return cfg


def _scenario_from(spec, base_dir, *, road=False):
    from . import scenarios as S
    from .problem import Scenario

    kind = spec.get("kind", "hump")
    weight = float(spec.get("weight", 1.0))
    name = spec.get("name")
    if kind == "hump" and not road:
        kw = dict(S.DEFAULT_SEAT_SCENARIO)
        for k in ("speed", "length", "height", "shape", "duration", "dt", "lead"):
            if k in spec:
                kw[k] = spec[k]
        if "channels" in spec:
            kw["channels"] = tuple(spec["channels"])
        return S.hump_scenario(name=name, weight=weight, **kw)
    if kind == "random_heave" and not road:
        kw = {k: spec[k] for k in ("rms", "duration", "dt", "seed") if k in spec}
        if "band" in spec:
            kw["band"] = tuple(spec["band"])
        return S.random_heave_scenario(name=name, weight=weight, **kw)
    if kind == "csv" and not road:
        path = Path(spec["file"])
        if not path.is_absolute():
            path = Path(base_dir) / path
        data = np.genfromtxt(path, delimiter=",", names=True)
        cols = data.dtype.names
        need = ("t",)
        for n in need:
            if n not in cols:
                raise ParameterError(f"{path}: needs a column 't' (s), got {cols}")
        t = data["t"]
        u = np.column_stack([data[c] if c in cols else np.zeros(t.size)
                             for c in ("heave_vel", "cruise_vel", "pitch_vel")])
        return Scenario(name or path.stem, t, u, weight=weight, description=f"from {path}")
    if road or kind in ("road", "hump_road", "iso8608"):
        import vehicle

        speed = float(spec.get("speed", 8.0 if kind in ("hump", "hump_road") else 10.0))
        duration = float(spec.get("duration", 2.5))
        lead = float(spec.get("lead", 0.2))
        if kind in ("hump", "hump_road"):
            # defaults: the suspension problem's round-top 7 cm, 3.7 m speed hump
            shape = spec.get("shape", "circular")
            cls = vehicle.CosineBump if shape == "cosine" else vehicle.CircularHump
            rd = cls(start=speed * lead, length=float(spec.get("length", 3.7)),
                     height=float(spec.get("height", 0.07)))
        elif kind == "iso8608":
            # faded in from level road, so that the static state is the exact start (a
            # profile starting at a nonzero elevation would count a start-up transient)
            from .combined import short_random_road_scenario

            return short_random_road_scenario(
                spec.get("road_class", "C"), speed=speed, duration=duration,
                seed=int(spec.get("road_seed", 1)), fade=float(spec.get("fade", 3.0)),
                dt=float(spec.get("dt", 1e-3)), weight=weight, name=name)
        else:
            raise ParameterError(f"scenario kind {kind!r}: for the suspension use 'hump' or "
                                 "'iso8608'")
        return S.road_scenario(rd, speed=speed, duration=duration,
                               dt=float(spec.get("dt", 1e-3)), name=name, weight=weight)
    raise ParameterError(f"unknown scenario kind {kind!r}; valid: hump, random_heave, csv"
                         + (", iso8608" if road else ""))


def _transcription(solver):
    from .transcription import Collocation, MultipleShooting

    kind = solver.get("transcription", "collocation")
    if kind == "collocation":
        return Collocation(intervals=int(solver.get("intervals", 50)),
                           degree=int(solver.get("degree", 3)))
    if kind in ("shooting", "multiple_shooting"):
        kw = {"intervals": int(solver.get("intervals", 20))}
        if "substeps" in solver:
            kw["substeps"] = int(solver["substeps"])
        return MultipleShooting(**kw)
    raise ParameterError(f"transcription must be 'collocation' or 'shooting', got {kind!r}")


def _options(solver):
    from .options import IpoptOptions

    kw = {}
    for k, typ in (("max_iter", int), ("tol", float), ("print_level", int),
                   ("hessian_approximation", str), ("linear_solver", str),
                   ("max_wall_time", float)):
        if k in solver:
            kw[k] = typ(solver[k])
    return IpoptOptions(**kw)


def _variables(design):
    v = design.get("variables")
    if v is None or isinstance(v, list):
        return v
    if isinstance(v, dict):
        return {k: tuple(b) for k, b in v.items()}
    raise ParameterError(f"[design] variables must be a list of names or a table of bounds, got {v!r}")


def _objective(obj):
    from .problem import ComfortObjective

    if not obj:
        return None
    return ComfortObjective(joints=obj.get("joints"), directions=obj.get("directions"),
                            weights=obj.get("weights"))


def build_seat_problem_from_config(cfg, base_dir="."):
    """The seat :class:`DesignProblem` described by a (checked) config dict."""
    from .seat import seat_problem

    design = cfg.get("design", {})
    scen = [_scenario_from(s, base_dir) for s in cfg.get("scenario", [])] or None
    return seat_problem(variables=_variables(design), include=tuple(design.get("include", ())),
                        travel_limit=float(design.get("travel_limit", 0.02)),
                        keep_contact=bool(design.get("keep_contact", True)), scenarios=scen,
                        objective=_objective(cfg.get("objective")),
                        form=design.get("form", "nonlinear"))


def _parser(prog, description, *, seat):
    ap = argparse.ArgumentParser(prog=prog, description=description)
    ap.add_argument("--config", help="TOML design file (see passenger_ocp.ocp.cli)")
    ap.add_argument("--variables", help="comma-separated design variables (default bounds)")
    if seat:
        ap.add_argument("--include", help="comma-separated: mass, recline")
        ap.add_argument("--travel-limit", type=float, help="largest cushion compression (m)")
    else:
        ap.add_argument("--suspension-travel", type=float,
                        help="largest |suspension travel| (m)")
        ap.add_argument("--with-seat", action="store_true",
                        help="optimize the seat cushion together with the suspension")
    ap.add_argument("--form", choices=("nonlinear", "linear"), help="passenger form in the NLP")
    ap.add_argument("--speed", type=float, help="m/s")
    ap.add_argument("--bump-length", type=float, help="m")
    ap.add_argument("--bump-height", type=float, help="m")
    ap.add_argument("--shape", choices=("cosine", "circular"))
    ap.add_argument("--duration", type=float, help="s")
    ap.add_argument("--transcription", choices=("collocation", "shooting"))
    ap.add_argument("--intervals", type=int)
    ap.add_argument("--degree", type=int)
    ap.add_argument("--max-iter", type=int)
    ap.add_argument("--tol", type=float)
    ap.add_argument("--output", default="design_output", help="output directory")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--quiet", action="store_true", help="no IPOPT progress")
    return ap


def _merge_flags(cfg, args, *, seat):
    design = cfg.setdefault("design", {})
    solver = cfg.setdefault("solver", {})
    if args.variables:
        design["variables"] = [v.strip() for v in args.variables.split(",") if v.strip()]
    if seat:
        if args.include:
            design["include"] = [v.strip() for v in args.include.split(",") if v.strip()]
        if args.travel_limit is not None:
            design["travel_limit"] = args.travel_limit
    else:
        if args.suspension_travel is not None:
            design["suspension_travel"] = args.suspension_travel
    if args.form:
        design["form"] = args.form
    flags = {"speed": args.speed, "length": args.bump_length, "height": args.bump_height,
             "shape": args.shape, "duration": args.duration}
    flags = {k: v for k, v in flags.items() if v is not None}
    if flags:
        if not cfg.get("scenario"):
            cfg["scenario"] = [{"kind": "hump"}]
        for s in cfg["scenario"]:
            s.update(flags)
    for k, v in (("transcription", args.transcription), ("intervals", args.intervals),
                 ("degree", args.degree), ("max_iter", args.max_iter), ("tol", args.tol)):
        if v is not None:
            solver[k] = v
    solver.setdefault("print_level", 0 if args.quiet else 5)
    return cfg


def _run(problem, cfg, args, *, signals, label):
    from .solve import solve

    tr = _transcription(cfg.get("solver", {}))
    opts = _options(cfg.get("solver", {}))
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    print(f"{label}: {len(problem.variables)} design variables "
          f"({', '.join(problem.variable_names)}), {len(problem.scenarios)} scenario(s), "
          f"{len(problem.constraints)} constraint(s); {tr!r}", flush=True)
    try:
        res = solve(problem, tr, opts)
    except SolverError as err:
        fail = {"success": False, "status": err.status, "message": str(err),
                "iterations": err.stats.get("iterations"),
                "last_parameters": (err.last_iterate or {}).get("parameters")}
        (out / "summary.json").write_text(json.dumps(fail, indent=2, default=_json_default))
        print(f"FAILED: {err}", file=sys.stderr)
        return 2
    print(res.summary(), flush=True)
    summary = res.to_dict()
    summary["scenarios"] = [{"name": s.name, "description": s.description,
                             "duration": s.duration, "weight": s.weight}
                            for s in problem.scenarios]
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default))
    if not args.no_plots:
        _plots(res, out, signals)
    print(f"wrote {out / 'summary.json'}" + ("" if args.no_plots else
                                              f" and plots in {out}"), flush=True)
    return 0 if res.success else 1


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return str(o)


def _plots(res, out, signals):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(res.parameters)
    rel = [res.parameters[n] / res.initial_parameters[n] if res.initial_parameters[n] != 0
           else res.parameters[n] for n in names]
    fig, ax = plt.subplots(figsize=(7, 0.5 + 0.45 * len(names)))
    ax.barh(names, rel, color="tab:blue")
    ax.axvline(1.0, color="k", lw=0.8)
    for i, n in enumerate(names):
        ax.text(rel[i], i, f"  {res.initial_parameters[n]:.4g} -> {res.parameters[n]:.4g}",
                va="center", fontsize=8)
    ax.set_xlabel("optimized / initial")
    ax.set_title("design variables")
    fig.tight_layout()
    fig.savefig(out / "parameters.png", dpi=110)
    plt.close(fig)

    scen = res.problem.scenarios[0].name
    fig, axes = plt.subplots(len(signals), 1, figsize=(8, 2.0 * len(signals)), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, s in zip(axes, signals):
        for design, style in (("initial", "--"), ("optimal", "-")):
            t, y = res.signal(s, design=design, scenario=scen)
            ax.plot(t, y, style, label=design)
        ax.set_ylabel(s, fontsize=8)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"verified (exact re-simulation), scenario {scen}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "histories.png", dpi=110)
    plt.close(fig)

    b0 = res.verification["initial"][scen].breakdown
    b1 = res.verification["optimal"][scen].breakdown
    terms = list(b0)
    joints = list(dict.fromkeys(k.rsplit("_", 1)[0] for k in terms))
    dirs = list(dict.fromkeys(k.rsplit("_", 1)[1] for k in terms))
    fig, ax = plt.subplots(figsize=(8, 3.5))
    x = np.arange(len(joints))
    wdt = 0.8 / (2 * len(dirs))
    for i, d in enumerate(dirs):
        for j, (b, lab, hatch) in enumerate(((b0, "initial", "//"), (b1, "optimal", ""))):
            vals = [b.get(f"{jn}_{d}", 0.0) for jn in joints]
            ax.bar(x + (2 * i + j - len(dirs)) * wdt + wdt / 2, vals, wdt, hatch=hatch,
                   label=f"{d} ({lab})", color=f"C{i}", alpha=1.0 if j else 0.5)
    ax.set_xticks(x, joints)
    ax.set_ylabel("index term (J)")
    ax.legend(fontsize=7, ncol=len(dirs))
    ax.set_title(f"comfort index per joint and direction, scenario {scen}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "breakdown.png", dpi=110)
    plt.close(fig)


def design_seat_main(argv=None):
    """``passenger-ocp design-seat``: optimize the seat; returns the exit code.

    0 = optimized and every constraint verified, 1 = optimized but a constraint is
    violated in the exact re-simulation, 2 = IPOPT failed (summary.json has the status),
    3 = bad input.
    """
    ap = _parser("passenger-ocp design-seat",
                 "Optimize hip-cushion and backrest stiffness/damping for the "
                 "internal-displacement comfort index (issue #5).", seat=True)
    args = ap.parse_args(argv)
    try:
        cfg = load_config(args.config) if args.config else {"scenario": []}
        cfg = _merge_flags(cfg, args, seat=True)
        base = Path(args.config).parent if args.config else Path(".")
        problem = build_seat_problem_from_config(cfg, base)
    except (PassengerOCPError, OSError, tomllib.TOMLDecodeError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 3
    return _run(problem, cfg, args, label="seat design",
                signals=["cushion_q", "L5S1_shear", "L4L5_axial", "seat_acc_z"])


def design_suspension_main(argv=None):
    """``passenger-ocp design-suspension``: optimize the half-car's springs and dampers
    (optionally with the seat cushion) for the passenger's comfort index, with
    suspension-travel and tyre-contact limits; returns the exit code (see
    :func:`design_seat_main`)."""
    ap = _parser("passenger-ocp design-suspension",
                 "Optimize front/rear spring and damper rates (and optionally the seat) for the "
                 "passenger's internal-displacement comfort index (issue #5).", seat=False)
    args = ap.parse_args(argv)
    try:
        from .suspension import suspension_problem

        cfg = load_config(args.config) if args.config else {"scenario": []}
        cfg = _merge_flags(cfg, args, seat=False)
        base = Path(args.config).parent if args.config else Path(".")
        design = cfg.get("design", {})
        scen = [_scenario_from(s, base, road=True) for s in cfg.get("scenario", [])] or None
        kw = {}
        if "suspension_travel" in design:
            kw["travel_limit"] = float(design["suspension_travel"])
        problem = suspension_problem(variables=_variables(design), with_seat=args.with_seat,
                                     scenarios=scen, objective=_objective(cfg.get("objective")),
                                     form=design.get("form", "nonlinear"), **kw)
    except (PassengerOCPError, OSError, tomllib.TOMLDecodeError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 3
    return _run(problem, cfg, args, label="suspension design",
                signals=["susp_travel_f", "susp_travel_r", "tyre_load_f", "cushion_q",
                         "L5S1_shear"])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(design_seat_main())


# ==========================================================================================
# plan-speed
# ==========================================================================================
_SPEED_SECTIONS = {"road", "profile", "objective", "solver", "output"}
_ROAD_KEYS = {"length", "obstacle", "file", "scale"}
_OBSTACLE_KEYS = {"kind", "start", "height", "length"}
_PROFILE_KEYS = {"entry_speed", "exit_speed", "speed_bounds", "accel_bounds", "jerk_limit",
                 "time_weight"}
_SPEED_SOLVER_KEYS = {"element_length", "coarse_length", "fine_after", "fine_before", "degree",
                      "max_iter", "tol", "print_level", "linear_solver", "max_wall_time"}


def load_speed_config(path):
    """Read and check a TOML speed-planning file (layout: :func:`plan_speed_main`)."""
    with open(path, "rb") as fh:
        cfg = tomllib.load(fh)
    _check_keys(cfg, _SPEED_SECTIONS, "top level")
    road = cfg.get("road", {})
    _check_keys(road, _ROAD_KEYS, "road")
    obs = road.get("obstacle", [])
    if isinstance(obs, dict):
        obs = [obs]
    for i, o in enumerate(obs):
        _check_keys(o, _OBSTACLE_KEYS, f"road.obstacle {i}")
    if obs:
        road["obstacle"] = obs
    _check_keys(cfg.get("profile", {}), _PROFILE_KEYS, "profile")
    _check_keys(cfg.get("objective", {}), _OBJ_KEYS, "objective")
    _check_keys(cfg.get("solver", {}), _SPEED_SOLVER_KEYS, "solver")
    return cfg


def build_speed_problem_from_config(cfg, base_dir="."):
    """The :class:`~passenger_ocp.ocp.speed.SpeedProblem` of a (checked) config dict."""
    import vehicle

    from .speed import SpeedProblem

    road_cfg = cfg.get("road", {})
    parts = []
    for o in road_cfg.get("obstacle", []):
        kind = o.get("kind", "circular")
        cls = {"circular": vehicle.CircularHump, "cosine": vehicle.CosineBump}.get(kind)
        if cls is None:
            raise ParameterError(f"obstacle kind must be 'circular' or 'cosine', got {kind!r}")
        if "start" not in o:
            raise ParameterError(f"obstacle {o!r} needs a 'start' (m)")
        parts.append(cls(start=float(o["start"]), length=float(o.get("length", 3.7)),
                         height=float(o.get("height", 0.06))))
    if "file" in road_cfg:
        path = Path(road_cfg["file"])
        if not path.is_absolute():
            path = Path(base_dir) / path
        parts.append(vehicle.from_csv(path, scale=float(road_cfg.get("scale", 1.0))))
    road = None
    for p in parts:
        road = p if road is None else road + p
    if road is None and "obstacle" in road_cfg:
        road = vehicle.FlatRoad()
    kw = {}
    if "length" in road_cfg:
        kw["length"] = float(road_cfg["length"])
    prof = cfg.get("profile", {})
    for k in ("entry_speed", "exit_speed", "jerk_limit", "time_weight"):
        if k in prof:
            kw[k] = float(prof[k])
    for k in ("speed_bounds", "accel_bounds"):
        if k in prof:
            kw[k] = tuple(float(v) for v in prof[k])
    return SpeedProblem(road=road, objective=_objective(cfg.get("objective")), **kw)


def _speed_transcription(solver):
    from .speed import SpaceCollocation

    kw = {}
    for k in ("element_length", "coarse_length", "fine_after", "fine_before"):
        if k in solver:
            kw[k] = float(solver[k])
    if "degree" in solver:
        kw["degree"] = int(solver["degree"])
    return SpaceCollocation(**kw)


def _parse_humps(text):
    """``"25:0.06,55:0.06"`` (start m : height m[:length m]) -> obstacle tables."""
    out = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        f = item.split(":")
        if len(f) not in (2, 3):
            raise ParameterError(f"--humps items are start:height[:length] (m), got {item!r}")
        try:
            vals = [float(v) for v in f]
        except ValueError:
            raise ParameterError(f"--humps items are numbers start:height[:length], got "
                                 f"{item!r}") from None
        o = {"kind": "circular", "start": vals[0], "height": vals[1]}
        if len(vals) == 3:
            o["length"] = vals[2]
        out.append(o)
    return out


def plan_speed_main(argv=None):
    """``passenger-ocp plan-speed``: the comfort-optimal speed profile over a road with
    obstacles (space-domain OCP, :mod:`passenger_ocp.ocp.speed`); returns the exit code.

    0 = optimized and every bound verified in the exact re-simulation, 1 = optimized but
    a bound is violated in the re-simulation, 2 = IPOPT failed (summary.json has the
    status), 3 = bad input.

    TOML layout (every key optional; unknown keys are errors)::

        [road]
        length = 120.0                     # m
        [[road.obstacle]]                  # repeat; none given = the default three humps
        kind = "circular"                  # or "cosine"
        start = 25.0                       # m
        height = 0.06                      # m
        length = 3.7                       # m
        # file = "road.csv"                # optional sampled profile (distance, elevation)

        [profile]
        entry_speed = 12.0                 # m/s
        exit_speed = 12.0
        speed_bounds = [4.0, 15.0]         # m/s
        accel_bounds = [-1.5, 1.0]         # m/s^2
        jerk_limit = 2.0                   # m/s^3
        time_weight = 0.005                # J/s

        [objective]                        # as for design-seat

        [solver]
        element_length = 1.0               # m, near obstacles
        coarse_length = 2.5                # m, elsewhere
        degree = 3
        max_iter = 300
        print_level = 5

    Writes ``summary.json``, ``profile.png`` (speed, acceleration and road vs distance),
    ``histories.png`` (verified time histories, optimized vs constant speed) and
    ``breakdown.png`` (the index per joint and direction) into ``--output``.
    """
    ap = argparse.ArgumentParser(
        prog="passenger-ocp plan-speed",
        description="Plan the speed profile over a road with obstacles that minimizes the "
                    "passenger's internal-displacement index plus a weighted travel time "
                    "(issue #5).")
    ap.add_argument("--config", help="TOML scenario file (see passenger_ocp.ocp.cli)")
    ap.add_argument("--length", type=float, help="road length (m)")
    ap.add_argument("--humps", help="circular humps start:height[:length] in m, comma-separated "
                                    "(e.g. 25:0.06,55:0.06)")
    ap.add_argument("--entry-speed", type=float, help="m/s")
    ap.add_argument("--exit-speed", type=float, help="m/s")
    ap.add_argument("--speed-bounds", type=float, nargs=2, metavar=("MIN", "MAX"), help="m/s")
    ap.add_argument("--accel-bounds", type=float, nargs=2, metavar=("MIN", "MAX"),
                    help="m/s^2")
    ap.add_argument("--jerk-limit", type=float, help="m/s^3")
    ap.add_argument("--time-weight", type=float, help="J/s")
    ap.add_argument("--element-length", type=float, help="m (near obstacles)")
    ap.add_argument("--coarse-length", type=float, help="m (elsewhere)")
    ap.add_argument("--degree", type=int)
    ap.add_argument("--max-iter", type=int)
    ap.add_argument("--tol", type=float)
    ap.add_argument("--output", default="speed_output", help="output directory")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--quiet", action="store_true", help="no IPOPT progress")
    args = ap.parse_args(argv)
    try:
        cfg = load_speed_config(args.config) if args.config else {}
        road = cfg.setdefault("road", {})
        prof = cfg.setdefault("profile", {})
        solver = cfg.setdefault("solver", {})
        if args.length is not None:
            road["length"] = args.length
        if args.humps:
            road["obstacle"] = _parse_humps(args.humps)
        for k in ("entry_speed", "exit_speed", "jerk_limit", "time_weight"):
            v = getattr(args, k)
            if v is not None:
                prof[k] = v
        for k in ("speed_bounds", "accel_bounds"):
            v = getattr(args, k)
            if v is not None:
                prof[k] = list(v)
        for k in ("element_length", "coarse_length", "degree", "max_iter", "tol"):
            v = getattr(args, k)
            if v is not None:
                solver[k] = v
        solver.setdefault("print_level", 0 if args.quiet else 5)
        solver.setdefault("max_iter", 300)
        base = Path(args.config).parent if args.config else Path(".")
        problem = build_speed_problem_from_config(cfg, base)
        tr = _speed_transcription(solver)
        opts = _options(solver)
    except (PassengerOCPError, OSError, tomllib.TOMLDecodeError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 3
    from .speed import plan_speed

    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    print(f"speed planning: {problem!r}; {tr!r}", flush=True)
    try:
        res = plan_speed(problem, tr, opts)
    except SolverError as err:
        fail = {"success": False, "status": err.status, "message": str(err),
                "iterations": err.stats.get("iterations")}
        (out / "summary.json").write_text(json.dumps(fail, indent=2, default=_json_default))
        print(f"FAILED: {err}", file=sys.stderr)
        return 2
    print(res.summary(), flush=True)
    (out / "summary.json").write_text(json.dumps(res.to_dict(), indent=2,
                                                 default=_json_default))
    if not args.no_plots:
        _speed_plots(res, out)
    print(f"wrote {out / 'summary.json'}" + ("" if args.no_plots else f" and plots in {out}"),
          flush=True)
    return 0 if res.success else 1


def _speed_plots(res, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pb = res.problem
    p = res.profile
    cs = res.constant_speed
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    axes[0].plot(p["s"], p["v"], label="optimized")
    if cs is not None:
        axes[0].axhline(pb.length / cs.travel_time, color="k", ls="--", lw=0.8,
                        label=f"constant speed, same travel time ({cs.travel_time:.2f} s)")
    for b in pb.speed_bounds:
        axes[0].axhline(b, color="r", lw=0.5)
    axes[0].set_ylabel("speed (m/s)")
    axes[0].legend(fontsize=7)
    axes[1].plot(p["s"], p["a"])
    for b in pb.accel_bounds:
        axes[1].axhline(b, color="r", lw=0.5)
    axes[1].set_ylabel("accel (m/s^2)")
    ss = np.linspace(0.0, pb.length, 2000)
    axes[2].plot(ss, 100 * np.asarray(pb.road.elevation(ss)), color="0.3")
    axes[2].set_ylabel("road (cm)")
    axes[2].set_xlabel("distance s (m)")
    fig.suptitle(f"travel time {res.travel_time['verified']:.3f} s, verified index "
                 f"{res.index['verified']:.4g} J", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "profile.png", dpi=110)
    plt.close(fig)

    signals = ["vehicle_speed", "vehicle_pitch", "passenger_thorax_theta",
               "passenger_L5S1_shear", "passenger_L4L5_axial"]
    fig, axes = plt.subplots(len(signals), 1, figsize=(8, 1.8 * len(signals)), sharex=True)
    for ax, sname in zip(axes, signals):
        for design, style in (("constant", "--"), ("optimal", "-")):
            if design == "constant" and cs is None:
                continue
            t, y = res.signal(sname, design=design)
            ax.plot(t, y, style, lw=0.9, label=design)
        ax.set_ylabel(sname.split("_", 1)[1], fontsize=8)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("verified (exact re-simulation)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "histories.png", dpi=110)
    plt.close(fig)

    b1 = res.verification["optimal"].breakdown
    b0 = cs.breakdown if cs is not None else res.verification["initial"].breakdown
    lab0 = "constant speed" if cs is not None else "initial"
    terms = list(b1)
    joints = list(dict.fromkeys(k.rsplit("_", 1)[0] for k in terms))
    dirs = list(dict.fromkeys(k.rsplit("_", 1)[1] for k in terms))
    fig, ax = plt.subplots(figsize=(8, 3.5))
    x = np.arange(len(joints))
    wdt = 0.8 / (2 * len(dirs))
    for i, dname in enumerate(dirs):
        for j, (b, lab, hatch) in enumerate(((b0, lab0, "//"), (b1, "optimized", ""))):
            vals = [b.get(f"{jn}_{dname}", 0.0) for jn in joints]
            ax.bar(x + (2 * i + j - len(dirs)) * wdt + wdt / 2, vals, wdt, hatch=hatch,
                   label=f"{dname} ({lab})", color=f"C{i}", alpha=1.0 if j else 0.5)
    ax.set_xticks(x, joints)
    ax.set_ylabel("index term (J)")
    ax.legend(fontsize=7, ncol=len(dirs))
    ax.set_title("comfort index per joint and direction (verified)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "breakdown.png", dpi=110)
    plt.close(fig)
