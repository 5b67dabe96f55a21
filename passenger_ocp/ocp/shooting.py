"""Direct single shooting with CVODES forward sensitivities, for designs with few variables.

:class:`SingleShooting` is a time-domain :class:`~passenger_ocp.ocp.transcription.Transcription`
whose only decision variables are the design variables (and, optionally, the
equilibrium unknowns): every scenario is one CVODES integration of the plant's NLP
dynamics from the design's equilibrium over the whole horizon, with the objective's
integrand as quadratures. The objective and the path constraints on the integrator's
output grid are functions of the design alone; their derivatives come from CVODES
forward sensitivities, one direction per decision variable.

Each distinct design is integrated once: the integration (and, at IPOPT's accepted
iterates, the integration with sensitivities) is shared by the objective, the
constraints and their derivatives (:class:`SensitivityCache`).
Why and when this beats collocation: ``docs/ocp.md``.

Example
-------
>>> from passenger_ocp.ocp import SingleShooting, seat_problem, solve
>>> r = solve(seat_problem(), SingleShooting())                       # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError, SolverError
from ._checks import choice, flag, int_at_least
from .transcription import (ScenarioBlock, ScenarioNLP, TimeDomainTranscription,
                            TranscribedProblem, design_block, input_expression)

if TYPE_CHECKING:
    from .options import IpoptOptions
    from .plants import Plant
    from .problem import DesignProblem
    from .scenarios import Scenario
    from .transcription import DesignBlock, ScenarioContext

__all__ = ["SingleShooting", "ShootingProblem", "SensitivityCache", "AUTO_COMPILE_MIN_STATES"]

_HESSIANS = ("limited-memory", "exact")
_EQUILIBRIA = ("rootfinder", "equations")

#: Smallest plant state dimension for which ``compiled='auto'`` compiles (the passenger
#: plants have 83 states and more; small ODE plants do not pay back the compile time).
AUTO_COMPILE_MIN_STATES = 20

#: Default largest CVODES step of the NLP's integrations, in samples of the scenario.
MAX_STEP_SAMPLES = 10


def _positive_or_none(name, v):
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
            or v <= 0:
        raise ParameterError(f"{name} must be a positive number or None, got {v!r}")
    return float(v)


@dataclasses.dataclass(eq=False)
class ShootingBlock(ScenarioBlock):
    """A scenario of :class:`SingleShooting`: no state variables; its integration.

    Attributes (besides :class:`~passenger_ocp.ocp.transcription.ScenarioBlock`'s)
    ----------
    integrator : casadi.Function
        CVODES over the output grid ``times[1:]``: ``(x0, p=[theta; r]) -> (xf, qf)``.
    xf, qf : casadi.MX
        Its symbolic call in the NLP (states and quadratures at the output grid).
    X : casadi.MX
        States at every output time, the start included (nx x n_points).
    trajectory_fn : casadi.Function
        ``w -> X`` (through the :class:`SensitivityCache`).
    """

    integrator: ca.Function = None
    xf: ca.MX = None
    qf: ca.MX = None
    X: ca.MX = None
    trajectory_fn: ca.Function = None


@dataclasses.dataclass(eq=False)
class ShootingProblem(TranscribedProblem):
    """A :class:`~passenger_ocp.ocp.transcription.TranscribedProblem` of
    :class:`SingleShooting`: trajectories come from integrating the design in ``w``.

    Attributes
    ----------
    cache : SensitivityCache
        The integrations shared by the NLP's functions (counts and times in
        ``DesignResult.stats['single_shooting']``).
    """

    cache: object = None

    def trajectory(self, w: ArrayLike, block_index: int) -> tuple[np.ndarray, np.ndarray]:
        """``(times, X)``: the NLP's integration of design ``w`` on the output grid."""
        b = self.blocks[block_index]
        X = np.asarray(b.trajectory_fn(np.asarray(w, dtype=float)))
        return b.times, X.T

    def extra_stats(self, backoff: Mapping[str, tuple[float, float]]) -> dict[str, Any]:
        """``{'single_shooting': SensitivityCache.stats()}``."""
        return {"single_shooting": self.cache.stats()} if self.cache is not None else {}



