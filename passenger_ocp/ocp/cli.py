"""Command-line entry points of the design problems.

``design_seat_main(argv)`` runs the seat design (``passenger-ocp design-seat``),
``design_suspension_main(argv)`` the suspension (+ seat) design
(``passenger-ocp design-suspension``) and ``plan_speed_main(argv)`` the speed planner
(``passenger-ocp plan-speed``). Each takes a TOML file (``--config``) and/or flags
(flags override the file) and returns the exit code of :mod:`passenger_ocp.cli`
(0 ok, 1 a result invalid, 2 solver failed, 3 bad input, 130 interrupted). The
configuration formats and the files written are documented in ``docs/cli.md``.
"""

from __future__ import annotations

import json
import math
import numbers
import sys
from pathlib import Path

import numpy as np

from .. import _console
from .._cliutil import (EXIT_FAILED, EXIT_INVALID, EXIT_OK, ArgumentParser, guarded,
                        prepare_output_dir, read_text, read_toml,
                        resolve_data_file)
from ..errors import ParameterError, SolverError

__all__ = ["design_seat_main", "design_suspension_main", "build_seat_problem_from_config",
           "load_config", "plan_speed_main", "load_speed_config",
           "build_speed_problem_from_config", "pareto_main", "MAX_CSV_BYTES"]

_SECTIONS = {"design", "scenario", "objective", "solver", "output", "validity", "pareto"}
_DESIGN_KEYS = {"variables", "include", "travel_limit", "keep_contact", "form",
                "suspension_travel", "tyre_load_margin"}
_SCEN_KEYS = {"kind", "speed", "length", "height", "shape", "duration", "dt", "lead", "weight",
              "name", "file", "rms", "band", "seed", "channels", "road_class", "fade",
              "road_seed"}
_OBJ_KEYS = {"joints", "directions", "weights"}
#: [objective] keys of the design commands: a weight per metric (``ocp.metrics.METRICS``).
_METRIC_KEYS_ORDER = ("index", "aw", "vdv", "seat", "lumbar")
_METRIC_KEYS = set(_METRIC_KEYS_ORDER)
_SOLVER_KEYS = {"transcription", "intervals", "degree", "substeps", "max_iter", "tol",
                "print_level", "hessian_approximation", "linear_solver", "max_wall_time"}
_OUTPUT_KEYS = {"directory", "plots", "formats", "animate"}

#: Largest base-motion CSV file (``kind = "csv"`` scenarios) read, bytes.
MAX_CSV_BYTES = 64 << 20

_MISSING = object()


# ------------------------------------------------------------------------------------------
# typed access to configuration values (every error names the key and the value)
# ------------------------------------------------------------------------------------------

def _check_keys(table, valid, where):
    if not isinstance(table, dict):
        raise ParameterError(f"[{where}] must be a table, got {table!r}")
    unknown = sorted(set(table) - set(valid))
    if unknown:
        raise ParameterError(f"unknown key(s) {unknown} in [{where}]; valid keys: "
                             f"{', '.join(sorted(valid))}")


def _num(table, key, where, default=_MISSING, *, kind="real"):
    """A finite real number (``kind``: 'real', 'pos' > 0, 'nonneg' >= 0) as float."""
    if key not in table:
        if default is _MISSING:
            raise ParameterError(f"[{where}] needs '{key}'")
        return default
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
        raise ParameterError(f"[{where}] {key} must be a finite number, got {v!r}")
    v = float(v)
    if kind == "pos" and not v > 0.0:
        raise ParameterError(f"[{where}] {key} must be > 0, got {v!r}")
    if kind == "nonneg" and not v >= 0.0:
        raise ParameterError(f"[{where}] {key} must be >= 0, got {v!r}")
    return v


def _int(table, key, where, default=_MISSING, *, minimum=None):
    if key not in table:
        if default is _MISSING:
            raise ParameterError(f"[{where}] needs '{key}'")
        return default
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise ParameterError(f"[{where}] {key} must be an integer, got {v!r}")
    if minimum is not None and v < minimum:
        raise ParameterError(f"[{where}] {key} must be >= {minimum}, got {v!r}")
    return int(v)


def _str(table, key, where, default=_MISSING, *, choices=None):
    if key not in table:
        if default is _MISSING:
            raise ParameterError(f"[{where}] needs '{key}'")
        return default
    v = table[key]
    if not isinstance(v, str):
        raise ParameterError(f"[{where}] {key} must be a string, got {v!r}")
    if choices is not None and v not in choices:
        raise ParameterError(f"[{where}] {key} must be one of {', '.join(map(repr, choices))}, "
                             f"got {v!r}")
    return v


def _bool(table, key, where, default):
    v = table.get(key, default)
    if not isinstance(v, bool):
        raise ParameterError(f"[{where}] {key} must be true or false, got {v!r}")
    return v


def _strs(table, key, where, default=None):
    if key not in table:
        return default
    v = table[key]
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise ParameterError(f"[{where}] {key} must be a list of strings, got {v!r}")
    return list(v)


def _pair(table, key, where, default=None):
    if key not in table:
        return default
    v = table[key]
    if (not isinstance(v, list) or len(v) != 2 or any(isinstance(x, bool) or not isinstance(
            x, numbers.Real) or not math.isfinite(x) for x in v)):
        raise ParameterError(f"[{where}] {key} must be a pair of finite numbers [a, b], got "
                             f"{v!r}")
    return float(v[0]), float(v[1])


def _tables(value, where):
    if isinstance(value, dict):
        value = [value]
    if not isinstance(value, list):
        raise ParameterError(f"[[{where}]] must be a table or an array of tables, got {value!r}")
    return value


