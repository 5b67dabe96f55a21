"""Suspension (and seat) design: half-car springs and dampers for the passenger's comfort.

Plant: :class:`~passenger_ocp.ocp.plants.VehiclePassengerPlant` -- the default
:class:`vehicle.HalfCar` (tyre contact blended over 1 mm inside the NLP, exact in the
verification) driving the passenger one-way through ``HalfCar.seat_velocity``.

Design variables (default bounds :data:`SUSPENSION_VARIABLES`): front and rear spring
rates ``k_f``, ``k_r`` (N/m, at the wheel) and damper rates ``c_f``, ``c_r`` (N s/m);
with ``with_seat=True`` also the seat cushion (``k_seat``, ``b_seat``).

Constraints, at every time point of every scenario:

* suspension travel ``|susp_travel_f|, |susp_travel_r| <= travel_limit`` (m, from the
  static position; default 0.07 m = the default bump-stop gap);
* no tyre lift-off with margin: ``tyre_load_f >= tyre_load_margin * W_f`` and likewise
  rear (``W`` = static axle load; default margin 0.1 -- a dynamic tyre-load limit);
* with the seat: the cushion compression limit of :mod:`passenger_ocp.ocp.seat`.

The vehicle's static state does not depend on its spring rates (the static preload is
built into :class:`vehicle.HalfCar`), so the equilibrium block is the passenger's.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from ..errors import ParameterError
from .plants import VehiclePassengerPlant
from .objectives import ComfortObjective
from .problem import DesignProblem, DesignVariable, PathConstraint
from .scenarios import road_scenario
from .seat import SEAT_OPTIONAL, SEAT_VARIABLES

if TYPE_CHECKING:
    import vehicle

    from ..model import PassengerModel
    from .objectives import Objective
    from .scenarios import Scenario

__all__ = ["SUSPENSION_VARIABLES", "suspension_problem", "default_road_scenario"]

#: Default suspension design variables and bounds (the car's defaults: k_f 39920,
#: k_r 35000 N/m, c_f 2580, c_r 3240 N s/m).
SUSPENSION_VARIABLES = {
    "k_f": (15e3, 120e3),
    "c_f": (500.0, 8000.0),
    "k_r": (15e3, 120e3),
    "c_r": (500.0, 8000.0),
}


def default_road_scenario(*, speed: float = 8.0, length: float = 3.7, height: float = 0.07,
                          duration: float = 2.5, lead: float = 0.2, shape: str = "circular",
                          name: str | None = None, weight: float = 1.0) -> Scenario:
    """Road inputs of the default obstacle for :class:`VehiclePassengerPlant`: a round-top
    road hump (:class:`vehicle.CircularHump`) 3.7 m long and 7 cm high at 8 m/s (29 km/h),
    reached 0.2 s after the start; 2.5 s.

    (The seat problem's sharper 3 cm, 0.5 m bump at 10 m/s lifts the default car's rear
    tyre off the road for every damper rate within :data:`SUSPENSION_VARIABLES`: with the
    tyre-load constraint that problem is infeasible, which IPOPT reports.)
    """
    import vehicle

    cls = {"circular": vehicle.CircularHump, "cosine": vehicle.CosineBump}.get(shape)
    if cls is None:
        raise ParameterError(f"shape must be 'circular' or 'cosine', got {shape!r}")
    road = cls(start=speed * lead, length=length, height=height)
    return road_scenario(road, speed=speed, duration=duration, name=name or
                         f"road_{shape}_{height * 100:g}cm_{speed:g}mps", weight=weight)


def suspension_problem(*, variables: Sequence[str]
                       | Mapping[str, tuple[float, ...] | DesignVariable] | None = None,
                       with_seat: bool = False,
                       seat_variables: Sequence[str] = ("k_seat", "b_seat"),
                       travel_limit: float = 0.07, tyre_load_margin: float = 0.1,
                       cushion_limit: float = 0.02,
                       scenarios: Scenario | Sequence[Scenario] | None = None,
                       objective: Objective | None = None, car: vehicle.HalfCar | None = None,
                       passenger: PassengerModel | None = None,
                       form: str = "nonlinear") -> DesignProblem:
    """The suspension (+ seat) :class:`DesignProblem`.

    Parameters
    ----------
    variables : None, sequence of str or mapping, keyword-only
        Vehicle design variables (names without prefix): ``None`` = all of
        :data:`SUSPENSION_VARIABLES`; names take the default bounds; a mapping gives
        ``{name: (lower, upper[, initial])}``.
    with_seat : bool
        Also design the seat (``seat_variables`` with the seat defaults' bounds) and
        limit the cushion compression to ``cushion_limit``.
    travel_limit : float
        Largest suspension travel magnitude (m).
    tyre_load_margin : float
        Smallest tyre load as a fraction of the static axle load (0 <= margin < 1).
    scenarios : Scenario or sequence, optional
        Road scenarios (:func:`road_scenario`); default :func:`default_road_scenario`.
    objective : Objective, optional
    car : vehicle.HalfCar, optional
    passenger : PassengerModel, optional
    form : {'nonlinear', 'linear'}
        Passenger form in the NLP.
    """
    import vehicle

    plant = VehiclePassengerPlant(car, passenger, form=form)
    if variables is None:
        var = dict(SUSPENSION_VARIABLES)
    elif isinstance(variables, Mapping):
        var = dict(variables)
    else:
        var = {}
        for n in variables:
            if n not in SUSPENSION_VARIABLES:
                raise ParameterError(f"no default bounds for {n!r}; give a mapping or one of "
                                     f"{', '.join(SUSPENSION_VARIABLES)}")
            var[n] = SUSPENSION_VARIABLES[n]
    if with_seat:
        for n in seat_variables:
            b = SEAT_VARIABLES.get(n, SEAT_OPTIONAL.get(n))
            if b is None:
                raise ParameterError(f"no default bounds for seat variable {n!r}")
            var.setdefault(n, b)
    for name, v in (("travel_limit", travel_limit), ("cushion_limit", cushion_limit)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise ParameterError(f"{name} must be a positive length (m), got {v!r}")
    if isinstance(tyre_load_margin, bool) or not isinstance(tyre_load_margin, (int, float)) \
            or not 0 <= tyre_load_margin < 1:
        raise ParameterError(f"tyre_load_margin must be in [0, 1), got {tyre_load_margin!r}")
    car_p = plant.car.params
    L = car_p.a + car_p.b
    W_f = car_p.m_s * car_p.g * car_p.b / L + car_p.m_uf * car_p.g
    W_r = car_p.m_s * car_p.g * car_p.a / L + car_p.m_ur * car_p.g
    cons = [PathConstraint("susp_travel_f", lower=-travel_limit, upper=travel_limit),
            PathConstraint("susp_travel_r", lower=-travel_limit, upper=travel_limit)]
    if tyre_load_margin > 0:
        cons += [PathConstraint("tyre_load_f", lower=tyre_load_margin * W_f),
                 PathConstraint("tyre_load_r", lower=tyre_load_margin * W_r)]
    if with_seat:
        cons.append(PathConstraint("cushion_q", lower=0.0, upper=float(cushion_limit),
                                   name="seat_travel"))
    if scenarios is None:
        scenarios = [default_road_scenario()]
    del vehicle
    return DesignProblem(plant=plant,
                         variables=[v if isinstance(v, DesignVariable) else DesignVariable(n, *v)
                                    for n, v in var.items()],
                         scenarios=scenarios,
                         objective=objective if objective is not None else ComfortObjective(),
                         constraints=cons)
