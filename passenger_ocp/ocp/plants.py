"""Dynamic systems that a design problem optimizes (the "plant" of the OCP).

A plant gives the transcriptions what they need in CasADi form and the verification
what it needs numerically:

* ``rhs(x, u, theta) -> xdot``: the dynamics used inside the NLP (smooth), where
  ``theta = theta_fn(p, x_eq)`` is a per-design vector computed once per NLP evaluation
  (the parameter vector itself for nonlinear plants; the parameters plus the Jacobians
  at the equilibrium for a linearized plant);
* an :class:`EquilibriumBlock`: the static equilibrium as algebraic equations in extra
  decision variables ``w`` -- ``(x_eq, g) = fun(w, p)`` with ``g = 0`` -- so that a
  design variable that changes the static state (cushion stiffness changes the cushion
  preload and the seat sag) moves the equilibrium consistently inside the optimization;
* signal functions by name (states and outputs) for objectives and constraints;
* exact, CVODES-based simulation and the exact equilibrium, for verification.

Plants: :class:`PassengerPlant` (the 25-DOF passenger, nonlinear smooth or linearized),
:class:`VehiclePassengerPlant` (half-car driving the passenger one-way; see
:mod:`vehicle`) and :class:`OdePlant` (any small ODE given as CasADi functions, used
e.g. by the tests' single-DOF seat).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ridecore.model import NamedSizes
from ridecore.response import TimeResponse
from ridecore.signals import unique_aliases

from ..errors import InputShapeError, ParameterError, SignalError, SolverError
from ..validity import assess

if TYPE_CHECKING:
    import vehicle

    from ..model import PassengerModel
    from .scenarios import Scenario

__all__ = [
    "Plant",
    "EquilibriumBlock",
    "PassengerPlant",
    "OdePlant",
    "VehiclePassengerPlant",
    "SignalFilter",
    "AugmentedPlant",
]


@dataclasses.dataclass(frozen=True, eq=False)
class EquilibriumBlock:
    """Static equilibrium as equations of the NLP.

    Attributes
    ----------
    nw : int
        Number of extra decision variables ``w``.
    w0 : numpy.ndarray
        Their value at the initial design (a solution of ``g = 0``).
    w_scale : numpy.ndarray
        Typical magnitudes of ``w`` (the NLP works on ``w / w_scale``).
    fun : casadi.Function
        ``(w[nw], p[np]) -> (x_eq[nx], g[ng])``; ``g = 0`` defines the equilibrium
        (``g`` is scaled to order one).
    description : str
        How the equilibrium is fixed (reported).
    """

    nw: int
    w0: np.ndarray
    w_scale: np.ndarray
    fun: ca.Function
    description: str = ""


class Plant(NamedSizes):
    """Base class of the plants (see the module docstring for the interface)."""

    name = "plant"
    state_names: tuple = ()
    input_names: tuple = ()
    p_names: tuple = ()
    p_nominal: np.ndarray = np.zeros(0)
    #: Name of the input that is the seat base's vertical velocity (m/s) when the
    #: scenario prescribes the seat-base motion (None: no such input), e.g. for the SEAT
    #: value (:class:`~passenger_ocp.ocp.metrics.SEATValue`).
    floor_velocity_input = None

    # ---- names ---------------------------------------------------------------------------
    def resolve_parameter(self, name: str) -> str:
        """Canonical parameter name (ParameterError lists the valid names)."""
        if name in self.p_names:
            return name
        raise ParameterError(f"unknown parameter {name!r} of {self.name}; valid names are: "
                             f"{', '.join(self.p_names)}")

    def parameter_kind(self, name: str) -> str:
        """'pos' (> 0), 'nonneg' (>= 0) or 'real' for parameter ``name``."""
        return "real"

    @property
    def signal_names(self) -> tuple[str, ...]:
        """Every signal usable in objectives and constraints."""
        raise NotImplementedError

    def resolve_signal(self, name: str) -> str:
        """Canonical signal name (SignalError lists the valid ones)."""
        if name in self.signal_names:
            return name
        raise SignalError(f"unknown signal {name!r} of {self.name}; valid signals: "
                          f"{', '.join(self.signal_names)}")

    # ---- NLP side --------------------------------------------------------------------------
    @property
    def ntheta(self) -> int:
        return self.np

    def theta_function(self) -> ca.Function:
        """``theta(p, x_op, u_op) -> theta``: the per-design vector of the NLP's dynamics,
        given the parameters and the operating point of a scenario (its initial state and
        input; used by linearized plants). Default: ``theta = p``."""
        p = ca.SX.sym("p", self.np)
        xo = ca.SX.sym("x_op", self.nx)
        uo = ca.SX.sym("u_op", self.nu)
        return ca.Function("theta", [p, xo, uo], [p], ["p", "x_op", "u_op"], ["theta"])

    def rhs(self) -> ca.Function:
        """``rhs(x, u, theta) -> xdot`` used inside the NLP."""
        raise NotImplementedError

    def signal_function(self, names: Sequence[str]) -> ca.Function:
        """``signals(x, u, theta) -> y[len(names)]`` (NLP form) of the named signals."""
        raise NotImplementedError

    def equilibrium_block(self, p0: ArrayLike) -> EquilibriumBlock:
        """The :class:`EquilibriumBlock` around the design ``p0``."""
        raise NotImplementedError

    def initial_state(self, x_eq: ArrayLike | ca.SX | ca.MX, scenario: Scenario
                      ) -> np.ndarray | ca.SX | ca.MX:
        """Initial state of ``scenario`` (symbolic or numeric ``x_eq``): the equilibrium,
        moved into steady motion with the scenario's initial input where that applies."""
        return x_eq

    # ---- the passenger inside the plant (used by passenger objectives) -----------------
    #: The :class:`~passenger_ocp.model.PassengerModel` inside the plant (None: none).
    passenger = None

    def passenger_signal(self, name: str) -> str:
        """The plant's name of the passenger signal ``name`` (e.g. ``'L5S1_axial'``)."""
        raise ParameterError(f"{self.name} has no passenger")

    def passenger_parts(self, p: ArrayLike, x_eq: ArrayLike, response: TimeResponse
                        ) -> tuple[ArrayLike, ArrayLike, TimeResponse]:
        """The passenger's ``(parameters, equilibrium state, response)`` inside the plant's
        parameter vector ``p``, equilibrium ``x_eq`` and verified ``response``."""
        raise ParameterError(f"{self.name} has no passenger")

    # ---- numeric side (verification) ----------------------------------------------------
    def equilibrium_state(self, p: ArrayLike) -> np.ndarray:
        """The exact static equilibrium state for the parameter vector ``p``."""
        raise NotImplementedError

    def simulate(self, scenario: Scenario, p: ArrayLike, *, exact: bool = True,
                 t: ArrayLike | None = None) -> TimeResponse:
        """Simulate ``scenario`` for the parameter vector ``p`` (exact model, or the NLP's
        smooth one), sampled at ``t`` (default the scenario's samples); returns a result
        with ``.t``, ``.x`` and signals by name (``result[name]``)."""
        raise NotImplementedError

    def signal_values(self, names: Sequence[str], X: np.ndarray, U: np.ndarray,
                      p: ArrayLike) -> np.ndarray:
        """Numeric values of the named signals at states ``X`` (n, nx) and inputs ``U``."""
        th = np.asarray(self.theta_function()(p, self.equilibrium_state(p),
                                              np.zeros(self.nu))).ravel() \
            if self.ntheta != self.np else np.asarray(p, dtype=float)
        f = self.signal_function(list(names))
        out = f.map(X.shape[0])(X.T, U.T, np.tile(th[:, None], (1, X.shape[0])))
        return np.asarray(out).T

    def max_input_interval(self) -> float:
        """Largest sensible integration substep (s) for fixed-step integrators."""
        return 2e-3