def _validity(cfg):
    """The ``[validity]`` thresholds of a config (None when the section is absent)."""
    if "validity" not in cfg:
        return None
    from ..validity import ValidityThresholds

    return ValidityThresholds.from_mapping(cfg["validity"], where="validity")


def _apply_validity(cfg, passenger):
    """Give the problem's passenger model the ``[validity]`` thresholds of ``cfg``."""
    limits = _validity(cfg)
    if limits is not None and passenger is not None:
        passenger.validity_thresholds = limits


def _check_output(cfg):
    _validity(cfg)
    _check_keys(cfg.get("output", {}), _OUTPUT_KEYS, "output")
    out = cfg.get("output", {})
    if "directory" in out:
        _str(out, "directory", "output")
    _bool(out, "plots", "output", True)
    _bool(out, "animate", "output", False)
    _plot_formats(out)


def _plot_formats(out, flag=None):
    """The plot file formats of ``[output] formats`` (a list of 'pdf', 'svg') or of the
    ``--plot-formats`` flag (comma-separated); PNG is always written."""
    from ..plotting.style import FORMATS, check_formats

    v = flag if flag is not None else out.get("formats", [])
    where = "--plot-formats" if flag is not None else "[output] formats"
    if flag is None and (not isinstance(v, list) or not all(isinstance(x, str) for x in v)):
        raise ParameterError(f"{where} must be a list of strings from {', '.join(FORMATS)}, "
                             f"got {v!r}")
    try:
        return check_formats(v)
    except ValueError as exc:
        raise ParameterError(f"{where}: {exc}") from None


def load_config(path):
    """Read and check a TOML design file (layout: ``docs/cli.md``).

    Returns
    -------
    dict
        The configuration, sections and keys checked.

    Raises
    ------
    ParameterError
        Unreadable, non-UTF-8 or malformed file, unknown sections or keys (listing the
        valid ones).
    """
    cfg = read_toml(path, what="design configuration")
    _check_keys(cfg, _SECTIONS, "top level")
    _check_keys(cfg.get("design", {}), _DESIGN_KEYS, "design")
    scen = _tables(cfg.get("scenario", []), "scenario")
    for i, s in enumerate(scen):
        _check_keys(s, _SCEN_KEYS, f"scenario {i}")
    cfg["scenario"] = scen
    _check_keys(cfg.get("objective", {}), _OBJ_KEYS | _METRIC_KEYS, "objective")
    _check_keys(cfg.get("solver", {}), _SOLVER_KEYS, "solver")
    _check_output(cfg)
    from .pareto_cli import PARETO_KEYS      # [pareto]: passenger-ocp pareto

    _check_keys(cfg.get("pareto", {}), PARETO_KEYS, "pareto")
    return cfg


def _read_base_csv(path, where):
    """``(t, u)`` of a base-motion CSV: a header naming the columns (``t`` required;
    ``heave_vel``, ``cruise_vel``, ``pitch_vel`` optional, others ignored) and one row of
    numbers per sample. Errors give the line and column, never the file's content."""
    channels = ("heave_vel", "cruise_vel", "pitch_vel")
    text = read_text(path, what=f"{where}: file")
    rows = [(i + 1, ln) for i, ln in enumerate(text.splitlines())
            if ln.strip() and not ln.lstrip().startswith("#")]
    if not rows:
        raise ParameterError(f"{where}: {str(path)!r} has no data")
    header = [c.strip() for c in rows[0][1].split(",")]
    if "t" not in header:
        raise ParameterError(f"{where}: the first line of {str(path)!r} must be a header "
                             f"naming the columns, with a column 't' (s) and any of "
                             f"{', '.join(channels)} (m/s, m/s, rad/s)")
    cols = [header.index(c) if c in header else None for c in ("t",) + channels]
    data = np.empty((len(rows) - 1, len(header)))
    for k, (lineno, ln) in enumerate(rows[1:]):
        fields = ln.split(",")
        if len(fields) != len(header):
            raise ParameterError(f"{where}: {str(path)!r} line {lineno}: expected "
                                 f"{len(header)} columns, got {len(fields)}")
        for j, f in enumerate(fields):
            try:
                data[k, j] = float(f)
            except ValueError:
                raise ParameterError(f"{where}: {str(path)!r} line {lineno}, column {j + 1}: "
                                     "not a number") from None
    if not np.all(np.isfinite(data)):
        k, j = np.argwhere(~np.isfinite(data))[0]
        raise ParameterError(f"{where}: {str(path)!r} line {rows[k + 1][0]}, column {j + 1}: "
                             "not finite")
    t = data[:, cols[0]]
    u = np.column_stack([data[:, c] if c is not None else np.zeros(t.size) for c in cols[1:]])
    return t, u


