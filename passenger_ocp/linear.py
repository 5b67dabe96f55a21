"""Linearization of the passenger model at its static equilibrium.

:func:`linearize` differentiates the CasADi dynamics and outputs exactly (``ca.jacobian``,
no finite differences) at the static equilibrium and returns a :class:`control.StateSpace`
whose states, inputs and outputs carry the model's names (``_`` separators only, as
python-control requires), in deviations from the operating point (python-control's
convention). ``return_info=True`` also returns a :class:`LinearizationInfo`: the operating
point as python-control's own ``control.OperatingPoint``, the reduction basis and the
active set.

Inputs can be the seat-base velocities (the model's own inputs), displacements or
accelerations, channel by channel:

=============  ==================  ==========================================================
kind           names               realization
=============  ==================  ==========================================================
velocity       ``heave_vel``,      ``(A, B, C, D)`` of the model (m/s, m/s, rad/s)
               ``cruise_vel``,
               ``pitch_vel``
displacement   ``heave_disp``,     ``G_disp(s) = s G_vel(s)`` (m, m, rad), realized with the
               ``cruise_disp``,    state ``x~ = (x - x0) - B u_disp``: ``(A, A B, C, C B)``;
               ``pitch_disp``      proper only if ``D = 0`` for the chosen outputs
acceleration   ``heave_acc``,      ``G_acc(s) = G_vel(s) / s`` (m/s^2, m/s^2, rad/s^2): the
               ``cruise_acc``,     base velocity is appended as a state
               ``pitch_acc``       (``base_heave_vel`` ...)
=============  ==================  ==========================================================

``minimal=True`` removes, exactly and with orthogonal bases, the zero-eigenvalue modes that
no selected input excites or no selected output sees (a staircase at ``s = 0`` using the
PBH test; see :func:`linearize` and ``docs/linear.md``). Only zero modes are removed: the
50 oscillatory, damped modes (25 degrees of freedom) are kept as they are.

The functions here work on a :class:`passenger_ocp.PassengerModel`; the model delegates
``PassengerModel.linearize(...)`` to :func:`linearize`.
"""

from __future__ import annotations

import dataclasses
import math
import os
import weakref
from collections.abc import Collection, Mapping, Sequence
from typing import TYPE_CHECKING, Literal, overload

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .errors import EquilibriumError, InputShapeError, SignalError, SolverError
from .names import BACKREST_CONTACTS, CONTACTS, MUSCLES, output_names, state_names

if TYPE_CHECKING:
    import control

    from .model import Equilibrium, PassengerModel

__all__ = [
    "linearize",
    "LinearizationInfo",
    "save_mat",
    "INPUT_KINDS",
    "BASE_CHANNELS",
    "LINEAR_INPUT_NAMES",
    "LINEAR_INPUT_UNITS",
    "RESIDUAL_TOL",
    "one_sided_states",
]

#: The three seat-base motion channels, in the order of the model's inputs.
BASE_CHANNELS = ("heave", "cruise", "pitch")

#: Input kinds and the suffix of their signal names.
INPUT_KINDS = {"velocity": "vel", "displacement": "disp", "acceleration": "acc"}

#: Every input name :func:`linearize` accepts (``{channel}_{suffix}``).
LINEAR_INPUT_NAMES = tuple(f"{c}_{s}" for s in INPUT_KINDS.values() for c in BASE_CHANNELS)

#: Units of every linear input.
LINEAR_INPUT_UNITS = {
    "heave_vel": "m/s", "cruise_vel": "m/s", "pitch_vel": "rad/s",
    "heave_disp": "m", "cruise_disp": "m", "pitch_disp": "rad",
    "heave_acc": "m/s^2", "cruise_acc": "m/s^2", "pitch_acc": "rad/s^2",
}

#: Largest accepted equilibrium residual ``max |xdot|`` (mixed units).
RESIDUAL_TOL = 1e-8

