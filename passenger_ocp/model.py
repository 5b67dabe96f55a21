"""The 25-DOF sagittal passenger model of Akbari & Margolis as CasADi functions.

The model is built once symbolically (CasADi SX) from Sections 2.3-2.5 of the paper, with
the corrections listed in ``docs/model.md``:

* every element (disc axial/shear/rotary, muscle, cushion, backrest pad) applies its force
  at the material points, and along the direction, whose velocities define its relative
  velocity, which makes the model power-consistent (energy is conserved without dampers);
* positions are taken in the seat-base frame, so they stay bounded at any cruise speed;
* one-sided elements (muscles in tension, contacts in compression) have an exact
  (switching) form for simulation and a smooth form for gradient-based optimisation.

States, inputs and outputs are named in :mod:`passenger_ocp.names`. With the optional
postural control (:mod:`passenger_ocp.postural`) the model has extra states, outputs and
parameters, appended after the passive ones: a model's own names are its instance
attributes (``model.state_names`` ...).
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ridecore.actuators import ActuatorLimits, ActuatorSet
from ridecore.model import DynamicModel, EquilibriumPoint
from ridecore.response import TimeResponse

from .errors import (EquilibriumError, InputShapeError, ModelValidityWarning, SignalError,
                     SolverError)
from .names import (BACKREST_BODY, BACKREST_CONTACTS, BODIES, CONTACTS, DIRECTIONS,
                    INPUT_UNITS, JOINT_BODIES, JOINTS, MUSCLE_BODY, MUSCLES, OUTPUT_UNITS,
                    STATE_UNITS, input_names, output_names, state_names)
from .parameters import PassengerParameters
from .postural import ACTUATORS
from .compiled import outputs_over
from .threads import check_threads, thread_limit
from .validation import check_engage
from .validity import assess

if TYPE_CHECKING:
    import control

    from .linear import LinearizationInfo
    from .postural import PosturalControl

__all__ = ["PassengerModel", "Equilibrium", "EquilibriumEquations", "one_sided",
           "SEAT_ACTUATOR_LIMITS"]

#: Default limits of the active-seat actuator (``actuators=('seat',)``), project
#: assumptions (docs/control.md): 1000 N, about twice the static cushion load of the
#: default passenger; +-20 mm of travel from the static equilibrium (three times the
#: cushion's static compression); an ideal force source (no bandwidth lag).
SEAT_ACTUATOR_LIMITS = ActuatorLimits(max_force=1000.0, max_stroke=0.02, bandwidth=None)

_IDX = {n: i for i, n in enumerate(state_names)}

#: CVODES options of the compiled path (``simulate(..., compiled=True)``): dense LAPACK LU
#: without equilibration (measured faster than the sparse QR for these 83 states once the
#: Jacobian is compiled; benchmarks/bench_passenger.py).
_COMPILED_CVODES = {"linear_solver": "lapacklu",
                    "linear_solver_options": {"equilibration": False}}
_FORCE_OUT = [i for i, n in enumerate(output_names) if n.endswith("_force")]
_NB = len(BODIES)


def _softplus(x):
    return ca.fmax(x, 0) + ca.log1p(ca.exp(-ca.fabs(x)))


def one_sided(q: ca.SX, qdot: ca.SX, k: ca.SX | float, b: ca.SX | float, *,
              width: float = 0.0) -> ca.SX:
    """Force of a one-sided spring-damper (compression or tension only), never negative.

    Parameters
    ----------
    q : casadi expression
        Deformation, positive when the element is engaged (m).
    qdot : casadi expression
        Deformation rate (m/s).
    k, b : casadi expression or float
        Stiffness (N/m) and damping (N s/m).
    width : float, optional
        Smoothing width (m). ``0`` gives the exact form
        ``F = max(k q + b qdot, 0)`` for ``q > 0`` and ``F = 0`` otherwise. ``width > 0``
        gives ``F = sigmoid(q / width) * f_w * softplus((k q + b qdot) / f_w)`` with
        ``f_w = k * width + 1e-3 N``: smooth, strictly positive, and equal to the exact
        force to within ``f_w exp(-q/width)`` once ``q`` exceeds a few widths.
    """
    y = k * q + b * qdot
    if width == 0.0:
        return ca.if_else(q > 0, ca.fmax(y, 0), 0)
    fw = k * width + 1e-3
    sig = 0.5 * (1 + ca.tanh(q / (2 * width)))
    return sig * fw * _softplus(y / fw)


def _rot(th):
    c, s = ca.cos(th), ca.sin(th)
    return c, s


def _to_base(c, s, v):
    """Body (t, n) components -> base (x, z) components."""
    return ca.vertcat(c * v[0] - s * v[1], s * v[0] + c * v[1])


def _to_body(c, s, v):
    return ca.vertcat(c * v[0] + s * v[1], -s * v[0] + c * v[1])


def _perp(a):
    """omega x a for a unit angular velocity about y (from +x towards +z)."""
    return ca.vertcat(-a[1], a[0])


def _cross(a, f):
    """Planar moment of force f applied at lever a (positive from +x towards +z)."""
    return a[0] * f[1] - a[1] * f[0]


class Equilibrium(EquilibriumPoint):
    """Static equilibrium of the passenger under gravity (an
    :class:`ridecore.EquilibriumPoint` with zero input).

    Attributes
    ----------
    x : numpy.ndarray
        The equilibrium state.
    residual : float
        ``max |xdot|`` at ``x`` with zero input (mixed units, m/s^2, m/s, rad/s^2).
    floor_load : float
        Vertical load the vehicle floor carries (N).
    contacts : dict
        ``{contact: force (N)}`` for the cushion and both backrest pads.
    muscles : dict
        ``{muscle: force (N)}``.
    active : dict
        ``{name: bool}`` for every contact and muscle (engaged at equilibrium).
    outputs : dict
        Every model output at equilibrium by name.
    method : {'preload', 'settle'}
        How it was found (:meth:`PassengerModel.equilibrium`).
    engage : float or None
        The engage margin of the ``'preload'`` method (m).
    held : tuple of str
        Displacement states of the one-sided elements held at ``engage``.
    settle_time : float
        Simulated settling time used before the Newton polish (s; 0 for ``'preload'``).
    newton_iterations : int
    """

    def __init__(self, x: ArrayLike, residual: float, outputs: Mapping[str, float], *,
                 iterations: int, state_names: Sequence[str], method: str = "preload",
                 engage: float | None = None, held: Sequence[str] = (),
                 settle_time: float = 0.0, nu: int = len(input_names)) -> None:
        super().__init__(x, np.zeros(nu), residual, outputs, iterations, state_names)
        self.floor_load = self.outputs["floor_load"]
        self.contacts = {c: self.outputs[f"{c}_force"] for c in CONTACTS}
        self.muscles = {m: self.outputs[f"{m}_force"] for m in MUSCLES}
        self.active = {n: f > 0.0 for n, f in {**self.contacts, **self.muscles}.items()}
        self.method = method
        self.engage = engage
        self.held = tuple(held)
        self.settle_time = settle_time
        self.newton_iterations = self.iterations


    def summary(self) -> str:
        """A multi-line human-readable report."""
        lines = [f"residual max|xdot| = {self.residual:.3e}",
                 f"floor load = {self.floor_load:.4f} N"]
        for n, f in {**self.contacts, **self.muscles}.items():
            lines.append(f"  {n:20s} {'active' if self.active[n] else 'slack ':7s} {f:10.4f} N")
        return "\n".join(lines)


@dataclasses.dataclass(frozen=True, eq=False)
class EquilibriumEquations:
    """The passenger's static equilibrium as algebraic equations: the one definition that
    :meth:`PassengerModel.equilibrium` solves by Newton's method and that the
    optimal-control problems pose as NLP constraints.

    Unknowns ``w``: the free displacement states (every joint deformation, the cushion
    compression, and the one-sided elements not held at the engage margin), followed by
    the Lagrange multipliers of the minimum-elastic-energy condition when there are more
    free displacements than the 25 static-balance equations. The bodies keep the Table 12
    posture lowered by the cushion compression (they sit on the loaded seat).

    Attributes
    ----------
    fun : casadi.Function
        ``(w, p, base_pitch) -> (x_eq, g)``: the state for ``w`` and the residual
        (``g = 0`` at equilibrium; balance rows in units of g, energy rows scaled to
        order one). ``base_pitch`` (rad) tilts gravity in the seat-base frame.
    w0 : numpy.ndarray
        The solution at the design it was made for.
    w_scale : numpy.ndarray
        Typical magnitudes of ``w``.
    free, held : tuple of str
        Free displacement states, and one-sided states held at ``engage``.
    engage : float
        Engage margin (m).
    description : str
    """

    fun: ca.Function
    w0: np.ndarray
    w_scale: np.ndarray
    free: tuple
    held: tuple
    engage: float
    description: str

    @property
    def nw(self) -> int:
        """Number of unknowns."""
        return int(self.fun.size1_in(0))

    def at_rest(self) -> ca.Function:
        """``casadi.Function (w, p) -> (x_eq, g)``: :attr:`fun` with a level seat base
        (``base_pitch = 0``)."""
        w = ca.SX.sym("w", self.nw)
        p = ca.SX.sym("p", self.fun.size1_in(1))
        x_eq, g = self.fun(w, p, 0.0)
        return ca.Function("passenger_equilibrium_at_rest", [w, p], [x_eq, g], ["w", "p"],
                           ["x_eq", "g"])


class PassengerModel(DynamicModel):
    """The nonlinear 25-DOF sagittal passenger model (83 states, 3 velocity inputs); a
    :class:`ridecore.DynamicModel`.

    Parameters
    ----------
    params : PassengerParameters, optional
        Mechanical parameters and geometry (default: the paper's values).
    smooth : float, optional
        Smoothing width (m) of the one-sided elements in :attr:`dynamics_smooth`
        (default 1e-4 m = 0.1 mm). :attr:`dynamics` is always the exact form.
    postural : PosturalControl, optional
        Active trunk and neck stabilization (:class:`passenger_ocp.postural.PosturalControl`),
        default None: the paper's passive model, unchanged. With it, its delay states,
        control moments and gains are appended after the passive model's states
        (83), outputs (103) and parameters, so passive indices never move.
    actuators : tuple of str or dict, optional
        ``('seat',)`` (or ``{'seat': ActuatorLimits(...)}``): an active seat, a force
        actuator between the seat base and the seat mass, in parallel with the cushion
        (:mod:`ridecore.actuators`). It adds the input ``seat_force`` (N, positive pushing
        the seat mass away from the base; its reaction acts on the base and is part of
        ``base_force_z`` and ``floor_load``) after the three base inputs, the output
        ``seat_actuator_force`` (the applied force) and the parameters of its limits
        (default :data:`SEAT_ACTUATOR_LIMITS`), each after those of the passive model and
        of the postural extension; with a bandwidth, the lag state
        ``seat_actuator_lag``. The actuator's travel is ``cushion_q`` (compression
        positive). Default None: the paper's passive seat, unchanged.

    Attributes
    ----------
    dynamics : casadi.Function
        ``xdot = dynamics(x, u, p)``, exact one-sided elements.
    dynamics_smooth : casadi.Function
        The same with smooth one-sided elements (for IPOPT).
    outputs : casadi.Function
        ``y = outputs(x, u, p)`` (exact form); :attr:`outputs_smooth` likewise.
    energy : casadi.Function
        ``(kinetic, elastic, gravitational) = energy(x, p)`` (J), exact form.
    p : numpy.ndarray
        The numeric parameter vector matching ``p`` for :attr:`params`.
    p_names : tuple of str
        Names of the entries of ``p``.
    state_names, input_names, output_names : tuple of str
        Names of this model's states, inputs and outputs (the passive ones of
        :mod:`passenger_ocp.names`, then those of the postural extension, if any).
    units : dict
        ``{name: unit}`` of every state, input, output and parameter.
    postural : PosturalControl or None
        The postural-control settings.
    actuators : ridecore.actuators.ActuatorSet
        The force actuators (empty for the passive seat); ``actuators.limits`` maps each
        to its :class:`~ridecore.actuators.ActuatorLimits`.
    """

    name = "passenger"
    state_names: tuple[str, ...] = state_names
    input_names: tuple[str, ...] = input_names
    output_names: tuple[str, ...] = output_names

    def __init__(self, params: PassengerParameters | None = None, *, smooth: float = 1e-4,
                 postural: PosturalControl | None = None,
                 actuators: Sequence[str] | Mapping[str, ActuatorLimits | None] | None = None
                 ) -> None:
        if params is None:
            params = PassengerParameters()
        if not isinstance(params, PassengerParameters):
            raise TypeError(f"params must be a PassengerParameters, got {type(params).__name__}")
        if not (isinstance(smooth, (int, float)) and math.isfinite(smooth) and smooth > 0):
            raise InputShapeError(f"smooth must be a positive width in metres, got {smooth!r}")
        from .postural import PosturalControl

        if postural is not None and not isinstance(postural, PosturalControl):
            raise TypeError(f"postural must be a PosturalControl or None, got "
                            f"{type(postural).__name__}")
        self.params = params
        self.smooth = float(smooth)
        self.postural = postural
        self._geom = self._geometry_constants(params.geometry)
        self.state_names, self.input_names, self.output_names = (
            state_names, input_names, output_names)
        self.p_names = params.vector_names()
        self.p = params.vector()
        if postural is not None:
            self.state_names = state_names + postural.state_names()
            self.output_names = output_names + postural.output_names()
            self.p_names = self.p_names + postural.parameter_names()
            masses = {b: getattr(params, f"m_{b}") for b in BODIES}
            self.p = np.concatenate([self.p, postural.parameter_values(self._geom, masses,
                                                                       params.g)])
        self.actuators = ActuatorSet(actuators, {"seat": SEAT_ACTUATOR_LIMITS}, "passenger")
        if self.actuators:
            acts = self.actuators
            self.state_names = self.state_names + acts.state_names()
            self.input_names = input_names + acts.input_names()
            self.output_names = self.output_names + acts.output_names()
            self.p_names = self.p_names + acts.parameter_names()
            self.p = np.concatenate([self.p, acts.parameter_values()])
        self._sidx = {n: i for i, n in enumerate(self.state_names)}
        self._oidx = {n: i for i, n in enumerate(self.output_names)}
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        p = ca.SX.sym("p", self.np)
        self._sym = (x, u, p)
        xdot, y, en = self._build(x, u, p, width=0.0)
        xdot_s, y_s, _ = self._build(x, u, p, width=self.smooth)
        self.dynamics = ca.Function("passenger", [x, u, p], [xdot], ["x", "u", "p"], ["xdot"])
        self.dynamics_smooth = ca.Function("passenger_smooth", [x, u, p], [xdot_s],
                                           ["x", "u", "p"], ["xdot"])
        self.outputs = ca.Function("passenger_outputs", [x, u, p], [y], ["x", "u", "p"], ["y"])
        self.outputs_smooth = ca.Function("passenger_outputs_smooth", [x, u, p], [y_s],
                                          ["x", "u", "p"], ["y"])
        en = ca.substitute(list(en), [u], [ca.DM.zeros(self.nu)])   # energy at rest base
        self.energy = ca.Function("passenger_energy", [x, p], en, ["x", "p"],
                                  ["kinetic", "elastic", "gravitational"])
        self._eq: tuple | None = None

    @property
    def units(self) -> dict[str, str]:
        """``{name: unit}`` of every state, input, output and parameter of this model."""
        from .parameters import PassengerParameters

        u = {**STATE_UNITS, **INPUT_UNITS, **OUTPUT_UNITS}
        fields = {f[0]: f[2] for f in PassengerParameters.describe()}
        for n in self.params.vector_names():
            u.setdefault(n, fields.get(n, "-"))
        if self.postural is not None:
            u.update(self.postural.units())
        u.update(self.actuators.units())
        return u

    # ------------------------------------------------------------------------------
    # geometry
    # ------------------------------------------------------------------------------
    @staticmethod
    def _geometry_constants(G):
        th0 = {b: getattr(G, f"theta0_{b}") for b in BODIES}
        r0 = {b: np.array([getattr(G, f"x0_{b}"), getattr(G, f"z0_{b}")]) for b in BODIES}

        def to_body(b, vec):
            c, s = math.cos(th0[b]), math.sin(th0[b])
            return np.array([c * vec[0] + s * vec[1], -s * vec[0] + c * vec[1]])

        def et(b):
            return np.array([math.cos(th0[b]), math.sin(th0[b])])

        # interface offsets (body frame t, n) of every joint: (bottom offset, top offset)
        off = {"seat_pelvis": (None, np.array([G.pelvis_seat_t, G.pelvis_seat_n])),
               "L5S1": (np.array([G.h_pelvis_top, 0.0]), np.array([-G.h_L5, 0.0]))}
        chain = ["L5", "L4", "L3", "L2", "L1"]
        for j, (bot, top) in zip(["L4L5", "L3L4", "L2L3", "L1L2"], zip(chain[:-1], chain[1:])):
            off[j] = (np.array([getattr(G, f"h_{bot}"), 0.0]),
                      np.array([-getattr(G, f"h_{top}"), 0.0]))
        off["TL1"] = (np.array([G.h_L1, 0.0]), np.array([G.thorax_L1_t, G.thorax_L1_n]))
        head_bot = np.array([-G.h_head, 0.0])
        if G.neck_interface == "head":
            point = r0["head"] - G.h_head * et("head")
            thorax_top = to_body("thorax", point - r0["thorax"])
        else:
            thorax_top = np.array([G.thorax_head_t, G.thorax_head_n])
        off["neck"] = (thorax_top, head_bot)
        # Each joint acts at ONE material point per body, coincident at the initial
        # geometry: the midpoint of the two printed interfaces (Tables 10-11). Separate
        # points would let equal and opposite joint forces form a net couple (no angular-
        # momentum balance) and a rigid rotation of the pair would deform the joint.
        def world(b, o):
            c, s = math.cos(th0[b]), math.sin(th0[b])
            return r0[b] + np.array([c * o[0] - s * o[1], s * o[0] + c * o[1]])
        for j, (o_bot, o_top) in list(off.items()):
            bot, top = JOINT_BODIES[j]
            p_top = world(top, o_top)
            if bot == "seat":
                # the seat mass's point is the seat-base origin, where Table 11 puts the
                # pelvis end to within 0.1 mm
                off[j] = (None, to_body(top, np.zeros(2) - r0[top]))
                continue
            mid = 0.5 * (world(bot, o_bot) + p_top)
            off[j] = (to_body(bot, mid - r0[bot]), to_body(top, mid - r0[top]))
        # muscles: (vertebra offset, pelvis offset), body frame
        mus = {}
        for m in MUSCLES:
            av, lv = getattr(G, f"alpha_v_{m}"), getattr(G, f"lambda_v_{m}")
            ap, lp = getattr(G, f"alpha_p_{m}"), getattr(G, f"lambda_p_{m}")
            mus[m] = (lv * np.array([math.cos(av), -math.sin(av)]),
                      lp * np.array([math.cos(ap), -math.sin(ap)]))
        # backrest: (body offset, anchor point in the base frame at the initial geometry)
        back = {}
        for c in BACKREST_CONTACTS:
            b = BACKREST_BODY[c]
            d = np.array([getattr(G, f"Dx_{c}"), -getattr(G, f"Dz_{c}")])
            back[c] = (to_body(b, d), r0[b] + d)
        return {"th0": th0, "r0": r0, "joint": off, "muscle": mus, "back": back}

    # ------------------------------------------------------------------------------
    # the symbolic model
    # ------------------------------------------------------------------------------
    def _build(self, x, u, p, *, width):
        P = {n: p[i] for i, n in enumerate(self.p_names)}
        Gc = self._geom
        W, U, wp = u[0], u[1], u[2]
        vH = ca.vertcat(U, W)
        thp = x[_IDX["base_pitch"]]
        g = P["g"]
        gvec = ca.vertcat(-g * ca.sin(thp), -g * ca.cos(thp))

        body = {}
        for i, b in enumerate(BODIES):
            V = x[3 * i:3 * i + 2]
            w = x[3 * i + 2]
            r = x[3 * _NB + 3 * i:3 * _NB + 3 * i + 2]
            th = x[3 * _NB + 3 * i + 2]
            c, s = _rot(th)
            body[b] = dict(V=V, w=w, r=r, th=th, c=c, s=s, v=_to_base(c, s, V),
                           F=P[f"m_{b}"] * gvec, M=0)
        Vs = x[_IDX["seat_V"]]
        qH = x[_IDX["cushion_q"]]
        zs = -qH
        v_seat = ca.vertcat(U + wp * qH, Vs)
        F_seat = P["m_seat"] * gvec          # forces on the seat mass, base axes
        M_seat = 0                            # moment on the seat mass (taken by its guide)

        def point(b, off):
            """Position and inertial velocity (base axes) of a material point of body b."""
            B = body[b]
            lever = _to_base(B["c"], B["s"], ca.DM(off))
            return B["r"] + lever, B["v"] + B["w"] * _perp(lever), lever

        def apply(b, lever, F):
            body[b]["F"] = body[b]["F"] + F
            body[b]["M"] = body[b]["M"] + _cross(lever, F)

        xdot_q = {}
        ys = {}
        for j in JOINTS:
            bot, top = JOINT_BODIES[j]
            off_b, off_t = Gc["joint"][j]
            rT, vT, lT = point(top, off_t)
            if bot == "seat":
                rB, vB, wB = ca.vertcat(0, zs), v_seat, wp
                ea = ca.DM([0.0, 1.0])
            else:
                rB, vB, lB = point(bot, off_b)
                wB = body[bot]["w"]
                d = body[top]["r"] - body[bot]["r"]
                ea = d / ca.norm_2(d)
            es = _perp(ea)
            dv = vB - vT
            Va, Vsh, Wr = ca.dot(dv, ea), ca.dot(dv, es), wB - body[top]["w"]
            qa, qs, qr = (x[_IDX[f"{j}_q_{d}"]] for d in ("axial", "shear", "rotary"))
            Fa = P[f"k_axial_{j}"] * qa + P[f"b_axial_{j}"] * Va
            Fs = P[f"k_shear_{j}"] * qs + P[f"b_shear_{j}"] * Vsh
            Mr = P[f"k_rotary_{j}"] * qr + P[f"b_rotary_{j}"] * Wr
            xdot_q[f"{j}_q_axial"], xdot_q[f"{j}_q_shear"], xdot_q[f"{j}_q_rotary"] = Va, Vsh, Wr
            F = Fa * ea + Fs * es               # on the top body; minus on the bottom
            apply(top, lT, F)
            if bot != "seat":
                apply(bot, lB, -F)
            body[top]["M"] = body[top]["M"] + Mr
            if bot == "seat":
                F_seat = F_seat - F
                M_seat = M_seat - Mr
            else:
                body[bot]["M"] = body[bot]["M"] - Mr
            ys[f"{j}_axial"], ys[f"{j}_shear"], ys[f"{j}_rotary"] = qa, qs, qr
            ys[f"{j}_axial_force"], ys[f"{j}_shear_force"], ys[f"{j}_rotary_moment"] = Fa, Fs, Mr

        # muscles: tension only, pelvis <-> vertebra
        el_musc = 0
        for m in MUSCLES:
            b = MUSCLE_BODY[m]
            off_v, off_p = Gc["muscle"][m]
            rV, vV, lV = point(b, off_v)
            rP, vP, lP = point("pelvis", off_p)
            d = rV - rP
            e = d / ca.norm_2(d)
            Vrel = ca.dot(vV - vP, e)
            q = x[_IDX[f"{m}_q"]]
            k, bm = P[f"k_{m}"], P[f"b_{m}"]
            Fm = one_sided(q, Vrel, k, bm, width=width)
            xdot_q[f"{m}_q"] = Vrel
            apply(b, lV, -Fm * e)
            apply("pelvis", lP, Fm * e)
            ys[f"{m}_force"] = Fm
            el_musc = el_musc + 0.5 * k * ca.fmax(q, 0) ** 2

        # backrest pads: compression only, normal n points into the backrest
        beta = P["beta"]
        n = ca.vertcat(ca.cos(beta), -ca.sin(beta))
        base_F = ca.DM.zeros(2)      # force of the passenger+seat on the vehicle, base axes
        base_M = 0
        el_back = 0
        for c in BACKREST_CONTACTS:
            b = BACKREST_BODY[c]
            off_b, _anchor = Gc["back"][c]
            rSP, vSP, lSP = point(b, off_b)
            v_pad = vH + wp * _perp(rSP)
            Vrel = ca.dot(vSP - v_pad, n)
            q = x[_IDX[f"{c}_q"]]
            k, bb = P[f"k_{c}"], P[f"b_{c}"]
            Fc = one_sided(q, Vrel, k, bb, width=width)
            xdot_q[f"{c}_q"] = Vrel
            apply(b, lSP, -Fc * n)
            base_F = base_F + Fc * n
            base_M = base_M + _cross(rSP, Fc * n)
            ys[f"{c}_force"] = Fc
            el_back = el_back + 0.5 * k * ca.fmax(q, 0) ** 2

        # hip cushion: compression only, between the seat base and the seat mass
        qH_dot = W - Vs
        FH = one_sided(qH, qH_dot, P["k_seat"], P["b_seat"], width=width)
        F_seat = F_seat + ca.vertcat(0, FH)
        ys["cushion_force"] = FH
        F_base_z = -FH
        # optional active seat: a force actuator between base and seat mass, along base z
        # at the seat-base origin (no moment about it); its reaction acts on the base
        xd_act = []
        if self.actuators:
            n_pre = len(self.state_names) - len(self.actuators.state_names())
            forces, xd_act = self.actuators.build(
                [u[len(input_names)]], x[n_pre:], P, width=width)
            F_seat = F_seat + ca.vertcat(0, forces["seat"])
            F_base_z = F_base_z - forces["seat"]
            ys["seat_actuator_force"] = forces["seat"]
        # guide reaction (seat mass moves only along base z): quasi-static fore-aft balance
        G_guide = -F_seat[0]
        base_F = base_F + ca.vertcat(-G_guide, F_base_z)
        # the guide also holds the seat mass against the joint's moment M_seat; the seat
        # passes M_seat on to the vehicle
        base_M = base_M + _cross(ca.vertcat(0, zs), ca.vertcat(-G_guide, 0)) + M_seat

        # optional postural control: delayed PD moments at the controlled joints
        xd_ext = []
        if self.postural is not None:
            nb = len(state_names)
            moments, xd_ext = self.postural.build(
                x[nb:nb + len(self.postural.state_names())], P, {b: body[b]["th"] for b in BODIES}, Gc["th0"],
                {b: body[b]["w"] for b in BODIES}, thp)
            for j, Mj in moments.items():
                bot, top, _pivot = ACTUATORS[j]
                body[top]["M"] = body[top]["M"] + Mj
                body[bot]["M"] = body[bot]["M"] - Mj
                ys[f"postural_{j}_moment"] = Mj

        # equations of motion
        xd = [None] * len(state_names)
        acc = {}
        for i, b in enumerate(BODIES):
            B = body[b]
            m, J = P[f"m_{b}"], P[f"I_{b}"]
            Fb = _to_body(B["c"], B["s"], B["F"])
            Vt, Vn, w = B["V"][0], B["V"][1], B["w"]
            dVt = w * Vn + Fb[0] / m
            dVn = -w * Vt + Fb[1] / m
            dw = B["M"] / J
            xd[3 * i], xd[3 * i + 1], xd[3 * i + 2] = dVt, dVn, dw
            rdot = B["v"] - vH - wp * _perp(B["r"])
            k0 = 3 * _NB + 3 * i
            xd[k0], xd[k0 + 1], xd[k0 + 2] = rdot[0], rdot[1], w - wp
            a = _to_base(B["c"], B["s"], ca.vertcat(dVt - w * Vn, dVn + w * Vt))
            acc[b] = (a, dw)
        dVs = F_seat[1] / P["m_seat"] - wp * v_seat[0]
        xd[_IDX["seat_V"]] = dVs
        xd[_IDX["cushion_q"]] = qH_dot
        for name, val in xdot_q.items():
            xd[_IDX[name]] = val
        xd[_IDX["base_pitch"]] = wp
        xdot = ca.vertcat(*(xd + xd_ext + xd_act))

        # outputs
        fl_base = -base_F            # force of the vehicle on the system, base axes
        ys["floor_load"] = ca.sin(thp) * fl_base[0] + ca.cos(thp) * fl_base[1]
        ys["base_force_x"], ys["base_force_z"], ys["base_moment"] = base_F[0], base_F[1], base_M
        for b in BODIES:
            ys[f"{b}_vel_x"], ys[f"{b}_vel_z"] = body[b]["v"][0], body[b]["v"][1]
            a, dw = acc[b]
            ys[f"{b}_acc_x"], ys[f"{b}_acc_z"], ys[f"{b}_alpha"] = a[0], a[1], dw
        ys["seat_vel_z"] = Vs
        ys["seat_acc_z"] = dVs + wp * v_seat[0]
        y = ca.vertcat(*[ys[n] for n in self.output_names])

        # energy (exact elements; meaningful for zero input)
        ke = 0.5 * P["m_seat"] * ca.sumsqr(v_seat)
        pe_g = P["m_seat"] * g * zs
        for b in BODIES:
            B = body[b]
            ke = ke + 0.5 * P[f"m_{b}"] * ca.sumsqr(B["V"]) + 0.5 * P[f"I_{b}"] * B["w"] ** 2
            pe_g = pe_g + P[f"m_{b}"] * g * B["r"][1]
        el = el_musc + el_back + 0.5 * P["k_seat"] * ca.fmax(qH, 0) ** 2
        for j in JOINTS:
            for d in ("axial", "shear", "rotary"):
                el = el + 0.5 * P[f"k_{d}_{j}"] * x[_IDX[f"{j}_q_{d}"]] ** 2
        return xdot, y, (ke, el, pe_g)

    # ------------------------------------------------------------------------------
    # helpers
    # ------------------------------------------------------------------------------
    def validate_p(self, p: ArrayLike | None = None) -> np.ndarray:
        """The parameter vector ``p`` (default :attr:`p`) checked entry by entry
        (:func:`passenger_ocp.validation.validate_p`).

        Raises
        ------
        InputShapeError
            Wrong size or non-numeric entries.
        ParameterError
            Naming the first offending entry and its value.
        """
        if p is None:
            return np.asarray(self.p, dtype=float)
        from .validation import validate_p
        return validate_p(p, self.p_names)

    def initial_state(self) -> np.ndarray:
        """The Table 12 geometry at rest with every compliance undeformed (q = 0)."""
        x = np.zeros(self.nx)
        G = self._geom
        for b in BODIES:
            x[_IDX[f"{b}_x"]], x[_IDX[f"{b}_z"]] = G["r0"][b]
            x[_IDX[f"{b}_theta"]] = G["th0"][b]
        return x

    def moving_with_base(self, x: ArrayLike, u: ArrayLike) -> np.ndarray:
        """State ``x`` moved into steady translation with constant base velocity ``u``.

        Every inertial velocity state is set to the base velocity (heave, cruise); the
        configuration and every deformation are kept. ``u[2]`` (pitch rate) must be 0.
        ``u`` may also be a full input vector of the model (its first three entries are
        the base velocities; actuator forces are ignored).
        """
        x = np.array(x, dtype=float)
        u = np.asarray(u, dtype=float).ravel()
        if u.shape == (self.nu,):
            u = u[:3]
        if u.shape != (3,) or u[2] != 0.0:
            raise InputShapeError(f"u must be (heave, cruise, 0) for steady translation, got {u}")
        vH = np.array([u[1], u[0]])
        for b in BODIES:
            th = x[_IDX[f"{b}_theta"]]
            c, s = math.cos(th), math.sin(th)
            x[_IDX[f"{b}_Vt"]] = c * vH[0] + s * vH[1]
            x[_IDX[f"{b}_Vn"]] = -s * vH[0] + c * vH[1]
            x[_IDX[f"{b}_omega"]] = 0.0
        x[_IDX["seat_V"]] = u[0]
        return x

    # ------------------------------------------------------------------------------
    # equilibrium
    # ------------------------------------------------------------------------------
    def equilibrium(self, p: ArrayLike | None = None, *, method: str = "preload",
                    engage: float = 5e-3, settle_time: float = 30.0, tol: float = 1e-10,
                    max_iter: int = 30) -> Equilibrium:
        """Static equilibrium under gravity with zero input.

        Parameters
        ----------
        p : array_like, optional
            Parameter vector (default :attr:`p`).
        method : {'preload', 'settle'}
            ``'preload'`` (default): the Table 12 posture is the loaded, seated posture;
            the displacement states (the elements' gravity preloads) are solved from
            static balance at that posture as the minimum-elastic-energy distribution over
            the engaged elements (one-sided elements that would pull are released), by
            Newton iterations; see ``engage``. ``'settle'``: the paper's Section 2.6
            procedure -- release
            the Table 12 geometry with every compliance undeformed and integrate
            ``settle_time`` seconds, then polish with minimum-norm Gauss-Newton steps.
            With the paper's parameters the passive column buckles during settling
            (see ``docs/model.md``) and this method raises :class:`EquilibriumError`.
        engage : float
            For ``method='preload'``: minimum deformation (m) of every one-sided element
            (muscles stretched, cushion and backrest pads compressed) at equilibrium. An
            element that static balance would leave below it is held at ``engage``, so no
            element sits on its kink: the operating point is then smooth, the
            linearization is meaningful and it does not depend on the size of
            ``engage``. ``0`` releases such elements to exactly zero (just touching /
            just slack). Default 5 mm (docs/model.md: it sets how hard the passenger
            leans on the backrest, 100 N per pad with the default pads); at most
            :data:`passenger_ocp.validation.MAX_ENGAGE` (20 mm).
        settle_time : float
            Settling time for ``method='settle'`` (s).
        tol : float
            Required residual ``max |xdot|``.

        Returns
        -------
        Equilibrium
        """
        if method not in ("preload", "settle"):
            raise InputShapeError(f"method must be 'preload' or 'settle', got {method!r}")
        pv = self.validate_p(p)
        engage = check_engage(engage)        # 0 <= engage <= MAX_ENGAGE (20 mm)
        if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating)) \
                or not (math.isfinite(tol) and tol > 0.0):
            raise InputShapeError(f"tol must be a positive residual, got {tol!r}")
        key = (method, float(engage), settle_time, tol, pv.tobytes())
        if self._eq is not None and self._eq[0] == key:
            return self._eq[1]
        held = ()
        if method == "preload":
            x, res, it, held = self._preload_equilibrium(pv, tol, max_iter, float(engage))
        else:
            x, res, it = self._settle_equilibrium(pv, tol, max_iter, settle_time)
        eq = Equilibrium(x, float(res), self.evaluate_outputs(x, None, pv), iterations=it,
                         state_names=self.state_names, method=method,
                         engage=float(engage) if method == "preload" else None, held=held,
                         settle_time=settle_time if method == "settle" else 0.0,
                         nu=self.nu)
        self._eq = (key, eq)
        return eq

    def _force_residual(self, f, pv, x=None):
        """Largest unbalanced force (N) or moment / 1 m (N m) implied by ``xdot = f``,
        relative to the largest of the total weight and the element forces at ``x``:
        scale-free convergence test."""
        pidx = {n: i for i, n in enumerate(self.p_names)}
        scale = 0.0
        if x is not None:
            y = np.asarray(self.outputs(x, np.zeros(self.nu), pv)).ravel()
            scale = float(np.max(np.abs(y[_FORCE_OUT])))
        r = [abs(f[_IDX["seat_V"]]) * pv[pidx["m_seat"]]]
        W = pv[pidx["m_seat"]] * pv[pidx["g"]]
        for b in BODIES:
            m, J = pv[pidx[f"m_{b}"]], pv[pidx[f"I_{b}"]]
            W += m * pv[pidx["g"]]
            r += [abs(f[_IDX[f"{b}_Vt"]]) * m, abs(f[_IDX[f"{b}_Vn"]]) * m,
                  abs(f[_IDX[f"{b}_omega"]]) * J]
        return max(r) / max(W, scale, 1e-300)

    def _converged(self, f, pv, tol, x=None):
        return np.max(np.abs(f)) < tol or self._force_residual(f, pv, x) < 1e-13

    # ---- the equilibrium equations (one definition) ----------------------------------
    _JOINT_Q = tuple(f"{j}_q_{d}" for j in JOINTS for d in DIRECTIONS)
    _ONE_SIDED_Q = (tuple(f"{c}_q" for c in BACKREST_CONTACTS)
                    + tuple(f"{m}_q" for m in MUSCLES))
    _K_NAME = {**{f"{j}_q_{d}": f"k_{d}_{j}" for j in JOINTS for d in DIRECTIONS},
               "cushion_q": "k_seat", **{f"{c}_q": f"k_{c}" for c in BACKREST_CONTACTS},
               **{f"{m}_q": f"k_{m}" for m in MUSCLES}}
    _BALANCE = tuple(f"{b}_{c}" for b in BODIES for c in ("Vt", "Vn", "omega")) + ("seat_V",)

    def _extension_states(self):
        """States beyond the passive model's (appended by model extensions); each is an
        unknown of the equilibrium with its own ``xdot = 0`` row."""
        return tuple(self.state_names[len(state_names):])

    def _equilibrium_start(self, engage):
        """Start values of the displacement states: undeformed joints, a 1 nm cushion,
        one-sided elements engaged at the margin (off their kink)."""
        start = {n: 0.0 for n in self._JOINT_Q}
        start["cushion_q"] = 1e-9
        start.update({n: max(engage, 1e-9) for n in self._ONE_SIDED_Q})
        return start

    def _equations(self, held, engage):
        """``(fun, free, kkt)`` of the equilibrium equations for the held set ``held``
        (cached): ``fun(w, p, base_pitch) -> (x_eq, g, dg/dw)``."""
        key = (tuple(sorted(held)), float(engage))
        cache = self.__dict__.setdefault("_eq_equations", {})
        if key in cache:
            return cache[key]
        ext = self._extension_states()
        free = (list(self._JOINT_Q) + ["cushion_q"]
                + [n for n in self._ONE_SIDED_Q if n not in held] + list(ext))
        nq = len(free) - len(ext)                 # free displacements
        nb = len(self._BALANCE)
        kkt = nq > nb
        nw = len(free) + (nb if kkt else 0)
        w = ca.SX.sym("w", nw)
        p = ca.SX.sym("p", self.np)
        bp = ca.SX.sym("base_pitch")
        si = {n: i for i, n in enumerate(self.state_names)}
        pi = {n: i for i, n in enumerate(self.p_names)}
        xe = [ca.SX(float(v)) for v in self.initial_state()]   # Table 12 posture, q = 0
        for n in held:
            xe[si[n]] = ca.SX(float(engage))
        for k, n in enumerate(free):
            xe[si[n]] = w[k]
        qc = w[free.index("cushion_q")]
        for b in BODIES:                          # the body sits on the loaded seat
            xe[si[f"{b}_z"]] = xe[si[f"{b}_z"]] - qc
        xe[si["base_pitch"]] = bp
        x_eq = ca.vertcat(*xe)
        f = self.dynamics(x_eq, ca.DM.zeros(self.nu), p)
        bal = ca.vertcat(*[f[si[a]] for a in self._BALANCE])
        g = [bal / 9.81] + ([ca.vertcat(*[f[si[e]] for e in ext])] if ext else [])
        if kkt:
            start = self._equilibrium_start(engage)
            qf, lam = w[:nq], w[len(free):]
            A = ca.jacobian(bal, qf)
            K = ca.vertcat(*[p[pi[self._K_NAME[n]]] for n in free[:nq]])
            q0 = ca.DM([start[n] for n in free[:nq]])
            kref = np.array([max(float(self.p[pi[self._K_NAME[n]]]), 1.0) for n in free[:nq]])
            g.append((K * (qf - q0) - ca.mtimes(A.T, lam)) / ca.DM(kref) / 1e-3)
        g = ca.vertcat(*g)
        fun = ca.Function("passenger_equilibrium", [w, p, bp], [x_eq, g, ca.jacobian(g, w)],
                          ["w", "p", "base_pitch"], ["x_eq", "g", "dg_dw"])
        cache[key] = (fun, tuple(free), kkt)
        return cache[key]

    def _w_from_state(self, x, free, kkt, fun, pv):
        """The unknowns ``w`` of ``fun`` that reproduce the state ``x`` (multipliers of the
        minimum-energy condition by least squares)."""
        si = {n: i for i, n in enumerate(self.state_names)}
        w = np.array([x[si[n]] for n in free])
        if not kkt:
            return w
        nb = len(self._BALANCE)
        w = np.concatenate([w, np.zeros(nb)])
        g0, J = (np.asarray(v) for v in fun(w, pv, x[si["base_pitch"]])[1:])
        lam_rows = slice(nb + len(self._extension_states()), None)
        lam_cols = slice(len(free), None)
        # g is linear in the multipliers: solve their rows for them
        w[lam_cols] = np.linalg.lstsq(J[lam_rows, lam_cols], -g0.ravel()[lam_rows],
                                      rcond=None)[0]
        return w

    def equilibrium_equations(self, p: ArrayLike | None = None, *,
                              engage: float = 5e-3) -> EquilibriumEquations:
        """The static equilibrium as equations, for the held set of the equilibrium of
        ``p`` (see :class:`EquilibriumEquations`).

        Parameters
        ----------
        p : array_like, optional
            The design the held set and ``w0`` are taken from (default :attr:`p`).
        engage : float, keyword-only
            Engage margin (m), as in :meth:`equilibrium`.

        Returns
        -------
        EquilibriumEquations
        """
        pv = self.validate_p(p)
        eq = self.equilibrium(pv, engage=engage)
        fun3, free, kkt = self._equations(eq.held, float(engage))
        w0 = self._w_from_state(eq.x, free, kkt, fun3, pv)
        w = ca.SX.sym("w", fun3.size1_in(0))
        pp = ca.SX.sym("p", self.np)
        bp = ca.SX.sym("base_pitch")
        x_eq, g, _ = fun3(w, pp, bp)
        fun = ca.Function("passenger_equilibrium", [w, pp, bp], [x_eq, g],
                          ["w", "p", "base_pitch"], ["x_eq", "g"])
        nq = len(free) - len(self._extension_states())
        desc = (f"Table 12 posture lowered by the cushion sag; held at {engage * 1e3:g} mm: "
                f"{', '.join(eq.held) or 'none'}; free: {nq} displacement states"
                + ("; minimum elastic energy (KKT)" if kkt else " (square system)"))
        return EquilibriumEquations(fun, w0, np.maximum(np.abs(w0), 1e-4), free, eq.held,
                                    float(engage), desc)

    def _preload_equilibrium(self, pv, tol, max_iter, engage):
        """Newton's method on the equilibrium equations with an active set: a one-sided
        element (backrest pad, muscle) that an iterate leaves below the engage margin, or
        that has no stiffness, is held there from then on, and the equations are rebuilt
        without it."""
        u0 = np.zeros(self.nu)
        # an element without stiffness (e.g. a removed backrest pad) carries no static
        # force and its deformation is undetermined: it is held at the margin
        pi = {n: i for i, n in enumerate(self.p_names)}
        held = [n for n in self._ONE_SIDED_Q if pv[pi[self._K_NAME[n]]] == 0.0]
        values = self._equilibrium_start(engage)
        x = None
        res, it, total = float("inf"), 0, 0
        for _round in range(len(self._ONE_SIDED_Q) + 1):
            fun, free, kkt = self._equations(held, engage)
            w = np.array([values.get(n, 0.0) for n in free]
                         + ([0.0] * len(self._BALANCE) if kkt else []))
            low = []
            for it in range(max_iter + 1):
                x, g, J = (np.asarray(v) for v in fun(w, pv, 0.0))
                x, g = x.ravel(), g.ravel()
                f = np.asarray(self.dynamics(x, u0, pv)).ravel()
                res = float(np.max(np.abs(f)))
                if self._converged(f, pv, tol, x) and np.max(np.abs(g)) < 1e3 * tol:
                    break
                if it == max_iter:
                    break
                try:
                    w = w + np.linalg.solve(J, -g)
                except np.linalg.LinAlgError:
                    w = w + np.linalg.lstsq(J, -g, rcond=None)[0]
                total += 1
                values = {n: w[k] for k, n in enumerate(free)}
                low = [n for n in free if n in self._ONE_SIDED_Q and
                       (values[n] < engage - 1e-15 or (engage == 0.0 and values[n] <= 0.0))]
                if low:
                    break
            if not low:
                break
            held += low                              # hold at the margin (or release)
        it = total
        f = np.asarray(self.dynamics(x, np.zeros(self.nu), pv)).ravel()
        if x[_IDX["cushion_q"]] <= 0.0:
            raise EquilibriumError(
                "no static equilibrium: the cushion would have to pull "
                f"(cushion_q = {x[_IDX['cushion_q']]:.3e} m)", status="cushion_in_tension",
                stats={"residual": res}, last_iterate=x)
        if not np.isfinite(res) or not self._converged(f, pv, tol, x):
            raise EquilibriumError(
                f"no static equilibrium at the Table 12 posture: residual {res:.3e} "
                f"(required {tol:.1e}) after {it} Newton iterations",
                status="newton_not_converged", stats={"residual": res, "iterations": it},
                last_iterate=x)
        return x, res, it, tuple(n for n in self._ONE_SIDED_Q if n in held)

    def _settle_equilibrium(self, pv, tol, max_iter, settle_time):
        x0 = self.initial_state()
        u0 = np.zeros(self.nu)
        x = self._integrate(x0, np.array([0.0, settle_time]), np.zeros((2, self.nu)), pv,
                            rtol=1e-9, atol=1e-11)[-1]
        free = np.array([i != _IDX["base_pitch"] for i in range(self.nx)])
        res, it = np.inf, 0
        for it in range(1, max_iter + 1):
            f = np.asarray(self.dynamics(x, u0, pv)).ravel()
            res = np.max(np.abs(f))
            if res < tol:
                break
            Jx = np.asarray(self._jac_x(x, u0, pv))
            x[free] += np.linalg.lstsq(Jx[:, free], -f, rcond=1e-12)[0]
        f = np.asarray(self.dynamics(x, u0, pv)).ravel()
        res = np.max(np.abs(f))
        th = [_IDX[f"{b}_theta"] for b in BODIES]
        rot = np.degrees(np.max(np.abs(x[th] - x0[th])))
        if not np.isfinite(res) or res > tol or rot > 30.0:
            raise EquilibriumError(
                f"settling from the Table 12 geometry with q = 0 did not reach an upright "
                f"equilibrium: residual {res:.3e}, largest segment rotation {rot:.1f} deg "
                f"after {settle_time} s (the passive column buckles under gravity with "
                f"these parameters; see docs/model.md, 'Equilibrium')",
                status="did_not_settle", stats={"residual": res, "rotation_deg": rot},
                last_iterate=x)
        return x, res, it

    def linearize(self, eq: Equilibrium | ArrayLike | None = None,
                  **kwargs: Any
                  ) -> control.StateSpace | tuple[control.StateSpace, LinearizationInfo]:
        """Linear model at the static equilibrium; see :func:`passenger_ocp.linear.linearize`."""
        from .linear import linearize
        return linearize(self, eq, **kwargs)

    def _jac_x(self, x, u, p):
        if not hasattr(self, "_jfun"):
            xs, us, ps = self._sym
            self._jfun = ca.Function("jac_x", [xs, us, ps],
                                     [ca.jacobian(self.dynamics(xs, us, ps), xs)])
        return self._jfun(x, u, p)

    # ------------------------------------------------------------------------------
    # simulation
    # ------------------------------------------------------------------------------
    def _compiled_dynamics(self, smooth):
        """The compiled (C) copy of :attr:`dynamics` / :attr:`dynamics_smooth`, or None
        with a warning when no C compiler is available (:mod:`passenger_ocp.compiled`)."""
        from .compiled import compiled_or_none
        cache = self.__dict__.setdefault("_cfun", {})
        if smooth not in cache:
            cache[smooth] = compiled_or_none(self.dynamics_smooth if smooth else self.dynamics,
                                             stacklevel=4)
        return cache[smooth]

    def _integrator(self, tgrid, *, rtol, atol, smooth, compiled=False):
        F = self._compiled_dynamics(smooth) if compiled else None
        key = (tuple(np.round(tgrid, 14)), rtol, atol, smooth, F is not None)
        cache = self.__dict__.setdefault("_int_cache", {})
        if key in cache:
            return cache[key]
        opts = {"reltol": rtol, "abstol": atol, "max_num_steps": 200000}
        if F is None:
            xs, _, ps = self._sym
            t = ca.SX.sym("t")
            ab = ca.SX.sym("ab", 2 * self.nu)  # u(t) = a + t * b on each interval
            f = self.dynamics_smooth if smooth else self.dynamics
        else:
            xs, ps, t, ab = (ca.MX.sym("x", self.nx), ca.MX.sym("p", self.np), ca.MX.sym("t"),
                             ca.MX.sym("ab", 2 * self.nu))
            f = F
            opts.update(_COMPILED_CVODES)
        uu = ab[:self.nu] + t * ab[self.nu:]
        dae = {"x": xs, "t": t, "u": ab, "p": ps, "ode": f(xs, uu, ps)}
        integ = ca.integrator("passenger_sim", "cvodes", dae, float(tgrid[0]),
                              list(map(float, tgrid[1:])), opts)
        if len(cache) > 16:
            cache.clear()
        cache[key] = integ
        return integ

    def _integrate_spline(self, x0, t, u, p, *, rtol, atol, smooth, compiled=False):
        spl = ca.interpolant("u_of_t", "bspline", [t], np.asarray(u, dtype=float).ravel())
        F = self._compiled_dynamics(smooth) if compiled else None
        f = F if F is not None else (self.dynamics_smooth if smooth else self.dynamics)
        x = ca.MX.sym("x", self.nx)
        pm = ca.MX.sym("p", self.np)
        tm = ca.MX.sym("t")
        dae = {"x": x, "t": tm, "p": pm, "ode": f(x, spl(tm), pm)}
        opts = {"reltol": rtol, "abstol": atol, "max_num_steps": 2000000}
        if F is None:
            opts["expand"] = True        # SX throughout: about 2x faster than MX
        else:
            opts.update(_COMPILED_CVODES)
        integ = ca.integrator("passenger_sim_spline", "cvodes", dae, float(t[0]),
                              list(map(float, t[1:])), opts)
        return self._run(integ, x0, {"x0": x0, "p": p})

    def _run(self, integ, x0, inputs):
        """Call the CVODES integrator on numpy buffers; the trajectory ``(N, nx)`` with the
        initial state first, the counters in ``_last_stats``."""
        from .compiled import call_numeric

        try:
            out, stats = call_numeric(integ, inputs, ["xf"])
        except RuntimeError as err:
            raise SolverError(f"CVODES failed: {err}", status=str(err),
                              stats=getattr(err, "stats", {})) from err
        self._last_stats = stats
        X = np.empty((out["xf"].shape[1] + 1, self.nx))
        X[0] = x0
        X[1:] = out["xf"].T
        return X

    def _integrate(self, x0, t, u, p, *, rtol, atol, smooth=False, hold="linear",
                   compiled=False):
        t = np.asarray(t, dtype=float)
        if hold == "spline" and t.size >= 8:       # a cubic B-spline needs 8 samples
            return self._integrate_spline(x0, t, u, p, rtol=rtol, atol=atol, smooth=smooth,
                                          compiled=compiled)
        h = np.diff(t)
        if hold in ("linear", "spline"):
            b = np.diff(u, axis=0) / h[:, None]
            a = u[:-1] - t[:-1, None] * b
        else:
            b = np.zeros((len(h), self.nu))
            a = u[:-1]
        integ = self._integrator(t, rtol=rtol, atol=atol, smooth=smooth, compiled=compiled)
        return self._run(integ, x0, {"x0": x0, "p": p, "u": np.hstack([a, b]).T})


    #: Largest segment rotation from the initial state (deg) before :meth:`simulate` warns.
    max_rotation_deg = 20.0
    #: Limits of the validity verdict ``simulate`` attaches (``res.verdict``); None:
    #: :class:`~passenger_ocp.validity.ValidityThresholds` defaults.
    validity_thresholds = None

    def posture_deviation(self, result: TimeResponse,
                          reference: ArrayLike | None = None) -> float:
        """Largest rotation of any body segment from ``reference`` over a simulation result.

        Parameters
        ----------
        result : ridecore.TimeResponse
            A passenger result, or a coupled vehicle + passenger result (whose passenger
            states are named ``passenger_<state>``).
        reference : array_like, shape (83,), optional
            Passenger state to measure from (default the result's first passenger state).

        Returns
        -------
        float
            Largest ``|theta - theta_ref|`` over the bodies and samples, in degrees.
        """
        names = tuple(getattr(result, "state_names", state_names))
        prefix = "" if "pelvis_theta" in names else "passenger_"
        try:
            cols = [names.index(f"{prefix}{b}_theta") for b in BODIES]
        except ValueError:
            raise SignalError(f"the result has no passenger body rotations "
                              f"({', '.join(f'{b}_theta' for b in BODIES)}); its states are "
                              f"{', '.join(names[:8])}, ...") from None
        x = np.asarray(result.x, dtype=float)
        th = x[:, cols]
        if reference is None:
            ref = th[0]
        else:
            ref = np.asarray(reference, dtype=float)[[_IDX[f"{b}_theta"] for b in BODIES]]
        return float(np.degrees(np.max(np.abs(th - ref))))

    def simulate(self, t: ArrayLike,
                 u: ArrayLike | Callable[[float], ArrayLike], x0: ArrayLike | None = None, *,
                 p: ArrayLike | None = None, rtol: float = 1e-8, atol: float = 1e-10,
                 smooth: bool = False, hold: str = "spline", compiled: bool = False,
                 threads: int | None = None) -> TimeResponse:
        """Integrate the nonlinear model over sampled input histories with CVODES.

        Parameters
        ----------
        t : array_like, shape (N,)
            Strictly increasing sample times (s).
        u : array_like, shape (N, nu) or callable
            Seat-base velocities ``(heave_vel, cruise_vel, pitch_vel)`` at ``t`` (m/s,
            m/s, rad/s), followed by the actuator forces of an actuated model (N), or a
            function ``u(t) -> (nu,)``.
        x0 : array_like, shape (83,), optional
            Initial state; default the static equilibrium (moved with the initial base
            velocity if ``u[0]`` is a steady translation).
        p : array_like, optional
            Parameter vector (default :attr:`p`).
        rtol, atol : float
            CVODES tolerances.
        smooth : bool
            Use the smooth one-sided elements instead of the exact ones.
        hold : {'spline', 'linear', 'zoh'}
            Interpolation of ``u`` between samples: ``'spline'`` (default), a cubic
            B-spline through the samples integrated in one uninterrupted CVODES run;
            ``'linear'`` or ``'zoh'``, piecewise linear or constant, exact for such
            inputs, restarting CVODES at every sample (about 10x more expensive).
            Histories of fewer than 8 samples are always piecewise linear.
        compiled : bool
            Evaluate the dynamics and their Jacobian (CVODES's Newton matrix) as C code
            compiled with the system C compiler (:mod:`passenger_ocp.compiled`) instead of
            CasADi's virtual machine, with a dense LU Newton solver. Same model and
            tolerances; results agree with ``compiled=False`` to the integration
            tolerance (tested). The first use on a machine compiles (about 10 s per
            form, exact or smooth, and body geometry) and caches the library on disk
            (``$PASSENGER_OCP_CACHE``, default ``~/.cache/passenger_ocp``); without a C
            compiler it warns and falls back to ``compiled=False``.
        threads : int, optional
            Cap the BLAS/OpenMP threads of every numerical library during the call
            (:func:`passenger_ocp.threads.thread_limit`); default None: the process's
            setting.

        Returns
        -------
        ridecore.TimeResponse
            States, inputs and outputs by name with units; ``stats`` holds the CVODES
            counters and the tolerances used; ``verdict`` the validity verdict
            (:func:`passenger_ocp.validity.assess` with :attr:`validity_thresholds`).

        Warns
        -----
        ModelValidityWarning
            When a body segment rotates more than :attr:`max_rotation_deg` (20 deg): the
            passive trunk has folded and the run is outside the model's validity.
        """
        t = np.asarray(t, dtype=float).ravel()
        if t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise InputShapeError("t must be a finite, strictly increasing array of at least "
                                  f"2 samples, got {t.size} samples")
        if callable(u):
            u = np.array([np.asarray(u(ti), dtype=float).ravel() for ti in t])
        u = np.asarray(u, dtype=float)
        if u.ndim == 1 and u.size == self.nu:
            u = np.tile(u, (t.size, 1))
        if u.shape != (t.size, self.nu) or not np.all(np.isfinite(u)):
            raise InputShapeError(f"u must have shape ({t.size}, {self.nu}) and be finite, "
                                  f"got shape {u.shape}")
        if hold not in ("linear", "zoh", "spline"):
            raise InputShapeError(f"hold must be 'linear', 'zoh' or 'spline', got {hold!r}")
        pv = self.validate_p(p)
        threads = check_threads(threads)
        with thread_limit(threads):
            if x0 is None:
                x0 = self.equilibrium(p=pv).x
                if u[0, 2] == 0.0 and (u[0, 0] != 0.0 or u[0, 1] != 0.0):
                    x0 = self.moving_with_base(x0, u[0])
            x0 = np.asarray(x0, dtype=float).ravel()
            if x0.shape != (self.nx,):
                raise InputShapeError(f"x0 must have {self.nx} entries, got shape {x0.shape}")
            tic, cpu0 = time.perf_counter(), time.process_time()
            X = self._integrate(x0, t, u, pv, rtol=rtol, atol=atol, smooth=smooth, hold=hold,
                                compiled=bool(compiled))
            wall, cpu = time.perf_counter() - tic, time.process_time() - cpu0
            Y = outputs_over(self.outputs_smooth if smooth else self.outputs, X, u, pv)
        stats = {**self._last_stats, "rtol": float(rtol), "atol": float(atol),
                 "smooth": bool(smooth), "hold": hold, "compiled": bool(compiled),
                 "threads": threads, "t_proc_integration": cpu}
        res = TimeResponse(t, X, u, Y, state_names=self.state_names,
                           input_names=self.input_names, output_names=self.output_names,
                           units=self._response_units(), stats=stats, wall_time=wall,
                           name=self.name, p=pv)
        res.verdict = assess(res, self)
        rot = self.posture_deviation(res)
        if rot > self.max_rotation_deg:
            warnings.warn(
                f"a body segment rotated {rot:.1f} deg from its initial orientation "
                f"(more than {self.max_rotation_deg:g} deg): the passive trunk has left the "
                "backrest and folded; the model has no postural control and the run is "
                "outside its range of validity (docs/model.md, 'Large motions')",
                ModelValidityWarning, stacklevel=2)
        return res
