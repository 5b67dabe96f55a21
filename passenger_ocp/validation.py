"""One validation path for numeric parameter vectors ``p`` of the passenger model.

:func:`validate_p` is what :meth:`PassengerModel.equilibrium`, ``simulate``,
``linearize`` and the OCP verification use for a ``p`` given as an array (a
:class:`~passenger_ocp.parameters.PassengerParameters` is checked when it is built):
every entry finite, real (booleans are not numbers), masses and inertias > 0, stiffness
and damping >= 0, gravity > 0, the recline angle in radians, a cushion stiff enough to
carry the passenger with at most :data:`MAX_STATIC_SAG` of static sag.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from .errors import InputShapeError, ParameterError

__all__ = ["validate_p", "MAX_RECLINE_RAD", "MAX_STATIC_SAG", "MAX_ENGAGE", "static_sag",
           "check_engage"]

#: Largest |beta| (rad) accepted for the backrest recline: 60 deg. A larger value is
#: almost certainly given in degrees.
MAX_RECLINE_RAD = math.radians(60.0)


#: Largest static sag of the hip cushion (m) under the passenger's and the seat mass's
#: weight: 0.2 m, deeper than a car-seat cushion is thick (about 0.1 m), so a stiffness
#: giving more is a mistake (e.g. N/mm or kN/m read as N/m). The paper's 80 kN/m sags
#: 6.5 mm; the seat design's softest bound (20 kN/m) 26 mm.
MAX_STATIC_SAG = 0.2

#: Largest equilibrium engage margin (m): the deformation at which one-sided elements
#: (backrest pads, muscles) are held at rest. 20 mm, four times the default 5 mm, is a
#: 400 N lean force per pad with the default 20 kN/m pads (the passenger's weight is
#: 517 N); 1 m would be 20 kN per pad.
MAX_ENGAGE = 0.02

_WEIGHT_MASSES = ("m_pelvis", "m_L5", "m_L4", "m_L3", "m_L2", "m_L1", "m_thorax", "m_head",
                  "m_seat")


def static_sag(p: np.ndarray | Sequence[float], names: Sequence[str]) -> float | None:
    """Static sag (m) of the hip cushion, ``g * (body + seat mass) / k_seat``, of a
    parameter vector (``inf`` for ``k_seat = 0``; None when ``names`` lacks an entry)."""
    idx = {n: i for i, n in enumerate(names)}
    if "k_seat" not in idx or "g" not in idx or any(m not in idx for m in _WEIGHT_MASSES):
        return None
    weight = float(p[idx["g"]]) * sum(float(p[idx[m]]) for m in _WEIGHT_MASSES)
    k = float(p[idx["k_seat"]])
    return weight / k if k > 0 else math.inf


def _kind(name):
    if name.startswith(("m_", "I_", "mmax_postural_", "max_force_", "bandwidth_")) or name in (
            "g", "tau_postural", "tau_activation_postural"):
        return "pos"
    if name == "beta":
        return "angle"
    return "nonneg"


def validate_p(p: ArrayLike, names: Sequence[str]) -> np.ndarray:
    """``p`` as a float array, checked entry by entry.

    Parameters
    ----------
    p : array_like
        Parameter vector, one entry per name.
    names : sequence of str
        The model's ``p_names``.

    Returns
    -------
    numpy.ndarray
        ``p`` as float64, shape ``(len(names),)``.

    Raises
    ------
    InputShapeError
        Wrong size or a non-numeric array.
    ParameterError
        Naming the first offending entry and its value: not finite, a boolean, a mass or
        inertia <= 0, a negative stiffness or damping, a recline beyond
        :data:`MAX_RECLINE_RAD` (with a hint when it looks like degrees), a cushion
        stiffness ``k_seat`` whose static sag exceeds :data:`MAX_STATIC_SAG` (the message
        gives the sag and the smallest plausible stiffness).
    """
    arr = np.asarray(p)
    if arr.dtype == bool:
        raise ParameterError("p must be numbers, got a boolean array")
    if arr.dtype == object:
        for name, v in zip(names, arr.ravel()):
            if isinstance(v, (bool, np.bool_)):
                raise ParameterError(f"parameter {name!r} must be a number, got {v!r}")
    try:
        arr = np.asarray(arr, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputShapeError("p must be an array of numbers") from None
    if arr.shape != (len(names),):
        raise InputShapeError(f"p must have {len(names)} entries, got shape {arr.shape}")
    for name, v in zip(names, arr.tolist()):
        if not math.isfinite(v):
            raise ParameterError(f"parameter {name!r} must be finite, got {v!r}")
        kind = _kind(name)
        if kind == "pos" and v <= 0.0:
            raise ParameterError(f"parameter {name!r} must be > 0, got {v!r}")
        if kind == "nonneg" and v < 0.0:
            raise ParameterError(f"parameter {name!r} must be >= 0, got {v!r}")
        if kind == "angle" and abs(v) > MAX_RECLINE_RAD:
            hint = (f" (it looks like degrees: {v:g} deg = {math.radians(v):.4g} rad)"
                    if abs(v) <= 90.0 else "")
            raise ParameterError(f"parameter {name!r} is an angle in rad within +-"
                                 f"{MAX_RECLINE_RAD:.4g} rad (60 deg), got {v!r}{hint}")
    sag = static_sag(arr, names)
    if sag is not None and sag > MAX_STATIC_SAG:
        k = float(arr[list(names).index("k_seat")])
        weight = k * sag if math.isfinite(sag) else None
        what = (f"a static cushion sag of {sag:.4g} m under the {weight:.4g} N weight"
                if weight is not None else "no static support (the cushion has no stiffness)")
        least = static_sag(np.where(np.asarray(names) == "k_seat", 1.0, arr), names)
        raise ParameterError(f"parameter 'k_seat' = {k!r} N/m gives {what}; the sag must be "
                             f"at most {MAX_STATIC_SAG:g} m, i.e. k_seat >= "
                             f"{least / MAX_STATIC_SAG:.4g} N/m")
    return arr


def check_engage(engage: float) -> float:
    """``engage`` (m) as a float in ``[0, MAX_ENGAGE]``.

    Raises
    ------
    InputShapeError
        Not a finite number >= 0 (booleans are not numbers).
    ParameterError
        Larger than :data:`MAX_ENGAGE` (the message gives the pad force it would mean
        with the default pads).
    """
    if isinstance(engage, (bool, np.bool_)) or not isinstance(
            engage, (int, float, np.floating, np.integer)) \
            or not (math.isfinite(engage) and engage >= 0.0):
        raise InputShapeError(f"engage must be a deformation >= 0 in metres, got {engage!r}")
    if engage > MAX_ENGAGE:
        raise ParameterError(f"engage = {engage!r} m holds every backrest pad and muscle "
                             f"{engage * 1e3:g} mm deformed at rest ({20e3 * engage:.0f} N per "
                             f"pad with the default 20 kN/m pads); the largest accepted is "
                             f"{MAX_ENGAGE:g} m ({MAX_ENGAGE * 1e3:g} mm)")
    return float(engage)
