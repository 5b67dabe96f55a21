"""What :func:`passenger_ocp.ocp.solve` returns: one result type for every problem.

* :class:`DesignResult` -- the optimizer's values and the verified (exact re-simulated)
  values of the initial and the optimal design, the constraint reports, the solver's
  statistics; time histories through :meth:`DesignResult.sample` (rockit style grids);
* :class:`DesignVerification` -- the verified runs of one design, by scenario;
* :class:`ScenarioVerification` -- one verified run (its response, objective,
  breakdown);
* :class:`ConstraintReport` / :class:`ConstraintReports` -- one constraint in one
  scenario, optimizer against verification, and the collection of them.

Example
-------
>>> r = solve(problem)                                            # doctest: +SKIP
>>> t, q = r.sample("cushion_q")                  # verified, optimal design, 1st scenario
>>> t, q = r.sample("cushion_q", grid="integrator")   # the NLP's own state points
>>> r.constraints["seat_travel"].margin
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Iterator, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError, SignalError

if TYPE_CHECKING:
    from ridecore.response import TimeResponse

    from .problem import DesignProblem
    from .speed import SpeedProblem
    from .transcription import Transcription

__all__ = ["DesignResult", "DesignVerification", "ScenarioVerification", "ConstraintReport",
           "ConstraintReports", "GRIDS"]

#: The grids of :meth:`DesignResult.sample`.
GRIDS = ("verified", "integrator", "control")


@dataclasses.dataclass(frozen=True)
class ConstraintReport:
    """One constraint in one scenario, optimizer vs verification.

    Attributes
    ----------
    name, scenario, signal : str
    lower, upper : float or None
        The bounds (the signal's unit).
    optimizer_min, optimizer_max : float
        Extremes of the signal on the transcription's grid at the optimum.
    verified_min, verified_max : float
        The same quantity in the exact re-simulation of the optimized design, by the
        transcription's verification rule (:meth:`Transcription.constraint_extremes`:
        the extremes of the run; mean -+ ``sigma_factor`` standard deviations for
        :class:`~passenger_ocp.ocp.frequency.FrequencyDomain`).
    initial_min, initial_max : float
        The same for the initial design.
    margin : float
        Smallest distance to a bound in the verified optimum (negative = violated).
    satisfied : bool
        ``margin >= -tolerance``.
    tolerance : float
        How far a verified value may lie outside a bound and still count as satisfied.

    Fields are also readable by key (``report['margin']``), as in the JSON summary.
    """

    name: str
    scenario: str
    signal: str
    lower: float | None
    upper: float | None
    optimizer_min: float
    optimizer_max: float
    verified_min: float
    verified_max: float
    initial_min: float
    initial_max: float
    margin: float
    satisfied: bool
    tolerance: float = 0.0

    def __getitem__(self, key):
        if key not in self.__dataclass_fields__:
            raise KeyError(f"{key!r} is not a field of ConstraintReport; fields: "
                           f"{', '.join(self.__dataclass_fields__)}")
        return getattr(self, key)

    def get(self, key: str, default: Any = None) -> Any:
        """The field ``key``, or ``default`` if there is no such field."""
        return getattr(self, key) if key in self.__dataclass_fields__ else default

    @property
    def key(self) -> str:
        """``'scenario/name'``."""
        return f"{self.scenario}/{self.name}"


class ConstraintReports(tuple):
    """The constraint reports of a result: a tuple of :class:`ConstraintReport`, also
    indexed by ``'scenario/name'`` or, when unique, by the constraint's name."""

    def __new__(cls, reports: Iterable[ConstraintReport] = ()) -> ConstraintReports:
        return super().__new__(cls, tuple(reports))

    def keys(self) -> list[str]:
        """``'scenario/name'`` of every report."""
        return [r.key for r in self]

    def values(self) -> tuple[ConstraintReport, ...]:
        """The reports."""
        return tuple(self)

    def items(self) -> list[tuple[str, ConstraintReport]]:
        """``(key, report)`` pairs."""
        return [(r.key, r) for r in self]

    @property
    def satisfied(self) -> bool:
        """Every constraint holds in the verification."""
        return all(r.satisfied for r in self)

    def __getitem__(self, k):
        if not isinstance(k, str):
            return super().__getitem__(k)
        for r in self:
            if r.key == k:
                return r
        match = [r for r in self if r.name == k]
        if len(match) == 1:
            return match[0]
        if match:
            raise SignalError(f"constraint {k!r} is reported in several scenarios; use "
                              f"'scenario/name': {', '.join(r.key for r in match)}")
        raise SignalError(f"no constraint {k!r}; reported: {', '.join(self.keys())}")


