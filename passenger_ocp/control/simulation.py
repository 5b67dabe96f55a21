"""Closed loop of a linear controller and the exact nonlinear vehicle (+ passenger).

:func:`simulate_closed_loop` integrates, in one CVODES run, the nonlinear coupled model
(or half-car) driving over a road built into its dynamics, together with the controller's
states:

.. math::

    \\dot x = f(x, u(x, x_k), p), \\quad \\dot x_k = A_k x_k + B_k m(x, u),
    \\quad u = C_k x_k + D_k m, \\quad m = h_m(x, u) - m_0 + n(t)

* the controls ``u`` are the model's actuator inputs (commanded forces); the model
  saturates them at each actuator's ``max_force`` (and lags them with its bandwidth), so
  the applied force ``<a>_actuator_force`` never exceeds the limit;
* measurements ``m`` are deviations from the plant's operating point: model outputs and
  states, index terms, or the minimal coordinates ``z_<i>`` of the plant
  (``z = P (x - x0)``, :func:`passenger_ocp.control.controller.state_projection`; the
  speed and distance entries do not count, and road inputs must be rate-free, i.e. no
  tyre damping, for the projection to be exact);
* ``n(t)``: optional sensor noise, Gaussian, piecewise constant over the output grid,
  with the given standard deviations (a fixed seed).

A measurement fed straight through (``D_k != 0``) must not depend on the controls (no
algebraic loop). The run is at the plant's operating speed (constant).

The result carries the :mod:`passenger_ocp.validity` verdict of the passenger (coupled
models) and the actuator checks: largest applied force and largest travel from the
operating point against each actuator's limits. ``success`` is False when the verdict is
invalid, a travel exceeds ``max_stroke`` or the integration failed to finish.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ridecore.model import finite_number
from ridecore.response import TimeResponse

from ..errors import InputShapeError, SignalError, SolverError
from .controller import _z_index, state_projection

if TYPE_CHECKING:
    import vehicle

    from .controller import Controller

__all__ = ["ClosedLoopRun", "simulate_closed_loop"]


@dataclasses.dataclass(frozen=True, eq=False)
class ClosedLoopRun:
    """A nonlinear closed-loop run.

    Attributes
    ----------
    response : ridecore.TimeResponse
        Model states then ``controller_<state>``; inputs: the model's (the commanded
        forces among them) then ``noise_<measurement>``; outputs: the model's (applied
        forces ``<...>_actuator_force`` among them) then ``measured_<measurement>``.
    success : bool
        No invalid verdict, every travel within its ``max_stroke``.
    messages : tuple of str
        Why not, with the numbers.
    force : dict
        ``{control: largest |applied force| (N)}``.
    command : dict
        ``{control: largest |commanded force| (N)}``.
    travel : dict
        ``{control: largest |travel - travel at the operating point| (m)}``.
    verdict : Verdict or None
        The passenger's validity verdict (coupled models).
    """

    response: TimeResponse
    success: bool
    messages: tuple
    force: dict
    command: dict
    travel: dict
    verdict: object = None


def _road_model(model, road):
    import vehicle as vm

    from ..coupling import CoupledModel

    if isinstance(model, CoupledModel):
        car = model.car
        car_r = vm.HalfCar(car.params, smooth=car.smooth, smooth_velocity=car.smooth_velocity,
                           road=road, actuators=car.actuators.limits)
        return CoupledModel(car_r, model.passenger, coupling=model.coupling,
                            connections=model.connections, base_moment=model.base_moment)
    if isinstance(model, vm.HalfCar):
        return vm.HalfCar(model.params, smooth=model.smooth,
                          smooth_velocity=model.smooth_velocity, road=road,
                          actuators=model.actuators.limits)
    raise InputShapeError(f"the closed loop runs a vehicle over a road: the plant's model must "
                          f"be a CoupledModel or a vehicle.HalfCar, got {type(model).__name__}")


def _measurements(plant, model, names, x, u, x0, u0, p):
    """CasADi expressions of the measurements (deviations) at ``(x, u)``."""
    from .plant import plant_outputs

    otable = plant_outputs(plant.model, getattr(plant, "index_weights", None))
    y = model.outputs(x, u, p)
    y0 = np.asarray(model.outputs(x0, u0, p)).ravel()
    nz = plant.basis.shape[1]
    mask = np.ones(model.nx)
    for n in ("speed", "distance", "vehicle_speed", "vehicle_distance"):
        if n in model.state_names:
            mask[model.state_names.index(n)] = 0.0
    P = None
    out = []
    for n in names:
        k = _z_index(n, nz)
        if k is not None:
            if P is None:
                if plant.basis.shape[0] != model.nx:
                    raise SignalError("state measurements z_<i> need a plant without "
                                      "acceleration disturbances (its full state must be "
                                      "the model's)")
                P = state_projection(plant)
            out.append(ca.mtimes(ca.DM(P[k] * mask).T, x - ca.DM(x0)))
            continue
        if n not in otable:
            raise SignalError(f"the measurement {n!r} is not a signal of the model (weighted "
                              f"signals <signal>_w are filter outputs: measure the signal)")
        src, gain = otable[n]
        if src in model.output_names:
            i = model.output_names.index(src)
            out.append(gain * (y[i] - y0[i]))
        else:
            i = model.state_names.index(src)
            out.append(x[i] - x0[i])
    return ca.vertcat(*out)


def _integrator(name, x, u, ode, grid, opts, compiled, kind):
    """CVODES over ``grid`` of ``dx/dt = ode(x, u)`` (``u`` piecewise constant on the grid
    (``kind='u'``) or a parameter (``kind='p'``)), optionally through generated C code."""
    if compiled:
        from ..compiled import compiled_or_none

        rhs = compiled_or_none(ca.Function(f"{name}_rhs", [x, u], [ode]), stacklevel=4)
        if rhs is not None:
            xm, um = ca.MX.sym("x", x.numel()), ca.MX.sym("u", u.numel())
            return ca.integrator(name, "cvodes", {"x": xm, kind: um, "ode": rhs(xm, um)},
                                 0.0, grid, opts)
    return ca.integrator(name, "cvodes", {"x": x, kind: u, "ode": ode}, 0.0, grid, opts)


def _sampled(controller, model, pv, x, uc_sym, u_of, m_dep, smooth, xs, tg, dt, opts, rng,
             sig, meas, compiled):
    """The sampled-data loop: plant over each sample interval with the command held."""
    k = controller.sys
    Ts = controller.sample_time
    if Ts is None:
        raise InputShapeError(f"controller {controller.name!r} has a step law but a "
                              f"continuous sys: give its sys the sample time")
    n_sub = int(round(Ts / dt))
    if n_sub < 1 or abs(n_sub * dt - Ts) > 1e-9 * Ts:
        raise InputShapeError(f"the controller's sample time {Ts:g} s must be a whole "
                              f"multiple of dt = {dt:g} s")
    n_t = tg.size - 1
    if n_t % n_sub:
        raise InputShapeError(f"t_end must be a whole number of sample times {Ts:g} s")
    if controller.step is not None:
        law = controller.step
    else:
        Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float).reshape(sh) for M, sh in (
            (k.A, (k.nstates, k.nstates)), (k.B, (k.nstates, k.ninputs)),
            (k.C, (k.noutputs, k.nstates)), (k.D, (k.noutputs, k.ninputs))))

        def law(xk, mk):
            return Ck @ xk + Dk @ mk, Ak @ xk + Bk @ mk

    f = (model.dynamics_smooth if smooth else model.dynamics)(x, u_of(uc_sym), pv)
    grid = tg[1:n_sub + 1]
    integ = _integrator("sampled_loop", x, uc_sym, f, grid, opts, compiled, "p")
    mfun = ca.Function("meas", [x, uc_sym], [m_dep])
    n_s = n_t // n_sub
    nu = uc_sym.numel()
    Xs = np.zeros((tg.size, x.numel()))
    Xk = np.zeros((tg.size, k.nstates))
    Uc = np.zeros((tg.size, nu))
    Mm = np.zeros((tg.size, len(meas)))
    Nn = np.zeros((tg.size, len(meas)))
    Xs[0] = xs
    xk = np.zeros(k.nstates)
    u_prev = np.zeros(nu)
    sd = np.array([sig.get(n, 0.0) for n in meas])
    t_ctrl = 0.0
    tic = time.perf_counter()
    for i in range(n_s):
        a = i * n_sub
        noise = rng.normal(0.0, 1.0, len(meas)) * sd
        mk = np.asarray(mfun(Xs[a], u_prev)).ravel() + noise
        t0 = time.perf_counter()
        try:
            u, xk_next = law(xk, mk)
        except SolverError as exc:
            raise SolverError(f"the controller failed at t = {tg[a]:.4g} s: {exc}",
                              status=exc.status, stats=exc.stats) from exc
        t_ctrl += time.perf_counter() - t0
        u = np.asarray(u, dtype=float).ravel()
        try:
            sol = integ(x0=Xs[a], p=u)
        except RuntimeError as exc:
            raise SolverError(f"CVODES failed in the closed loop at t = {tg[a]:.4g} s: "
                              f"{exc}", status=str(exc)) from exc
        Xs[a + 1:a + n_sub + 1] = np.asarray(sol["xf"]).T
        Xk[a:a + n_sub] = xk
        Uc[a:a + n_sub] = u
        Mm[a:a + n_sub] = mk
        Nn[a:a + n_sub] = noise
        xk = np.asarray(xk_next, dtype=float).ravel()
        u_prev = u
    wall = time.perf_counter() - tic
    Xk[-1], Uc[-1], Mm[-1], Nn[-1] = xk, u_prev, Mm[-2], Nn[-2]
    uf = u_of(uc_sym)
    io = ca.Function("io", [x, uc_sym], [uf, model.outputs(x, uf, pv)])
    U, Y = (np.asarray(v).T for v in io.map(tg.size)(Xs.T, Uc.T))
    X = np.hstack([Xs, Xk])
    return X, U, Y, Mm, Nn, wall, {"controller_s": t_ctrl, "samples": n_s,
                                   "sample_time": Ts}


def simulate_closed_loop(controller: Controller, road: vehicle.RoadProfile, *,
                         t_end: float, dt: float = 0.005,
                         start: float = 0.0, noise: Mapping[str, float] | None = None,
                         seed: int = 0,
                         rtol: float = 1e-6, atol: float = 1e-8, smooth: bool = False,
                         max_step: float | None = None,
                         compiled: bool = False) -> ClosedLoopRun:
    """Run a controller on the exact nonlinear model of its plant over a road.

    A sampled controller (discrete ``sys``, or a ``step`` law such as MPC) runs at its
    sample time ``Ts`` (a whole multiple of ``dt``): at ``t_k`` it reads the measurements
    with the force held from the previous sample (sensor noise drawn at the samples),
    computes ``u_k`` and holds it until ``t_{k+1}``; the plant is integrated over each
    interval (one CVODES run per sample). ``response.stats['controller_s']`` is then the
    wall time spent in the controller.

    Parameters
    ----------
    controller : Controller
        Designed on a :class:`ControlPlant` of a CoupledModel or a HalfCar.
    road : vehicle.RoadProfile
        The road, built into the vehicle's dynamics (front tyre at the distance state).
    t_end, dt : float, keyword-only
        Duration and output step (s).
    start : float, keyword-only
        Initial distance of the front axle (m); the run starts from the static equilibrium
        there, at the plant's speed.
    noise : mapping, optional, keyword-only
        ``{measurement: standard deviation}`` (the measurement's unit).
    seed : int, keyword-only
        Seed of the noise.
    rtol, atol : float, keyword-only
        CVODES tolerances.
    smooth : bool, keyword-only
        Integrate the smooth form.
    max_step : float, optional, keyword-only
        Largest CVODES step (s); default ``dt``.
    compiled : bool, keyword-only
        Integrate generated C code of the closed-loop right-hand side and its Jacobian
        (:func:`passenger_ocp.compiled.compiled`, cached on disk); without a C compiler a
        warning is issued and CasADi's virtual machine is used.

    Returns
    -------
    ClosedLoopRun

    Raises
    ------
    InputShapeError
        Bad road, grid or noise, a sample time that is not a multiple of ``dt``.
    SignalError
        Measurements the model does not have, or a direct feedthrough of a measurement that
        depends on the controls (algebraic loop).
    SolverError
        CVODES failed.
    """
    import vehicle as vm

    from ..validity import assess

    plant = controller.plant
    if not isinstance(road, vm.RoadProfile):
        raise InputShapeError(f"road must be a vehicle.RoadProfile, got {road!r}")
    t_end = finite_number("t_end", t_end, positive=True)
    dt = finite_number("dt", dt, positive=True)
    model = _road_model(plant.model, road)
    pv = model.p
    x0 = np.asarray(plant.operating_point.states, dtype=float)
    speed_name = "vehicle_speed" if "vehicle_speed" in model.state_names else "speed"
    speed = float(x0[model.state_index(speed_name)])
    u0 = np.zeros(model.nu)
    icon = [model.input_index(c) for c in controller.controls]
    meas = list(controller.measurements)
    k = controller.sys
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float).reshape(sh) for M, sh in (
        (k.A, (k.nstates, k.nstates)), (k.B, (k.nstates, k.ninputs)),
        (k.C, (k.noutputs, k.nstates)), (k.D, (k.noutputs, k.ninputs))))
    sig = {}
    for n, s in dict(noise or {}).items():
        if n not in meas:
            raise InputShapeError(f"noise on {n!r}: not a measurement of the controller "
                                  f"({', '.join(meas)})")
        sig[n] = finite_number(f"the noise of {n!r}", s, nonneg=True)

    x = ca.SX.sym("x", model.nx)
    xk = ca.SX.sym("xk", k.nstates)
    nz = ca.SX.sym("noise", len(meas))

    def u_of(cmd):
        return ca.vertcat(*[cmd[icon.index(i)] if i in icon else 0.0
                            for i in range(model.nu)])

    m_free = _measurements(plant, model, meas, x, u_of(ca.DM.zeros(len(icon))), x0, u0, pv)
    uc_sym = ca.SX.sym("uc", len(icon))
    m_dep = _measurements(plant, model, meas, x, u_of(uc_sym), x0, u0, pv)
    for j, n in enumerate(meas):
        if controller.sample_time is None and np.any(Dk[:, j] != 0) and \
                ca.depends_on(m_dep[j], uc_sym):
            raise SignalError(f"the controller feeds the measurement {n!r} straight through "
                              f"(D_k != 0) but it depends on the controls: an algebraic loop")
    cmd = ca.mtimes(ca.DM(Ck), xk) + ca.mtimes(ca.DM(Dk), m_free + nz)
    uf = u_of(cmd)
    m = ca.substitute(m_dep, uc_sym, cmd) + nz
    f = (model.dynamics_smooth if smooth else model.dynamics)(x, uf, pv)
    xa = ca.vertcat(x, xk)
    n_t = int(round(t_end / dt))
    tg = np.linspace(0.0, n_t * dt, n_t + 1)
    opts = {"reltol": float(rtol), "abstol": float(atol), "max_num_steps": 10 ** 7,
            "linear_solver": "lapacklu", "linear_solver_options": {"equilibration": False},
            "max_step_size": float(dt if max_step is None else max_step)}
    rng = np.random.default_rng(seed)
    xs = np.asarray(model.equilibrium(pv, speed=speed, distance=float(start)).x)
    xa0 = np.concatenate([xs, np.zeros(k.nstates)])
    stats_extra = {}
    if controller.sample_time is None and controller.step is None:
        N = np.zeros((tg.size, len(meas)))
        for j, n in enumerate(meas):
            if sig.get(n, 0.0) > 0:
                N[:, j] = rng.normal(0.0, sig[n], tg.size)
        ode = ca.vertcat(f, ca.mtimes(ca.DM(Ak), xk) + ca.mtimes(ca.DM(Bk), m))
        integ = _integrator("closed_loop", xa, nz, ode, tg[1:], opts, compiled, "u")
        tic = time.perf_counter()
        try:
            sol = integ(x0=xa0, u=N[:-1].T)
        except RuntimeError as exc:
            raise SolverError(f"CVODES failed in the closed loop: {exc}",
                              status=str(exc)) from exc
        wall = time.perf_counter() - tic
        X = np.vstack([xa0, np.asarray(sol["xf"]).T])
        io = ca.Function("io", [xa, nz], [uf, model.outputs(x, uf, pv), m])
        U, Y, M = (np.asarray(v).T for v in io.map(tg.size)(X.T, N.T))
    else:
        X, U, Y, M, N, wall, stats_extra = _sampled(
            controller, model, pv, x, uc_sym, u_of, m_dep, smooth, xs, tg, dt, opts, rng,
            sig, meas, compiled)
        integ = None
    names_x = tuple(model.state_names) + tuple(f"controller_{s}" for s in k.state_labels)
    names_u = tuple(model.input_names) + tuple(f"noise_{n}" for n in meas)
    names_y = tuple(model.output_names) + tuple(f"measured_{n}" for n in meas)
    units = dict(getattr(model, "units", {}))
    res = TimeResponse(tg, X, np.hstack([U, N]), np.hstack([Y, M]), state_names=names_x,
                       input_names=names_u, output_names=names_y,
                       units={n: units.get(n, "") for n in names_x + names_u + names_y},
                       aliases=getattr(model, "aliases", None), wall_time=wall,
                       stats={**(integ.stats() if integ is not None else {}),
                              **stats_extra, "rtol": float(rtol), "atol": float(atol),
                              "smooth": bool(smooth), "speed": speed,
                              "compiled": bool(compiled)},
                       name=f"{model.name}_{controller.name}")
    verdict = None
    msgs = []
    if hasattr(model, "passenger"):
        verdict = assess(res, model)
        res.verdict = verdict
        if not verdict.valid:
            msgs.append(f"passenger run invalid: {verdict}")
    force, command, travel = {}, {}, {}
    for c in controller.controls:
        applied = c.replace("_force", "_actuator_force")
        force[c] = float(np.max(np.abs(res[applied])))
        command[c] = float(np.max(np.abs(res[c])))
        tname = plant.travel.get(c)
        lim = plant.limits.get(c)
        if tname is not None:
            tr = res[tname]
            ref = (x0[model.state_index(tname)] if tname in model.state_names else
                   float(np.asarray(model.outputs(x0, u0, pv)).ravel()[
                       model.output_index(tname)]))
            travel[c] = float(np.max(np.abs(tr - ref)))
            if lim is not None and lim.max_stroke is not None and travel[c] > lim.max_stroke:
                msgs.append(f"{c}: travel {travel[c]:.4g} m exceeds the stroke limit "
                            f"{lim.max_stroke:g} m")
    return ClosedLoopRun(res, not msgs, tuple(msgs), force, command, travel, verdict)
