"""Standard input scenarios for the passenger model (seat-base velocity histories)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .errors import InputShapeError

if TYPE_CHECKING:
    from ridecore.response import TimeResponse

    from .model import PassengerModel

__all__ = ["heave_impulse", "impulse_input"]


def impulse_input(t: np.ndarray, *, area: float, duration: float,
                  axis: int = 0) -> np.ndarray:
    """A half-sine velocity pulse of the given ``area`` (m, or rad for pitch) on one input.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times (s).
    area : float
        Time integral of the pulse (the base displacement it produces), m or rad.
    duration : float
        Pulse length (s).
    axis : int
        0 heave, 1 cruise, 2 pitch.

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        The base velocities ``(heave_vel, cruise_vel, pitch_vel)`` at ``t``.
    """
    if not (duration > 0 and np.isfinite(area)):
        raise InputShapeError(f"need duration > 0 and a finite area, got {duration!r}, {area!r}")
    if axis not in (0, 1, 2):
        raise InputShapeError(f"axis must be 0 (heave), 1 (cruise) or 2 (pitch), got {axis!r}")
    u = np.zeros((t.size, 3))
    on = (t >= 0) & (t <= duration)
    u[on, axis] = area * np.pi / (2 * duration) * np.sin(np.pi * t[on] / duration)
    return u


def heave_impulse(model: PassengerModel, *, area: float = 1e-4, duration: float = 0.01,
                  t_end: float = 2.0, dt: float = 1e-3,
                  smooth: bool = False) -> tuple[TimeResponse, float]:
    """Response to a heave impulse at the seat base (paper Fig. 15).

    A half-sine heave-velocity pulse of area ``area`` (a base displacement step of
    ``area`` metres) is applied from the static equilibrium. Deviations divided by
    ``area`` are the response per unit impulse (small ``area`` keeps the response linear).

    Returns
    -------
    result : ridecore.TimeResponse
    area : float
    """
    t = np.arange(0.0, t_end + dt / 2, dt)
    u = impulse_input(t, area=area, duration=duration, axis=0)
    return model.simulate(t, u, smooth=smooth), area