def _scenario_from(spec, base_dir, *, road=False, index=0):
    from . import scenarios as S
    from .problem import Scenario

    where = f"scenario {index}"
    kinds = ("hump", "iso8608") if road else ("hump", "random_heave", "csv")
    kind = _str(spec, "kind", where, "hump")
    if kind not in kinds:
        raise ParameterError(f"[{where}] unknown kind {kind!r}; valid kinds: "
                             f"{', '.join(kinds)}")
    weight = _num(spec, "weight", where, 1.0, kind="nonneg")
    name = _str(spec, "name", where, None)
    if kind == "hump" and not road:
        kw = dict(S.DEFAULT_SEAT_SCENARIO)
        for k in ("speed", "length", "height", "duration", "dt", "lead"):
            kw[k] = _num(spec, k, where, kw[k])
        kw["shape"] = _str(spec, "shape", where, kw["shape"], choices=("cosine", "circular"))
        if "channels" in spec:
            kw["channels"] = tuple(_strs(spec, "channels", where))
        return S.hump_scenario(name=name, weight=weight, **kw)
    if kind == "random_heave":
        kw = {k: _num(spec, k, where) for k in ("rms", "duration", "dt") if k in spec}
        if "seed" in spec:
            kw["seed"] = _int(spec, "seed", where, minimum=0)
        if "band" in spec:
            kw["band"] = _pair(spec, "band", where)
        return S.random_heave_scenario(name=name, weight=weight, **kw)
    if kind == "csv":
        path = resolve_data_file(spec.get("file"), base_dir, where=f"[{where}]",
                                 max_bytes=MAX_CSV_BYTES)
        t, u = _read_base_csv(path, f"[{where}]")
        return Scenario(name or path.stem, t, u, weight=weight, description=f"from {path}")
    import vehicle

    speed = _num(spec, "speed", where, 8.0 if kind == "hump" else 10.0, kind="pos")
    duration = _num(spec, "duration", where, 2.5, kind="pos")
    dt = _num(spec, "dt", where, 1e-3, kind="pos")
    if kind == "iso8608":
        # faded in from level road, so that the static state is the exact start (a
        # profile starting at a nonzero elevation would count a start-up transient)
        from .combined import short_random_road_scenario

        return short_random_road_scenario(
            _str(spec, "road_class", where, "C"), speed=speed, duration=duration,
            seed=_int(spec, "road_seed", where, 1, minimum=0),
            fade=_num(spec, "fade", where, 3.0, kind="nonneg"), dt=dt, weight=weight,
            name=name)
    # defaults: the suspension problem's round-top 7 cm, 3.7 m speed hump
    shape = _str(spec, "shape", where, "circular", choices=("cosine", "circular"))
    cls = vehicle.CosineBump if shape == "cosine" else vehicle.CircularHump
    rd = cls(start=speed * _num(spec, "lead", where, 0.2, kind="nonneg"),
             length=_num(spec, "length", where, 3.7, kind="pos"),
             height=_num(spec, "height", where, 0.07))
    return S.road_scenario(rd, speed=speed, duration=duration, dt=dt, name=name,
                           weight=weight)


def _transcription(solver, problem):
    from .auto import choose_transcription
    from .shooting import SingleShooting
    from .transcription import Collocation, MultipleShooting

    # a grid given without a transcription asks for collocation
    default = "collocation" if ("intervals" in solver or "degree" in solver) else "auto"
    kind = _str(solver, "transcription", "solver", default,
                choices=("auto", "single_shooting", "collocation", "shooting",
                         "multiple_shooting"))
    if kind == "auto":
        return choose_transcription(problem)
    if kind == "single_shooting":
        return SingleShooting()
    if kind == "collocation":
        return Collocation(intervals=_int(solver, "intervals", "solver", 50, minimum=1),
                           degree=_int(solver, "degree", "solver", 3, minimum=1))
    kw = {"intervals": _int(solver, "intervals", "solver", 20, minimum=1)}
    if "substeps" in solver:
        kw["substeps"] = _int(solver, "substeps", "solver", minimum=1)
    return MultipleShooting(**kw)


def _options(solver):
    from .options import IpoptOptions

    kw = {}
    for k in ("max_iter", "print_level"):
        if k in solver:
            kw[k] = _int(solver, k, "solver", minimum=0)
    for k in ("tol", "max_wall_time"):
        if k in solver:
            kw[k] = _num(solver, k, "solver", kind="pos")
    for k in ("hessian_approximation", "linear_solver"):
        if k in solver:
            kw[k] = _str(solver, k, "solver")
    return IpoptOptions(**kw)


def _variables(design):
    v = design.get("variables")
    if v is None:
        return None
    if isinstance(v, list) and all(isinstance(x, str) for x in v):
        return v
    if isinstance(v, dict):
        return {k: _pair(v, k, "design.variables") for k in v}
    raise ParameterError(f"[design] variables must be a list of names or a table of bounds, "
                         f"got {v!r}")


def _objective(obj):
    """The objective of an [objective] table: the index (``joints``, ``directions``,
    ``weights``), or a weighted sum of metrics (``index = 1.0``, ``aw = 0.5``, ...)."""
    from .metrics import metric_objective
    from .objectives import WeightedSum
    from .problem import ComfortObjective

    if not obj:
        return None
    weights = obj.get("weights")
    if weights is not None and not isinstance(weights, dict):
        raise ParameterError(f"[objective] weights must be a table name -> weight, got "
                             f"{weights!r}")
    index = ComfortObjective(joints=_strs(obj, "joints", "objective"),
                             directions=_strs(obj, "directions", "objective"),
                             weights=weights)
    metrics = [k for k in _METRIC_KEYS_ORDER if k in obj]
    if not metrics:
        return index
    terms = [(_num(obj, k, "objective", kind="nonneg"),
              index if k == "index" else metric_objective(k)) for k in metrics]
    return WeightedSum(terms) if len(terms) > 1 or terms[0][0] != 1.0 else terms[0][1]


def _passenger_model(spec):
    """The passenger model of ``--passenger`` (a preset name or a TOML file), or None for
    the problems' default (the 'paper' preset)."""
    if spec is None:
        return None
    from ..model import PassengerModel
    from ..parameters import resolve_passenger

    return PassengerModel(resolve_passenger(spec))


