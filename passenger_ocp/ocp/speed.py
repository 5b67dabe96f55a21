"""Speed-profile planning: how fast to drive over a road with obstacles.

A space-domain optimal-control problem on the package's framework: over a road of given
length (the front axle travels from ``s = 0`` to ``s = length``), choose the longitudinal
acceleration profile of the half-car that minimizes

    ``J = I + w_T * T``,

the passenger's objective ``I`` (default the internal-displacement comfort index, J, the
time average of :mod:`passenger_ocp.comfort.index`'s integrand) plus the travel time ``T``
(s) weighted by ``w_T`` (J/s), subject to bounds on speed, acceleration and jerk, with the
entry and exit speed fixed and the acceleration zero at both ends.

* :class:`SpeedProblem` -- the problem (validated when created; its cost is the
  objective ``objective + time_weight * TravelTime()``);
* :class:`SpaceCollocation` -- its :class:`~passenger_ocp.ocp.transcription.Transcription`:
  collocation in the distance ``s`` on a :class:`~passenger_ocp.ocp.collocation.CollocationGrid`;
* :func:`plan_speed` -- :func:`~passenger_ocp.ocp.solve` with the speed defaults (the same
  back-off loop, verification and :class:`~passenger_ocp.ocp.result.DesignResult`), plus
  the constant-speed reference drive;
* the exact drives are :func:`~passenger_ocp.ocp.profile.simulate_profile` and
  :func:`~passenger_ocp.ocp.profile.constant_speed_drive`.

Transcription, design decisions and measurements: ``docs/ocp_speed.md``.

Example
-------
>>> from passenger_ocp.ocp import IpoptOptions, SpaceCollocation, SpeedProblem, plan_speed
>>> result = plan_speed(SpeedProblem(), SpaceCollocation(), IpoptOptions())  # doctest: +SKIP
>>> s, v = result.profile["s"], result.profile["v"]         # m, m/s at the NLP's points
>>> t, th = result.sample("thorax_theta")                   # verified (exact) re-simulation
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError, SignalError
from ._checks import choice, int_at_least, number, pair
from .collocation import CollocationGrid, state_scaling
from .objectives import ComfortObjective, Objective, TravelTime, WeightedSum
from .plants import PassengerPlant
from .profile import (ROAD, ProfileVerification, constant_speed_drive, coupled_model,
                      simulate_profile)
from .result import ConstraintReport, ConstraintReports, DesignVerification
from .solve import solve
from .transcription import BoundRows, OptimizerValues, TranscribedProblem, Transcription

if TYPE_CHECKING:
    import vehicle

    from .options import IpoptOptions
    from .progress import Progress
    from .result import DesignResult

__all__ = [
    "SpeedProblem",
    "SpaceCollocation",
    "SpaceProblem",
    "ProfileVerification",
    "plan_speed",
    "simulate_profile",
    "constant_speed_drive",
    "default_speed_road",
]

_OBSTACLES = ("CosineBump", "CircularHump", "Table", "Pothole")

#: Labels of the verified drives.
_LABELS = {"initial": "initial guess", "optimal": "optimized profile"}


def default_speed_road(*, heights: Sequence[float] = (0.06, 0.06, 0.06),
                       starts: Sequence[float] = (25.0, 55.0, 85.0),
                       length: float = 3.7) -> vehicle.RoadProfile:
    """The default road of :class:`SpeedProblem`: round-top humps
    (:class:`vehicle.CircularHump`, chord ``length`` m) of the given ``heights`` (m)
    starting at ``starts`` (m).

    Raises
    ------
    ParameterError
        ``heights`` and ``starts`` of different (or zero) length.
    """
    import vehicle

    if len(heights) != len(starts) or not heights:
        raise ParameterError(f"heights and starts must have the same (non-zero) length, got "
                             f"{heights!r} and {starts!r}")
    road = None
    for h, s0 in zip(heights, starts):
        hump = vehicle.CircularHump(start=float(s0), length=float(length), height=float(h))
        road = hump if road is None else road + hump
    return road


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class SpeedProblem:
    """The speed-profile planning problem (all arguments keyword-only).

    Parameters
    ----------
    road : vehicle.RoadProfile, optional
        Road elevation over the distance (m); default :func:`default_speed_road` (three
        6 cm round-top humps at 25, 55, 85 m).
    length : float
        Road length in m (the front axle goes from 0 to ``length``; default 120).
    entry_speed, exit_speed : float
        Fixed speeds at ``s = 0`` and ``s = length`` (m/s; default 12 and 12).
    speed_bounds : (float, float)
        Speed bounds in m/s (default (4, 15)); the lower bound must be > 0 (the
        space-domain dynamics divide by the speed).
    accel_bounds : (float, float)
        Longitudinal acceleration bounds in m/s^2 (default (-1.5, 1.0); lower < 0 < upper).
    jerk_limit : float
        Largest |jerk| in m/s^3 (default 2.0, > 0).
    time_weight : float
        Weight ``w_T`` of the travel time in J/s (default 0.005, >= 0).
    objective : Objective, optional
        What the passenger's ride costs (default :class:`ComfortObjective`, the index in
        J); any objective the passenger plant can express.
    car : vehicle.HalfCarParameters, optional
        Vehicle parameters (default ``HalfCarParameters()``).
    passenger : PassengerModel, optional
        Default ``PassengerModel()``.
    verify_dt : float
        Sample spacing (s) of the verifying simulations (default 1 ms).

    Attributes
    ----------
    cost : WeightedSum
        What :func:`plan_speed` minimizes: ``objective + time_weight * TravelTime()``.
    passenger_plant : PassengerPlant
        The passenger, for the objective's expression and evaluation.

    Raises
    ------
    ParameterError
        A non-positive length, inconsistent or non-finite bounds, an entry or exit speed
        outside the speed bounds, a jerk limit <= 0, a negative time weight, an
        objective the passenger cannot express, or an obstacle-free road whose length
        does not fit the minimum travel distance of the speed change.

    Example
    -------
    >>> import vehicle
    >>> pb = SpeedProblem(road=vehicle.CircularHump(start=10.0, length=3.7, height=0.06),
    ...                   length=40.0)                                  # doctest: +SKIP
    >>> plan_speed(pb).travel_time["verified"]                          # doctest: +SKIP
    """

    road: object = None
    length: float = 120.0
    entry_speed: float = 12.0
    exit_speed: float = 12.0
    speed_bounds: tuple = (4.0, 15.0)
    accel_bounds: tuple = (-1.5, 1.0)
    jerk_limit: float = 2.0
    time_weight: float = 0.005
    objective: object = None
    car: object = None
    passenger: object = None
    verify_dt: float = 1e-3
    cost: object = dataclasses.field(init=False, repr=False, compare=False)
    passenger_plant: object = dataclasses.field(init=False, repr=False, compare=False)

    def __post_init__(self):
        import vehicle

        from ..model import PassengerModel

        road = default_speed_road() if self.road is None else self.road
        if not isinstance(road, vehicle.RoadProfile):
            raise ParameterError(f"road must be a vehicle.RoadProfile, got {road!r}")
        length = number("length", self.length)
        if length <= 0:
            raise ParameterError(f"length must be a positive distance in m, got {self.length!r}")
        vb = pair("speed_bounds", self.speed_bounds)
        if vb[0] <= 0:
            raise ParameterError(f"the lower speed bound must be > 0 m/s (the space-domain "
                                 f"dynamics divide by the speed), got {vb[0]:g}")
        ab = pair("accel_bounds", self.accel_bounds)
        if not ab[0] < 0 < ab[1]:
            raise ParameterError(f"accel_bounds must satisfy lower < 0 < upper (m/s^2), got "
                                 f"({ab[0]:g}, {ab[1]:g})")
        j = number("jerk_limit", self.jerk_limit)
        if j <= 0:
            raise ParameterError(f"jerk_limit must be > 0 m/s^3, got {self.jerk_limit!r}")
        w = number("time_weight", self.time_weight)
        if w < 0:
            raise ParameterError(f"time_weight must be >= 0 J/s, got {self.time_weight!r}")
        for name in ("entry_speed", "exit_speed"):
            v = number(name, getattr(self, name))
            if not vb[0] <= v <= vb[1]:
                raise ParameterError(f"{name} {v:g} m/s lies outside the speed bounds "
                                     f"[{vb[0]:g}, {vb[1]:g}] m/s")
            object.__setattr__(self, name, v)
        # the speed change must fit the road with the acceleration and jerk bounds
        need = _ramp_distance(self.entry_speed, self.exit_speed, ab, j)
        if need > length:
            raise ParameterError(f"the road ({length:g} m) is shorter than the {need:.4g} m "
                                 f"needed to change the speed from {self.entry_speed:g} to "
                                 f"{self.exit_speed:g} m/s within the acceleration and jerk "
                                 "bounds")
        obj = ComfortObjective() if self.objective is None else self.objective
        if not isinstance(obj, Objective) or isinstance(obj, WeightedSum) and any(
                isinstance(o, TravelTime) for _, o in obj.terms) or isinstance(obj, TravelTime):
            raise ParameterError(f"objective must be an Objective of the passenger's ride "
                                 f"(the travel time enters through time_weight), got {obj!r}")
        car = vehicle.HalfCarParameters() if self.car is None else self.car
        if not isinstance(car, vehicle.HalfCarParameters):
            raise ParameterError(f"car must be vehicle.HalfCarParameters, got {car!r}")
        pas = PassengerModel() if self.passenger is None else self.passenger
        if not isinstance(pas, PassengerModel):
            raise ParameterError(f"passenger must be a PassengerModel, got {pas!r}")
        dt = number("verify_dt", self.verify_dt, positive=True)
        plant = PassengerPlant(pas)
        obj.check(plant)
        cost = WeightedSum(((1.0, obj), (w, TravelTime())))
        for k, v in (("road", road), ("length", length), ("speed_bounds", vb),
                     ("accel_bounds", ab), ("jerk_limit", j), ("time_weight", w),
                     ("objective", obj), ("car", car), ("passenger", pas), ("verify_dt", dt),
                     ("cost", cost), ("passenger_plant", plant)):
            object.__setattr__(self, k, v)

    @property
    def wheelbase(self) -> float:
        """``a + b`` of the car (m)."""
        return float(self.car.a + self.car.b)

    def obstacles(self) -> list[tuple[float, float]]:
        """Extents ``(start, end)`` (m) of the road's closed-form obstacles."""
        import vehicle

        parts = self.road.parts if isinstance(self.road, vehicle.CombinedProfile) \
            else (self.road,)
        out = []
        for p in parts:
            if type(p).__name__ in _OBSTACLES:
                out.append(tuple(map(float, p.extent)))
            elif not isinstance(p, vehicle.FlatRoad):
                out.append((0.0, self.length))        # sampled / random: everywhere
        return out

    def objective_value(self, index: float, travel_time: float) -> float:
        """``index + time_weight * travel_time`` (J)."""
        return float(index) + self.time_weight * float(travel_time)

    @property
    def objective_label(self) -> str:
        """The label of :attr:`objective`'s value among the cost's parts (``'index'``)."""
        return self.cost.labels()[0]

    # ---- verification (used by solve through the transcribed problem) ---------------------
    def verify(self, design: Mapping[str, ArrayLike], *, label: str = ""
               ) -> DesignVerification:
        """Exact drive of the acceleration knots ``design = {'t': ..., 'a': ...}``: a
        :class:`DesignVerification` of the single scenario ``'road'``."""
        run = simulate_profile(self, design["t"], design["a"], dt=self.verify_dt,
                               label=_LABELS.get(label, label))
        return DesignVerification({ROAD: run}, design=design, total=run.objective, label=label)

    def constraint_reports(self, initial: DesignVerification, optimal: DesignVerification,
                           optimizer: OptimizerValues, rule: Callable[..., tuple[float, float]]
                           ) -> ConstraintReports:
        """Speed, acceleration and jerk bounds and the entry and exit speeds of the verified
        drives (:class:`ConstraintReports`, scenario ``'road'``)."""
        vlo, vhi = self.speed_bounds
        alo, ahi = self.accel_bounds
        jl = self.jerk_limit
        r0, r1 = initial[ROAD], optimal[ROAD]
        ext = optimizer.extremes
        out = []
        for name, signal, lo, hi, tol, field in (
                ("speed", "vehicle_speed", vlo, vhi, 1e-6 * (vhi - vlo), "speed_range"),
                ("accel", "vehicle_accel_x", alo, ahi, 1e-6 * (ahi - alo), "accel_range"),
                ("jerk", "jerk", -jl, jl, 1e-6 * jl, "jerk_range"),
                ("entry_speed", "vehicle_speed", self.entry_speed, self.entry_speed,
                 1e-4 * self.entry_speed, None),
                ("exit_speed", "vehicle_speed", self.exit_speed, self.exit_speed,
                 1e-4 * self.exit_speed, None)):
            if field is None:
                v1 = getattr(r1, name)
                v0 = getattr(r0, name)
                (lo1, hi1), (lo0, hi0) = (v1, v1), (v0, v0)
            else:
                (lo1, hi1), (lo0, hi0) = getattr(r1, field), getattr(r0, field)
            margin = min(hi - hi1, lo1 - lo) if field is not None else -abs(lo1 - lo)
            omin, omax = ext[(ROAD, name)]
            out.append(ConstraintReport(name, ROAD, signal, lo, hi, omin, omax, lo1, hi1, lo0,
                                        hi0, float(margin), bool(margin >= -tol), tol))
        return ConstraintReports(out)

    def summary_lines(self, result: DesignResult) -> list[str]:
        """The speed-specific lines of ``result.summary()``."""
        lines = [f"NLP: {result.sizes['variables']} variables, {result.sizes['elements']} "
                 "elements"]
        cs = result.constant_speed
        ix = result.term(self.objective_label)
        if cs is not None:
            rel = (f" ({100 * (1 - ix['verified'] / cs.index):+.1f} % lower with the profile)"
                   if cs.index > 1e-12 else "")
            lines.append(f"constant speed {self.length / cs.travel_time:.4g} m/s, same "
                         f"travel time {cs.travel_time:.4f} s: verified index {cs.index:.6g}"
                         + rel)
        p = result.profile
        lines.append(f"speed {np.min(p['v']):.3f} .. {np.max(p['v']):.3f} m/s, accel "
                     f"{np.min(p['a']):.3f} .. {np.max(p['a']):.3f} m/s^2, |jerk| <= "
                     f"{np.max(np.abs(p['jerk'])):.3f} m/s^3")
        ver = result.verification.get("optimal")
        if ver:
            lines.append(f"  largest segment rotation (verified): {ver.max_rotation_deg:.1f} deg")
        return lines

    def result_dict(self, result: DesignResult) -> dict[str, Any]:
        """The speed-specific entries of ``result.to_dict()``."""
        cs = result.constant_speed
        return {
            "travel_time": result.travel_time, "index": result.term(self.objective_label),
            "verification": {k: v.to_dict() for k, v in result.verification.items() if v},
            "constant_speed": None if cs is None else cs.to_dict(),
            "problem": {"length": self.length, "road": repr(self.road),
                        "entry_speed": self.entry_speed, "exit_speed": self.exit_speed,
                        "speed_bounds": list(self.speed_bounds),
                        "accel_bounds": list(self.accel_bounds), "jerk_limit": self.jerk_limit,
                        "time_weight": self.time_weight},
        }

    def __repr__(self):
        return (f"SpeedProblem(length={self.length:g} m, road={self.road!r}, entry/exit "
                f"{self.entry_speed:g}/{self.exit_speed:g} m/s, v in {self.speed_bounds}, "
                f"a in {self.accel_bounds}, |j| <= {self.jerk_limit:g}, "
                f"time_weight={self.time_weight:g})")


