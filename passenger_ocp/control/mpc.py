"""Linear MPC with actuator force and stroke constraints.

:func:`mpc` builds a receding-horizon controller on a weighted control plant:

1. **Reduced prediction model.** The weighted plant (model part ``z`` and ISO filter
   states) is reduced by square-root balanced truncation of the scaled channels (the
   disturbances and controls per unit, the performance and travel outputs per their
   scales) to order ``r``; the projection is explicit: the reduced state is
   ``xr = W^T x`` of the plant's state ``x = [z; x_w]``, the prediction model
   ``(W^T A T, W^T B_u, C T, D)``. It is discretized exactly with a zero-order hold at
   the sample time ``Ts``.
2. **Cost.** The LQR cost of :func:`passenger_ocp.control.lqr` (Bryson-scaled
   performance outputs, ``rho`` per force limit, the cross term of outputs that respond to
   the forces directly), sampled: ``Ts (x' Q x + 2 x' N u + u' R u)`` per stage, and the
   terminal cost ``x_N' P x_N`` with ``P`` the solution of the discrete Riccati equation,
   so that without active constraints the MPC *is* the discrete LQR of the reduced model
   (the first move ``u_0 = -K xr``).
3. **Constraints.** ``|u_k| <= F`` (each actuator's ``max_force`` or a tighter
   ``force_limits``) at every stage, ``|travel_k| <= s`` (each actuator's ``max_stroke``
   or ``stroke_limits``, predicted by the reduced model) at stages ``1 ... N``.
4. **QP.** The sparse (multiple-shooting) QP over the horizon, variables
   ``[x_0, u_0, x_1, u_1, ..., x_N]``, stage constraints interleaved with the dynamics,
   solved by ``hpipm`` (its Riccati recursion exploits the horizon structure), or the
   condensed QP (states eliminated through the horizon's recursion, ``N nu`` variables),
   optionally with move blocking (the input held constant over blocks of stages), solved by
   ``daqp`` (the default: the most robust and fastest measured here, see
   ``docs/control.md``), ``qpoases``, ``osqp``, ``proxqp`` or ``qrqp``.

The controller measures, like the LQR, the plant's minimal coordinates ``z_<i>`` and the
unweighted signals that drive its own copies of the ISO filters, here discretized with a
zero-order hold of the measured signal. :func:`passenger_ocp.control.simulate_closed_loop`
runs it sampled: at ``t_k`` it measures (with the force held from the previous sample),
solves the QP and holds the first move until ``t_{k+1}``.

The returned :class:`~passenger_ocp.control.Controller` has ``sys`` = the unconstrained
law (a discrete ``control.StateSpace`` with ``dt = Ts``) and ``step`` = the
:class:`MPCLaw`, which solves the QP.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from ridecore.model import finite_number

from ..errors import ParameterError, SignalError, SolverError
from .controller import Controller, _check_controls

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .plant import ControlPlant

__all__ = ["MPCLaw", "balancing_projection", "mpc"]

_SOLVERS = ("hpipm", "osqp", "qpoases", "daqp", "proxqp", "qrqp")


def balancing_projection(A: ArrayLike, B: ArrayLike, C: ArrayLike, order: int
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Square-root balanced truncation with its projection matrices.

    Parameters
    ----------
    A, B, C : array_like
        A stable system (continuous time).
    order : int
        Reduced order ``r``.

    Returns
    -------
    T : numpy.ndarray, shape (n, r)
    W : numpy.ndarray, shape (n, r)
        ``W^T T = I``; the reduced model is ``(W^T A T, W^T B, C T)`` and its state
        ``xr = W^T x``.
    hsv : numpy.ndarray
        Hankel singular values, largest first.

    Raises
    ------
    ParameterError
        An unstable system or an order outside ``[1, rank]``.
    """
    import scipy.linalg as sla

    A, B, C = (np.asarray(M, dtype=float) for M in (A, B, C))
    lam = np.linalg.eigvals(A)
    if np.any(lam.real >= 0):
        raise ParameterError(f"balanced truncation needs a stable system; poles up to "
                             f"{lam.real.max():.3g} rad/s")
    Wc = sla.solve_continuous_lyapunov(A, -B @ B.T)
    Wo = sla.solve_continuous_lyapunov(A.T, -C.T @ C)

    def factor(X):
        w, U = np.linalg.eigh(0.5 * (X + X.T))
        return U * np.sqrt(np.clip(w, 0.0, None))

    Lc, Lo = factor(Wc), factor(Wo)
    U, hsv, Vt = np.linalg.svd(Lo.T @ Lc)
    rank = int(np.sum(hsv > hsv[0] * 1e-13))
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) \
            or not 1 <= order <= rank:
        raise ParameterError(f"order must be an integer in [1, {rank}] (the numerical "
                             f"rank of the balanced system), got {order!r}")
    s = 1.0 / np.sqrt(hsv[:order])
    T = Lc @ Vt[:order].T * s
    W = Lo @ U[:, :order] * s
    return T, W, hsv