_SIDX = {n: i for i, n in enumerate(state_names)}
_OIDX = {n: i for i, n in enumerate(output_names)}
_ONE_SIDED = CONTACTS + MUSCLES
_Q_STATE = {"cushion": "cushion_q", **{c: f"{c}_q" for c in BACKREST_CONTACTS},
            **{m: f"{m}_q" for m in MUSCLES}}
_JAC_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def one_sided_states() -> dict[str, str]:
    """Map every one-sided element (contact or muscle) to its deformation state name.

    Returns
    -------
    dict
        ``{element: state name}``, e.g. ``{'backrest_lumbar': 'backrest_lumbar_q', ...}``.
    """
    return dict(_Q_STATE)


@dataclasses.dataclass(frozen=True)
class LinearizationInfo:
    """The point a linear model was taken at, and how its states relate to the model's
    (returned by :func:`linearize` with ``return_info=True``).

    Attributes
    ----------
    operating_point : control.OperatingPoint
        python-control's operating point: ``states`` = the equilibrium state of the
        nonlinear model (its ``state_names``), ``inputs`` = the input there in the
        linear model's input kinds (all zero: the seat base is at rest), ``outputs`` =
        the selected outputs there. The linear model gives deviations:
        ``y = operating_point.outputs + y_lin``.
    input_names, output_names : tuple of str
        Names of the linear model's inputs and outputs.
    full_state_names : tuple of str
        Names of the full (unreduced) linear state ``xi``: the 83 model states, then one
        ``base_{channel}_vel`` state per acceleration input. For displacement inputs the
        model-state part of ``xi`` is ``x~ = (x - x0) - B u_disp`` (only the 37 states
        that the base velocity drives directly differ from ``x - x0``).
    basis : numpy.ndarray, shape (n_full, n)
        Orthonormal columns: the linear state ``z`` relates to the full one by
        ``z = basis.T @ xi`` and ``xi = basis @ z`` (+ an unobservable part removed by
        the reduction). The identity for ``minimal=False``.
    removed : dict
        ``{'unexcited': k1, 'unobserved': k2}``: zero modes removed by ``minimal=True``.
    active : dict
        ``{element: bool}``: whether each one-sided element (contacts, muscles) is
        linearized as engaged.
    residual : float
        ``max |xdot|`` of the nonlinear model at ``x0`` with zero input.
    equilibrium : object
        The :class:`passenger_ocp.model.Equilibrium` used, or ``None`` if a bare state
        was given.
    """

    operating_point: control.OperatingPoint
    input_names: tuple
    output_names: tuple
    full_state_names: tuple
    basis: np.ndarray
    removed: Mapping
    active: Mapping
    residual: float
    equilibrium: object = None

    @property
    def x0(self) -> np.ndarray:
        """The operating state (``operating_point.states``)."""
        return self.operating_point.states

    @property
    def y0(self) -> np.ndarray:
        """The selected outputs at the operating point (``operating_point.outputs``)."""
        return self.operating_point.outputs


# ----------------------------------------------------------------------------------
# Jacobians
# ----------------------------------------------------------------------------------
def _jacobian_function(model):
    """One CasADi function giving xdot, y and the four exact Jacobians (cached per model)."""
    fun = _JAC_CACHE.get(model)
    if fun is None:
        x, u, p = model._sym
        f = model.dynamics(x, u, p)
        y = model.outputs(x, u, p)
        fun = ca.Function("passenger_linearization", [x, u, p],
                          [f, y, ca.jacobian(f, x), ca.jacobian(f, u),
                           ca.jacobian(y, x), ca.jacobian(y, u)],
                          ["x", "u", "p"], ["f", "y", "A", "B", "C", "D"])
        _JAC_CACHE[model] = fun
    return fun


