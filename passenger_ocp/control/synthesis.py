"""H2 output-feedback synthesis on the control plant (SLICOT via slycot).

:func:`generalized_plant` builds the standard plant ``P`` of the synthesis problem from a
:class:`ControlPlant`:

* exogenous inputs ``w``: the plant's disturbances, each optionally integrated by
  ``1/(s + 2 pi f_c)`` (``integrate=f_c``: a white *velocity* drives the position, as the
  elevation of an ISO 8608 road at constant speed, whose PSD falls like ``f^-2``; it also
  makes the disturbance path strictly proper), then one noise input per measurement
  (``noise`` = its standard deviation, the measurement's unit);
* performance outputs ``z``: ``y_i / s_i`` (``performance`` = ``{output: scale}``), then
  ``sqrt(rho) u_j / F_j`` (the control effort per actuator force limit, as in
  :func:`passenger_ocp.control.lqr`);
* measurements: the named plant outputs plus their noise; controls: the plant's.

:func:`h2_synthesis` calls ``control.h2syn`` on it and returns a :class:`Controller` from
the measurements to the controls; the report holds the closed-loop H2 norm of
``w -> z`` and the passive (``u = 0``) norm of the same channels. (H-infinity synthesis
with ``control.hinfsyn`` is not offered: on these plants SLICOT's gamma iteration took
about 10 minutes for the 58-state active seat and returned controllers that miss their
gamma on the coupled car; docs/control.md.)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from ridecore.model import finite_number

from ..errors import ParameterError, SignalError
from .controller import Controller, _check_controls, measurement_rows

if TYPE_CHECKING:
    import control

    from .plant import ControlPlant

__all__ = ["generalized_plant", "h2_synthesis"]


def generalized_plant(plant: ControlPlant, *, performance: Mapping,
                      measurements: str | Sequence[str], noise: Mapping,
                      control_weight: float = 1.0, control_scales: Mapping | None = None,
                      integrate: float | None = None
                      ) -> tuple[control.StateSpace, dict[str, int]]:
    """The synthesis plant ``P`` (module docstring).

    Returns
    -------
    P : control.StateSpace
        Inputs ``[w; u]``, outputs ``[z; y]``, named.
    sizes : dict
        ``{'nw', 'nz', 'ny', 'nu'}``.

    Raises
    ------
    SignalError
        Unknown performance or measurement signals, a measurement without a noise level.
    ParameterError
        Scales, noise levels or weights that are not positive numbers.
    """
    import control

    _check_controls(plant)
    rho = finite_number("control_weight", control_weight, positive=True)
    if not isinstance(performance, Mapping) or not performance:
        raise ParameterError("performance must be a non-empty mapping {output: scale}")
    outs = list(plant.outputs)
    perf = {}
    for n, v in performance.items():
        full = plant.resolve(n)
        if full not in outs:
            raise SignalError(f"performance signal {n!r} is not an output of the plant")
        perf[full] = finite_number(f"the scale of {n!r}", v, positive=True)
    meas = [plant.resolve(n) for n in ([measurements] if isinstance(measurements, str)
                                       else list(measurements))]
    if not meas:
        raise SignalError("give at least one measurement")
    sig = {plant.resolve(k): v for k, v in dict(noise).items()}
    for n in meas:
        if n not in sig:
            raise SignalError(f"measurement {n!r} needs a noise level: noise={{{n!r}: ...}} "
                              f"(the synthesis needs noise on every measurement)")
    sig = {n: finite_number(f"the noise of {n!r}", sig[n], positive=True) for n in meas}
    given = {plant.resolve(c): v for c, v in dict(control_scales or {}).items()}
    fu = []
    for c in plant.controls:
        if c in given:
            fu.append(finite_number(f"the scale of {c!r}", given[c], positive=True))
        elif c in plant.limits and plant.limits[c].max_force is not None:
            fu.append(plant.limits[c].max_force)
        else:
            raise ParameterError(f"control {c!r} has no force limit to scale by; give "
                                 f"control_scales={{{c!r}: ...}}")
    s = plant.sys
    nd, nu = len(plant.disturbances), len(plant.controls)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (s.A, s.B, s.C, s.D))
    Bw, Bu = B[:, :nd], B[:, nd:]
    ip = [outs.index(n) for n in perf]
    Wz = np.diag([1.0 / perf[n] for n in perf])
    Cz, Dzw, Dzu = Wz @ C[ip], Wz @ D[ip][:, :nd], Wz @ D[ip][:, nd:]
    Cm, Dm = measurement_rows(plant, meas)
    Dmw, Dmu = Dm[:, :nd], Dm[:, nd:]
    n = A.shape[0]
    ny = len(meas)
    if integrate is not None:
        wc = 2.0 * math.pi * finite_number("integrate", integrate, positive=True)
        # x_d' = -wc x_d + w, d = x_d
        A = np.block([[A, Bw], [np.zeros((nd, n)), -wc * np.eye(nd)]])
        Bu = np.vstack([Bu, np.zeros((nd, nu))])
        Bw_new = np.vstack([np.zeros((n, nd)), np.eye(nd)])
        Cz = np.hstack([Cz, Dzw])
        Cm = np.hstack([Cm, Dmw])
        Bw, Dzw, Dmw = Bw_new, np.zeros_like(Dzw), np.zeros_like(Dmw)
        n += nd
    Ru = math.sqrt(rho) * np.diag(1.0 / np.asarray(fu))
    nz = len(ip) + nu
    Bp = np.hstack([Bw, np.zeros((n, ny)), Bu])
    Cp = np.vstack([Cz, np.zeros((nu, n)), Cm])
    Dp = np.block([[Dzw, np.zeros((len(ip), ny)), Dzu],
                   [np.zeros((nu, nd + ny)), Ru],
                   [Dmw, np.diag([sig[m] for m in meas]), Dmu]])
    names_w = [f"w_{d}" for d in plant.disturbances] + [f"noise_{m}" for m in meas]
    names_z = [f"z_{o}" for o in perf] + [f"effort_{c}" for c in plant.controls]
    P = control.ss(A, Bp, Cp, Dp, inputs=names_w + list(plant.controls),
                   outputs=names_z + meas, name=f"{s.name}_generalized")
    return P, {"nw": nd + ny, "nz": nz, "ny": ny, "nu": nu, "measurements": tuple(meas)}


def _controller(K, plant, sizes, name, report):
    import control

    Kn = control.ss(K.A, K.B, K.C, K.D, inputs=list(sizes["measurements"]),
                    outputs=list(plant.controls),
                    states=[f"{name}_x{i}" for i in range(K.nstates)], name=name)
    return Controller(Kn, tuple(sizes["measurements"]), tuple(plant.controls), name, report,
                      plant)


def _norms(P, K, sizes):
    import control

    from .controller import h2_norm

    nw, nz = sizes["nw"], sizes["nz"]
    cl = P.lft(K, sizes["nu"], sizes["ny"])
    passive = control.ss(P.A, P.B[:, :nw], P.C[:nz], P.D[:nz, :nw])
    return h2_norm(cl), h2_norm(passive), cl


def h2_synthesis(plant: ControlPlant, *, performance: Mapping,
                 measurements: str | Sequence[str], noise: Mapping,
                 control_weight: float = 1.0, control_scales: Mapping | None = None,
                 integrate: float | None = None) -> Controller:
    """H2-optimal output feedback (``control.h2syn``, SLICOT SB10HD).

    Parameters are those of :func:`generalized_plant`.

    Returns
    -------
    Controller
        ``report``: ``h2`` (closed loop ``w -> z``), ``h2_passive`` (``u = 0``),
        ``poles`` of the closed loop.

    Raises
    ------
    ParameterError
        A direct feedthrough from the disturbances to the performance outputs (the H2 norm
        would be infinite: integrate the disturbances, ``integrate=f_c``), or the
        synthesis failed (its message is kept).
    """
    import control

    P, sizes = generalized_plant(plant, performance=performance, measurements=measurements,
                                 noise=noise, control_weight=control_weight,
                                 control_scales=control_scales, integrate=integrate)
    nw, nz = sizes["nw"], sizes["nz"]
    D11 = np.asarray(P.D)[:nz, :nw]
    if np.any(np.abs(D11) > 0):
        bad = [P.output_labels[i] for i in np.flatnonzero(np.any(np.abs(D11) > 0, axis=1))]
        raise ParameterError(f"the performance outputs {', '.join(bad)} feed the disturbances "
                             f"through directly (infinite H2 norm); integrate the "
                             f"disturbances (integrate=0.1) or drop those outputs")
    try:
        K = control.h2syn(P, sizes["ny"], sizes["nu"])
    except Exception as exc:
        raise ParameterError(f"H2 synthesis failed: {exc}") from exc
    h2, h2p, cl = _norms(P, K, sizes)
    report = {"h2": h2, "h2_passive": h2p, "poles": np.linalg.eigvals(np.asarray(cl.A)),
              "generalized_plant": P}
    return _controller(K, plant, sizes, "h2", report)
