"""Declarations of a design problem: decision variables, constraints, the problem itself.

Nothing here knows how the problem is transcribed or solved (see
:mod:`passenger_ocp.ocp.transcription` and :func:`passenger_ocp.ocp.solve`). Scenarios
are in :mod:`.scenarios`, objectives in :mod:`.objectives`. Every definition is a frozen
dataclass and is validated when it is created; the cross-checks that need the plant
(parameter names, signal names, input widths, the objective's signals) run in
:class:`DesignProblem`, i.e. before anything is solved.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputShapeError, ParameterError, SignalError
from ._checks import real
from .objectives import ComfortObjective, Objective, WeightedSum
from .plants import AugmentedPlant, Plant
from .result import ConstraintReport, ConstraintReports, DesignVerification, ScenarioVerification
from .scenarios import Scenario

if TYPE_CHECKING:
    import casadi as ca

    from .result import DesignResult
    from .transcription import OptimizerValues

__all__ = ["DesignVariable", "PathConstraint", "MetricConstraint", "DesignProblem"]


@dataclasses.dataclass(frozen=True)
class DesignVariable:
    """A plant parameter that the optimizer may change.

    Parameters
    ----------
    name : str
        Parameter name (one of the plant's ``p_names``; checked by :class:`DesignProblem`).
    lower, upper : float
        Bounds in the parameter's own unit (e.g. N/m, N s/m, kg, rad); finite,
        ``lower < upper``.
    initial : float, optional
        Starting value (default: the plant's nominal value, which must then lie within
        the bounds).
    scale : {'auto', 'log', 'linear'}
        How the optimizer sees the variable. ``'log'`` optimizes ``log(value)`` (stiffness
        and damping act multiplicatively; needs ``lower > 0``); ``'linear'`` optimizes
        ``value / s`` with ``s = max(|lower|, |upper|)``. ``'auto'`` (default) is ``'log'``
        when ``lower > 0``, else ``'linear'``.

    Raises
    ------
    ParameterError
        Non-finite or inconsistent bounds, an initial value outside them, or a log scale
        with ``lower <= 0``.
    """

    name: str
    lower: float
    upper: float
    initial: float | None = None
    scale: str = "auto"

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"design variable name must be a non-empty str, got {self.name!r}")
        lo = real(f"lower bound of {self.name!r}", self.lower)
        hi = real(f"upper bound of {self.name!r}", self.upper)
        if not lo < hi:
            raise ParameterError(f"design variable {self.name!r}: lower bound {lo:g} must be "
                                 f"below the upper bound {hi:g}")
        init = real(f"initial value of {self.name!r}", self.initial, allow_none=True)
        if init is not None and not lo <= init <= hi:
            raise ParameterError(f"design variable {self.name!r}: initial value {init:g} lies "
                                 f"outside its bounds [{lo:g}, {hi:g}]")
        if self.scale not in ("auto", "log", "linear"):
            raise ParameterError(f"design variable {self.name!r}: scale must be 'auto', 'log' "
                                 f"or 'linear', got {self.scale!r}")
        if self.scale == "log" and lo <= 0:
            raise ParameterError(f"design variable {self.name!r}: a log scale needs a lower "
                                 f"bound > 0, got {lo:g}")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        object.__setattr__(self, "initial", init)

    @property
    def is_log(self) -> bool:
        """True when the optimizer works on ``log(value)``."""
        return self.scale == "log" or (self.scale == "auto" and self.lower > 0)

    def to_scaled(self, value: float) -> float:
        """Parameter value -> optimizer variable."""
        if self.is_log:
            return math.log(value)
        return value / max(abs(self.lower), abs(self.upper))

    def scaled_bounds(self) -> tuple[float, float]:
        """Bounds of the optimizer variable."""
        return self.to_scaled(self.lower), self.to_scaled(self.upper)

    def from_scaled(self, s: float | ca.SX | ca.MX) -> float | ca.SX | ca.MX:
        """Optimizer variable -> parameter value (numeric or CasADi)."""
        if self.is_log:
            import casadi as ca

            return ca.exp(s) if not isinstance(s, (int, float, np.floating)) else math.exp(s)
        return s * max(abs(self.lower), abs(self.upper))


def _variables(variables):
    if isinstance(variables, Mapping):
        out = []
        for name, spec in variables.items():
            if isinstance(spec, DesignVariable):
                out.append(spec)
                continue
            if isinstance(spec, Mapping):
                out.append(DesignVariable(name, **spec))
                continue
            try:
                spec = tuple(spec)
            except TypeError:
                raise ParameterError(f"design variable {name!r}: give (lower, upper) or "
                                     f"(lower, upper, initial), got {spec!r}") from None
            if len(spec) not in (2, 3):
                raise ParameterError(f"design variable {name!r}: give (lower, upper) or "
                                     f"(lower, upper, initial), got {spec!r}")
            out.append(DesignVariable(name, *spec))
        return tuple(out)
    if isinstance(variables, DesignVariable):
        return (variables,)
    if isinstance(variables, (str, bytes)) or not isinstance(variables, Sequence):
        raise ParameterError("variables must be a mapping {name: (lower, upper[, initial])} or "
                             f"a sequence of DesignVariable, got {type(variables).__name__}")
    for v in variables:
        if not isinstance(v, DesignVariable):
            raise ParameterError(f"variables must be DesignVariable objects, got {v!r}")
    return tuple(variables)


@dataclasses.dataclass(frozen=True)
class PathConstraint:
    """Bounds on a plant signal at every time point of every scenario.

    Parameters
    ----------
    signal : str
        Plant signal (state or output name), e.g. ``'cushion_q'`` (cushion compression,
        i.e. seat travel including the static sag, m).
    lower, upper : float, optional
        Bounds (at least one).
    relative : bool
        Bound the deviation from the static-equilibrium value instead of the value.
    name : str, optional
        Label (default derived from the signal).

    Notes
    -----
    A transcription enforces the bounds on its grid (multiple shooting: every integrator
    substep; collocation: every collocation point); the verifying re-simulation reports
    the true extreme values and margins on the scenario's sample grid.
    """

    signal: str
    lower: float | None = None
    upper: float | None = None
    _: dataclasses.KW_ONLY
    relative: bool = False
    name: str | None = None

    def __post_init__(self):
        if not isinstance(self.signal, str) or not self.signal:
            raise SignalError(f"constraint signal must be a name, got {self.signal!r}")
        lo = real(f"lower bound on {self.signal!r}", self.lower, allow_none=True)
        hi = real(f"upper bound on {self.signal!r}", self.upper, allow_none=True)
        if lo is None and hi is None:
            raise ParameterError(f"constraint on {self.signal!r} needs a lower or an upper bound")
        if lo is not None and hi is not None and lo > hi:
            raise ParameterError(f"constraint on {self.signal!r}: lower bound {lo:g} is above "
                                 f"the upper bound {hi:g}")
        if not isinstance(self.relative, bool):
            raise ParameterError(f"relative must be True or False, got {self.relative!r}")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        if self.name is None:
            object.__setattr__(self, "name", self.signal + ("_dev" if self.relative else ""))


@dataclasses.dataclass(frozen=True)
class MetricConstraint:
    """Bounds on an objective's value in every scenario: an integral constraint such as
    ``a_w <= 0.4 m/s^2`` (:class:`~passenger_ocp.ocp.metrics.WeightedAcceleration`) or
    ``VDV <= 1.5 m/s^1.75``.

    Parameters
    ----------
    metric : Objective
        Any objective except a weighted sum (e.g. ``WeightedAcceleration()``); its value
        per scenario is bounded.
    lower, upper : float, optional
        Bounds in the metric's unit (at least one).
    name : str, optional, keyword-only
        Label (default ``'<metric name>_limit'``).

    Notes
    -----
    The problem evaluates a constrained metric as a zero-weight term of its objective
    (:attr:`DesignProblem.nlp_objective`): the transcriptions constrain that term's value
    (one NLP row per scenario), verification evaluates it on the re-simulated run with
    the metric's own sampled implementation, and ``result.terms`` / ``result.constraints``
    report both.

    Raises
    ------
    ParameterError
        Not an objective, a weighted sum, no bound, ``lower > upper``.

    Example
    -------
    >>> from passenger_ocp.ocp import WeightedAcceleration
    >>> MetricConstraint(WeightedAcceleration(), upper=0.4).name
    'aw_limit'
    """

    metric: Objective
    lower: float | None = None
    upper: float | None = None
    _: dataclasses.KW_ONLY
    name: str | None = None

    def __post_init__(self):
        if not isinstance(self.metric, Objective) or isinstance(self.metric, WeightedSum):
            raise ParameterError(f"a MetricConstraint bounds one objective (not a weighted "
                                 f"sum), got {self.metric!r}")
        lo = real(f"lower bound on {self.metric.name!r}", self.lower, allow_none=True)
        hi = real(f"upper bound on {self.metric.name!r}", self.upper, allow_none=True)
        if lo is None and hi is None:
            raise ParameterError(f"constraint on {self.metric.name!r} needs a lower or an "
                                 "upper bound")
        if lo is not None and hi is not None and lo > hi:
            raise ParameterError(f"constraint on {self.metric.name!r}: lower bound {lo:g} is "
                                 f"above the upper bound {hi:g}")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)
        if self.name is None:
            object.__setattr__(self, "name", f"{self.metric.name}_limit")

    @property
    def scale(self) -> float:
        """Scale of the NLP row (the largest bound's magnitude, or 1)."""
        return max(abs(b) for b in (self.lower, self.upper) if b is not None) or 1.0


@dataclasses.dataclass(frozen=True, eq=False)
class DesignProblem:
    """A parameter-design optimal-control problem.

    Parameters
    ----------
    plant : Plant
        The dynamic system (e.g. :class:`passenger_ocp.ocp.PassengerPlant`).
    variables : mapping or sequence of DesignVariable
        Decision variables: ``{name: (lower, upper)}`` or ``{name: (lower, upper,
        initial)}`` or :class:`DesignVariable` objects. Names are the plant's
        parameter names.
    scenarios : Scenario or sequence of Scenario
        One or more manoeuvres; the objective is the weighted sum over them.
    objective : Objective
        What is minimized in every scenario (:mod:`passenger_ocp.ocp.objectives`);
        default :class:`ComfortObjective` (plants with a passenger only).
    constraints : sequence of PathConstraint or MetricConstraint
        Path constraints and metric (integral) constraints, applied in every scenario;
        the problem keeps them apart in :attr:`constraints` (path) and
        :attr:`metric_constraints`.

    Raises
    ------
    ParameterError
        Unknown parameter names (the message lists the valid ones), repeated names,
        bounds violating the parameter's physical range, no variables.
    InputShapeError
        No scenario, or a scenario whose input width differs from the plant's.
    SignalError
        Unknown signal in the objective or a constraint.
    """

    plant: object
    variables: tuple
    scenarios: tuple
    objective: object = None
    constraints: tuple = ()
    metric_constraints: tuple = dataclasses.field(default=(), init=False)

    def __post_init__(self):
        if not isinstance(self.plant, Plant):
            raise ParameterError(f"plant must be a passenger_ocp.ocp Plant, got "
                                 f"{type(self.plant).__name__}")
        plant = self.plant
        variables = _variables(self.variables)
        if not variables:
            raise ParameterError("a design problem needs at least one design variable")
        seen = set()
        resolved = []
        for v in variables:
            canon = plant.resolve_parameter(v.name)
            if canon in seen:
                raise ParameterError(f"design variable {v.name!r} is given twice")
            seen.add(canon)
            nominal = float(plant.p_nominal[plant.p_names.index(canon)])
            kind = plant.parameter_kind(canon)
            if kind == "pos" and v.lower <= 0:
                raise ParameterError(f"design variable {v.name!r} must stay > 0; lower bound "
                                     f"{v.lower:g} is infeasible")
            if kind == "nonneg" and v.lower < 0:
                raise ParameterError(f"design variable {v.name!r} must stay >= 0; lower bound "
                                     f"{v.lower:g} is infeasible")
            init = v.initial if v.initial is not None else nominal
            if not v.lower <= init <= v.upper:
                raise ParameterError(f"design variable {v.name!r}: the nominal value {init:g} "
                                     f"lies outside the bounds [{v.lower:g}, {v.upper:g}]; give "
                                     f"an initial value")
            resolved.append(dataclasses.replace(v, name=canon, initial=init))
        object.__setattr__(self, "variables", tuple(resolved))

        scen = self.scenarios
        if isinstance(scen, Scenario):
            scen = (scen,)
        if scen is None or isinstance(scen, (str, bytes)) or not isinstance(scen, Sequence):
            raise InputShapeError("scenarios must be a Scenario or a sequence of Scenario")
        scen = tuple(scen)
        if not scen:
            raise InputShapeError("a design problem needs at least one scenario (got none)")
        names = set()
        for s in scen:
            if not isinstance(s, Scenario):
                raise InputShapeError(f"scenarios must be Scenario objects, got {s!r}")
            if s.name in names:
                raise InputShapeError(f"scenario name {s.name!r} is used twice")
            names.add(s.name)
            if s.u.shape[1] != plant.nu:
                raise InputShapeError(f"scenario {s.name!r} has {s.u.shape[1]} inputs, the plant "
                                      f"takes {plant.nu}: {', '.join(plant.input_names)}")
        object.__setattr__(self, "scenarios", scen)

        obj = self.objective
        if obj is None:
            obj = ComfortObjective()
        if not isinstance(obj, Objective):
            raise ParameterError(f"objective must be an Objective (ComfortObjective, "
                                 f"QuadraticObjective, a weighted sum of them, ...), got "
                                 f"{type(obj).__name__}")
        obj.check(plant)
        object.__setattr__(self, "objective", obj)

        cons = self.constraints
        if isinstance(cons, PathConstraint):
            cons = (cons,)
        cons = tuple(cons or ())
        metric_cons = tuple(c for c in cons if isinstance(c, MetricConstraint))
        cons = tuple(c for c in cons if not isinstance(c, MetricConstraint))
        cnames = set()
        for c in metric_cons:
            c.metric.check(plant)
            if c.name in cnames:
                raise ParameterError(f"constraint name {c.name!r} is used twice")
            cnames.add(c.name)
        object.__setattr__(self, "metric_constraints", metric_cons)
        for c in cons:
            if not isinstance(c, PathConstraint):
                raise ParameterError(f"constraints must be PathConstraint or MetricConstraint "
                                     f"objects, got {c!r}")
            plant.resolve_signal(c.signal)
            if c.name in cnames:
                raise ParameterError(f"constraint name {c.name!r} is used twice")
            cnames.add(c.name)
        object.__setattr__(self, "constraints", cons)

    @functools.cached_property
    def nlp_plant(self) -> Plant:
        """The plant the transcriptions transcribe: :attr:`plant` itself, or an
        :class:`~passenger_ocp.ocp.plants.AugmentedPlant` with the signal filters that the
        objective declares (:meth:`Objective.signal_filters`, e.g. the ISO weightings of
        :class:`~passenger_ocp.ocp.metrics.WeightedAcceleration`) appended to its state.
        Verification always simulates :attr:`plant`."""
        filters = self.nlp_objective.signal_filters(self.plant)
        return AugmentedPlant(self.plant, filters) if filters else self.plant

    @functools.cached_property
    def nlp_objective(self) -> Objective:
        """What the transcriptions and the verification evaluate: :attr:`objective`, plus
        every metric constraint's metric as a zero-weight term (same value; the
        constrained metrics become named parts of the result)."""
        if not self.metric_constraints:
            return self.objective
        base = tuple(self.objective.terms) if isinstance(self.objective, WeightedSum) \
            else ((1.0, self.objective),)
        return WeightedSum(base + tuple((0.0, c.metric) for c in self.metric_constraints))

    @functools.cached_property
    def metric_constraint_parts(self) -> list[tuple[MetricConstraint, int]]:
        """``[(MetricConstraint, index of its part among the objective's parts)]``."""
        if not self.metric_constraints:
            return []
        n = len(self.nlp_objective.terms) - len(self.metric_constraints)
        return [(c, n + i) for i, c in enumerate(self.metric_constraints)]

    @property
    def variable_names(self) -> tuple[str, ...]:
        """Names of the design variables (the plant's canonical names)."""
        return tuple(v.name for v in self.variables)

    def initial_parameters(self) -> np.ndarray:
        """The plant's parameter vector with the design variables at their initial values."""
        p = np.array(self.plant.p_nominal, dtype=float)
        for v in self.variables:
            p[self.plant.p_names.index(v.name)] = v.initial
        return p

    def parameters_with(self, values: Mapping[str, float] | ArrayLike) -> np.ndarray:
        """The plant's parameter vector with the design variables set from ``values``
        (mapping name -> value or a sequence in the order of :attr:`variables`)."""
        p = self.initial_parameters()
        if isinstance(values, Mapping):
            for k, val in values.items():
                p[self.plant.p_names.index(self.plant.resolve_parameter(k))] = float(val)
        else:
            vals = np.asarray(values, dtype=float).ravel()
            if vals.size != len(self.variables):
                raise InputShapeError(f"expected {len(self.variables)} values, got {vals.size}")
            for v, val in zip(self.variables, vals):
                p[self.plant.p_names.index(v.name)] = val
        return p

    # ---- verification ----------------------------------------------------------------------
    def verify(self, design: Mapping[str, float] | ArrayLike | None = None, *,
               exact: bool = True, label: str = "") -> DesignVerification:
        """Exact simulation of a design on every scenario.

        Parameters
        ----------
        design : mapping or sequence, optional
            Design-variable values, by name or in the order of :attr:`variables`
            (default the initial design).
        exact : bool, keyword-only
            Exact plant model (default) or the NLP's smooth one.
        label : str, keyword-only

        Returns
        -------
        DesignVerification
            ``{scenario: ScenarioVerification}`` with ``total`` = the weighted sum of the
            scenarios' objectives.
        """
        p = self.initial_parameters() if design is None else self.parameters_with(design)
        values = {v.name: float(p[self.plant.p_names.index(v.name)]) for v in self.variables}
        plant = self.plant
        x_eq = plant.equilibrium_state(p)
        runs, total = {}, 0.0
        for sc in self.scenarios:
            tic = time.perf_counter()
            res = plant.simulate(sc, p, exact=exact)
            ov = self.nlp_objective.evaluate(plant, res, p, x_eq, sc.window)
            runs[sc.name] = ScenarioVerification(
                sc.name, ov.value, ov.breakdown, res, x_eq,
                list(res.warnings), time.perf_counter() - tic,
                dict(ov.parts))
            total += sc.weight * ov.value
        return DesignVerification(runs, design=values, total=total, label=label)

    def constraint_reports(self, initial: DesignVerification, optimal: DesignVerification,
                           optimizer: OptimizerValues,
                           rule: Callable[[np.ndarray, np.ndarray, tuple[float, float] | None],
                                          tuple[float, float]]) -> ConstraintReports:
        """Every path constraint in every scenario, optimizer against verification.

        Parameters
        ----------
        initial, optimal : DesignVerification
            Verified runs of the initial and the optimized design.
        optimizer : OptimizerValues
            The NLP's values at the optimum (extremes on its grid, equilibrium).
        rule : callable
            ``rule(values, t, window) -> (low, high)``: the transcription's verification
            rule (:meth:`Transcription.constraint_extremes`).

        Returns
        -------
        ConstraintReports
        """
        p1, p0 = self.parameters_with(optimal.design), self.parameters_with(initial.design)
        reports = []
        for sc in self.scenarios:
            r1, r0 = optimal[sc.name], initial[sc.name]
            for c in self.constraints:
                sig = self.plant.resolve_signal(c.signal)
                v1 = np.asarray(r1.result[sig], dtype=float)
                v0 = np.asarray(r0.result[sig], dtype=float)
                cmin, cmax = optimizer.extremes[(sc.name, c.name)]
                if c.relative:
                    v1 = v1 - self.equilibrium_signal(sig, r1.x_eq, p1)
                    v0 = v0 - self.equilibrium_signal(sig, r0.x_eq, p0)
                    ref = self.equilibrium_signal(sig, optimizer.x_eq, p1)
                    cmax, cmin = cmax - ref, cmin - ref
                t1 = np.asarray(r1.result.t)
                lo1, hi1 = rule(v1, t1, sc.window)
                lo0, hi0 = rule(v0, t1, sc.window)
                margins = []
                if c.upper is not None:
                    margins.append(c.upper - hi1)
                if c.lower is not None:
                    margins.append(lo1 - c.lower)
                margin = min(margins)
                tol = max(1e-6 * max(abs(b) for b in (c.lower, c.upper) if b is not None), 1e-12)
                reports.append(ConstraintReport(
                    c.name, sc.name, sig, c.lower, c.upper, cmin, cmax, lo1, hi1, lo0, hi0,
                    float(margin), bool(margin >= -tol), tol))
        labels = self.nlp_objective.labels() if isinstance(self.nlp_objective, WeightedSum) \
            else [self.nlp_objective.name]
        for k, sc in enumerate(self.scenarios):
            for c, j in self.metric_constraint_parts:
                label = labels[j]
                v1 = float(optimal[sc.name].parts[label])
                v0 = float(initial[sc.name].parts[label])
                vo = float(optimizer.parts[k, j])
                margins = ([c.upper - v1] if c.upper is not None else []) + \
                    ([v1 - c.lower] if c.lower is not None else [])
                margin = min(margins)
                tol = 1e-6 * c.scale
                reports.append(ConstraintReport(
                    c.name, sc.name, label, c.lower, c.upper, vo, vo, v1, v1, v0, v0,
                    float(margin), bool(margin >= -tol), tol))
        return ConstraintReports(reports)

    def equilibrium_signal(self, signal: str, x_eq: ArrayLike, p: ArrayLike) -> float:
        """The value of plant signal ``signal`` in the equilibrium ``x_eq`` of design ``p``."""
        plant = self.plant
        return float(plant.signal_values([signal], np.asarray(x_eq)[None, :],
                                         np.zeros((1, plant.nu)), p)[0, 0])

    def summary_lines(self, result: DesignResult) -> list[str]:
        """Problem-specific lines of ``result.summary()`` (none)."""
        return []

    def result_dict(self, result: DesignResult) -> dict[str, Any]:
        """Problem-specific entries of ``result.to_dict()`` (none)."""
        return {}