class SensitivityCache(ca.Callback):
    """``y(w)`` and its Jacobian as a CasADi function that integrates each design once.

    ``F: w -> y`` (plain integrations) and ``J: w -> (y, dy/dw)`` (integrations with
    forward sensitivities) are evaluated at most once per distinct ``w`` (the last one
    is kept): IPOPT's objective, constraints, gradient and constraint Jacobian at the
    same point share them. CasADi's forward and reverse
    derivatives of this function go through the Jacobian. An integration that fails
    (CVODES error, equilibrium not found) returns NaN, which IPOPT treats as an
    evaluation error (it shortens the step).

    Parameters
    ----------
    name : str
    F, J : casadi.Function
    """

    def __init__(self, name: str, F: ca.Function, J: ca.Function) -> None:
        ca.Callback.__init__(self)
        self.F, self.J = F, J
        self.nw, self.ny = int(F.size1_in(0)), int(F.size1_out(0))
        self._key = self._y = self._jkey = self._jy = self._jac = None
        self.counts = {"evaluations": 0, "sensitivities": 0, "reused": 0, "failures": 0}
        self.times = {"evaluations": 0.0, "sensitivities": 0.0}
        self.cpu = {"evaluations": 0.0, "sensitivities": 0.0}
        self._jac_cb = None
        self.construct(name, {})

    # casadi.Callback interface
    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return "w"

    def get_name_out(self, i: int) -> str:
        return "y"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.nw, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.ny, 1)

    def eval(self, arg: Sequence[ca.DM]) -> list[ca.DM]:
        return [self.value(arg[0])]

    def has_jacobian(self) -> bool:
        return True

    def get_jacobian(self, name: str, inames: Sequence[str], onames: Sequence[str],
                     opts: Mapping[str, Any]) -> ca.Callback:
        self._jac_cb = _CacheJacobian(name, self)
        return self._jac_cb

    # the cache
    @staticmethod
    def _keyof(w):
        return np.asarray(w, dtype=float).ravel().tobytes()

    def value(self, w: ArrayLike | ca.DM) -> ca.DM:
        """``y(w)`` (DM)."""
        key = self._keyof(w)
        if key == self._key:
            self.counts["reused"] += 1
            return self._y
        if key == self._jkey:
            self.counts["reused"] += 1
            return self._jy
        tic, cpu = time.perf_counter(), time.process_time()
        try:
            y = self.F(w)
        except RuntimeError:
            self.counts["failures"] += 1
            y = ca.DM.nan(self.ny, 1)
        self.times["evaluations"] += time.perf_counter() - tic
        self.cpu["evaluations"] += time.process_time() - cpu
        self.counts["evaluations"] += 1
        self._key, self._y = key, y
        return y

    def jacobian(self, w: ArrayLike | ca.DM) -> ca.DM:
        """``dy/dw`` (DM, dense ny x nw)."""
        key = self._keyof(w)
        if key == self._jkey:
            self.counts["reused"] += 1
            return self._jac
        tic, cpu = time.perf_counter(), time.process_time()
        try:
            y, jac = self.J(w)
        except RuntimeError:
            self.counts["failures"] += 1
            y, jac = ca.DM.nan(self.ny, 1), ca.DM.nan(self.ny, self.nw)
        self.times["sensitivities"] += time.perf_counter() - tic
        self.cpu["sensitivities"] += time.process_time() - cpu
        self.counts["sensitivities"] += 1
        self._jkey, self._jy, self._jac = key, y, ca.densify(jac)
        return self._jac

    def stats(self) -> dict[str, float]:
        """Counts, wall times (``t_*``, s) and CPU times (``cpu_*``, s, all threads of the
        process) of the plain and the sensitivity integrations."""
        return {**{f"n_{k}": v for k, v in self.counts.items()},
                **{f"t_{k}": v for k, v in self.times.items()},
                **{f"cpu_{k}": v for k, v in self.cpu.items()}}


