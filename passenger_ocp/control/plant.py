"""Linear plants for control design: minimal, stable, well-scaled, with named signals.

:func:`control_plant` (which wraps :meth:`ControlPlant.from_model`) linearizes a
:class:`~passenger_ocp.PassengerModel`, a :class:`vehicle.HalfCar` or a
:class:`~passenger_ocp.coupling.CoupledModel` at its static equilibrium and returns a
:class:`ControlPlant`: a ``control.StateSpace`` with the chosen disturbance inputs first,
then the control inputs, and the chosen performance outputs.

Why a helper
------------
The raw linearization (``model.linearize()``) keeps the paper's redundant displacement
states: the passenger's ``A`` has 33 exact zero eigenvalues, the coupled model's more
(the car's speed and distance, the base pitch angle twice). With the model's own velocity
inputs ``control.dcgain`` then returns NaN, acceleration inputs make it raise, and
balanced truncation, Gramians, LQR and H2/H-infinity synthesis fail or return nonsense.
The helper avoids this by construction:

* disturbances are displacements: the seat-base displacements ``heave_disp``,
  ``cruise_disp``, ``pitch_disp`` (m, m, rad) for the passenger, the road elevation under
  each tyre ``road_z_f``, ``road_z_r`` (m; its rate is folded in, so the tyre damping
  sees ``s z``) for the half-car and the coupled model. Velocity and acceleration kinds
  are accepted only when the result is still stable;
* the zero modes that no chosen input excites or no chosen output sees are removed
  exactly (the orthogonal staircase of :mod:`passenger_ocp.linear`: the transfer
  function is unchanged, only eigenvalues at 0 go);
* the result is checked to be asymptotically stable (else a clear error names the input
  that keeps an integrator, or the unstable poles), and its state coordinates are
  balanced by a diagonal similarity (``scipy.linalg.matrix_balance``), so that the
  matrices' rows and columns have comparable norms.

Signals
-------
Inputs (``disturbances``, ``controls``): the names above, actuator forces
(``seat_force``, ``front_force``, ``rear_force``; coupled: ``passenger_seat_force``,
``vehicle_front_force``, ...) and any other model input taken as it is. Outputs: any model
output, any model state (e.g. ``cushion_q``, the active seat's travel), and the terms of the
internal-displacement index ``index_<joint>_<direction>`` (coupled:
``passenger_index_<joint>_<direction>``) = ``sqrt(w) (q - q_eq)`` with the index weight
``w`` (:func:`passenger_ocp.comfort.index.comfort_weights`, ``k/2`` by default), so the sum
of their squares is the index integrand (J). Linear signals are deviations from the
operating point (python-control's convention). Coupled names may be given without their
prefix where unique.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ridecore.model import finite_number

from ..errors import InputShapeError, ParameterError, SignalError
from ..linear import _reduce_zero_modes

if TYPE_CHECKING:
    import control
    import vehicle
    from ridecore.model import EquilibriumPoint

    from ..coupling import CoupledModel
    from ..model import PassengerModel
    from .reduction import ReducedModel

__all__ = ["ControlPlant", "control_plant", "plant_inputs", "plant_outputs"]

_BASE = ("heave", "cruise", "pitch")
_ROAD = ("f", "r")


# ---------------------------------------------------------------------------------------
# what a model offers
# ---------------------------------------------------------------------------------------
def _kind_of(model):
    from ..coupling import CoupledModel
    from ..model import PassengerModel

    if isinstance(model, CoupledModel):
        return "coupled"
    if isinstance(model, PassengerModel):
        return "passenger"
    import vehicle

    if isinstance(model, vehicle.HalfCar):
        return "halfcar"
    raise InputShapeError(f"model must be a PassengerModel, a vehicle.HalfCar or a "
                          f"CoupledModel, got {type(model).__name__}")


def plant_inputs(model: PassengerModel | vehicle.HalfCar | CoupledModel) -> dict:
    """The linear inputs a model offers.

    Returns
    -------
    dict
        ``{name: (kind, z, v)}`` with ``kind`` one of ``'direct'`` (the model input
        ``z``), ``'position'`` (a position whose rate is the model input ``v``, plus the
        model input ``z`` for the position itself if not None) and ``'acceleration'``
        (the derivative of the model input ``v``).
    """
    kind = _kind_of(model)
    out = {}
    if kind == "passenger":
        for i, c in enumerate(_BASE):
            out[f"{c}_disp"] = ("position", None, i)
            out[f"{c}_vel"] = ("direct", i, None)
            out[f"{c}_acc"] = ("acceleration", None, i)
        for i, n in enumerate(model.input_names[3:], start=3):
            out[n] = ("direct", i, None)
        return out
    pre = "vehicle_" if kind == "coupled" else ""
    rates = {f"{pre}road_vz_{s}" for s in _ROAD}
    for i, n in enumerate(model.input_names):
        if n in rates:
            continue
        for s in _ROAD:
            if n == f"{pre}road_z_{s}":
                out[n] = ("position", i, model.input_index(f"{pre}road_vz_{s}"))
                break
        else:
            out[n] = ("direct", i, None)
    return out


def _index_terms(model, kind, weights):
    from ..comfort.index import comfort_weights

    pm = model.passenger if kind == "coupled" else model
    w = comfort_weights(pm, joints=_all_joints(), weights=weights)
    pre = "passenger_" if kind == "coupled" else ""
    return {f"{pre}index_{t}": (f"{pre}{t}", math.sqrt(v)) for t, v in w.items()}


def _all_joints():
    from ..names import JOINTS
    return JOINTS


def plant_outputs(model: PassengerModel | vehicle.HalfCar | CoupledModel,
                  index_weights: str | Mapping[str, float] | None = None) -> dict:
    """The linear outputs a model offers: ``{name: (source, gain)}`` with ``source`` a
    model output or state name (``gain`` 1) or, for an index term, the joint deformation
    output with ``gain = sqrt(w)``."""
    kind = _kind_of(model)
    out = {n: (n, 1.0) for n in model.output_names}
    out.update({n: (n, 1.0) for n in model.state_names if n not in out})
    if kind != "halfcar":
        out.update(_index_terms(model, kind, index_weights))
    return out


def _resolve(names, valid, what, model):
    if isinstance(names, str):
        names = [names]
    if not isinstance(names, Sequence):
        raise SignalError(f"{what} must be a sequence of names, got {names!r}")
    aliases = getattr(model, "aliases", {}) or {}
    out = []
    for n in names:
        if not isinstance(n, str):
            raise SignalError(f"{what} must contain names (str), got {n!r}")
        full = n if n in valid else aliases.get(n, None)
        if full is None and f"passenger_{n}" in valid:
            full = f"passenger_{n}"
        if full not in valid:
            raise SignalError(_unknown(n, valid, what, model))
        out.append(full)
    if len(set(out)) != len(out):
        raise SignalError(f"{what} must not repeat a signal, got {list(names)}")
    return out


def _unknown(n, valid, what, model):
    rates = {"road_vz_f": "road_z_f", "road_vz_r": "road_z_r"}
    short = n.split("vehicle_", 1)[-1]
    if short in rates:
        return (f"{what}: {n!r} is the rate of the road elevation "
                f"{rates[short]!r}, which includes it; use {rates[short]!r}")
    if what == "outputs":
        shown = [v for v in valid if not v.endswith(("_Vt", "_Vn", "_omega"))]
        return f"unknown output {n!r}; valid outputs (model outputs, states, index terms): " \
               f"{', '.join(shown)}"
    return f"unknown input {n!r} for {what}; valid inputs: {', '.join(valid)}"


# ---------------------------------------------------------------------------------------
# the plant
# ---------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, eq=False)
class ControlPlant:
    """A linear plant for control design (see the module docstring); build it with
    :func:`control_plant`.

    Attributes
    ----------
    sys : control.StateSpace
        Minimal (no zero modes), asymptotically stable, state-balanced realization with
        inputs ``disturbances + controls`` and the requested outputs, in physical units
        (deviations from the operating point). Weighted plants (:meth:`weighted`) also
        carry the filter states and the weighted outputs ``<signal>_w``.
    disturbances, controls, outputs : tuple of str
        The signal names (canonical model names, prefixed for coupled models).
    units : dict
        ``{signal: unit}`` of the inputs and outputs.
    operating_point : control.OperatingPoint
        States, inputs (zero) and values of :attr:`outputs` at the operating point of the
        nonlinear model (index terms: 0).
    basis : numpy.ndarray
        ``(n_full, n)``: the model part of the full linear state is ``basis @ z`` (plus an
        unobservable part that the reduction removed); ``n_full`` = the model's states
        plus one per acceleration input. For position inputs the full state is
        ``x - x0 - sum_k B_rate,k u_k``.
    removed : dict
        Zero modes removed: ``{'unexcited': k1, 'unobserved': k2}``.
    limits : dict
        ``{control input: ActuatorLimits}`` of the actuator behind each control.
    travel : dict
        ``{control input: travel signal name}`` (``cushion_q``, ``susp_travel_f`` ...).
    model : object
        The nonlinear model.
    weightings : dict
        ``{signal: (weighting, k, high_pass, low_pass)}`` of the filters appended by
        :meth:`weighted` (their states follow the model part of the state, in this order).
    index_weights : object
        The ``index_weights`` the plant was built with.
    """

    sys: control.StateSpace
    disturbances: tuple
    controls: tuple
    outputs: tuple
    units: Mapping
    operating_point: control.OperatingPoint
    basis: np.ndarray
    removed: Mapping
    limits: Mapping
    travel: Mapping
    model: PassengerModel | vehicle.HalfCar | CoupledModel | None = None
    weightings: Mapping = dataclasses.field(default_factory=dict)
    index_weights: object = None

    # ---- construction -------------------------------------------------------------------
    @classmethod
    def from_model(cls, model: PassengerModel | vehicle.HalfCar | CoupledModel, *,
                   disturbances: Sequence[str], controls: Sequence[str] = (),
                   outputs: Sequence[str],
                   eq: EquilibriumPoint | ArrayLike | None = None, p: ArrayLike | None = None,
                   speed: float = 0.0, index_weights: str | Mapping[str, float] | None = None,
                   require_stable: bool = True, zero_tol: float = 1e-10) -> ControlPlant:
        """Linearize ``model`` and build the plant (arguments as :func:`control_plant`)."""
        import control
        import scipy.linalg

        kind = _kind_of(model)
        table = plant_inputs(model)
        d_names = _resolve(disturbances, table, "disturbances", model)
        c_names = _resolve(controls, table, "controls", model) if controls else []
        if not d_names and not c_names:
            raise SignalError("give at least one disturbance or control input")
        both = set(d_names) & set(c_names)
        if both:
            raise SignalError(f"inputs {sorted(both)} are both disturbances and controls")
        otable = plant_outputs(model, index_weights)
        o_names = _resolve(outputs, otable, "outputs", model)
        if not o_names:
            raise SignalError("give at least one output")
        if not (isinstance(zero_tol, float) and 0.0 < zero_tol < 1.0):
            raise InputShapeError(f"zero_tol must be a float in (0, 1), got {zero_tol!r}")

        # operating point
        pv = model.validate_p(p)
        if eq is None:
            eq = model.equilibrium(pv, speed=speed) if kind != "passenger" else \
                model.equilibrium(pv)
        x0 = np.asarray(getattr(eq, "x", eq), dtype=float).ravel()
        if x0.shape != (model.nx,):
            raise InputShapeError(f"eq must be an equilibrium or a state of {model.nx} "
                                  f"entries, got shape {x0.shape}")
        u0 = np.zeros(model.nu)
        A, B, C, D = model.jacobians(x0, u0, pv)
        y0_all = np.asarray(model.outputs(x0, u0, pv)).ravel()
        nx = model.nx

        # output rows (model outputs, states, index terms)
        Cs, Ds, y0 = [], [], []
        for n in o_names:
            src, gain = otable[n]
            if src in model.output_names:
                i = model.output_names.index(src)
                Cs.append(gain * C[i])
                Ds.append(gain * D[i])
                y0.append(0.0 if src != n else y0_all[i])
            else:
                i = model.state_names.index(src)
                row = np.zeros(nx)
                row[i] = 1.0
                Cs.append(row)
                Ds.append(np.zeros(model.nu))
                y0.append(x0[i])
        Cs, Ds = np.array(Cs), np.array(Ds)

        # full realization in the requested input kinds
        names_in = d_names + c_names
        acc = [n for n in names_in if table[n][0] == "acceleration"]
        n_full = nx + len(acc)
        Af = np.zeros((n_full, n_full))
        Af[:nx, :nx] = A
        Bf = np.zeros((n_full, len(names_in)))
        Cf = np.zeros((len(o_names), n_full))
        Cf[:, :nx] = Cs
        Df = np.zeros((len(o_names), len(names_in)))
        k_acc = 0
        for col, n in enumerate(names_in):
            kind_in, z, v = table[n]
            if kind_in == "direct":
                Bf[:nx, col] = B[:, z]
                Df[:, col] = Ds[:, z]
            elif kind_in == "position":
                scale = np.abs(Cs).max(axis=1) + np.abs(Ds[:, v]) + 1.0
                bad = [o_names[i] for i in np.flatnonzero(np.abs(Ds[:, v]) > 1e-12 * scale)]
                if bad:
                    alt = (f"use the base acceleration {n[:-5] + '_acc'!r} instead"
                           if n.endswith("_disp") else "drop them")
                    raise SignalError(
                        f"input {n!r}: the outputs {', '.join(bad)} feed its rate "
                        f"{model.input_names[v]!r} through directly (a damper between the "
                        f"base and a mass), so their response to the position {n!r} is "
                        f"improper (grows like s); {alt}")
                Bf[:nx, col] = A @ B[:, v] + (B[:, z] if z is not None else 0.0)
                Df[:, col] = Cs @ B[:, v] + (Ds[:, z] if z is not None else 0.0)
            else:
                j = nx + k_acc
                Af[:nx, j] = B[:, v]
                Cf[:, j] = Ds[:, v]
                Bf[j, col] = 1.0
                k_acc += 1

        Ar, Br, Cr, T, removed = _reduce_zero_modes(Af, Bf, Cf, tol=zero_tol)
        lam = np.linalg.eigvals(Ar) if Ar.size else np.zeros(0)
        if require_stable:
            _check_stable(lam, Af, names_in, table, model)
        # diagonal balancing of the state coordinates
        if Ar.size:
            _, (s, _) = scipy.linalg.matrix_balance(Ar, permute=False, separate=True)
            Ar = Ar * s[None, :] / s[:, None]
            Br = Br / s[:, None]
            Cr = Cr * s[None, :]
            T = T * s[None, :]
        sys = control.ss(Ar, Br, Cr, Df, inputs=names_in, outputs=o_names,
                         states=[f"z_{i}" for i in range(Ar.shape[0])],
                         name=f"{model.name}_plant")
        units = _units(model, names_in, o_names, table, otable)
        limits, travel = _actuators(model, kind, c_names)
        op = control.OperatingPoint(x0, np.zeros(len(names_in)), np.array(y0))
        return cls(sys, tuple(d_names), tuple(c_names), tuple(o_names), units, op, T,
                   dict(removed), limits, travel, model, {}, index_weights)

    # ---- views ----------------------------------------------------------------------------
    @property
    def inputs(self) -> tuple[str, ...]:
        """``disturbances + controls``."""
        return self.disturbances + self.controls

    @property
    def nstates(self) -> int:
        """Order of :attr:`sys`."""
        return self.sys.nstates

    def resolve(self, name: str) -> str:
        """The plant's signal name for ``name`` (itself, or a unique name without its
        ``vehicle_``/``passenger_`` prefix).

        Raises
        ------
        SignalError
            Not a signal of the plant (lists them).
        """
        signals = self.inputs + self.outputs
        if name in signals:
            return name
        hits = [n for n in signals if n.split("_", 1)[-1] == name
                and n.startswith(("vehicle_", "passenger_"))]
        if len(hits) == 1:
            return hits[0]
        raise SignalError(f"unknown signal {name!r} of the plant; signals: "
                          f"{', '.join(signals)}")

    def poles(self) -> np.ndarray:
        """Poles of :attr:`sys` (rad/s)."""
        return np.linalg.eigvals(np.asarray(self.sys.A))

    def weighted(self, weightings: Sequence[str]
                 | Mapping[str, str | tuple[str, float] | None], *, keep: bool = True,
                 high_pass: bool = True,
                 low_pass: bool = True) -> ControlPlant:
        """This plant with ISO 2631 weighting filters on some outputs.

        Parameters
        ----------
        weightings : sequence of str or mapping
            Outputs to weight (see :func:`passenger_ocp.control.weighting.weight_outputs`).
        keep : bool, keyword-only
            Keep the unweighted outputs.
        high_pass, low_pass : bool, keyword-only
            Band-limiting sections of the filters.

        Returns
        -------
        ControlPlant
            Same inputs; outputs ``outputs (if keep) + <signal>_w ...``; states: the
            plant's, then the filters'. :attr:`basis` still maps the plant's states.
        """
        from .weighting import _items, _spec, weight_outputs, weighted_name

        wsys = weight_outputs(self.sys, weightings, keep=keep, high_pass=high_pass,
                              low_pass=low_pass, name=f"{self.sys.name}_weighted")
        items = _items(weightings)
        names = [n for n, _ in items]
        specs = dict(self.weightings)
        specs.update({n: (*_spec(n, w), bool(high_pass), bool(low_pass)) for n, w in items})
        new = tuple(weighted_name(n) for n in names)
        units = dict(self.units)
        units.update({weighted_name(n): self.units.get(n, "") for n in names})
        y0 = list(self.operating_point.outputs) if keep else []
        outs = (self.outputs if keep else ()) + new
        import control

        op = control.OperatingPoint(self.operating_point.states, self.operating_point.inputs,
                                    np.array(y0 + [0.0] * len(new)))
        sys = control.ss(wsys.A, wsys.B, wsys.C, wsys.D, inputs=list(self.inputs),
                         outputs=list(outs), states=list(wsys.state_labels),
                         name=wsys.name)
        return dataclasses.replace(self, sys=sys, outputs=outs, units=units,
                                   operating_point=op, weightings=specs)

    def default_scales(self) -> dict:
        """Scale of every signal that the actuator limits define: each control by its
        actuator's ``max_force`` (N), each actuator's travel output by its ``max_stroke``
        (m). Signals without a limit are absent."""
        out = {}
        for c, lim in self.limits.items():
            if lim.max_force is not None:
                out[c] = lim.max_force
            t = self.travel.get(c)
            if t in self.outputs and lim.max_stroke is not None:
                out[t] = lim.max_stroke
        return out

    def scaled(self, scales: Mapping[str, float] | None = None) -> control.StateSpace:
        """The plant in normalized units: ``u = S_u u_n``, ``y_n = S_y^-1 y``.

        Parameters
        ----------
        scales : mapping, optional
            ``{signal: scale}`` (the signal's unit per normalized unit, > 0), merged over
            :meth:`default_scales`; every control must end up with a scale.

        Returns
        -------
        control.StateSpace
            Same names and states, scaled inputs and outputs (signals without a scale keep
            theirs).

        Raises
        ------
        ParameterError
            A scale that is not a positive finite number (named), a name that is not a signal of
            the plant, or a control without a force limit and without a scale (named).
        """
        import control

        sc = self.default_scales()
        for k, v in dict(scales or {}).items():
            if k not in self.inputs and k not in self.outputs:
                raise ParameterError(f"cannot scale {k!r}: not a signal of the plant; signals: "
                                     f"{', '.join(self.inputs + self.outputs)}")
            sc[k] = finite_number(f"the scale of {k!r}", v, positive=True)
        for c in self.controls:
            if c not in sc:
                raise ParameterError(f"control {c!r} has no force limit (max_force None) to "
                                     f"scale by; give scales={{{c!r}: ...}}")
        su = np.array([sc.get(n, 1.0) for n in self.inputs])
        sy = np.array([sc.get(n, 1.0) for n in self.outputs])
        s = self.sys
        return control.ss(s.A, np.asarray(s.B) * su[None, :], np.asarray(s.C) / sy[:, None],
                          np.asarray(s.D) * su[None, :] / sy[:, None],
                          inputs=list(self.inputs), outputs=list(self.outputs),
                          states=list(s.state_labels), name=f"{s.name}_scaled")

    def reduce(self, order: int | None = None, *, tol: float | None = None) -> ReducedModel:
        """Balanced truncation of :attr:`sys`
        (:func:`passenger_ocp.control.reduction.balanced_truncation`)."""
        from .reduction import balanced_truncation
        return balanced_truncation(self.sys, order, tol=tol)

    def __repr__(self):
        return (f"ControlPlant({self.sys.nstates} states; disturbances={list(self.disturbances)}"
                f", controls={list(self.controls)}, outputs={list(self.outputs)})")


def _check_stable(lam, Af, names_in, table, model):
    if lam.size == 0:
        return
    scale = max(np.max(np.abs(np.linalg.eigvals(Af))), 1.0)
    zero = np.abs(lam) < 1e-9 * scale
    if np.any(zero):
        rate = [n for n in names_in if table[n][0] in ("acceleration",) or (
            table[n][0] == "direct" and n.endswith(("_vel",)))]
        hint = ", ".join(f"{n!r} -> {n.rsplit('_', 1)[0]}_disp" for n in rate
                         if n.rsplit("_", 1)[0] in _BASE)
        raise SignalError(
            f"not a stable minimal plant: {int(zero.sum())} pole(s) at s = 0 remain "
            f"(integrators that the inputs {', '.join(map(repr, rate)) or names_in} excite "
            f"and the outputs see; e.g. a constant base pitch rate tilts the passenger "
            f"without bound). Use displacement inputs" + (f" ({hint})" if hint else "")
            + ", or pass require_stable=False")
    if np.any(lam.real >= 0):
        bad = lam[lam.real >= 0]
        raise ParameterError(
            f"the linearized {model.name} is unstable at this operating point (poles "
            f"{', '.join(f'{z:.4g}' for z in bad[:6])} rad/s), e.g. a passive trunk without "
            f"a backrest; pass require_stable=False to get the plant anyway")


def _units(model, names_in, o_names, table, otable):
    mu = dict(getattr(model, "units", {}) or {})
    out = {}
    for n in names_in:
        kind, z, v = table[n]
        if kind == "position":
            base = model.input_names[z] if z is not None else model.input_names[v]
            u = mu.get(base, "")
            out[n] = u if z is not None else u.replace("/s", "")
        elif kind == "acceleration":
            out[n] = mu.get(model.input_names[v], "") + "^2"
        else:
            out[n] = mu.get(model.input_names[z], "")
    for n in o_names:
        src, gain = otable[n]
        out[n] = "J^0.5" if src != n else mu.get(src, "")
    return out


def _actuators(model, kind, c_names):
    limits, travel = {}, {}
    for c in c_names:
        if kind == "coupled":
            sub, pre = (model.passenger, "passenger_") if c.startswith("passenger_") else \
                (model.car, "vehicle_")
            short = c[len(pre):]
        else:
            sub, pre, short = model, "", c
        acts = getattr(sub, "actuators", None)
        for a in (acts.names if acts else ()):
            if short == f"{a}_force":
                limits[c] = acts.limits[a]
                travel[c] = pre + ("cushion_q" if a == "seat" else f"susp_travel_{a[0]}")
    return limits, travel


def control_plant(model: PassengerModel | vehicle.HalfCar | CoupledModel, *,
                  disturbances: Sequence[str], controls: Sequence[str] = (),
                  outputs: Sequence[str],
                  eq: EquilibriumPoint | ArrayLike | None = None, p: ArrayLike | None = None,
                  speed: float = 0.0, index_weights: str | Mapping[str, float] | None = None,
                  require_stable: bool = True, zero_tol: float = 1e-10) -> ControlPlant:
    """A minimal, stable, well-scaled linear plant for control design.

    Parameters
    ----------
    model : PassengerModel, vehicle.HalfCar or CoupledModel
        The nonlinear model (with actuators for controls).
    disturbances : sequence of str, keyword-only
        Disturbance inputs: ``heave_disp``, ``cruise_disp``, ``pitch_disp`` (passenger,
        m, m, rad); ``road_z_f``, ``road_z_r`` (half-car and coupled, m, road elevation
        under each tyre, rate included). Other kinds see the module docstring.
    controls : sequence of str, keyword-only
        Control inputs, typically actuator forces (``seat_force``, ``front_force``,
        ``rear_force``, N; coupled: prefixed or unique short names).
    outputs : sequence of str, keyword-only
        Performance (and measured) outputs: model outputs, states, index terms.
    eq : equilibrium or array_like, optional, keyword-only
        Operating point (default the model's static equilibrium).
    p : array_like, optional, keyword-only
        Parameter vector (default the model's).
    speed : float, keyword-only
        Forward speed of the operating point (m/s; half-car and coupled models; the
        linear dynamics do not depend on it without a built-in road).
    index_weights : optional, keyword-only
        Weights of the index terms (:func:`passenger_ocp.comfort.index.comfort_weights`).
    require_stable : bool, keyword-only
        Raise unless the plant is asymptotically stable (default True).
    zero_tol : float, keyword-only
        Relative rank threshold of the zero-mode removal (:mod:`passenger_ocp.linear`).

    Returns
    -------
    ControlPlant

    Raises
    ------
    SignalError
        Unknown or repeated signal names (the message lists the valid ones), a road rate
        asked for instead of the elevation, outputs whose response to a position input is
        improper, or inputs that leave poles at s = 0 (non-minimal request; the message
        names the displacement inputs to use instead).
    ParameterError
        The linearization is unstable (``require_stable=True``).

    Examples
    --------
    >>> from passenger_ocp import PassengerModel                              # doctest: +SKIP
    >>> plant = control_plant(PassengerModel(actuators=("seat",)),            # doctest: +SKIP
    ...                       disturbances=["heave_disp"], controls=["seat_force"],
    ...                       outputs=["seat_acc_z", "L4L5_axial_force", "cushion_q"])
    >>> plant.nstates, control.dcgain(plant.sys).shape                        # doctest: +SKIP
    (50, (3, 2))
    """
    return ControlPlant.from_model(model, disturbances=disturbances, controls=controls,
                                   outputs=outputs, eq=eq, p=p, speed=speed,
                                   index_weights=index_weights, require_stable=require_stable,
                                   zero_tol=zero_tol)
