"""Self-contained HTML reports of design and study runs, and the units of their outputs.

:func:`design_report` writes one HTML file for a finished design (seat, suspension,
combined or speed profile): the problem, the design variables with bounds and units, the
solver statistics, every verified metric with its unit for the initial and the optimized
design, the constraint margins, the validity verdict when the run has one, every plot and
animation of the output directory embedded (base64), the exact configuration to
reproduce the run and the package versions. :func:`study_report` does the same for a
parameter study's results. The file needs nothing else to be read (no scripts, no
external links).

:func:`verified_metrics` lists the verified metrics of a result (name, unit, initial,
optimized) and :func:`summary_units` the units of a design's ``summary.json`` entries.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import math
import platform
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import os

    import xarray

    from .ocp.problem import DesignProblem
    from .ocp.result import DesignResult
    from .ocp.speed import SpeedProblem

__all__ = ["design_report", "study_report", "verified_metrics", "summary_units", "config_toml",
           "objective_unit", "package_versions", "verdicts"]

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:2em auto;
max-width:72em;padding:0 1em;color:#1a1a1a;line-height:1.45}
h1{font-size:1.5em}h2{font-size:1.2em;border-bottom:1px solid #ccc;padding-bottom:.2em;
margin-top:1.8em}table{border-collapse:collapse;margin:.6em 0;font-size:.92em}
th,td{border:1px solid #d0d0d0;padding:.25em .6em;text-align:right}
th{background:#f2f2f2}td.l,th.l{text-align:left}.ok{color:#1a7f37;font-weight:600}
.bad{color:#b3261e;font-weight:600}pre{background:#f6f8fa;padding:.8em;overflow-x:auto;
font-size:.85em}figure{margin:1em 0}figcaption{font-size:.9em;color:#444}
img{max-width:100%;border:1px solid #e0e0e0}
"""


# ------------------------------------------------------------------------------------------
# units and metrics
# ------------------------------------------------------------------------------------------
def objective_unit(problem: DesignProblem | SpeedProblem) -> str:
    """Unit of a design problem's objective: ``'J'`` for the comfort index (and sums of
    it), the objective's own ``unit`` attribute when it has one, else ``'-'``."""
    obj = getattr(problem, "objective", None)
    unit = getattr(obj, "unit", None)
    if isinstance(unit, str) and unit:
        return unit
    from .ocp.objectives import ComfortObjective, WeightedSum

    if obj is None or isinstance(obj, ComfortObjective):
        return "J"
    if isinstance(obj, WeightedSum):
        parts = [p for p in getattr(obj, "terms", ()) if p is not None]
        objs = [p[1] if isinstance(p, tuple) else p for p in parts]
        if objs and all(isinstance(o, ComfortObjective) for o in objs):
            return "J"
    return "-"


def _signal_unit(result, signal):
    runs = _first_runs(result)
    for r in runs:
        try:
            return r.unit(signal)
        except Exception:  # noqa: BLE001 - an unknown name has no unit
            continue
    return ""


def _first_runs(result):
    ver = getattr(result, "verification", None) or {}
    opt = ver.get("optimal")
    if hasattr(opt, "items"):
        return [v.result for v in opt.values()]
    return [opt.result] if opt is not None else []


