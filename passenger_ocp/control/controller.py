"""Controllers as python-control systems, and their linear closed loops.

A :class:`Controller` is a linear system ``xk' = Ak xk + Bk m``, ``u = Ck xk + Dk m`` from
*measurements* ``m`` to the plant's *controls* ``u`` (actuator forces, N), both named.
A measurement is

* a signal of the plant: any of its outputs (model outputs, states, index terms;
  deviations from the operating point), or
* a coordinate ``z_<i>`` of the plant's minimal state (state feedback, e.g. LQR). On the
  nonlinear model it is ``z = P (x - x0)`` with ``P`` the left inverse of
  :attr:`ControlPlant.basis` (the full state of a plant with road or acceleration
  disturbances is ``x - x0`` plus removed parts; see :func:`state_projection`).

:func:`closed_loop` joins a controller to a plant: the result maps the plant's
disturbances to its outputs and to the controls (named ``<control>`` among the outputs),
with the algebraic loop ``u = Dk (C_m x + D_mu u + ...)`` solved exactly (it must be
well posed: ``I - Dk D_mu`` invertible). :func:`h2_norm` is the H2 norm by the
controllability Gramian.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputShapeError, ParameterError, SignalError

if TYPE_CHECKING:
    import control

    from .plant import ControlPlant

__all__ = ["Controller", "closed_loop", "h2_norm", "measurement_rows", "state_projection"]


@dataclasses.dataclass(frozen=True, eq=False)
class Controller:
    """A linear controller and its design report.

    Attributes
    ----------
    sys : control.StateSpace
        Inputs :attr:`measurements`, outputs :attr:`controls`.
    measurements, controls : tuple of str
    name : str
        The design (``'skyhook'``, ``'lqr'``, ...).
    report : dict
        Design numbers (gains, weights, closed-loop norms, margins).
    plant : ControlPlant
        The plant it was designed on.
    step : callable or None
        For a sampled controller whose law is not its linear ``sys`` (MPC): ``step(xk, m)
        -> (u, xk_next)`` at each sample; ``sys`` is then the unconstrained law.
    """

    sys: control.StateSpace
    measurements: tuple
    controls: tuple
    name: str
    report: Mapping
    plant: ControlPlant | None = None
    step: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None

    @property
    def sample_time(self) -> float | None:
        """The sample time (s) of a discrete controller, None for a continuous one."""
        dt = self.sys.dt
        return None if dt in (None, 0) or dt is True else float(dt)

    def __repr__(self):
        return (f"Controller({self.name!r}, {self.sys.nstates} states, measurements="
                f"{list(self.measurements)}, controls={list(self.controls)})")


def _model_states(plant):
    return plant.basis.shape[1]


def measurement_rows(plant: ControlPlant, names: Sequence[str]
                     ) -> tuple[np.ndarray, np.ndarray]:
    """``(C_m, D_m)`` of measurements on ``plant.sys`` (rows over its states and inputs).

    Raises
    ------
    SignalError
        A name that is neither an output of the plant nor one of its ``z_<i>`` (lists
        the valid ones).
    """
    s = plant.sys
    C, D = np.asarray(s.C), np.asarray(s.D)
    outs = list(plant.outputs)
    nz = _model_states(plant)
    rows_c, rows_d = [], []
    for n in names:
        if n in outs:
            i = outs.index(n)
            rows_c.append(C[i])
            rows_d.append(D[i])
            continue
        k = _z_index(n, nz)
        if k is None:
            raise SignalError(f"unknown measurement {n!r}; valid measurements: the plant's "
                              f"outputs ({', '.join(outs)}) or z_0 ... z_{nz - 1}")
        row = np.zeros(s.nstates)
        row[k] = 1.0
        rows_c.append(row)
        rows_d.append(np.zeros(s.ninputs))
    return np.array(rows_c).reshape(len(names), s.nstates), \
        np.array(rows_d).reshape(len(names), s.ninputs)


def _z_index(name, nz):
    if isinstance(name, str) and name.startswith("z_") and name[2:].isdigit():
        k = int(name[2:])
        if k < nz:
            return k
    return None


def state_projection(plant: ControlPlant) -> np.ndarray:
    """``P`` with ``z = P xi``: the left inverse of :attr:`ControlPlant.basis` (``xi`` the
    full linear state, ``x - x0`` for road and force inputs)."""
    T = plant.basis
    return np.linalg.solve(T.T @ T, T.T)


def closed_loop(plant: ControlPlant, controller: Controller, *,
                name: str | None = None) -> control.StateSpace:
    """The linear closed loop of a plant and a controller.

    Parameters
    ----------
    plant : ControlPlant
        The plant (weighted or not); its controls must be the controller's outputs and
        every measurement must be one of its signals.
    controller : Controller
    name : str, optional

    Returns
    -------
    control.StateSpace
        Inputs: the plant's disturbances; outputs: the plant's outputs, then the controls;
        states: the plant's, then the controller's.

    Raises
    ------
    SignalError
        Controls or measurements that do not match the plant.
    ParameterError
        An ill-posed algebraic loop (``I - Dk D_mu`` singular).
    """
    import control

    if controller.sample_time is not None:
        raise ParameterError(f"controller {controller.name!r} is sampled (dt = "
                             f"{controller.sample_time:g} s): the linear closed loop here is "
                             f"continuous; simulate it with simulate_closed_loop")
    if tuple(controller.controls) != tuple(plant.controls):
        raise SignalError(f"the controller drives {list(controller.controls)}, the plant's "
                          f"controls are {list(plant.controls)}")
    s, k = plant.sys, controller.sys
    nd = len(plant.disturbances)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (s.A, s.B, s.C, s.D))
    Bw, Bu, Dw, Du = B[:, :nd], B[:, nd:], D[:, :nd], D[:, nd:]
    Cm, Dm = measurement_rows(plant, controller.measurements)
    Dmw, Dmu = Dm[:, :nd], Dm[:, nd:]
    Ak, Bk, Ck, Dk = (np.asarray(M, dtype=float).reshape(sh) for M, sh in (
        (k.A, (k.nstates, k.nstates)), (k.B, (k.nstates, k.ninputs)),
        (k.C, (k.noutputs, k.nstates)), (k.D, (k.noutputs, k.ninputs))))
    nu = Bu.shape[1]
    M = np.eye(nu) - Dk @ Dmu
    if np.linalg.cond(M) > 1e12:
        raise ParameterError("the closed loop is ill posed: I - Dk D_mu is singular (a "
                             "measurement that depends on the controls fed straight back)")
    Mi = np.linalg.inv(M)
    # u = Mi (Ck xk + Dk Cm x + Dk Dmw w)
    Ux, Uk, Uw = Mi @ Dk @ Cm, Mi @ Ck, Mi @ Dk @ Dmw
    Acl = np.block([[A + Bu @ Ux, Bu @ Uk],
                    [Bk @ (Cm + Dmu @ Ux), Ak + Bk @ Dmu @ Uk]])
    Bcl = np.vstack([Bw + Bu @ Uw, Bk @ (Dmw + Dmu @ Uw)])
    Ccl = np.vstack([np.hstack([C + Du @ Ux, Du @ Uk]), np.hstack([Ux, Uk])])
    Dcl = np.vstack([Dw + Du @ Uw, Uw])
    states = list(s.state_labels) + [f"K_{x}" for x in k.state_labels]
    return control.ss(Acl, Bcl, Ccl, Dcl, inputs=list(plant.disturbances),
                      outputs=list(plant.outputs) + list(plant.controls), states=states,
                      name=name or f"{s.name}_{controller.name}")


def h2_norm(sys: control.StateSpace, outputs: Sequence[str] | None = None,
            inputs: Sequence[str] | None = None) -> float:
    """H2 norm of a stable, strictly proper (in the selected channels) linear system.

    Parameters
    ----------
    sys : control.StateSpace
    outputs, inputs : sequence of str, optional
        Channels (default all).

    Returns
    -------
    float
        ``sqrt(trace(C W_c C^T))`` with the controllability Gramian ``W_c``; for white
        noise of unit two-sided intensity on each input, the sum of the output variances
        is its square.

    Raises
    ------
    ParameterError
        Unstable system or a feedthrough ``D != 0`` in the selected channels (infinite
        norm).
    SignalError
        Unknown channel names.
    """
    import scipy.linalg

    oi = _pick(list(sys.output_labels), outputs, "output")
    ii = _pick(list(sys.input_labels), inputs, "input")
    A = np.asarray(sys.A, dtype=float)
    B = np.asarray(sys.B, dtype=float)[:, ii]
    C = np.asarray(sys.C, dtype=float)[oi]
    D = np.asarray(sys.D, dtype=float)[np.ix_(oi, ii)]
    lam = np.linalg.eigvals(A)
    if np.any(lam.real >= 0):
        raise ParameterError(f"the H2 norm needs a stable system; {sys.name} has poles "
                             f"with real part up to {lam.real.max():.3g} rad/s")
    if np.any(np.abs(D) > 0):
        raise ParameterError("the H2 norm is infinite: the selected channels have a direct "
                             "feedthrough (D != 0)")
    W = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    return float(np.sqrt(max(np.trace(C @ W @ C.T), 0.0)))


def _pick(labels, names, what):
    if names is None:
        return list(range(len(labels)))
    if isinstance(names, str):
        names = [names]
    out = []
    for n in names:
        if n not in labels:
            raise SignalError(f"unknown {what} {n!r}; valid {what}s: {', '.join(labels)}")
        out.append(labels.index(n))
    return out


def _check_controls(plant):
    if not plant.controls:
        raise InputShapeError("the plant has no control inputs: build it with controls=[...] "
                              "(actuator forces)")