class MPCLaw:
    """The receding-horizon law of :func:`mpc` (``Controller.step``).

    Calling it, ``law(xk, m) -> (u, xk_next)``, takes the controller's filter-copy state
    ``xk`` and the measurements ``m`` (deviations, in the controller's order) at a sample,
    solves the QP from the reduced state and returns the first move and the filters' next
    state.

    Attributes
    ----------
    sample_time : float
        ``Ts`` (s).
    horizon : int
        ``N`` stages.
    Ad, Bd : numpy.ndarray
        The discrete reduced prediction model.
    Q, R, N, P : numpy.ndarray
        Stage weights (``Ts`` times the continuous ones) and terminal weight.
    K : numpy.ndarray
        The discrete LQR gain from the same Riccati solution ``P`` (``u = -K xr``).
    projection : numpy.ndarray
        ``W^T``: ``xr = W^T [z; x_w]``.
    force_limits, stroke_limits : dict
        ``{control: F (N)}``, ``{control: s (m)}`` enforced.
    solver : str
        The conic plugin.
    timing : dict
        Cumulative ``{'calls', 'total_s', 'solver_s'}``: wall time of the calls and the
        QP solver's own time (CasADi's ``t_wall_solver`` statistics).
    """

    def __init__(self, spec: Mapping) -> None:
        """Built by :func:`mpc` from its ``spec`` (the matrices and limits above)."""
        g = dict(spec)
        self.Ad, self.Bd, self.Q, self.R, self.N, self.P, self.K = (
            g[k] for k in ("Ad", "Bd", "Q", "R", "N", "P", "K"))
        self.sample_time, self.horizon, self.solver = g["Ts"], g["horizon"], g["solver"]
        self.formulation = g["formulation"]
        self.move_blocks = g["move_blocks"]
        self.projection, self._nz = g["projection"], g["nz"]
        self._fA, self._fB = g["filt_A"], g["filt_B"]
        self.force_limits = dict(zip(g["controls"], g["umax"]))
        self.stroke_limits = dict(zip(g["travel"], g["smax"]))
        self.timing = {"calls": 0, "total_s": 0.0, "solver_s": 0.0}
        self._build(g["Ct"], g["Dt"], np.asarray(g["umax"], dtype=float),
                    np.asarray(g["smax"], dtype=float), g["solver_options"])

    # ---- the QP -----------------------------------------------------------------------------
    def _solver_options(self, extra, structure):
        opts = {"error_on_fail": False}
        if self.solver == "hpipm":
            opts.update(structure)
            opts["hpipm"] = {"mode": "balance", "iter_max": 200}
        elif self.solver == "osqp":
            opts["osqp"] = {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 100000,
                            "polish": False, "verbose": False}
        elif self.solver == "qpoases":
            opts["printLevel"] = "none"
        elif self.solver == "qrqp":
            opts.update({"print_iter": False, "print_header": False})
        opts.update(dict(extra or {}))
        return opts

    def _build(self, Ct, Dt, umax, smax, solver_options):
        Ad, Bd = self.Ad, self.Bd
        nx, nu, ng = Ad.shape[0], Bd.shape[1], Ct.shape[0]
        self._nx, self._nu, self._ng = nx, nu, ng
        self._scale = 1.0 / max(np.max(np.abs(self.R)), 1e-300)   # cost of order one
        if self.formulation == "sparse":
            self._build_sparse(Ct, Dt, umax, smax, solver_options)
        else:
            self._build_condensed(Ct, Dt, umax, smax, solver_options)

    def _build_sparse(self, Ct, Dt, umax, smax, solver_options):
        """Variables ``[x_0, u_0, ..., x_N]``; rows ``[gap_0, gap_1, lincon_1, ...,
        lincon_N]`` (HPIPM's stage order)."""
        Ad, Bd, Nh, sc = self.Ad, self.Bd, self.horizon, self._scale
        nx, nu, ng = self._nx, self._nu, self._ng
        Hs = 2.0 * sc * np.block([[self.Q, self.N], [self.N.T, self.R]])
        Hs = 0.5 * (Hs + Hs.T)
        nv = Nh * (nx + nu) + nx
        H = np.zeros((nv, nv))
        for k in range(Nh):
            i = k * (nx + nu)
            H[i:i + nx + nu, i:i + nx + nu] = Hs
        H[-nx:, -nx:] = 2.0 * sc * 0.5 * (self.P + self.P.T)
        nc = Nh * nx + Nh * ng
        Am = np.zeros((nc, nv))
        lba, uba = np.zeros(nc), np.zeros(nc)
        r = 0
        for k in range(Nh):
            i = k * (nx + nu)
            Am[r:r + nx, i:i + nx] = Ad
            Am[r:r + nx, i + nx:i + nx + nu] = Bd
            Am[r:r + nx, i + nx + nu:i + 2 * nx + nu] = -np.eye(nx)
            r += nx
            if k > 0 and ng:
                Am[r:r + ng, i:i + nx] = Ct
                Am[r:r + ng, i + nx:i + nx + nu] = Dt
                lba[r:r + ng], uba[r:r + ng] = -smax, smax
                r += ng
        if ng:
            Am[r:r + ng, -nx:] = Ct
            lba[r:r + ng], uba[r:r + ng] = -smax, smax
        lbx, ubx = np.full(nv, -np.inf), np.full(nv, np.inf)
        for k in range(Nh):
            i = k * (nx + nu) + nx
            lbx[i:i + nu], ubx[i:i + nu] = -umax, umax
        Hdm, Adm = ca.sparsify(ca.DM(H)), ca.sparsify(ca.DM(Am))
        structure = {"N": Nh, "nx": [nx] * (Nh + 1), "nu": [nu] * Nh + [0],
                     "ng": [0] + [ng] * Nh}
        self._qp = ca.conic("mpc_qp", self.solver, {"h": Hdm.sparsity(), "a": Adm.sparsity()},
                            self._solver_options(solver_options, structure))
        self._lbx, self._ubx = lbx, ubx
        self._args = {"h": Hdm, "a": Adm, "lba": ca.DM(lba), "uba": ca.DM(uba),
                      "g": ca.DM.zeros(nv)}

    def _build_condensed(self, Ct, Dt, umax, smax, solver_options):
        """Variables ``[u_0, ..., u_{N-1}]``, states eliminated: ``X = Phi x_0 + G U``."""
        Ad, Bd, Nh, sc = self.Ad, self.Bd, self.horizon, self._scale
        nx, nu, ng = self._nx, self._nu, self._ng
        Phi = np.zeros(((Nh + 1) * nx, nx))
        G = np.zeros(((Nh + 1) * nx, Nh * nu))
        Phi[:nx] = np.eye(nx)
        for k in range(Nh):
            Phi[(k + 1) * nx:(k + 2) * nx] = Ad @ Phi[k * nx:(k + 1) * nx]
            G[(k + 1) * nx:(k + 2) * nx] = Ad @ G[k * nx:(k + 1) * nx]
            G[(k + 1) * nx:(k + 2) * nx, k * nu:(k + 1) * nu] = Bd
        Qb = np.zeros(((Nh + 1) * nx, (Nh + 1) * nx))
        Nb = np.zeros(((Nh + 1) * nx, Nh * nu))
        Rb = np.zeros((Nh * nu, Nh * nu))
        for k in range(Nh):
            Qb[k * nx:(k + 1) * nx, k * nx:(k + 1) * nx] = self.Q
            Nb[k * nx:(k + 1) * nx, k * nu:(k + 1) * nu] = self.N
            Rb[k * nu:(k + 1) * nu, k * nu:(k + 1) * nu] = self.R
        Qb[-nx:, -nx:] = self.P
        H = 2.0 * sc * (G.T @ Qb @ G + G.T @ Nb + Nb.T @ G + Rb)
        H = 0.5 * (H + H.T)
        self._F = 2.0 * sc * (Phi.T @ Qb @ G + Phi.T @ Nb).T       # g = F x_0
        # travel at stages 1 ... N: Ct x_k + Dt u_k (no u_N)
        rowsG, rowsE = [], []
        for k in range(1, Nh + 1):
            Gk = Ct @ G[k * nx:(k + 1) * nx]
            if k < Nh:
                Gk = Gk.copy()
                Gk[:, k * nu:(k + 1) * nu] += Dt
            rowsG.append(Gk)
            rowsE.append(Ct @ Phi[k * nx:(k + 1) * nx])
        Am = np.vstack(rowsG) if ng else np.zeros((0, Nh * nu))
        self._E = np.vstack(rowsE) if ng else np.zeros((0, nx))
        self._smax_all = np.tile(smax, Nh)
        # move blocking: U = Mb Ub, one value per block of stages
        blocks = self.move_blocks or [1] * Nh
        Mb = np.zeros((Nh * nu, len(blocks) * nu))
        k = 0
        for b, length in enumerate(blocks):
            for _ in range(length):
                Mb[k * nu:(k + 1) * nu, b * nu:(b + 1) * nu] = np.eye(nu)
                k += 1
        self._Mb = Mb
        H = Mb.T @ H @ Mb
        H = 0.5 * (H + H.T)
        self._F = Mb.T @ self._F
        Am = Am @ Mb
        Hdm = ca.DM(H)
        Adm = ca.sparsify(ca.DM(Am)) if ng else ca.DM(0, Mb.shape[1])
        self._qp = ca.conic("mpc_qp", self.solver, {"h": Hdm.sparsity(), "a": Adm.sparsity()},
                            self._solver_options(solver_options, {}))
        self._lbx = np.tile(-umax, len(blocks))
        self._ubx = np.tile(umax, len(blocks))
        self._args = {"h": Hdm, "a": Adm, "lbx": ca.DM(self._lbx), "ubx": ca.DM(self._ubx)}

    def solve(self, xr: ArrayLike) -> tuple[np.ndarray, dict[str, Any]]:
        """The optimal input sequence from the reduced state ``xr``.

        Returns
        -------
        u : numpy.ndarray, shape (N, nu)
            Forces (N) over the horizon.
        stats : dict
            The conic plugin's statistics (``success``, ``return_status``, times).

        Raises
        ------
        SolverError
            The QP is infeasible or the solver failed (the limits cannot be held from
            ``xr`` with the available forces).
        """
        xr = np.asarray(xr, dtype=float).ravel()
        nx, nu = self._nx, self._nu
        tic = time.perf_counter()
        if self.formulation == "sparse":
            lbx, ubx = self._lbx.copy(), self._ubx.copy()
            lbx[:nx] = xr
            ubx[:nx] = xr
            sol = self._qp(lbx=lbx, ubx=ubx, **self._args)
        else:
            ex = self._E @ xr
            sol = self._qp(g=self._F @ xr, lba=-self._smax_all - ex, uba=self._smax_all - ex,
                           **self._args)
        wall = time.perf_counter() - tic
        st = self._qp.stats()
        self.timing["calls"] += 1
        self.timing["total_s"] += wall
        self.timing["solver_s"] += _solver_time(st)
        if not st.get("success", False):
            raise SolverError(f"the MPC QP ({self.solver}) failed (status "
                              f"{st.get('return_status', st.get('unified_return_status'))}):"
                              f" infeasible, i.e. the force limits {self.force_limits} N "
                              f"cannot hold the stroke limits {self.stroke_limits} m from "
                              f"this state, or the solver did not converge",
                              status=str(st.get("return_status")), stats=dict(st))
        v = np.asarray(sol["x"]).ravel()
        if self.formulation == "sparse":
            u = np.array([v[k * (nx + nu) + nx:k * (nx + nu) + nx + nu]
                          for k in range(self.horizon)])
        else:
            u = (self._Mb @ v).reshape(self.horizon, nu)
        return u, st

    def __call__(self, xk, m):
        xk = np.asarray(xk, dtype=float).ravel()
        m = np.asarray(m, dtype=float).ravel()
        nz = self._nz
        xr = self.projection @ np.concatenate([m[:nz], xk])
        u, _ = self.solve(xr)
        xn = self._fA @ xk + self._fB @ m[nz:] if xk.size else xk
        return u[0], xn


