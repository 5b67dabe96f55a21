"""Figures and files of a finished design (seat, suspension, combined, speed profile).

The design commands (``passenger-ocp design-seat`` ...) write these next to
``summary.json``; the functions take a :class:`~passenger_ocp.ocp.DesignResult` or a
speed-planning result and an output directory.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..ocp.result import DesignResult

__all__ = ["scenario_names", "save_responses", "animate_design", "file_stem", "quantity",
           "parameter_units", "plot_parameters", "plot_histories", "plot_breakdown",
           "plot_scenarios", "plot_speed_profile", "plot_speed_histories",
           "write_design_plots", "SPEED_SIGNALS", "QUANTITIES"]


def file_stem(name: object) -> str:
    """``name`` as a file-name part (letters, digits, ``-`` and ``_``; others ``_``)."""
    return re.sub(r"[^A-Za-z0-9_-]+", "_", str(name)).strip("_") or "scenario"


def scenario_names(result: DesignResult) -> list[str]:
    """Names of the result's scenarios (the speed planner: ``['drive']``)."""
    ver = result.verification.get("optimal")
    return list(ver) if getattr(result, "profile", None) is None else ["drive"]


def _runs(result):
    """``{scenario: {design: TimeResponse}}`` of every verified re-simulation (designs
    ``initial``, ``optimal`` and, for a speed profile, ``constant``)."""
    out = {}
    ver = result.verification
    if getattr(result, "profile", None) is None:
        for scen in ver["optimal"]:
            out[scen] = {d: ver[d][scen].result for d in ("initial", "optimal")
                         if scen in (ver.get(d) or {})}
    else:
        runs = {d: ver[d].result for d in ("initial", "optimal") if ver.get(d) is not None}
        cs = getattr(result, "constant_speed", None)
        if cs is not None:
            runs["constant"] = cs.result
        out["drive"] = runs
    return out


def save_responses(result: DesignResult, directory: str | os.PathLike[str]) -> list[Path]:
    """Write every verified re-simulation as ``<directory>/responses/<design>_<scenario>
    .npz`` (:meth:`ridecore.TimeResponse.save`); returns the paths written."""
    d = Path(directory) / "responses"
    d.mkdir(parents=True, exist_ok=True)
    written = []
    for scen, runs in _runs(result).items():
        for design, res in runs.items():
            written.append(res.save(d / f"{design}_{file_stem(scen)}.npz"))
    return written


def animate_design(result: DesignResult, directory: str | os.PathLike[str], *,
                   fps: float = 20.0, progress: Callable[[str, int, int], object] | None = None,
                   **options: Any) -> list[Path]:
    """One GIF per scenario, ``<directory>/animation_<scenario>.gif``: the initial (or
    constant-speed) and the optimized design side by side
    (:func:`passenger_ocp.plotting.animate`); returns the paths written.

    ``progress(scenario, k, n)`` is called after every frame; further keyword arguments go
    to :func:`~passenger_ocp.plotting.animate`.
    """
    from .animation import animate

    written = []
    labels = {"initial": "initial", "constant": "constant speed", "optimal": "optimized"}
    for scen, runs in _runs(result).items():
        order = [d for d in ("initial", "constant", "optimal") if d in runs]
        if "constant" in order:
            order.remove("initial")
        cb = None if progress is None else (lambda k, n, s=scen: progress(s, k, n))
        path = Path(directory) / f"animation_{file_stem(scen)}.gif"
        written.append(animate([runs[d] for d in order], path,
                               labels=[labels[d] for d in order], fps=fps, progress=cb,
                               title=f"scenario {scen}", **options))
    return written


# ------------------------------------------------------------------------------------------
# figures
# ------------------------------------------------------------------------------------------
#: Quantity names of common signals (axis labels); others are labelled by their name.
QUANTITIES = {
    "cushion_q": "cushion compression",
    "seat_acc_z": "seat vertical acceleration",
    "susp_travel_f": "front suspension travel",
    "susp_travel_r": "rear suspension travel",
    "tyre_load_f": "front tyre load",
    "tyre_load_r": "rear tyre load",
    "vehicle_speed": "speed",
    "vehicle_pitch": "body pitch",
    "thorax_theta": "thorax angle",
    "passenger_thorax_theta": "thorax angle",
}


def quantity(signal: str) -> str:
    """Axis-label quantity of a signal name (``'L5S1_shear'`` -> ``'L5S1 shear'``)."""
    if signal in QUANTITIES:
        return QUANTITIES[signal]
    for pre in ("passenger_", "vehicle_"):
        if signal.startswith(pre) and signal[len(pre):] in QUANTITIES:
            return QUANTITIES[signal[len(pre):]]
    s = signal
    for pre in ("passenger_", "vehicle_"):
        if s.startswith(pre):
            s = s[len(pre):]
    from ..names import DIRECTIONS, JOINTS

    for j in JOINTS:
        for d in DIRECTIONS:
            if s == f"{j}_{d}":
                return f"{j} {d} deformation"
    return s.replace("_", " ")