# ----------------------------------------------------------------------------------
# argument parsing
# ----------------------------------------------------------------------------------
def _parse_inputs(inputs, extra=()):
    """Return the list of (name, channel index, suffix) for ``inputs``; ``extra`` are the
    model's inputs after the three base channels (actuator forces), taken as they are
    (suffix ``'direct'``, channel = their index in the model's input vector)."""
    extra = tuple(extra)
    valid = LINEAR_INPUT_NAMES + extra
    if isinstance(inputs, str):
        if inputs in INPUT_KINDS:
            suffix = INPUT_KINDS[inputs]
            return [(f"{c}_{suffix}", i, suffix) for i, c in enumerate(BASE_CHANNELS)]
        inputs = [inputs]
    if not isinstance(inputs, Sequence) or len(inputs) == 0:
        raise SignalError(f"inputs must be one of {', '.join(map(repr, INPUT_KINDS))} or a "
                          f"non-empty sequence of input names; valid input names: "
                          f"{', '.join(valid)}")
    out = []
    for name in inputs:
        if not isinstance(name, str) or name not in valid:
            raise SignalError(f"unknown input {name!r}; valid inputs: "
                              f"{', '.join(valid)} (or one of the kinds "
                              f"{', '.join(map(repr, INPUT_KINDS))})")
        if name in extra:
            out.append((name, len(BASE_CHANNELS) + extra.index(name), "direct"))
            continue
        channel, suffix = name.split("_")
        out.append((name, BASE_CHANNELS.index(channel), suffix))
    names = [n for n, _, _ in out]
    if len(set(names)) != len(names):
        raise SignalError(f"inputs must not repeat a name, got {names}")
    return out


def _parse_outputs(outputs, names=output_names):
    oidx = {n: i for i, n in enumerate(names)}
    if outputs is None:
        return list(range(len(names)))
    if isinstance(outputs, str):
        outputs = [outputs]
    if not isinstance(outputs, Sequence) or len(outputs) == 0:
        raise SignalError("outputs must be None or a non-empty sequence of output names; "
                          f"valid outputs: {', '.join(names)}")
    idx = []
    for name in outputs:
        if not isinstance(name, str) or name not in oidx:
            raise SignalError(f"unknown output {name!r}; valid outputs: "
                              f"{', '.join(names)}")
        idx.append(oidx[name])
    if len(set(idx)) != len(idx):
        raise SignalError(f"outputs must not repeat a name, got {list(outputs)}")
    return idx


def _operating_state(model, eq):
    if eq is None:
        eq = model.equilibrium()
    if hasattr(eq, "x"):
        x0 = np.array(eq.x, dtype=float).ravel()
        equilibrium = eq
    else:
        x0 = np.array(eq, dtype=float).ravel()
        equilibrium = None
    if x0.shape != (model.nx,) or not np.all(np.isfinite(x0)):
        raise InputShapeError(f"eq must be an Equilibrium or a finite state of {model.nx} "
                              f"entries, got shape {x0.shape}")
    return x0, equilibrium


def _engaged_point(model, x0, engaged, p, jac):
    """State at which to differentiate, and the active set, given ``engaged``."""
    _, y = jac(x0, np.zeros(model.nu), p)[:2]
    y = np.asarray(y).ravel()
    active = {n: bool(y[_OIDX[f"{n}_force"]] > 0.0) for n in _ONE_SIDED}
    xlin = x0.copy()
    if engaged is None:
        return xlin, active
    if isinstance(engaged, str):
        engaged = [engaged]
    if not isinstance(engaged, (Sequence, set, frozenset)):
        raise SignalError("engaged must be None or a collection of one-sided element names; "
                          f"valid names: {', '.join(_ONE_SIDED)}")
    for name in engaged:
        if name not in _Q_STATE:
            raise SignalError(f"unknown one-sided element {name!r}; valid names: "
                              f"{', '.join(_ONE_SIDED)}")
        if active[name]:
            continue
        q = x0[_SIDX[_Q_STATE[name]]]
        if q != 0.0:
            raise SignalError(f"{name!r} is not at its kink at the operating point (deformation "
                              f"{q:.3e} m, force 0): only an element exactly at zero "
                              "deformation can be linearized as engaged")
        # A deformation of 1e-200 m selects the engaged branch of the exact one-sided law
        # (force k q + b qdot > 0) without moving the operating point measurably.
        xlin[_SIDX[_Q_STATE[name]]] = 1e-200
        active[name] = True
    return xlin, active


