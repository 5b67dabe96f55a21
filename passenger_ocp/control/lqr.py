"""LQR state feedback on the weighted (augmented) plant.

The cost is Bryson-scaled:

.. math::

    J = \\int_0^\\infty \\sum_i \\left(\\frac{y_i}{s_i}\\right)^2
        + \\rho \\sum_j \\left(\\frac{u_j}{F_{max,j}}\\right)^2 \\, dt

over performance outputs ``y_i`` of the plant (typically ISO-weighted accelerations
``<signal>_w``, travels, index terms) with scales ``s_i`` (the output's acceptable size,
in its unit), and the controls ``u_j`` per their actuator's force limit (or a given
scale). The outputs may depend on the controls directly (an acceleration responds to the
force at once): the cross term ``N`` of :func:`control.lqr` carries it.

The gain acts on the augmented state: the plant's minimal coordinates ``z_<i>`` (measured
on the nonlinear model through :func:`passenger_ocp.control.controller.state_projection`)
and the states of the ISO weighting filters, which the controller runs itself from the
measured unweighted signals (they are inputs of the returned controller). LQR is the
H2-optimal state feedback for disturbances entering anywhere, so the closed loop's H2
norm of the cost output is never above the passive (``u = 0``) one.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from ridecore.model import finite_number

from ..errors import ParameterError, SignalError
from .controller import Controller, _check_controls

if TYPE_CHECKING:
    from .plant import ControlPlant

__all__ = ["lqr"]


def _cost_matrices(plant, performance, control_weight, control_scales):
    """``(Q, R, N, F, scales)`` of the Bryson-scaled cost on ``plant.sys``'s state."""
    rho = finite_number("control_weight", control_weight, positive=True)
    if not isinstance(performance, Mapping) or not performance:
        raise ParameterError("performance must be a non-empty mapping {output: scale}")
    outs = list(plant.outputs)
    scales = {}
    for n, v in performance.items():
        full = plant.resolve(n)
        if full not in outs:
            raise SignalError(f"performance signal {n!r} is not an output of the plant; "
                              f"outputs: {', '.join(outs)}")
        scales[full] = finite_number(f"the scale of {n!r}", v, positive=True)
    performance = scales
    fu = []
    given = dict(control_scales or {})
    given = {plant.resolve(c): v for c, v in given.items()}
    for c in plant.controls:
        if c in given:
            fu.append(finite_number(f"the scale of {c!r}", given[c], positive=True))
        elif c in plant.limits and plant.limits[c].max_force is not None:
            fu.append(plant.limits[c].max_force)
        else:
            raise ParameterError(f"control {c!r} has no force limit to scale by; give "
                                 f"control_scales={{{c!r}: ...}}")
    s = plant.sys
    nd = len(plant.disturbances)
    idx = [outs.index(n) for n in performance]
    W = np.diag([1.0 / scales[n] ** 2 for n in performance])
    Cz = np.asarray(s.C, dtype=float)[idx]
    Dz = np.asarray(s.D, dtype=float)[idx][:, nd:]
    Q = Cz.T @ W @ Cz
    Q = 0.5 * (Q + Q.T)                               # exactly symmetric
    R = Dz.T @ W @ Dz + rho * np.diag(1.0 / np.asarray(fu) ** 2)
    R = 0.5 * (R + R.T)
    N = Cz.T @ W @ Dz
    return Q, R, N, fu, scales


def lqr(plant: ControlPlant, *, performance: Mapping, control_weight: float = 1.0,
        control_scales: Mapping | None = None) -> Controller:
    """LQR state feedback on a (weighted) control plant.

    Parameters
    ----------
    plant : ControlPlant
        The plant, usually :meth:`ControlPlant.weighted` with ``keep=True`` (the
        controller measures the unweighted signals that drive its filter copies).
    performance : mapping, keyword-only
        ``{output: scale s_i}`` (the output's unit; > 0).
    control_weight : float, keyword-only
        ``rho`` (> 0): larger is gentler.
    control_scales : mapping, optional, keyword-only
        ``{control: F}`` (N), default each actuator's ``max_force``.

    Returns
    -------
    Controller
        Measurements ``z_0 ... z_{n-1}`` (the plant's minimal coordinates) then the
        filtered signals; states: the filter copies; ``report``: ``K``, ``Q``, ``R``,
        ``N``, the closed-loop poles (``poles``) and the Riccati solution ``S``.

    Raises
    ------
    SignalError
        Unknown performance outputs, or a weighted signal that is not an output of the
        plant (weight it with ``keep=True``).
    ParameterError
        Bad scales or weights, a control without a force limit and without a scale.
    """
    import control

    from .weighting import iso_filter

    _check_controls(plant)
    Q, R, N, fu, scales = _cost_matrices(plant, performance, control_weight,
                                         control_scales)
    rho = float(control_weight)
    s = plant.sys
    nd = len(plant.disturbances)
    A = np.asarray(s.A, dtype=float)
    Bu = np.asarray(s.B, dtype=float)[:, nd:]
    outs = list(plant.outputs)
    K, S, E = control.lqr(A, Bu, Q, R, N)
    K = np.asarray(K)
    # controller: u = -K_p z - K_w x_w, filter copies driven by the measured signals
    nz = plant.basis.shape[1]
    filt = [iso_filter(sig, w, k=k, high_pass=hp, low_pass=lp)
            for sig, (w, k, hp, lp) in plant.weightings.items()]
    nw = sum(f.nstates for f in filt)
    if nz + nw != s.nstates:
        raise SignalError(f"the plant's states ({s.nstates}) are not its model part ({nz}) "
                          f"plus its weighting filters ({nw})")
    sig = list(plant.weightings)
    missing = [n for n in sig if n not in outs]
    if missing:
        raise SignalError(f"the weighted signals {', '.join(missing)} are not outputs of the "
                          f"plant: weight them with keep=True")
    Ak = np.zeros((nw, nw))
    Bk = np.zeros((nw, nz + len(sig)))
    i = 0
    for j, f in enumerate(filt):
        n = f.nstates
        Ak[i:i + n, i:i + n] = np.asarray(f.A)
        Bk[i:i + n, nz + j] = np.asarray(f.B).ravel()
        i += n
    Ck = -K[:, nz:]
    Dk = np.hstack([-K[:, :nz], np.zeros((len(plant.controls), len(sig)))])
    meas = [f"z_{i}" for i in range(nz)] + sig
    ksys = control.ss(Ak, Bk, Ck, Dk, inputs=meas, outputs=list(plant.controls),
                      states=[f"{f.name}_{x}" for f in filt for x in f.state_labels],
                      name="lqr")
    report = {"K": K, "Q": Q, "R": R, "N": N, "S": np.asarray(S),
              "poles": np.asarray(E), "performance": dict(scales),
              "control_scales": dict(zip(plant.controls, fu)), "control_weight": rho}
    return Controller(ksys, tuple(meas), tuple(plant.controls), "lqr", report, plant)