# ==========================================================================================
# generic small ODE
# ==========================================================================================
class OdePlant(Plant):
    """Any ODE plant given as CasADi functions (e.g. a single-DOF seat for tests).

    Parameters
    ----------
    f : casadi.Function
        ``f(x, u, p) -> xdot`` (smooth; used both in the NLP and, with CVODES, for the
        verification).
    state_names, input_names, p_names : sequence of str
        Names of the entries of ``x``, ``u`` and ``p``.
    p_nominal : array_like
        Nominal parameter vector.
    outputs : casadi.Function, optional, keyword-only
        ``y(x, u, p) -> y`` with ``output_names`` (signals besides the states).
    output_names : sequence of str, optional, keyword-only
    equilibrium : casadi.Function, optional, keyword-only
        ``x_eq(p) -> x_eq`` in closed form. Default: the equilibrium is the solution of
        ``f(x_eq, 0, p) = 0`` near ``x_guess``, posed as NLP equations.
    x_guess : array_like, optional, keyword-only
        Starting point of the equilibrium solve (default zeros).
    parameter_kinds : mapping, optional, keyword-only
        ``{name: 'pos' | 'nonneg' | 'real'}`` (default 'real').
    name : str, optional, keyword-only
    """

    def __init__(self, f: ca.Function, state_names: Sequence[str], input_names: Sequence[str],
                 p_names: Sequence[str], p_nominal: ArrayLike, *,
                 outputs: ca.Function | None = None, output_names: Sequence[str] = (),
                 equilibrium: ca.Function | None = None, x_guess: ArrayLike | None = None,
                 parameter_kinds: Mapping[str, str] | None = None,
                 name: str = "ode_plant") -> None:
        if not isinstance(f, ca.Function):
            raise ParameterError(f"f must be a casadi.Function, got {type(f).__name__}")
        self.name = str(name)
        self.state_names = tuple(state_names)
        self.input_names = tuple(input_names)
        self.p_names = tuple(p_names)
        self.p_nominal = np.asarray(p_nominal, dtype=float).ravel()
        if self.p_nominal.size != len(self.p_names):
            raise InputShapeError(f"p_nominal has {self.p_nominal.size} entries, p_names "
                                  f"{len(self.p_names)}")
        for i, n in ((0, self.nx), (1, self.nu), (2, self.np)):
            if f.size1_in(i) != n:
                raise InputShapeError(f"f input {i} has {f.size1_in(i)} rows, expected {n}")
        self._f = f
        self.output_names = tuple(output_names)
        if outputs is not None and not isinstance(outputs, ca.Function):
            raise ParameterError("outputs must be a casadi.Function")
        if outputs is not None and outputs.size1_out(0) != len(self.output_names):
            raise InputShapeError("outputs and output_names differ in size")
        self._out = outputs
        self._eqf = equilibrium
        self._x_guess = np.zeros(self.nx) if x_guess is None else np.asarray(x_guess, float)
        self._kinds = dict(parameter_kinds or {})
        for k in self._kinds:
            self.resolve_parameter(k)

    def parameter_kind(self, name: str) -> str:
        return self._kinds.get(name, "real")

    @property
    def signal_names(self) -> tuple[str, ...]:
        return self.state_names + self.output_names

    def rhs(self) -> ca.Function:
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        th = ca.SX.sym("theta", self.np)
        return ca.Function("rhs", [x, u, th], [self._f(x, u, th)], ["x", "u", "theta"], ["xdot"])

    def signal_function(self, names: Sequence[str]) -> ca.Function:
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        th = ca.SX.sym("theta", self.np)
        y = self._out(x, u, th) if self._out is not None else ca.SX(0, 1)
        ex = []
        for n in names:
            n = self.resolve_signal(n)
            if n in self.state_names:
                ex.append(x[self.state_names.index(n)])
            else:
                ex.append(y[self.output_names.index(n)])
        return ca.Function("signals", [x, u, th], [ca.vertcat(*ex)], ["x", "u", "theta"], ["y"])

    def equilibrium_block(self, p0: ArrayLike) -> EquilibriumBlock:
        p = ca.SX.sym("p", self.np)
        if self._eqf is not None:
            w = ca.SX.sym("w", 0)
            fun = ca.Function("equilibrium", [w, p], [self._eqf(p), ca.SX(0, 1)],
                              ["w", "p"], ["x_eq", "g"])
            return EquilibriumBlock(0, np.zeros(0), np.zeros(0), fun, "closed form")
        w0 = self.equilibrium_state(p0)
        scale = np.maximum(np.abs(w0), 1e-3)
        w = ca.SX.sym("w", self.nx)
        g = self._f(w, ca.DM.zeros(self.nu), p)
        fun = ca.Function("equilibrium", [w, p], [w, g], ["w", "p"], ["x_eq", "g"])
        return EquilibriumBlock(self.nx, w0, scale, fun, "f(x_eq, 0, p) = 0")

    def equilibrium_state(self, p: ArrayLike) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        if self._eqf is not None:
            return np.asarray(self._eqf(p)).ravel()
        w = ca.SX.sym("w", self.nx)
        pp = ca.SX.sym("p", self.np)
        rf = ca.rootfinder("eq", "newton", ca.Function("g", [w, pp],
                                                       [self._f(w, ca.DM.zeros(self.nu), pp)]),
                           {"abstol": 1e-12})
        return np.asarray(rf(self._x_guess, p)).ravel()

    def simulate(self, scenario: Scenario, p: ArrayLike, *, exact: bool = True,
                 t: ArrayLike | None = None) -> TimeResponse:
        p = np.asarray(p, dtype=float)
        t = scenario.t if t is None else np.asarray(t, dtype=float)
        x0 = np.asarray(self.initial_state(self.equilibrium_state(p), scenario),
                        dtype=float).ravel()
        X = _cvodes_fine(self._f, x0, scenario, t, p)
        U = scenario.input_at(t)
        Y = np.zeros((t.size, 0))
        if self._out is not None:
            Y = np.asarray(self._out.map(t.size)(X.T, U.T, np.tile(p[:, None], (1, t.size)))).T
        return TimeResponse(t, X, U, Y, state_names=self.state_names,
                            input_names=self.input_names, output_names=self.output_names,
                            name=self.name, p=p)


