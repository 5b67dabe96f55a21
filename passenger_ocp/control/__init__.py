"""Control design on the linearized passenger, half-car and coupled models.

* :class:`ActuatorLimits` (from :mod:`ridecore.actuators`) -- force, stroke and bandwidth
  limits of the actuators of ``PassengerModel(actuators=...)`` and
  ``vehicle.HalfCar(actuators=...)``;
* :mod:`~passenger_ocp.control.plant` -- :func:`control_plant` / :class:`ControlPlant`:
  minimal, stable, well-scaled python-control plants with named disturbance, control and
  performance signals (the zero-mode pitfall of the raw linearization handled);
* :mod:`~passenger_ocp.control.weighting` -- the ISO 2631-1 weightings as named
  python-control systems (:func:`iso_filter`) joined to plants by signal name
  (:func:`weight_outputs`);
* :mod:`~passenger_ocp.control.reduction` -- balanced truncation with its error bound
  (:func:`balanced_truncation`, needs ``slycot``);
* :mod:`~passenger_ocp.control.controller` -- :class:`Controller` (a named linear
  controller), :func:`closed_loop`, :func:`h2_norm`;
* :mod:`~passenger_ocp.control.skyhook` -- skyhook/groundhook baselines (:func:`skyhook`);
* :mod:`~passenger_ocp.control.lqr` -- LQR on the weighted plant (:func:`lqr`);
* :mod:`~passenger_ocp.control.synthesis` -- H2 output feedback (:func:`h2_synthesis`,
  needs ``slycot``) on the generalized plant (:func:`generalized_plant`);
* :mod:`~passenger_ocp.control.simulation` -- the controller on the exact nonlinear
  vehicle + passenger over a road, with saturation and sensor noise
  (:func:`simulate_closed_loop`);
* :mod:`~passenger_ocp.control.mpc` -- linear MPC with force and stroke constraints on a
  reduced discrete plant, QP by a CasADi conic plugin (:func:`mpc`, :class:`MPCLaw`);
* :mod:`~passenger_ocp.control.codegen` -- dependency-free C code of controllers and
  models with a test harness (:func:`export_c`, :func:`compile_harness`).

Walk-through: ``docs/control.md``.
"""

from ridecore.actuators import ActuatorLimits

from .codegen import (CExport, compile_harness, controller_function, export_c,
                      model_functions, run_harness)
from .controller import Controller, closed_loop, h2_norm, state_projection
from .lqr import lqr
from .mpc import MPCLaw, balancing_projection, mpc
from .plant import ControlPlant, control_plant, plant_inputs, plant_outputs
from .reduction import ReducedModel, balanced_truncation, hankel_singular_values
from .simulation import ClosedLoopRun, simulate_closed_loop
from .skyhook import skyhook
from .synthesis import generalized_plant, h2_synthesis
from .weighting import default_weighting, iso_filter, weight_outputs, weighted_name

__all__ = [
    "ActuatorLimits",
    "ControlPlant",
    "control_plant",
    "plant_inputs",
    "plant_outputs",
    "iso_filter",
    "weight_outputs",
    "default_weighting",
    "weighted_name",
    "ReducedModel",
    "balanced_truncation",
    "hankel_singular_values",
    "Controller",
    "closed_loop",
    "h2_norm",
    "state_projection",
    "skyhook",
    "lqr",
    "generalized_plant",
    "h2_synthesis",
    "ClosedLoopRun",
    "simulate_closed_loop",
    "mpc",
    "MPCLaw",
    "balancing_projection",
    "CExport",
    "controller_function",
    "model_functions",
    "export_c",
    "compile_harness",
    "run_harness",
]
