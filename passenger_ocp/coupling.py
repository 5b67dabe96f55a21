"""Vehicle + passenger: the one coupling of the half-car and the passenger model.

:class:`CoupledModel` joins :class:`vehicle.HalfCar` and
:class:`passenger_ocp.PassengerModel` into one CasADi system (a
:class:`ridecore.DynamicModel`) ``xdot = f(x, u, p)`` with ``x = [x_vehicle; x_passenger]``,
``u`` = the vehicle's inputs and ``p = [p_vehicle; p_passenger]``. It is the only code that
connects the vehicle's seat motion to the passenger: the optimal-control plants and the
study evaluators use its functions.

Names
-----
Every coupled signal and parameter carries a prefix with ``_`` as separator:
``vehicle_z_body``, ``vehicle_tyre_load_f``, ``passenger_L4L5_axial_force``,
``passenger_heave_vel`` (the passenger's inputs, as driven by the vehicle), in two-way mode
``coupling_seat_force_x|z`` and ``coupling_seat_moment_y`` (the passenger's reaction in the
vehicle's axes), parameters ``vehicle_k_f``, ``passenger_k_seat``. Look-ups and results also
accept the unprefixed name where it is unique (:attr:`CoupledModel.aliases`,
:attr:`CoupledModel.p_aliases`).

Coupling
--------
``connections`` maps each passenger input to a vehicle output by name (default: the
vehicle outputs of the same names, ``heave_vel``, ``cruise_vel``, ``pitch_vel``, already in
the passenger's conventions). Any vehicle output that does not depend on the seat-force
inputs may be used (e.g. ``'seat_vel_z'`` for ``heave_vel``). A passenger input that is
not connected (an active seat's ``seat_force``) is an input of the coupled model of its
own, ``passenger_<name>``, after the vehicle's inputs; the vehicle's actuator inputs
(``vehicle_front_force``, ``vehicle_rear_force``) are among the vehicle's.

* ``coupling='one-way'``: the vehicle's seat motion drives the passenger; the vehicle
  does not feel the passenger.
* ``coupling='two-way'``: additionally the force and moment that seat + passenger exert on
  the vehicle at the seat base H are fed into the vehicle's ``seat_force_x``,
  ``seat_force_z``, ``seat_moment_y`` (body axes: x forward, z up, moment nose-up
  positive), added to any external values of these inputs. The passenger's base axes
  differ only by the direction of x (``X_b = -x_p``), hence ``F_x,b = -F_x,p``,
  ``F_z,b = F_z,p`` and ``M_b = -M_p``. The moment is taken from the angular-momentum
  balance of seat + passenger about H (``base_moment='momentum'``, default) or from the
  passenger model's ``base_moment`` output (``'model'``); ``docs/model.md`` (Coupling)
  explains why they differ.
"""

from __future__ import annotations

import time
from collections.abc import Mapping

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

import vehicle as vm
from ridecore.model import DynamicModel, EquilibriumPoint, finite_number
from ridecore.response import TimeResponse
from ridecore.signals import prefixed, unique_aliases
from vehicle.halfcar import input_history
from vehicle.halfcar import time_grid as _time_grid

from .compiled import call_numeric, outputs_over
from .errors import EquilibriumError, InputShapeError, ParameterError, SignalError, SolverError
from .model import _COMPILED_CVODES, PassengerModel
from .names import BODIES as _BODIES
from .parameters import PassengerParameters
from .parameters import PassengerParameters
from .threads import check_threads, thread_limit
from .validity import assess

__all__ = ["CoupledModel", "CoupledEquilibrium", "DEFAULT_CONNECTIONS"]

#: Default connections: passenger input name -> vehicle output name.
DEFAULT_CONNECTIONS = {"heave_vel": "heave_vel", "cruise_vel": "cruise_vel",
                       "pitch_vel": "pitch_vel"}

_COUPLINGS = ("one-way", "two-way")
_SEAT_INPUTS = ("seat_force_x", "seat_force_z", "seat_moment_y")
_VEHICLE_POSITIONS = ("z_body", "pitch", "z_wheel_f", "z_wheel_r")
_VEHICLE_ACCELERATIONS = ("vz_body", "pitch_rate", "vz_wheel_f", "vz_wheel_r")


