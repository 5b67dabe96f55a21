"""Internal-displacement comfort index of the passenger (paper, Sections 1 and 5).

The paper proposes that "the most comfortable ride would be that which has induced the
least amount of displacement deviation within the passenger body's internal
biomechanics". This module makes that a number:

.. math::

    I = \\frac{1}{t_1 - t_0} \\int_{t_0}^{t_1} \\sum_{j \\in J} \\sum_{d \\in D}
        w_{jd} \\, (q_{jd}(t) - q_{jd}^{eq})^2 \\, dt

where :math:`q_{jd}` is the relative displacement of joint ``j`` in direction ``d``
(the model outputs ``<joint>_axial``, ``<joint>_shear`` in m, ``<joint>_rotary`` in rad)
and :math:`q_{jd}^{eq}` its value at the static equilibrium (the gravity preload).

Weights
-------
By default ``w_jd = k_jd / 2`` with the joint's stiffness ``k_jd`` (N/m, N m/rad) taken
from the model's *nominal* parameter vector ``model.p``. Each term is then the elastic
energy of the deviation, ``0.5 k (q - q_eq)^2`` (J), so translational and rotary terms
are commensurable and the index is the time-averaged elastic energy of the deviation
from static equilibrium (J). It is *not* the change of the joint's elastic energy
(``0.5 k (q^2 - q_eq^2)`` has a term linear in the deviation that averages out only for
symmetric motion). The weights do not follow a design that changes a joint stiffness:
an index must measure every design with the same ruler.

``weights='unit'`` gives ``w = 1`` (m^2 and rad^2 then add: use with one direction), and a
mapping ``{'L4L5_shear': 2e4, ...}`` overrides the weight of the named terms (the others
keep the stiffness weight).

Which joints count as internal
------------------------------
Default :data:`INTERNAL_JOINTS` = the seven spinal joints ``L5S1 .. neck`` (the
intervertebral discs, T-L1 and the neck). ``seat_pelvis`` is *not* included: it is the
buttock-cushion interface (the soft tissue between the ischial tuberosities and the seat
mass), whose deformation is set by the seat itself rather than by motion inside the
body; including it would let a seat design trade spinal motion for tissue compression.
It can be added explicitly (``joints=names.JOINTS``) and is always reported by
:func:`comfort_index` with ``joints=names.JOINTS``.

Numerics
--------
:func:`comfort_index` integrates with the trapezoidal rule on the result's samples over
a window (default the whole record). :func:`comfort_integrand` returns the integrand as a
CasADi function of the state, for optimal-control transcriptions that integrate it with
their own quadrature (:mod:`passenger_ocp.ocp`); both use the same terms and weights.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputShapeError, ParameterError, SignalError
from ..names import DIRECTIONS, JOINTS

if TYPE_CHECKING:
    from ridecore.response import TimeResponse

    from ..model import Equilibrium, PassengerModel

__all__ = [
    "INTERNAL_JOINTS",
    "INDEX_DIRECTIONS",
    "ComfortIndex",
    "ComfortIntegrand",
    "comfort_terms",
    "comfort_weights",
    "comfort_reference",
    "comfort_index",
    "comfort_integrand",
]

#: Joints counted as internal by default: the seven spinal joints (not seat_pelvis).
INTERNAL_JOINTS = tuple(j for j in JOINTS if j != "seat_pelvis")

#: Directions counted by default.
INDEX_DIRECTIONS = tuple(DIRECTIONS)

_K_NAME = {d: d for d in DIRECTIONS}  # k_<direction>_<joint>


def _term_name(joint, direction):
    return f"{joint}_{direction}"


def comfort_terms(joints: str | Sequence[str] | None = None,
                  directions: str | Sequence[str] | None = None) -> tuple[tuple[str, str], ...]:
    """The ``(joint, direction)`` pairs of the index, validated.

    Parameters
    ----------
    joints : str or sequence of str, optional
        Joints (default :data:`INTERNAL_JOINTS`); any of :data:`passenger_ocp.names.JOINTS`.
    directions : str or sequence of str, optional
        Directions (default all three: axial, shear, rotary).

    Returns
    -------
    tuple of (str, str)

    Raises
    ------
    SignalError
        Unknown joint or direction (the message lists the valid names), or an empty or
        repeated selection.
    """
    joints = INTERNAL_JOINTS if joints is None else _as_names(joints, "joints")
    directions = INDEX_DIRECTIONS if directions is None else _as_names(directions, "directions")
    for j in joints:
        if j not in JOINTS:
            raise SignalError(f"unknown joint {j!r}; valid joints: {', '.join(JOINTS)}")
    for d in directions:
        if d not in DIRECTIONS:
            raise SignalError(f"unknown direction {d!r}; valid directions: "
                              f"{', '.join(DIRECTIONS)}")
    for what, sel in (("joints", joints), ("directions", directions)):
        if len(sel) == 0:
            raise SignalError(f"{what} must not be empty")
        if len(set(sel)) != len(sel):
            raise SignalError(f"{what} must not repeat names, got {list(sel)}")
    return tuple((j, d) for j in joints for d in directions)


def _as_names(sel, what):
    if isinstance(sel, str):
        return (sel,)
    try:
        out = tuple(sel)
    except TypeError:
        raise SignalError(f"{what} must be a sequence of names, got {sel!r}") from None
    for s in out:
        if not isinstance(s, str):
            raise SignalError(f"{what} must contain names (str), got {s!r}")
    return out


def comfort_weights(model: PassengerModel, *, joints: str | Sequence[str] | None = None,
                    directions: str | Sequence[str] | None = None,
                    weights: str | Mapping[str, float] | None = None) -> dict[str, float]:
    """Weight of every term of the index.

    Parameters
    ----------
    model : PassengerModel
        Supplies the nominal stiffness ``model.p`` (``k_<direction>_<joint>``).
    joints, directions : str or sequence of str, optional
        See :func:`comfort_terms`.
    weights : None, 'stiffness', 'unit' or mapping, optional
        ``None``/``'stiffness'``: ``k/2`` (J/m^2, J/rad^2). ``'unit'``: 1. A mapping
        ``{'<joint>_<direction>': w}`` sets the named terms (finite, >= 0); the other
        terms keep ``k/2``.

    Returns
    -------
    dict
        ``{'<joint>_<direction>': weight}`` in the order of :func:`comfort_terms`.

    Raises
    ------
    ParameterError
        A weight that is negative or not finite, or a mapping key that is not a selected
        term (the message lists the selected terms).
    """
    terms = comfort_terms(joints, directions)
    names = [_term_name(j, d) for j, d in terms]
    pidx = {n: i for i, n in enumerate(model.p_names)}
    stiff = {_term_name(j, d): 0.5 * float(model.p[pidx[f"k_{_K_NAME[d]}_{j}"]])
             for j, d in terms}
    if weights is None or (isinstance(weights, str) and weights == "stiffness"):
        return dict(stiff)
    if isinstance(weights, str):
        if weights == "unit":
            return {n: 1.0 for n in names}
        raise ParameterError(f"weights must be None, 'stiffness', 'unit' or a mapping, "
                             f"got {weights!r}")
    if not isinstance(weights, Mapping):
        raise ParameterError(f"weights must be None, 'stiffness', 'unit' or a mapping, "
                             f"got {type(weights).__name__}")
    out = dict(stiff)
    for key, w in weights.items():
        if key not in out:
            raise ParameterError(f"weight for {key!r} is not a term of the index; selected "
                                 f"terms: {', '.join(names)}")
        try:
            wv = float(w)
        except (TypeError, ValueError):
            raise ParameterError(f"weight {key!r} must be a number, got {w!r}") from None
        if not math.isfinite(wv) or wv < 0.0:
            raise ParameterError(f"weight {key!r} must be finite and >= 0, got {w!r}")
        out[key] = wv
    return out


def comfort_reference(model: PassengerModel, eq: Equilibrium | ArrayLike | None = None, *,
                      p: ArrayLike | None = None, joints: str | Sequence[str] | None = None,
                      directions: str | Sequence[str] | None = None) -> dict[str, float]:
    """Static-equilibrium values ``q_jd^eq`` of the selected terms (m, rad).

    Parameters
    ----------
    model : PassengerModel
    eq : Equilibrium or array_like (83,), optional
        The equilibrium (default ``model.equilibrium(p=p)``).
    p : array_like, optional
        Parameter vector of the design (default ``model.p``); used for the default
        equilibrium and the output function.
    joints, directions : str or sequence of str, optional, keyword-only
        See :func:`comfort_terms`.

    Returns
    -------
    dict
        ``{'<joint>_<direction>': value}``.
    """
    terms = comfort_terms(joints, directions)
    pv = model.p if p is None else np.asarray(p, dtype=float).ravel()
    if eq is None:
        x_eq = model.equilibrium(p=pv).x
    else:
        x_eq = np.asarray(getattr(eq, "x", eq), dtype=float).ravel()
    if x_eq.shape != (model.nx,):
        raise InputShapeError(f"eq must be an Equilibrium or a state of {model.nx} entries, "
                              f"got shape {x_eq.shape}")
    y = model.evaluate_outputs(x_eq, np.zeros(model.nu), pv)
    return {_term_name(j, d): float(y[_term_name(j, d)]) for j, d in terms}


@dataclasses.dataclass(frozen=True)
class ComfortIndex:
    """Value of the internal-displacement index and its breakdown.

    Attributes
    ----------
    total : float
        The index (J with stiffness weights; otherwise weight units x m^2 or rad^2).
    terms : dict
        ``{'<joint>_<direction>': value}``, summing to ``total``.
    per_joint : dict
        ``{joint: value}`` (sum over the directions).
    per_direction : dict
        ``{direction: value}`` (sum over the joints).
    weights : dict
        The weight of every term.
    reference : dict
        The equilibrium value ``q_eq`` of every term (m, rad).
    window : tuple of float
        ``(t0, t1)`` averaged over (s).
    units : str
        ``'J'`` for stiffness weights, else ``'weighted m^2/rad^2'``.
    """

    total: float
    terms: dict
    per_joint: dict
    per_direction: dict
    weights: dict
    reference: dict
    window: tuple
    units: str

    def table(self) -> str:
        """A multi-line text table: one row per joint, one column per direction."""
        joints = list(self.per_joint)
        dirs = list(self.per_direction)
        w = max(len(j) for j in joints + ["joint"])
        head = f"{'joint':<{w}s} " + " ".join(f"{d:>12s}" for d in dirs) + f" {'total':>12s}"
        lines = [head]
        for j in joints:
            vals = [self.terms.get(_term_name(j, d), 0.0) for d in dirs]
            lines.append(f"{j:<{w}s} " + " ".join(f"{v:12.4e}" for v in vals)
                         + f" {self.per_joint[j]:12.4e}")
        lines.append(f"{'total':<{w}s} " + " ".join(f"{self.per_direction[d]:12.4e}"
                                                   for d in dirs) + f" {self.total:12.4e}")
        return "\n".join(lines) + f"\n[{self.units}, mean over t = {self.window[0]:g}.." \
                                  f"{self.window[1]:g} s]"

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON-able ``dict`` of every field."""
        return {"total": self.total, "terms": dict(self.terms), "per_joint": dict(self.per_joint),
                "per_direction": dict(self.per_direction), "weights": dict(self.weights),
                "reference": dict(self.reference), "window": list(self.window),
                "units": self.units}