def verified_metrics(result: DesignResult) -> list[dict[str, Any]]:
    """Every verified metric of a design or speed-planning result.

    Returns
    -------
    list of dict
        ``{'name', 'unit', 'initial', 'optimal'}`` (``initial`` None where the initial
        design has no such value): the total objective, each scenario's objective and
        index terms, each constraint's verified extremes and margin; for speed profiles
        also the travel time, the index, the extremes of speed, acceleration and jerk and
        the largest segment rotation.
    """
    out = []

    def add(name, unit, initial, optimal):
        out.append({"name": name, "unit": unit, "initial": _num(initial),
                    "optimal": _num(optimal)})

    if getattr(result, "profile", None) is not None:             # speed profile
        ver = result.verification
        base = result.constant_speed if result.constant_speed is not None else ver["initial"]
        opt = ver["optimal"]
        base_label = "constant speed" if result.constant_speed is not None else "initial"
        add("objective (index + time weight x travel time)", "J", base.objective,
            opt.objective)
        add("comfort index", "J", base.index, opt.index)
        add("travel time", "s", base.travel_time, opt.travel_time)
        add("entry speed", "m/s", base.entry_speed, opt.entry_speed)
        add("exit speed", "m/s", base.exit_speed, opt.exit_speed)
        for k, lab in ((0, "lowest"), (1, "highest")):
            add(f"{lab} speed", "m/s", base.speed_range[k], opt.speed_range[k])
            add(f"{lab} acceleration", "m/s^2", base.accel_range[k], opt.accel_range[k])
        add("largest jerk", "m/s^3", base.jerk_max, opt.jerk_max)
        add("largest segment rotation", "deg", base.max_rotation_deg, opt.max_rotation_deg)
        for term, v in opt.breakdown.items():
            add(f"index term {term}", "J", base.breakdown.get(term), v)
        for name, c in result.constraints.items():
            add(f"constraint {name}: margin", _speed_unit(name), None, c.get("margin"))
        for m in out:
            m["initial_label"] = base_label
        return out
    unit = objective_unit(result.problem)
    o = result.objective
    add("objective (weighted sum over scenarios)", unit, o["initial_verified"],
        o["optimal_verified"])
    weights = {s.name: s.weight for s in result.problem.scenarios}
    for s, v in result.per_scenario.items():
        add(f"scenario {s} (weight {weights.get(s, 1.0):g}): objective", unit,
            v["initial_verified"], v["optimal_verified"])
    ver = result.verification
    for s, v1 in (ver.get("optimal") or {}).items():
        v0 = (ver.get("initial") or {}).get(s)
        for term, val in v1.breakdown.items():
            add(f"scenario {s}: index term {term}", unit,
                None if v0 is None else v0.breakdown.get(term), val)
    for s, ms in _comfort_metrics(result).items():
        for m, (v0, v1, u) in ms.items():
            add(f"scenario {s}: {_METRIC_LABELS.get(m, m)}", u, v0, v1)
    for c in result.constraints:
        u = _signal_unit(result, c.signal)
        add(f"constraint {c.name} ({c.scenario}): verified minimum of {c.signal}", u,
            c.initial_min, c.verified_min)
        add(f"constraint {c.name} ({c.scenario}): verified maximum of {c.signal}", u,
            c.initial_max, c.verified_max)
        add(f"constraint {c.name} ({c.scenario}): margin", u, None, c.margin)
    return out


#: Labels of the comfort metrics of :func:`passenger_ocp.ocp.metrics.design_metrics`.
_METRIC_LABELS = {"index": "comfort index", "aw": "ISO 2631-1 a_w (Wk, seat_acc_z)",
                  "vdv": "VDV (Wk, seat_acc_z)", "seat": "SEAT value (Wk)",
                  "lumbar": "lumbar load (L5S1, L4L5 r.m.s. force deviation)"}


def _comfort_metrics(result):
    """``{scenario: {metric: (initial, optimal, unit)}}``: every comfort metric the design
    problem's plant provides (:func:`passenger_ocp.ocp.metrics.design_metrics`), on the
    verified runs; the index is left out (it is in the objective rows)."""
    from .ocp.metrics import design_metrics

    ver = result.verification
    if ver.get("optimal") is None:
        return {}
    opt = design_metrics(result.problem, ver["optimal"])
    ini = design_metrics(result.problem, ver["initial"]) if ver.get("initial") else {}
    out = {}
    for s, ms in opt.items():
        out[s] = {m: ((ini.get(s, {}).get(m) or {}).get("value"), d["value"], d["unit"])
                  for m, d in ms.items() if m != "index"}
    return out


def _speed_unit(name):
    if "accel" in name:
        return "m/s^2"
    if "jerk" in name:
        return "m/s^3"
    return "m/s"


