"""Transcriptions: one interface, one subclass per direct method.

A :class:`Transcription` turns a problem into a nonlinear program,
``transcription.build(problem) -> TranscribedProblem``, names the IPOPT options it needs
(:meth:`Transcription.solver_options`) and the rule by which a verified run is compared
with the NLP's constraint bounds (:meth:`Transcription.constraint_extremes`).
:func:`passenger_ocp.ocp.solve` uses nothing else, so a new method is a new subclass.

Subclasses: :class:`MultipleShooting` and :class:`Collocation` (this module, time domain),
:class:`~passenger_ocp.ocp.frequency.FrequencyDomain` (stationary random roads) and
:class:`~passenger_ocp.ocp.speed.SpaceCollocation` (speed profiles, distance domain).

The time-domain transcriptions share the NLP's layout (see ``docs/ocp.md``): the design
variables (log or linear scaled), the equilibrium unknowns of the plant's
:class:`~passenger_ocp.ocp.plants.EquilibriumBlock`, and per scenario the scaled states
``z`` with ``x = x_ref + S z``; the objective is the weighted sum over scenarios of each
scenario's :class:`~passenger_ocp.ocp.objectives.ObjectiveExpression`, divided by its
value at the initial guess.
"""

from __future__ import annotations

import abc
import dataclasses
import math
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError, SolverError
from ._checks import choice, flag, int_at_least
from .collocation import CollocationGrid, lagrange_basis, refinement_points, state_scaling
from .problem import DesignProblem

if TYPE_CHECKING:
    from .options import IpoptOptions
    from .result import ConstraintReports, DesignVerification
    from .scenarios import Scenario

__all__ = ["Transcription", "TranscribedProblem", "BoundRows", "OptimizerValues",
           "MultipleShooting", "Collocation", "design_block", "input_expression", "metric_rows"]


class Transcription(abc.ABC):
    """Interface of the transcriptions (options objects with a ``build`` method).

    Subclasses implement :meth:`build` and may override :meth:`solver_options` and
    :meth:`constraint_extremes`.
    """

    @abc.abstractmethod
    def build(self, problem: DesignProblem) -> TranscribedProblem:
        """Transcribe ``problem``; returns a :class:`TranscribedProblem`.

        Raises
        ------
        ParameterError
            A problem this transcription cannot transcribe.
        """

    def solver_options(self, options: IpoptOptions) -> dict[str, Any]:
        """The ``nlpsol`` options of IPOPT for this transcription: ``options.to_casadi()``
        plus what the method needs (e.g. a Hessian approximation)."""
        return options.to_casadi()

    def constraint_extremes(self, values: ArrayLike, t: ArrayLike,
                            window: tuple[float, float] | None) -> tuple[float, float]:
        """The verification rule: ``(low, high)`` of a verified constraint signal
        ``values`` sampled at ``t`` (s), to be compared with the constraint's bounds.
        Default: the extremes of the whole run (``window`` is not used)."""
        values = np.asarray(values, dtype=float)
        return float(values.min()), float(values.max())


@dataclasses.dataclass(frozen=True)
class BoundRows:
    """Where the bounds of one verified constraint sit in the NLP (for the back-off).

    Attributes
    ----------
    kind : {'g', 'x'}
        Rows of the constraint vector ``g`` or of the decision variables ``x``.
    rows : numpy.ndarray
        The rows.
    lower, upper : float or None
        The constraint's bounds (its own unit).
    scale, offset : float
        The NLP's value is ``(value - offset) / scale``.
    size : float, optional
        Magnitude of the constrained quantity for the back-off's tolerances (default
        ``max(|bound|, 1e-3)`` of each bound).
    """

    kind: str
    rows: np.ndarray
    lower: float | None
    upper: float | None
    scale: float = 1.0
    offset: float = 0.0
    size: float | None = None


@dataclasses.dataclass(frozen=True, eq=False)
class OptimizerValues:
    """The NLP's values at a point ``w`` (:meth:`TranscribedProblem.evaluate`).

    Attributes
    ----------
    objective : float
        Weighted sum over scenarios (unscaled).
    per_scenario : numpy.ndarray
        Each scenario's objective.
    parts : numpy.ndarray, shape (n_scenarios, n_parts)
        The objective's named components per scenario.
    p : numpy.ndarray
        The plant's parameter vector.
    x_eq : numpy.ndarray
        The equilibrium state in ``w``.
    extremes : dict
        ``{(scenario, constraint): (min, max)}`` on the transcription's grid.
    """

    objective: float
    per_scenario: np.ndarray
    parts: np.ndarray
    p: np.ndarray
    x_eq: np.ndarray
    extremes: dict


@dataclasses.dataclass(eq=False)
class ScenarioBlock:
    """The states of one scenario in the NLP vector.

    Attributes
    ----------
    scenario : Scenario
    times : numpy.ndarray
        Times of the state variables (nodes and collocation points).
    kinds : numpy.ndarray
        0 = node, 1 = collocation point.
    x_ref, S : numpy.ndarray
        ``x = x_ref + S z``.
    z_guess : numpy.ndarray, shape (nx, n_points)
    offset, n_var : int
        Position and number of the block's variables in ``w``.
    Q0 : numpy.ndarray
        The objective's quadratures over the horizon at the initial guess.
    J0 : float
        The scenario's objective at the initial guess (set by the shared assembly).
    substeps : int or None
        Integrator steps per interval (multiple shooting).
    consistent_guess : bool
        The initial guess satisfies the discretized dynamics (collocation: False when a
        per-element Newton solve failed and the CVODES values were kept).
    """

    scenario: object
    times: np.ndarray
    kinds: np.ndarray
    x_ref: np.ndarray
    S: np.ndarray
    z_guess: np.ndarray
    offset: int
    n_var: int
    Q0: np.ndarray
    J0: float = float("nan")
    substeps: int | None = None
    consistent_guess: bool = True