def _result_time(result):
    t = getattr(result, "t", None)
    if t is None:
        try:
            t = result["t"]
        except (KeyError, TypeError, SignalError):
            raise InputShapeError("result must have a time vector (.t or ['t'])") from None
    t = np.asarray(t, dtype=float).ravel()
    if t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise InputShapeError("the result's time vector must be finite and strictly increasing "
                              f"with at least 2 samples, got {t.size}")
    return t


def comfort_index(result: TimeResponse | Mapping[str, ArrayLike], model: PassengerModel, *,
                  eq: Equilibrium | ArrayLike | None = None, p: ArrayLike | None = None,
                  joints: str | Sequence[str] | None = None,
                  directions: str | Sequence[str] | None = None,
                  weights: str | Mapping[str, float] | None = None,
                  window: tuple[float, float] | None = None) -> ComfortIndex:
    """Internal-displacement index of a simulation result.

    Parameters
    ----------
    result : ridecore.TimeResponse or mapping-like
        Anything with a time vector (``.t`` or ``['t']``, s) and the signals
        ``'<joint>_<direction>'`` by name (m, rad), e.g. the result of
        :meth:`PassengerModel.simulate` or of the coupled model.
    model : PassengerModel
        The model (nominal stiffness for the weights, outputs for the reference).
    eq : Equilibrium or array_like (83,), optional
        Static equilibrium whose displacements are the reference (default
        ``model.equilibrium(p=p)``). Pass the equilibrium of the design that was simulated.
    p : array_like, optional
        Parameter vector of the simulated design (for the default ``eq``).
    joints, directions : str or sequence of str, optional
        Terms (default :data:`INTERNAL_JOINTS` x all directions).
    weights : None, 'stiffness', 'unit' or mapping, optional
        See :func:`comfort_weights`.
    window : (float, float), optional
        Averaging window ``(t0, t1)`` in s (default the whole record); the trapezoidal
        rule is applied to the samples inside, with the ends interpolated.

    Returns
    -------
    ComfortIndex

    Raises
    ------
    SignalError
        Unknown joints/directions, or a result without the needed signals.
    InputShapeError
        A bad time vector or window.
    """
    t = _result_time(result)
    w = comfort_weights(model, joints=joints, directions=directions, weights=weights)
    ref = comfort_reference(model, eq, p=p, joints=joints, directions=directions)
    t0, t1 = (float(t[0]), float(t[-1])) if window is None else map(float, window)
    if not (math.isfinite(t0) and math.isfinite(t1) and t[0] <= t0 < t1 <= t[-1]):
        raise InputShapeError(f"window must satisfy t[0] <= t0 < t1 <= t[-1] = "
                              f"[{t[0]:g}, {t[-1]:g}] s, got ({t0}, {t1})")
    inside = (t > t0) & (t < t1)
    tw = np.concatenate([[t0], t[inside], [t1]])
    terms = {}
    for name, wt in w.items():
        try:
            s = np.asarray(result[name], dtype=float).ravel()
        except (KeyError, SignalError):
            raise SignalError(f"the result has no signal {name!r} (a joint relative "
                              "displacement)") from None
        if s.shape != t.shape:
            raise InputShapeError(f"signal {name!r} has {s.size} samples, the time vector "
                                  f"{t.size}")
        sw = np.interp(tw, t, s) if window is not None else s
        dev2 = (sw - ref[name]) ** 2
        terms[name] = wt * float(np.trapezoid(dev2, tw if window is not None else t)) / (t1 - t0)
    joints_sel = list(dict.fromkeys(n.rsplit("_", 1)[0] for n in w))
    dirs_sel = list(dict.fromkeys(n.rsplit("_", 1)[1] for n in w))
    per_joint = {j: sum(terms[_term_name(j, d)] for d in dirs_sel) for j in joints_sel}
    per_dir = {d: sum(terms[_term_name(j, d)] for j in joints_sel) for d in dirs_sel}
    stiff = weights is None or weights == "stiffness"
    return ComfortIndex(total=float(sum(terms.values())), terms=terms, per_joint=per_joint,
                        per_direction=per_dir, weights=w, reference=ref, window=(t0, t1),
                        units="J" if stiff else "weighted m^2/rad^2")