def _solver_time(st):
    """The plugin's own solve time (s) from CasADi's statistics."""
    for key in ("t_wall_solver", "t_proc_solver"):
        if key in st:
            return float(st[key])
    return float(st.get("t_wall_total", 0.0))


def mpc(plant: ControlPlant, *, performance: Mapping, control_weight: float = 1.0,
        control_scales: Mapping | None = None, sample_time: float = 0.02,
        horizon: float = 2.0, order: int | None = None, force_limits: Mapping | None = None,
        stroke_limits: Mapping | None = None, solver: str = "daqp",
        formulation: str | None = None, move_blocks: Sequence[int] | None = None,
        solver_options: Mapping | None = None) -> Controller:
    """Linear MPC with force and stroke constraints on a weighted control plant.

    Parameters
    ----------
    plant : ControlPlant
        Weighted with ``keep=True`` (as for :func:`passenger_ocp.control.lqr`); the
        travel output of each stroke-limited control (``plant.travel``) must be among its
        outputs.
    performance, control_weight, control_scales : keyword-only
        The cost, as for :func:`passenger_ocp.control.lqr`.
    sample_time : float, keyword-only
        ``Ts`` (s).
    horizon : float, keyword-only
        Prediction horizon (s); ``N = round(horizon / Ts)`` stages.
    order : int, optional, keyword-only
        Order of the reduced prediction model; default the smallest whose balanced
        truncation bound ``2 sum(discarded hsv)`` is at most 2 % of the largest Hankel
        singular value (of the scaled channels).
    force_limits : mapping, optional, keyword-only
        ``{control: F}`` (N), at most the actuator's ``max_force`` (default that).
    stroke_limits : mapping, optional, keyword-only
        ``{control: s}`` (m), default each actuator's ``max_stroke``; ``None`` as a value
        drops a control's stroke constraint.
    solver : str, keyword-only
        CasADi conic plugin: ``daqp`` (default; dense active set on the condensed QP),
        ``hpipm`` (interior point on the sparse QP), ``qpoases``, ``osqp``, ``proxqp``,
        ``qrqp``.
    formulation : str, optional, keyword-only
        ``'sparse'`` (states and inputs as variables, the stage structure; hpipm's) or
        ``'condensed'`` (states eliminated, ``N nu`` dense variables); default sparse for
        hpipm, condensed otherwise.
    move_blocks : sequence of int, optional, keyword-only
        Condensed only: stages per block of constant input, summing to ``N`` (e.g.
        ``[1, 1, 2, 4, 8, 16, 68]``): fewer QP variables, at the price of optimality (the
        equivalence with the discrete LQR holds only without blocking). Default: none.
    solver_options : mapping, optional, keyword-only
        Extra options of the plugin.

    Returns
    -------
    Controller
        ``name='mpc'``, ``sys``: the unconstrained law (discrete, ``dt = Ts``),
        ``step``: the :class:`MPCLaw`; ``report``: ``order``, ``hsv``, ``error_bound``,
        ``horizon`` (stages), ``sample_time``, ``K``, ``force_limits``,
        ``stroke_limits``, ``solver``.

    Raises
    ------
    ParameterError
        Bad weights, sample time or horizon; a force limit above what the actuator can
        apply or without any limit; a stroke limit that is not positive; an unavailable
        solver.
    SignalError
        Unknown signals, a travel output the plant does not have.
    """
    import control
    import scipy.linalg as sla

    from .lqr import _cost_matrices
    from .weighting import iso_filter

    _check_controls(plant)
    Ts = finite_number("sample_time", sample_time, positive=True)
    T_h = finite_number("horizon", horizon, positive=True)
    Nh = int(round(T_h / Ts))
    if Nh < 1 or abs(Nh * Ts - T_h) > 1e-9 * T_h:
        raise ParameterError(f"horizon {T_h:g} s must be a whole number (>= 1) of sample "
                             f"times {Ts:g} s")
    if solver not in _SOLVERS:
        raise ParameterError(f"solver must be one of {', '.join(_SOLVERS)}, got {solver!r}")
    if formulation is None:
        formulation = "sparse" if solver == "hpipm" else "condensed"
    if formulation not in ("sparse", "condensed"):
        raise ParameterError(f"formulation must be 'sparse' or 'condensed', got "
                             f"{formulation!r}")
    if solver == "hpipm" and formulation != "sparse":
        raise ParameterError("hpipm solves the sparse (stage-wise) QP: formulation='sparse'")
    blocks = None
    if move_blocks is not None:
        blocks = [int(b) for b in move_blocks] if all(
            isinstance(b, (int, np.integer)) and not isinstance(b, bool) and b >= 1
            for b in move_blocks) else None
        if blocks is None or sum(blocks) != Nh:
            raise ParameterError(f"move_blocks must be positive integers (stages per block) "
                                 f"summing to the {Nh} stages of the horizon, got "
                                 f"{move_blocks!r}")
        if formulation != "condensed":
            raise ParameterError("move_blocks needs formulation='condensed' (a solver other "
                                 "than hpipm)")
    if not ca.has_conic(solver):
        raise ParameterError(f"the CasADi conic plugin {solver!r} is not available in "
                             f"this CasADi build")
    Q, R, Nc, fu, scales = _cost_matrices(plant, performance, control_weight, control_scales)
    controls = list(plant.controls)
    # limits
    given_f = {plant.resolve(c): v for c, v in dict(force_limits or {}).items()}
    umax = []
    for c in controls:
        lim = plant.limits.get(c)
        fmax = None if lim is None else lim.max_force
        if c in given_f:
            F = finite_number(f"the force limit of {c!r}", given_f[c], positive=True)
            if fmax is not None and F > fmax:
                raise ParameterError(f"force limit {F:g} N of {c!r} is infeasible: its "
                                     f"actuator saturates at {fmax:g} N")
        elif fmax is not None:
            F = fmax
        else:
            raise ParameterError(f"control {c!r} has no force limit: give force_limits="
                                 f"{{{c!r}: ...}} (N)")
        umax.append(float(F))
    given_s = {plant.resolve(c): v for c, v in dict(stroke_limits or {}).items()}
    for c in given_s:
        if c not in controls:
            raise SignalError(f"stroke limit of {c!r}: not a control of the plant "
                              f"({', '.join(controls)})")
    travel, smax = [], []
    outs = list(plant.outputs)
    for c in controls:
        lim = plant.limits.get(c)
        if c in given_s:
            if given_s[c] is None:
                continue
            s = finite_number(f"the stroke limit of {c!r}", given_s[c], positive=True)
        elif lim is not None and lim.max_stroke is not None:
            s = lim.max_stroke
        else:
            continue
        tname = plant.travel.get(c)
        if tname is None or tname not in outs:
            raise SignalError(f"the stroke of {c!r} is its travel {tname!r}, which is not an "
                              f"output of the plant: add it to outputs=[...]")
        travel.append(c)
        smax.append(float(s))
    # the plant and its reduction
    s_ = plant.sys
    nd = len(plant.disturbances)
    A = np.asarray(s_.A, dtype=float)
    B = np.asarray(s_.B, dtype=float)
    C = np.asarray(s_.C, dtype=float)
    D = np.asarray(s_.D, dtype=float)
    perf_idx = [outs.index(n) for n in scales]
    tr_idx = [outs.index(plant.travel[c]) for c in travel]
    Cb = np.vstack([C[perf_idx] / np.array([scales[n] for n in scales])[:, None],
                    C[tr_idx] / np.array(smax).reshape(-1, 1)]) if tr_idx else \
        C[perf_idx] / np.array([scales[n] for n in scales])[:, None]
    Bb = np.hstack([B[:, :nd], B[:, nd:] * np.asarray(fu)])
    n = A.shape[0]
    if order is None:
        _, _, hsv = balancing_projection(A, Bb, Cb, 1)
        tail = np.concatenate([np.cumsum(hsv[::-1])[::-1], [0.0]])
        order = int(np.flatnonzero(2.0 * tail <= 0.02 * hsv[0])[0])
        order = max(order, 1)
    T, W, hsv = balancing_projection(A, Bb, Cb, order)
    tail = float(np.sum(hsv[order:]))
    Ar, Bur = W.T @ A @ T, W.T @ B[:, nd:]
    # zero-order hold
    M = sla.expm(np.block([[Ar, Bur], [np.zeros((len(controls), order + len(controls)))]])
                 * Ts)
    Ad, Bd = M[:order, :order], M[:order, order:]
    Qd, Rd, Nd = Ts * (T.T @ Q @ T), Ts * R, Ts * (T.T @ Nc)
    Qd = 0.5 * (Qd + Qd.T)
    K, P, _ = control.dlqr(Ad, Bd, Qd, Rd, Nd)
    K, P = np.asarray(K), np.asarray(P)
    if np.max(np.abs(np.linalg.eigvals(Ad - Bd @ K))) >= 1.0:
        raise ParameterError("the discrete LQR of the reduced model is not stabilizing: "
                             "increase the order")
    Ct = C[tr_idx] @ T if tr_idx else np.zeros((0, order))
    Dt = D[tr_idx][:, nd:] if tr_idx else np.zeros((0, len(controls)))
    # the filter copies, ZOH-discretized, driven by the measured signals
    nz = plant.basis.shape[1]
    filt = [iso_filter(sig, w, k=k, high_pass=hp, low_pass=lp)
            for sig, (w, k, hp, lp) in plant.weightings.items()]
    nw = sum(f.nstates for f in filt)
    if nz + nw != n:
        raise SignalError(f"the plant's states ({n}) are not its model part ({nz}) plus its "
                          f"weighting filters ({nw})")
    sig = list(plant.weightings)
    missing = [q for q in sig if q not in outs]
    if missing:
        raise SignalError(f"the weighted signals {', '.join(missing)} are not outputs of the "
                          f"plant: weight them with keep=True")
    Af = np.zeros((nw, nw))
    Bf = np.zeros((nw, len(sig)))
    i = 0
    for j, f in enumerate(filt):
        k_ = f.nstates
        Af[i:i + k_, i:i + k_] = np.asarray(f.A)
        Bf[i:i + k_, j] = np.asarray(f.B).ravel()
        i += k_
    if nw:
        Mf = sla.expm(np.block([[Af, Bf], [np.zeros((len(sig), nw + len(sig)))]]) * Ts)
        Afd, Bfd = Mf[:nw, :nw], Mf[:nw, nw:]
    else:
        Afd, Bfd = np.zeros((0, 0)), np.zeros((0, len(sig)))
    Wt = W.T
    law = MPCLaw(dict(Ad=Ad, Bd=Bd, Q=Qd, R=Rd, N=Nd, P=P, K=K, Ct=Ct, Dt=Dt, umax=umax,
                      smax=smax, projection=Wt, nz=nz, filt_A=Afd, filt_B=Bfd, Ts=Ts,
                      horizon=Nh, solver=solver, solver_options=solver_options,
                      formulation=formulation, controls=controls, travel=travel,
                      move_blocks=blocks))
    KW = K @ Wt
    meas = [f"z_{i}" for i in range(nz)] + sig
    ksys = control.ss(Afd, _with_z_columns(Bfd, nz), -KW[:, nz:],
                      np.hstack([-KW[:, :nz], np.zeros((len(controls), len(sig)))]), Ts,
                      inputs=meas, outputs=controls,
                      states=[f"{f.name}_{x}" for f in filt for x in f.state_labels],
                      name="mpc")
    report = {"order": order, "full_order": n, "hsv": hsv,
              "error_bound": 2.0 * tail, "horizon": Nh, "sample_time": Ts, "K": K,
              "P": P, "force_limits": dict(law.force_limits),
              "stroke_limits": dict(law.stroke_limits), "solver": solver,
              "performance": dict(scales), "control_scales": dict(zip(controls, fu)),
              "control_weight": float(control_weight)}
    return Controller(ksys, tuple(meas), tuple(controls), "mpc", report, plant, step=law)


def _with_z_columns(Bfd, nz):
    """``[0, Bfd]``: the filter copies do not see the ``z`` measurements."""
    return np.hstack([np.zeros((Bfd.shape[0], nz)), Bfd])