def _cvodes_fine(f, x0, scenario, t, p, *, rtol=1e-10, atol=1e-12):
    """Integrate ``f`` through ``t`` with the scenario's inputs (piecewise linear between the
    scenario samples, restarted at every sample, or spline).

    The CVODES step is bounded by the scenario's sample spacing, so that it cannot step
    over a short input event (``docs/ocp.md``).
    """
    x = ca.MX.sym("x", f.size1_in(0))
    tt = ca.MX.sym("t")
    pm = ca.MX.sym("p", f.size1_in(2))
    hmax = float(np.min(np.diff(scenario.t)))
    if scenario.hold == "spline":
        spl = ca.interpolant("u_of_t", "bspline", [scenario.t], scenario.u.ravel())
        uu = spl(tt)
        dae = {"x": x, "t": tt, "p": pm, "ode": f(x, uu, pm)}
        integ = ca.integrator("sim", "cvodes", dae, float(t[0]), list(map(float, t[1:])),
                              {"reltol": rtol, "abstol": atol, "max_num_steps": 1000000,
                               "max_step_size": hmax})
        try:
            xf = integ(x0=x0, p=p)["xf"]
        except RuntimeError as err:
            raise SolverError(f"CVODES failed: {err}", status=str(err)) from err
        return np.vstack([x0, np.asarray(xf).T])
    # piecewise linear: integrate segment by segment on the union of grids
    grid = np.union1d(scenario.t, t)
    ab = ca.MX.sym("ab", 2 * f.size1_in(1))
    nu = f.size1_in(1)
    uu = ab[:nu] + tt * ab[nu:]
    dae = {"x": x, "t": tt, "p": ca.vertcat(pm, ab), "ode": f(x, uu, pm)}
    ug = scenario.input_at(grid)
    out = [x0]
    xc = np.asarray(x0, dtype=float)
    want = set(np.round(t, 12))
    cache = {}
    for k in range(grid.size - 1):
        t0, t1 = grid[k], grid[k + 1]
        h = t1 - t0
        key = round(h, 12)
        if key not in cache:
            cache[key] = ca.integrator("seg", "cvodes", dae, 0.0, h,
                                       {"reltol": rtol, "abstol": atol, "max_num_steps": 100000})
        b = (ug[k + 1] - ug[k]) / h
        a = ug[k]
        xc = np.asarray(cache[key](x0=xc, p=np.concatenate([p, a, b]))["xf"]).ravel()
        if round(t1, 12) in want:
            out.append(xc)
    return np.vstack(out)