@dataclasses.dataclass(eq=False)
class TranscribedProblem:
    """An NLP built from a problem by a transcription, and how to read it back.

    Attributes
    ----------
    problem, transcription
    nlp : dict
        ``{'x', 'f', 'g'}`` (CasADi MX) for ``nlpsol``; ``f`` is the objective divided by
        ``J_scale``.
    w0, lbw, ubw, lbg, ubg : numpy.ndarray
        Initial guess and bounds.
    sizes : dict
        Number of variables and constraints.
    build_time : float
        Wall time of the transcription (s), including the initial-guess simulation.
    J0, J_scale : float
        Objective (unscaled) at the initial guess, and the NLP's objective scale.
    eval_fn : casadi.Function
        ``w -> (J, J_scenarios, parts, p, x_eq, cmax, cmin)`` (named outputs).
    parameter_fn : casadi.Function
        ``w -> p``.
    part_names : tuple of str
        Names of the objective's components.
    equilibrium_description : str
    blocks : list of ScenarioBlock
    backoff_rows : dict
        ``{(scenario, constraint): BoundRows}`` of every constraint the back-off can move.
    hess_lag : casadi.Function or None
        A custom Hessian of the Lagrangian (Gauss-Newton) for ``nlpsol``.
    """

    problem: object
    transcription: object
    nlp: dict
    w0: np.ndarray
    lbw: np.ndarray
    ubw: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    sizes: dict
    build_time: float
    J0: float
    J_scale: float
    eval_fn: ca.Function
    parameter_fn: ca.Function = None
    part_names: tuple = ()
    equilibrium_description: str = ""
    blocks: list = dataclasses.field(default_factory=list)
    eq_block: object = None
    n_design: int = 0
    constraint_names: tuple = ()
    objective_names: tuple = ()
    backoff_rows: dict = dataclasses.field(default_factory=dict)
    hess_lag: ca.Function = None

    #: What the NLP's solution is called in messages.
    what = "design"

    @property
    def scenario_names(self) -> tuple[str, ...]:
        """Names of the scenarios, in the NLP's order."""
        return tuple(sc.name for sc in self.problem.scenarios)

    @property
    def scenario_weights(self) -> np.ndarray:
        """Weights of the scenarios in the objective."""
        return np.array([sc.weight for sc in self.problem.scenarios], dtype=float)

    # ---- reading the NLP back ----------------------------------------------------------
    def design_values(self, w: ArrayLike) -> dict[str, float]:
        """``{name: value}`` of the design variables in the NLP vector ``w``."""
        p = np.asarray(self.parameter_fn(w)).ravel()
        pl = self.problem.plant
        return {v.name: float(p[pl.p_names.index(v.name)]) for v in self.problem.variables}

    def decode(self, w: ArrayLike) -> Any:
        """The design in ``w`` (what :meth:`verify` simulates): the design-variable values."""
        return self.design_values(w)

    @property
    def initial_design(self) -> dict[str, Any]:
        """The design the NLP starts from."""
        return {v.name: v.initial for v in self.problem.variables}

    def parameters(self, design: Mapping[str, Any]) -> dict[str, float]:
        """``{name: value}`` of the design variables of ``design``."""
        return dict(design)

    def profile(self, w: ArrayLike) -> dict[str, np.ndarray] | None:
        """A trajectory-design's profile in ``w`` (None for parameter designs)."""
        return None

    def evaluate(self, w: ArrayLike) -> OptimizerValues:
        """The NLP's values at ``w``: an :class:`OptimizerValues`."""
        out = self.eval_fn(w=w)
        pb = self.problem
        cmax, cmin = np.asarray(out["cmax"]), np.asarray(out["cmin"])
        ext = {}
        for k, sc in enumerate(pb.scenarios):
            for i, c in enumerate(pb.constraints):
                ext[(sc.name, c.name)] = (float(cmin[i, k]), float(cmax[i, k]))
        return OptimizerValues(float(out["J"]), np.asarray(out["J_scenarios"]).ravel(),
                               np.asarray(out["parts"]).T,
                               np.asarray(out["p"]).ravel(), np.asarray(out["x_eq"]).ravel(), ext)

    def describe_iterate(self, w: ArrayLike) -> tuple[str, dict[str, Any]]:
        """``(text, last_iterate)`` of a (failed) solver iterate ``w``."""
        params = self.design_values(w)
        return (", ".join(f"{k}={v:.6g}" for k, v in params.items()),
                {"parameters": params, "w": np.asarray(w)})

    def equilibrium_report(self, w: ArrayLike, values: OptimizerValues, design: Any
                           ) -> dict[str, Any]:
        """``{'description', 'mismatch'}``: the optimizer's equilibrium ``values.x_eq``
        against the plant's exact one of ``design``."""
        pb = self.problem
        x_exact = pb.nlp_plant.equilibrium_state(pb.parameters_with(design))
        return {"description": self.equilibrium_description,
                "mismatch": float(np.max(np.abs(x_exact - values.x_eq)))}

    def extra_stats(self, backoff: Mapping[str, tuple[float, float]]) -> dict[str, Any]:
        """Transcription-specific entries of ``DesignResult.stats`` (none)."""
        return {}

    # ---- verification (the problem simulates, the transcription's rule compares) ----
    def verify(self, design: Any, which: str) -> DesignVerification:
        """Exact re-simulation of ``design`` (``which`` = 'initial' / 'optimal'): a
        :class:`~passenger_ocp.ocp.result.DesignVerification`."""
        return self.problem.verify(design, label=which)

    def constraint_reports(self, initial: DesignVerification, optimal: DesignVerification,
                           values: OptimizerValues) -> ConstraintReports:
        """The :class:`~passenger_ocp.ocp.result.ConstraintReports` of a verified optimum."""
        return self.problem.constraint_reports(initial, optimal, values,
                                               self.transcription.constraint_extremes)

    # ---- trajectories -------------------------------------------------------------------
    def trajectory(self, w: ArrayLike, block_index: int) -> tuple[np.ndarray, np.ndarray]:
        """``(times, X)`` of scenario ``block_index`` in ``w`` (states at the grid points)."""
        b = self.blocks[block_index]
        Z = np.asarray(w[b.offset:b.offset + b.n_var]).reshape(-1, b.S.size).T
        X = b.x_ref[:, None] + b.S[:, None] * Z
        return b.times, X.T

    def sample(self, name: str, w: ArrayLike, block_index: int, grid: str
               ) -> tuple[np.ndarray, np.ndarray]:
        """``(t, values)`` of plant signal ``name`` in ``w`` on ``grid`` ('integrator': every
        state point; 'control': the nodes)."""
        pb = self.problem
        plant = pb.nlp_plant
        n = plant.resolve_signal(name)
        t, X = self.trajectory(w, block_index)
        if grid == "control":
            keep = self.blocks[block_index].kinds == 0
            t, X = t[keep], X[keep]
        sc = pb.scenarios[block_index]
        p = np.asarray(self.parameter_fn(w)).ravel()
        x_eq = self.evaluate(w).x_eq
        U = sc.input_at(t)
        x_op = np.asarray(plant.initial_state(x_eq, sc), dtype=float).ravel()
        th = np.asarray(plant.theta_function()(p, x_op, sc.input_at([sc.t[0]])[0])).ravel()
        f = plant.signal_function([n])
        y = np.asarray(f.map(t.size)(X.T, U.T, np.tile(th[:, None], (1, t.size)))).ravel()
        return t, y