def _unit(res, name):
    try:
        return res.unit(name)
    except Exception:  # noqa: BLE001 - an unknown name has no unit to print
        return ""


def _param_units(result):
    """``{design variable: unit}`` from the plant's model."""
    plant = result.problem.plant
    model = getattr(plant, "coupled", None) or getattr(plant, "model", None)
    units = dict(getattr(model, "units", {}) or {})
    out = {}
    for n in result.parameters:
        try:
            full = plant.resolve_parameter(n)
        except Exception:  # noqa: BLE001
            full = n
        out[n] = units.get(full, units.get(n, ""))
    return out


def parameter_units(result: DesignResult) -> dict[str, str]:
    """``{design variable: unit}`` of a design result (``''`` where unknown)."""
    if not hasattr(result, "parameters"):
        return {}
    return _param_units(result)


def plot_parameters(result: DesignResult) -> Figure:
    """Every design variable between its bounds, initial and optimized marked (log axis
    position for log-scaled variables); returns the figure."""
    import math

    from . import style

    names = list(result.parameters)
    units = _param_units(result)
    scales = {v.name: v.is_log for v in result.problem.variables}
    with style.context():
        fig, ax = style.figure(1, 1, width=7.5, height=1.3 + 0.55 * len(names))

        def pos(n, v):
            lo, hi = result.bounds[n]
            if scales.get(n) and lo > 0:
                return (math.log(v) - math.log(lo)) / (math.log(hi) - math.log(lo))
            return (v - lo) / (hi - lo)

        for i, n in enumerate(names):
            y = len(names) - 1 - i
            ax.plot([0, 1], [y, y], color="0.75", lw=4, solid_capstyle="butt", zorder=1)
            x0, x1 = pos(n, result.initial_parameters[n]), pos(n, result.parameters[n])
            ax.annotate("", (x1, y), (x0, y), arrowprops={"arrowstyle": "->", "color": "0.4"},
                        zorder=2)
            ax.plot(x0, y, "o", color=style.COLORS["initial"], ms=7, zorder=3,
                    label="initial" if i == 0 else None)
            ax.plot(x1, y, "D", color=style.COLORS["optimal"], ms=7, zorder=3,
                    label="optimized" if i == 0 else None)
            lo, hi = result.bounds[n]
            u = style.pretty_unit(units.get(n, ""))
            ax.text(0.0, y + 0.22, f"{n}: {result.initial_parameters[n]:.4g} -> "
                    f"{result.parameters[n]:.4g} {u}   (bounds {lo:.4g} to {hi:.4g} {u})",
                    va="bottom", fontsize=8)
        ax.set_yticks([])
        ax.set_ylim(-0.6, len(names) - 0.15)
        ax.set_xlim(-0.03, 1.03)
        ax.set_xticks([0, 0.5, 1], ["lower bound", "middle", "upper bound"])
        ax.set_xlabel(style.axis_label("position between the bounds, logarithmic for "
                                       "log-scaled variables", "-"))
        ax.set_title("design variables: initial -> optimized")
        ax.legend(loc="lower right", ncol=2, fontsize=7.5)
    return fig


def _limits_for(result, signal, scenario):
    """Constraint limits on ``signal`` in ``scenario``: list of (value, text)."""
    out = []
    pb = result.problem
    by_name = {c.name: c for c in pb.constraints}
    for rep in getattr(result, "constraints", ()):
        if rep.scenario != scenario:
            continue
        c = by_name.get(rep.name)
        sig = c.signal if c is not None else rep.signal
        try:
            same = pb.plant.resolve_signal(sig) == pb.plant.resolve_signal(signal)
        except Exception:  # noqa: BLE001
            same = sig == signal
        if not same:
            continue
        for side, v in (("lower", rep.lower), ("upper", rep.upper)):
            if v is not None:
                out.append((v, bool(c is not None and c.relative), f"{side} limit ({rep.name})"))
    return out


