"""Pitch-plane half-car as CasADi functions of state, input and parameter vectors.

Degrees of freedom: sprung-mass heave ``z_body`` and pitch ``pitch`` (nose-up positive),
front and rear unsprung-mass heave ``z_wheel_f``, ``z_wheel_r``, forward speed ``speed``
and travelled distance ``distance`` (of the front axle along the road).

Conventions
-----------
* Inertial axes: X forward (direction of travel), Z up. Body axes pitch with the body:
  ``e_x = (cos th, sin th)``, ``e_z = (-sin th, cos th)`` with ``th`` = ``pitch``,
  **nose-up positive** (the opposite sign of ISO 8855's pitch angle).
* Vertical positions are measured from the static equilibrium on a level road (gravity
  preloads are built in), so ``x = 0`` (any speed and distance) is at rest. Suspension
  travel and tyre deflection are compression positive.
* The suspension and tyre forces act vertically at the axle points ``+a`` (front) and
  ``-b`` (rear) of the body x axis; ``z_att = z_body + a sin(th)`` etc. Pitch angles are
  assumed small (no longitudinal kinematics of the suspension).
* Longitudinal motion is kinematic: ``d speed/dt = accel_x``. Its pitch moment on the body
  is ``m_s accel_x h_cg`` (nose-up positive): braking (``accel_x < 0``) pitches the nose
  down; anti-dive/anti-squat and the unsprung masses' load transfer are not modelled.
* The seat base is the body point ``(x_seat, z_seat)`` in body axes from the CG.

Force elements
--------------
* Suspension: linear spring ``k`` (+ static preload); damper ``c`` in compression and
  ``rebound_ratio * c`` in rebound (asymmetric when ``rebound_ratio != 1``); optional
  progressive bump/rebound stops ``k_stop d + k3_stop d^3`` beyond the gaps (off by
  default).
* Tyres: spring ``k_t`` and damper ``c_t``, **one-sided**: the load is never negative
  and vanishes when the wheel leaves the road.

One-sided terms use ``max(0, .)`` exactly (``smooth=0``, default) or, for gradient-based
optimisation, a C1 quadratic blend over ``|d| < smooth`` (``smooth`` in metres; the
blend is exact for ``|d| >= smooth`` so the static equilibrium is unchanged when
``smooth`` is below the static tyre deflection, ~0.03 m with the defaults). The
damper's compression/rebound switch uses the same blend with ``smooth_velocity`` (m/s).

Coupling
--------
The inputs ``seat_force_x``, ``seat_force_z`` (N, body axes, forward/up) and
``seat_moment_y`` (N m, nose-up positive) are an external load on the sprung mass at the
seat base (zero for the vehicle alone): a coupled passenger model feeds its reaction on
the seat back through them. The passenger's (and seat's) mass is not part of the
vehicle unless added with :meth:`vehicle.parameters.HalfCarParameters.with_seat_mass`
(when the passenger model's reaction force already includes its inertia, do not add it).
:attr:`HalfCar.seat_velocity` converts the motion of the seat base to the passenger
model's inputs ``('heave_vel', 'cruise_vel', 'pitch_vel')`` (see :data:`passenger_input_names`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ridecore.actuators import ActuatorLimits, ActuatorSet
from ridecore.errors import EquilibriumError, InputShapeError, ParameterError, SolverError
from ridecore.model import DynamicModel, EquilibriumPoint, finite_number
from ridecore.response import TimeResponse

from .parameters import HalfCarParameters
from .roads import RoadProfile

__all__ = [
    "HalfCar",
    "state_names",
    "input_names",
    "output_names",
    "passenger_input_names",
    "STATE_UNITS",
    "INPUT_UNITS",
    "OUTPUT_UNITS",
    "SUSPENSION_ACTUATOR_LIMITS",
]

#: Default limits of an active-suspension actuator (``actuators=('front', 'rear')``),
#: axle values, project assumptions (docs/control.md): 4000 N per axle (2 kN per wheel,
#: about a quarter of the static axle load of the default car); +-0.08 m of travel from
#: static (a typical suspension working space); an ideal force source (no bandwidth lag).
SUSPENSION_ACTUATOR_LIMITS = ActuatorLimits(max_force=4000.0, max_stroke=0.08, bandwidth=None)

_STATES = (
    ("z_body", "m", "Heave of the sprung-mass CG from static equilibrium (up)."),
    ("pitch", "rad", "Pitch angle of the body, nose-up positive."),
    ("z_wheel_f", "m", "Heave of the front unsprung mass from static equilibrium."),
    ("z_wheel_r", "m", "Heave of the rear unsprung mass from static equilibrium."),
    ("vz_body", "m/s", "Vertical velocity of the sprung-mass CG."),
    ("pitch_rate", "rad/s", "Pitch rate, nose-up positive."),
    ("vz_wheel_f", "m/s", "Vertical velocity of the front unsprung mass."),
    ("vz_wheel_r", "m/s", "Vertical velocity of the rear unsprung mass."),
    ("speed", "m/s", "Forward speed."),
    ("distance", "m", "Distance travelled by the front axle along the road."),
)
_INPUTS = (
    ("accel_x", "m/s^2", "Longitudinal acceleration (d speed/dt); negative = braking."),
    ("road_z_f", "m", "Road elevation under the front tyre (added to the built-in road)."),
    ("road_z_r", "m", "Road elevation under the rear tyre (added to the built-in road)."),
    ("road_vz_f", "m/s", "Rate of the front road elevation (added to the built-in road)."),
    ("road_vz_r", "m/s", "Rate of the rear road elevation (added to the built-in road)."),
    ("seat_force_x", "N", "External force on the body at the seat base, body x (forward)."),
    ("seat_force_z", "N", "External force on the body at the seat base, body z (up)."),
    ("seat_moment_y", "N m", "External moment on the body, nose-up positive."),
)
_OUTPUTS = (
    ("tyre_load_f", "N", "Front tyre load (one-sided, >= 0)."),
    ("tyre_load_r", "N", "Rear tyre load (one-sided, >= 0)."),
    ("tyre_load_dyn_f", "N", "Front dynamic tyre load (tyre load minus static load)."),
    ("tyre_load_dyn_r", "N", "Rear dynamic tyre load."),
    ("susp_travel_f", "m", "Front suspension travel from static, compression positive."),
    ("susp_travel_r", "m", "Rear suspension travel from static, compression positive."),
    ("susp_force_f", "N", "Front suspension force on the body (spring, damper, stops), up."),
    ("susp_force_r", "N", "Rear suspension force on the body, up."),
    ("tyre_defl_f", "m", "Front tyre deflection (static included); <= 0 = off the road."),
    ("tyre_defl_r", "m", "Rear tyre deflection (static included)."),
    ("body_acc_z", "m/s^2", "Vertical acceleration of the sprung-mass CG."),
    ("body_acc_pitch", "rad/s^2", "Pitch acceleration, nose-up positive."),
    ("wheel_acc_f", "m/s^2", "Vertical acceleration of the front unsprung mass."),
    ("wheel_acc_r", "m/s^2", "Vertical acceleration of the rear unsprung mass."),
    ("seat_vel_x", "m/s", "Seat-base velocity along body x (forward)."),
    ("seat_vel_z", "m/s", "Seat-base velocity along body z (up)."),
    ("seat_pitch_rate", "rad/s", "Pitch rate of the seat base (= body), nose-up positive."),
    ("seat_acc_x", "m/s^2", "Seat-base acceleration along body x (kinematic, no gravity)."),
    ("seat_acc_z", "m/s^2", "Seat-base acceleration along body z (kinematic, no gravity)."),
    ("road_f", "m", "Road elevation under the front tyre."),
    ("road_r", "m", "Road elevation under the rear tyre."),
    ("heave_vel", "m/s", "Seat-base velocity along body z, a passenger's heave input."),
    ("cruise_vel", "m/s", "Seat-base velocity along a passenger's +x (rearward), -seat_vel_x."),
    ("pitch_vel", "rad/s", "Seat-base rotation rate in a passenger's convention, -pitch_rate."),
)

#: State names, in the order of the state vector ``x``.
state_names = tuple(n for n, _, _ in _STATES)
#: Input names, in the order of the input vector ``u``.
input_names = tuple(n for n, _, _ in _INPUTS)
#: Output names, in the order of the output vector ``y``.
output_names = tuple(n for n, _, _ in _OUTPUTS)
#: Names of the seat-base motion in a seated passenger's conventions, the entries of
#: ``seat_velocity``'s output (and the last three outputs): ``heave_vel`` = seat-base
#: velocity along body z (m/s); ``cruise_vel`` = velocity along the passenger's +x, which
#: points rearward, i.e. ``-seat_vel_x`` (m/s); ``pitch_vel`` = rotation rate from the
#: passenger's +x (rearward) towards +z, i.e. nose-down positive, ``-pitch_rate`` (rad/s).
passenger_input_names = ("heave_vel", "cruise_vel", "pitch_vel")

STATE_UNITS = {n: u for n, u, _ in _STATES}
INPUT_UNITS = {n: u for n, u, _ in _INPUTS}
OUTPUT_UNITS = {n: u for n, u, _ in _OUTPUTS}


def _pos(x, eps):
    """Positive part: exact ``max(x, 0)`` for ``eps = 0``, else C1 quadratic blend on
    ``|x| < eps`` (exact outside)."""
    if eps == 0.0:
        return ca.fmax(x, 0)
    return ca.if_else(x <= -eps, 0, ca.if_else(x >= eps, x, (x + eps) ** 2 / (4.0 * eps)))


def _step(x, eps):
    """Derivative of :func:`_pos`: the contact indicator (0 or 1, linear ramp on |x|<eps)."""
    if eps == 0.0:
        return ca.if_else(x > 0, 1, 0)
    return ca.fmin(ca.fmax((x + eps) / (2.0 * eps), 0), 1)


def _names_index(names):
    return {n: i for i, n in enumerate(names)}


_SI = _names_index(state_names)


class HalfCar(DynamicModel):
    """Pitch-plane half-car model as CasADi SX functions (a :class:`ridecore.DynamicModel`).

    Parameters
    ----------
    params : HalfCarParameters, optional
        Default parameters (their vector is :attr:`p`); the functions take ``p`` as an
        input, so any parameter can be changed or optimised without rebuilding.
    smooth : float, optional, keyword-only
        Half-width in m of the C1 blend of the one-sided tyre contact and the stops in
        :attr:`dynamics_smooth` (default 1e-3 m). :attr:`dynamics` is always exact.
    smooth_velocity : float, optional, keyword-only
        Half-width in m/s of the blend of the damper's compression/rebound switch in
        :attr:`dynamics_smooth` (default 0: exact switch, which is inactive with the
        default symmetric dampers).
    road : RoadProfile, optional, keyword-only
        Built-in road: the front tyre sees ``road(distance)``, the rear
        ``road(distance - a - b)``, their rates ``slope * speed``; the road inputs are
        then offsets added to it (normally zero). Default: no built-in road (the road
        inputs are the whole road).
    actuators : tuple of str or dict, optional, keyword-only
        ``('front', 'rear')`` (or a subset, or ``{'front': ActuatorLimits(...), ...}``):
        an active suspension, a force actuator between the sprung and the unsprung mass of
        each named axle, in parallel with its spring and damper
        (:mod:`ridecore.actuators`). Each adds the input ``<axle>_force`` (N, positive
        pushing the masses apart) after the eight passive inputs, the output
        ``<axle>_actuator_force`` (applied force) after the passive outputs and the
        parameters of its limits (default :data:`SUSPENSION_ACTUATOR_LIMITS`) after the
        passive parameters; with a bandwidth, the lag state ``<axle>_actuator_lag`` after
        the passive states. The actuator's travel is ``susp_travel_<f|r>`` (compression
        positive). Default None: the passive suspension, unchanged.

    Attributes
    ----------
    dynamics, dynamics_smooth : casadi.Function
        ``halfcar(x, u, p) -> xdot`` (exact / blended one-sided terms).
    outputs, outputs_smooth : casadi.Function
        ``halfcar_outputs(x, u, p) -> y`` (:data:`output_names`).
    seat_velocity : casadi.Function
        ``seat_velocity(x, u, p) -> u_passenger``, the 3-vector
        ``(heave_vel, cruise_vel, pitch_vel)`` of a seated passenger's base inputs
        (exact form; they do not depend on the one-sided terms).
    space_dynamics, space_dynamics_smooth : casadi.Function
        ``halfcar_space(x, u, p) -> dxds = xdot / speed``, for problems with the distance
        as the independent variable (requires ``speed > 0``).
    p : numpy.ndarray
        Parameter vector of :attr:`params`.

    Examples
    --------
    >>> car = HalfCar()
    >>> xdot = car.evaluate(car.x0(speed=20.0))
    """

    name = "halfcar"

    def __init__(self, params: HalfCarParameters | None = None, *, smooth: float = 1e-3,
                 smooth_velocity: float = 0.0, road: RoadProfile | None = None,
                 actuators: Sequence[str] | Mapping[str, ActuatorLimits | None] | None = None
                 ) -> None:
        if params is None:
            params = HalfCarParameters()
        if not isinstance(params, HalfCarParameters):
            raise ParameterError(f"params must be HalfCarParameters, got {type(params).__name__}")
        if road is not None and not isinstance(road, RoadProfile):
            raise InputShapeError(f"road must be a vehicle.roads.RoadProfile, got {road!r}")
        self.params = params
        self.smooth = finite_number("smooth", smooth, nonneg=True)
        self.smooth_velocity = finite_number("smooth_velocity", smooth_velocity, nonneg=True)
        self.road = road
        self.actuators = ActuatorSet(actuators, {"front": SUSPENSION_ACTUATOR_LIMITS,
                                                 "rear": SUSPENSION_ACTUATOR_LIMITS},
                                     "vehicle")
        acts = self.actuators
        self.state_names = state_names + acts.state_names()
        self.input_names = input_names + acts.input_names()
        self.output_names = output_names + acts.output_names()
        self.passenger_input_names = passenger_input_names
        self.p_names = params.vector_names() + acts.parameter_names()
        self.p = np.concatenate([params.vector(), acts.parameter_values()])
        self.units = {**STATE_UNITS, **INPUT_UNITS, **OUTPUT_UNITS, **params.units(),
                      **acts.units()}
        self._x = ca.SX.sym("x", len(self.state_names))
        self._u = ca.SX.sym("u", len(self.input_names))
        self._p = ca.SX.sym("p", len(self.p_names))
        exact = self._build(0.0, 0.0)
        blend = self._build(self.smooth, self.smooth_velocity)
        io = ([self._x, self._u, self._p], ["x", "u", "p"])
        self._xdot, self._y = exact
        for tag, (xdot, y) in (("", exact), ("_smooth", blend)):
            setattr(self, "dynamics" + tag,
                    ca.Function("halfcar" + tag, io[0], [xdot], io[1], ["xdot"]))
            setattr(self, "outputs" + tag,
                    ca.Function("halfcar_outputs" + tag, io[0], [y], io[1], ["y"]))
            setattr(self, "space_dynamics" + tag,
                    ca.Function("halfcar_space" + tag, io[0], [xdot / self._x[_SI["speed"]]],
                                io[1], ["dxds"]))
        n_out = len(output_names)
        self.seat_velocity = ca.Function("seat_velocity", io[0], [exact[1][n_out - 3:n_out]],
                                         io[1], ["u_passenger"])

    # ---- construction --------------------------------------------------------------------
    def _build(self, eps, epsv):
        x, u, p = self._x, self._u, self._p
        P = {n: p[i] for i, n in enumerate(self.p_names)}
        X = {n: x[i] for i, n in enumerate(self.state_names)}
        U = {n: u[i] for i, n in enumerate(self.input_names)}
        g, ms, J = P["g"], P["m_s"], P["J_y"]
        a, b = P["a"], P["b"]
        L = a + b
        th, q = X["pitch"], X["pitch_rate"]
        v = X["speed"]
        c_th, s_th = ca.cos(th), ca.sin(th)

        # road under the tyres
        zr_f, zr_r = U["road_z_f"], U["road_z_r"]
        vr_f, vr_r = U["road_vz_f"], U["road_vz_r"]
        if self.road is not None:
            s_f = X["distance"]
            s_r = s_f - L
            zr_f = zr_f + self.road.expression(s_f)
            zr_r = zr_r + self.road.expression(s_r)
            slope = self.road.casadi_slope()
            vr_f = vr_f + slope(s_f) * v
            vr_r = vr_r + slope(s_r) * v

        # static loads (symbolic in p)
        F0_sf = ms * g * b / L
        F0_sr = ms * g * a / L
        W_f = F0_sf + P["m_uf"] * g
        W_r = F0_sr + P["m_ur"] * g

        def corner(side, lever, z_w, v_w, zr, vr, F0_s, W):
            k, c = P[f"k_{side}"], P[f"c_{side}"]
            z_att = X["z_body"] + lever * s_th
            v_att = X["vz_body"] + lever * c_th * q
            travel = z_w - z_att                      # compression positive
            rate = v_w - v_att
            v_pos = _pos(rate, epsv)
            F_damp = c * (v_pos + P[f"rebound_ratio_{side}"] * (rate - v_pos))

            def stop(d):
                dp = _pos(d, eps)
                return P[f"k_stop_{side}"] * dp + P[f"k3_stop_{side}"] * dp ** 3

            F_stop = stop(travel - P[f"gap_comp_{side}"]) - stop(-travel - P[f"gap_reb_{side}"])
            F_s = F0_s + k * travel + F_damp + F_stop
            kt, ct = P[f"k_t{side}"], P[f"c_t{side}"]
            defl = W / kt + (zr - z_w)                # tyre deflection, compression positive
            defl_rate = vr - v_w
            # spring part smoothed; the damper part may not pull the tyre (exact clip, which
            # is inactive without tyre damping)
            F_t = kt * ca.fmax(_pos(defl, eps) + (ct / kt) * defl_rate * _step(defl, eps), 0)
            return F_s, F_t, travel, defl

        F_sf, F_tf, trav_f, defl_f = corner("f", a, X["z_wheel_f"], X["vz_wheel_f"], zr_f, vr_f,
                                            F0_sf, W_f)
        F_sr, F_tr, trav_r, defl_r = corner("r", -b, X["z_wheel_r"], X["vz_wheel_r"], zr_r, vr_r,
                                            F0_sr, W_r)

        # optional active suspension: a force between body and wheel at each axle point,
        # vertical like the suspension force and in parallel with it (up on the body)
        xd_act, y_act = [], []
        F_bf, F_br = F_sf, F_sr               # total forces of the axles on the body
        if self.actuators:
            acts = self.actuators
            forces, xd_act = acts.build([U[n] for n in acts.input_names()],
                                        [X[n] for n in acts.state_names()], P, width=eps)
            y_act = [forces[n] for n in acts.names]
            F_bf = F_bf + forces.get("front", 0)
            F_br = F_br + forces.get("rear", 0)

        Fx, Fz, My = U["seat_force_x"], U["seat_force_z"], U["seat_moment_y"]
        xs, zs = P["x_seat"], P["z_seat"]
        ax = U["accel_x"]
        acc_z = (F_bf + F_br - ms * g + Fx * s_th + Fz * c_th) / ms
        acc_th = ((F_bf * a - F_br * b) * c_th + ms * ax * P["h_cg"]
                  + xs * Fz - zs * Fx + My) / J
        acc_wf = (F_tf - F_bf - P["m_uf"] * g) / P["m_uf"]
        acc_wr = (F_tr - F_br - P["m_ur"] * g) / P["m_ur"]

        xdot = ca.vertcat(X["vz_body"], q, X["vz_wheel_f"], X["vz_wheel_r"],
                          acc_z, acc_th, acc_wf, acc_wr, ax, v, *xd_act)

        # seat base kinematics in body axes
        vz = X["vz_body"]
        seat_vx = v * c_th + vz * s_th - zs * q
        seat_vz = -v * s_th + vz * c_th + xs * q
        seat_ax = ax * c_th + acc_z * s_th - zs * acc_th - xs * q ** 2
        seat_az = -ax * s_th + acc_z * c_th + xs * acc_th - zs * q ** 2

        y = ca.vertcat(F_tf, F_tr, F_tf - W_f, F_tr - W_r, trav_f, trav_r, F_sf, F_sr,
                       defl_f, defl_r, acc_z, acc_th, acc_wf, acc_wr,
                       seat_vx, seat_vz, q, seat_ax, seat_az, zr_f, zr_r,
                       seat_vz, -seat_vx, -q, *y_act)
        return xdot, y

    # ---- default vectors -------------------------------------------------------------------
    def x0(self, *, speed: float = 0.0, distance: float = 0.0,
           **states: float) -> np.ndarray:
        """A state vector at static equilibrium on a level road with the given speed (m/s)
        and distance (m).

        Other states can be set by name (e.g. ``z_body=0.01``); unknown names raise
        SignalError.
        """
        x = np.zeros(self.nx)
        x[_SI["speed"]] = finite_number("speed (m/s, forward along the road)", speed,
                                        nonneg=True)
        x[_SI["distance"]] = finite_number("distance", distance)
        for n, val in states.items():
            x[self.state_index(n)] = finite_number(n, val)
        return x

    def u0(self, **inputs: float) -> np.ndarray:
        """An input vector, zero except the inputs set by name (SignalError if unknown)."""
        u = np.zeros(self.nu)
        for n, val in inputs.items():
            u[self.input_index(n)] = finite_number(n, val)
        return u

    # ---- equilibrium ---------------------------------------------------------------------
    def equilibrium(self, p: ArrayLike | None = None, *, speed: float = 0.0,
                    distance: float = 0.0, tol: float = 1e-10,
                    max_iter: int = 20) -> EquilibriumPoint:
        """Static equilibrium at constant ``speed`` with the front axle at ``distance``.

        On a level road (or without a built-in road) it is ``x0(speed, distance)``: the
        gravity preloads are built into the model. With a built-in road the four position
        states are solved by Newton's method for zero accelerations at that distance.

        Parameters
        ----------
        p : array_like, optional
            Parameter vector (default :attr:`p`).
        speed, distance : float, keyword-only
            Forward speed (m/s) and front-axle distance along the road (m).
        tol : float, keyword-only
            Required ``max |xdot|`` of the acceleration rows (m/s^2, rad/s^2).
        max_iter : int, keyword-only

        Returns
        -------
        ridecore.EquilibriumPoint

        Raises
        ------
        EquilibriumError
            Newton's method did not converge (e.g. a wheel off the road).
        """
        p = self.validate_p(p)
        tol = finite_number("tol", tol, positive=True)
        x = self.x0(speed=speed, distance=distance)
        u = np.zeros(self.nu)
        pos = [_SI[n] for n in ("z_body", "pitch", "z_wheel_f", "z_wheel_r")]
        acc = [_SI[n] for n in ("vz_body", "pitch_rate", "vz_wheel_f", "vz_wheel_r")]
        jac = self.jacobian_function()
        it = 0
        res = float(np.max(np.abs(self.evaluate(x, u, p)[acc])))
        while res >= tol and it < max_iter:
            it += 1
            A = np.asarray(jac(x, u, p)[0])[np.ix_(acc, pos)]
            x[pos] -= np.linalg.solve(A, self.evaluate(x, u, p)[acc])
            res = float(np.max(np.abs(self.evaluate(x, u, p)[acc])))
        if not np.isfinite(res) or res >= tol:
            raise EquilibriumError(f"half-car static equilibrium not found at distance "
                                   f"{distance:g} m: residual {res:.3e} after {it} Newton "
                                   "iterations", status="newton_not_converged",
                                   stats={"residual": res, "iterations": it}, last_iterate=x)
        return EquilibriumPoint(x, u, res, self.evaluate_outputs(x, u, p), it, self.state_names)

    # ---- simulation ------------------------------------------------------------------------
    def simulate(self, *, speed: float | tuple[ArrayLike, ArrayLike] = 10.0,
                 t: ArrayLike | None = None, t_end: float | None = None, dt: float = 0.005,
                 start: float = 0.0, x0: Mapping[str, float] | None = None,
                 inputs: Mapping[str, ArrayLike] | None = None, p: ArrayLike | None = None,
                 smooth: bool = False, rtol: float = 1e-8, atol: float = 1e-10,
                 max_step: float | None = None, max_num_steps: int = 100000,
                 max_restarts: int = 200) -> TimeResponse:
        """Simulate the half-car over its road with CVODES.

        Parameters
        ----------
        speed : float or (array_like, array_like), keyword-only
            Constant forward speed in m/s (default 10), or a time history ``(t_v, v)``
            interpolated linearly (held at its end values); the speed state then follows
            it through a piecewise-constant ``accel_x`` (exact at the grid points). With
            ``inputs={'accel_x': ...}``, ``speed`` must be a float: the initial speed.
        t : array_like, optional, keyword-only
            Time grid in s (strictly increasing). Or give ``t_end`` (and ``dt``).
        t_end, dt : float, optional, keyword-only
            End time and step (s) of a uniform grid from 0.
        start : float, keyword-only
            Initial distance of the front axle along the road in m (default 0).
        x0 : dict, optional, keyword-only
            Initial states by name (default static equilibrium); ``speed`` and
            ``distance`` default to the ``speed`` and ``start`` arguments.
        inputs : dict, optional, keyword-only
            Inputs by name (:data:`input_names`), a scalar or one value per time point
            (piecewise constant from each point to the next); default zero.
        p : array_like, optional, keyword-only
            Parameter vector (default :attr:`p`).
        smooth : bool, keyword-only
            Integrate :attr:`dynamics_smooth` instead of the exact :attr:`dynamics`.
        rtol, atol : float, keyword-only
            CVODES tolerances.
        max_step : float, optional, keyword-only
            Largest CVODES step in s (default: the smallest grid interval, so that short
            obstacles are not stepped over while the car is at rest).
        max_num_steps : int, keyword-only
            CVODES step limit (per segment).
        max_restarts : int, keyword-only
            CVODES is restarted at every grid point where an input jumps (exact handling
            of the discontinuity), unless there are more than ``max_restarts`` such
            points; then one run covers the whole grid.

        Returns
        -------
        ridecore.TimeResponse
            States, inputs (the value at ``t[k]`` holds on ``[t[k], t[k+1])``) and
            outputs, including the passenger inputs ``heave_vel``, ``cruise_vel``,
            ``pitch_vel``.

        Raises
        ------
        InputShapeError
            Bad time grid, speed history or input arrays.
        SignalError
            Unknown input or state names.
        SolverError
            If CVODES fails.
        """
        pv = self.validate_p(p)
        t = time_grid(t, t_end, dt)
        U, v_init = input_history(t, speed, inputs, self.nu, self.input_index)
        xinit = self.x0(speed=v_init, distance=float(start))
        if x0 is not None:
            if not isinstance(x0, dict):
                raise InputShapeError("x0 must be a dict {state name: value}")
            for name, val in x0.items():
                xinit[self.state_index(name)] = finite_number(name, val)
        if max_step is None:
            max_step = float(np.min(np.diff(t)))
        else:
            max_step = finite_number("max_step", max_step, positive=True)
        f = self.dynamics_smooth if smooth else self.dynamics
        dae = {"x": self._x, "u": self._u, "p": self._p, "ode": f(self._x, self._u, self._p)}
        opts = {"reltol": float(rtol), "abstol": float(atol),
                "max_num_steps": int(max_num_steps), "max_step_size": float(max_step)}
        # Restart CVODES wherever the piecewise-constant input jumps (a step in accel_x is a
        # step in the pitch acceleration, which the multistep method cannot cross reliably).
        change = np.flatnonzero(np.any(U[1:-1] != U[:-2], axis=1)) + 1
        bounds = [0, *change.tolist(), t.size - 1]
        if len(bounds) - 1 > max_restarts:
            bounds = [0, t.size - 1]
        Xs = [xinit[None, :]]
        xk = xinit
        nsteps = 0
        tic = time.perf_counter()
        for k0, k1 in zip(bounds[:-1], bounds[1:]):
            integ = ca.integrator("halfcar_sim", "cvodes", dae, float(t[k0]), t[k0 + 1:k1 + 1],
                                  opts)
            try:
                sol = integ(x0=xk, u=U[k0:k1].T, p=pv)
            except RuntimeError as exc:
                raise SolverError(f"CVODES failed between t={t[k0]:g} s and t={t[k1]:g} s: "
                                  f"{exc}", status=str(exc)) from exc
            nsteps += int(integ.stats().get("nsteps", 0))
            seg = np.asarray(sol["xf"]).T
            Xs.append(seg)
            xk = seg[-1]
        wall = time.perf_counter() - tic
        X = np.vstack(Xs)
        g = self.outputs_smooth if smooth else self.outputs
        Y = np.asarray(g.map(t.size)(X.T, U.T, pv)).T
        return TimeResponse(t, X, U, Y, state_names=self.state_names,
                            input_names=self.input_names, output_names=self.output_names,
                            units=self._response_units(), name=self.name, p=pv,
                            wall_time=wall,
                            stats={"nsteps": nsteps, "rtol": float(rtol), "atol": float(atol),
                                   "smooth": bool(smooth)})

    def __repr__(self):
        return (f"HalfCar(smooth={self.smooth!r}, smooth_velocity={self.smooth_velocity!r}, "
                f"road={self.road!r})")


def time_grid(t: ArrayLike | None, t_end: float | None, dt: float) -> np.ndarray:
    """The simulation time grid from ``t`` or ``t_end``/``dt`` (s); InputShapeError when
    neither or both are given or they are not valid."""
    if t is not None:
        if t_end is not None:
            raise InputShapeError("give either t or t_end, not both")
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or t.size < 2:
            raise InputShapeError(f"t must be a 1-D grid of at least 2 times, got shape {t.shape}")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise InputShapeError("t must be finite and strictly increasing")
        return t
    if t_end is None:
        raise InputShapeError("give the time grid t or the end time t_end")
    for name, val in (("t_end", t_end), ("dt", dt)):
        if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val) \
                or val <= 0:
            raise InputShapeError(f"{name} must be a positive finite number, got {val!r}")
    n = int(round(t_end / dt))
    return np.linspace(0.0, n * dt, n + 1) if n >= 1 else np.array([0.0, float(t_end)])


def input_history(t: np.ndarray, speed: float | tuple[ArrayLike, ArrayLike],
                  inputs: Mapping[str, ArrayLike] | None, nu: int,
                  index: Callable[[str], int]) -> tuple[np.ndarray, float]:
    """The input history of a drive on the grid ``t``: ``(U (N, nu), initial speed)``.

    Parameters
    ----------
    t : numpy.ndarray
        Time grid (s).
    speed : float or (array_like, array_like)
        Constant speed (m/s), or a history ``(t_v, v)`` turned into a piecewise-constant
        ``accel_x`` (exact at the grid points).
    inputs : mapping or None
        ``{name: scalar or one value per time point}``.
    nu : int
        Number of inputs.
    index : callable
        ``index(name) -> column`` (raises SignalError for unknown names); ``'accel_x'``
        must resolve.

    Raises
    ------
    InputShapeError
        Bad or negative speed (history), input arrays, or both a speed history and an
        ``accel_x`` input.
    """
    inputs = dict(inputs or {})
    U = np.zeros((t.size, nu))
    for name, val in inputs.items():
        U[:, index(name)] = _signal(name, val, t)
    if isinstance(speed, (tuple, list)) and len(speed) == 2:
        if "accel_x" in inputs or any(str(n).endswith("_accel_x") for n in inputs):
            raise InputShapeError("give a speed history or an accel_x input, not both")
        tv, vv = (np.asarray(a, dtype=float) for a in speed)
        if tv.ndim != 1 or tv.shape != vv.shape or tv.size < 2:
            raise InputShapeError("speed history (t_v, v) must be two 1-D arrays of equal "
                                  "length >= 2")
        if not (np.all(np.isfinite(tv)) and np.all(np.isfinite(vv))) or np.any(np.diff(tv) <= 0):
            raise InputShapeError("speed history must be finite with strictly increasing t_v")
        if np.any(vv < 0):
            i = int(np.argmax(vv < 0))
            raise InputShapeError(f"speed history must be >= 0 m/s (the car drives forward "
                                  f"along the road), got v = {float(vv[i])!r} at t_v = "
                                  f"{float(tv[i])!r} s")
        v_grid = np.interp(t, tv, vv)
        acc = np.diff(v_grid) / np.diff(t)
        ia = index("accel_x")
        U[:-1, ia] = acc
        U[-1, ia] = acc[-1]
        return U, float(v_grid[0])
    if isinstance(speed, bool) or not isinstance(speed, (int, float, np.floating)) \
            or not math.isfinite(speed):
        raise InputShapeError(f"speed must be a finite number or a (t_v, v) history, "
                              f"got {speed!r}")
    if speed < 0:
        raise InputShapeError(f"speed must be >= 0 m/s (the car drives forward along the "
                              f"road), got {speed!r}")
    return U, float(speed)


def _signal(name, value, t):
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(t.size, float(arr))
    if arr.shape != t.shape:
        raise InputShapeError(f"input {name!r} must be a scalar or have one value per time "
                              f"point ({t.size}), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputShapeError(f"input {name!r} must be finite")
    return arr