# ==========================================================================================
# the passenger
# ==========================================================================================
class PassengerPlant(Plant):
    """The 25-DOF passenger driven by seat-base velocities (heave, cruise, pitch).

    Parameters
    ----------
    model : PassengerModel, optional
        The model (default ``PassengerModel()``). The NLP uses ``model.dynamics_smooth``;
        verification always re-simulates ``model.dynamics`` (exact one-sided elements).
    form : {'nonlinear', 'linear'}, optional, keyword-only
        ``'nonlinear'`` (default): the smooth nonlinear model. ``'linear'``: its
        linearization at the operating point of *each design and scenario*,
        ``xdot = A (x - x_op) + B (u - u_op)`` with ``A, B`` the exact Jacobians of the
        exact dynamics at ``(x_op, u_op, p)``, recomputed symbolically as the design
        changes; ``x_op`` is the design's equilibrium moved into the scenario's initial
        steady translation, ``u_op`` the scenario's initial input. At rest
        (``u_op = 0``) they equal :func:`passenger_ocp.linear.linearize`'s (every
        one-sided element is engaged at the equilibrium). Why the moving point matters:
        ``docs/ocp.md``.

    Notes
    -----
    Equilibrium. :meth:`PassengerModel.equilibrium` ('preload' method) keeps the Table 12
    posture (bodies lowered by the cushion sag), holds every backrest pad and muscle that
    static balance would leave below ``engage`` (5 mm) at ``engage``, and solves the
    remaining displacement states (the 24 joint deformations and the cushion
    compression, plus any one-sided element above the margin) from static balance,
    choosing the minimum-elastic-energy solution when balance leaves freedom. The plant
    poses exactly this as NLP equations: unknowns ``w`` = the free displacements (and,
    if there are more of them than the 25 balance equations, Lagrange multipliers of the
    minimum-energy condition ``K (q - q_start) = A^T lambda``); equations = the 25
    acceleration rows of ``xdot(x_eq, 0, p) = 0``. The set of held elements is taken from
    the equilibrium of the *initial* design; the solver's result reports the difference
    between the optimizer's equilibrium and ``model.equilibrium`` of the optimized design
    (non-zero only if the optimum changed which elements are held).
    The velocity and position states of a scenario's initial state are those of the
    equilibrium moved into steady translation with the initial base velocity
    (:meth:`PassengerModel.moving_with_base`); the initial pitch rate must be zero.
    """

    name = "passenger"
    floor_velocity_input = "heave_vel"

    def __init__(self, model: PassengerModel | None = None, *, form: str = "nonlinear"
                 ) -> None:
        from ..model import PassengerModel

        if model is None:
            model = PassengerModel()
        if not isinstance(model, PassengerModel):
            raise ParameterError(f"model must be a PassengerModel, got {type(model).__name__}")
        if form not in ("nonlinear", "linear"):
            raise ParameterError(f"form must be 'nonlinear' or 'linear', got {form!r}")
        self.model = model
        self.form = form
        self.state_names = tuple(model.state_names)
        self.input_names = tuple(model.input_names)
        self.p_names = tuple(model.p_names)
        self.p_nominal = np.asarray(model.p, dtype=float)
        self.output_names = tuple(model.output_names)
        self._signals = tuple(dict.fromkeys(self.output_names + self.state_names))
        self._lin = None

    def __repr__(self):
        return f"PassengerPlant(form={self.form!r})"

    # ---- names ---------------------------------------------------------------------------
    def parameter_kind(self, name: str) -> str:
        from ..parameters import PassengerParameters

        kinds = {f.name: f.metadata.get("kind") for f in dataclasses.fields(PassengerParameters)
                 if f.name != "geometry"}
        k = kinds.get(name, "nonneg")
        return {"pos": "pos", "nonneg": "nonneg", "opt": "nonneg", "real": "real"}.get(k, "real")

    @property
    def signal_names(self) -> tuple[str, ...]:
        return self._signals

    # ---- NLP side --------------------------------------------------------------------------
    def _linear_parts(self):
        if self._lin is None:
            m = self.model
            x = ca.SX.sym("x", m.nx)
            u = ca.SX.sym("u", m.nu)
            p = ca.SX.sym("p", m.np)
            f = m.dynamics(x, u, p)
            self._lin = (x, u, p, ca.jacobian(f, x), ca.jacobian(f, u))
        return self._lin

    @property
    def ntheta(self) -> int:
        if self.form == "nonlinear":
            return self.np
        _, _, _, A, B = self._linear_parts()
        return self.np + self.nx + self.nu + A.nnz() + B.nnz()

    def theta_function(self) -> ca.Function:
        if self.form == "nonlinear":
            return super().theta_function()
        x, u, p, A, B = self._linear_parts()
        th = ca.vertcat(p, x, u, ca.vertcat(*A.nonzeros()), ca.vertcat(*B.nonzeros()))
        return ca.Function("theta", [p, x, u], [th], ["p", "x_op", "u_op"], ["theta"])

    def _unpack(self, th):
        np_, nx, nu = self.np, self.nx, self.nu
        p = th[:np_]
        if self.form == "nonlinear":
            return p, None, None, None, None
        _, _, _, A, B = self._linear_parts()
        xo = th[np_:np_ + nx]
        uo = th[np_ + nx:np_ + nx + nu]
        k = np_ + nx + nu
        An = th[k:k + A.nnz()]
        Bn = th[k + A.nnz():k + A.nnz() + B.nnz()]
        return p, xo, uo, ca.SX(A.sparsity(), An), ca.SX(B.sparsity(), Bn)

    def rhs(self) -> ca.Function:
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        th = ca.SX.sym("theta", self.ntheta)
        p, xo, uo, A, B = self._unpack(th)
        if self.form == "nonlinear":
            xdot = self.model.dynamics_smooth(x, u, p)
        else:
            xdot = ca.mtimes(A, x - xo) + ca.mtimes(B, u - uo)
        return ca.Function("rhs", [x, u, th], [xdot], ["x", "u", "theta"], ["xdot"])

    def signal_function(self, names: Sequence[str]) -> ca.Function:
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        th = ca.SX.sym("theta", self.ntheta)
        p = th[:self.np]
        y = self.model.outputs_smooth(x, u, p)
        ex = []
        for n in names:
            n = self.resolve_signal(n)
            if n in self.output_names:
                ex.append(y[self.output_names.index(n)])
            else:
                ex.append(x[self.state_names.index(n)])
        return ca.Function("signals", [x, u, th], [ca.vertcat(*ex)], ["x", "u", "theta"], ["y"])

    # ---- the passenger ------------------------------------------------------------------------
    @property
    def passenger(self) -> PassengerModel | None:
        """The passenger model (this plant is the passenger)."""
        return self.model

    def passenger_signal(self, name: str) -> str:
        return self.resolve_signal(name)

    def passenger_parts(self, p: ArrayLike, x_eq: ArrayLike, response: TimeResponse
                        ) -> tuple[ArrayLike, ArrayLike, TimeResponse]:
        return p, x_eq, response

    # ---- equilibrium -------------------------------------------------------------------------
    def equilibrium_block(self, p0: ArrayLike) -> EquilibriumBlock:
        """The model's :meth:`~passenger_ocp.PassengerModel.equilibrium_equations` at rest
        (the held set of the equilibrium of ``p0``) as NLP equations."""
        eqs = self.model.equilibrium_equations(np.asarray(p0, dtype=float))
        return EquilibriumBlock(eqs.nw, eqs.w0, eqs.w_scale, eqs.at_rest(), eqs.description)

    def initial_state(self, x_eq: ArrayLike | ca.SX | ca.MX, scenario: Scenario
                      ) -> np.ndarray | ca.SX | ca.MX:
        return x_eq + self._moving_offset(np.asarray(scenario.u[0], dtype=float))

    def _moving_offset(self, u0):
        """State offset (velocities only) of steady translation with base velocity ``u0``."""
        from ..names import BODIES

        u0 = np.asarray(u0, dtype=float).ravel()
        if u0[2] != 0.0:
            raise InputShapeError("a scenario must start with zero pitch rate (the passenger "
                                  f"starts in steady translation), got pitch_vel = {u0[2]:g}")
        if u0[0] == 0.0 and u0[1] == 0.0:
            return np.zeros(self.nx)
        x_post = self.model.initial_state()
        delta = self.model.moving_with_base(x_post, u0) - x_post    # velocities only
        # moving_with_base keeps the configuration: only velocity entries change
        si = {n: i for i, n in enumerate(self.state_names)}
        vel = [si[f"{b}_{c}"] for b in BODIES for c in ("Vt", "Vn", "omega")] + [si["seat_V"]]
        d = np.zeros(self.nx)
        d[vel] = delta[vel]
        return d

    def max_input_interval(self) -> float:
        return 2e-3

    # ---- numeric -------------------------------------------------------------------------------
    def equilibrium_state(self, p: ArrayLike) -> np.ndarray:
        return self.model.equilibrium(p=np.asarray(p, dtype=float)).x

    def simulate(self, scenario: Scenario, p: ArrayLike, *, exact: bool = True,
                 t: ArrayLike | None = None) -> TimeResponse:
        """CVODES (tolerances 1e-8/1e-10, step bounded by the scenario's sample spacing)
        on the exact (or smooth) dynamics from the design's equilibrium; a
        :class:`ridecore.TimeResponse` with the validity ``verdict`` (its reasons also in
        ``warnings``)."""
        m = self.model
        p = np.asarray(p, dtype=float)
        t = scenario.t if t is None else np.asarray(t, dtype=float)
        x0 = np.asarray(self.initial_state(self.equilibrium_state(p), scenario), dtype=float)
        f = m.dynamics if exact else m.dynamics_smooth
        X = _cvodes_fine(f, x0, scenario, t, p, rtol=1e-8, atol=1e-10)
        U = scenario.input_at(t)
        outf = m.outputs if exact else m.outputs_smooth
        Y = np.asarray(outf.map(t.size)(X.T, U.T, np.tile(p[:, None], (1, t.size)))).T
        res = TimeResponse(t, X, U, Y, state_names=self.state_names,
                           input_names=self.input_names, output_names=self.output_names,
                           units=m._response_units(), name=m.name, p=p,
                           stats={"rtol": 1e-8, "atol": 1e-10, "smooth": not exact})
        _note_fold(res, m)
        return res