def _num(v):
    if v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def summary_units(result: DesignResult) -> dict[str, Any]:
    """Units of the entries of a design's ``summary.json`` (``result.to_dict()``), as
    the ``units`` entry written next to them: ``{entry: unit or {name: unit}}``."""
    from .plotting.design import parameter_units

    if getattr(result, "profile", None) is not None:
        drive = {"travel_time": "s", "index": "J", "objective": "J", "breakdown": "J",
                 "per_joint": "J", "entry_speed": "m/s", "exit_speed": "m/s",
                 "speed_range": "m/s", "accel_range": "m/s^2", "jerk_max": "m/s^3",
                 "max_rotation_deg": "deg", "wall_time": "s"}
        return {"objective": "J", "index": "J", "travel_time": "s", "timings": "s",
                "profile": {"s": "m", "t": "s", "v": "m/s", "a": "m/s^2", "jerk": "m/s^3",
                            "s_nodes": "m", "t_nodes": "s", "a_nodes": "m/s^2"},
                "constraints": {c.name: _speed_unit(c.name) for c in result.constraints},
                "verification": drive, "constant_speed": drive}
    unit = objective_unit(result.problem)
    pu = parameter_units(result)
    cu = {c.name: _signal_unit(result, c.signal) for c in result.constraints}
    return {"objective": unit, "per_scenario": unit, "breakdown": unit, "timings": "s",
            "parameters": pu, "initial_parameters": pu, "bounds": pu, "constraints": cu,
            "backoff": cu}


def verdicts(result: DesignResult) -> list[tuple[str, Any]]:
    """``[(label, verdict)]`` of every validity verdict of a result (the result's own
    ``verdict`` and those of its verified runs); empty when none was assessed."""
    out = []
    own = getattr(result, "verdict", None)
    if own is not None:
        out.append(("result", own))
    ver = getattr(result, "verification", None) or {}
    for design, per in ver.items():
        items = per.items() if hasattr(per, "items") else [("", per)]
        for scen, v in items:
            vd = getattr(v, "verdict", None)
            if vd is None:
                vd = getattr(getattr(v, "result", None), "verdict", None)
            if vd is not None:
                out.append((f"{design}" + (f", scenario {scen}" if scen else ""), vd))
    return out


def package_versions() -> dict[str, str]:
    """``{package: version}`` of Python, the platform and the packages a run uses."""
    from importlib import metadata

    from . import __version__

    out = {"passenger_ocp": __version__, "python": sys.version.split()[0],
           "platform": platform.platform()}
    for name in ("casadi", "numpy", "scipy", "control", "matplotlib", "pillow", "xarray",
                 "dask", "h5netcdf"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


# ------------------------------------------------------------------------------------------
# HTML building blocks
# ------------------------------------------------------------------------------------------
def _e(x):
    return html.escape(str(x), quote=True)


def _fmt(v):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int,)) and not isinstance(v, bool):
        return str(v)
    try:
        f = float(v)
    except (TypeError, ValueError):
        return _e(v)
    if not math.isfinite(f):
        return "-"
    return f"{f:.6g}"


def _table(header, rows, *, left=1):
    h = "".join(f'<th class="l">{_e(c)}</th>' if i < left else f"<th>{_e(c)}</th>"
                for i, c in enumerate(header))
    body = []
    for r in rows:
        cells = []
        for i, c in enumerate(r):
            cls = ' class="l"' if i < left else ""
            if isinstance(c, _Raw):
                cells.append(f"<td{cls}>{c.text}</td>")
            else:
                cells.append(f"<td{cls}>{_fmt(c) if i >= left else _e(c)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{h}</tr></thead><tbody>{''.join(body)}</tbody></table>"


class _Raw:
    def __init__(self, text):
        self.text = text


def _ok(flag, yes="ok", no="VIOLATED"):
    return _Raw(f'<span class="ok">{_e(yes)}</span>' if flag
                else f'<span class="bad">{_e(no)}</span>')


def _figure(path, caption):
    path = Path(path)
    mime = {".png": "image/png", ".gif": "image/gif", ".svg": "image/svg+xml"}.get(
        path.suffix.lower())
    if mime is None or not path.is_file():
        return ""
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img src="data:{mime};base64,{data}" alt="{_e(path.name)}">'
            f"<figcaption>{_e(path.name)}: {_e(caption)}</figcaption></figure>")