def build_seat_problem_from_config(cfg, base_dir=".", passenger=None):
    """The seat :class:`DesignProblem` described by a (checked) config dict
    (``passenger``: a preset name or parameter file, default the 'paper' preset)."""
    from .seat import seat_problem

    design = cfg.get("design", {})
    scen = [_scenario_from(s, base_dir, index=i)
            for i, s in enumerate(cfg.get("scenario", []))] or None
    return seat_problem(variables=_variables(design),
                        include=tuple(_strs(design, "include", "design", [])),
                        travel_limit=_num(design, "travel_limit", "design", 0.02, kind="pos"),
                        keep_contact=_bool(design, "keep_contact", "design", True),
                        scenarios=scen, objective=_objective(cfg.get("objective")),
                        form=_str(design, "form", "design", "nonlinear",
                                  choices=("nonlinear", "linear")),
                        model=_passenger_model(passenger))


def _parser(prog, description, *, seat):
    from . import scenarios as S

    d = S.DEFAULT_SEAT_SCENARIO if seat else {}
    ap = ArgumentParser(prog=prog, description=description)
    ap.add_argument("--config", metavar="FILE.toml",
                    help="TOML design file (format: docs/cli.md)")
    ap.add_argument("--variables", help="comma-separated design variables (default bounds; "
                    "default: the problem's variables)")
    if seat:
        ap.add_argument("--include", help="comma-separated extra variables: mass, recline")
        ap.add_argument("--travel-limit", type=float, metavar="M",
                        help="largest cushion compression, m (default: 0.02)")
    else:
        ap.add_argument("--suspension-travel", type=float, metavar="M",
                        help="largest |suspension travel|, m (default: 0.07)")
        ap.add_argument("--with-seat", action="store_true",
                        help="optimize the seat cushion together with the suspension")
    ap.add_argument("--objective", choices=_METRIC_KEYS_ORDER,
                    help="what is minimized: the index (J), aw (ISO 2631-1 weighted r.m.s. "
                         "seat acceleration, m/s^2), vdv (m/s^1.75), seat (SEAT value), "
                         "lumbar (r.m.s. lumbar force deviation, N); weighted sums: "
                         "[objective] in the config (default: index)")
    ap.add_argument("--form", choices=("nonlinear", "linear"),
                    help="passenger form in the NLP (default: nonlinear)")
    ap.add_argument("--passenger", metavar="P",
                    help="passenger parameters: paper, calibrated or FILE.toml (default: "
                         "paper; docs/fidelity.md)")
    ap.add_argument("--speed", type=float, metavar="M/S",
                    help=f"m/s (default: {d.get('speed', 8.0):g})")
    ap.add_argument("--bump-length", type=float, metavar="M",
                    help=f"m (default: {d.get('length', 3.7):g})")
    ap.add_argument("--bump-height", type=float, metavar="M",
                    help=f"m (default: {d.get('height', 0.07):g})")
    ap.add_argument("--shape", choices=("cosine", "circular"),
                    help=f"bump shape (default: {d.get('shape', 'circular')})")
    ap.add_argument("--duration", type=float, metavar="S",
                    help=f"s (default: {d.get('duration', 2.5):g})")
    ap.add_argument("--transcription",
                    choices=("auto", "single_shooting", "collocation", "shooting"),
                    help="default: auto (single shooting for few design variables, else "
                         "collocation; collocation when --intervals or --degree is given)")
    ap.add_argument("--intervals", type=int,
                    help="collocation intervals / multiple-shooting intervals (default: "
                         "50 / 20)")
    ap.add_argument("--degree", type=int, help="collocation degree (default: 3)")
    ap.add_argument("--max-iter", type=int, help="IPOPT iteration limit (default: 200)")
    ap.add_argument("--tol", type=float, help="IPOPT tolerance (default: 1e-07)")
    ap.add_argument("--output", metavar="DIR",
                    help="output directory (default: [output] directory, else design_output)")
    ap.add_argument("--no-plots", action="store_true", help="write summary.json only")
    ap.add_argument("--animate", action="store_true",
                    help="also save the verified runs (responses/*.npz) and animate the "
                         "initial vs optimized design (animation_<scenario>.gif)")
    ap.add_argument("--plot-formats", metavar="FMT", help="vector copies of every plot "
                    "besides the PNG: pdf, svg or pdf,svg (default: [output] formats)")
    noise = ap.add_mutually_exclusive_group()
    noise.add_argument("--quiet", action="store_true",
                       help="no progress lines (only the summary and errors)")
    noise.add_argument("--verbose", action="store_true",
                       help="also IPOPT's own iteration log and the package's info messages")
    # multi-start (passenger_ocp.ocp.multistart)
    ap.add_argument("--starts", type=int, metavar="N",
                    help="solve from N Sobol starting designs and keep the best verified "
                         "optimum (summary.json lists every distinct optimum and failure)")
    ap.add_argument("--seed", type=int, help="seed of the --starts designs (default: 0)")
    # Pareto front (passenger_ocp.ocp.pareto)
    ap.add_argument("--pareto", metavar="A,B",
                    help="Pareto front instead of one design: minimize metric A with metric B "
                         "bounded (e.g. index,seat_travel); writes front.csv/.nc/.png")
    ap.add_argument("--points", type=int, help="points on the --pareto front (default: 8)")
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
    if getattr(args, "objective", None):
        obj = {k: v for k, v in cfg.get("objective", {}).items() if k not in _METRIC_KEYS}
        cfg["objective"] = {**obj, args.objective: 1.0}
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
    solver.setdefault("print_level", 5 if args.verbose else 0)
    return cfg