# ==========================================================================================
# vehicle + passenger (one-way)
# ==========================================================================================
class VehiclePassengerPlant(Plant):
    """The half-car (:class:`vehicle.HalfCar`) driving the passenger one-way.

    State ``[x_vehicle (10); x_passenger (83)]``; inputs = the vehicle's 8 inputs (road
    elevations and rates under each tyre come from the scenario, see
    :func:`passenger_ocp.ocp.scenarios.road_scenario`); parameters
    ``[p_vehicle; p_passenger]`` named ``vehicle_<name>`` and ``passenger_<name>``
    (unprefixed names are accepted when unique, e.g. ``k_f``, ``c_r``, ``k_seat``).
    Signals are named the same way (``vehicle_tyre_load_f``, ``passenger_cushion_q``;
    unprefixed when unique). The coupling is :class:`passenger_ocp.coupling.CoupledModel`
    (one-way): the NLP uses its smooth form, the verification its exact form.

    Parameters
    ----------
    car : vehicle.HalfCar, optional
        Default ``HalfCar()`` (its ``dynamics_smooth`` blends the tyre contact over
        ``smooth`` = 1 mm in the NLP; the verification uses its exact ``dynamics``).
    passenger : PassengerModel, optional
    form : {'nonlinear', 'linear'}
        Passenger form (the vehicle is used as it is; see :class:`PassengerPlant`).
    """

    name = "vehicle+passenger"

    def __init__(self, car: vehicle.HalfCar | None = None,
                 passenger: PassengerModel | None = None, *, form: str = "nonlinear"
                 ) -> None:
        import vehicle as vm

        from ..coupling import CoupledModel

        if car is None:
            car = vm.HalfCar()
        if not isinstance(car, vm.HalfCar):
            raise ParameterError(f"car must be a vehicle.HalfCar, got {type(car).__name__}")
        if car.road is not None:
            raise ParameterError("the car must not have a built-in road: scenarios supply the "
                                 "road through the inputs (road_scenario)")
        self.car = car
        self.pp = PassengerPlant(passenger, form=form)
        self.coupled = CoupledModel(car, self.pp.model, coupling="one-way")
        self.form = form
        self.nxv, self.npv = car.nx, car.np
        self.state_names = self.coupled.state_names
        self.input_names = tuple(car.input_names)
        self.p_names = self.coupled.p_names
        self.p_nominal = np.asarray(self.coupled.p, dtype=float)
        vsig = tuple(f"vehicle_{n}" for n in dict.fromkeys(car.output_names + car.state_names))
        psig = tuple(f"passenger_{n}" for n in self.pp.signal_names)
        self._signals = vsig + psig
        self._alias = unique_aliases(self._signals)
        self._palias = self.coupled.p_aliases

    def __repr__(self):
        return f"VehiclePassengerPlant(form={self.form!r})"

    def resolve_parameter(self, name: str) -> str:
        if name in self.p_names:
            return name
        if name in self._palias:
            return self._palias[name]
        raise ParameterError(f"unknown parameter {name!r} of {self.name}; valid names are: "
                             f"{', '.join(self.p_names)} (unprefixed names are accepted when "
                             f"unique)")

    def parameter_kind(self, name: str) -> str:
        if name.startswith("passenger_"):
            return self.pp.parameter_kind(name[len("passenger_"):])
        import vehicle as vm

        kinds = {f.name: f.metadata.get("kind", "real")
                 for f in dataclasses.fields(vm.HalfCarParameters)}
        k = kinds.get(name[len("vehicle_"):], "real")
        return k if k in ("pos", "nonneg") else "real"

    @property
    def signal_names(self) -> tuple[str, ...]:
        return self._signals

    def resolve_signal(self, name: str) -> str:
        if name in self._signals:
            return name
        if name in self._alias:
            return self._alias[name]
        raise SignalError(f"unknown signal {name!r} of {self.name}; valid signals: "
                          f"{', '.join(self._signals)} (unprefixed names are accepted when "
                          f"unique)")

    @property
    def ntheta(self) -> int:
        return self.npv + self.pp.ntheta

    def theta_function(self) -> ca.Function:
        p = ca.SX.sym("p", self.np)
        xo = ca.SX.sym("x_op", self.nx)
        uo = ca.SX.sym("u_op", self.nu)
        up = self.coupled.passenger_inputs(xo[:self.nxv], uo, p[:self.npv])
        thp = self.pp.theta_function()(p[self.npv:], xo[self.nxv:], up)
        return ca.Function("theta", [p, xo, uo], [ca.vertcat(p[:self.npv], thp)],
                           ["p", "x_op", "u_op"], ["theta"])

    def rhs(self) -> ca.Function:
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        th = ca.SX.sym("theta", self.ntheta)
        xdot = self.coupled.compose(x, u, th, self.pp.rhs(), smooth=True)
        return ca.Function("rhs", [x, u, th], [xdot], ["x", "u", "theta"], ["xdot"])

    def signal_function(self, names: Sequence[str]) -> ca.Function:
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        th = ca.SX.sym("theta", self.ntheta)
        xv, xp = x[:self.nxv], x[self.nxv:]
        pv, thp = th[:self.npv], th[self.npv:]
        yv = self.car.outputs_smooth(xv, u, pv)
        up = self.coupled.passenger_inputs(xv, u, pv)
        ex = []
        pnames = []
        for n in names:
            n = self.resolve_signal(n)
            if n.startswith("vehicle_"):
                b = n[len("vehicle_"):]
                ex.append(yv[self.car.output_names.index(b)] if b in self.car.output_names
                          else xv[self.car.state_names.index(b)])
            else:
                pnames.append(n[len("passenger_"):])
                ex.append(None)
        if pnames:
            ys = self.pp.signal_function(pnames)(xp, up, thp)
            k = 0
            for i, e in enumerate(ex):
                if e is None:
                    ex[i] = ys[k]
                    k += 1
        return ca.Function("signals", [x, u, th], [ca.vertcat(*ex)], ["x", "u", "theta"], ["y"])

    @property
    def passenger(self) -> PassengerModel | None:
        """The passenger model driven by the car."""
        return self.pp.model

    def passenger_signal(self, name: str) -> str:
        return "passenger_" + self.pp.resolve_signal(name)

    def passenger_parts(self, p: ArrayLike, x_eq: ArrayLike, response: TimeResponse
                        ) -> tuple[ArrayLike, ArrayLike, TimeResponse]:
        return (np.asarray(p)[self.npv:], np.asarray(x_eq)[self.nxv:], response.select("passenger"))

    def equilibrium_block(self, p0: ArrayLike) -> EquilibriumBlock:
        bp = self.pp.equilibrium_block(np.asarray(p0, float)[self.npv:])
        w = ca.SX.sym("w", bp.nw)
        p = ca.SX.sym("p", self.np)
        xe_p, g = bp.fun(w, p[self.npv:])
        x_eq = ca.vertcat(ca.DM.zeros(self.nxv), xe_p)
        fun = ca.Function("equilibrium", [w, p], [x_eq, g], ["w", "p"], ["x_eq", "g"])
        return EquilibriumBlock(bp.nw, bp.w0, bp.w_scale, fun,
                                "vehicle at rest (x = 0 on a level road); passenger: "
                                + bp.description)

    def initial_state(self, x_eq: ArrayLike | ca.SX | ca.MX, scenario: Scenario
                      ) -> np.ndarray | ca.SX | ca.MX:
        """Equilibrium moving at the scenario's constant forward speed."""
        speed = _scenario_speed(scenario)
        xv0 = np.zeros(self.nxv)
        xv0[self.car.state_index("speed")] = speed
        d = np.zeros(self.nx)
        d[:self.nxv] = xv0
        up0 = np.array([0.0, -speed, 0.0])
        d[self.nxv:] = self.pp._moving_offset(up0)
        return x_eq + d

    def equilibrium_state(self, p: ArrayLike) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        return np.concatenate([np.zeros(self.nxv), self.pp.equilibrium_state(p[self.npv:])])

    def simulate(self, scenario: Scenario, p: ArrayLike, *, exact: bool = True,
                 t: ArrayLike | None = None) -> TimeResponse:
        """The coupled model (:class:`~passenger_ocp.coupling.CoupledModel`, exact unless
        ``exact=False``) with CVODES (tolerances 1e-8/1e-10, step bounded by the
        scenario's sample spacing) on the scenario's road inputs, from the design's
        equilibrium moving at the scenario's speed; a :class:`ridecore.TimeResponse` with
        the passenger's validity ``verdict`` (its reasons also in ``warnings``)."""
        cm = self.coupled
        p = np.asarray(p, dtype=float)
        t = scenario.t if t is None else np.asarray(t, dtype=float)
        x0 = np.asarray(self.initial_state(self.equilibrium_state(p), scenario), dtype=float)
        f = cm.dynamics if exact else cm.dynamics_smooth
        X = _cvodes_fine(f, x0, scenario, t, p, rtol=1e-8, atol=1e-10)
        U = scenario.input_at(t)
        g = cm.outputs if exact else cm.outputs_smooth
        Y = np.asarray(g.map(t.size)(X.T, U.T, np.tile(p[:, None], (1, t.size)))).T
        res = TimeResponse(t, X, U, Y, state_names=cm.state_names, input_names=cm.input_names,
                           output_names=cm.output_names, units=cm._response_units(),
                           aliases=cm.aliases, name=cm.name, p=p,
                           stats={"rtol": 1e-8, "atol": 1e-10, "smooth": not exact})
        _note_fold(res, cm.passenger)
        return res