# ----------------------------------------------------------------------------------
# zero-mode staircase
# ----------------------------------------------------------------------------------
def _rank(s, tol, what):
    """Numerical rank of singular values ``s`` (descending) with a clear-gap check."""
    if s.size == 0 or s[0] == 0.0:
        return 0
    rel = s / s[0]
    r = int(np.sum(rel > tol))
    # demand a clean gap around the threshold: exact zeros sit at ~1e-16, the smallest
    # genuine singular value of this model at ~1e-7 relative
    if np.any((rel > tol * 1e-3) & (rel < tol * 1e3)):
        raise SolverError(f"ambiguous numerical rank while removing the zero modes ({what}): "
                          f"relative singular values {rel[max(r - 2, 0):r + 2]} lie near the "
                          f"threshold {tol:g}", status="ambiguous_rank")
    return r


def _col_unit(M):
    n = np.linalg.norm(M, axis=0)
    n[n == 0] = 1.0
    return M / n


def _reduce_zero_modes(A, B, C, *, tol):
    """Remove the zero-eigenvalue modes that are uncontrollable or unobservable.

    Alternates two exact, orthogonal deflations until neither applies:

    * uncontrollable at s = 0 (PBH: ``w^T [A, B] = 0``): restrict to the A-invariant
      subspace ``range([A, B])``, which contains every trajectory from rest;
    * unobservable at s = 0 (PBH: ``[A; C] v = 0``): quotient out ``null([A; C])``.

    Both steps leave the transfer function unchanged and remove eigenvalues at 0 only.
    Iterating handles Jordan chains (a pitch-acceleration input integrated twice).
    """
    T = np.eye(A.shape[0])
    removed = {"unexcited": 0, "unobserved": 0}
    kind, quiet = "unexcited", 0
    while quiet < 2 and A.shape[0] > 0:
        if kind == "unexcited":
            M = _col_unit(np.hstack([A, B]))         # column scaling keeps the left null space
        else:
            M = _col_unit(np.vstack([A, C]).T).T     # row scaling keeps the null space
        s = np.linalg.svd(M, compute_uv=False)
        r = _rank(s, tol, "controllability" if kind == "unexcited" else "observability")
        n = A.shape[0]
        if r < n:
            U, _, Vt = np.linalg.svd(M, full_matrices=True)
            Q = U[:, :r] if kind == "unexcited" else Vt[:r].T
            removed[kind] += n - r
            A, B, C, T = Q.T @ A @ Q, Q.T @ B, C @ Q, T @ Q
            quiet = 0
        else:
            quiet += 1
        kind = "unobserved" if kind == "unexcited" else "unexcited"
    return A, B, C, T, removed


# ----------------------------------------------------------------------------------
# public API
# ----------------------------------------------------------------------------------
@overload
def linearize(model: PassengerModel, eq: Equilibrium | ArrayLike | None = ..., *,
              p: ArrayLike | None = ..., minimal: bool = ...,
              inputs: str | Sequence[str] = ..., outputs: Sequence[str] | None = ...,
              engaged: Collection[str] | None = ..., zero_tol: float = ...,
              return_info: Literal[False] = ...) -> control.StateSpace: ...