@dataclasses.dataclass(eq=False)
class DesignBlock:
    """The NLP variables every design transcription starts from: design and equilibrium.

    Attributes
    ----------
    p0 : numpy.ndarray
        The initial parameter vector.
    n_design : int
    eq : EquilibriumBlock
        The plant's equilibrium equations around ``p0``.
    s, we : casadi.MX
        Scaled design variables and equilibrium unknowns.
    P : casadi.MX
        The parameter vector as an expression of ``s``.
    lbw, ubw, w0 : list
        Bounds and initial guess of ``(s, we)``.
    x_eq, g_eq : casadi.MX
        The equilibrium state and its equations (``g_eq = 0``) in ``(we, P)``.
    xeq0 : numpy.ndarray
        The equilibrium state at the initial design.
    """

    p0: np.ndarray
    n_design: int
    eq: object
    s: ca.MX
    we: ca.MX
    P: ca.MX
    lbw: list
    ubw: list
    w0: list
    x_eq: ca.MX
    g_eq: ca.MX
    xeq0: np.ndarray


def design_block(pb: DesignProblem) -> DesignBlock:
    """The :class:`DesignBlock` of the design problem ``pb``."""
    plant = pb.nlp_plant
    p0 = pb.initial_parameters()
    eqb = plant.equilibrium_block(p0)
    nd = len(pb.variables)
    s = ca.MX.sym("s", nd)
    we = ca.MX.sym("w_eq", eqb.nw)
    P = [ca.MX(float(v)) for v in p0]
    lbw, ubw, w0 = [], [], []
    for k, v in enumerate(pb.variables):
        P[plant.p_names.index(v.name)] = v.from_scaled(s[k])
        lo, hi = v.scaled_bounds()
        lbw.append(lo)
        ubw.append(hi)
        w0.append(v.to_scaled(v.initial))
    P = ca.vertcat(*P)
    lbw += [-np.inf] * eqb.nw
    ubw += [np.inf] * eqb.nw
    w0 += list(eqb.w0 / eqb.w_scale)
    x_eq, g_eq = eqb.fun(we * ca.DM(eqb.w_scale), P)
    xeq0 = np.asarray(eqb.fun(eqb.w0, p0)[0]).ravel()
    return DesignBlock(p0, nd, eqb, s, we, P, lbw, ubw, w0, x_eq, g_eq, xeq0)


def path_bounds(constraints, sigvals, c_eq, npts):
    """Rows, bounds and layout of path constraints on signal values ``sigvals``
    (nc x npts): ``(g, lb, ub, [(npts, scale)] per constraint)``; a relative constraint
    bounds the deviation from ``c_eq`` (the signals at the design's equilibrium)."""
    g, lb, ub, layout = [], [], [], []
    for i, c in enumerate(constraints):
        row = sigvals[i, :]
        if c.relative:
            row = row - c_eq[i]
        ref = max(abs(v) for v in (c.lower, c.upper) if v is not None)
        scl = ref if ref > 0 else 1.0
        layout.append((npts, scl))
        g.append(ca.vec(row) / scl)
        lb += [(-np.inf if c.lower is None else c.lower / scl)] * npts
        ub += [(np.inf if c.upper is None else c.upper / scl)] * npts
    return g, lb, ub, layout


def metric_rows(pb: DesignProblem, sc: Scenario, parts: ca.MX | ca.SX, g_list: list,
                lbg: list[float], ubg: list[float],
                backoff_rows: dict[tuple[str, str], BoundRows]) -> None:
    """Append the rows of ``pb``'s metric constraints in scenario ``sc`` (one per
    constraint: its metric's value among the objective's ``parts``, scaled by the
    bound) to ``g_list``/``lbg``/``ubg`` and their :class:`BoundRows` to
    ``backoff_rows``."""
    for c, j in pb.metric_constraint_parts:
        scl = c.scale
        backoff_rows[(sc.name, c.name)] = BoundRows("g", np.array([len(lbg)]), c.lower,
                                                    c.upper, scale=scl)
        g_list.append(parts[j] / scl)
        lbg.append(-np.inf if c.lower is None else c.lower / scl)
        ubg.append(np.inf if c.upper is None else c.upper / scl)


def input_expression(sc: Scenario, t: ca.MX | ca.SX | float) -> ca.MX | ca.SX | ca.DM:
    """The scenario's input at (symbolic) time ``t``, interpolated as in ``input_at``."""
    kind = "bspline" if sc.hold == "spline" else "linear"
    return ca.interpolant(f"u_{sc.name}", kind, [sc.t], sc.u.ravel())(t)


@dataclasses.dataclass(eq=False)
class ScenarioContext:
    """What a time-domain transcription needs to transcribe one scenario.

    Attributes
    ----------
    problem, plant, scenario
    rhs : casadi.Function
        The plant's NLP dynamics ``(x, u, theta) -> xdot``.
    objective : ObjectiveExpression
    signals : casadi.Function or None
        ``(x, u, theta) -> c`` of the path-constrained signals (None without constraints).
    p0, theta0, xeq0, x0, r0 : numpy.ndarray
        The initial design: parameters, NLP parameter vector ``theta``, equilibrium,
        initial state and objective reference.
    x_eq, x0_sym, theta, r_obj, c_eq : casadi.MX
        The same as expressions of the design variables (``c_eq``: the constrained
        signals at the equilibrium; None without constraints).
    offset : int
        Position of the scenario's variables in ``w``.
    """

    problem: object
    plant: object
    scenario: object
    rhs: ca.Function
    objective: object
    signals: ca.Function | None
    p0: np.ndarray
    theta0: np.ndarray
    xeq0: np.ndarray
    x0: np.ndarray
    r0: np.ndarray
    x_eq: ca.MX
    x0_sym: ca.MX
    theta: ca.MX
    r_obj: ca.MX
    c_eq: ca.MX | None
    offset: int

    @property
    def nc(self):
        """Number of path constraints."""
        return len(self.problem.constraints)

    def path_bounds(self, sigvals, npts):
        """:func:`path_bounds` of the problem's constraints."""
        return path_bounds(self.problem.constraints, sigvals, self.c_eq, npts)

    def path_constraints(self, x_start, allc):
        """Path rows of ``allc`` (signals at the grid's points after the start) and of the
        signals at the initial state ``x_start``: ``(g, lb, ub, layout, cmax, cmin)``."""
        if not self.nc:
            return [], [], [], [], ca.DM.zeros(0), ca.DM.zeros(0)
        sc = self.scenario
        c0 = self.signals(x_start, ca.DM(sc.input_at([sc.t[0]])[0]), self.theta)
        allc = ca.horzcat(c0, allc)
        g, lb, ub, layout = self.path_bounds(allc, allc.size2())
        cmax = ca.vertcat(*[ca.mmax(allc[i, :]) for i in range(self.nc)])
        cmin = ca.vertcat(*[ca.mmin(allc[i, :]) for i in range(self.nc)])
        return g, lb, ub, layout, cmax, cmin


