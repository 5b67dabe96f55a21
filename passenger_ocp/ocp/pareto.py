"""Pareto fronts between two design metrics by the epsilon-constraint method.

A :class:`Metric` is either the time average of an :class:`~passenger_ocp.ocp.Objective`
(the comfort index, a quadratic objective, any objective the framework has) or the peak
of a path-constrained signal (the upper bound of a :class:`PathConstraint` of the
problem, e.g. the seat problem's ``'seat_travel'``: the cushion compression).
:func:`pareto_front` minimizes the first metric with the second bounded at ``points``
levels between its values at the two single-objective optima:

1. the first metric's optimum ``A*`` (the problem's own constraints hold);
2. the second metric's optimum ``B*``: an objective metric is minimized as such, a peak
   metric in epigraph form (an auxiliary NLP variable ``t`` is minimized with
   ``signal(t_i) <= t`` at every point of the transcription's grid);
3. levels ``eps_k`` from ``B(A*)`` to ``B(B*)`` (the last one ``epsilon_slack *
   |B(B*)|`` above it), each point solved with ``B <= eps_k``: a peak metric as the upper bound of
   its path constraint (verified and backed off like every constraint), an objective
   metric as one more NLP row (its verified value is compared with the level).

Serially the NLP of the sweep is built once and each point starts warm from the
previous point's solution and multipliers (IPOPT's warm start,
:data:`~passenger_ocp.ocp.solve.WARM_START_OPTIONS`; a point whose warm solve fails is
solved once more, cold from the second metric's optimum, which meets every level); on a Dask cluster (``scheduler=``)
the points are solved side by side, cold, from the problem's initial design. Every point is verified (exact re-simulation); a point whose solve failed
or whose verified metric exceeds its level is in the front with ``success=False`` and the
reason.

Example
-------
>>> from passenger_ocp.ocp import seat_problem, pareto_front
>>> front = pareto_front(seat_problem(), "index", "seat_travel", points=8)  # doctest: +SKIP
>>> front.to_pandas()[["index", "seat_travel"]]
>>> front.plot()
"""

from __future__ import annotations

import dataclasses
import math
import time
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError, SolverError
from ._checks import flag, int_at_least, number
from .auto import choose_transcription
from .multistart import solve_many, with_initial
from .metrics import METRIC_UNITS, METRICS, metric_objective
from .objectives import Objective, WeightedSum
from .options import IpoptOptions
from .problem import DesignProblem
from .transcription import BoundRows, Transcription

if TYPE_CHECKING:
    from pathlib import Path

    import distributed
    import matplotlib.axes
    import pandas
    import xarray

    from .result import DesignResult

__all__ = ["Metric", "FRONT_METRICS", "metric", "metric_value", "MetricTranscription",
           "ParetoPoint", "ParetoFront", "pareto_front"]


@dataclasses.dataclass(frozen=True)
class Metric:
    """A design metric of a Pareto front: exactly one of ``objective`` (a time-average
    metric) and ``constraint`` (a peak metric) is given.

    Parameters
    ----------
    name : str
        Label (column name in tables and plots).
    unit : str
        Unit of the metric (e.g. ``'J'``, ``'m'``).
    objective : Objective, optional
        A time-average metric: this objective's verified value (weighted over scenarios).
    constraint : str, optional
        A peak metric: the largest verified value, over the scenarios, of the problem's
        path constraint of this name (its upper side; the constraint must have an upper
        bound).
    description : str

    Raises
    ------
    ParameterError
        Neither or both, or an empty name.
    """

    name: str
    unit: str
    objective: Objective | None = None
    constraint: str | None = None
    description: str = ""

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"a metric needs a non-empty name, got {self.name!r}")
        if (self.objective is None) == (self.constraint is None):
            raise ParameterError(f"metric {self.name!r}: give exactly one of objective= (a "
                                 "time-average metric) and constraint= (a peak metric)")
        if self.objective is not None and not isinstance(self.objective, Objective):
            raise ParameterError(f"metric {self.name!r}: objective must be an Objective, got "
                                 f"{type(self.objective).__name__}")

    @property
    def kind(self) -> str:
        """``'objective'`` or ``'peak'``."""
        return "objective" if self.objective is not None else "peak"