def _ramp_distance(v0, v1, accel_bounds, jmax):
    """Shortest distance of a jerk-limited speed change v0 -> v1 starting and ending at
    zero acceleration (m): the acceleration ramps up, holds and ramps down
    symmetrically, so the distance is the mean speed times the duration."""
    dv = v1 - v0
    if dv == 0:
        return 0.0
    amax = accel_bounds[1] if dv > 0 else -accel_bounds[0]
    dv = abs(dv)
    if dv >= amax ** 2 / jmax:
        T = dv / amax + amax / jmax
    else:
        T = 2.0 * math.sqrt(dv / jmax)
    return 0.5 * (v0 + v1) * T


@dataclasses.dataclass(frozen=True, kw_only=True)
class SpaceCollocation(Transcription):
    """Radau (or Gauss-Legendre) collocation in the distance ``s`` (keyword-only options).

    Transcribes a :class:`SpeedProblem` on a :class:`~passenger_ocp.ocp.collocation.CollocationGrid`
    of distances (:meth:`grid`): fine elements around the obstacles, coarse ones elsewhere.

    Parameters
    ----------
    element_length : float
        Element length in m near obstacles (default 1.0).
    coarse_length : float
        Element length in m elsewhere (default 2.5).
    fine_after : float
        How far (m) after the rear axle has left an obstacle the fine grid continues
        (default 10: the passenger rings for ~1 s).
    fine_before : float
        How far (m) before an obstacle the fine grid starts (default 0.5).
    degree : int
        Collocation points per element (default 3).
    scheme : {'radau', 'legendre'}
    parallelization : {'serial', 'thread'}
        ``Function.map`` evaluation of the elements (default 'thread').

    Raises
    ------
    ParameterError
        An option of the wrong type or out of range.

    Example
    -------
    >>> plan_speed(SpeedProblem(), SpaceCollocation(element_length=1.0))   # doctest: +SKIP
    """

    element_length: float = 1.0
    coarse_length: float = 2.5
    fine_after: float = 10.0
    fine_before: float = 0.5
    degree: int = 3
    scheme: str = "radau"
    parallelization: str = "thread"

    def __post_init__(self):
        for n in ("element_length", "coarse_length"):
            number(n, getattr(self, n), positive=True)
        for n in ("fine_after", "fine_before"):
            number(n, getattr(self, n), nonneg=True)
        int_at_least("degree", self.degree, 1)
        choice("scheme", self.scheme, ("radau", "legendre"))
        choice("parallelization", self.parallelization, ("serial", "thread"))
    def grid(self, problem: SpeedProblem) -> CollocationGrid:
        """The :class:`~passenger_ocp.ocp.collocation.CollocationGrid` of distances (m) for
        ``problem``: element boundaries at every obstacle edge under both axles."""
        L, wb = problem.length, problem.wheelbase
        obs = problem.obstacles()
        bps = {0.0, L}
        fine = []
        for lo, hi in obs:
            for b in (lo, hi, lo + wb, hi + wb):
                if 0.0 < b < L:
                    bps.add(float(b))
            f0, f1 = max(0.0, lo - self.fine_before), min(L, hi + wb + self.fine_after)
            if f1 > f0:
                fine.append((f0, f1))
                bps.update((f0, f1))
        b = np.array(sorted(bps))
        edges = [0.0]
        for s0, s1 in zip(b[:-1], b[1:]):
            mid = 0.5 * (s0 + s1)
            is_fine = any(f0 <= mid <= f1 for f0, f1 in fine)
            h = self.element_length if is_fine else self.coarse_length
            n = max(1, int(math.ceil((s1 - s0) / h - 1e-9)))
            edges += list(np.linspace(s0, s1, n + 1)[1:])
        return CollocationGrid(np.array(edges), self.degree, self.scheme)

    def build(self, problem: SpeedProblem) -> SpaceProblem:
        """Transcribe ``problem``; returns a :class:`SpaceProblem`.

        Raises
        ------
        ParameterError
            ``problem`` is not a :class:`SpeedProblem`.
        """
        if not isinstance(problem, SpeedProblem):
            raise ParameterError(f"SpaceCollocation transcribes a SpeedProblem, got "
                                 f"{type(problem).__name__}")
        return _build_space(problem, self)