@dataclasses.dataclass(eq=False)
class ScenarioNLP:
    """One scenario transcribed: its variables, equations and quadratures.

    Attributes
    ----------
    block : ScenarioBlock
    z : casadi.MX
        The block's variables (vector).
    g, lbg, ubg : list
        Equations (dynamics, continuity, then path constraints) and their bounds.
    Q : casadi.MX
        The objective's quadratures over the horizon.
    cmax, cmin : casadi.MX
        Extremes of the constrained signals on the grid.
    layout : list of (int, float)
        Rows and scale of every path constraint (the last rows of ``g``).
    residuals : casadi.MX or None
        The objective's weighted residuals at the quadrature points (Gauss-Newton).
    """

    block: ScenarioBlock
    z: ca.MX
    g: list
    lbg: list
    ubg: list
    Q: ca.MX
    cmax: ca.MX
    cmin: ca.MX
    layout: list
    residuals: ca.MX | None = None


def _stack_columns(parts, n):
    return ca.horzcat(*parts) if parts else ca.DM.zeros(n, 0)


class TimeDomainTranscription(Transcription):
    """Base of the time-domain transcriptions of a :class:`DesignProblem`: the loop over
    scenarios and the NLP's assembly; subclasses transcribe one scenario
    (:meth:`scenario_nlp`) and may read their NLP back with their own
    :attr:`transcribed_class` (e.g. one without state variables)."""

    hessian = "exact"
    #: The :class:`TranscribedProblem` (sub)class :meth:`build` returns.
    transcribed_class = TranscribedProblem
    #: Objectives whose value is a nonlinear function of the averages (an r.m.s., a
    #: VDV, a ratio: not least squares) get the averages ``m`` as NLP variables with
    #: ``m = Q / T`` as equations; otherwise the exact Hessian of ``value(Q / T)`` couples
    #: every state variable with every other (dense). Transcriptions whose NLP variables
    #: are few (single shooting) do not need it.
    lift_averages = True

    @abc.abstractmethod
    def scenario_nlp(self, ctx: ScenarioContext) -> ScenarioNLP:
        """Transcribe one scenario (a :class:`ScenarioContext`): a :class:`ScenarioNLP`."""

    def make_design_block(self, problem: DesignProblem) -> DesignBlock:
        """The :class:`DesignBlock` (design and equilibrium variables) the NLP starts
        from; default :func:`design_block`."""
        return design_block(problem)

    def build(self, problem: DesignProblem) -> TranscribedProblem:
        if not isinstance(problem, DesignProblem):
            raise ParameterError(f"{type(self).__name__} transcribes a DesignProblem, got "
                                 f"{type(problem).__name__}")
        tic = time.perf_counter()
        pb, plant = problem, problem.nlp_plant
        db = self.make_design_block(pb)
        thf = plant.theta_function()
        expr = pb.nlp_objective.expression(plant)
        if self.hessian == "gauss-newton" and not expr.least_squares:
            raise ParameterError(f"hessian='gauss-newton' needs a least-squares objective; "
                                 f"{type(pb.nlp_objective).__name__} is not one")
        cons = pb.constraints
        sigf = plant.signal_function([plant.resolve_signal(c.signal) for c in cons]) \
            if cons else None
        rhs = plant.rhs()
        g_list, lbg, ubg = [db.g_eq], [0.0] * db.g_eq.numel(), [0.0] * db.g_eq.numel()
        w0, lbw, ubw = list(db.w0), list(db.lbw), list(db.ubw)
        wvars = [db.s, db.we]
        blocks, J_terms, parts, cmaxs, cmins, residuals = [], [], [], [], [], []
        backoff_rows = {}
        for sc in pb.scenarios:
            if sc.window is not None and (sc.window[0] > sc.t[0] or sc.window[1] < sc.t[-1]):
                raise ParameterError(f"scenario {sc.name!r} has an averaging window "
                                     f"{sc.window}; the time-domain transcriptions average over "
                                     "the whole horizon (use FrequencyDomain for random-road "
                                     "scenarios, or a scenario without window)")
            # per-scenario operating point (used by linearized plants only)
            u_op = sc.input_at([sc.t[0]])[0]
            x0_sym = plant.initial_state(db.x_eq, sc)
            theta = thf(db.P, x0_sym, u_op)
            x0 = np.asarray(plant.initial_state(db.xeq0, sc), dtype=float).ravel()
            theta0 = np.asarray(thf(db.p0, x0, u_op)).ravel()
            ctx = ScenarioContext(
                problem=pb, plant=plant, scenario=sc, rhs=rhs, objective=expr, signals=sigf,
                p0=db.p0, theta0=theta0, xeq0=db.xeq0, x0=x0,
                r0=np.asarray(expr.reference(db.xeq0, theta0)).ravel(), x_eq=db.x_eq,
                x0_sym=x0_sym, theta=theta, r_obj=expr.reference(db.x_eq, theta),
                c_eq=sigf(db.x_eq, ca.DM.zeros(plant.nu), theta) if cons else None,
                offset=len(w0))
            snlp = self.scenario_nlp(ctx)
            blk = snlp.block
            start = len(lbg) + len(snlp.lbg) - sum(n for n, _ in snlp.layout)
            for c, (n, scl) in zip(cons, snlp.layout):
                backoff_rows[(sc.name, c.name)] = BoundRows("g", np.arange(start, start + n),
                                                            c.lower, c.upper, scale=scl)
                start += n
            blocks.append(blk)
            residuals.append(snlp.residuals)
            wvars.append(snlp.z)
            w0 += list(blk.z_guess.T.ravel())
            lbw += [-np.inf] * blk.n_var
            ubw += [np.inf] * blk.n_var
            g_list += snlp.g
            lbg += snlp.lbg
            ubg += snlp.ubg
            T = sc.duration
            m = snlp.Q / T
            if self.lift_averages and expr.nq and not expr.least_squares:
                m0 = blk.Q0 / T
                msc = np.maximum(np.abs(m0), 1e-12 * max(float(np.max(np.abs(m0))), 1e-300))
                ms = ca.MX.sym(f"m_{sc.name}", expr.nq)
                wvars.append(ms)
                w0 += list(m0 / msc)
                lbw += [-np.inf] * expr.nq
                ubw += [np.inf] * expr.nq
                g_list.append((ms * ca.DM(msc) - m) / ca.DM(msc))
                lbg += [0.0] * expr.nq
                ubg += [0.0] * expr.nq
                m = ms * ca.DM(msc)
            J_terms.append(expr.value(m, T))
            parts.append(ca.vertcat(*[f(m, T) for _, f in expr.parts]))
            metric_rows(pb, sc, parts[-1], g_list, lbg, ubg, backoff_rows)
            blk.J0 = float(expr.value(blk.Q0 / T, T))
            cmaxs.append(snlp.cmax)
            cmins.append(snlp.cmin)
        w = ca.vertcat(*wvars)
        J_total = sum(sc.weight * J for sc, J in zip(pb.scenarios, J_terms))
        J0 = float(sum(sc.weight * b.J0 for sc, b in zip(pb.scenarios, blocks)))
        J_scale = J0 if J0 > 0 else 1.0
        g = ca.vertcat(*g_list)
        nlp = {"x": w, "f": J_total / J_scale, "g": g}
        hess_lag = None
        if self.hessian == "gauss-newton":
            R = ca.vertcat(*[math.sqrt(sc.weight / J_scale) * e
                             for sc, e in zip(pb.scenarios, residuals)])
            JR = ca.jacobian(R, w)
            lam_f = ca.MX.sym("lam_f")
            lam_g = ca.MX.sym("lam_g", g.numel())
            pp = ca.MX.sym("p", 0)
            H = ca.triu(2 * ca.mtimes(JR.T, JR))
            hess_lag = ca.Function("nlp_hess_l", [w, pp, lam_f, lam_g], [lam_f * H],
                                   ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        eval_fn = evaluation_function(w, J_total, J_terms, parts, db, cmaxs, cmins, len(cons))
        sizes = {"variables": int(w.numel()), "constraints": int(g.numel()),
                 "design": db.n_design, "equilibrium": int(db.we.numel()),
                 "states_per_scenario": [b.n_var for b in blocks]}
        return self.transcribed_class(
            problem=pb, transcription=self, nlp=nlp, w0=np.array(w0, dtype=float),
            lbw=np.array(lbw, dtype=float), ubw=np.array(ubw, dtype=float),
            lbg=np.array(lbg, dtype=float), ubg=np.array(ubg, dtype=float), sizes=sizes,
            build_time=time.perf_counter() - tic, J0=J0, J_scale=J_scale, eval_fn=eval_fn,
            parameter_fn=ca.Function("parameters", [w], [db.P]),
            part_names=tuple(n for n, _ in expr.parts),
            equilibrium_description=db.eq.description, blocks=blocks, eq_block=db.eq,
            n_design=db.n_design, constraint_names=tuple(c.name for c in cons),
            objective_names=tuple(expr.names), backoff_rows=backoff_rows, hess_lag=hess_lag)


def evaluation_function(w, J_total, J_terms, parts, db, cmaxs, cmins, nc):
    """``eval_fn`` of a design NLP: ``w -> (J, J_scenarios, parts, p, x_eq, cmax, cmin)``
    (``parts``: n_parts x n_scenarios; ``cmax``, ``cmin``: nc x n_scenarios)."""
    return ca.Function("evaluate", [w],
                       [J_total, ca.vertcat(*J_terms), _stack_columns(parts, 0), db.P,
                        db.x_eq, _stack_columns(cmaxs, nc), _stack_columns(cmins, nc)],
                       ["w"], ["J", "J_scenarios", "parts", "p", "x_eq", "cmax", "cmin"])


# ==========================================================================================
# multiple shooting
# ==========================================================================================
@dataclasses.dataclass(frozen=True)
class MultipleShooting(TimeDomainTranscription):
    """Direct multiple shooting.

    The horizon is cut into ``intervals``; on each one the state is integrated by a
    fixed-step RK4 (``substeps`` per interval, the objective's integrand as extra
    quadrature states) or by CVODES with sensitivities; continuity is imposed at the
    nodes. Path constraints hold at every RK4 substep.

    Parameters
    ----------
    intervals : int
        Number of shooting intervals per scenario (default 20).
    substeps : int, optional
        RK4 steps per interval (default: enough that a step is at most ``max_step``).
    max_step : float, optional
        Largest RK4 step (s) when ``substeps`` is not given (default: the plant's,
        2 ms for the passenger).
    integrator : {'rk4', 'cvodes'}
        Fixed-step RK4 in SX (default) or CVODES (BDF, tolerances 1e-8) with forward
        sensitivities; with 'cvodes' path constraints hold at ``substeps`` points of each
        interval and IPOPT uses a limited-memory Hessian.
    parallelization : {'serial', 'thread'}
        How ``Function.map`` evaluates the intervals (default 'thread', 2 threads).
    expand : bool, keyword-only
        RK4 only: unroll the substeps of an interval into one SX function (``True``) or
        repeat an SX function of one step with ``mapaccum`` (``False``, default).

    Raises
    ------
    ParameterError
        An option of the wrong type or out of range.

    Example
    -------
    >>> solve(problem, MultipleShooting(intervals=40, substeps=10))     # doctest: +SKIP
    """

    intervals: int = 20
    substeps: int | None = None
    max_step: float | None = None
    integrator: str = "rk4"
    parallelization: str = "thread"
    _: dataclasses.KW_ONLY
    expand: bool = False

    def __post_init__(self):
        int_at_least("intervals", self.intervals, 1)
        flag("expand", self.expand)
        if self.substeps is not None:
            int_at_least("substeps", self.substeps, 1)
        if self.max_step is not None and not (isinstance(self.max_step, (int, float))
                                              and math.isfinite(self.max_step)
                                              and self.max_step > 0):
            raise ParameterError(f"max_step must be a positive time in s, got {self.max_step!r}")
        choice("integrator", self.integrator, ("rk4", "cvodes"))
        choice("parallelization", self.parallelization, ("serial", "thread"))

    def solver_options(self, options: IpoptOptions) -> dict[str, Any]:
        opts = options.to_casadi()
        if self.integrator == "cvodes":
            opts["ipopt.hessian_approximation"] = "limited-memory"
        return opts

    def _map(self, F, N):
        return F.map(N, self.parallelization, 2) if self.parallelization == "thread" \
            else F.map(N)

    def scenario_nlp(self, ctx: ScenarioContext) -> ScenarioNLP:
        plant, sc = ctx.plant, ctx.scenario
        N = self.intervals
        T = sc.duration
        hN = T / N
        max_step = self.max_step if self.max_step is not None else plant.max_input_interval()
        M = self.substeps if self.substeps is not None \
            else max(1, int(math.ceil(hN / max_step - 1e-9)))
        if self.integrator == "cvodes":
            return self._cvodes_nlp(ctx, N, M, hN)
        h = hN / M
        nx, nu = plant.nx, plant.nu
        # inputs at substep starts, midpoints, ends
        tk = sc.t[0] + hN * np.arange(N)
        tsub = np.array([tk[k] + h * np.repeat(np.arange(M), 3) + h * np.tile([0.0, 0.5, 1.0], M)
                         for k in range(N)])
        Uall = sc.input_at(tsub.ravel()).reshape(N, 3 * M, nu)
        # numeric RK4 pass (initial guess) with unscaled states
        F_raw = self._rk4_function(ctx, M, h, x_ref=np.zeros(nx), S=np.ones(nx))
        xs = [ctx.x0]
        xc = ctx.x0
        Qg = np.zeros(ctx.objective.nq)
        for k in range(N):
            out = F_raw(xc, ctx.theta0, Uall[k].T, ctx.r0)
            xc = np.asarray(out[0]).ravel()
            Qg += np.asarray(out[1]).ravel()
            xs.append(xc)
            if not np.all(np.isfinite(xc)):
                raise SolverError(f"scenario {sc.name!r}: the RK4 initial-guess simulation "
                                  f"diverged at interval {k} (step {h:.3g} s too large for the "
                                  "plant's fastest mode? lower max_step)",
                                  status="initial_guess_diverged")
        Xg = np.array(xs)                       # (N+1, nx)
        x_ref = ctx.x0.copy()
        S = state_scaling(Xg)
        F = self._rk4_function(ctx, M, h, x_ref=x_ref, S=S)
        Z = ca.MX.sym(f"z_{sc.name}", nx, N + 1)
        Udata = ca.DM(np.concatenate([Uall[k].T for k in range(N)], axis=1))
        zend, Qk, csub = self._map(F, N)(Z[:, :N], ctx.theta, Udata, ctx.r_obj)
        g = [ca.vec(Z[:, 0] - (ctx.x0_sym - ca.DM(x_ref)) / ca.DM(S)),
             ca.vec(Z[:, 1:] - zend)]
        lb = [0.0] * (nx * (N + 1))
        ub = [0.0] * (nx * (N + 1))
        gc, lc, uc, layout, cmax, cmin = ctx.path_constraints(
            ca.DM(x_ref) + ca.DM(S) * Z[:, 0], csub)
        blk = ScenarioBlock(scenario=sc, times=sc.t[0] + hN * np.arange(N + 1),
                            kinds=np.zeros(N + 1, int), x_ref=x_ref, S=S,
                            z_guess=(Xg - x_ref).T / S[:, None], offset=ctx.offset,
                            n_var=nx * (N + 1), Q0=Qg, substeps=M)
        return ScenarioNLP(blk, ca.vec(Z), g + gc, lb + lc, ub + uc, ca.sum2(Qk), cmax, cmin,
                           layout)

    def _rk4_function(self, ctx, M, h, *, x_ref, S):
        """One shooting interval: ``(z0, theta, U, r) -> (z_end, Q, c)``.

        ``expand=True``: the M RK4 steps unrolled into one SX function (fast to evaluate,
        slow to differentiate symbolically for large M); ``expand=False``: an SX function of
        one step repeated with ``mapaccum`` (MX), cheap to build and differentiate.
        """
        plant = ctx.plant
        nx, nu, nth = plant.nx, plant.nu, plant.ntheta
        Lf, sigf, f = ctx.objective.integrand, ctx.signals, ctx.rhs
        nr, nq = Lf.size1_in(3), Lf.size1_out(0)
        xs = ca.SX.sym("x", nx)
        ls = ca.SX.sym("l", nq)
        th = ca.SX.sym("theta", nth)
        u3 = ca.SX.sym("u3", nu, 3)
        r = ca.SX.sym("r", nr)
        u0, um, u1 = u3[:, 0], u3[:, 1], u3[:, 2]
        k1 = f(xs, u0, th)
        x2 = xs + 0.5 * h * k1
        k2 = f(x2, um, th)
        x3 = xs + 0.5 * h * k2
        k3 = f(x3, um, th)
        x4 = xs + h * k3
        k4 = f(x4, u1, th)
        l1 = Lf(xs, u0, th, r)[0]
        l2 = Lf(x2, um, th, r)[0]
        l3 = Lf(x3, um, th, r)[0]
        l4 = Lf(x4, u1, th, r)[0]
        xn = xs + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        ln = ls + h / 6.0 * (l1 + 2 * l2 + 2 * l3 + l4)
        cn = sigf(xn, u1, th) if sigf is not None else ca.SX(0, 1)
        step = ca.Function("rk4_step", [xs, ls, th, u3, r], [xn, ln, cn],
                           ["x", "l", "theta", "u3", "r"], ["xf", "lf", "c"])
        xr, Sd = ca.DM(x_ref), ca.DM(S)
        if self.expand:
            z0 = ca.SX.sym("z0", nx)
            U = ca.SX.sym("U", nu, 3 * M)
            rr = ca.SX.sym("r", nr)
            thh = ca.SX.sym("theta", nth)
            x, Q, cs = xr + Sd * z0, ca.DM.zeros(nq), []
            for i in range(M):
                x, Q, c = step(x, Q, thh, U[:, 3 * i:3 * i + 3], rr)
                cs.append(c)
            csub = ca.horzcat(*cs)
            return ca.Function("rk4_interval", [z0, thh, U, rr], [(x - xr) / Sd, Q, csub],
                               ["z0", "theta", "U", "r"], ["zf", "Q", "c"])
        acc = ca.Function("rk4_acc", [ca.vertcat(xs, ls), th, u3, r],
                          [ca.vertcat(xn, ln), cn]).mapaccum("rk4_steps", M, [0], [0])
        z0 = ca.MX.sym("z0", nx)
        U = ca.MX.sym("U", nu, 3 * M)
        rr = ca.MX.sym("r", nr)
        thh = ca.MX.sym("theta", nth)
        XL, csub = acc(ca.vertcat(xr + Sd * z0, ca.DM.zeros(nq)), thh, U, rr)
        xf = XL[:nx, -1]
        return ca.Function("rk4_interval", [z0, thh, U, rr],
                           [(xf - xr) / Sd, XL[nx:, -1], csub],
                           ["z0", "theta", "U", "r"], ["zf", "Q", "c"])

    def _cvodes_nlp(self, ctx, N, M, hN):
        plant, sc = ctx.plant, ctx.scenario
        nx, nth = plant.nx, plant.ntheta
        Lf, sigf = ctx.objective.integrand, ctx.signals
        nr = ctx.r_obj.numel()
        # the scenario's own input interpolation, in absolute time t_k + tau
        tgrid = sc.t[0] + hN * np.arange(N + 1)
        hs = hN / M
        xs = ca.MX.sym("x", nx)
        th = ca.MX.sym("theta", nth)
        rr = ca.MX.sym("r", nr)
        tk = ca.MX.sym("t_k")
        tau = ca.MX.sym("tau")
        uu = input_expression(sc, tk + tau)
        dae = {"x": xs, "t": tau, "p": ca.vertcat(th, tk, rr), "ode": ctx.rhs(xs, uu, th),
               "quad": Lf(xs, uu, th, rr)[0]}
        integ = ca.integrator(f"cvodes_{sc.name}", "cvodes", dae, 0.0,
                              list(hs * np.arange(1, M + 1)),
                              {"reltol": 1e-8, "abstol": 1e-10, "max_num_steps": 100000,
                               "max_step_size": float(np.min(np.diff(sc.t)))})
        xs_g = [ctx.x0]
        Qg = np.zeros(ctx.objective.nq)
        xc = ctx.x0
        for k in range(N):
            out = integ(x0=xc, p=np.concatenate([ctx.theta0, [tgrid[k]], ctx.r0]))
            xf = np.asarray(out["xf"])
            Qg += np.asarray(out["qf"])[:, -1]
            xc = xf[:, -1]
            xs_g.append(xc)
        Xg = np.array(xs_g)
        x_ref = ctx.x0.copy()
        S = state_scaling(Xg)
        z0 = ca.MX.sym("z0", nx)
        thm = ca.MX.sym("theta", nth)
        tkm = ca.MX.sym("t_k")
        rm = ca.MX.sym("r", nr)
        o = integ(x0=ca.DM(x_ref) + ca.DM(S) * z0, p=ca.vertcat(thm, tkm, rm))
        xf = o["xf"]
        uend = ca.horzcat(*[input_expression(sc, tkm + hs * (j + 1)) for j in range(M)])
        csub = sigf.map(M)(xf, uend, thm) if sigf is not None else ca.MX(0, M)
        Fi = ca.Function("cvodes_interval", [z0, thm, tkm, rm],
                         [(xf[:, -1] - ca.DM(x_ref)) / ca.DM(S), o["qf"][:, -1], csub])
        Z = ca.MX.sym(f"z_{sc.name}", nx, N + 1)
        zend, Qk, cs = Fi.map(N, "serial")(Z[:, :N], ctx.theta, ca.DM(tgrid[:N]).T, ctx.r_obj)
        g = [ca.vec(Z[:, 0] - (ctx.x0_sym - ca.DM(x_ref)) / ca.DM(S)),
             ca.vec(Z[:, 1:] - zend)]
        lb = [0.0] * (nx * (N + 1))
        ub = [0.0] * (nx * (N + 1))
        gc, lc, uc, layout = ctx.path_bounds(cs, N * M) if ctx.nc else ([], [], [], [])
        cmax = cmin = ca.DM.zeros(0)
        if ctx.nc:
            cmax = ca.vertcat(*[ca.mmax(cs[i, :]) for i in range(ctx.nc)])
            cmin = ca.vertcat(*[ca.mmin(cs[i, :]) for i in range(ctx.nc)])
        blk = ScenarioBlock(scenario=sc, times=tgrid, kinds=np.zeros(N + 1, int), x_ref=x_ref,
                            S=S, z_guess=(Xg - x_ref).T / S[:, None], offset=ctx.offset,
                            n_var=nx * (N + 1), Q0=Qg, substeps=M)
        return ScenarioNLP(blk, ca.vec(Z), g + gc, lb + lc, ub + uc, ca.sum2(Qk), cmax, cmin,
                           layout)


# ==========================================================================================
# collocation
# ==========================================================================================
@dataclasses.dataclass(frozen=True)
class Collocation(TimeDomainTranscription):
    """Direct collocation on a uniform :class:`~passenger_ocp.ocp.collocation.CollocationGrid`.

    Lagrange polynomials on Radau IIA (default, stiffly accurate) or Gauss-Legendre points
    of ``degree`` d in each of ``intervals`` elements; path constraints at every
    collocation point (and at ``constraint_refinement`` points per gap).

    Parameters
    ----------
    intervals : int
        Number of elements per scenario (default 60).
    degree : int
        Collocation points per element (1..9, default 3).
    scheme : {'radau', 'legendre'}
        Radau IIA (default; L-stable, suits the stiff passenger) or Gauss-Legendre.
    parallelization : {'serial', 'thread'}
        How ``Function.map`` evaluates the elements (default 'thread').
    hessian : {'exact', 'gauss-newton'}
        Hessian of the Lagrangian given to IPOPT (when its ``hessian_approximation`` is
        'exact'): CasADi's exact one (default), or the Gauss-Newton matrix
        ``2 J_e^T J_e`` of the objective's weighted residuals ``e`` at the collocation
        points (least-squares objectives only; the constraints' curvature is dropped).
    constraint_refinement : int
        Path constraints hold at every collocation point and, in addition, at this many
        points evenly spaced inside each gap between consecutive points of an element
        (default 0), where the state is the element's collocation polynomial and the
        input the scenario's.

    Raises
    ------
    ParameterError
        An option of the wrong type or out of range.

    Example
    -------
    >>> solve(problem, Collocation(intervals=50, degree=3))            # doctest: +SKIP
    """

    intervals: int = 60
    degree: int = 3
    scheme: str = "radau"
    parallelization: str = "thread"
    hessian: str = "exact"
    constraint_refinement: int = 0

    def __post_init__(self):
        choice("hessian", self.hessian, ("exact", "gauss-newton"))
        int_at_least("intervals", self.intervals, 1)
        int_at_least("constraint_refinement", self.constraint_refinement, 0)
        int_at_least("degree", self.degree, 1)
        if self.degree > 9:
            raise ParameterError(f"degree must be <= 9, got {self.degree}")
        choice("scheme", self.scheme, ("radau", "legendre"))
        choice("parallelization", self.parallelization, ("serial", "thread"))

    def grid(self, scenario: Scenario) -> CollocationGrid:
        """The :class:`~passenger_ocp.ocp.collocation.CollocationGrid` of ``scenario``."""
        return CollocationGrid.uniform(scenario.t[0], scenario.duration, self.intervals,
                                       degree=self.degree, scheme=self.scheme)

    def scenario_nlp(self, ctx: ScenarioContext) -> ScenarioNLP:
        plant, sc = ctx.plant, ctx.scenario
        grid = self.grid(sc)
        N, d = grid.n_elements, grid.degree
        T = sc.duration
        h = float(grid.h[0])
        tau = grid.tau
        nx, nu, nth = plant.nx, plant.nu, plant.ntheta
        nc = ctx.nc
        tk = grid.edges[:-1]
        tcol = grid.points[grid.collocation_columns]                    # (N, d)
        # extra constraint points inside the element (on its collocation polynomial); their
        # inputs follow the d collocation points' in the columns of U
        tref = refinement_points(tau, self.constraint_refinement) if nc else np.zeros(0)
        Lref = lagrange_basis(tau, tref)
        tall = np.concatenate([tcol, tk[:, None] + h * tref[None, :]], axis=1)
        Ucol = sc.input_at(tall.ravel()).reshape(N, d + tref.size, nu)
        # the state variables (columns of Z) sit at the grid's points: per element its start
        # node and its d collocation points, then the final node. The node variables are
        # kept for Radau too (docs/ocp.md: eliminating them made IPOPT converge far less
        # reliably), with explicit continuity.
        times = grid.points
        node_col = [int(c) for c in grid.node_columns[:-1]]
        col_cols = [list(map(int, cc)) for cc in grid.collocation_columns]
        end_col = [int(c) for c in grid.node_columns[1:]]
        npts = times.size
        # CVODES guess (smooth model, initial design) at every point
        tu = np.unique(np.round(times, 12))
        res = plant.simulate(sc, ctx.p0, exact=False, t=tu)
        Xsim = np.asarray(res.x)[np.searchsorted(tu, np.round(times, 12))]
        x_ref = ctx.x0.copy()
        S = state_scaling(Xsim)
        Fc = self._element_function(ctx, grid, h, x_ref, S, Lref)
        zsim = ((Xsim - x_ref) / S).T                         # (nx, npts)
        # consistent guess: Newton on each element in turn, seeded by the CVODES values
        Zs = ca.MX.sym("Zc", nx * d)
        z0s = ca.MX.sym("z0", nx)
        ths = ca.MX.sym("th", nth)
        Us = ca.MX.sym("U", nu, d + tref.size)
        Gf = ca.Function("G", [Zs, z0s, ths, Us],
                         [Fc(z0s, ca.reshape(Zs, nx, d), ths, Us, ca.DM(ctx.r0))[0]])
        rf = ca.rootfinder("colinit", "newton", Gf, {"abstol": 1e-9, "max_iter": 30,
                                                    "error_on_fail": True})
        Zg = zsim.copy()
        Zg[:, 0] = (ctx.x0 - x_ref) / S
        Qg = np.zeros(ctx.objective.nq)
        ok = True
        zc = Zg[:, 0]
        for k in range(N):
            guess = zsim[:, col_cols[k]].ravel(order="F")
            try:
                sol = np.asarray(rf(guess, zc, ctx.theta0, Ucol[k].T)).ravel()
            except RuntimeError:
                ok = False
                break
            Zk = sol.reshape(d, nx).T
            Zg[:, node_col[k]] = zc
            Zg[:, col_cols[k]] = Zk
            out = Fc(zc, Zk, ctx.theta0, Ucol[k].T, ctx.r0)
            Qg += np.asarray(out[2]).ravel()
            zc = np.asarray(out[1]).ravel()
            Zg[:, end_col[k]] = zc
        if not ok:                              # keep the CVODES values (not consistent)
            Zg = zsim
            Qg = np.zeros(ctx.objective.nq)
            for k in range(N):
                Qg += np.asarray(Fc(zsim[:, node_col[k]], zsim[:, col_cols[k]], ctx.theta0,
                                    Ucol[k].T, ctx.r0)[2]).ravel()
        Z = ca.MX.sym(f"z_{sc.name}", nx, npts)
        # one slicing node each (a horzcat of per-column slices made the MX graph, and
        # IPOPT's derivative generation in nlpsol, slower)
        Znode, Zcol, Zend_next = grid.split(Z)
        Fm = Fc.map(N, self.parallelization, 2) if self.parallelization == "thread" \
            else Fc.map(N)
        Udata = ca.DM(np.concatenate([Ucol[k].T for k in range(N)], axis=1))
        resid, zend, Qk, ccol, Ek = Fm(Znode, Zcol, ctx.theta, Udata, ctx.r_obj)
        g = [ca.vec(Z[:, 0] - (ctx.x0_sym - ca.DM(x_ref)) / ca.DM(S)),
             ca.vec(resid), ca.vec(Zend_next - zend)]
        lb = [0.0] * (nx + nx * d * N + nx * N)
        ub = list(lb)
        gc, lc, uc, layout, cmax, cmin = ctx.path_constraints(
            ca.DM(x_ref) + ca.DM(S) * Z[:, 0], ccol)
        blk = ScenarioBlock(scenario=sc, times=times, kinds=grid.kinds, x_ref=x_ref, S=S,
                            z_guess=Zg, offset=ctx.offset, n_var=nx * npts, Q0=Qg,
                            consistent_guess=ok)
        return ScenarioNLP(blk, ca.vec(Z), g + gc, lb + lc, ub + uc, ca.sum2(Qk), cmax, cmin,
                           layout, residuals=ca.vec(Ek) / math.sqrt(T))

    def _element_function(self, ctx, grid, h, x_ref, S, Lref):
        """One element: ``(z0, Zc, theta, U, r) -> (res, zf, Q, c, e)``."""
        plant = ctx.plant
        nx, nu, nth = plant.nx, plant.nu, plant.ntheta
        Lf, sigf, rhs = ctx.objective.integrand, ctx.signals, ctx.rhs
        nr = Lf.size1_in(3)
        d, B = grid.degree, grid.B
        ne = Lref.shape[1]
        z0 = ca.SX.sym("z0", nx)
        Zc = ca.SX.sym("Zc", nx, d)
        th = ca.SX.sym("theta", nth)
        U = ca.SX.sym("U", nu, d + ne)
        r = ca.SX.sym("r", nr)
        zk = [z0] + [Zc[:, j] for j in range(d)]
        xr, Sd = ca.DM(x_ref), ca.DM(S)
        cs, es = [], []

        def point(j):
            xj = xr + Sd * zk[j]
            Lj = Lf(xj, U[:, j - 1], th, r)
            es.append(math.sqrt(B[j] * h) * Lj[2])
            if sigf is not None:
                cs.append(sigf(xj, U[:, j - 1], th))
            return rhs(xj, U[:, j - 1], th), Lj[0]

        res, zend, Q = grid.element(zk, h, Sd, point)
        if sigf is not None:
            for e in range(ne):
                ze = sum(Lref[rr, e] * zk[rr] for rr in range(d + 1))
                cs.append(sigf(xr + Sd * ze, U[:, d + e], th))
        csub = ca.horzcat(*cs) if cs else ca.SX(0, d)
        return ca.Function("collocation_element", [z0, Zc, th, U, r],
                           [ca.vertcat(*res), zend, Q, csub, ca.vertcat(*es)],
                           ["z0", "Zc", "theta", "U", "r"], ["res", "zf", "Q", "c", "e"])