def _output_settings(cfg, args, default):
    """(output directory, plots?) from the flags, else the ``[output]`` section; also
    sets ``args.formats`` (plot formats) and ``args.animate``."""
    out = cfg.get("output", {})
    directory = args.output or out.get("directory") or default
    plots = (not args.no_plots) and out.get("plots", True)
    args.formats = _plot_formats(out, getattr(args, "plot_formats", None))
    args.animate = bool(getattr(args, "animate", False) or out.get("animate", False))
    return Path(directory), plots


def _invalid_reasons(res):
    """Why a finished design is not a success: violated constraints, validity verdicts."""
    reasons = []
    for c in getattr(res, "constraints", ()):
        if not c.satisfied:
            reasons.append(f"constraint {c.name} ({c.scenario}) violated in the exact "
                           f"re-simulation: verified [{c.verified_min:.6g}, "
                           f"{c.verified_max:.6g}], margin {c.margin:.3g}")
    for design, per in (getattr(res, "verification", None) or {}).items():
        items = per.items() if hasattr(per, "items") else [("", per)]
        for scen, v in items:
            verdict = getattr(v, "verdict", None) or getattr(getattr(v, "result", None),
                                                             "verdict", None)
            if verdict is not None and not verdict.valid:
                reasons += [f"{design} design, scenario {scen}: {r}" for r in verdict.reasons]
            elif verdict is None:
                reasons += [f"{design} design, scenario {scen}: {w}"
                            for w in getattr(v, "warnings", ())]
    return reasons


def _finish(res, out, plots, plot_fn, summary, args=None, cfg=None):
    from ..report import design_report, summary_units

    print(res.summary(), flush=True)
    summary = dict(summary)
    reasons = _invalid_reasons(res) if not res.success else []
    summary["invalid_reasons"] = reasons
    summary["units"] = summary_units(res)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default))
    if plots:
        plot_fn()
    print(f"wrote {out / 'summary.json'}" + (f" and plots in {out}" if plots else ""),
          flush=True)
    if args is not None and getattr(args, "animate", False):
        _animations(res, out, quiet=args.quiet)
    if cfg is not None:
        config = _reproducible_config(cfg, getattr(args, "base_dir", "."))
        from ..report import config_toml

        (out / "config.toml").write_text(config_toml(config))
        report = design_report(res, out / "report.html", config=config,
                               command=getattr(args, "command", None))
        print(f"wrote {out / 'config.toml'} and {report}", flush=True)
    if res.success:
        return EXIT_OK
    for r in reasons or ["the optimizer's result did not verify"]:
        print(f"INVALID: {r}", file=sys.stderr)
    return EXIT_INVALID


def _reproducible_config(cfg, base_dir):
    """A copy of the merged configuration with data-file paths made absolute."""
    import copy

    cfg = copy.deepcopy(cfg)
    base = Path(base_dir)
    tables = list(cfg.get("scenario", [])) + [cfg.get("road", {})]
    for t in tables:
        if isinstance(t, dict) and isinstance(t.get("file"), str):
            f = Path(t["file"]).expanduser()
            t["file"] = str(f if f.is_absolute() else (base / f).resolve())
    return cfg


def _command(prog, argv):
    """The command line of a run, as a shell would take it."""
    import shlex

    return f"{prog} {shlex.join(list(argv))}".strip()


def _fail(err, out, extra=None):
    fail = {"success": False, "status": err.status, "message": str(err),
            "iterations": err.stats.get("iterations"), **(extra or {})}
    (out / "summary.json").write_text(json.dumps(fail, indent=2, default=_json_default))
    print(f"FAILED: {err}", file=sys.stderr)
    return EXIT_FAILED


def _prepare(args, problem, cfg, default_dir):
    """Everything that can go wrong with the input, before the solver starts."""
    tr = _transcription(cfg.get("solver", {}), problem)
    opts = _options(cfg.get("solver", {}))
    out, plots = _output_settings(cfg, args, default_dir)
    prepare_output_dir(out)
    return tr, opts, out, plots


def _run(problem, cfg, args, *, signals, label, default_dir):
    from .solve import solve

    tr, opts, out, plots = _prepare(args, problem, cfg, default_dir)
    _apply_validity(cfg, getattr(problem.plant, "passenger", None))
    print(f"{label}: {len(problem.variables)} design variables "
          f"({', '.join(problem.variable_names)}), {len(problem.scenarios)} scenario(s), "
          f"{len(problem.constraints)} constraint(s); {tr!r}", flush=True)
    if getattr(args, "pareto", None):          # Pareto front (ocp.pareto_cli)
        from .pareto_cli import run_pareto

        return run_pareto(problem, cfg, args, tr, opts, out, plots)
    starts = getattr(args, "starts", None)
    try:
        if starts is not None:                      # multi-start (ocp.multistart)
            from .multistart import multi_start

            _console.status(f"multi-start: {starts} starting designs ...", quiet=args.quiet)
            ms = multi_start(problem, starts, seed=0 if args.seed is None else args.seed,
                             transcription=tr, options=opts)
            print(ms.summary(), flush=True)
            res = ms.best
        else:
            _console.status("transcribing the problem and setting up IPOPT ...",
                            quiet=args.quiet)
            res = solve(problem, tr, opts, progress=_console.progress(quiet=args.quiet))
    except SolverError as err:
        return _fail(err, out, {"last_parameters": (err.last_iterate or {}).get("parameters")
                                if isinstance(err.last_iterate, dict) else None})
    summary = res.to_dict()
    if starts is not None:
        summary["multi_start"] = {k: v for k, v in ms.to_dict().items() if k != "optima"}
        summary["multi_start"]["optima"] = [{k: v for k, v in o.items() if k != "result"}
                                            for o in ms.to_dict()["optima"]]
    summary["scenarios"] = [{"name": s.name, "description": s.description,
                             "duration": s.duration, "weight": s.weight}
                            for s in problem.scenarios]
    from .metrics import design_metrics

    summary["metrics"] = {which: design_metrics(problem, res.verification[which])
                          for which in ("initial", "optimal")}
    return _finish(res, out, plots, lambda: _plots(res, out, signals, args.formats), summary,
                   args, cfg)