@dataclasses.dataclass(eq=False)
class SpaceProblem(TranscribedProblem):
    """The space-domain NLP of a :class:`SpeedProblem` (made by :meth:`SpaceCollocation.build`).

    Attributes (besides :class:`~passenger_ocp.ocp.transcription.TranscribedProblem`'s)
    ----------
    grid : CollocationGrid
        Distances of the state variables.
    x_ref, S : numpy.ndarray
        ``x = x_ref + S z`` of the 94 states (half-car without ``distance``, passenger,
        ``t``, ``a``).
    state_names : tuple of str
    i_t, i_v, i_a : int
        Indices of time, speed and acceleration in the state.
    guess_profile : (numpy.ndarray, numpy.ndarray)
        Acceleration knots ``(t, a)`` of the initial guess.
    """

    grid: CollocationGrid = None
    x_ref: np.ndarray = None
    S: np.ndarray = None
    state_names: tuple = ()
    i_t: int = 0
    i_v: int = 0
    i_a: int = 0
    guess_profile: tuple = ()

    what = "speed profile"

    @property
    def scenario_names(self) -> tuple[str, ...]:
        return (ROAD,)

    @property
    def scenario_weights(self) -> np.ndarray:
        return np.ones(1)

    @property
    def nx(self) -> int:
        return int(self.S.size)

    def unpack(self, w: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(s, X, jerk)`` with ``X`` (n_points, nx) in physical units."""
        w = np.asarray(w, dtype=float).ravel()
        npts = self.grid.points.size
        n = self.nx * npts
        Z = w[:n].reshape(npts, self.nx)
        X = self.x_ref[None, :] + self.S[None, :] * Z
        return self.grid.points, X, w[n:]

    def profile(self, w: ArrayLike) -> dict[str, np.ndarray]:
        s, X, jerk = self.unpack(w)
        nc = self.grid.node_columns
        return {"s": s, "t": X[:, self.i_t], "v": X[:, self.i_v], "a": X[:, self.i_a],
                "s_nodes": s[nc], "t_nodes": X[nc, self.i_t], "v_nodes": X[nc, self.i_v],
                "a_nodes": X[nc, self.i_a], "jerk": jerk}

    def decode(self, w: ArrayLike) -> dict[str, np.ndarray]:
        """The acceleration knots ``{'t', 'a'}`` of the profile in ``w`` (piecewise linear
        through the node values: exact for the piecewise-constant jerk)."""
        p = self.profile(w)
        return {"t": p["t_nodes"], "a": p["a_nodes"]}

    @property
    def initial_design(self) -> dict[str, np.ndarray]:
        t, a = self.guess_profile
        return {"t": t, "a": a}

    def parameters(self, design: Mapping[str, Any]) -> dict[str, float]:
        return {}

    def evaluate(self, w: ArrayLike) -> OptimizerValues:
        out = self.eval_fn(w=w)
        p = self.profile(w)
        v, a, jerk = p["v"], p["a"], p["jerk"]
        ext = {(ROAD, "speed"): (float(v.min()), float(v.max())),
               (ROAD, "accel"): (float(a.min()), float(a.max())),
               (ROAD, "jerk"): (float(jerk.min()), float(jerk.max())),
               (ROAD, "entry_speed"): (float(v[0]), float(v[0])),
               (ROAD, "exit_speed"): (float(v[-1]), float(v[-1]))}
        J = float(out["J"])
        return OptimizerValues(J, np.array([J]), np.asarray(out["parts"]).T, np.zeros(0),
                               self.x_ref, ext)

    def describe_iterate(self, w: ArrayLike) -> tuple[str, dict[str, Any]]:
        p = self.profile(w)
        return (f"travel time {p['t'][-1]:.4g} s, speed {np.min(p['v']):.4g} .. "
                f"{np.max(p['v']):.4g} m/s", {"profile": p, "w": np.asarray(w)})

    def equilibrium_report(self, w: ArrayLike, values: OptimizerValues, design: Any
                           ) -> dict[str, Any]:
        return {"description": self.equilibrium_description, "mismatch": float("nan")}

    def extra_stats(self, backoff: Mapping[str, tuple[float, float]]) -> dict[str, Any]:
        return {"speed_backoff": list(backoff.get(f"{ROAD}/speed", (0.0, 0.0)))}

    def sample(self, name: str, w: ArrayLike, block_index: int, grid: str
               ) -> tuple[np.ndarray, np.ndarray]:
        """The NLP's states (half-car without ``distance``, passenger, ``t``, ``accel``)
        against its time ``t(s)``; ``grid='control'``: at the element boundaries."""
        _, X, _ = self.unpack(w)
        if grid == "control":
            X = X[self.grid.node_columns]
        for c in (name, f"vehicle_{name}", f"passenger_{name}"):
            if c in self.state_names:
                return X[:, self.i_t], X[:, self.state_names.index(c)]
        raise SignalError(f"the NLP has no state {name!r}; states: "
                          f"{', '.join(self.state_names)}")


def _build_space(pb, tr):
    """The :class:`SpaceProblem` of ``pb`` (see ``docs/ocp_speed.md``)."""
    import vehicle

    from ..coupling import CoupledModel

    tic = time.perf_counter()
    car = vehicle.HalfCar(pb.car, road=pb.road)
    coupled = CoupledModel(car, pb.passenger, road=pb.road)
    pplant = pb.passenger_plant
    pm = pb.passenger
    nxv = car.nx - 1                                    # without 'distance'
    if car.state_index("distance") != car.nx - 1:       # pragma: no cover
        raise ParameterError("HalfCar's last state must be 'distance'")
    i_v = car.state_index("speed")
    nxp = pm.nx
    nx = nxv + nxp + 2
    i_t, i_a = nx - 2, nx - 1
    pv = ca.DM(car.p)
    pp = ca.DM(pm.p)
    # ---- dynamics in s -------------------------------------------------------------------
    x = ca.SX.sym("x", nx)
    jerk = ca.SX.sym("j")
    s = ca.SX.sym("s")
    xv = ca.vertcat(x[:nxv], s)
    xp = x[nxv:nxv + nxp]
    v = x[i_v]
    u = ca.vertcat(x[i_a], ca.DM.zeros(car.nu - 1))
    fv = car.dynamics_smooth(xv, u, pv)[:nxv]
    up = coupled.passenger_inputs(xv, u, pv)
    fp = pm.dynamics_smooth(xp, up, pp)
    dxds = ca.vertcat(fv, fp, 1, jerk) / v
    expr = pb.cost.expression(pplant)
    eq = pm.equilibrium()
    r = np.asarray(expr.reference(eq.x, pm.p)).ravel()
    L = expr.integrand(xp, up, pp, ca.DM(r))[0]
    f = ca.Function("space_rhs", [x, jerk, s], [dxds, L / v])
    # ---- grid --------------------------------------------------------------------------
    grid = tr.grid(pb)
    N, d = grid.n_elements, grid.degree
    edges, h, tau = grid.edges, grid.h, grid.tau
    s_pts = grid.points
    npts = s_pts.size
    node_col = grid.node_columns
    # ---- initial state and guess ------------------------------------------------------
    x0c = coupled_model(pb, False).equilibrium(speed=pb.entry_speed).x
    x0 = np.concatenate([x0c[:nxv], x0c[car.nx:], [0.0, 0.0]])
    guess_t, guess_a = _guess_profile(pb)
    rs = simulate_profile(pb, guess_t, guess_a, exact=False, dt=2e-3, label="initial guess").result
    dist = np.asarray(rs["vehicle_distance"])
    Xs = np.asarray(rs.x)
    Xg = np.empty((npts, nx))
    cols = list(range(nxv)) + list(range(car.nx, car.nx + nxp))
    for i, c in enumerate(cols):
        Xg[:, i] = np.interp(s_pts, dist, Xs[:, c])
    Xg[:, i_t] = np.interp(s_pts, dist, rs.t)
    Xg[:, i_a] = np.interp(Xg[:, i_t], guess_t, guess_a, right=0.0)
    # ---- scaling ------------------------------------------------------------------------
    vlo, vhi = pb.speed_bounds
    alo, ahi = pb.accel_bounds
    S = state_scaling(Xg)
    # the guess may barely move some states (a flat road at constant speed: the
    # passenger at rest): their ranges under acceleration come from a probe drive
    probe = simulate_profile(pb, *_probe_profile(pb), exact=False, dt=2e-3,
                             label="scaling probe")
    Xp = np.asarray(probe.result.x)[:, cols]
    S[:nxv + nxp] = np.maximum(S[:nxv + nxp], np.ptp(Xp, axis=0))
    dv = pm.moving_with_base(eq.x, np.array([0.0, -1.0, 0.0])) - eq.x
    S[nxv:nxv + nxp] = np.maximum(S[nxv:nxv + nxp], np.abs(dv) * (vhi - vlo))
    S[i_v] = vhi - vlo
    S[i_t] = max(Xg[-1, i_t], 1.0)
    S[i_a] = ahi - alo
    xr = x0.copy()
    # ---- element function (SX), mapped over the elements ------------------------------
    z0 = ca.SX.sym("z0", nx)
    Zc = ca.SX.sym("Zc", nx, d)
    jj = ca.SX.sym("jj")
    s0 = ca.SX.sym("s0")
    hh = ca.SX.sym("h")
    zk = [z0] + [Zc[:, i] for i in range(d)]
    Sd, xrd = ca.DM(S), ca.DM(xr)

    def point(i):
        return f(xrd + Sd * zk[i], jj, s0 + hh * tau[i])

    res, zend, E = grid.element(zk, hh, Sd, point)
    Fel = ca.Function("space_element", [z0, Zc, jj, s0, hh], [ca.vertcat(*res), zend, E])
    Fm = Fel.map(N, "thread", 2) if tr.parallelization == "thread" else Fel.map(N)
    # ---- NLP ---------------------------------------------------------------------------
    Z = ca.MX.sym("z", nx, npts)
    Jk = ca.MX.sym("jerk", N)
    Znode, Zcol, Zend = grid.split(Z)
    resid, zend, Ek = Fm(Znode, Zcol, Jk.T, ca.DM(edges[:-1]).T, ca.DM(h).T)
    g = ca.vertcat(ca.vec(resid), ca.vec(Zend - zend))
    T = xr[i_t] + S[i_t] * Z[i_t, -1]
    m = ca.sum2(Ek) / T
    Jobj = expr.value(m, T)
    parts = ca.vertcat(*[fp_(m, T) for _, fp_ in expr.parts])
    # bounds
    lbz = np.full((nx, npts), -np.inf)
    ubz = np.full((nx, npts), np.inf)

    def sc(i, val):
        return (val - xr[i]) / S[i]

    # speed and acceleration bounds at the element nodes only (docs/ocp_speed.md: bounds
    # at every collocation point over-determine an element riding a bound)
    lbz[i_v, node_col], ubz[i_v, node_col] = sc(i_v, vlo), sc(i_v, vhi)
    lbz[i_a, node_col], ubz[i_a, node_col] = sc(i_a, alo), sc(i_a, ahi)
    lbz[:, 0] = ubz[:, 0] = 0.0                         # entry state fixed
    lbz[i_v, -1] = ubz[i_v, -1] = sc(i_v, pb.exit_speed)
    lbz[i_a, -1] = ubz[i_a, -1] = sc(i_a, 0.0)
    jl = pb.jerk_limit
    w = ca.vertcat(ca.vec(Z), Jk)
    Zg = (Xg - xr[None, :]) / S[None, :]
    Jg = np.clip(np.diff(Xg[node_col, i_a]) / np.maximum(np.diff(Xg[node_col, i_t]), 1e-9),
                 -jl, jl)
    lbw = np.concatenate([lbz.ravel(order="F"), np.full(N, -jl)])
    ubw = np.concatenate([ubz.ravel(order="F"), np.full(N, jl)])
    w0 = np.clip(np.concatenate([Zg.T.ravel(order="F"), Jg]), lbw, ubw)
    # speed-bound rows of w (interior nodes; the end nodes are fixed), for the back-off
    v_rows = node_col[1:-1] * nx + i_v
    eval_fn = ca.Function("evaluate", [w], [Jobj, parts], ["w"], ["J", "parts"])
    J0 = float(eval_fn(w=w0)["J"])
    J_scale = J0 if J0 > 0 else 1.0
    ng = int(g.numel())
    names = (tuple(f"vehicle_{n}" for n in car.state_names[:-1])
             + tuple(f"passenger_{n}" for n in pm.state_names) + ("t", "accel"))
    return SpaceProblem(
        problem=pb, transcription=tr, nlp={"x": w, "f": Jobj / J_scale, "g": g}, w0=w0,
        lbw=lbw, ubw=ubw, lbg=np.zeros(ng), ubg=np.zeros(ng),
        sizes={"variables": int(w.numel()), "constraints": ng, "elements": N, "degree": d,
               "states": nx, "fine_elements": int(np.sum(h <= tr.element_length + 1e-9)),
               "coarse_elements": int(np.sum(h > tr.element_length + 1e-9))},
        build_time=time.perf_counter() - tic, J0=J0, J_scale=J_scale, eval_fn=eval_fn,
        parameter_fn=None, part_names=tuple(n for n, _ in expr.parts),
        equilibrium_description="coupled equilibrium moving at the entry speed (fixed)",
        backoff_rows={(ROAD, "speed"): BoundRows("x", v_rows, vlo, vhi, scale=S[i_v],
                                                 offset=xr[i_v], size=vhi - vlo)},
        grid=grid, x_ref=xr, S=S, state_names=names, i_t=i_t, i_v=i_v, i_a=i_a,
        guess_profile=(guess_t, guess_a))


def _probe_profile(pb):
    """Acceleration knots of the scaling probe: a +-0.5 m/s^2 (at most half the bounds)
    jerk-limited pulse pair with zero net speed change, starting after 0.5 s."""
    ap = min(0.5, 0.5 * pb.accel_bounds[1], -0.5 * pb.accel_bounds[0])
    tr = max(ap / pb.jerk_limit, 0.25)
    t = 0.5 + tr * np.arange(9)
    a = ap * np.array([0, 1, 1, 0, -1, -1, 0, 0, 0])
    return np.r_[0.0, t], np.r_[0.0, a]


def _guess_profile(pb):
    """Acceleration knots ``(t, a)`` of the initial guess: cruise at the entry speed, then
    (if the exit speed differs) a jerk-limited speed change ending at the road's end,
    at half the acceleration bound."""
    v0, v1 = pb.entry_speed, pb.exit_speed
    if v0 == v1:
        T = pb.length / v0
        return np.array([0.0, T]), np.zeros(2)
    half = (0.5 * pb.accel_bounds[0], 0.5 * pb.accel_bounds[1])
    jm = 0.5 * pb.jerk_limit
    dist = _ramp_distance(v0, v1, half, jm)
    if dist > pb.length:
        half, jm = pb.accel_bounds, pb.jerk_limit
        dist = _ramp_distance(v0, v1, half, jm)
    amax = half[1] if v1 > v0 else -half[0]
    sign = 1.0 if v1 > v0 else -1.0
    dv = abs(v1 - v0)
    tc = (pb.length - dist) / v0
    if dv >= amax ** 2 / jm:
        tr, th = amax / jm, dv / amax - amax / jm
        ta = [0.0, tc, tc + tr, tc + tr + th, tc + 2 * tr + th]
        aa = [0.0, 0.0, sign * amax, sign * amax, 0.0]
    else:
        tr = math.sqrt(dv / jm)
        ta = [0.0, tc, tc + tr, tc + 2 * tr]
        aa = [0.0, 0.0, sign * jm * tr, 0.0]
    t = np.array(ta)
    keep = np.concatenate([[True], np.diff(t) > 1e-12])
    return t[keep], np.array(aa)[keep]


def plan_speed(problem: SpeedProblem | None = None,
               transcription: SpaceCollocation | None = None,
               options: IpoptOptions | None = None, *,
               callback: Callable[[int, float], Any] | None = None,
               progress: Progress | None = None, verify: bool = True, compare: bool = True,
               verify_dt: float | None = None, backoff_rounds: int = 2) -> DesignResult:
    """Plan the speed profile of a :class:`SpeedProblem`: :func:`~passenger_ocp.ocp.solve`
    with the speed defaults, plus the constant-speed reference drive.

    Parameters
    ----------
    problem : SpeedProblem, optional
        Default ``SpeedProblem()``.
    transcription : SpaceCollocation, optional
        Default ``SpaceCollocation()``.
    options : IpoptOptions, optional
        Default ``IpoptOptions()``.
    callback : callable, optional, keyword-only
        ``callback(iteration, objective)`` at every IPOPT iteration (objective in J).
    progress : Progress, optional, keyword-only
        Observer of every round and iteration.
    verify : bool, keyword-only
        Re-simulate the initial guess and the optimum with the exact coupled model
        (default True); without it the verified entries are NaN.
    compare : bool, keyword-only
        Also drive at the constant speed of the same verified travel time (default True;
        ``result.constant_speed``).
    verify_dt : float, optional, keyword-only
        Sample spacing (s) of the verifying simulations (default the problem's, 1 ms).
    backoff_rounds : int, keyword-only
        The speed bounds hold at the element nodes; at most this many warm restarts with
        the node bounds moved inside by the verified excess (default 2; the shifts are
        ``stats['speed_backoff']``).

    Returns
    -------
    DesignResult
        With ``profile``, ``travel_time``, ``index`` and ``constant_speed``.

    Raises
    ------
    ParameterError
        A problem, transcription or option of the wrong kind.
    SolverError
        IPOPT did not converge: ``status`` = IPOPT's return status, ``stats`` with
        ``iterations``, ``last_iterate`` = ``{'profile': {...}, 'w': ndarray}``.
    """
    problem = SpeedProblem() if problem is None else problem
    if not isinstance(problem, SpeedProblem):
        raise ParameterError(f"problem must be a SpeedProblem, got {type(problem).__name__}")
    if not isinstance(compare, bool):
        raise ParameterError(f"compare must be True or False, got {compare!r}")
    if verify_dt is not None:
        problem = dataclasses.replace(problem, verify_dt=verify_dt)
    tr = SpaceCollocation() if transcription is None else transcription
    if not isinstance(tr, SpaceCollocation):
        raise ParameterError(f"transcription must be a SpaceCollocation, got "
                             f"{type(tr).__name__}")
    res = solve(problem, tr, options, callback=callback, progress=progress, verify=verify,
                backoff_rounds=backoff_rounds)
    if not (verify and compare):
        return res
    tic = time.perf_counter()
    cs = constant_speed_drive(problem, res.verification["optimal"].travel_time,
                              dt=problem.verify_dt)
    timings = dict(res.timings)
    wall = time.perf_counter() - tic
    timings["verify"] += wall
    timings["total"] += wall
    return dataclasses.replace(res, timings=timings,
                               references={"constant": DesignVerification(
                                   {ROAD: cs}, total=cs.objective, label="constant")})
