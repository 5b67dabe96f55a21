"""Time simulation of the half-car alone over a road (CasADi CVODES integrator).

The road is evaluated symbolically inside the ODE from the ``distance`` state (the model
is built with ``HalfCar(params, road=road)``), so the tyres see the road at the exact
travelled distance at every integrator step. :func:`simulate` builds the model and calls
:meth:`vehicle.HalfCar.simulate`, which does the work.

Example
-------
>>> from vehicle import roads, simulate
>>> res = simulate(roads.CircularHump(start=5.0), speed=8.0, t_end=3.0)
>>> bool(res['body_acc_z'].max() > 0)
True
"""

from __future__ import annotations

from typing import Any

from ridecore.errors import InputShapeError
from ridecore.response import TimeResponse

from .halfcar import HalfCar
from .parameters import HalfCarParameters
from .roads import RoadProfile

__all__ = ["simulate"]


def simulate(road: RoadProfile | None = None, *, params: HalfCarParameters | None = None,
             model: HalfCar | None = None, **options: Any) -> TimeResponse:
    """Simulate the half-car over a road with CVODES.

    Parameters
    ----------
    road : RoadProfile, optional
        The road (default flat). Not with ``model`` (its road is used).
    params : HalfCarParameters, optional
        Vehicle parameters (default :class:`HalfCarParameters`). Not with ``model``.
    model : HalfCar, optional
        A prebuilt model.
    **options
        The keyword arguments of :meth:`vehicle.HalfCar.simulate` (``speed``, ``t`` or
        ``t_end``/``dt``, ``start``, ``x0``, ``inputs``, ``p``, ``smooth``, ``rtol``,
        ``atol``, ``max_step``, ``max_num_steps``, ``max_restarts``).

    Returns
    -------
    ridecore.TimeResponse

    Raises
    ------
    InputShapeError
        Bad arguments (see :meth:`vehicle.HalfCar.simulate`), or ``model`` together with
        ``road`` or ``params``.
    """
    if model is not None:
        if not isinstance(model, HalfCar):
            raise InputShapeError(f"model must be a HalfCar, got {type(model).__name__}")
        if road is not None or params is not None:
            raise InputShapeError("give either model, or road/params, not both")
    else:
        if road is not None and not isinstance(road, RoadProfile):
            raise InputShapeError(f"road must be a RoadProfile, got {road!r}")
        model = HalfCar(HalfCarParameters() if params is None else params, road=road)
    return model.simulate(**options)