def _plots(res, out, signals, formats):
    """Every plot of a finished design (:func:`passenger_ocp.plotting.design.write_design_plots`)."""
    import matplotlib

    matplotlib.use("Agg")
    from ..plotting.design import write_design_plots

    return write_design_plots(res, out, signals=signals, formats=formats)


def _animations(res, out, *, quiet=False):
    """Saved verified runs and one initial-vs-optimized GIF per scenario."""
    from ..plotting.design import animate_design, save_responses

    files = save_responses(res, out)
    print(f"wrote {len(files)} response file(s) in {out / 'responses'}", flush=True)

    def progress(scen, k, n):
        if not quiet and (k == n or k % max(1, n // 5) == 0):
            print(f"  animation {scen}: frame {k}/{n}", flush=True)

    for path in animate_design(res, out, progress=progress):
        print(f"wrote {path}", flush=True)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return str(o)


def _design_seat(argv, prog):
    ap = _parser(prog, "Optimize hip-cushion and backrest stiffness/damping for the "
                       "internal-displacement comfort index.", seat=True)
    args = ap.parse_args(argv)
    _console.setup(quiet=args.quiet, verbose=args.verbose)
    _console.status("seat design: reading the configuration, building the problem ...",
                    quiet=args.quiet)
    cfg = load_config(args.config) if args.config else {"scenario": []}
    cfg = _merge_flags(cfg, args, seat=True)
    base = Path(args.config).resolve().parent if args.config else Path(".")
    args.command, args.base_dir = _command(prog, argv), base
    problem = build_seat_problem_from_config(cfg, base, passenger=args.passenger)
    return _run(problem, cfg, args, label="seat design", default_dir="design_output",
                signals=["cushion_q", "L5S1_shear", "L4L5_axial", "seat_acc_z"])


def design_seat_main(argv=None, *, prog="passenger-ocp design-seat"):
    """``passenger-ocp design-seat``: optimize the seat; returns the exit code.

    0 = optimized and every result valid (constraints verified), 1 = optimized but a
    constraint is violated or a validity verdict failed in the exact re-simulation (the
    reasons are printed), 2 = IPOPT failed (summary.json has the status), 3 = bad input,
    130 = interrupted.
    """
    return guarded(lambda a: _design_seat(a, prog), sys.argv[1:] if argv is None else argv)


def _design_suspension(argv, prog):
    from .suspension import suspension_problem

    ap = _parser(prog, "Optimize front/rear spring and damper rates (and optionally the "
                       "seat) for the passenger's internal-displacement comfort index.",
                 seat=False)
    args = ap.parse_args(argv)
    _console.setup(quiet=args.quiet, verbose=args.verbose)
    _console.status("suspension design: reading the configuration, building the problem "
                    "...", quiet=args.quiet)
    cfg = load_config(args.config) if args.config else {"scenario": []}
    cfg = _merge_flags(cfg, args, seat=False)
    base = Path(args.config).resolve().parent if args.config else Path(".")
    args.command, args.base_dir = _command(prog, argv), base
    design = cfg.get("design", {})
    scen = [_scenario_from(s, base, road=True, index=i)
            for i, s in enumerate(cfg.get("scenario", []))] or None
    kw = {}
    if "suspension_travel" in design:
        kw["travel_limit"] = _num(design, "suspension_travel", "design", kind="pos")
    if "tyre_load_margin" in design:
        kw["tyre_load_margin"] = _num(design, "tyre_load_margin", "design", kind="nonneg")
    problem = suspension_problem(variables=_variables(design), with_seat=args.with_seat,
                                 scenarios=scen, objective=_objective(cfg.get("objective")),
                                 form=_str(design, "form", "design", "nonlinear",
                                           choices=("nonlinear", "linear")),
                                 passenger=_passenger_model(args.passenger), **kw)
    return _run(problem, cfg, args, label="suspension design", default_dir="design_output",
                signals=["susp_travel_f", "susp_travel_r", "tyre_load_f", "cushion_q",
                         "L5S1_shear"])


def design_suspension_main(argv=None, *, prog="passenger-ocp design-suspension"):
    """``passenger-ocp design-suspension``: optimize the half-car's springs and dampers
    (optionally with the seat cushion) for the passenger's comfort index, with
    suspension-travel and tyre-contact limits; returns the exit code (see
    :func:`design_seat_main`)."""
    return guarded(lambda a: _design_suspension(a, prog),
                   sys.argv[1:] if argv is None else argv)


# ==========================================================================================
# plan-speed
# ==========================================================================================
_SPEED_SECTIONS = {"road", "profile", "objective", "solver", "output", "validity"}
_ROAD_KEYS = {"length", "obstacle", "file", "scale"}
_OBSTACLE_KEYS = {"kind", "start", "height", "length"}
_PROFILE_KEYS = {"entry_speed", "exit_speed", "speed_bounds", "accel_bounds", "jerk_limit",
                 "time_weight"}
_SPEED_SOLVER_KEYS = {"element_length", "coarse_length", "fine_after", "fine_before", "degree",
                      "max_iter", "tol", "print_level", "linear_solver", "max_wall_time"}


def load_speed_config(path):
    """Read and check a TOML speed-planning file (layout: ``docs/cli.md``)."""
    cfg = read_toml(path, what="speed-planning configuration")
    _check_keys(cfg, _SPEED_SECTIONS, "top level")
    road = cfg.get("road", {})
    _check_keys(road, _ROAD_KEYS, "road")
    obs = _tables(road.get("obstacle", []), "road.obstacle")
    for i, o in enumerate(obs):
        _check_keys(o, _OBSTACLE_KEYS, f"road.obstacle {i}")
    if obs:
        road["obstacle"] = obs
    _check_keys(cfg.get("profile", {}), _PROFILE_KEYS, "profile")
    _check_keys(cfg.get("objective", {}), _OBJ_KEYS, "objective")
    _check_keys(cfg.get("solver", {}), _SPEED_SOLVER_KEYS, "solver")
    _check_output(cfg)
    return cfg


def build_speed_problem_from_config(cfg, base_dir=".", passenger=None):
    """The :class:`~passenger_ocp.ocp.speed.SpeedProblem` of a (checked) config dict
    (``passenger``: a preset name or parameter file, default the 'paper' preset).

    Obstacles must lie on the road (``start + length <= [road] length``).
    """
    import vehicle

    from .speed import SpeedProblem

    road_cfg = cfg.get("road", {})
    length = _num(road_cfg, "length", "road", None, kind="pos")
    parts, ends = [], []
    for i, o in enumerate(road_cfg.get("obstacle", [])):
        where = f"road.obstacle {i}"
        kind = _str(o, "kind", where, "circular", choices=("circular", "cosine"))
        cls = {"circular": vehicle.CircularHump, "cosine": vehicle.CosineBump}[kind]
        start = _num(o, "start", where, kind="nonneg")
        olen = _num(o, "length", where, 3.7, kind="pos")
        parts.append(cls(start=start, length=olen, height=_num(o, "height", where, 0.06)))
        ends.append((where, start + olen))
    if "file" in road_cfg:
        from vehicle.roads import MAX_CSV_BYTES as ROAD_CSV_BYTES

        path = resolve_data_file(road_cfg["file"], base_dir, where="[road]",
                                 max_bytes=ROAD_CSV_BYTES)
        parts.append(vehicle.from_csv(path, scale=_num(road_cfg, "scale", "road", 1.0,
                                                       kind="pos")))
    road = None
    for p in parts:
        road = p if road is None else road + p
    if road is None and "obstacle" in road_cfg:
        road = vehicle.FlatRoad()
    kw = {}
    if length is not None:
        kw["length"] = length
    prof = cfg.get("profile", {})
    for k in ("entry_speed", "exit_speed", "jerk_limit", "time_weight"):
        if k in prof:
            kw[k] = _num(prof, k, "profile")
    for k in ("speed_bounds", "accel_bounds"):
        if k in prof:
            kw[k] = _pair(prof, k, "profile")
    model = _passenger_model(passenger)
    if model is not None:
        kw["passenger"] = model
    problem = SpeedProblem(road=road, objective=_objective(cfg.get("objective")), **kw)
    for where, end in ends:
        if end > problem.length:
            raise ParameterError(f"[{where}] ends at {end:g} m, past the end of the road "
                                 f"(length = {problem.length:g} m)")
    return problem


def _speed_transcription(solver):
    from .speed import SpaceCollocation

    kw = {}
    for k in ("element_length", "coarse_length", "fine_after", "fine_before"):
        if k in solver:
            kw[k] = _num(solver, k, "solver", kind="pos")
    if "degree" in solver:
        kw["degree"] = _int(solver, "degree", "solver", minimum=1)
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
        if not all(math.isfinite(v) for v in vals):
            raise ParameterError(f"--humps items must be finite numbers, got {item!r}")
        o = {"kind": "circular", "start": vals[0], "height": vals[1]}
        if len(vals) == 3:
            o["length"] = vals[2]
        out.append(o)
    return out


def _plan_speed(argv, prog):
    ap = ArgumentParser(
        prog=prog,
        description="Plan the speed profile over a road with obstacles that minimizes the "
                    "passenger's internal-displacement index plus a weighted travel time.")
    ap.add_argument("--config", metavar="FILE.toml",
                    help="TOML scenario file (format: docs/cli.md)")
    ap.add_argument("--length", type=float, help="road length, m (default: 120)")
    ap.add_argument("--humps", help="circular humps start:height[:length] in m, comma-separated "
                                    "(e.g. 25:0.06,55:0.06; default: three humps)")
    ap.add_argument("--entry-speed", type=float, help="m/s (default: 12)")
    ap.add_argument("--exit-speed", type=float, help="m/s (default: 12)")
    ap.add_argument("--speed-bounds", type=float, nargs=2, metavar=("MIN", "MAX"),
                    help="m/s (default: 4 15)")
    ap.add_argument("--accel-bounds", type=float, nargs=2, metavar=("MIN", "MAX"),
                    help="m/s^2 (default: -1.5 1)")
    ap.add_argument("--jerk-limit", type=float, help="m/s^3 (default: 2)")
    ap.add_argument("--time-weight", type=float, help="J/s (default: 0.005)")
    ap.add_argument("--passenger", metavar="P",
                    help="passenger parameters: paper, calibrated or FILE.toml (default: "
                         "paper; docs/fidelity.md)")
    ap.add_argument("--element-length", type=float, help="m, near obstacles (default: 1)")
    ap.add_argument("--coarse-length", type=float, help="m, elsewhere (default: 2.5)")
    ap.add_argument("--degree", type=int, help="collocation degree (default: 3)")
    ap.add_argument("--max-iter", type=int, help="IPOPT iteration limit (default: 300)")
    ap.add_argument("--tol", type=float, help="IPOPT tolerance (default: 1e-07)")
    ap.add_argument("--output", metavar="DIR",
                    help="output directory (default: [output] directory, else speed_output)")
    ap.add_argument("--no-plots", action="store_true", help="write summary.json only")
    ap.add_argument("--animate", action="store_true",
                    help="also save the verified runs (responses/*.npz) and animate the "
                         "initial vs optimized design (animation_<scenario>.gif)")
    ap.add_argument("--plot-formats", metavar="FMT", help="vector copies of every plot "
                    "besides the PNG: pdf, svg or pdf,svg (default: [output] formats)")
    noise = ap.add_mutually_exclusive_group()
    noise.add_argument("--quiet", action="store_true",
                       help="no progress lines (only the summary and errors)")
    noise.add_argument("--verbose", action="store_true",
                       help="also IPOPT's own iteration log and the package's info messages")
    args = ap.parse_args(argv)
    _console.setup(quiet=args.quiet, verbose=args.verbose)
    _console.status("speed planning: reading the configuration, building the problem ...",
                    quiet=args.quiet)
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
    solver.setdefault("print_level", 5 if args.verbose else 0)
    solver.setdefault("max_iter", 300)
    base = Path(args.config).resolve().parent if args.config else Path(".")
    args.command, args.base_dir = _command(prog, argv), base
    problem = build_speed_problem_from_config(cfg, base, passenger=args.passenger)
    _apply_validity(cfg, problem.passenger)
    tr = _speed_transcription(solver)
    opts = _options(solver)
    out, plots = _output_settings(cfg, args, "speed_output")
    prepare_output_dir(out)
    from .speed import plan_speed

    print(f"speed planning: {problem!r}; {tr!r}", flush=True)
    try:
        _console.status("transcribing the problem and setting up IPOPT ...", quiet=args.quiet)
        res = plan_speed(problem, tr, opts, progress=_console.progress(quiet=args.quiet))
    except SolverError as err:
        return _fail(err, out)
    return _finish(res, out, plots, lambda: _plots(res, out, (), args.formats),
                   res.to_dict(), args, cfg)


def plan_speed_main(argv=None, *, prog="passenger-ocp plan-speed"):
    """``passenger-ocp plan-speed``: the comfort-optimal speed profile over a road with
    obstacles (space-domain OCP, :mod:`passenger_ocp.ocp.speed`); returns the exit code.

    0 = optimized and every bound verified in the exact re-simulation, 1 = optimized but
    a bound is violated or a validity verdict failed in the re-simulation, 2 = IPOPT
    failed (summary.json has the status), 3 = bad input, 130 = interrupted. Writes
    ``summary.json``, ``profile.png``, ``histories.png`` and ``breakdown.png`` into the
    output directory (``docs/cli.md``).
    """
    return guarded(lambda a: _plan_speed(a, prog), sys.argv[1:] if argv is None else argv)



# ---- passenger-ocp pareto CONFIG.toml (a design command with --pareto) -------------------
def _pareto(argv, prog):
    from .pareto_cli import PARETO_KEYS

    ap = ArgumentParser(prog=prog, description="Pareto front of two design metrics "
                        "(epsilon-constraint sweep, every point verified) from a design TOML "
                        "file with a [pareto] table.")
    ap.add_argument("config", metavar="CONFIG.toml")
    ap.add_argument("--points", type=int, help="points on the front (default: [pareto] "
                    "points, else 8)")
    ap.add_argument("--output", metavar="DIR", help="output directory (default: [output] "
                    "directory, else pareto_output)")
    ap.add_argument("--no-plots", action="store_true", help="no front.png")
    ap.add_argument("--quiet", action="store_true", help="no progress lines")
    args = ap.parse_args(argv)
    cfg = read_toml(args.config, what="design configuration")
    spec = cfg.get("pareto")
    if not isinstance(spec, dict):
        raise ParameterError(f"{args.config}: a [pareto] table is needed (keys: "
                             f"{', '.join(sorted(PARETO_KEYS))})")
    kind = spec.get("problem", "seat")
    if kind not in ("seat", "suspension"):
        raise ParameterError(f"[pareto] problem must be 'seat' or 'suspension', got {kind!r}")
    metrics = spec.get("metrics")
    if not isinstance(metrics, list) or len(metrics) != 2 or \
            not all(isinstance(m, str) for m in metrics):
        raise ParameterError(f"[pareto] metrics must be two metric names [minimized, "
                             f"bounded], got {metrics!r}")
    flags = ["--config", args.config, "--pareto", ",".join(metrics)]
    out = args.output or cfg.get("output", {}).get("directory") or "pareto_output"
    flags += ["--output", str(out)]
    if args.points is not None:
        flags += ["--points", str(args.points)]
    if args.no_plots:
        flags.append("--no-plots")
    if args.quiet:
        flags.append("--quiet")
    main = design_seat_main if kind == "seat" else design_suspension_main
    return main(flags, prog=prog)


def pareto_main(argv=None, *, prog="passenger-ocp pareto"):
    """``passenger-ocp pareto CONFIG.toml``: the Pareto front of a design file's
    ``[pareto]`` table; returns the exit code (0 every point verified, 1 a point failed
    or did not verify, 2 an end of the front could not be found, 3 bad input)."""
    return guarded(lambda a: _pareto(a, prog), sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(design_seat_main())
