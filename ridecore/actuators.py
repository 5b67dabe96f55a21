"""Force actuators of the models: limits and the force law shared by vehicle and passenger.

An actuator ``a`` is a force between two bodies of a model (the seat base and the seat mass
of the passenger, the sprung and unsprung masses of a half-car axle). It adds, appended
after the model's own signals so that no base index moves:

* the input ``<a>_force`` (N): the commanded force, positive pushing the two bodies apart;
* the output ``<a>_actuator_force`` (N): the force actually applied;
* with a finite bandwidth, the state ``<a>_actuator_lag`` (N), the applied force of a
  first-order lag ``d f/dt = 2 pi f_bw (sat(u) - f)``;
* the parameters ``max_force_<a>_actuator`` (N) and ``bandwidth_<a>_actuator`` (Hz), when
  the corresponding limit is set (entries of the model's ``p``, so they can be changed per
  evaluation).

Force law
---------
``sat(u) = min(max(u, -F_max), F_max)`` (exact form; the smooth form blends the two
corners over ``0.1 %`` of ``F_max`` with a C1 quadratic, exact outside). Without a
bandwidth the applied force is ``sat(u)``; with one it is the lag state, whose input is
``sat(u)``, so ``|f| <= F_max`` at all times. At ``u = 0`` the slope is 1: the
linearization does not see the saturation.

The stroke limit is not part of the dynamics (the models have no end stops): it is the
bound that controllers must respect on the actuator's travel (the model names the travel
signal), and it scales the travel in the control-design models
(:mod:`passenger_ocp.control`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import casadi as ca
import numpy as np

from .errors import ParameterError

__all__ = ["ActuatorLimits", "ActuatorSet", "saturate"]


def _field(default, symbol, unit, source, doc):
    return dataclasses.field(default=default, metadata={
        "symbol": symbol, "unit": unit, "source": source, "doc": doc})


@dataclasses.dataclass(frozen=True)
class ActuatorLimits:
    """Limits of one force actuator.

    Parameters
    ----------
    max_force : float or None
        Largest force magnitude ``F_max`` (N); the commanded force saturates at
        ``+-F_max``. None: no saturation.
    max_stroke : float or None
        Largest travel of the actuator from the static equilibrium ``s_max`` (m), in either
        direction: a bound for controllers and the scale of the travel in control-design
        models; the dynamics do not enforce it. None: no bound.
    bandwidth : float or None
        Corner frequency ``f_bw`` (Hz) of a first-order lag from the commanded to the
        applied force (one state, ``<actuator>_actuator_lag``). None: an ideal force
        source (no state).

    Raises
    ------
    ParameterError
        A limit that is not None and not a positive finite number (named, with its value).

    Examples
    --------
    >>> ActuatorLimits(max_force=800.0, max_stroke=0.02, bandwidth=15.0).time_constant
    0.01061032953945969
    """

    max_force: float | None = _field(None, "F_max", "N", "user", "Force saturation.")
    max_stroke: float | None = _field(None, "s_max", "m", "user",
                                      "Travel bound from the static equilibrium.")
    bandwidth: float | None = _field(None, "f_bw", "Hz", "user",
                                     "Corner frequency of the force lag.")

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) \
                    or not math.isfinite(v) or v <= 0:
                raise ParameterError(f"actuator limit {f.name} must be None or a positive "
                                     f"finite number in {f.metadata['unit']}, got {v!r}")
            object.__setattr__(self, f.name, float(v))

    @property
    def time_constant(self) -> float | None:
        """``1 / (2 pi f_bw)`` (s), or None without a bandwidth."""
        return None if self.bandwidth is None else 1.0 / (2.0 * math.pi * self.bandwidth)

    def replace(self, **changes: float | None) -> ActuatorLimits:
        """A copy with some limits changed (validated)."""
        return dataclasses.replace(self, **changes)


def saturate(u: ca.SX, limit: ca.SX | float, width: float = 0.0) -> ca.SX:
    """``u`` clipped to ``[-limit, limit]`` (CasADi expression).

    Parameters
    ----------
    u, limit : casadi expression (``limit`` may be a float)
        Value and limit (``limit > 0``).
    width : float
        ``0``: exact clip. ``> 0``: the corners are blended over ``+-width * limit`` with a
        C1 quadratic (exact where ``| |u| - limit | >= width * limit``).
    """
    if width == 0.0:
        return ca.fmin(ca.fmax(u, -limit), limit)
    e = width * limit

    def pos(x):
        return ca.if_else(x <= -e, 0, ca.if_else(x >= e, x, (x + e) ** 2 / (4.0 * e)))

    return u - pos(u - limit) + pos(-u - limit)


#: Relative width of the saturation corners in the smooth form.
SMOOTH_WIDTH = 1e-3


class ActuatorSet:
    """The actuators of one model: names, parameters and the symbolic force law.

    Parameters
    ----------
    actuators : None, sequence of str or mapping
        None or ``()``: no actuator. A sequence of names from ``allowed`` (their default
        limits), or ``{name: ActuatorLimits or None}`` (None: the default limits).
    allowed : mapping
        ``{name: default ActuatorLimits}`` of the actuators the model has.
    owner : str
        The model's name, for error messages.

    Raises
    ------
    ParameterError
        Unknown or repeated actuator names, or limits that are not ``ActuatorLimits``
        (the message names the value and lists the valid names).
    """

    def __init__(self, actuators: Sequence[str] | Mapping[str, ActuatorLimits | None] | None,
                 allowed: Mapping[str, ActuatorLimits], owner: str) -> None:
        self.owner = owner
        if actuators is None:
            actuators = ()
        if isinstance(actuators, str):
            raise ParameterError(f"{owner} actuators must be a tuple of names "
                                 f"({', '.join(allowed)}) or a mapping name -> "
                                 f"ActuatorLimits, got the string {actuators!r}")
        if isinstance(actuators, Mapping):
            items = list(actuators.items())
        elif isinstance(actuators, Sequence):
            items = [(a, None) for a in actuators]
        else:
            raise ParameterError(f"{owner} actuators must be a tuple of names "
                                 f"({', '.join(allowed)}) or a mapping name -> "
                                 f"ActuatorLimits, got {actuators!r}")
        names = [a for a, _ in items]
        for a, lim in items:
            if a not in allowed:
                raise ParameterError(f"unknown {owner} actuator {a!r}; valid actuators: "
                                     f"{', '.join(allowed)}")
            if lim is not None and not isinstance(lim, ActuatorLimits):
                raise ParameterError(f"limits of the {owner} actuator {a!r} must be an "
                                     f"ActuatorLimits or None, got {lim!r}")
        if len(set(names)) != len(names):
            raise ParameterError(f"{owner} actuators must not repeat, got {names}")
        given = dict(items)
        #: ``{name: ActuatorLimits}`` in the model's order.
        self.limits: dict[str, ActuatorLimits] = {a: given[a] or allowed[a]
                                                  for a in allowed if a in given}
        self.names = tuple(self.limits)

    def __bool__(self):
        return bool(self.names)

    def __len__(self):
        return len(self.names)

    def __repr__(self):
        return f"ActuatorSet({self.limits!r})"

    # ---- names ---------------------------------------------------------------------------
    def input_names(self) -> tuple[str, ...]:
        """``('<a>_force', ...)``: commanded forces (N), appended after the model's inputs."""
        return tuple(f"{a}_force" for a in self.names)

    def output_names(self) -> tuple[str, ...]:
        """``('<a>_actuator_force', ...)``: applied forces (N)."""
        return tuple(f"{a}_actuator_force" for a in self.names)

    def state_names(self) -> tuple[str, ...]:
        """``('<a>_actuator_lag', ...)`` of the actuators with a bandwidth (N)."""
        return tuple(f"{a}_actuator_lag" for a in self.names
                     if self.limits[a].bandwidth is not None)

    def parameter_names(self) -> tuple[str, ...]:
        """Names of the actuators' entries of ``p`` (set limits only)."""
        out = [f"max_force_{a}_actuator" for a in self.names
               if self.limits[a].max_force is not None]
        out += [f"bandwidth_{a}_actuator" for a in self.names
                if self.limits[a].bandwidth is not None]
        return tuple(out)

    def parameter_values(self) -> np.ndarray:
        """Numeric values of :meth:`parameter_names`."""
        vals = [self.limits[a].max_force for a in self.names
                if self.limits[a].max_force is not None]
        vals += [self.limits[a].bandwidth for a in self.names
                 if self.limits[a].bandwidth is not None]
        return np.array(vals, dtype=float)

    def units(self) -> dict[str, str]:
        """``{name: unit}`` of every actuator input, output, state and parameter."""
        u = {n: "N" for n in self.input_names() + self.output_names() + self.state_names()}
        u.update({n: ("Hz" if n.startswith("bandwidth_") else "N")
                  for n in self.parameter_names()})
        return u

    # ---- the symbolic law ----------------------------------------------------------------
    def build(self, u: Sequence[ca.SX], x: Sequence[ca.SX], P: Mapping[str, ca.SX], *,
              width: float) -> tuple[dict[str, ca.SX], list[ca.SX]]:
        """Applied forces and lag-state derivatives.

        Parameters
        ----------
        u : sequence of casadi expressions
            Commanded forces, in the order of :meth:`input_names` (N).
        x : sequence of casadi expressions
            Lag states, in the order of :meth:`state_names` (N).
        P : mapping
            Symbolic parameters by name (must hold :meth:`parameter_names`).
        width : float
            0 for the exact form, > 0 for the smooth form (the saturation corners).

        Returns
        -------
        forces : dict
            ``{actuator: applied force}`` (N).
        xdot : list
            Derivatives of ``x`` in order (N/s).
        """
        forces: dict[str, ca.SX] = {}
        xdot: list[ca.SX] = []
        k = 0
        for i, a in enumerate(self.names):
            lim = self.limits[a]
            f = u[i]
            if lim.max_force is not None:
                f = saturate(f, P[f"max_force_{a}_actuator"], SMOOTH_WIDTH if width else 0.0)
            if lim.bandwidth is not None:
                xdot.append(2.0 * math.pi * P[f"bandwidth_{a}_actuator"] * (f - x[k]))
                f = x[k]
                k += 1
            forces[a] = f
        return forces, xdot