def _note_fold(res, passenger):
    """Attach the validity verdict (:func:`passenger_ocp.validity.assess`) to ``res`` and
    its reasons (e.g. a folded trunk) to ``res.warnings``."""
    res.verdict = assess(res, passenger)
    res.warnings.extend(res.verdict.reasons)


def _scenario_speed(scenario):
    spd = getattr(scenario, "speed", None)
    if spd is None:
        raise InputShapeError(f"scenario {scenario.name!r} has no speed: build it with "
                              "road_scenario()")
    return float(spd)


# ==========================================================================================
# filter states appended to a plant (ISO weightings of the metric objectives)
# ==========================================================================================
@dataclasses.dataclass(frozen=True, eq=False)
class SignalFilter:
    """A small ODE driven by one plant signal or input, appended to a plant's state.

    ``xf' = f(xf, v)``, ``z = h(xf, v)`` with ``v`` the plant signal (or input)
    ``source``; its output ``z`` becomes the signal ``name`` of the
    :class:`AugmentedPlant`. The metric objectives (:mod:`passenger_ocp.ocp.metrics`)
    declare these for the ISO 2631-1 frequency weightings.

    Attributes
    ----------
    name : str
        Name of the output signal (also the prefix of the state names), e.g.
        ``'Wk[seat_acc_z]'``; filters with the same name are the same filter.
    source : str
        Canonical plant signal name (``kind='signal'``) or plant input name
        (``kind='input'``) that drives the filter.
    kind : {'signal', 'input'}
    function : casadi.Function
        ``(xf[n], v) -> (xfdot[n], z)``.
    steady : casadi.Function
        ``v -> xf``: the filter's state at rest for a constant ``v`` (its value at the
        plant's equilibrium starts every scenario).
    state_names : tuple of str
    unit : str
        Unit of ``z`` (reported).
    """

    name: str
    source: str
    kind: str
    function: ca.Function
    steady: ca.Function
    state_names: tuple
    unit: str = ""

    def __post_init__(self):
        if self.kind not in ("signal", "input"):
            raise ParameterError(f"filter kind must be 'signal' or 'input', got {self.kind!r}")
        if not isinstance(self.function, ca.Function) or not isinstance(self.steady,
                                                                         ca.Function):
            raise ParameterError("a SignalFilter needs casadi.Function objects")
        n = len(self.state_names)
        if self.function.size1_in(0) != n or self.steady.size1_out(0) != n:
            raise InputShapeError(f"filter {self.name!r}: {n} state names, but its functions "
                                  f"have {self.function.size1_in(0)} states")

    @property
    def nx(self) -> int:
        """Number of filter states."""
        return len(self.state_names)


