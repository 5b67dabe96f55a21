"""Seat and suspension designed together, over several weighted scenarios at once.

The combined problem is :func:`~passenger_ocp.ocp.suspension.suspension_problem` with
``with_seat=True``: the half-car's front/rear spring and damper rates and the seat
cushion (``k_seat``, ``b_seat``) are decision variables of one NLP, the car drives the
passenger one-way, and every scenario is transcribed as its own block of states that
shares the design and equilibrium variables. The objective is the weighted sum

.. math:: J = \\sum_s w_s J_s,

with ``J_s`` the time-averaged internal-displacement index (J) of scenario ``s`` and
``w_s`` its :attr:`Scenario.weight`; every path constraint (suspension travel, tyre
load, cushion travel) holds in every scenario. :func:`solve` re-simulates both designs on
every scenario with the exact models and reports ``J_s`` and the weighted total
(``DesignResult.per_scenario`` / ``objective``).

Default scenario set (:func:`combined_scenarios`): the 7 cm round-top road hump of
:func:`~passenger_ocp.ocp.suspension.default_road_scenario` at two speeds (6 and 9 m/s)
plus a short realization of an ISO 8608 class C random road at 10 m/s
(:func:`short_random_road_scenario`).

Choosing weights
----------------
The index is a time average, so scenarios of different severity differ by orders of
magnitude: over the default set the default car and seat give about 0.23 J and 0.36 J on
the two hump runs and 0.011 J on the class C road. A weight is "how much one second of
this scenario matters": with ``w = (1, 1, 10)`` (the default) the random road carries
about a quarter of the initial total, and raising its weight moves the optimum towards
the random-road design (lower random-road index, higher hump indices; tested).

Why a separate random-road scenario
-----------------------------------
:func:`~passenger_ocp.ocp.frequency.random_road_scenario` is made for the
frequency-domain design: a long realization whose time-domain check skips the start-up
transient with an averaging window, which the time-domain transcriptions do not support
(they average over the whole horizon). :func:`short_random_road_scenario` instead fades
the road in from zero elevation over the first metres, so that the run starts exactly
at the static state (car at rest relative to a level road) and the whole horizon counts.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError
from ._checks import positive
from .scenarios import road_scenario
from .solve import solve
from .suspension import default_road_scenario, suspension_problem

if TYPE_CHECKING:
    from .options import IpoptOptions
    from .problem import DesignProblem
    from .progress import Progress
    from .result import DesignResult
    from .scenarios import Scenario
    from .transcription import Transcription

__all__ = ["short_random_road_scenario", "hump_duration", "combined_scenarios",
           "combined_problem", "design_combined", "COMBINED_WEIGHTS"]

#: Default scenario weights of :func:`combined_scenarios`: hump at 6 m/s, hump at 9 m/s,
#: class C random road at 10 m/s.
COMBINED_WEIGHTS = (1.0, 1.0, 10.0)


def short_random_road_scenario(road_class: str = "C", *, speed: float = 10.0,
                               duration: float = 2.0, seed: int = 1, fade: float = 3.0,
                               band: tuple[float, float] = (0.011, 2.83), dt: float = 1e-3,
                               weight: float = 1.0, name: str | None = None) -> Scenario:
    """A short ISO 8608 random-road run for the time-domain transcriptions.

    A realization of :func:`vehicle.iso8608` (generated 200 m long or longer, so that its
    spectrum is resolved down to 0.005 cycles/m, of which the run uses the first
    ``speed * duration`` metres) multiplied by a half-cosine fade-in from 0 to 1 over the
    first ``fade`` metres. Both tyres start on level road at zero elevation (the rear one
    a wheelbase behind the profile's start, where the profile is held at its first
    value), so the static state is the exact initial condition.

    Parameters
    ----------
    road_class : str
        ISO 8608 class 'A'..'H' (geometric-mean ``G_d(n0)``, waviness 2).
    speed : float
        Constant forward speed (m/s).
    duration : float
        Horizon (s).
    seed : int
        Seed of the realization.
    fade : float
        Fade-in length (m, > 0).
    band : (float, float)
        Spatial-frequency band of the road (cycles/m), default ISO 8608's 0.011-2.83.
    dt : float
        Sample step of the scenario (s).
    weight : float
        Scenario weight.
    name : str, optional
        Default ``'iso8608_<class>_<speed>mps_<duration>s'``.

    Returns
    -------
    Scenario
        Road inputs for :class:`~passenger_ocp.ocp.plants.VehiclePassengerPlant`, with
        ``speed`` set and no averaging window.

    Raises
    ------
    ParameterError
        Non-positive speed, duration or fade, or a fade longer than the distance driven.
    """
    import vehicle

    speed = positive("speed", speed)
    duration = positive("duration", duration)
    fade = positive("fade", fade)
    if fade >= speed * duration:
        raise ParameterError(f"fade {fade:g} m must be shorter than the distance driven, "
                             f"speed * duration = {speed * duration:g} m")
    length = max(200.0, speed * duration + 10.0)
    road = vehicle.iso8608(road_class, length=length, seed=int(seed), band=band)
    x, z = np.asarray(road.x), np.asarray(road.z)
    ramp = np.clip(x / fade, 0.0, 1.0)
    z = z * (0.5 - 0.5 * np.cos(np.pi * ramp))
    profile = vehicle.SampledProfile(x, z)
    return road_scenario(profile, speed=speed, duration=duration, dt=dt, lead=0.0,
                         weight=weight,
                         name=name or f"iso8608_{road_class.upper()}_{speed:g}mps_{duration:g}s")


def hump_duration(speed: float, *, length: float = 3.7, lead: float = 0.2,
                  settle: float = 0.4) -> float:
    """Horizon (s) of a hump run: the rear tyre leaves the hump, then ``settle`` s.

    ``lead + (length + wheelbase) / speed + settle`` with the default car's wheelbase
    (2.814 m), rounded up to 0.1 s.
    """
    import vehicle

    prm = vehicle.HalfCarParameters()
    speed = positive("speed", speed)
    t = float(lead) + (float(length) + prm.a + prm.b) / speed + float(settle)
    return math.ceil(t * 10.0 - 1e-9) / 10.0


def combined_scenarios(*, hump_speeds: Sequence[float] = (6.0, 9.0),
                       weights: Sequence[float] = COMBINED_WEIGHTS, hump_height: float = 0.07,
                       hump_length: float = 3.7, road_class: str | None = "C",
                       road_speed: float = 10.0, road_duration: float = 2.0,
                       road_seed: int = 1, road_band: tuple[float, float] = (0.011, 2.83),
                       settle: float = 0.4) -> list[Scenario]:
    """The default scenario set of the combined design.

    Parameters
    ----------
    hump_speeds : sequence of float
        Speeds (m/s) of the round-top hump runs (:func:`default_road_scenario`, horizon
        :func:`hump_duration`).
    weights : sequence of float
        One weight per hump run, then the random road's (``len(hump_speeds) + 1``).
    hump_height, hump_length : float
        Hump size (m).
    road_class, road_speed, road_duration, road_seed, road_band
        The random road (:func:`short_random_road_scenario`); ``road_class=None`` leaves
        it out (then ``weights`` has one entry per hump run).
    settle : float
        Time after the rear tyre leaves the hump (s).

    Returns
    -------
    list of Scenario
    """
    hump_speeds = tuple(float(v) for v in hump_speeds)
    weights = tuple(weights)
    n = len(hump_speeds) + (road_class is not None)
    if len(weights) != n:
        raise ParameterError(f"weights must have {n} entries (one per hump speed"
                             + (", then the random road" if road_class is not None else "")
                             + f"), got {len(weights)}: {weights!r}")
    out = []
    for v, w in zip(hump_speeds, weights):
        out.append(default_road_scenario(
            speed=v, length=hump_length, height=hump_height,
            duration=hump_duration(v, length=hump_length, settle=settle), weight=w,
            name=f"hump_{hump_height * 100:g}cm_{v:g}mps"))
    if road_class is not None:
        out.append(short_random_road_scenario(road_class, speed=road_speed,
                                              duration=road_duration, seed=road_seed,
                                              band=road_band, weight=weights[-1]))
    return out


def combined_problem(*, scenarios: Sequence[Scenario] | None = None,
                     variables: Sequence[str] | Mapping[str, tuple[float, ...]] | None = None,
                     seat_variables: Sequence[str] = ("k_seat", "b_seat"),
                     **suspension_kwargs: Any) -> DesignProblem:
    """Seat + suspension :class:`DesignProblem` over several weighted scenarios.

    Parameters
    ----------
    scenarios : sequence of Scenario, optional
        Road scenarios (default :func:`combined_scenarios`).
    variables, seat_variables
        As in :func:`~passenger_ocp.ocp.suspension.suspension_problem` (default: ``k_f``,
        ``c_f``, ``k_r``, ``c_r``, ``k_seat``, ``b_seat``).
    **suspension_kwargs
        ``travel_limit`` (m), ``tyre_load_margin``, ``cushion_limit`` (m), ``objective``,
        ``car``, ``passenger``, ``form``: see ``suspension_problem``.

    Returns
    -------
    DesignProblem
    """
    if "with_seat" in suspension_kwargs:
        raise ParameterError("combined_problem always designs the seat; use "
                             "suspension_problem(with_seat=False) for the suspension alone")
    if scenarios is None:
        scenarios = combined_scenarios()
    return suspension_problem(variables=variables, with_seat=True,
                              seat_variables=seat_variables, scenarios=scenarios,
                              **suspension_kwargs)


def design_combined(*, transcription: Transcription | str | None = None,
                    options: IpoptOptions | None = None,
                    callback: Callable[[int, float], Any] | None = None,
                    progress: Progress | None = None, **problem_kwargs: Any) -> DesignResult:
    """Build :func:`combined_problem` from ``problem_kwargs`` and :func:`solve` it
    (``transcription``, ``options``, ``callback`` and ``progress`` as in :func:`solve`).

    Returns
    -------
    DesignResult
    """
    return solve(combined_problem(**problem_kwargs), transcription, options, callback=callback,
                 progress=progress)
