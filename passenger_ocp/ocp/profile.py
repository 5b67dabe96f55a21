"""Exact time-domain drives of a speed profile over a road (guess and verification).

:func:`simulate_profile` drives the coupled car + passenger
(:class:`passenger_ocp.coupling.CoupledModel`, one-way) over a speed problem's road with an
acceleration history and measures it: travel time to the road's end, the objective
(comfort index plus weighted travel time), speed, acceleration and jerk ranges, entry and
exit speed, the passenger's largest segment rotation. :func:`constant_speed_drive` is
the constant-speed reference drive.

Example
-------
>>> from passenger_ocp.ocp import SpeedProblem, constant_speed_drive
>>> drive = constant_speed_drive(SpeedProblem(), speed=12.0)      # doctest: +SKIP
>>> drive.travel_time, drive.index                                # s, J
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputShapeError, ModelValidityWarning, ParameterError, SolverError
from ..validity import assess
from ._checks import number
from .result import ScenarioVerification

if TYPE_CHECKING:
    from ridecore.response import TimeResponse      # noqa: F401 - the inherited fields

    from .speed import SpeedProblem

__all__ = ["ProfileVerification", "simulate_profile", "constant_speed_drive"]

#: Scenario name of a speed profile's (single) drive in results.
ROAD = "road"


@dataclasses.dataclass(frozen=True, eq=False, kw_only=True)
class ProfileVerification(ScenarioVerification):
    """A time-domain drive of a speed profile over the problem's road.

    The :class:`~passenger_ocp.ocp.result.ScenarioVerification` of scenario ``'road'``
    (``objective`` = index + time weight x travel time, in J; ``breakdown`` = the index's
    terms) plus:

    Attributes
    ----------
    label : str
    exact : bool
        Exact coupled model (True) or the smooth one of the NLP.
    travel_time : float
        Time (s) at which the front axle reaches the road's end.
    index : float
        Comfort index over ``[0, travel_time]`` (J).
    per_joint : dict
    entry_speed, exit_speed : float
        Speeds at ``s = 0`` and ``s = length`` (m/s).
    speed_range, accel_range, jerk_range : (float, float)
        Extremes over the drive (m/s, m/s^2, m/s^3).
    jerk_max : float
        Largest |jerk| of the applied acceleration history (m/s^3).
    max_rotation_deg : float
        Largest passenger body-segment rotation from the initial posture (deg).
    """

    label: str
    exact: bool
    travel_time: float
    index: float
    per_joint: dict
    entry_speed: float
    exit_speed: float
    speed_range: tuple
    accel_range: tuple
    jerk_range: tuple
    jerk_max: float
    max_rotation_deg: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-able fields (no time history)."""
        return {k: getattr(self, k) for k in (
            "label", "exact", "travel_time", "index", "objective", "breakdown", "per_joint",
            "entry_speed", "exit_speed", "speed_range", "accel_range", "jerk_max",
            "max_rotation_deg", "wall_time")}


_MODELS = {}


def coupled_model(problem, exact):
    """The (cached) coupled car + passenger over ``problem``'s road (its exact form, or with
    ``exact=False`` its smooth one, is chosen where it is simulated)."""
    import vehicle

    from ..coupling import CoupledModel

    key = (id(problem), exact)
    cm = _MODELS.get(key)
    if cm is None or cm[0] is not problem:
        car = vehicle.HalfCar(problem.car, road=problem.road)
        cm = (problem, CoupledModel(car, problem.passenger, road=problem.road))
        if len(_MODELS) > 8:
            _MODELS.clear()
        _MODELS[key] = cm
    return cm[1]


def _rotation(result):
    from ..names import BODIES

    return float(max(np.degrees(np.max(np.abs(result[f"passenger_{b}_theta"]
                                              - result[f"passenger_{b}_theta"][0])))
                     for b in BODIES))


def _per_joint(terms):
    out = {}
    for name, v in terms.items():
        j = name.rsplit("_", 1)[0]
        out[j] = out.get(j, 0) + v
    return out