@dataclasses.dataclass(frozen=True, eq=False)
class ScenarioVerification:
    """Exact re-simulation of one design on one scenario.

    Attributes
    ----------
    scenario : str
    objective : float
        The scenario's objective (the comfort index in J by default).
    breakdown : dict
        Per-term values of the objective (``'<joint>_<direction>'`` for the comfort index).
    result : ridecore.TimeResponse
        The simulation (``.t`` in s, signals by name).
    x_eq : numpy.ndarray
        The equilibrium the design starts from.
    warnings : list of str
        Model-validity warnings raised during the simulation.
    wall_time : float
        Simulation time (s).
    parts : dict
        Values of the objective's named components (``{'index': ...}``; several for a
        weighted sum).
    """

    scenario: str
    objective: float
    breakdown: dict
    result: TimeResponse
    x_eq: np.ndarray
    warnings: list
    wall_time: float
    parts: dict = dataclasses.field(default_factory=dict)


class DesignVerification(Mapping):
    """The verified runs of one design: ``{scenario: ScenarioVerification}``.

    With a single scenario, attributes of that run are also attributes of this object
    (``result.verification['optimal'].breakdown``).

    Attributes
    ----------
    design : object
        The design that was simulated (design-variable values, or a speed profile's
        acceleration knots).
    total : float
        Weighted sum of the scenarios' verified objectives.
    label : str
    """

    def __init__(self, runs: Mapping[str, ScenarioVerification], *, design: Any = None,
                 total: float = float("nan"), label: str = "") -> None:
        self._runs = dict(runs)
        self.design = design
        self.total = float(total)
        self.label = label

    def __getitem__(self, scenario: str) -> ScenarioVerification:
        try:
            return self._runs[scenario]
        except KeyError:
            raise SignalError(f"unknown scenario {scenario!r}; scenarios: "
                              f"{', '.join(self._runs)}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._runs)

    def __len__(self) -> int:
        return len(self._runs)

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)
        runs = self.__dict__.get("_runs", {})
        if len(runs) == 1:
            return getattr(next(iter(runs.values())), name)
        raise AttributeError(f"{name!r}: this design has {len(runs)} scenarios; index the "
                             f"verification by scenario ({', '.join(runs)})")

    def __repr__(self):
        return f"DesignVerification({self.label!r}, scenarios={list(self._runs)})"


def _term_view(values):
    return {"optimizer": values.get("optimal_optimizer", float("nan")),
            "verified": values.get("optimal_verified", float("nan")),
            "initial_optimizer": values.get("initial_optimizer", float("nan")),
            "initial_verified": values.get("initial_verified", float("nan"))}


