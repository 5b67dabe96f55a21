"""Active postural stabilization of the trunk and neck: an optional extension of the model.

The paper's passenger is passive: without a backrest its trunk is an inverted pendulum on
the lumbar column and the linearization is unstable (``docs/fidelity.md``). A seated
person holds the trunk upright with muscle activity: intrinsic (co-contraction) stiffness
and damping plus delayed reflexive feedback (e.g. van Drunen et al. 2013; Moorhouse &
Granata 2007). This module adds that as two actuators, each a joint moment between two
bodies (an internal moment: it changes no total momentum):

* ``trunk``: the trunk extensors between pelvis and thorax (they span the lumbar column);
  it feeds back the thorax's orientation;
* ``neck``: the neck muscles between thorax and head; it feeds back the head's
  orientation.

For actuator ``a`` with lower body ``L`` and upper body ``U``:

* reflexive part: ``u_a = -Kp_a e_a(t - tau)``, with ``e_a`` the rotation of ``U`` from its
  orientation at the Table 12 posture, measured in space (``reference='gravity'``:
  trunk-in-space and head-in-space feedback, so a pitching seat base does not tilt the
  target) or relative to the seat base (``reference='seat'``). The delay ``tau`` is a
  Pade approximation of order 1 or 2 (extra states in N m), optionally followed by a
  first-order activation lag;
* intrinsic part (undelayed): ``-Kd_a (w_U - w_L)``, the viscous resistance of the
  co-contracted muscles to the relative angular velocity of the two bodies;
* the sum saturates smoothly, ``M = M_max tanh(y / M_max)`` (slope 1 at rest, so the
  linearization is unchanged), at the trunk extensors' and the neck's strength;
* ``M`` acts on ``U`` and ``-M`` on ``L``.

At the equilibrium posture every error is zero, so the moments and the delay states are
zero: the static equilibrium is the passive one, and the control changes only the
dynamics around it.

Gains are set relative to the actuator's gravitational load stiffness
``G_a = g sum_b m_b (z_b - z_pivot)`` (the bodies above the actuator's pivot joint, L5S1
for the trunk, the neck joint for the head; heights at the Table 12 posture):
``Kp_a = kp G_a``, ``Kd_a = kd Kp_a``. They are entries of the model's parameter vector
(``kp_postural_<a>``, ``kd_postural_<a>``, ``tau_postural``, ``mmax_postural_<a>``),
appended after the passive parameters, so they can be changed per evaluation or
identified like any other parameter.

Sources, defaults and the stability analysis behind them: ``docs/fidelity.md``
("Postural stabilization").
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

from .errors import ParameterError
from .names import BODIES, JOINT_BODIES

__all__ = ["PosturalControl", "ACTUATORS", "DEFAULT_ACTUATORS"]

#: The actuators: name -> (lower body, upper body = fed-back body, pivot joint of the load
#: stiffness). ``trunk``: the trunk extensors between pelvis and thorax (they span the
#: lumbar column); ``neck``: the neck muscles between thorax and head.
ACTUATORS = {"trunk": ("pelvis", "thorax", "L5S1"), "neck": ("thorax", "head", "neck")}

#: Default controlled actuators.
DEFAULT_ACTUATORS = ("trunk", "neck")

_REFERENCES = ("gravity", "seat")


def _field(default, symbol, unit, source, doc):
    return dataclasses.field(default=default, metadata={
        "symbol": symbol, "unit": unit, "source": source, "doc": doc})


@dataclasses.dataclass(frozen=True)
class PosturalControl:
    """Settings of the active postural control (delayed reflexive stiffness plus intrinsic
    damping, as moments between body segments).

    Parameters
    ----------
    actuators : tuple of str
        Controlled actuators, a subset of :data:`ACTUATORS` (``'trunk'``, ``'neck'``;
        default both).
    kp : float
        Reflexive (delayed) stiffness as a multiple of each actuator's gravitational load
        stiffness ``G_a`` (-): ``Kp_a = kp G_a`` (N m/rad). Default 1.0
        (docs/fidelity.md: reflexes then supply about half of the stabilizing trunk
        stiffness, close to the 42 % measured by Moorhouse & Granata 2007).
    kd : float
        Intrinsic (undelayed) damping time (s): ``Kd_a = kd Kp_a`` (N m s/rad) on the
        relative angular velocity of the actuator's bodies. Default 0.3 s
        (docs/fidelity.md: stable for delays of 30-80 ms).
    delay : float
        Reflex delay ``tau`` (s). Default 0.08 s (paraspinal reaction times of 66-97 ms,
        mean 79 ms, to sudden trunk loading; docs/fidelity.md).
    pade_order : int
        Order of the Pade approximation of the delay: 1 or 2 (default 2; extra states
        per actuator).
    activation : float or None
        Time constant (s) of an optional first-order activation lag after the delay
        (one more state per actuator); default None.
    reference : {'gravity', 'seat'}
        Orientation the feedback holds: in space (default; a pitching seat base does not
        tilt the target) or relative to the seat base.
    max_moment_trunk : float or None
        Saturation of the trunk moment (N m); None: no saturation.
        Default 200 N m (docs/fidelity.md: below the maximal seated trunk-extension
        force of Kocjan & Sarabon 2014 times any lever arm above 0.22 m).
    max_moment_neck : float or None
        Saturation at the neck (N m). Default 51 N m, the mean maximal isometric neck
        extension moment of 9 men (Fice et al. 2014).

    Examples
    --------
    >>> from passenger_ocp import PassengerModel                    # doctest: +SKIP
    >>> model = PassengerModel(postural=PosturalControl())          # doctest: +SKIP
    >>> model.nx, model.state_names[83]                             # doctest: +SKIP
    (87, 'postural_trunk_m1')
    """

    actuators: tuple = _field(DEFAULT_ACTUATORS, "-", "-", "project default",
                           "Controlled actuators.")
    kp: float = _field(1.0, "k_p", "-", "docs/fidelity.md",
                       "Proportional gain / gravitational load stiffness.")
    kd: float = _field(0.3, "k_d", "s", "docs/fidelity.md", "Intrinsic damping time.")
    delay: float = _field(0.08, "tau", "s", "docs/fidelity.md", "Feedback delay.")
    pade_order: int = _field(2, "-", "-", "project default", "Pade order of the delay.")
    activation: float | None = _field(None, "tau_a", "s", "docs/fidelity.md",
                                      "Time constant of the first-order muscle activation "
                                      "lag (None: no lag).")
    reference: str = _field("gravity", "-", "-", "docs/fidelity.md",
                            "Orientation reference of the feedback.")
    max_moment_trunk: float | None = _field(200.0, "M_max", "N m", "docs/fidelity.md",
                                            "Saturation of the trunk moment.")
    max_moment_neck: float | None = _field(51.0, "M_max", "N m", "Fice et al. 2014",
                                           "Saturation of the neck moment.")

    def __post_init__(self):
        acts = self.actuators
        if isinstance(acts, str) or not isinstance(acts, (tuple, list)) or not acts:
            raise ParameterError(f"postural actuators must be a non-empty tuple of actuator "
                                 f"names ({', '.join(ACTUATORS)}), got {acts!r}")
        allowed = list(ACTUATORS)
        for j in acts:
            if j not in allowed:
                raise ParameterError(f"unknown postural actuator {j!r}; valid actuators: "
                                     f"{', '.join(allowed)}")
        if len(set(acts)) != len(acts):
            raise ParameterError(f"postural actuators must not repeat, got {acts!r}")
        object.__setattr__(self, "actuators", tuple(a for a in ACTUATORS if a in acts))
        for name, lo in (("kp", 0.0), ("kd", 0.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= lo):
                raise ParameterError(f"postural {name} must be a finite number >= {lo:g}, "
                                     f"got {v!r}")
        if not (isinstance(self.delay, (int, float)) and math.isfinite(self.delay)
                and self.delay > 0):
            raise ParameterError(f"postural delay must be a positive time in s, got "
                                 f"{self.delay!r}")
        if self.pade_order not in (1, 2):
            raise ParameterError(f"postural pade_order must be 1 or 2, got "
                                 f"{self.pade_order!r}")
        if self.activation is not None and not (
                isinstance(self.activation, (int, float)) and math.isfinite(self.activation)
                and self.activation > 0):
            raise ParameterError(f"postural activation must be None or a positive time "
                                 f"constant in s, got {self.activation!r}")
        if self.reference not in _REFERENCES:
            raise ParameterError(f"postural reference must be one of {_REFERENCES}, got "
                                 f"{self.reference!r}")
        for name in ("max_moment_trunk", "max_moment_neck"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v)
                                      and v > 0):
                raise ParameterError(f"postural {name} must be None or a positive moment "
                                     f"in N m, got {v!r}")

    # ---- names ---------------------------------------------------------------------------
    def _nstates(self):
        return self.pade_order + (self.activation is not None)

    def state_names(self) -> tuple[str, ...]:
        """Names of the delay (and activation) states, appended after the passive states."""
        return tuple(f"postural_{j}_m{k + 1}" for j in self.actuators
                     for k in range(self._nstates()))

    def output_names(self) -> tuple[str, ...]:
        """Names of the control moments (appended after the passive model's outputs)."""
        return tuple(f"postural_{j}_moment" for j in self.actuators)

    def parameter_names(self) -> tuple[str, ...]:
        """Names of the control's entries of ``p`` (appended after the passive ones)."""
        names = [f"kp_postural_{j}" for j in self.actuators]
        names += [f"kd_postural_{j}" for j in self.actuators]
        names += ["tau_postural"]
        if self.activation is not None:
            names += ["tau_activation_postural"]
        names += [f"mmax_postural_{j}" for j in self.actuators if self._mmax(j) is not None]
        return tuple(names)

    def units(self) -> dict[str, str]:
        """``{name: unit}`` of the extension's states, outputs and parameters."""
        u = {n: "N m" for n in self.state_names() + self.output_names()}
        u.update({f"kp_postural_{j}": "N m/rad" for j in self.actuators})
        u.update({f"kd_postural_{j}": "N m s/rad" for j in self.actuators})
        u["tau_postural"] = "s"
        u["tau_activation_postural"] = "s"
        u.update({f"mmax_postural_{j}": "N m" for j in self.actuators})
        return {k: v for k, v in u.items()
                if k in self.state_names() + self.output_names() + self.parameter_names()}

    def _mmax(self, joint):
        return self.max_moment_neck if joint == "neck" else self.max_moment_trunk

    # ---- numbers -------------------------------------------------------------------------
    @staticmethod
    def load_stiffness(geom: Mapping[str, Any], masses: Mapping[str, float],
                       g: float) -> dict[str, float]:
        """Gravitational load stiffness ``G_a`` (N m/rad) of every actuator at the posture.

        Parameters
        ----------
        geom : dict
            The model's geometry constants (``PassengerModel._geom``).
        masses : dict
            ``{body: mass in kg}``.
        g : float
            Gravitational acceleration (m/s^2).

        Returns
        -------
        dict
            ``{actuator: g * sum_b m_b (z_b - z_pivot)}`` over the bodies above the
            actuator's pivot joint.
        """
        th0, r0 = geom["th0"], geom["r0"]
        out = {}
        for a, (_low, _up, pivot) in ACTUATORS.items():
            top = JOINT_BODIES[pivot][1]
            off_t = geom["joint"][pivot][1]
            c, s = math.cos(th0[top]), math.sin(th0[top])
            zj = r0[top][1] + s * off_t[0] + c * off_t[1]
            above = BODIES[BODIES.index(top):]
            out[a] = g * sum(masses[b] * (r0[b][1] - zj) for b in above)
        return out

    def parameter_values(self, geom: Mapping[str, Any], masses: Mapping[str, float],
                         g: float) -> np.ndarray:
        """Numeric values of :meth:`parameter_names` for a body (see :meth:`load_stiffness`)."""
        G = self.load_stiffness(geom, masses, g)
        vals = {}
        for j in self.actuators:
            vals[f"kp_postural_{j}"] = self.kp * G[j]
            vals[f"kd_postural_{j}"] = self.kd * self.kp * G[j]
        vals["tau_postural"] = float(self.delay)
        if self.activation is not None:
            vals["tau_activation_postural"] = float(self.activation)
        for j in self.actuators:
            if self._mmax(j) is not None:
                vals[f"mmax_postural_{j}"] = float(self._mmax(j))
        return np.array([vals[n] for n in self.parameter_names()], dtype=float)

    # ---- the symbolic extension ----------------------------------------------------------
    def build(self, xe: ca.SX, P: Mapping[str, ca.SX], theta: Mapping[str, ca.SX],
              theta0: Mapping[str, float], omega: Mapping[str, ca.SX],
              base_pitch: ca.SX) -> tuple[dict[str, ca.SX], list[ca.SX]]:
        """Moments and delay-state derivatives of the extension (CasADi expressions).

        Parameters
        ----------
        xe : casadi.SX
            The extension states (``len(state_names())`` entries, N m).
        P : dict
            Symbolic parameters by name (the model's and this extension's).
        theta, theta0 : dict
            ``{body: orientation}`` now and at the Table 12 posture (rad, base frame).
        omega : dict
            ``{body: inertial angular velocity}`` (rad/s).
        base_pitch : casadi.SX
            Pitch angle of the seat base (rad).

        Returns
        -------
        moments : dict
            ``{actuator: M_a}`` (N m) acting on the actuator's upper body; ``-M_a`` acts on
            the lower body.
        xdot : list
            Derivatives of ``xe`` in order.
        """
        tau = P["tau_postural"]
        n = self.pade_order
        ns = self._nstates()
        moments, xdot = {}, []
        for i, j in enumerate(self.actuators):
            top = ACTUATORS[j][1]
            e = theta[top] - theta0[top]
            if self.reference == "gravity":
                e = e + base_pitch
            u = -P[f"kp_postural_{j}"] * e
            z = xe[ns * i:ns * (i + 1)]
            if n == 1:
                xdot.append(2.0 / tau * (u - z[0]))
                y = 2.0 * z[0] - u
            else:
                xdot.append(z[1] / tau)
                xdot.append(12.0 / tau * (u - z[0]) - 6.0 / tau * z[1])
                y = u - z[1]
            if self.activation is not None:
                xdot.append((y - z[n]) / P["tau_activation_postural"])
                y = z[n]
            low = ACTUATORS[j][0]
            y = y - P[f"kd_postural_{j}"] * (omega[top] - omega[low])
            if self._mmax(j) is not None:
                mmax = P[f"mmax_postural_{j}"]
                y = mmax * ca.tanh(y / mmax)
            moments[j] = y
        return moments, xdot