class CoupledEquilibrium(EquilibriumPoint):
    """Static (or steadily moving) equilibrium of the coupled system.

    Attributes
    ----------
    x : numpy.ndarray
        Coupled state ``[x_vehicle; x_passenger]`` (at the requested speed).
    u : numpy.ndarray
        Zero vehicle input.
    residual : float
        ``max |xdot|`` at rest (mixed units).
    iterations : int
        Newton iterations.
    outputs : dict
        Every coupled output by name at ``x``.
    """


class CoupledModel(DynamicModel):
    """Half-car + passenger as one CasADi system.

    Parameters
    ----------
    vehicle : vehicle.HalfCar or vehicle.HalfCarParameters, optional
        The vehicle (default ``HalfCar()``). A ``HalfCar`` keeps its smoothing options;
        its built-in road is replaced by ``road`` when given.
    passenger : PassengerModel or PassengerParameters, optional
        The passenger (default ``PassengerModel()``).
    coupling : {'one-way', 'two-way'}, keyword-only
        Default ``'one-way'`` (see the module docstring).
    road : vehicle.RoadProfile, optional, keyword-only
        Road built into the vehicle dynamics (front tyre at the ``distance`` state).
        Default: the vehicle's own road, or none (the road inputs are the whole road).
    connections : dict, optional, keyword-only
        ``{passenger input: vehicle output}``, merged over :data:`DEFAULT_CONNECTIONS`.
    base_moment : {'momentum', 'model'}, optional, keyword-only
        Two-way only: the moment fed to the vehicle (module docstring).

    Attributes
    ----------
    dynamics, dynamics_smooth : casadi.Function
        ``(x, u, p) -> xdot``: exact vehicle and passenger / both smooth forms.
    outputs, outputs_smooth : casadi.Function
        ``(x, u, p) -> y`` (:attr:`output_names`).
    passenger_inputs : casadi.Function
        ``(x_vehicle, u, p_vehicle) -> u_passenger``: the connected vehicle outputs and
        the free passenger inputs (``u`` is the coupled input vector).
    free_passenger_inputs : tuple of str
        Unconnected passenger inputs (unprefixed), coupled inputs ``passenger_<name>``.
    state_names, input_names, output_names, p_names : tuple of str
    aliases, p_aliases : dict
        Unique unprefixed names of signals and parameters.
    p : numpy.ndarray
        Default parameter vector ``[p_vehicle; p_passenger]``.
    car : vehicle.HalfCar
    passenger : PassengerModel
    nxv, nxp, npv, npp : int
        Vehicle and passenger state and parameter counts.

    Raises
    ------
    SignalError
        Unknown passenger input or vehicle output in ``connections`` (lists valid names),
        or a vehicle output that depends on the seat-force inputs (algebraic loop).
    ParameterError
        Bad ``coupling``, ``base_moment`` or model arguments.
    """

    name = "coupled"

    def __init__(self, vehicle: vm.HalfCar | vm.HalfCarParameters | None = None,
                 passenger: PassengerModel | PassengerParameters | None = None, *,
                 coupling: str = "one-way", road: vm.RoadProfile | None = None,
                 connections: Mapping[str, str] | None = None,
                 base_moment: str = "momentum") -> None:
        if coupling not in _COUPLINGS:
            raise ParameterError(f"coupling must be one of {_COUPLINGS}, got {coupling!r}")
        if base_moment not in ("momentum", "model"):
            raise ParameterError(f"base_moment must be 'momentum' or 'model', got {base_moment!r}")
        if road is not None and not isinstance(road, vm.RoadProfile):
            raise InputShapeError(f"road must be a vehicle.RoadProfile, got {road!r}")
        if vehicle is None:
            car = vm.HalfCar(road=road)
        elif isinstance(vehicle, vm.HalfCarParameters):
            car = vm.HalfCar(vehicle, road=road)
        elif isinstance(vehicle, vm.HalfCar):
            car = vehicle if road is None or road is vehicle.road else vm.HalfCar(
                vehicle.params, smooth=vehicle.smooth, smooth_velocity=vehicle.smooth_velocity,
                road=road, actuators=vehicle.actuators.limits)
        else:
            raise ParameterError(f"vehicle must be a HalfCar or HalfCarParameters, got "
                                 f"{type(vehicle).__name__}")
        if passenger is None:
            passenger = PassengerModel()
        elif isinstance(passenger, PassengerParameters):
            passenger = PassengerModel(passenger)
        elif not isinstance(passenger, PassengerModel):
            raise ParameterError(f"passenger must be a PassengerModel or PassengerParameters, "
                                 f"got {type(passenger).__name__}")
        self.car, self.passenger, self.coupling, self.road = car, passenger, coupling, car.road
        self.base_moment = base_moment
        self.nxv, self.nxp = car.nx, passenger.nx
        self.npv, self.npp = car.np, passenger.np
        self.connections = self._check_connections(connections)
        #: Passenger inputs without a connection: inputs of the coupled model of their own.
        self.free_passenger_inputs = tuple(n for n in passenger.input_names
                                           if n not in self.connections)
        self._connected = tuple(n for n in passenger.input_names if n in self.connections)
        nu = car.nu + len(self.free_passenger_inputs)
        xv = ca.SX.sym("xv", car.nx)
        uv = ca.SX.sym("u", nu)
        pv = ca.SX.sym("pv", car.np)
        self.passenger_inputs = ca.Function(
            "passenger_inputs", [xv, uv, pv], [self._passenger_input_expr(xv, uv, pv)],
            ["x_vehicle", "u", "p_vehicle"], ["u_passenger"])
        extra = prefixed("coupling", _SEAT_INPUTS) if coupling == "two-way" else ()
        self.state_names = prefixed("vehicle", car.state_names) + prefixed(
            "passenger", passenger.state_names)
        self.input_names = (prefixed("vehicle", car.input_names)
                            + prefixed("passenger", self.free_passenger_inputs))
        self.output_names = (prefixed("vehicle", car.output_names)
                             + prefixed("passenger", self._connected)
                             + prefixed("passenger", passenger.output_names) + extra)
        self.p_names = prefixed("vehicle", car.p_names) + prefixed("passenger", passenger.p_names)
        allnames = self.state_names + self.input_names + self.output_names
        if len(set(allnames)) != len(allnames):  # pragma: no cover - guarded by construction
            raise SignalError("coupled signal names are not unique")
        self.aliases = unique_aliases(allnames)
        self.p_aliases = unique_aliases(self.p_names)
        units = {}
        for pre, m in (("vehicle", car), ("passenger", passenger)):
            units.update({f"{pre}_{k}": v for k, v in m.units.items()})
        units.update({"coupling_seat_force_x": "N", "coupling_seat_force_z": "N",
                      "coupling_seat_moment_y": "N m"})
        self.units = units
        self.p = np.concatenate([car.p, passenger.p])
        x = ca.SX.sym("x", self.nx)
        p = ca.SX.sym("p", self.np)
        for tag, smooth in (("", False), ("_smooth", True)):
            xdot, y = self._compose(x, uv, p, smooth=smooth)
            setattr(self, "dynamics" + tag, ca.Function(
                "coupled" + tag, [x, uv, p], [xdot], ["x", "u", "p"], ["xdot"]))
            setattr(self, "outputs" + tag, ca.Function(
                "coupled_outputs" + tag, [x, uv, p], [y], ["x", "u", "p"], ["y"]))
        self._eq_cache: dict = {}
        self._sim_cache: dict[int, CoupledModel] = {}

    # ---- construction ----------------------------------------------------------------------
    def _check_connections(self, connections):
        if connections is None:
            connections = {}
        if not isinstance(connections, dict):
            raise InputShapeError(f"connections must be a dict {{passenger input: vehicle "
                                  f"output}}, got {connections!r}")
        conn = dict(DEFAULT_CONNECTIONS)
        valid_p = tuple(self.passenger.input_names)
        valid_v = tuple(self.car.output_names)
        for k, v in connections.items():
            if k not in valid_p:
                raise SignalError(f"unknown passenger input {k!r} in connections; valid "
                                  f"passenger inputs are: {', '.join(valid_p)}")
            if v not in valid_v:
                raise SignalError(f"unknown vehicle signal {v!r} for passenger input {k!r}; "
                                  f"valid vehicle signals are: {', '.join(valid_v)}")
            conn[k] = v
        # no algebraic loop: the driving signals must not depend on the seat-force inputs
        car = self.car
        xs, us, ps = ca.SX.sym("x", car.nx), ca.SX.sym("u", car.nu), ca.SX.sym("p", car.np)
        y = car.outputs(xs, us, ps)
        seat_u = ca.vertcat(*[us[car.input_index(n)] for n in _SEAT_INPUTS])
        for k, v in conn.items():
            if ca.depends_on(y[car.output_index(v)], seat_u):
                raise SignalError(f"vehicle signal {v!r} (for {k!r}) depends on the seat "
                                  f"force inputs (algebraic loop); use a kinematic signal "
                                  f"such as: {', '.join(car.passenger_input_names)}, "
                                  "seat_vel_x, seat_vel_z, seat_pitch_rate")
        return conn

    def _passenger_input_expr(self, xv, u, pv):
        """The passenger's inputs as expressions of the vehicle's state, the coupled input
        and the vehicle's parameters: the connected vehicle outputs (the same in exact and
        smooth form: kinematic signals do not depend on the one-sided terms) and the free
        passenger inputs, which follow the vehicle's in ``u``."""
        nv = self.car.nu
        y = self.car.outputs(xv, u[:nv], pv)
        free = {n: u[nv + k] for k, n in enumerate(self.free_passenger_inputs)}
        return ca.vertcat(*[y[self.car.output_index(self.connections[n])]
                            if n in self.connections else free[n]
                            for n in self.passenger.input_names])

    def _momentum_moment(self, xp, yp, pp):
        """Moment about H that the vehicle must apply to seat + passenger, from the
        angular-momentum balance ``sum r_i x m_i (a_i - g) + I_i alpha_i`` (N m, passenger
        base axes, positive from +x to +z). The seat mass's fore-aft acceleration is
        taken as zero (rigid with the base, as its quasi-static guide in the model)."""
        pm = self.passenger
        si = pm.state_index
        P = {n: pp[i] for i, n in enumerate(pm.p_names)}
        thp = xp[si("base_pitch")]
        gx, gz = -P["g"] * ca.sin(thp), -P["g"] * ca.cos(thp)
        yi = {n: i for i, n in enumerate(pm.output_names)}
        total = 0
        for b in _BODIES:
            m, J = P[f"m_{b}"], P[f"I_{b}"]
            fx = m * (yp[yi[f"{b}_acc_x"]] - gx)
            fz = m * (yp[yi[f"{b}_acc_z"]] - gz)
            total = total + xp[si(f"{b}_x")] * fz - xp[si(f"{b}_z")] * fx \
                + J * yp[yi[f"{b}_alpha"]]
        zs = -xp[si("cushion_q")]
        total = total - zs * P["m_seat"] * (0 - gx)
        return total

    def compose(self, x: ca.SX, u: ca.SX, p: ca.SX, passenger_dynamics: ca.Function, *,
                smooth: bool = False) -> ca.SX:
        """The one-way coupled right-hand side with any passenger right-hand side.

        Parameters
        ----------
        x, u : casadi.SX
            Coupled state (vehicle first) and coupled input (the vehicle's, then the free
            passenger inputs).
        p : casadi.SX
            ``[p_vehicle; theta]``, ``theta`` whatever ``passenger_dynamics`` takes.
        passenger_dynamics : casadi.Function
            ``(x_passenger, u_passenger, theta) -> xdot_passenger`` (e.g. a linearized
            passenger).
        smooth : bool, keyword-only
            The vehicle's smooth form.

        Returns
        -------
        casadi.SX
            ``xdot``.
        """
        nv, npv = self.nxv, self.npv
        xv, xp, pv, th = x[:nv], x[nv:], p[:npv], p[npv:]
        car_f = self.car.dynamics_smooth if smooth else self.car.dynamics
        up = self._passenger_input_expr(xv, u, pv)
        return ca.vertcat(car_f(xv, u[:self.car.nu], pv), passenger_dynamics(xp, up, th))

    def _compose(self, x, uv, p, *, smooth):
        car, pm = self.car, self.passenger
        nv, npv = self.nxv, self.npv
        xv, xp, pv, pp = x[:nv], x[nv:], p[:npv], p[npv:]
        up = self._passenger_input_expr(xv, uv, pv)
        pdyn = pm.dynamics_smooth if smooth else pm.dynamics
        pout = pm.outputs_smooth if smooth else pm.outputs
        car_f = car.dynamics_smooth if smooth else car.dynamics
        car_y = car.outputs_smooth if smooth else car.outputs
        yp = pout(xp, up, pp)
        u_eff = uv[:car.nu]
        extra = []
        if self.coupling == "two-way":
            yi = {n: i for i, n in enumerate(pm.output_names)}
            m_base = yp[yi["base_moment"]]
            if self.base_moment == "momentum":
                m_base = -self._momentum_moment(xp, yp, pp)
            # passenger base axes (x rearward) -> body axes (x forward): see module doc
            fb = ca.vertcat(-yp[yi["base_force_x"]], yp[yi["base_force_z"]], -m_base)
            u_eff = ca.vertcat(*[uv[i] + fb[_SEAT_INPUTS.index(n)] if n in _SEAT_INPUTS
                                 else uv[i] for i, n in enumerate(car.input_names)])
            extra = [fb]
        xdot = ca.vertcat(car_f(xv, u_eff, pv), pdyn(xp, up, pp))
        iconn = [pm.input_names.index(n) for n in self._connected]
        up_conn = up if len(iconn) == pm.nu else ca.vertcat(*[up[i] for i in iconn])
        y = ca.vertcat(car_y(xv, u_eff, pv), up_conn, yp, *extra)
        return xdot, y

    # ---- parameters -------------------------------------------------------------------------
    def split_p(self, p: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(p_vehicle, p_passenger)`` of a coupled parameter vector (default :attr:`p`)."""
        pv = self.validate_p(p)
        return pv[:self.npv], pv[self.npv:]

    def validate_p(self, p: ArrayLike | None = None) -> np.ndarray:
        """The coupled parameter vector, each part validated by its model."""
        pv = super().validate_p(p)
        self.car.validate_p(pv[:self.npv])
        self.passenger.validate_p(pv[self.npv:])
        return pv

    # ---- equilibrium -------------------------------------------------------------------------
    def _converged(self, f, x, pv, tol):
        """``max |xdot| < tol``, or (for tiny passenger masses, where accelerations amplify
        round-off) the vehicle part below ``tol`` and the passenger's unbalanced forces at
        round-off relative to its largest force."""
        f = np.asarray(f, dtype=float).ravel()
        if np.max(np.abs(f)) < tol:
            return True
        nv = self.nxv
        return (np.max(np.abs(f[:nv])) < tol and
                self.passenger._force_residual(f[nv:], pv[self.npv:], x[nv:]) < 1e-12)

    def _equilibrium_function(self, held_key, eqs):
        """``(z, p, distance) -> (x, g, dg/dz)`` with ``z = [vehicle positions; w]``: the
        vehicle's four acceleration rows of the coupled dynamics and the passenger's
        :class:`~passenger_ocp.model.EquilibriumEquations` under the car's pitch."""
        cache = self.__dict__.setdefault("_eq_functions", {})
        if held_key in cache:
            return cache[held_key]
        car = self.car
        ipos = [car.state_index(n) for n in _VEHICLE_POSITIONS]
        iacc = [car.state_index(n) for n in _VEHICLE_ACCELERATIONS]
        z = ca.SX.sym("z", len(ipos) + eqs.nw)
        p = ca.SX.sym("p", self.np)
        dist = ca.SX.sym("distance")
        xv = [ca.SX(0.0)] * car.nx
        for k, i in enumerate(ipos):
            xv[i] = z[k]
        xv[car.state_index("distance")] = dist
        pitch = xv[car.state_index("pitch")]
        xp, gp = eqs.fun(z[len(ipos):], p[self.npv:], -pitch)
        x = ca.vertcat(*xv, xp)
        f = self.dynamics(x, ca.DM.zeros(self.nu), p)
        g = ca.vertcat(f[iacc] / 9.81, gp)
        cache[held_key] = ca.Function("coupled_equilibrium", [z, p, dist],
                                      [x, g, ca.jacobian(g, z)],
                                      ["z", "p", "distance"], ["x", "g", "dg_dz"])
        return cache[held_key]

    def equilibrium(self, p: ArrayLike | None = None, *, speed: float = 0.0,
                    distance: float = 0.0, tol: float = 1e-9,
                    max_iter: int = 30) -> CoupledEquilibrium:
        """Static equilibrium of the coupled system, moving at constant ``speed`` (m/s),
        with the front axle at ``distance`` (m) along the model's road.

        The vehicle's four position states and the passenger's equilibrium unknowns
        (:meth:`PassengerModel.equilibrium_equations`, the held set of the passenger's own
        equilibrium) are solved together by Newton's method, with the passenger's base
        tilted by the car's pitch (``base_pitch = -pitch``), until ``max |xdot| < tol`` at
        rest. One-way, the vehicle's statics do not see the passenger; two-way, the
        passenger's weight loads the car. The state is then moved into steady translation
        at ``speed`` (:meth:`PassengerModel.moving_with_base`).

        Parameters
        ----------
        p : array_like, optional
            Coupled parameter vector (default :attr:`p`).
        speed, distance : float, keyword-only
        tol : float, keyword-only
            Required ``max |xdot|`` (mixed units).
        max_iter : int, keyword-only

        Returns
        -------
        CoupledEquilibrium

        Raises
        ------
        EquilibriumError
            If the residual does not fall below ``tol``.
        """
        speed = finite_number("speed", speed)
        distance = finite_number("distance", distance)
        tol = finite_number("tol", tol, positive=True)
        pv = self.validate_p(p)
        key = (speed, distance, pv.tobytes(), tol)
        if key in self._eq_cache:
            return self._eq_cache[key]
        pm, car = self.passenger, self.car
        eqs = pm.equilibrium_equations(pv[self.npv:])
        fun = self._equilibrium_function((eqs.held, eqs.engage), eqs)
        xv0 = car.equilibrium(pv[:self.npv], distance=distance).x
        z = np.concatenate([xv0[[car.state_index(n) for n in _VEHICLE_POSITIONS]], eqs.w0])
        u0 = np.zeros(self.nu)
        it, res = 0, float("inf")
        for it in range(max_iter + 1):
            x, g, J = (np.asarray(v) for v in fun(z, pv, distance))
            x, g = x.ravel(), g.ravel()
            f = np.asarray(self.dynamics(x, u0, pv)).ravel()
            res = float(np.max(np.abs(f)))
            if self._converged(f, x, pv, tol) or it == max_iter:
                break
            try:
                z = z + np.linalg.solve(J, -g)
            except np.linalg.LinAlgError:
                z = z + np.linalg.lstsq(J, -g, rcond=None)[0]
        if not np.isfinite(res) or not self._converged(f, x, pv, tol):
            raise EquilibriumError(f"coupled static equilibrium not found: residual {res:.3e} "
                                   f"(required {tol:.1e}) after {it} iterations",
                                   status="newton_not_converged",
                                   stats={"residual": res, "iterations": it}, last_iterate=x)
        if speed != 0.0:
            x = self._moving(x, speed, pv)
        eq = CoupledEquilibrium(x, u0, res, self.evaluate_outputs(x, u0, pv), it,
                                self.state_names)
        self._eq_cache[key] = eq
        return eq

    def _moving(self, x, speed, pv):
        x = x.copy()
        car = self.car
        x[car.state_index("speed")] = speed
        up = np.asarray(self.passenger_inputs(x[:self.nxv], np.zeros(self.nu),
                                              pv[:self.npv])).ravel()
        up[2] = 0.0
        x[self.nxv:] = self.passenger.moving_with_base(x[self.nxv:], up)
        return x

    # ---- simulation --------------------------------------------------------------------------
    def simulate(self, road: vm.RoadProfile | None = None, *,
                 speed: float | tuple[ArrayLike, ArrayLike] = 10.0,
                 t: ArrayLike | None = None, t_end: float | None = None, dt: float = 0.005,
                 start: float = 0.0, inputs: Mapping[str, ArrayLike] | None = None,
                 x0: ArrayLike | None = None, p: ArrayLike | None = None,
                 smooth: bool = False, rtol: float = 1e-6, atol: float = 1e-8,
                 max_step: float | None = None, max_num_steps: int = 1000000,
                 compiled: bool = False, threads: int | None = None) -> TimeResponse:
        """Simulate the coupled system over a road with CVODES (one run, dense LU).

        Parameters
        ----------
        road : vehicle.RoadProfile, optional
            Road; default the model's road (flat if none). A different road builds (and
            caches) a coupled model with that road.
        speed : float or (array_like, array_like), keyword-only
            Constant forward speed in m/s (default 10) or a history ``(t_v, v)`` (linear
            interpolation; the speed state follows it via piecewise-constant ``accel_x``).
        t : array_like, optional, keyword-only
            Output time grid (s, strictly increasing); or ``t_end`` and ``dt`` (s).
        start : float, keyword-only
            Initial distance of the front axle along the road (m).
        inputs : dict, optional, keyword-only
            Coupled inputs by name (vehicle inputs plain or ``vehicle_`` prefixed, free
            passenger inputs such as ``seat_force`` plain or ``passenger_`` prefixed),
            scalars or one value per grid point, piecewise constant over the grid
            intervals.
        x0 : array_like, optional, keyword-only
            Initial coupled state; default :meth:`equilibrium` at the initial speed and at
            ``start``.
        p : array_like, optional, keyword-only
            Parameter vector (default :attr:`p`).
        smooth : bool, keyword-only
            Integrate :attr:`dynamics_smooth` (faster; the passenger's and the tyres'
            one-sided elements blended).
        rtol, atol : float, keyword-only
            CVODES tolerances.
        max_step : float, optional, keyword-only
            Largest CVODES step (s); default the grid spacing, so that a short obstacle
            between two output times is not stepped over.
        max_num_steps : int, keyword-only
            CVODES step limit.
        compiled : bool, keyword-only
            Evaluate the coupled dynamics and their Jacobian as C code compiled with the
            system C compiler (:mod:`passenger_ocp.compiled`; cached on disk in
            ``$PASSENGER_OCP_CACHE``, default ``~/.cache/passenger_ocp``); without a C
            compiler it warns and falls back to ``compiled=False``.
        threads : int, optional, keyword-only
            Cap the BLAS/OpenMP threads of every numerical library during the call
            (:func:`passenger_ocp.threads.thread_limit`); default None: the process's
            setting.

        Returns
        -------
        ridecore.TimeResponse
            Every coupled signal by its prefixed (or unique unprefixed) name;
            ``wall_time`` is the CVODES wall time (s), ``stats`` its counters and the
            tolerances used, ``verdict`` the passenger's validity verdict
            (:func:`passenger_ocp.validity.assess`).

        Raises
        ------
        InputShapeError
            Bad road, time grid, speed, inputs or initial state.
        SolverError
            CVODES failed.
        """
        if road is not None and road is not self.road:
            if not isinstance(road, vm.RoadProfile):
                raise InputShapeError(f"road must be a vehicle.RoadProfile, got {road!r}")
            key = id(road)
            if key not in self._sim_cache:
                self._sim_cache = {key: CoupledModel(
                    vm.HalfCar(self.car.params, smooth=self.car.smooth,
                               smooth_velocity=self.car.smooth_velocity, road=road,
                               actuators=self.car.actuators.limits),
                    self.passenger, coupling=self.coupling, connections=self.connections,
                    base_moment=self.base_moment)}
            return self._sim_cache[key].simulate(
                speed=speed, t=t, t_end=t_end, dt=dt, start=start, inputs=inputs, x0=x0, p=p,
                smooth=smooth, rtol=rtol, atol=atol, max_step=max_step,
                max_num_steps=max_num_steps, compiled=compiled, threads=threads)
        threads = check_threads(threads)
        with thread_limit(threads):
            return self._simulate(t=t, t_end=t_end, dt=dt, speed=speed, start=start,
                                  inputs=inputs, x0=x0, p=p, smooth=smooth, rtol=rtol,
                                  atol=atol, max_step=max_step, max_num_steps=max_num_steps,
                                  compiled=compiled, threads=threads)

    def _simulate(self, *, t, t_end, dt, speed, start, inputs, x0, p, smooth, rtol, atol,
                  max_step, max_num_steps, compiled, threads):
        tg = _time_grid(t, t_end, dt)
        pv = self.validate_p(p)
        U, v0 = input_history(tg, speed, inputs, self.nu, self._input_column)
        if x0 is None:
            xinit = self.equilibrium(pv, speed=v0, distance=float(start)).x.copy()
        else:
            xinit = np.asarray(x0, dtype=float).ravel()
            if xinit.shape != (self.nx,) or not np.all(np.isfinite(xinit)):
                raise InputShapeError(f"x0 must be a finite vector of length {self.nx}")
        # dense LU Newton solver: the seat force couples every passenger state into the
        # vehicle, and CasADi's default sparse QR fills in (docs/model.md, simulation cost)
        opts = {"reltol": float(rtol), "abstol": float(atol),
                "max_num_steps": int(max_num_steps), "expand": True, **_COMPILED_CVODES}
        if max_step is None:
            max_step = float(np.min(np.diff(tg)))
        opts["max_step_size"] = finite_number("max_step", max_step, positive=True)
        F = self._compiled_f(smooth) if compiled else None
        integ = self._integrator(tg, opts, smooth, F)
        tic, cpu0 = time.perf_counter(), time.process_time()
        try:
            sol, integ_stats = call_numeric(integ, {"x0": xinit, "u": U[:-1].T, "p": pv},
                                            ["xf"])
        except RuntimeError as exc:
            raise SolverError(f"CVODES failed: {exc}", status=str(exc),
                              stats=getattr(exc, "stats", {})) from exc
        wall, cpu = time.perf_counter() - tic, time.process_time() - cpu0
        X = np.empty((tg.size, self.nx))
        X[0] = xinit
        X[1:] = sol["xf"].T
        Y = outputs_over(self.outputs_smooth if smooth else self.outputs, X, U, pv)
        stats = {**integ_stats, "rtol": float(rtol), "atol": float(atol),
                 "smooth": bool(smooth), "compiled": F is not None, "threads": threads,
                 "t_proc_integration": cpu}
        res = TimeResponse(tg, X, U, Y, state_names=self.state_names,
                           input_names=self.input_names, output_names=self.output_names,
                           units=self._response_units(), aliases=self.aliases, stats=stats,
                           wall_time=wall, name=self.name, p=pv)
        res.verdict = assess(res, self)
        return res

    def _input_column(self, name):
        """Column of a coupled input given by its full, unique unprefixed, or vehicle
        name (SignalError lists the valid names)."""
        if name in self.input_names or name in self.aliases:
            return self.input_index(name)
        return self.input_index(name if name.startswith("vehicle_") else "vehicle_" + name)

    def _integrator(self, tg, opts, smooth, F):
        """The CVODES integrator over the output grid ``tg`` (cached: a study runs the
        same grid and options for every case)."""
        key = (tg.tobytes(), smooth, F is not None,
               tuple(sorted((k, repr(v)) for k, v in opts.items())))
        cache = self.__dict__.setdefault("_int_cache", {})
        if key in cache:
            return cache[key]
        if F is None:
            f = self.dynamics_smooth if smooth else self.dynamics
            xs, us, ps = (ca.SX.sym("x", self.nx), ca.SX.sym("u", self.nu),
                          ca.SX.sym("p", self.p.size))
        else:
            f = F
            opts = {k: v for k, v in opts.items() if k != "expand"}
            xs, us, ps = (ca.MX.sym("x", self.nx), ca.MX.sym("u", self.nu),
                          ca.MX.sym("p", self.p.size))
        dae = {"x": xs, "u": us, "p": ps, "ode": f(xs, us, ps)}
        integ = ca.integrator("coupled_sim", "cvodes", dae, float(tg[0]), tg[1:], opts)
        if len(cache) > 8:
            cache.clear()
        cache[key] = integ
        return integ

    def _compiled_f(self, smooth):
        """Compiled copy of :attr:`dynamics` / :attr:`dynamics_smooth`, or None (with a
        warning) when no C compiler is available."""
        from .compiled import compiled_or_none
        cache = self.__dict__.setdefault("_cfun", {})
        if smooth not in cache:
            cache[smooth] = compiled_or_none(self.dynamics_smooth if smooth else self.dynamics,
                                             stacklevel=3)
        return cache[smooth]

    def __repr__(self):
        return (f"CoupledModel(coupling={self.coupling!r}, road={self.road!r}, "
                f"connections={self.connections!r})")