def plot_histories(result: DesignResult, signals: Iterable[str]) -> Figure:
    """Small multiples: one row per signal, one column per scenario, the verified initial
    and optimized runs on every panel, constraint limits drawn; returns the figure."""
    from . import style

    runs = _runs(result)
    scen = list(runs)
    sig = list(dict.fromkeys(signals))
    for c in result.problem.constraints:
        if not any(_same_signal(result, c.signal, s) for s in sig):
            sig.append(c.signal)
    with style.context():
        fig, axes = style.figure(len(sig), len(scen), width=max(7.0, 4.2 * len(scen)),
                                 height=1.0 + 1.9 * len(sig), squeeze=False, sharex="col")
        for j, sname in enumerate(scen):
            for i, s in enumerate(sig):
                ax = axes[i, j]
                r_opt = runs[sname]["optimal"]
                for design in ("initial", "optimal"):
                    r = runs[sname].get(design)
                    if r is not None and s in r:
                        style.design_line(ax, r.t, r[s], design)
                for v, relative, text in _limits_for(result, s, sname):
                    base = float(r_opt[s][0]) if relative else 0.0
                    style.limit(ax, base + v, text=text + (" about static" if relative else ""))
                if j == 0 or len(scen) > 1:
                    style.label(ax, quantity(s), _unit(r_opt, s))
                if i == 0:
                    ax.set_title(f"scenario {sname}")
                if i == len(sig) - 1:
                    style.label(ax, "time t", "s", axis="x")
                if i == 0 and j == 0:
                    ax.legend(loc="best")
                elif ax.get_legend_handles_labels()[1] and any(
                        "limit" in lab for lab in ax.get_legend_handles_labels()[1]):
                    h, lab = ax.get_legend_handles_labels()
                    keep = [(a, b) for a, b in zip(h, lab) if "limit" in b]
                    ax.legend(*zip(*keep), loc="best")
        fig.suptitle("verified runs (exact re-simulation): initial vs optimized")
    return fig


def _same_signal(result, a, b):
    try:
        return result.problem.plant.resolve_signal(a) == result.problem.plant.resolve_signal(b)
    except Exception:  # noqa: BLE001
        return a == b


def _breakdown_bars(ax, b0, b1, lab0):
    import numpy as np

    from . import style

    terms = list(b1) or list(b0)
    joints = list(dict.fromkeys(k.rsplit("_", 1)[0] for k in terms))
    dirs = list(dict.fromkeys(k.rsplit("_", 1)[1] for k in terms))
    x = np.arange(len(joints))
    wdt = 0.8 / (2 * len(dirs))
    for i, d in enumerate(dirs):
        for j, (b, lab, hatch) in enumerate(((b0, lab0, "//"), (b1, "optimized", ""))):
            vals = [b.get(f"{jn}_{d}", 0.0) for jn in joints]
            ax.bar(x + (2 * i + j - len(dirs)) * wdt + wdt / 2, vals, wdt, hatch=hatch,
                   label=f"{d}, {lab}", color=f"C{i}", alpha=1.0 if j else 0.45,
                   edgecolor="white" if j else f"C{i}", lw=0.5)
    ax.set_xticks(x, joints)
    style.label(ax, "joint", "-", axis="x")
    ax.set_xlabel("joint")
    style.label(ax, "index term", "J")


def plot_breakdown(result: DesignResult) -> Figure:
    """Comfort-index terms per joint and direction, one panel per scenario, initial vs
    optimized; returns the figure."""
    from . import style

    ver = result.verification
    if getattr(result, "profile", None) is None:
        pairs = [(s, ver["initial"][s].breakdown, ver["optimal"][s].breakdown, "initial")
                 for s in ver["optimal"]]
    else:
        cs = getattr(result, "constant_speed", None)
        b0 = cs.breakdown if cs is not None else ver["initial"].breakdown
        pairs = [("drive", b0, ver["optimal"].breakdown,
                  "constant speed" if cs is not None else "initial")]
    with style.context():
        fig, axes = style.figure(len(pairs), 1, width=8.0, height=0.6 + 2.9 * len(pairs),
                                 squeeze=False)
        for ax, (s, b0, b1, lab0) in zip(axes[:, 0], pairs):
            _breakdown_bars(ax, b0, b1, lab0)
            ax.set_title(f"comfort index per joint and direction, scenario {s} (verified)")
        axes[0, 0].legend(ncol=3, loc="upper right")
    return fig


def plot_scenarios(result: DesignResult) -> Figure:
    """Each scenario's weighted share of the objective, initial vs optimized (verified);
    returns the figure."""
    import numpy as np

    from . import style

    weights = {s.name: s.weight for s in result.problem.scenarios}
    names = list(result.per_scenario)
    with style.context():
        fig, ax = style.figure(1, 1, width=7.0, height=1.4 + 0.5 * len(names))
        y = np.arange(len(names))[::-1]
        for k, (design, key) in enumerate((("initial", "initial_verified"),
                                           ("optimal", "optimal_verified"))):
            vals = [weights[n] * result.per_scenario[n][key] for n in names]
            st = style.DESIGN_STYLE[design]
            ax.barh(y + (0.2 if k == 0 else -0.2), vals, 0.38, color=st["color"],
                    label=st["label"], alpha=0.6 if k == 0 else 1.0)
        total0 = sum(weights[n] * result.per_scenario[n]["initial_verified"] for n in names)
        total1 = sum(weights[n] * result.per_scenario[n]["optimal_verified"] for n in names)
        for yy, n in zip(y, names):
            v1 = weights[n] * result.per_scenario[n]["optimal_verified"]
            ax.text(v1, yy - 0.2, f"  {100 * v1 / total1:.0f} % of the optimum" if total1
                    else "", va="center", fontsize=7.5)
        ax.set_yticks(y, [f"{n} (weight {weights[n]:g})" for n in names])
        style.label(ax, "weight x verified objective", "J", axis="x")
        ax.set_title(f"objective by scenario: {total0:.4g} J -> {total1:.4g} J")
        ax.legend(loc="lower right")
    return fig