@dataclasses.dataclass(frozen=True, eq=False)
class DesignResult:
    """Outcome of :func:`~passenger_ocp.ocp.solve` (design problems and speed profiles).

    Attributes
    ----------
    success : bool
        IPOPT converged, every constraint holds in the verifying re-simulation and every
        verified run of the returned design is valid (``verification['optimal'][scenario]
        .result.verdict``, :mod:`passenger_ocp.validity`: no fold, no lost contact,
        finite); IPOPT only with ``verify=False``.
    status : str
        IPOPT's ``return_status``.
    iterations : int
        IPOPT iterations over all rounds.
    timings : dict
        Wall times (s): ``build`` (transcription incl. initial-guess simulation),
        ``solver_setup``, ``solve`` (IPOPT incl. function evaluations), ``verify``
        (re-simulations), ``total``.
    parameters : dict
        Optimized design variables ``{name: value}`` (empty for a speed profile).
    initial_parameters : dict
    bounds : dict
        ``{name: (lower, upper)}``.
    objective : dict
        ``initial_optimizer`` / ``optimal_optimizer``: the NLP's objective (weighted sum
        over scenarios, unscaled) at the initial guess and at the optimum;
        ``initial_verified`` / ``optimal_verified``: the same from exact re-simulations.
    terms : dict
        The same four values for every named component of the objective
        (``'index'``; ``'index'`` and ``'travel_time'`` for a speed profile).
    per_scenario : dict
        ``{scenario: {the four values}}``.
    constraints : ConstraintReports
    verification : dict
        ``{'initial': DesignVerification, 'optimal': DesignVerification}``.
    references : dict
        Further verified designs for comparison (``{'constant': ...}``: the speed
        profile's constant-speed drive of the same travel time).
    equilibrium : dict
        ``description`` of the equilibrium equations and ``mismatch``, the largest state
        difference between the optimizer's equilibrium and the exact one of the optimum.
    sizes, stats : dict
        NLP dimensions; IPOPT/CasADi statistics with every round in ``stats['rounds']``.
    transcription : Transcription
    problem : DesignProblem or SpeedProblem
    backoff : dict
        ``{'scenario/constraint': (lower shift, upper shift)}``: how far bounds were
        moved inside the NLP so that the exact re-simulation satisfies them.
    profile : dict or None
        A speed profile at the NLP's points (:class:`~passenger_ocp.ocp.SpeedProblem`):
        ``s`` (m), ``t`` (s), ``v`` (m/s), ``a`` (m/s^2); ``s_nodes``, ``t_nodes``,
        ``v_nodes``, ``a_nodes`` at element boundaries, ``jerk`` (m/s^3) per element.
    """

    success: bool
    status: str
    iterations: int
    timings: dict
    parameters: dict
    initial_parameters: dict
    bounds: dict
    objective: dict
    per_scenario: dict
    constraints: ConstraintReports
    verification: dict
    equilibrium: dict
    sizes: dict
    stats: dict
    transcription: Transcription
    problem: DesignProblem | SpeedProblem
    backoff: dict
    terms: dict = dataclasses.field(default_factory=dict)
    references: dict = dataclasses.field(default_factory=dict)
    profile: dict | None = None
    _tp: object = dataclasses.field(default=None, repr=False)
    _w: np.ndarray = dataclasses.field(default=None, repr=False)

    # ---- values ------------------------------------------------------------------------
    @property
    def improvement(self) -> float:
        """Relative reduction of the verified objective, ``1 - optimal / initial``."""
        o = self.objective
        return 1.0 - o["optimal_verified"] / o["initial_verified"]

    def term(self, name: str) -> dict[str, float]:
        """``{'optimizer', 'verified', 'initial_optimizer', 'initial_verified'}`` of the
        objective component ``name`` (see :attr:`terms`)."""
        if name not in self.terms:
            raise SignalError(f"the objective has no component {name!r}; components: "
                              f"{', '.join(self.terms)}")
        return _term_view(self.terms[name])

    @property
    def index(self) -> dict[str, float]:
        """The comfort-index component: :meth:`term` ``('index')`` (J)."""
        return self.term("index")

    @property
    def travel_time(self) -> dict[str, float]:
        """The travel-time component of a speed profile: :meth:`term` ``('travel_time')``
        (s)."""
        return self.term("travel_time")

    @property
    def constant_speed(self) -> DesignVerification | None:
        """The verified constant-speed drive of the same travel time (speed profiles with
        ``compare=True``), else None."""
        return self.references.get("constant")

    @property
    def max_rotation_deg(self) -> float:
        """Largest passenger segment rotation (deg) in the verified optimum (speed
        profiles)."""
        return self.verification["optimal"].max_rotation_deg

    # ---- time histories -------------------------------------------------------------------
    def _scenario_index(self, scenario):
        names = list(self.per_scenario)
        scen = names[0] if scenario is None else scenario
        if scen not in names:
            raise SignalError(f"unknown scenario {scen!r}; scenarios: {', '.join(names)}")
        return names.index(scen), scen

    def _designs(self):
        return ("optimal", "initial") + tuple(self.references)

    def sample(self, signal: str, *, grid: str = "verified", design: str = "optimal",
               scenario: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """A signal's history ``(t, values)`` on a grid.

        Parameters
        ----------
        signal : str
            Any plant signal (state or output; for a speed profile the coupled model's,
            e.g. ``'vehicle_speed'``, ``'thorax_theta'``).
        grid : {'verified', 'integrator', 'control'}
            ``'verified'``: the exact re-simulation on the scenario's samples (s);
            ``'integrator'``: the NLP's trajectory at every state point of the
            transcription (nodes and collocation points); ``'control'``: at the interval
            (element) boundaries only. The NLP grids exist for the optimal design only.
        design : {'optimal', 'initial'} or a reference (``'constant'``)
        scenario : str, optional
            Scenario name (default the first).

        Returns
        -------
        t, values : numpy.ndarray

        Raises
        ------
        SignalError
            Unknown signal or scenario.
        ParameterError
            Unknown grid or design, an NLP grid of a design other than the optimum, or of
            a transcription without time trajectories (frequency domain).
        """
        if grid not in GRIDS:
            raise ParameterError(f"grid must be one of {', '.join(GRIDS)}, got {grid!r}")
        if design not in self._designs():
            raise ParameterError(f"design must be one of {', '.join(map(repr, self._designs()))}"
                                 f", got {design!r}")
        k, scen = self._scenario_index(scenario)
        if grid == "verified":
            ver = self.references[design] if design in self.references \
                else self.verification.get(design)
            if not ver:
                raise ParameterError(f"no verified {design!r} run (verify=False)")
            res = ver[scen].result
            return np.asarray(res.t), np.asarray(res[signal])
        if design != "optimal":
            raise ParameterError(f"grid={grid!r} is available for design='optimal' only")
        return self._tp.sample(signal, self._w, k, grid)

    def signal(self, name: str, *, design: str = "optimal", scenario: str | None = None,
               source: str = "verified") -> tuple[np.ndarray, np.ndarray]:
        """A signal's history ``(t, values)``: :meth:`sample` with ``grid='verified'``
        (``source='verified'``) or ``grid='integrator'`` (``source='optimizer'``)."""
        if source not in ("verified", "optimizer"):
            raise ParameterError(f"source must be 'verified' or 'optimizer', got {source!r}")
        if source == "optimizer" and design != "optimal":
            raise ParameterError("source='optimizer' is available for design='optimal' only")
        return self.sample(name, grid="verified" if source == "verified" else "integrator",
                           design=design, scenario=scenario)

    # ---- reports --------------------------------------------------------------------------
    def summary(self) -> str:
        """A human-readable multi-line report."""
        o = self.objective
        rounds = len(self.stats.get("rounds", ())) - 1
        lines = [f"status: {self.status} ({self.iterations} iterations"
                 + (f", {rounds} back-off round{'s' if rounds > 1 else ''}" if rounds > 0 else "")
                 + f"), success={self.success}",
                 f"time: build {self.timings['build']:.2f} s, solve {self.timings['solve']:.2f} s, "
                 f"verify {self.timings['verify']:.2f} s",
                 f"objective (optimizer): {o['initial_optimizer']:.6g} -> "
                 f"{o['optimal_optimizer']:.6g}",
                 f"objective (verified):  {o['initial_verified']:.6g} -> "
                 f"{o['optimal_verified']:.6g}  ({100 * self.improvement:+.2f} % reduction)"]
        if len(self.terms) > 1:
            for n, v in self.terms.items():
                lines.append(f"  {n}: optimizer {v['initial_optimizer']:.6g} -> "
                             f"{v['optimal_optimizer']:.6g}, verified "
                             f"{v['initial_verified']:.6g} -> {v['optimal_verified']:.6g}")
        if len(self.per_scenario) > 1:
            weights = {s.name: s.weight for s in self.problem.scenarios}
            for n, v in self.per_scenario.items():
                lines.append(f"  scenario {n} (weight {weights[n]:g}): verified "
                             f"{v['initial_verified']:.6g} -> {v['optimal_verified']:.6g}")
        if self.parameters:
            w = max(len(n) for n in self.parameters)
            for n, v in self.parameters.items():
                lo, hi = self.bounds[n]
                lines.append(f"  {n:<{w}s} {self.initial_parameters[n]:12.6g} -> {v:12.6g}   "
                             f"[{lo:g}, {hi:g}]")
        lines += list(self.problem.summary_lines(self))
        for c in self.constraints:
            lines.append(f"  constraint {c.name} ({c.scenario}): verified "
                         f"[{c.verified_min:.6g}, {c.verified_max:.6g}], margin {c.margin:.3g} "
                         f"{'ok' if c.satisfied else 'VIOLATED'}")
        if math.isfinite(self.equilibrium.get("mismatch", float("nan"))):
            lines.append(f"  equilibrium mismatch (optimizer vs exact): "
                         f"{self.equilibrium['mismatch']:.2e}")
        for k, (lo, up) in self.backoff.items():
            lines.append(f"  back-off {k}: lower +{lo:.3g}, upper -{up:.3g}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary (no time histories)."""
        out = {
            "success": self.success, "status": self.status, "iterations": self.iterations,
            "timings": dict(self.timings), "parameters": dict(self.parameters),
            "initial_parameters": dict(self.initial_parameters),
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "objective": dict(self.objective), "terms": {k: dict(v) for k, v in self.terms.items()},
            "per_scenario": dict(self.per_scenario),
            "constraints": [dataclasses.asdict(c) for c in self.constraints],
            "breakdown": {d: {s: dict(v.breakdown) for s, v in self.verification[d].items()}
                          for d in ("initial", "optimal") if d in self.verification},
            "equilibrium": dict(self.equilibrium), "sizes": dict(self.sizes),
            "backoff": {k: list(v) for k, v in self.backoff.items()},
            "transcription": repr(self.transcription),
        }
        if self.profile is not None:
            out["profile"] = {k: np.asarray(v).tolist() for k, v in self.profile.items()}
        out.update(self.problem.result_dict(self))
        return out