@overload
def linearize(model: PassengerModel, eq: Equilibrium | ArrayLike | None = ..., *,
              p: ArrayLike | None = ..., minimal: bool = ...,
              inputs: str | Sequence[str] = ..., outputs: Sequence[str] | None = ...,
              engaged: Collection[str] | None = ..., zero_tol: float = ...,
              return_info: Literal[True]) -> tuple[control.StateSpace, LinearizationInfo]: ...
def linearize(model: PassengerModel, eq: Equilibrium | ArrayLike | None = None, *,
              p: ArrayLike | None = None, minimal: bool = False,
              inputs: str | Sequence[str] = "velocity", outputs: Sequence[str] | None = None,
              engaged: Collection[str] | None = None, zero_tol: float = 1e-10,
              return_info: bool = False
              ) -> control.StateSpace | tuple[control.StateSpace, LinearizationInfo]:
    """Linearize the passenger model at its static equilibrium with exact Jacobians.

    Parameters
    ----------
    model : passenger_ocp.PassengerModel
        The nonlinear model (its parameter vector ``model.p`` is used).
    eq : Equilibrium or array_like of shape (83,), optional
        Operating point; default ``model.equilibrium(p)``. Its residual
        ``max |xdot(x0, 0, p)|`` is recomputed and must not exceed :data:`RESIDUAL_TOL`
        (1e-8).
    p : array_like, optional, keyword-only
        Parameter vector (default ``model.p``).
    minimal : bool, optional, keyword-only
        If True, remove the exact zero modes that no selected input excites or no selected
        output sees (see Notes). Default False: the full 83-state realization (plus one
        state per acceleration input).
    inputs : str or sequence of str, optional, keyword-only
        ``'velocity'`` (default: ``heave_vel, cruise_vel, pitch_vel``, m/s, m/s, rad/s),
        ``'displacement'`` (``heave_disp, cruise_disp, pitch_disp``, m, m, rad),
        ``'acceleration'`` (``heave_acc, cruise_acc, pitch_acc``, m/s^2, m/s^2, rad/s^2),
        or any sequence of those names (kinds may be mixed), and the actuator forces of an
        actuated model (``seat_force``, N), taken as they are.
    outputs : sequence of str, optional, keyword-only
        Output names (:data:`passenger_ocp.output_names`); default all 103.
    engaged : collection of str, optional, keyword-only
        One-sided elements (``'backrest_lumbar'``, muscles...) that sit exactly at zero
        deformation at the operating point and are to be linearized on their engaged
        branch (naming an element that is already engaged has no effect). Default None:
        an element counts as engaged iff its force is positive (the exact one-sided law
        has zero derivative at zero deformation).
    zero_tol : float, optional, keyword-only
        Relative singular-value threshold of the zero-mode rank decisions (default 1e-10;
        the model's exact zeros are ~1e-16, its smallest genuine value ~4e-7).
    return_info : bool, optional, keyword-only
        Also return the :class:`LinearizationInfo` (operating point, reduction basis,
        active set).

    Returns
    -------
    sys : control.StateSpace
        The linear model of the deviations from the operating point, named: inputs as
        requested, outputs as in the model, states as the model's (full) or
        ``z_0 ... z_{n-1}`` (``minimal=True``; orthonormal coordinates
        ``z = basis.T @ xi``).
    info : LinearizationInfo
        Only with ``return_info=True``.

    Raises
    ------
    EquilibriumError
        If the operating point's residual exceeds :data:`RESIDUAL_TOL`.
    SignalError
        For unknown input, output or element names (the message lists the valid ones), or
        if displacement inputs are asked for outputs with direct feedthrough of the base
        velocity (``D != 0``: their response to a displacement is improper).
    InputShapeError
        If ``eq`` is not a state of the model or ``zero_tol`` is not in (0, 1).
    SolverError
        If a zero-mode rank decision is ambiguous.

    Notes
    -----
    The state keeps the paper's redundant displacement states: positions, orientations and
    the compliance displacements ``q`` are integrated separately, so ``A`` has 33 exact
    zero eigenvalues (rank 50 = 2 x 25 degrees of freedom). With ``minimal=True``:

    * velocity inputs: 32 zero modes are conserved combinations ``c^T x`` that no input
      changes (``c^T [A, B] = 0``) and are removed; the remaining one is the base pitch
      angle integrated from ``pitch_vel``, which tilts gravity in the base frame and is
      kept whenever ``pitch_vel`` is an input and an output sees it (51 states);
    * displacement inputs: ``B~ = A B`` excites no zero mode, all 33 are removed and the
      realization is asymptotically stable (50 states);
    * acceleration inputs add one integrator per channel; those the outputs do not see
      (e.g. a rigid translation at constant velocity seen by accelerations or
      deformations only) are removed as unobservable.

    Examples
    --------
    >>> from passenger_ocp import PassengerModel          # doctest: +SKIP
    >>> sys = linearize(PassengerModel(), minimal=True,   # doctest: +SKIP
    ...                 inputs="displacement", outputs=["L4L5_axial", "L4L5_shear"])
    >>> sys.nstates                                       # doctest: +SKIP
    50
    """
    import control as ct

    if not (isinstance(zero_tol, (int, float)) and 0.0 < zero_tol < 1.0):
        raise InputShapeError(f"zero_tol must be in (0, 1), got {zero_tol!r}")
    if not isinstance(minimal, bool):
        raise InputShapeError(f"minimal must be True or False, got {minimal!r}")
    chans = _parse_inputs(inputs, tuple(model.input_names[len(BASE_CHANNELS):]))
    oidx = _parse_outputs(outputs, tuple(model.output_names))
    p = model.validate_p(p)
    if eq is None:
        eq = model.equilibrium(p)
    x0, equilibrium = _operating_state(model, eq)
    jac = _jacobian_function(model)
    u0 = np.zeros(model.nu)
    f0 = np.asarray(jac(x0, u0, p)[0]).ravel()
    residual = float(np.max(np.abs(f0)))
    if not math.isfinite(residual) or residual > RESIDUAL_TOL:
        raise EquilibriumError(
            f"the operating point is not a static equilibrium: residual max|xdot| = "
            f"{residual:.3e} > {RESIDUAL_TOL:.0e}", status="residual_too_large",
            stats={"residual": residual}, last_iterate=x0)
    xlin, active = _engaged_point(model, x0, engaged, p, jac)
    _, y0, A, B, C, D = (np.asarray(v) for v in jac(xlin, u0, p))
    y0 = np.asarray(jac(x0, u0, p)[1]).ravel()[oidx]
    C, D = C[oidx], D[oidx]
    onames = tuple(model.output_names[i] for i in oidx)

    # full realization in the requested input kinds
    nx = A.shape[0]
    acc = [(name, ch) for name, ch, sfx in chans if sfx == "acc"]
    na = len(acc)
    n = nx + na
    Af = np.zeros((n, n))
    Af[:nx, :nx] = A
    Bf = np.zeros((n, len(chans)))
    Cf = np.zeros((len(oidx), n))
    Cf[:, :nx] = C
    Df = np.zeros((len(oidx), len(chans)))
    k_acc = 0
    for col, (name, ch, sfx) in enumerate(chans):
        if sfx in ("vel", "direct"):
            Bf[:nx, col] = B[:, ch]
            Df[:, col] = D[:, ch]
        elif sfx == "disp":
            scale = np.abs(C).max(axis=1) + np.abs(D[:, ch]) + 1.0
            bad = [onames[i] for i in np.nonzero(np.abs(D[:, ch]) > 1e-12 * scale)[0]]
            if bad:
                ok = [onames[i] for i in np.nonzero(np.abs(D[:, ch]) <= 1e-12 * scale)[0]]
                raise SignalError(
                    f"input {name!r}: outputs {', '.join(bad)} feed the base velocity through "
                    "directly (D != 0), so their response to a base displacement is improper "
                    "(grows like s); use velocity or acceleration inputs for them. Outputs "
                    f"without feedthrough from {BASE_CHANNELS[ch]}: {', '.join(ok)}")
            Bf[:nx, col] = A @ B[:, ch]
            Df[:, col] = C @ B[:, ch]
        else:
            j = nx + k_acc
            Af[:nx, j] = B[:, ch]
            Cf[:, j] = D[:, ch]
            Bf[j, col] = 1.0
            k_acc += 1
    full_names = tuple(model.state_names) + tuple(f"base_{BASE_CHANNELS[ch]}_vel" for _, ch in acc)

    if minimal:
        Ar, Br, Cr, T, removed = _reduce_zero_modes(Af, Bf, Cf, tol=zero_tol)
        snames = [f"z_{i}" for i in range(Ar.shape[0])]
    else:
        Ar, Br, Cr, T = Af, Bf, Cf, np.eye(n)
        removed = {"unexcited": 0, "unobserved": 0}
        snames = list(full_names)
    inames = tuple(name for name, _, _ in chans)
    sys = ct.ss(Ar, Br, Cr, Df, states=snames, inputs=list(inames), outputs=list(onames),
                name="passenger_linear")
    if not return_info:
        return sys
    info = LinearizationInfo(
        operating_point=ct.OperatingPoint(x0, np.zeros(len(chans)), y0), input_names=inames,
        output_names=onames, full_state_names=full_names, basis=T, removed=dict(removed),
        active=active, residual=residual, equilibrium=equilibrium)
    return sys, info