@dataclasses.dataclass(frozen=True)
class ComfortIntegrand:
    """The index's integrand as a CasADi function (see :func:`comfort_integrand`).

    Attributes
    ----------
    function : casadi.Function
        ``comfort_integrand(x[nx], u[nu], p[np], q_eq[nt]) -> (L, terms[nt])``: the
        instantaneous weighted squared deviation ``L`` (J with stiffness weights) and its
        terms; ``q_eq`` are the equilibrium values in the order of :attr:`names`.
    reference : casadi.Function
        ``comfort_reference(x_eq[nx], p[np]) -> q_eq[nt]``: the equilibrium values of the
        terms from an equilibrium state (symbolic or numeric).
    names : tuple of str
        ``'<joint>_<direction>'`` of every term.
    weights : tuple of float
        Weight of every term.
    """

    function: ca.Function
    reference: ca.Function
    names: tuple
    weights: tuple


def comfort_integrand(model: PassengerModel, *, joints: str | Sequence[str] | None = None,
                      directions: str | Sequence[str] | None = None,
                      weights: str | Mapping[str, float] | None = None,
                      smooth: bool = True) -> ComfortIntegrand:
    """The integrand of the index as CasADi functions, for optimal control.

    The index over a horizon ``T`` is ``(1/T) * integral of L dt`` with
    ``L = sum_k w_k (y_k(x) - q_eq_k)^2``; a transcription integrates ``L`` with its own
    quadrature. The displacement outputs are read from ``model.outputs_smooth``
    (``smooth=True``) or ``model.outputs``; for the joints they are the states
    ``<joint>_q_<direction>`` themselves.

    Parameters
    ----------
    model : PassengerModel
    joints, directions, weights
        See :func:`comfort_index`.
    smooth : bool, optional, keyword-only
        Use the smooth output function (default True).

    Returns
    -------
    ComfortIntegrand
    """
    if not isinstance(smooth, bool):
        raise InputShapeError(f"smooth must be True or False, got {smooth!r}")
    w = comfort_weights(model, joints=joints, directions=directions, weights=weights)
    names = tuple(w)
    idx = [model.output_index(n) for n in names]
    x = ca.SX.sym("x", model.nx)
    u = ca.SX.sym("u", model.nu)
    p = ca.SX.sym("p", model.np)
    q_eq = ca.SX.sym("q_eq", len(names))
    outf = model.outputs_smooth if smooth else model.outputs
    y = outf(x, u, p)
    ysel = ca.vertcat(*[y[i] for i in idx])
    wv = ca.DM(list(w.values()))
    terms = wv * (ysel - q_eq) ** 2
    f = ca.Function("comfort_integrand", [x, u, p, q_eq], [ca.sum1(terms), terms],
                    ["x", "u", "p", "q_eq"], ["L", "terms"])
    y0 = outf(x, ca.DM.zeros(model.nu), p)
    ref = ca.Function("comfort_reference", [x, p], [ca.vertcat(*[y0[i] for i in idx])],
                      ["x_eq", "p"], ["q_eq"])
    return ComfortIntegrand(function=f, reference=ref, names=names,
                            weights=tuple(float(v) for v in w.values()))
