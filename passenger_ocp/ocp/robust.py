"""Population-robust design: one design for several passengers (scenarios x passengers).

Each passenger is the template problem with its own passenger model (a percentile
preset of :data:`passenger_ocp.variants.POPULATION`, a lognormal sample of
:func:`passenger_ocp.variants.sample_uncertainty`, or any parameters/model) and is scored
with its OWN objective: the comfort index's default stiffness weights ``k/2`` are
those of that passenger's joints. Every passenger's problem is transcribed on its own;
the NLP shares the design variables (the first entries of every passenger's NLP vector)
and combines the passengers' objectives ``J_i`` (each the weighted sum over the
scenarios) into

* ``'mean'``: ``sum_i w_i J_i`` (weights normalized to 1);
* ``'mean_std'``: ``mean + k * std`` (weighted standard deviation);
* ``'worst'``: ``max_i J_i`` in epigraph form (an auxiliary variable ``t`` minimized
  with ``J_i <= t`` for every passenger).

Every passenger's constraints hold in the NLP; the optimum is verified per passenger
(exact re-simulation, constraints, validity verdicts), no back-off.

Example
-------
>>> from passenger_ocp.ocp import seat_problem, robust_design
>>> r = robust_design(seat_problem(), ["female_5th", "reference", "male_95th"],
...                   aggregate="worst")                               # doctest: +SKIP
>>> r.per_passenger                   # verified index of every passenger (J)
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
from ._checks import choice, number
from .auto import choose_transcription
from .options import SUCCESS_STATUSES, IpoptOptions
from .plants import PassengerPlant
from .problem import DesignProblem
from .solve import plain_stats
from .transcription import Transcription

if TYPE_CHECKING:
    from ..model import PassengerModel
    from ..parameters import PassengerParameters

    #: One passenger: a population preset name, parameters or a model.
    PassengerSpec = str | PassengerParameters | PassengerModel

__all__ = ["AGGREGATES", "passenger_problems", "RobustResult", "robust_design"]

#: How :func:`robust_design` combines the passengers' objectives.
AGGREGATES = ("mean", "mean_std", "worst")


def _models(passengers):
    from ..model import PassengerModel
    from ..parameters import PassengerParameters
    from ..variants import population_variant

    if isinstance(passengers, Mapping):
        items = list(passengers.items())
    elif isinstance(passengers, (str, bytes)) or not isinstance(passengers, Sequence):
        raise ParameterError("passengers must be a sequence of population presets / "
                             "PassengerParameters / PassengerModel, or a mapping name -> one "
                             f"of them, got {type(passengers).__name__}")
    else:
        items = [(p if isinstance(p, str) else f"passenger_{k}", p)
                 for k, p in enumerate(passengers)]
    if len(items) < 1:
        raise ParameterError("robust_design needs at least one passenger")
    out = {}
    for name, p in items:
        if name in out:
            raise ParameterError(f"passenger {name!r} is given twice")
        if isinstance(p, str):
            p = population_variant(p)
        if isinstance(p, PassengerParameters):
            p = PassengerModel(p)
        if not isinstance(p, PassengerModel):
            raise ParameterError(f"passenger {name!r}: expected a population preset name, "
                                 f"PassengerParameters or a PassengerModel, got "
                                 f"{type(p).__name__}")
        out[str(name)] = p
    return out


def passenger_problems(problem: DesignProblem,
                       passengers: Sequence[PassengerSpec] | Mapping[str, PassengerSpec]
                       ) -> dict[str, DesignProblem]:
    """The template ``problem`` once per passenger.

    Parameters
    ----------
    problem : DesignProblem
        A problem on a :class:`PassengerPlant` (e.g. :func:`seat_problem`).
    passengers : sequence or mapping
        Population preset names (:data:`passenger_ocp.variants.POPULATION`),
        ``PassengerParameters`` (e.g. from :func:`passenger_ocp.variants.sample_uncertainty`)
        or ``PassengerModel`` objects, or a mapping ``{name: one of them}``.

    Returns
    -------
    dict
        ``{passenger name: DesignProblem}``: the same variables, scenarios, objective and
        constraints on ``PassengerPlant(model, form=problem.plant.form)``.

    Raises
    ------
    ParameterError
        A problem without a passenger plant, unknown presets, repeated names.
    """
    if not isinstance(problem, DesignProblem) or not isinstance(problem.plant, PassengerPlant):
        raise ParameterError("robust_design needs a DesignProblem on a PassengerPlant (e.g. "
                             f"seat_problem()), got {type(problem).__name__}")
    return {name: dataclasses.replace(problem, plant=PassengerPlant(m, form=problem.plant.form))
            for name, m in _models(passengers).items()}


@dataclasses.dataclass(frozen=True, eq=False)
class RobustResult:
    """Outcome of :func:`robust_design`.

    Attributes
    ----------
    success : bool
        IPOPT converged and, for every passenger, every constraint holds and every run is
        valid in the exact re-simulation.
    status : str
        IPOPT's return status.
    iterations : int
    aggregate : str
    parameters : dict
        The robust design ``{name: value}``.
    per_passenger : dict
        ``{passenger: verified objective}`` at the robust design (each with its own
        weights; the index in J by default).
    initial_per_passenger : dict
        The same at the initial design.
    objective : dict
        ``optimizer`` and ``verified`` aggregate at the optimum, ``initial_verified`` at
        the initial design.
    constraints : dict
        ``{passenger: ConstraintReports}`` of the robust design.
    verification : dict
        ``{passenger: DesignVerification}`` of the robust design.
    problems : dict
        ``{passenger: DesignProblem}``.
    weights : dict
        ``{passenger: weight}`` (normalized).
    wall_time : float
        s.
    stats : dict
        IPOPT's statistics.
    """

    success: bool
    status: str
    iterations: int
    aggregate: str
    parameters: dict
    per_passenger: dict
    initial_per_passenger: dict
    objective: dict
    constraints: dict
    verification: dict
    problems: dict
    weights: dict
    wall_time: float
    stats: dict
    k: float = 1.0

    @property
    def worst(self) -> tuple[str, float]:
        """``(passenger, verified objective)`` of the worst passenger at the robust design."""
        name = max(self.per_passenger, key=self.per_passenger.get)
        return name, self.per_passenger[name]

    def evaluate(self, design: Mapping[str, float] | ArrayLike) -> dict[str, float]:
        """Verified objective of every passenger at ``design`` (mapping name -> value):
        ``{passenger: objective}`` (e.g. to compare with the nominal passenger's optimum)."""
        return {n: float(pb.verify(design).total) for n, pb in self.problems.items()}

    def summary(self) -> str:
        """A human-readable report."""
        lines = [f"robust design ({self.aggregate}, {len(self.problems)} passengers): "
                 f"{self.status}, {self.iterations} iterations, success={self.success}, "
                 f"{self.wall_time:.1f} s",
                 f"  aggregate verified {self.objective['initial_verified']:.6g} -> "
                 f"{self.objective['verified']:.6g}"]
        for n, v in self.per_passenger.items():
            lines.append(f"  {n} (weight {self.weights[n]:.3g}): verified "
                         f"{self.initial_per_passenger[n]:.6g} -> {v:.6g}")
        for n, v in self.parameters.items():
            lines.append(f"  {n} = {v:.6g}")
        for n, reps in self.constraints.items():
            for c in reps:
                if not c.satisfied:
                    lines.append(f"  {n}: constraint {c.name} ({c.scenario}) VIOLATED, "
                                 f"margin {c.margin:.3g}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary."""
        return {"success": self.success, "status": self.status, "iterations": self.iterations,
                "aggregate": self.aggregate, "k": self.k, "parameters": dict(self.parameters),
                "per_passenger": dict(self.per_passenger),
                "initial_per_passenger": dict(self.initial_per_passenger),
                "objective": dict(self.objective), "weights": dict(self.weights),
                "wall_time": self.wall_time,
                "constraints": {n: [dataclasses.asdict(c) for c in reps]
                                for n, reps in self.constraints.items()}}


def _combine(values, weights, aggregate, k):
    """The aggregate of per-passenger objectives (numeric or CasADi)."""
    mean = sum(w * v for w, v in zip(weights, values))
    if aggregate == "mean":
        return mean
    if aggregate == "mean_std":
        var = sum(w * (v - mean) ** 2 for w, v in zip(weights, values))
        sq = ca.sqrt(var + 1e-30) if isinstance(var, (ca.MX, ca.SX)) else math.sqrt(var)
        return mean + k * sq
    return max(values) if not isinstance(values[0], (ca.MX, ca.SX)) else None


def _aggregate(values, weights, aggregate, k):
    return float(_combine(list(values), list(weights), aggregate, k))


def robust_design(problem: DesignProblem,
                  passengers: Sequence[PassengerSpec] | Mapping[str, PassengerSpec], *,
                  aggregate: str = "mean", k: float = 1.0,
                  weights: Mapping[str, float] | None = None,
                  transcription: Transcription | str = "auto",
                  options: IpoptOptions | None = None) -> RobustResult:
    """One design for every passenger of ``passengers`` (see the module docstring).

    Parameters
    ----------
    problem : DesignProblem
        Template on a :class:`PassengerPlant`: variables, scenarios, objective (default
        the comfort index, weighted by each passenger's own stiffnesses), constraints.
    passengers : sequence or mapping
        See :func:`passenger_problems`.
    aggregate : {'mean', 'mean_std', 'worst'}, keyword-only
    k : float, keyword-only
        Weight of the standard deviation of ``'mean_std'`` (default 1, >= 0).
    weights : mapping, optional, keyword-only
        ``{passenger: weight >= 0}`` for the mean and the standard deviation (default
        equal; normalized to sum 1).
    transcription : Transcription or 'auto', keyword-only
        The transcription of every passenger's problem (default ``'auto'``, chosen for
        the template).
    options : IpoptOptions, optional, keyword-only

    Returns
    -------
    RobustResult

    Raises
    ------
    ParameterError
        Bad options or passengers.
    SolverError
        IPOPT did not converge (status and statistics attached).
    """
    choice("aggregate", aggregate, AGGREGATES)
    k = number("k", k, nonneg=True)
    problems = passenger_problems(problem, passengers)
    names = list(problems)
    if weights is None:
        wv = np.ones(len(names))
    else:
        if not isinstance(weights, Mapping) or set(weights) != set(names):
            raise ParameterError(f"weights must map every passenger ({', '.join(names)}) to a "
                                 f"weight, got {weights!r}")
        wv = np.array([number(f"weight of {n!r}", weights[n], nonneg=True) for n in names])
        if wv.sum() <= 0:
            raise ParameterError("at least one passenger weight must be positive")
    wv = wv / wv.sum()
    options = IpoptOptions() if options is None else options
    if not isinstance(options, IpoptOptions):
        raise ParameterError(f"options must be IpoptOptions, got {type(options).__name__}")
    tr = choose_transcription(problem) if isinstance(transcription, str) and \
        transcription == "auto" else transcription
    if not isinstance(tr, Transcription):
        raise ParameterError(f"transcription must be a Transcription or 'auto', got {tr!r}")
    tic = time.perf_counter()
    tps = [tr.build(problems[n]) for n in names]
    nd = len(problem.variables)
    s = ca.MX.sym("design", nd)
    xs, w0 = [s], [np.asarray(tps[0].w0[:nd])]
    lbw, ubw = [np.asarray(tps[0].lbw[:nd])], [np.asarray(tps[0].ubw[:nd])]
    gs, lbg, ubg, Js, slices = [], [], [], [], []
    offset = nd
    for i, tp in enumerate(tps):
        n = int(tp.nlp["x"].numel())
        r = ca.MX.sym(f"rest_{i}", n - nd)
        F = ca.Function(f"passenger_{i}", [tp.nlp["x"]], [tp.nlp["f"], tp.nlp["g"]])
        f, g = F(ca.vertcat(s, r))
        Js.append(f * tp.J_scale)
        gs.append(g)
        lbg.append(tp.lbg)
        ubg.append(tp.ubg)
        xs.append(r)
        w0.append(tp.w0[nd:])
        lbw.append(tp.lbw[nd:])
        ubw.append(tp.ubw[nd:])
        slices.append(np.r_[np.arange(nd), np.arange(offset, offset + n - nd)])
        offset += n - nd
    J0 = np.array([tp.J0 for tp in tps])
    A0 = _aggregate(J0, wv, aggregate, k)
    scale = abs(A0) if A0 != 0 else 1.0
    if aggregate == "worst":
        t = ca.MX.sym("epigraph")
        xs.append(t)
        w0.append([float(J0.max())])
        lbw.append([-np.inf])
        ubw.append([np.inf])
        gs.append(ca.vertcat(*[(J - t) / scale for J in Js]))
        lbg.append(np.full(len(Js), -np.inf))
        ubg.append(np.zeros(len(Js)))
        f = t / scale
    else:
        f = _combine(Js, list(wv), aggregate, k) / scale
    nlp = {"x": ca.vertcat(*xs), "f": f, "g": ca.vertcat(*gs)}
    opts = dict(tr.solver_options(options))
    opts.pop("hess_lag", None)
    solver = ca.nlpsol("robust_design", "ipopt", nlp, opts)
    sol = solver(x0=np.concatenate(w0), lbx=np.concatenate(lbw), ubx=np.concatenate(ubw),
                 lbg=np.concatenate(lbg), ubg=np.concatenate(ubg))
    stats = solver.stats()
    status = stats.get("return_status", "unknown")
    iters = int(stats.get("iter_count", -1))
    w = np.asarray(sol["x"]).ravel()
    design = tps[0].decode(w[slices[0]])
    if status not in SUCCESS_STATUSES:
        raise SolverError(f"IPOPT did not find a robust design: {status} after {iters} "
                          f"iterations (last iterate: "
                          + ", ".join(f"{a}={b:.6g}" for a, b in design.items()) + ")",
                          status=status, stats={**plain_stats(stats), "iterations": iters},
                          last_iterate={"parameters": design, "w": w})
    per, per0, cons, vers = {}, {}, {}, {}
    J_opt = []
    ok = True
    for name, tp, sl in zip(names, tps, slices):
        wi = w[sl]
        values = tp.evaluate(wi)
        J_opt.append(values.objective)
        ver0 = tp.verify(tp.initial_design, "initial")
        ver1 = tp.verify(tp.decode(wi), "optimal")
        reps = tp.constraint_reports(ver0, ver1, values)
        per[name], per0[name] = float(ver1.total), float(ver0.total)
        cons[name], vers[name] = reps, ver1
        valid = all(getattr(getattr(run.result, "verdict", None), "valid", True)
                    for run in ver1.values())
        ok = ok and reps.satisfied and valid
    agg = {"optimizer": _aggregate(J_opt, wv, aggregate, k),
           "verified": _aggregate(per.values(), wv, aggregate, k),
           "initial_verified": _aggregate(per0.values(), wv, aggregate, k)}
    return RobustResult(bool(ok), status, iters, aggregate, dict(design), per, per0, agg,
                        cons, vers, problems, dict(zip(names, map(float, wv))),
                        time.perf_counter() - tic, plain_stats(stats), k)