class _CacheJacobian(ca.Callback):
    """The Jacobian of a :class:`SensitivityCache`: ``(w, y) -> dy/dw``."""

    def __init__(self, name, owner):
        ca.Callback.__init__(self)
        self.owner = owner
        self.construct(name, {})

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        o = self.owner
        return ca.Sparsity.dense(o.nw, 1) if i == 0 else ca.Sparsity.dense(o.ny, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(self.owner.ny, self.owner.nw)

    def eval(self, arg):
        return [self.owner.jacobian(arg[0])]


@dataclasses.dataclass(frozen=True)
class SingleShooting(TimeDomainTranscription):
    """Direct single shooting: the design variables are the NLP's variables.

    Every scenario is integrated by CVODES (BDF) over its whole horizon from the design's
    equilibrium (moved into the scenario's initial steady motion); the objective's
    integrand runs as CVODES quadratures, the path constraints hold at every point of
    the integrator's output grid (the scenario's samples by default, the grid on which
    the verification checks them), and derivatives come from CVODES forward
    sensitivities, one direction per NLP variable.

    Parameters
    ----------
    hessian : {'limited-memory', 'exact'}
        Hessian of the Lagrangian given to IPOPT (overrides ``IpoptOptions``'
        ``hessian_approximation``): L-BFGS (default), or CasADi's exact second
        derivatives through the integrator and the equilibrium (second-order
        sensitivities, several times the cost of an iteration with L-BFGS).
    equilibrium : {'rootfinder', 'equations'}
        How the design's static equilibrium enters: solved by a Newton rootfinder at
        every evaluation, its derivatives by the implicit-function theorem (default; the
        NLP keeps only the design variables), or posed as NLP equations in extra
        variables as the other transcriptions do (one more sensitivity direction per
        unknown).
    output_step : float, optional
        Spacing (s) of the integrator's output grid, on which the path constraints hold
        (default: the scenario's samples).
    rtol, atol : float
        CVODES tolerances of the NLP's integrations (default 1e-6, 1e-8; the verification
        keeps its own, 1e-8 and 1e-10).
    max_step : float, optional
        Largest CVODES step (s), so that CVODES cannot step over an input event (default:
        10 samples of the scenario; ``math.inf``: unbounded).
    second_order_correction : bool
        CasADi's second-order correction in the Newton matrix of the sensitivity system
        (default False: the nominal Newton matrix serves every direction).
    compiled : bool or 'auto'
        Evaluate the NLP's dynamics and the objective's integrand, and their Jacobians,
        as C code compiled with the system C compiler (:mod:`passenger_ocp.compiled`,
        cached on disk: only the first use on a machine compiles). True: compile
        (without a compiler: a warning, and CasADi's virtual machine); False: CasADi's
        virtual machine; ``'auto'`` (default): compile when a C compiler is found and the
        plant has at least :data:`AUTO_COMPILE_MIN_STATES` states, silently use the
        virtual machine otherwise. The optimum does not depend on the choice.
    acceptable_iter : int
        IPOPT stops after this many consecutive iterations within its acceptable
        tolerance (``IpoptOptions.acceptable_tol``; default 3, at most
        ``IpoptOptions.acceptable_iter``): the NLP's functions carry the integrator's
        error, below which IPOPT's ``tol`` may not be reachable.

    Raises
    ------
    ParameterError
        An option of the wrong type or out of range (the message names the value).

    Example
    -------
    >>> solve(seat_problem(), SingleShooting(hessian="limited-memory"))     # doctest: +SKIP
    """

    hessian: str = "limited-memory"
    equilibrium: str = "rootfinder"
    output_step: float | None = None
    rtol: float = 1e-6
    atol: float = 1e-8
    max_step: float | None = None
    second_order_correction: bool = False
    compiled: bool | str = "auto"
    acceptable_iter: int = 3

    def __post_init__(self):
        choice("hessian", self.hessian, _HESSIANS)
        choice("equilibrium", self.equilibrium, _EQUILIBRIA)
        _positive_or_none("output_step", self.output_step)
        if self.max_step != math.inf:
            _positive_or_none("max_step", self.max_step)
        for n in ("rtol", "atol"):
            v = getattr(self, n)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or not 0 < v < 1:
                raise ParameterError(f"{n} must be a tolerance in (0, 1), got {v!r}")
        flag("second_order_correction", self.second_order_correction)
        if self.compiled != "auto":
            if isinstance(self.compiled, str):
                raise ParameterError(f"compiled must be True, False or 'auto', got "
                                     f"{self.compiled!r}")
            flag("compiled", self.compiled)
        int_at_least("acceptable_iter", self.acceptable_iter, 1)

    transcribed_class = ShootingProblem
    lift_averages = False

    def compiles(self, plant: Plant) -> bool:
        """Whether the NLP's functions are compiled for ``plant`` (see ``compiled``).

        Parameters
        ----------
        plant : Plant

        Returns
        -------
        bool
            ``compiled`` itself when it is a bool; for ``'auto'``, whether ``plant`` has
            at least :data:`AUTO_COMPILE_MIN_STATES` states and a C compiler is found.
        """
        if self.compiled != "auto":
            return self.compiled
        from ..compiled import compiler

        return plant.nx >= AUTO_COMPILE_MIN_STATES and compiler() is not None

    # ---- the interface ------------------------------------------------------------------
    def solver_options(self, options: IpoptOptions) -> dict[str, Any]:
        opts = options.to_casadi()
        opts["ipopt.hessian_approximation"] = ("limited-memory"
                                               if self.hessian == "limited-memory"
                                               else "exact")
        opts["ipopt.acceptable_iter"] = min(int(opts.get("ipopt.acceptable_iter", 15)),
                                            self.acceptable_iter)
        return opts

    def make_design_block(self, problem: DesignProblem) -> DesignBlock:
        db = design_block(problem)
        if self.equilibrium == "equations":
            return db
        eqb, nd = db.eq, db.n_design
        if eqb.nw:
            ws = ca.MX.sym("w_eq", eqb.nw)
            pp = ca.MX.sym("p", db.P.numel())
            res = eqb.fun(ws * ca.DM(eqb.w_scale), pp)[1]
            if res.numel() != eqb.nw:
                raise ParameterError(f"equilibrium='rootfinder' needs as many equilibrium "
                                     f"equations as unknowns; the plant's block has "
                                     f"{res.numel()} equations for {eqb.nw} unknowns (use "
                                     "equilibrium='equations')")
            G = ca.Function("equilibrium_residual", [ws, pp], [res])
            rf = ca.rootfinder("equilibrium", "newton", G,
                               {"abstol": 1e-12, "max_iter": 50, "error_on_fail": True})
            w_star = rf(ca.DM(eqb.w0 / eqb.w_scale), db.P)
            x_eq = eqb.fun(w_star * ca.DM(eqb.w_scale), db.P)[0]
        else:
            x_eq = eqb.fun(ca.MX(0, 1), db.P)[0]
        return dataclasses.replace(db, we=ca.MX.sym("w_eq", 0), g_eq=ca.MX(0, 1),
                                   lbw=db.lbw[:nd], ubw=db.ubw[:nd], w0=db.w0[:nd],
                                   x_eq=x_eq)

    def output_times(self, scenario: Scenario) -> np.ndarray:
        """Times of the integrator's output grid of ``scenario`` (s), its start included."""
        t = np.asarray(scenario.t, dtype=float)
        if self.output_step is None:
            return t
        n = max(1, int(math.ceil(scenario.duration / self.output_step - 1e-9)))
        return np.linspace(t[0], t[-1], n + 1)

    def integrator_options(self, scenario: Scenario) -> dict[str, Any]:
        """The CVODES options of the NLP's integration of ``scenario``."""
        hmax = self.max_step if self.max_step is not None \
            else MAX_STEP_SAMPLES * float(np.min(np.diff(scenario.t)))
        opts = {"reltol": self.rtol, "abstol": self.atol, "max_num_steps": 1000000,
                "expand": True, "quad_err_con": True,
                "second_order_correction": self.second_order_correction}
        if hmax != math.inf:
            opts["max_step_size"] = hmax
        return opts

    def scenario_nlp(self, ctx: ScenarioContext) -> ScenarioNLP:
        plant, sc = ctx.plant, ctx.scenario
        nx, nth = plant.nx, plant.ntheta
        expr = ctx.objective
        Lf, sigf = expr.integrand, ctx.signals
        nr = ctx.r_obj.numel()
        times = self.output_times(sc)
        rhs, opts = ctx.rhs, self.integrator_options(sc)
        if self.compiles(plant):
            from ..compiled import compiled_or_none

            crhs, cLf = compiled_or_none(rhs, stacklevel=3), compiled_or_none(Lf, stacklevel=3)
            if crhs is not None and cLf is not None:
                rhs, Lf = crhs, cLf
                opts["expand"] = False
        x = ca.MX.sym("x", nx)
        t = ca.MX.sym("t")
        th = ca.MX.sym("theta", nth)
        r = ca.MX.sym("r", nr)
        u = input_expression(sc, t)
        dae = {"x": x, "t": t, "p": ca.vertcat(th, r), "ode": rhs(x, u, th),
               "quad": Lf(x, u, th, r)[0]}
        integ = ca.integrator(f"shooting_{sc.name}", "cvodes", dae, float(times[0]),
                              list(map(float, times[1:])), opts)
        # the initial design, numerically: the objective's scale, and a check that the
        # integration works before IPOPT starts
        try:
            o0 = integ(x0=ctx.x0, p=np.concatenate([ctx.theta0, ctx.r0]))
        except RuntimeError as err:
            raise SolverError(f"scenario {sc.name!r}: the CVODES integration of the initial "
                              f"design failed ({err})", status="initial_guess_diverged") from err
        Q0 = np.asarray(o0["qf"])[:, -1]
        if not (np.all(np.isfinite(np.asarray(o0["xf"]))) and np.all(np.isfinite(Q0))):
            raise SolverError(f"scenario {sc.name!r}: the integration of the initial design "
                              "is not finite", status="initial_guess_diverged")
        o = integ(x0=ctx.x0_sym, p=ca.vertcat(ctx.theta, ctx.r_obj))
        xf, qf = o["xf"], o["qf"]
        n_out = times.size - 1
        U = ca.DM(sc.input_at(times[1:]).T)
        cs = sigf.map(n_out)(xf, U, ctx.theta) if sigf is not None else ca.MX(0, n_out)
        gc, lc, uc, layout, cmax, cmin = ctx.path_constraints(ctx.x0_sym, cs)
        kinds = np.ones(times.size, dtype=int)
        kinds[[0, -1]] = 0
        blk = ShootingBlock(scenario=sc, times=times, kinds=kinds, x_ref=ctx.x0.copy(),
                            S=np.ones(nx), z_guess=np.zeros((0, 0)), offset=ctx.offset,
                            n_var=0, Q0=Q0, integrator=integ, xf=xf, qf=qf,
                            X=ca.horzcat(ctx.x0_sym, xf))
        return ScenarioNLP(blk, ca.MX.sym(f"z_{sc.name}", 0), gc, lc, uc, qf[:, -1], cmax,
                           cmin, layout)

    def build(self, problem: DesignProblem) -> ShootingProblem:
        tp = super().build(problem)
        tic = time.perf_counter()
        w = tp.nlp["x"]
        nodes = [n for b in tp.blocks for n in (b.xf, b.qf)]
        ysym = ca.vertcat(*[ca.vec(n) for n in nodes])
        cache = SensitivityCache(
            "shooting", ca.Function("shooting_outputs", [w], [ysym], ["w"], ["y"]),
            ca.Function("shooting_sensitivities", [w], [ysym, ca.jacobian(ysym, w)],
                        ["w"], ["y", "jac"]))
        y = cache(w)
        pieces, k = [], 0
        for n in nodes:
            pieces.append(ca.reshape(y[k:k + n.numel()], n.size1(), n.size2()))
            k += n.numel()

        def sub(ex):
            return ca.graph_substitute(ex, nodes, pieces)

        f_sym, g_sym = tp.nlp["f"], tp.nlp["g"]
        f, g = sub([f_sym, g_sym])
        tp.nlp = {"x": w, "f": f, "g": g}
        names = tp.eval_fn.name_out()
        outs = sub([tp.eval_fn(w=w)[n] for n in names])
        tp.eval_fn = ca.Function("evaluate", [w], outs, ["w"], names)
        for b in tp.blocks:
            b.trajectory_fn = ca.Function(f"trajectory_{b.scenario.name}", [w], [sub([b.X])[0]])
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", g.numel())
        pp = ca.MX.sym("p", 0)
        if self.hessian == "exact":
            L = lam_f * f_sym + ca.dot(lam_g, g_sym)
            H = ca.triu(ca.hessian(L, w)[0])
            tp.hess_lag = ca.Function("nlp_hess_l", [w, pp, lam_f, lam_g], [H],
                                      ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        tp.cache = cache
        tp.sizes["output_points_per_scenario"] = [int(b.times.size) for b in tp.blocks]
        tp.sizes["sensitivity_directions"] = int(w.numel())
        tp.build_time += time.perf_counter() - tic
        return tp