class AugmentedPlant(Plant):
    """A plant with :class:`SignalFilter` states appended to its state vector.

    State ``[x_plant; xf_1; ...]``; the filters' outputs are extra signals (by the
    filter's name). The NLP's dynamics, signals, equilibrium and initial state are the
    plant's with the filters appended, so every time-domain transcription and the
    frequency-domain one (which linearizes the plant: the filter's transfer function
    multiplies the plant's) transcribe the filter states exactly like the plant's.
    :meth:`simulate` runs the plant's own simulation and integrates the filters on its
    samples (CVODES, the driving signal linear between samples); it is used for the
    transcriptions' initial guesses -- verification re-simulates the plant itself and
    applies the sampled-signal metrics.

    Parameters
    ----------
    plant : Plant
    filters : sequence of SignalFilter
        Unique names; sources must be signals or inputs of ``plant``.

    Raises
    ------
    ParameterError
        A filter that is not a SignalFilter, a repeated filter name, a name that is
        already a signal of the plant.
    SignalError
        A source the plant does not have.
    """

    def __init__(self, plant: Plant, filters: Sequence[SignalFilter]) -> None:
        if not isinstance(plant, Plant):
            raise ParameterError(f"plant must be a Plant, got {type(plant).__name__}")
        filters = tuple(filters)
        names = set()
        for f in filters:
            if not isinstance(f, SignalFilter):
                raise ParameterError(f"filters must be SignalFilter objects, got {f!r}")
            if f.name in names or f.name in plant.signal_names:
                raise ParameterError(f"filter name {f.name!r} is used twice")
            names.add(f.name)
            if f.kind == "signal":
                plant.resolve_signal(f.source)
            elif f.source not in plant.input_names:
                raise SignalError(f"filter {f.name!r}: {plant.name} has no input "
                                  f"{f.source!r}; inputs: {', '.join(plant.input_names)}")
        self.base = plant
        self.filters = filters
        self.name = plant.name
        self.nxb = plant.nx
        self.state_names = tuple(plant.state_names) + tuple(
            f"{f.name}:{s}" for f in filters for s in f.state_names)
        self.input_names = tuple(plant.input_names)
        self.p_names = tuple(plant.p_names)
        self.p_nominal = np.asarray(plant.p_nominal, dtype=float)
        self._fnames = tuple(f.name for f in filters)
        self.floor_velocity_input = plant.floor_velocity_input

    def __repr__(self):
        return f"AugmentedPlant({self.base!r}, filters={list(self._fnames)})"

    # ---- names -------------------------------------------------------------------------
    def resolve_parameter(self, name: str) -> str:
        return self.base.resolve_parameter(name)

    def parameter_kind(self, name: str) -> str:
        return self.base.parameter_kind(name)

    @property
    def signal_names(self) -> tuple[str, ...]:
        return tuple(self.base.signal_names) + self._fnames

    def resolve_signal(self, name: str) -> str:
        if name in self._fnames:
            return name
        return self.base.resolve_signal(name)

    # ---- NLP side ----------------------------------------------------------------------
    @property
    def ntheta(self) -> int:
        return self.base.ntheta

    def theta_function(self) -> ca.Function:
        p = ca.SX.sym("p", self.np)
        xo = ca.SX.sym("x_op", self.nx)
        uo = ca.SX.sym("u_op", self.nu)
        th = self.base.theta_function()(p, xo[:self.nxb], uo)
        return ca.Function("theta", [p, xo, uo], [th], ["p", "x_op", "u_op"], ["theta"])

    def _drives(self, xb, u, th):
        """The filters' driving values at ``(xb, u, theta)`` (SX)."""
        srcs = [f.source for f in self.filters if f.kind == "signal"]
        ys = self.base.signal_function(srcs)(xb, u, th) if srcs else ca.SX(0, 1)
        out, k = [], 0
        for f in self.filters:
            if f.kind == "signal":
                out.append(ys[k])
                k += 1
            else:
                out.append(u[self.input_names.index(f.source)])
        return out

    def _split(self, x):
        parts, k = [], self.nxb
        for f in self.filters:
            parts.append(x[k:k + f.nx])
            k += f.nx
        return x[:self.nxb], parts

    def rhs(self) -> ca.Function:
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        th = ca.SX.sym("theta", self.ntheta)
        xb, xfs = self._split(x)
        v = self._drives(xb, u, th)
        xdot = [self.base.rhs()(xb, u, th)]
        xdot += [f.function(xf, vi)[0] for f, xf, vi in zip(self.filters, xfs, v)]
        return ca.Function("rhs", [x, u, th], [ca.vertcat(*xdot)], ["x", "u", "theta"],
                           ["xdot"])

    def signal_function(self, names: Sequence[str]) -> ca.Function:
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        th = ca.SX.sym("theta", self.ntheta)
        xb, xfs = self._split(x)
        names = [self.resolve_signal(n) for n in names]
        bnames = [n for n in names if n not in self._fnames]
        yb = self.base.signal_function(bnames)(xb, u, th) if bnames else ca.SX(0, 1)
        v = self._drives(xb, u, th) if len(bnames) < len(names) else None
        ex, k = [], 0
        for n in names:
            if n in self._fnames:
                i = self._fnames.index(n)
                ex.append(self.filters[i].function(xfs[i], v[i])[1])
            else:
                ex.append(yb[k])
                k += 1
        return ca.Function("signals", [x, u, th], [ca.vertcat(*ex)], ["x", "u", "theta"], ["y"])

    def _steady_states(self, xb_eq, p):
        """The filters' states at the plant's equilibrium ``xb_eq`` (zero input)."""
        th = self.base.theta_function()(p, xb_eq, ca.DM.zeros(self.nu))
        xs, us = ca.SX.sym("x", self.nxb), ca.SX.sym("u", self.nu)
        ts = ca.SX.sym("theta", self.ntheta)
        drive = ca.Function("drives", [xs, us, ts], [ca.vertcat(*self._drives(xs, us, ts))])
        v = drive(xb_eq, ca.DM.zeros(self.nu), th)
        return [f.steady(v[i]) for i, f in enumerate(self.filters)]

    def equilibrium_block(self, p0: ArrayLike) -> EquilibriumBlock:
        bb = self.base.equilibrium_block(p0)
        w = ca.SX.sym("w", bb.nw)
        p = ca.SX.sym("p", self.np)
        xb, g = bb.fun(w, p)
        x_eq = ca.vertcat(xb, *self._steady_states(xb, p))
        fun = ca.Function("equilibrium", [w, p], [x_eq, g], ["w", "p"], ["x_eq", "g"])
        return EquilibriumBlock(bb.nw, bb.w0, bb.w_scale, fun,
                                bb.description + f" (+ {len(self.filters)} signal filters "
                                "at rest)")

    def initial_state(self, x_eq: ArrayLike | ca.SX | ca.MX, scenario: Scenario
                      ) -> np.ndarray | ca.SX | ca.MX:
        xb0 = self.base.initial_state(x_eq[:self.nxb], scenario)
        if isinstance(x_eq, (ca.MX, ca.SX, ca.DM)):
            return ca.vertcat(xb0, x_eq[self.nxb:])
        x_eq = np.asarray(x_eq, dtype=float).ravel()
        return np.concatenate([np.asarray(xb0, dtype=float).ravel(), x_eq[self.nxb:]])

    # ---- the passenger inside --------------------------------------------------------------
    @property
    def passenger(self) -> PassengerModel | None:
        """The base plant's passenger (None: none)."""
        return self.base.passenger

    def passenger_signal(self, name: str) -> str:
        return self.base.passenger_signal(name)

    def passenger_parts(self, p: ArrayLike, x_eq: ArrayLike, response: TimeResponse
                        ) -> tuple[ArrayLike, ArrayLike, TimeResponse]:
        return self.base.passenger_parts(p, np.asarray(x_eq)[:self.nxb], response)

    # ---- numeric side ------------------------------------------------------------------------
    def equilibrium_state(self, p: ArrayLike) -> np.ndarray:
        p = np.asarray(p, dtype=float)
        xb = np.asarray(self.base.equilibrium_state(p), dtype=float).ravel()
        xf = [np.asarray(v, dtype=float).ravel() for v in self._steady_states(ca.DM(xb), p)]
        return np.concatenate([xb] + xf)

    def simulate(self, scenario: Scenario, p: ArrayLike, *, exact: bool = True,
                 t: ArrayLike | None = None) -> TimeResponse:
        res = self.base.simulate(scenario, p, exact=exact, t=t)
        tt = np.asarray(res.t, dtype=float)
        p = np.asarray(p, dtype=float)
        X = np.asarray(res.x, dtype=float)
        U = np.asarray(res.u, dtype=float)
        xb0 = X[0]
        th = np.asarray(self.base.theta_function()(p, xb0, U[0])).ravel()
        xs, us = ca.SX.sym("x", self.nxb), ca.SX.sym("u", self.nu)
        ts = ca.SX.sym("theta", self.ntheta)
        drive = ca.Function("drives", [xs, us, ts], [ca.vertcat(*self._drives(xs, us, ts))])
        V = np.asarray(drive.map(tt.size)(X.T, U.T, np.tile(th[:, None], (1, tt.size)))).T
        x_eq = self.equilibrium_state(p)
        cols, k = [X], self.nxb
        for i, f in enumerate(self.filters):
            cols.append(_integrate_filter(f, x_eq[k:k + f.nx], tt, V[:, i]))
            k += f.nx
        return TimeResponse(tt, np.hstack(cols), U, np.zeros((tt.size, 0)),
                            state_names=self.state_names, input_names=self.input_names,
                            output_names=(), name=res.name, p=p)

    def max_input_interval(self) -> float:
        return self.base.max_input_interval()


def _integrate_filter(f, x0, t, v):
    """States of filter ``f`` at ``t`` from ``x0``, driven by ``v`` linear between the
    samples (one CVODES integration, step bounded by the sample spacing)."""
    xs = ca.MX.sym("x", f.nx)
    tau = ca.MX.sym("tau")
    vin = ca.interpolant("filter_drive", "linear", [t], np.asarray(v, dtype=float))(tau)
    dae = {"x": xs, "t": tau, "ode": f.function(xs, vin)[0]}
    integ = ca.integrator("filter", "cvodes", dae, float(t[0]), list(map(float, t[1:])),
                          {"reltol": 1e-8, "abstol": 1e-10, "max_num_steps": 1000000,
                           "max_step_size": float(np.min(np.diff(t)))})
    xf = np.asarray(integ(x0=np.asarray(x0, dtype=float))["xf"]).T
    return np.vstack([np.asarray(x0, dtype=float)[None, :], xf])