_DESCRIPTIONS = {
    "index": "internal-displacement comfort index",
    "aw": "ISO 2631-1 Wk-weighted r.m.s. seat acceleration",
    "vdv": "ISO 2631-1 vibration dose value of the Wk-weighted seat acceleration",
    "seat": "SEAT value (Wk-weighted r.m.s. seat over floor acceleration)",
    "lumbar": "lumbar load (r.m.s. deviation of the L5S1 and L4L5 forces)",
}

#: The metrics known by name (:func:`metric`): every metric objective of
#: :mod:`passenger_ocp.ocp.metrics` (``'index'``, ``'aw'``, ``'vdv'``, ``'seat'``,
#: ``'lumbar'``, default channels) and the peak seat travel of the seat problems.
FRONT_METRICS = {
    **{m: Metric(m, METRIC_UNITS[m], objective=metric_objective(m),
                 description=_DESCRIPTIONS[m]) for m in METRICS},
    "seat_travel": Metric("seat_travel", "m", constraint="seat_travel",
                          description="largest cushion compression (static sag included)"),
}


def metric(spec: Metric | str, problem: DesignProblem | None = None) -> Metric:
    """The :class:`Metric` of ``spec``: a Metric, a name of :data:`FRONT_METRICS` (the
    metric objectives of :mod:`passenger_ocp.ocp.metrics` with their default channels
    and units, and ``'seat_travel'``) or, with ``problem``, the name of one of its path
    constraints (a peak metric, unit ``''``).

    Raises
    ------
    ParameterError
        An unknown name (the message lists the known ones).
    """
    if isinstance(spec, Metric):
        return spec
    if isinstance(spec, str) and spec in FRONT_METRICS:
        return FRONT_METRICS[spec]
    names = [c.name for c in problem.constraints] if problem is not None else []
    if isinstance(spec, str) and spec in names:
        return Metric(spec, "", constraint=spec, description=f"peak of constraint {spec}")
    raise ParameterError(f"unknown metric {spec!r}; known metrics: "
                         f"{', '.join(list(FRONT_METRICS) + names)} (or give a "
                         "passenger_ocp.ocp.pareto.Metric)")


def _part_label(problem, m):
    """The label of metric ``m``'s component in ``problem``'s objective."""
    obj = problem.objective
    terms = obj.terms if isinstance(obj, WeightedSum) else ((1.0, obj),)
    labels = obj.labels() if isinstance(obj, WeightedSum) else [obj.name]
    for (_, o), label in zip(terms, labels):
        if o == m.objective:
            return label
    raise ParameterError(f"metric {m.name!r}: its objective is not a component of the "
                         "problem's objective")


def metric_value(result: DesignResult, m: Metric | str) -> float:
    """The verified value of metric ``m`` (a :class:`Metric` or a name) in ``result``.

    Parameters
    ----------
    result : DesignResult
    m : Metric or str

    Returns
    -------
    float
        An objective metric: its component's verified value (weighted over the
        scenarios); a peak metric: the largest verified value of its constraint's signal
        over the scenarios (the unit of the metric).

    Raises
    ------
    ParameterError
        The result's problem has no such component or constraint.
    """
    m = metric(m, result.problem)
    if m.kind == "objective":
        return float(result.terms[_part_label(result.problem, m)]["optimal_verified"])
    reps = [c for c in result.constraints if c.name == m.constraint]
    if not reps:
        raise ParameterError(f"metric {m.name!r}: the result has no verified constraint "
                             f"{m.constraint!r}")
    return float(max(c.verified_max for c in reps))


def _check_metric_on(problem, m):
    if m.kind == "peak":
        cons = [c for c in problem.constraints if c.name == m.constraint]
        if not cons:
            raise ParameterError(f"metric {m.name!r} bounds the path constraint "
                                 f"{m.constraint!r}, which the problem does not have; its "
                                 f"constraints: {', '.join(c.name for c in problem.constraints)}")
        if cons[0].upper is None:
            raise ParameterError(f"metric {m.name!r}: constraint {m.constraint!r} has no "
                                 "upper bound")
        if cons[0].relative:
            raise ParameterError(f"metric {m.name!r}: constraint {m.constraint!r} is relative "
                                 "to the equilibrium; a peak metric needs an absolute one")


# ---- the NLP with an epigraph or a bounded objective component ----------------------------

