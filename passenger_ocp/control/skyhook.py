"""Skyhook and groundhook baselines for the active seat and the active suspension.

Fully active forms (the actuator can push and pull; its saturation is in the model):

* seat skyhook: ``F_seat = -c_seat v_seat``, with ``v_seat`` the absolute vertical velocity
  of the seat mass (a damper to the sky on the seat);
* suspension skyhook: ``F_a = -c_sky v_att,a``, with ``v_att`` the absolute vertical velocity
  of the body at axle ``a`` (``v_body + lever * pitch_rate``, lever ``+a`` front, ``-b``
  rear);
* groundhook: ``F_a = +c_ground v_wheel,a`` (a damper from the wheel to the ground; the
  actuator force acts downward on the wheel).

The absolute velocities are what an accelerometer gives after integration, so each is
estimated from the measured acceleration by a leaky integrator ``1 / (s + 2 pi f_c)``
(``cutoff`` ``f_c``, default 0.1 Hz): an ideal integrator would add a pole at 0 and drift.
Measurements: ``seat_acc_z`` (passenger output), ``body_acc_z``, ``body_acc_pitch``,
``wheel_acc_f``, ``wheel_acc_r`` (half-car outputs), prefixed in coupled plants; they must be
outputs of the plant. Below ``f_c`` the controller acts less than the ideal skyhook.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ridecore.model import finite_number

from ..errors import SignalError
from .controller import Controller, _check_controls

if TYPE_CHECKING:
    from .plant import ControlPlant

__all__ = ["skyhook"]


def _lever(plant, axle):
    model = plant.model
    params = model.car.params if hasattr(model, "car") else model.params
    return params.a if axle == "front" else -params.b


def skyhook(plant: ControlPlant, *, seat: float = 0.0, sky: float = 0.0, ground: float = 0.0,
            cutoff: float = 0.1) -> Controller:
    """Skyhook / groundhook controller for the plant's actuators.

    Parameters
    ----------
    plant : ControlPlant
        With controls among ``seat_force``, ``front_force``, ``rear_force`` (prefixed in
        coupled plants) and the measurements above among its outputs.
    seat : float, keyword-only
        Skyhook damping of the seat, ``c_seat`` (N s/m).
    sky, ground : float, keyword-only
        Skyhook and groundhook damping of each suspension actuator (N s/m, axle values).
    cutoff : float, keyword-only
        Corner frequency of the leaky integrators (Hz), > 0.

    Returns
    -------
    Controller
        One state per estimated velocity; ``report`` holds the gains.

    Raises
    ------
    SignalError
        A control that is not an actuator force, or a measurement that is not an output of
        the plant (the message names the outputs to add).
    ParameterError
        Negative gains or a non-positive cutoff.
    """
    import control

    _check_controls(plant)
    c_seat = finite_number("seat", seat, nonneg=True)
    c_sky = finite_number("sky", sky, nonneg=True)
    c_gnd = finite_number("ground", ground, nonneg=True)
    wc = 2.0 * math.pi * finite_number("cutoff", cutoff, positive=True)
    coupled = hasattr(plant.model, "car")
    vp = "vehicle_" if coupled else ""
    pp = "passenger_" if coupled else ""
    # one velocity estimate per control: (combination of measured accelerations, gain)
    combos = []
    for c in plant.controls:
        short = c.split("_", 1)[1] if coupled else c
        if short == "seat_force":
            combos.append(({f"{pp}seat_acc_z": 1.0}, -c_seat))
        elif short in ("front_force", "rear_force"):
            axle = short.split("_")[0]
            lever = _lever(plant, axle)
            combos.append(({f"{vp}body_acc_z": 1.0, f"{vp}body_acc_pitch": lever}, -c_sky))
            combos.append(({f"{vp}wheel_acc_{axle[0]}": 1.0}, c_gnd))
        else:
            raise SignalError(f"skyhook drives actuator forces (seat_force, front_force, "
                              f"rear_force); the plant's control {c!r} is not one")
    meas = []
    for comb, _ in combos:
        for n in comb:
            if n not in meas:
                meas.append(n)
    missing = [n for n in meas if n not in plant.outputs]
    if missing:
        raise SignalError(f"skyhook measures {', '.join(missing)}: add them to the plant's "
                          f"outputs (control_plant(..., outputs=[..., {missing[0]!r}]))")
    n = len(combos)
    A = -wc * np.eye(n)
    B = np.zeros((n, len(meas)))
    C = np.zeros((len(plant.controls), n))
    row = 0
    k = 0
    for c in plant.controls:
        short = c.split("_", 1)[1] if coupled else c
        for _ in range(1 if short == "seat_force" else 2):
            comb, gain = combos[k]
            for name, coef in comb.items():
                B[k, meas.index(name)] = coef
            C[row, k] = gain
            k += 1
        row += 1
    sys = control.ss(A, B, C, np.zeros((len(plant.controls), len(meas))), inputs=meas,
                     outputs=list(plant.controls), states=[f"v_est_{i}" for i in range(n)],
                     name="skyhook")
    report = {"seat": c_seat, "sky": c_sky, "ground": c_gnd, "cutoff_hz": float(cutoff)}
    return Controller(sys, tuple(meas), tuple(plant.controls), "skyhook", report, plant)