def plot_speed_profile(result: DesignResult) -> Figure:
    """Speed, acceleration (bounds drawn) and road elevation against distance; returns
    the figure."""
    import numpy as np

    from . import style

    pb, p, cs = result.problem, result.profile, result.constant_speed
    with style.context():
        fig, axes = style.figure(3, 1, width=8.0, height=7.0, sharex=True)
        style.design_line(axes[0], p["s"], p["v"], "optimal")
        if cs is not None:
            axes[0].axhline(pb.length / cs.travel_time, **{
                **style.DESIGN_STYLE["constant"],
                "label": f"constant speed, same travel time ({cs.travel_time:.2f} s)"})
        for k, b in enumerate(pb.speed_bounds):
            style.limit(axes[0], b, text="speed bounds" if k == 0 else "_")
        style.label(axes[0], "speed v", "m/s")
        axes[0].legend(loc="best")
        style.design_line(axes[1], p["s"], p["a"], "optimal")
        for k, b in enumerate(pb.accel_bounds):
            style.limit(axes[1], b, text="acceleration bounds" if k == 0 else "_")
        style.label(axes[1], "acceleration a", "m/s^2")
        axes[1].legend(loc="best")
        ss = np.linspace(0.0, pb.length, 2000)
        axes[2].plot(ss, 100 * np.asarray(pb.road.elevation(ss)), color=style.COLORS["road"])
        style.label(axes[2], "road elevation", "cm")
        style.label(axes[2], "distance s", "m", axis="x")
        fig.suptitle(f"travel time {result.travel_time['verified']:.3f} s, verified index "
                     f"{result.index['verified']:.4g} J")
    return fig


def plot_speed_histories(result: DesignResult, signals: Sequence[str]) -> Figure:
    """Verified time histories of the optimized and the constant-speed (or initial)
    drive; returns the figure."""
    from . import style

    runs = _runs(result)["drive"]
    base = "constant" if "constant" in runs else "initial"
    with style.context():
        fig, axes = style.figure(len(signals), 1, width=8.0, height=1.0 + 1.8 * len(signals),
                                 squeeze=False, sharex=True)
        for ax, s in zip(axes[:, 0], signals):
            for design in (base, "optimal"):
                r = runs[design]
                style.design_line(ax, r.t, r[s], design)
            style.label(ax, quantity(s), _unit(runs["optimal"], s))
        axes[0, 0].legend(loc="best")
        style.label(axes[-1, 0], "time t", "s", axis="x")
        fig.suptitle("verified runs (exact re-simulation)")
    return fig


#: Signals of the speed planner's histories plot.
SPEED_SIGNALS = ("vehicle_speed", "vehicle_pitch", "passenger_thorax_theta",
                 "passenger_L5S1_shear", "passenger_L4L5_axial")


def write_design_plots(result: DesignResult, directory: str | os.PathLike[str], *,
                       signals: Iterable[str] = (),
                       formats: str | Iterable[str] | None = ("png",)) -> list[Path]:
    """Every figure of a design result into ``directory``; returns the paths written.

    Design problems: ``parameters``, ``histories`` (``signals`` plus every constrained
    signal, all scenarios), ``breakdown`` (all scenarios) and, with several scenarios,
    ``scenarios``. Speed profiles: ``profile``, ``histories``, ``breakdown``. Each as PNG
    (:data:`~passenger_ocp.plotting.style.DPI` dpi) plus the vector ``formats``
    requested (``'pdf'``, ``'svg'``).
    """
    from . import style

    formats = style.check_formats(formats)
    d = Path(directory)
    written = []
    if getattr(result, "profile", None) is not None:
        figs = {"profile": plot_speed_profile(result),
                "histories": plot_speed_histories(result, list(signals) or list(SPEED_SIGNALS)),
                "breakdown": plot_breakdown(result)}
    else:
        figs = {"parameters": plot_parameters(result),
                "histories": plot_histories(result, signals),
                "breakdown": plot_breakdown(result)}
        if len(result.problem.scenarios) > 1:
            figs["scenarios"] = plot_scenarios(result)
    for name, fig in figs.items():
        written += style.save(fig, d / name, formats=formats)
    return written