@dataclasses.dataclass(frozen=True)
class MetricTranscription(Transcription):
    """A transcription whose NLP minimizes a peak metric and/or bounds an objective
    component, around another transcription's NLP.

    Parameters
    ----------
    inner : Transcription
        The transcription that builds the NLP (not ``'auto'``: resolve it first).
    epigraph : str, optional
        Minimize the peak of this path constraint's signal instead of the objective: an
        auxiliary variable ``t`` with ``value_i <= t`` at every row of the constraint in
        every scenario; the NLP's objective is ``t``.
    bound : (str, float), optional
        ``(component label, upper bound)`` (``inf``: the row is inactive): one more NLP row, the weighted-over-scenarios
        component of the problem's objective ``<= upper bound``.

    Notes
    -----
    The verification, the back-off and the result are those of ``inner`` (the objective
    reported is the problem's). A custom Hessian of ``inner`` (Gauss-Newton, exact
    shooting Hessian) is not carried over: IPOPT's Hessian option decides.
    """

    inner: Transcription
    epigraph: str | None = None
    bound: tuple | None = None

    def __post_init__(self):
        if not isinstance(self.inner, Transcription):
            raise ParameterError(f"inner must be a Transcription, got {self.inner!r}")
        if self.epigraph is None and self.bound is None:
            raise ParameterError("MetricTranscription needs epigraph= and/or bound=")
        if self.bound is not None:
            label, ub = self.bound
            if isinstance(ub, bool) or not isinstance(ub, (int, float, np.floating)) \
                    or math.isnan(ub):
                raise ParameterError(f"bound must be (label, upper bound), a number or inf, "
                                     f"got {self.bound!r}")
            object.__setattr__(self, "bound", (str(label), float(ub)))

    def build(self, problem: DesignProblem) -> _MetricNLP:
        tp = self.inner.build(problem)
        return _MetricNLP(tp, self)

    def solver_options(self, options: IpoptOptions) -> dict[str, Any]:
        return self.inner.solver_options(options)

    def constraint_extremes(self, values: ArrayLike, t: ArrayLike,
                            window: tuple[float, float] | None) -> tuple[float, float]:
        return self.inner.constraint_extremes(values, t, window)


class _MetricNLP:
    """A :class:`TranscribedProblem` extended by an epigraph variable and/or a bound row;
    everything else is the inner problem's, read with the inner part of ``w``."""

    def __init__(self, tp, spec):
        self._tp = tp
        self.transcription = spec
        w = tp.nlp["x"]
        n = int(w.numel())
        self._n = n
        f, g = tp.nlp["f"], tp.nlp["g"]
        g_rows, lbg, ubg = [g], list(tp.lbg), list(tp.ubg)
        x, w0, lbw, ubw = w, list(tp.w0), list(tp.lbw), list(tp.ubw)
        v0 = tp.evaluate(tp.w0)
        self.J_scale = tp.J_scale
        self.J0 = tp.J0
        self.bound_row = None
        if spec.epigraph is not None:
            keys = [k for k in tp.backoff_rows if k[1] == spec.epigraph]
            if not keys:
                raise ParameterError(f"no path constraint {spec.epigraph!r} in the problem")
            t = ca.MX.sym("epigraph")
            peak0 = max(v0.extremes[k][1] for k in keys)
            scale = abs(peak0) if peak0 != 0 else 1.0
            for k in keys:
                br = tp.backoff_rows[k]
                if br.kind != "g":
                    raise ParameterError(f"constraint {spec.epigraph!r} is a variable bound "
                                         "in this transcription; an epigraph needs rows")
                vals = g[br.rows.tolist()] * br.scale + br.offset
                g_rows.append((vals - t) / scale)
                lbg += [-np.inf] * len(br.rows)
                ubg += [0.0] * len(br.rows)
            x = ca.vertcat(w, t)
            w0.append(peak0)
            lbw.append(-np.inf)
            ubw.append(np.inf)
            f = t / scale
            self.J_scale = scale
        if spec.bound is not None:
            label, ub = spec.bound
            if label not in tp.part_names:
                raise ParameterError(f"the problem's objective has no component {label!r}; "
                                     f"components: {', '.join(tp.part_names)}")
            j = tp.part_names.index(label)
            parts = tp.eval_fn(w=w)["parts"]                      # n_parts x n_scenarios
            value = ca.dot(ca.DM(tp.scenario_weights), parts[j, :].T)
            p0 = float(tp.scenario_weights @ v0.parts[:, j])
            scale = abs(p0) if p0 != 0 else 1.0
            g_rows.append(value / scale)
            lbg.append(-np.inf)
            ubg.append(ub / scale)
            self.bound_row = (len(lbg) - 1, scale)
        self.nlp = {"x": x, "f": f, "g": ca.vertcat(*g_rows)}
        self.w0, self.lbw, self.ubw = (np.asarray(a, dtype=float) for a in (w0, lbw, ubw))
        self.lbg, self.ubg = np.asarray(lbg, dtype=float), np.asarray(ubg, dtype=float)
        self.hess_lag = None
        self.sizes = {**tp.sizes, "variables": int(x.numel()),
                      "constraints": int(self.nlp["g"].numel())}

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.__dict__["_tp"], name)

    def _inner(self, w):
        return np.asarray(w, dtype=float).ravel()[:self._n]

    def evaluate(self, w):
        return self._tp.evaluate(self._inner(w))

    def decode(self, w):
        return self._tp.decode(self._inner(w))

    def design_values(self, w):
        return self._tp.design_values(self._inner(w))

    def describe_iterate(self, w):
        return self._tp.describe_iterate(self._inner(w))

    def equilibrium_report(self, w, values, design):
        return self._tp.equilibrium_report(self._inner(w), values, design)

    def profile(self, w):
        return self._tp.profile(self._inner(w))

    def trajectory(self, w, block_index):
        return self._tp.trajectory(self._inner(w), block_index)

    def sample(self, name, w, block_index, grid):
        return self._tp.sample(name, self._inner(w), block_index, grid)