def simulate_profile(problem: SpeedProblem, t_knots: ArrayLike | None = None,
                     a_knots: ArrayLike | None = None, *, speed: float | None = None,
                     exact: bool = True, dt: float = 1e-3, label: str = "profile",
                     rtol: float = 1e-7, atol: float = 1e-9) -> ProfileVerification:
    """Drive the problem's road with an acceleration history in the time domain.

    Parameters
    ----------
    problem : SpeedProblem
    t_knots, a_knots : array_like, optional
        Acceleration ``a(t)`` (m/s^2) piecewise linear through ``(t_knots, a_knots)``
        (s), zero after the last knot; the drive starts at the problem's entry speed.
    speed : float, optional, keyword-only
        Instead of knots: a constant speed (m/s) from the start (a constant-speed drive).
    exact : bool, keyword-only
        Exact coupled model (default) or the smooth one (tyre contact blended over 1 mm,
        the passenger's ``dynamics_smooth``).
    dt : float, keyword-only
        Sample spacing in s (the acceleration is applied piecewise constant at the
        midpoint of each sample interval; CVODES' step is bounded by ``dt``).
    label : str, keyword-only
    rtol, atol : float, keyword-only
        CVODES tolerances.

    Returns
    -------
    ProfileVerification

    Raises
    ------
    InputShapeError
        Knots of different lengths or not increasing.
    SolverError
        The car does not reach the end of the road (e.g. it stops), or CVODES fails.
    """
    cm = coupled_model(problem, exact)
    L = problem.length
    if speed is not None:
        v0 = number("speed", speed, positive=True)
        t_knots, a_knots = np.array([0.0, 1.0]), np.zeros(2)
        t_end = L / v0
    else:
        v0 = problem.entry_speed
        t_knots = np.asarray(t_knots, dtype=float).ravel()
        a_knots = np.asarray(a_knots, dtype=float).ravel()
        if t_knots.shape != a_knots.shape or t_knots.size < 2 or np.any(np.diff(t_knots) <= 0):
            raise InputShapeError("t_knots and a_knots must be equal-length arrays with strictly "
                                  "increasing t_knots")
        vel = v0 + np.concatenate([[0.0], np.cumsum(0.5 * (a_knots[1:] + a_knots[:-1])
                                                     * np.diff(t_knots))])
        dist = np.concatenate([[0.0], np.cumsum(0.5 * (vel[1:] + vel[:-1]) * np.diff(t_knots))])
        t_end = float(t_knots[-1] + max(0.0, L - dist[-1]) / max(vel[-1], 0.1))
    n = int(math.ceil((1.02 * t_end + 0.05) / dt))
    tg = dt * np.arange(n + 1)
    mid = tg[:-1] + 0.5 * dt
    acc = np.interp(mid, t_knots, a_knots, left=a_knots[0], right=0.0)
    acc[mid > t_knots[-1]] = 0.0
    acc = np.append(acc, 0.0)
    tic = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelValidityWarning)
        res = cm.simulate(speed=v0, t=tg, inputs={"accel_x": acc}, smooth=not exact, rtol=rtol,
                          atol=atol)
    wall = time.perf_counter() - tic
    d = np.asarray(res["vehicle_distance"])
    if d[-1] < L:
        raise SolverError(f"{label}: the car reached {d[-1]:.4g} m of {L:g} m (it stopped or "
                          "slowed down)", status="road_not_completed")
    k = int(np.searchsorted(d, L))
    T = float(tg[k - 1] + (L - d[k - 1]) / (d[k] - d[k - 1]) * dt)
    cut = res.window(float(tg[0]), float(tg[k]))
    cut.verdict = assess(cut, problem.passenger)
    pm = problem.passenger
    x_eq = pm.equilibrium().x
    ov = problem.cost.evaluate(problem.passenger_plant, cut, pm.p, x_eq, window=(0.0, T))
    v = np.asarray(cut["vehicle_speed"])
    a_used = acc[:k + 1]
    jerk = np.diff(np.interp(tg[:k + 1], t_knots, a_knots, right=0.0)) / dt
    rot = _rotation(cut)
    messages = []
    if rot > pm.max_rotation_deg:
        messages.append(f"{label}: a passenger body segment rotated {rot:.1f} deg (more than "
                        f"{pm.max_rotation_deg:g} deg): outside the passive model's validity")
        warnings.warn(messages[-1], ModelValidityWarning, stacklevel=2)
    v_exit = float(np.interp(L, d[:k + 1], v))
    index = ov.parts[problem.objective_label]
    return ProfileVerification(
        scenario=ROAD, objective=ov.value, breakdown=dict(ov.breakdown), result=cut,
        x_eq=x_eq, warnings=messages + list(cut.verdict.reasons), wall_time=wall,
        parts=dict(ov.parts),
        label=label, exact=bool(exact), travel_time=T, index=float(index),
        per_joint=_per_joint(ov.breakdown), entry_speed=float(v[0]), exit_speed=v_exit,
        speed_range=(float(v.min()), float(v.max())),
        accel_range=(float(a_used.min()), float(a_used.max())),
        jerk_range=(float(jerk.min()), float(jerk.max())) if jerk.size else (0.0, 0.0),
        jerk_max=float(np.abs(jerk).max()) if jerk.size else 0.0, max_rotation_deg=rot)


def constant_speed_drive(problem: SpeedProblem, travel_time: float | None = None, *,
                         speed: float | None = None, exact: bool = True,
                         dt: float = 1e-3) -> ProfileVerification:
    """The constant-speed drive over the problem's road with the given travel time (s)
    (speed ``length / travel_time``) or ``speed`` (m/s); a :class:`ProfileVerification`.

    Raises
    ------
    ParameterError
        Neither or both of ``travel_time`` and ``speed``, or a non-positive one.
    """
    if (travel_time is None) == (speed is None):
        raise ParameterError("give travel_time or speed")
    if speed is None:
        speed = problem.length / number("travel_time", travel_time, positive=True)
    return simulate_profile(problem, speed=speed, exact=exact, dt=dt,
                            label=f"constant {float(speed):.4g} m/s")