_CAPTIONS = {
    "parameters": "design variables between their bounds, initial and optimized",
    "histories": "verified time histories, every scenario, initial vs optimized, "
                 "constraint limits dashed",
    "breakdown": "comfort-index terms per joint and direction, every scenario",
    "scenarios": "weighted share of each scenario in the objective",
    "profile": "speed and acceleration profile with their bounds, and the road",
}


def config_toml(config: Mapping[str, Any] | str | None) -> str | None:
    """A configuration dict as TOML text (None entries dropped; a string is returned as
    it is)."""
    if config is None:
        return None
    if isinstance(config, str):
        return config
    import tomli_w

    return tomli_w.dumps(_toml_clean(config))


def _toml_clean(obj):
    if isinstance(obj, dict):
        return {str(k): _toml_clean(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [_toml_clean(v) for v in obj if v is not None]
    if isinstance(obj, Path):
        return str(obj)
    try:
        import numpy as np

        if isinstance(obj, np.generic):
            return obj.item()
        if isinstance(obj, np.ndarray):
            return obj.tolist()
    except ImportError:  # pragma: no cover
        pass
    return obj


def _page(title, sections):
    stamp = _dt.datetime.now().astimezone().isoformat(timespec="seconds")
    body = "\n".join(sections)
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f"<title>{_e(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
            f"<h1>{_e(title)}</h1>\n<p>Written {_e(stamp)} by passenger_ocp.</p>\n{body}\n"
            "</body>\n</html>\n")


def _reproduce(config, command):
    parts = ["<h2>Reproduce</h2>"]
    if command:
        parts.append(f"<p>Command:</p><pre>{_e(command)}</pre>")
    text = config_toml(config)
    if text:
        parts.append("<p>Configuration (every setting the run used; save as "
                     "<code>config.toml</code> and pass it with <code>--config</code>):</p>"
                     f"<pre>{_e(text)}</pre>")
    parts.append("<h2>Versions</h2>")
    parts.append(_table(["package", "version"], list(package_versions().items()), left=2))
    return parts


def _verdict_section(result):
    found = verdicts(result)
    parts = ["<h2>Validity</h2>"]
    if not found:
        warn = []
        for design, per in (getattr(result, "verification", None) or {}).items():
            items = per.items() if hasattr(per, "items") else [("", per)]
            for scen, v in items:
                for w in getattr(v, "warnings", None) or getattr(
                        getattr(v, "result", None), "warnings", ()) or ():
                    warn.append((f"{design} {scen}".strip(), w))
        parts.append("<p>No validity verdict was assessed for this run.</p>")
        if warn:
            parts.append(_table(["run", "model-validity warning"], warn, left=2))
        return parts
    rows = []
    for label, vd in found:
        valid = bool(getattr(vd, "valid", False))
        reasons = "; ".join(map(str, getattr(vd, "reasons", ()) or ())) or "-"
        metrics = getattr(vd, "metrics", None) or {}
        measured = ", ".join(f"{k} = {_fmt(v)}" for k, v in metrics.items()
                             if isinstance(v, (int, float)) and not isinstance(v, bool))
        rows.append((label, _ok(valid, "valid", "INVALID"), reasons, measured or "-"))
    parts.append(_table(["run", "verdict", "reasons", "measured (rotation in deg, "
                         "durations in s)"], rows, left=4))
    return parts


def _plots_section(directory, plots, animations):
    parts = ["<h2>Plots</h2>"]
    for p in plots:
        parts.append(_figure(p, _CAPTIONS.get(Path(p).stem, "")))
    if animations:
        parts.append("<h2>Animation</h2>")
        for p in animations:
            parts.append(_figure(p, "initial (left) vs optimized (right), real time"))
    return parts


# ------------------------------------------------------------------------------------------
# design report
# ------------------------------------------------------------------------------------------
def design_report(result: DesignResult, path: str | os.PathLike[str], *,
                  config: Mapping[str, Any] | str | None = None, command: str | None = None,
                  title: str | None = None,
                  plots: Sequence[str | os.PathLike[str]] | None = None,
                  animations: Sequence[str | os.PathLike[str]] | None = None) -> Path:
    """Write the HTML report of a finished design.

    Parameters
    ----------
    result : passenger_ocp.ocp.DesignResult or speed-planning result
    path : str or pathlib.Path
        The HTML file to write (e.g. ``<output>/report.html``).
    config : dict or str, optional, keyword-only
        The configuration the run used (written as TOML).
    command : str, optional, keyword-only
        The command line of the run.
    title : str, optional, keyword-only
    plots, animations : sequence of path, optional, keyword-only
        Images to embed (default: the PNG plots and ``animation_*.gif`` files next to
        ``path`` that the design commands write).

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    d = path.parent
    if plots is None:
        order = ["parameters", "profile", "histories", "scenarios", "breakdown"]
        plots = [d / f"{n}.png" for n in order if (d / f"{n}.png").is_file()]
    if animations is None:
        animations = sorted(d.glob("animation_*.gif"))
    speed = getattr(result, "profile", None) is not None
    title = title or ("Speed-profile design" if speed else "Design report")
    s = [f"<p>Result: <b>{'success' if result.success else 'NOT a success'}</b> "
         f"(IPOPT status {_e(result.status)}, {int(result.iterations)} iterations).</p>"]
    s += _problem_section(result)
    s += _solver_section(result)
    s += _metrics_section(result)
    s += _constraints_section(result)
    s += _verdict_section(result)
    s += _plots_section(d, plots, animations)
    s += _reproduce(config, command)
    path.write_text(_page(title, s), encoding="utf-8")
    return path


def _problem_section(result):
    parts = ["<h2>Problem</h2>"]
    pb = result.problem
    if getattr(result, "profile", None) is not None:
        parts.append(f"<p>{_e(repr(pb))}</p>")
        return parts
    parts.append(f"<p>Plant: {_e(repr(pb.plant))}; objective: {_e(repr(pb.objective))} "
                 f"(unit {_e(objective_unit(pb))}).</p>")
    parts.append(_table(["scenario", "description", "duration (s)", "weight"],
                        [(s.name, _Raw(_e(s.description)), s.duration, s.weight)
                         for s in pb.scenarios]))
    if pb.constraints:
        rows = []
        for c in pb.constraints:
            u = _signal_unit(result, c.signal)
            rows.append((c.name, _Raw(_e(c.signal)), c.lower, c.upper, _Raw(_e(u or "-")),
                         _Raw("about static" if c.relative else "absolute")))
        parts.append(_table(["constraint", "signal", "lower", "upper", "unit", "bound on"],
                            rows))
    from .plotting.design import parameter_units

    pu = parameter_units(result)
    rows = []
    for n, v in result.parameters.items():
        lo, hi = result.bounds[n]
        at = "lower" if abs(v - lo) <= 1e-6 * max(abs(lo), 1e-12) else \
            "upper" if abs(v - hi) <= 1e-6 * max(abs(hi), 1e-12) else "-"
        rows.append((n, _Raw(_e(pu.get(n) or "-")), lo, hi, result.initial_parameters[n], v,
                     _Raw(at)))
    parts.append("<h3>Design variables</h3>")
    parts.append(_table(["variable", "unit", "lower bound", "upper bound", "initial",
                         "optimized", "at bound"], rows))
    return parts


def _solver_section(result):
    parts = ["<h2>Solver</h2>"]
    rows = [("status", _Raw(_e(result.status))), ("iterations", result.iterations),
            ("transcription", _Raw(_e(repr(result.transcription))))]
    rows += [(f"time: {k} (s)", v) for k, v in result.timings.items()]
    rows += [(f"size: {k}", v) for k, v in (result.sizes or {}).items()]
    parts.append(_table(["", "value"], rows))
    rounds = (result.stats or {}).get("rounds") or []
    if len(rounds) > 1:
        parts.append("<h3>Constraint back-off rounds</h3>")
        parts.append(_table(["round", "status", "iterations"],
                            [(str(i), _Raw(_e(r.get("status"))), r.get("iterations"))
                             for i, r in enumerate(rounds)]))
    backoff = getattr(result, "backoff", None) or {}
    if backoff:
        parts.append(_table(["bound moved inside the NLP", "lower shift", "upper shift"],
                            [(k, v[0], v[1]) for k, v in backoff.items()]))
    return parts


def _metrics_section(result):
    ms = verified_metrics(result)
    base = ms[0].get("initial_label", "initial") if ms else "initial"
    rows = []
    for m in ms:
        change = "-"
        if m["initial"] not in (None, 0.0) and m["optimal"] is not None:
            change = f"{100.0 * (m['optimal'] / m['initial'] - 1.0):+.2f} %"
        rows.append((m["name"], _Raw(_e(m["unit"] or "-")), m["initial"], m["optimal"],
                     _Raw(change)))
    return ["<h2>Verified metrics</h2>",
            "<p>From exact re-simulations of both designs (not the optimizer's values).</p>",
            _table(["metric", "unit", base, "optimized", "change"], rows, left=1)]


def _constraints_section(result):
    parts = ["<h2>Constraint margins</h2>"]
    if not result.constraints:
        parts.append("<p>No path constraints.</p>")
        return parts
    rows = []
    for c in result.constraints:
        u = _signal_unit(result, c.signal)
        rows.append((f"{c.name} ({c.scenario})", _Raw(_e(u or "-")), c.lower, c.upper,
                     c.verified_min, c.verified_max, c.margin, _ok(c.satisfied)))
    parts.append(_table(["constraint", "unit", "lower", "upper", "verified min",
                         "verified max", "margin", ""], rows))
    return parts


# ------------------------------------------------------------------------------------------
# study report
# ------------------------------------------------------------------------------------------
def study_report(ds: xarray.Dataset, path: str | os.PathLike[str], *,
                 config: Mapping[str, Any] | str | None = None, command: str | None = None,
                 title: str | None = None) -> Path:
    """Write the HTML report of a parameter study's results.

    Parameters
    ----------
    ds : xarray.Dataset
        The study's results (:func:`passenger_ocp.studies.run_study`).
    path : str or pathlib.Path
    config, command, title : optional, keyword-only
        As :func:`design_report` (``config`` may be the study file's text).

    Returns
    -------
    pathlib.Path
    """
    import numpy as np

    path = Path(path)
    a = dict(ds.attrs)
    title = title or f"Study {a.get('study_name', a.get('name', ''))}".strip()
    s = [f"<p>{_e(a.get('description', ''))}</p>"]
    counts = {k: a[k] for k in ("n_cases", "n_computed", "n_from_checkpoint", "n_failed",
                                "n_invalid") if k in a}
    if counts:
        s.append(_table(["cases", "number"], list(counts.items())))
    coords = []
    for name, c in ds.coords.items():
        vals = np.asarray(c.values).ravel()
        text = ", ".join(_fmt(v) for v in vals[:12]) + (" ..." if vals.size > 12 else "")
        coords.append((name, _Raw(_e(c.attrs.get("units", "-"))), _Raw(_e(text))))
    s.append("<h2>Parameters</h2>")
    s.append(_table(["parameter", "unit", "values"], coords, left=3))
    rows = []
    for name, v in ds.data_vars.items():
        if v.dtype.kind not in "fiu" or name in ("attempts", "case_seed"):
            continue
        x = np.asarray(v.values, dtype=float)
        x = x[np.isfinite(x)]
        rows.append((name, _Raw(_e(v.attrs.get("units", "-"))),
                     x.min() if x.size else None, float(np.median(x)) if x.size else None,
                     x.max() if x.size else None, int(x.size)))
    s.append("<h2>Metrics</h2>")
    s.append(_table(["metric", "unit", "minimum", "median", "maximum", "finite values"],
                    rows))
    if "status" in ds:
        st = np.asarray(ds["status"].values).ravel()
        s.append(_table(["status", "cases"], [(k, int((st == k).sum()))
                                              for k in sorted(set(st.tolist()))]))
    s.append("<h2>Run attributes</h2>")
    s.append(_table(["attribute", "value"], [(k, _Raw(_e(v))) for k, v in a.items()], left=2))
    s += _reproduce(config, command)
    path.write_text(_page(title, s), encoding="utf-8")
    return path