# ---- the front --------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, eq=False)
class ParetoPoint:
    """One point of a Pareto front.

    Attributes
    ----------
    index : int
        Position along the front (0: the first metric's optimum).
    level : float
        The bound on the second metric (NaN for point 0, the unconstrained optimum).
    values : dict
        ``{metric name: verified value}`` (NaN when the point failed).
    success : bool
        Solved, verified, and the second metric within its level.
    result : DesignResult or None
    error : str or None
        Why the point failed.
    wall_time : float
        Wall time of the point's solve (s).
    """

    index: int
    level: float
    values: dict
    success: bool
    result: DesignResult | None
    error: str | None
    wall_time: float

    @property
    def parameters(self) -> dict[str, float]:
        """The point's design ``{name: value}`` (empty when it failed)."""
        return dict(self.result.parameters) if self.result is not None else {}


@dataclasses.dataclass(frozen=True, eq=False)
class ParetoFront:
    """Outcome of :func:`pareto_front`.

    Attributes
    ----------
    metrics : (Metric, Metric)
        The minimized metric and the bounded one.
    points : tuple of ParetoPoint
        From the first metric's optimum (point 0) to the tightest level of the second.
    optima : dict
        ``{metric name: DesignResult}``: the two single-objective optima.
    mode : str
        ``'warm'`` (serial, each point from the previous one) or ``'dask'`` (cold).
    wall_time : float
        Wall time of the whole front, the two optima included (s).
    """

    metrics: tuple
    points: tuple
    optima: dict
    mode: str
    wall_time: float

    def values(self, name: str) -> np.ndarray:
        """The verified values of metric ``name`` along the front (numpy array)."""
        return np.array([p.values[name] for p in self.points])

    def is_monotone(self, rtol: float = 1e-6) -> bool:
        """Whether the successful points trade the metrics monotonically: along the front
        the first metric never decreases and the second never increases (within ``rtol``
        of each value)."""
        a, b = (np.array([p.values[m.name] for p in self.points if p.success])
                for m in self.metrics)
        return bool(np.all(np.diff(a) >= -rtol * np.abs(a[1:]))
                    and np.all(np.diff(b) <= rtol * np.abs(b[1:])))

    def to_pandas(self) -> pandas.DataFrame:
        """One row per point: ``point``, ``level``, both metrics, ``success``, ``status``,
        ``iterations``, ``wall_time``, ``error`` and the design variables."""
        import pandas as pd

        rows = []
        for p in self.points:
            r = p.result
            row = {"point": p.index, "level": p.level,
                   **{m.name: p.values[m.name] for m in self.metrics},
                   "success": p.success, "status": r.status if r is not None else "failed",
                   "iterations": r.iterations if r is not None else None,
                   "wall_time": p.wall_time, "error": p.error}
            row.update(p.parameters)
            rows.append(row)
        df = pd.DataFrame(rows)
        df.attrs["units"] = {m.name: m.unit for m in self.metrics}
        return df

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`to_pandas` to a CSV file (a ``# units:`` first line); returns the
        path."""
        from pathlib import Path

        path = Path(path)
        units = ", ".join(f"{m.name} [{m.unit}]" for m in self.metrics)
        with path.open("w") as fh:
            fh.write(f"# units: {units}\n")
            self.to_pandas().to_csv(fh, index=False)
        return path

    def to_xarray(self) -> xarray.Dataset:
        """The front as an ``xarray.Dataset`` over ``point`` (needs the ``studies`` extra:
        xarray)."""
        try:
            import xarray as xr
        except ImportError:
            from ..studies.exceptions import StudyDependencyError

            raise StudyDependencyError("ParetoFront.to_xarray needs xarray; install the "
                                       "studies extra: pip install 'passenger-ocp[studies]'") \
                from None
        df = self.to_pandas()
        ds = xr.Dataset({c: ("point", df[c].to_numpy()) for c in df.columns
                         if c not in ("point", "error", "status")},
                        coords={"point": df["point"].to_numpy()})
        ds["status"] = ("point", df["status"].astype(str).to_numpy())
        ds["error"] = ("point", df["error"].fillna("").astype(str).to_numpy())
        for m in self.metrics:
            ds[m.name].attrs.update(units=m.unit, long_name=m.description or m.name)
        ds["level"].attrs["units"] = self.metrics[1].unit
        ds.attrs.update(minimized=self.metrics[0].name, bounded=self.metrics[1].name,
                        mode=self.mode)
        return ds

    def to_netcdf(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`to_xarray` to a NetCDF file; returns the path."""
        from pathlib import Path

        path = Path(path)
        self.to_xarray().to_netcdf(path, engine="h5netcdf")
        return path

    def plot(self, ax: matplotlib.axes.Axes | None = None) -> matplotlib.axes.Axes:
        """Plot the front (second metric against the first, failed points left out, the
        two single-objective optima marked); returns the axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(6, 4.5))
        a, b = self.metrics
        ok = [p for p in self.points if p.success]
        ax.plot([p.values[a.name] for p in ok], [p.values[b.name] for p in ok], "o-",
                label="front (verified)")
        for name, mk in ((a.name, "s"), (b.name, "^")):
            r = self.optima.get(name)
            if r is not None and r.success:
                ax.plot(metric_value(r, a), metric_value(r, b), mk, ms=10, mfc="none",
                        label=f"{name} optimum")
        ax.set_xlabel(f"{a.name} [{a.unit}]")
        ax.set_ylabel(f"{b.name} [{b.unit}]")
        ax.grid(True, alpha=0.3)
        ax.legend()
        return ax

    def summary(self) -> str:
        """A human-readable table of the front."""
        a, b = self.metrics
        lines = [f"Pareto front: minimize {a.name} [{a.unit}] with {b.name} [{b.unit}] "
                 f"bounded, {len(self.points)} points ({self.mode}), {self.wall_time:.1f} s"]
        for p in self.points:
            lv = "-" if math.isnan(p.level) else f"{p.level:.6g}"
            if p.success:
                lines.append(f"  {p.index}: level {lv}: {a.name} {p.values[a.name]:.6g}, "
                             f"{b.name} {p.values[b.name]:.6g} ({p.wall_time:.1f} s)")
            else:
                lines.append(f"  {p.index}: level {lv}: FAILED ({p.error})")
        return "\n".join(lines)


def _objective_for(problem, a, b):
    """``problem``'s objective extended so that every objective metric is a component."""
    obj = problem.objective
    have = [o for _, o in (obj.terms if isinstance(obj, WeightedSum) else ((1.0, obj),))]
    terms = list(obj.terms) if isinstance(obj, WeightedSum) else [(1.0, obj)]
    for m in (a, b):
        if m.kind == "objective" and m.objective not in have:
            terms.append((0.0, m.objective))          # computed and verified, not weighted
            have.append(m.objective)
    return WeightedSum(tuple(terms)) if len(terms) > 1 else obj


def _with_level(problem, m, level):
    cons = tuple(dataclasses.replace(c, upper=float(level)) if c.name == m.constraint else c
                 for c in problem.constraints)
    return dataclasses.replace(problem, constraints=cons)


def _point(k, level, a, b, kind, out, tol):
    if kind != "ok":
        return ParetoPoint(k, level, {a.name: math.nan, b.name: math.nan}, False, None,
                           out["error"], float(out["wall_time"]))
    vals = {m.name: metric_value(out, m) for m in (a, b)}
    err = None
    if not out.success:
        bad = [f"{c.name} ({c.scenario}) margin {c.margin:.3g}" for c in out.constraints
               if not c.satisfied]
        err = "verification failed" + (f": {', '.join(bad)}" if bad else "")
    elif not math.isnan(level) and vals[b.name] > level + tol * abs(level):
        err = f"verified {b.name} {vals[b.name]:.6g} exceeds its level {level:.6g}"
    return ParetoPoint(k, level, vals, err is None, out, err,
                       float(out.timings.get("total", math.nan)))


def pareto_front(problem: DesignProblem, first: Metric | str, second: Metric | str, *,
                 points: int = 8, transcription: Transcription | str = "auto",
                 options: IpoptOptions | None = None,
                 scheduler: str | distributed.Client | None = None, n_workers: int | None = None,
                 warm: bool = True, epsilon_slack: float = 1e-3, level_rtol: float = 1e-4,
                 peak_options: IpoptOptions | None = None, backoff_rounds: int = 3
                 ) -> ParetoFront:
    """The Pareto front of two metrics by the epsilon-constraint method (module docstring).

    Parameters
    ----------
    problem : DesignProblem
        Variables, scenarios and constraints; a peak metric must be one of its path
        constraints (with an upper bound, which stays the limit of the first optimum).
    first, second : Metric or str
        The minimized metric and the bounded one (names of :data:`FRONT_METRICS`, e.g.
        ``'index'``, ``'seat_travel'``, or of the problem's path constraints, e.g.
        ``'susp_travel_f'``: :func:`metric`).
    points : int, keyword-only
        Points on the front, both ends included (>= 2; default 8).
    transcription, options : keyword-only
        As in :func:`solve` (default ``'auto'``, ``IpoptOptions()``).
    scheduler, n_workers : keyword-only
        Solve on a Dask cluster (:func:`~passenger_ocp.ocp.multistart.solve_many`): the
        two optima side by side, then every other point, each from the problem's initial
        design. Default: serially.
    warm : bool, keyword-only
        Serially, build the sweep's NLP once and start each point warm from the previous
        point's solution and multipliers (default True); False solves every point cold
        from the problem's initial design (one transcription each).
    epsilon_slack : float, keyword-only
        The tightest level is ``B(B*) + epsilon_slack * |B(B*)|`` (default 1e-3).
    level_rtol : float, keyword-only
        A point whose verified second metric exceeds its level by more than this
        relative amount fails (default 1e-4).
    peak_options : IpoptOptions, optional, keyword-only
        IPOPT's options for minimizing a peak metric (the epigraph NLP). Default:
        ``options`` with ``tol`` at least 1e-4 and ``acceptable_tol`` at least 1e-3: the
        active row of the epigraph changes from iteration to iteration, the L-BFGS
        curvature pairs are rejected and IPOPT's steps shrink to steepest descent, so the
        default tolerances are out of reach in 200 iterations (``docs/design_studies.md``).
    backoff_rounds : int, keyword-only
        Passed to :func:`solve`.

    Returns
    -------
    ParetoFront

    Raises
    ------
    ParameterError
        Unknown metrics, the same metric twice, a peak metric that is not a constraint of
        the problem, bad options.
    SolverError
        A single-objective optimum could not be found (the front needs both ends).

    Example
    -------
    >>> front = pareto_front(seat_problem(), "index", "seat_travel", points=8)  # doctest: +SKIP
    """
    if not isinstance(problem, DesignProblem):
        raise ParameterError(f"problem must be a DesignProblem, got {type(problem).__name__}")
    a, b = metric(first, problem), metric(second, problem)
    if a.name == b.name:
        raise ParameterError(f"a Pareto front needs two different metrics, got {a.name!r} "
                             "twice")
    for m in (a, b):
        _check_metric_on(problem, m)
    points = int_at_least("points", points, 2)
    flag("warm", warm)
    epsilon_slack = number("epsilon_slack", epsilon_slack, nonneg=True)
    level_rtol = number("level_rtol", level_rtol, nonneg=True)
    options = IpoptOptions() if options is None else options
    if not isinstance(options, IpoptOptions):
        raise ParameterError(f"options must be IpoptOptions, got {type(options).__name__}")
    if peak_options is None:
        peak_options = dataclasses.replace(options, tol=max(options.tol, 1e-4),
                                           acceptable_tol=max(options.acceptable_tol, 1e-3))
    if not isinstance(peak_options, IpoptOptions):
        raise ParameterError(f"peak_options must be IpoptOptions, got "
                             f"{type(peak_options).__name__}")
    tic = time.perf_counter()
    pb = dataclasses.replace(problem, objective=_objective_for(problem, a, b))
    tr = choose_transcription(pb) if isinstance(transcription, str) and \
        transcription == "auto" else transcription
    if not isinstance(tr, Transcription):
        raise ParameterError(f"transcription must be a Transcription or 'auto', got {tr!r}")

    def minimizing(m, level_of=None, level=None):
        """(problem, transcription) minimizing metric m, optionally with metric level_of
        bounded by level."""
        p, spec = pb, {}
        if m.kind == "peak":
            spec["epigraph"] = m.constraint
        elif m.objective != pb.objective:
            terms = [(1.0 if o == m.objective else 0.0, o) for _, o in pb.objective.terms]
            p = dataclasses.replace(p, objective=WeightedSum(tuple(terms)))
        if level_of is not None:
            if level_of.kind == "peak":
                p = _with_level(p, level_of, level)
            else:
                spec["bound"] = (_part_label(p, level_of), level)
        return p, (MetricTranscription(tr, **spec) if spec else tr)

    kw = {"backoff_rounds": backoff_rounds}
    end_opts = [peak_options if m.kind == "peak" else options for m in (a, b)]
    first_opts = end_opts[0]
    sweep = None
    if scheduler is None and warm:
        p_a = minimizing(a)[0]
        sweep = _Sweep(p_a, a, b, tr, first_opts, backoff_rounds)
        recs = [sweep.solve(None)] + _solve_pairs([minimizing(b)], options=end_opts[1], **kw)
    else:
        recs = _solve_pairs([minimizing(a), minimizing(b)], options=end_opts,
                            scheduler=scheduler, n_workers=n_workers, **kw)
    optima = {}
    for m, (kind, out) in zip((a, b), recs):
        if kind != "ok" or not out.success:
            why = out["error"] if kind != "ok" else "its optimum did not verify"
            raise SolverError(f"the single-objective optimum of {m.name!r} was not found: "
                              f"{why}", status=out["status"] if kind != "ok" else out.status,
                              stats={})
        optima[m.name] = out
    b_hi, b_lo = metric_value(optima[a.name], b), metric_value(optima[b.name], b)
    levels = np.linspace(b_hi, b_lo + epsilon_slack * abs(b_lo), points)[1:]
    pts = [_point(0, math.nan, a, b, *recs[0], level_rtol)]
    if sweep is not None:
        for k, lv in enumerate(levels, start=1):
            kind, out = sweep.solve(float(lv))
            if kind != "ok" or not out.success:
                # the warm start got lost (near B*, the feasible set is small): once more,
                # cold from B*'s design, which meets every level
                p, t = minimizing(a, b, lv)
                retry = _solve_pairs([(with_initial(p, optima[b.name].parameters), t)],
                                     options=first_opts, **kw)[0]
                if retry[0] == "ok" and retry[1].success:
                    kind, out = retry
            pts.append(_point(k, float(lv), a, b, kind, out, level_rtol))
        mode = "warm"
    elif scheduler is None:
        for k, lv in enumerate(levels, start=1):
            kind, out = _solve_pairs([minimizing(a, b, lv)], options=first_opts, **kw)[0]
            pts.append(_point(k, float(lv), a, b, kind, out, level_rtol))
        mode = "cold"
    else:
        pairs = [minimizing(a, b, lv) for lv in levels]
        recs = _solve_pairs(pairs, options=first_opts, scheduler=scheduler,
                            n_workers=n_workers, **kw)
        pts += [_point(k, float(lv), a, b, kind, out, level_rtol)
                for k, (lv, (kind, out)) in enumerate(zip(levels, recs), start=1)]
        mode = "dask"
    return ParetoFront((a, b), tuple(pts), optima, mode, time.perf_counter() - tic)


class _WarmFirst:
    """A SolverSetup whose first round starts warm from ``start`` (a RoundOutcome)."""

    def __init__(self, setup, start):
        self.setup, self.start = setup, start

    def run(self, round_, x0, bounds, start=None):
        if round_ == 0 and self.start is not None:
            start = self.start
        return self.setup.run(round_, x0, bounds, start)


class _Sweep:
    """One NLP for every point of the front: built once for the first metric with the
    second bounded (a peak metric through its path constraint, an objective metric
    through a bound row, infinite for the first point); each level changes the bound and
    IPOPT starts warm from the previous point's solution and multipliers."""

    def __init__(self, problem, a, b, transcription, options, backoff_rounds):
        from .solve import SolverSetup

        self.a, self.b, self.problem = a, b, problem
        self.backoff_rounds = backoff_rounds
        spec = {}
        if a.kind == "peak":
            spec["epigraph"] = a.constraint
        if b.kind == "objective":
            spec["bound"] = (_part_label(problem, b), math.inf)
        tr = MetricTranscription(transcription, **spec) if spec else transcription
        tic = time.perf_counter()
        self.tp = tr.build(problem)
        self.build_time = time.perf_counter() - tic
        self.setup = SolverSetup(self.tp, tr.solver_options(options), None)
        self.inner = self.tp._tp if isinstance(self.tp, _MetricNLP) else self.tp
        self.ubg0 = np.array(self.tp.ubg, dtype=float)
        self.rows0 = dict(self.inner.backoff_rows)
        self.last = None

    def _set_level(self, level):
        tp, inner, b = self.tp, self.inner, self.b
        ubg = self.ubg0.copy()
        rows = dict(self.rows0)
        pb = self.problem
        if level is not None and b.kind == "peak":
            pb = _with_level(pb, b, level)
            for key, br in self.rows0.items():
                if key[1] == b.constraint:
                    ubg[br.rows] = (level - br.offset) / br.scale
                    rows[key] = dataclasses.replace(br, upper=float(level))
        elif level is not None:
            k, scale = tp.bound_row
            ubg[k] = level / scale
        if self.last is not None:
            pb = with_initial(pb, self.last.design)
        inner.problem = pb
        inner.backoff_rows = rows
        tp.ubg = ubg
        if tp is not inner:
            inner.ubg = ubg[:inner.ubg.size]
        if self.last is not None:
            tp.w0 = np.clip(self.last.w, tp.lbw, tp.ubw)
            if tp is not inner:
                inner.w0 = tp.w0[:inner.w0.size]
            tp.J0 = tp.evaluate(tp.w0).objective
            inner.J0 = tp.J0

    def solve(self, level=None):
        """``('ok', DesignResult)`` or ``('failed', dict)`` at ``level`` (None: unbounded)."""
        from .solve import assemble, backoff_loop

        self._set_level(level)
        setup = self.setup
        t_setup, t_solve = setup.setup_time, setup.solve_time
        tic = time.perf_counter()
        try:
            final, rounds, initial, t_verify = backoff_loop(
                self.tp, _WarmFirst(setup, self.last), verify=True,
                backoff_rounds=self.backoff_rounds, warm=True)
        except SolverError as err:
            last = err.last_iterate if isinstance(err.last_iterate, dict) else {}
            return "failed", {"error": f"{type(err).__name__}: {err}", "status": err.status,
                              "iterations": (err.stats or {}).get("iterations"),
                              "last_parameters": last.get("parameters"),
                              "wall_time": time.perf_counter() - tic}
        timings = {"build": self.build_time if self.last is None else 0.0,
                   "solver_setup": setup.setup_time - t_setup,
                   "solve": setup.solve_time - t_solve, "verify": t_verify}
        res = assemble(self.tp, final, rounds, initial, verify=True, timings=timings)
        timings["total"] = time.perf_counter() - tic + timings["build"]
        if res.success:
            self.last = final
        return "ok", res


def _solve_pairs(pairs, *, options, backoff_rounds, scheduler=None, n_workers=None):
    """solve_many over (problem, transcription) pairs; ``options`` one or one per pair."""
    return solve_many([p for p, _ in pairs], [t for _, t in pairs], options,
                      scheduler=scheduler, n_workers=n_workers, backoff_rounds=backoff_rounds)