def save_mat(sys: control.StateSpace, path: str | os.PathLike[str],
             info: LinearizationInfo | None = None) -> None:
    """Export a linear model to a MATLAB ``.mat`` file.

    Parameters
    ----------
    sys : control.StateSpace
        Typically the result of :func:`linearize`.
    path : str or os.PathLike
        Destination file.
    info : LinearizationInfo, optional
        Its operating point and basis are saved too.

    Notes
    -----
    The file holds ``A, B, C, D`` (double), ``state_names``, ``input_names``,
    ``output_names`` (cell arrays of char) and, with ``info``, ``x0``, ``u0``, ``y0``,
    ``model_state_names``, ``full_state_names`` and ``basis``. In MATLAB::

        S = load('passenger.mat');
        G = ss(S.A, S.B, S.C, S.D, 'StateName', S.state_names, ...
               'InputName', S.input_names, 'OutputName', S.output_names);
    """
    import control as ct
    from scipy.io import savemat

    if not isinstance(sys, ct.StateSpace):
        raise InputShapeError(f"sys must be a control.StateSpace, got {type(sys).__name__}")

    def cell(names):
        arr = np.empty((len(names), 1), dtype=object)
        for i, s in enumerate(names):
            arr[i, 0] = str(s)
        return arr

    data = {"A": np.atleast_2d(np.asarray(sys.A, dtype=float)),
            "B": np.atleast_2d(np.asarray(sys.B, dtype=float)),
            "C": np.atleast_2d(np.asarray(sys.C, dtype=float)),
            "D": np.atleast_2d(np.asarray(sys.D, dtype=float)),
            "state_names": cell(sys.state_labels),
            "input_names": cell(sys.input_labels),
            "output_names": cell(sys.output_labels)}
    if info is not None:
        if not isinstance(info, LinearizationInfo):
            raise InputShapeError(f"info must be a LinearizationInfo, got {type(info).__name__}")
        op = info.operating_point
        data.update({"x0": np.asarray(op.states)[:, None],
                     "u0": np.asarray(op.inputs)[:, None],
                     "y0": np.asarray(op.outputs)[:, None],
                     "model_state_names": cell(info.full_state_names[:len(op.states)]),
                     "full_state_names": cell(info.full_state_names), "basis": info.basis})
    savemat(path, data, do_compression=True)
