"""Multi-start: solve a design problem from many starting designs and keep every distinct
verified local optimum.

The starting designs fill the box of the design variables' bounds with a seeded
low-discrepancy sequence (scrambled Sobol or Latin hypercube, :mod:`scipy.stats.qmc`), in
the coordinates the optimizer works in (``log(value)`` for log-scaled variables, the
value itself otherwise, :attr:`DesignVariable.is_log`). Every start is one :func:`solve`
(transcription, back-off and verification as usual), run serially or on a Dask cluster
(the one the parameter studies use, :mod:`passenger_ocp.studies`). The verified optima are
grouped: two results are the same local optimum when their design vectors are within
``design_tol`` of each other in every coordinate (scaled to the unit box) and their
verified objectives agree within ``objective_rtol``. Starts whose solve failed (IPOPT did
not converge, or the optimum did not verify) are reported in
:attr:`MultiStartResult.failures`, never dropped.

Example
-------
>>> from passenger_ocp.ocp import seat_problem, multi_start
>>> ms = multi_start(seat_problem(), starts=8, seed=3)               # doctest: +SKIP
>>> [o.objective for o in ms.optima]                                  # verified, J
>>> ms.best.parameters                                                # the best design
"""

from __future__ import annotations

import dataclasses
import math
import pickle
import time
import traceback
import warnings
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import EquilibriumError, InputShapeError, ParameterError, SolverError
from ._checks import choice, flag, int_at_least, number
from .options import IpoptOptions
from .problem import DesignProblem

if TYPE_CHECKING:
    import distributed

    from .result import DesignResult
    from .transcription import Transcription

__all__ = ["START_METHODS", "start_points", "with_initial", "solve_many", "LocalOptimum",
           "StartRun", "MultiStartResult", "multi_start"]

#: Sampling methods of :func:`start_points`.
START_METHODS = ("sobol", "lhs")


def _check_problem(problem):
    if not isinstance(problem, DesignProblem):
        raise ParameterError(f"problem must be a DesignProblem, got {type(problem).__name__}")
    return problem


def start_points(problem: DesignProblem, n: int, *, seed: int | None = None,
                 method: str = "sobol") -> np.ndarray:
    """``n`` starting designs filling the box of ``problem``'s design-variable bounds.

    Parameters
    ----------
    problem : DesignProblem
    n : int
        Number of points (>= 1).
    seed : int, optional, keyword-only
        Seed of the scrambling (the same seed gives the same points).
    method : {'sobol', 'lhs'}, keyword-only
        Scrambled Sobol sequence or Latin hypercube (:mod:`scipy.stats.qmc`).

    Returns
    -------
    numpy.ndarray
        ``(n, len(problem.variables))`` design values in the variables' own units, in the
        order of ``problem.variables``; uniform in ``log(value)`` for log-scaled
        variables, in the value for the others, strictly inside the bounds.

    Raises
    ------
    ParameterError
        ``n`` not an int >= 1, an unknown method or a bad seed.

    Example
    -------
    >>> start_points(seat_problem(), 8, seed=0).shape                  # doctest: +SKIP
    (8, 6)
    """
    from scipy.stats import qmc

    problem = _check_problem(problem)
    n = int_at_least("number of starts", n, 1)
    choice("method", method, START_METHODS)
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
        raise ParameterError(f"seed must be an int or None, got {seed!r}")
    d = len(problem.variables)
    engine = qmc.Sobol(d, scramble=True, rng=seed) if method == "sobol" \
        else qmc.LatinHypercube(d, rng=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)       # Sobol: n not a power of 2
        u = engine.random(n)
    out = np.empty((n, d))
    for j, v in enumerate(problem.variables):
        lo, hi = v.scaled_bounds()
        s = lo + u[:, j] * (hi - lo)
        out[:, j] = [min(max(v.from_scaled(float(x)), v.lower), v.upper) for x in s]
    return out


def with_initial(problem: DesignProblem, values: Mapping[str, float] | ArrayLike
                 ) -> DesignProblem:
    """A copy of ``problem`` whose design variables start from ``values``.

    Parameters
    ----------
    problem : DesignProblem
    values : mapping or sequence of float
        ``{name: value}`` (names of ``problem``'s design variables; the others keep their
        initial values) or one value per variable in the order of ``problem.variables``.

    Returns
    -------
    DesignProblem

    Raises
    ------
    ParameterError
        An unknown variable name, or a value outside the variable's bounds.
    InputShapeError
        A sequence of the wrong length.
    """
    problem = _check_problem(problem)
    names = problem.variable_names
    if isinstance(values, Mapping):
        vals = {}
        for k, val in values.items():
            canon = problem.plant.resolve_parameter(k)
            if canon not in names:
                raise ParameterError(f"{k!r} is not a design variable of the problem; "
                                     f"variables: {', '.join(names)}")
            vals[canon] = number(f"initial value of {k!r}", val)
    else:
        arr = np.asarray(values, dtype=float).ravel()
        if arr.size != len(names):
            raise InputShapeError(f"expected {len(names)} starting values ({', '.join(names)})"
                                  f", got {arr.size}")
        vals = {n: number(f"initial value of {n!r}", float(x)) for n, x in zip(names, arr)}
    variables = [dataclasses.replace(v, initial=vals.get(v.name, v.initial))
                 for v in problem.variables]
    return dataclasses.replace(problem, variables=tuple(variables))


# ---- solving many problems --------------------------------------------------------------

def _dumps(obj):
    with ca.global_pickle_context():
        return pickle.dumps(obj)


def _loads(blob):
    with ca.global_unpickle_context():
        return pickle.loads(blob)


def _solve_record(problem, transcription, options, solve_kwargs):
    """One solve as ``('ok', DesignResult)`` or ``('failed', error dict)``."""
    from .solve import solve

    tic = time.perf_counter()
    try:
        res = solve(problem, transcription, options, **solve_kwargs)
    except SolverError as err:
        last = err.last_iterate if isinstance(err.last_iterate, dict) else {}
        return "failed", {"error": f"{type(err).__name__}: {err}", "status": err.status,
                          "iterations": (err.stats or {}).get("iterations"),
                          "last_parameters": last.get("parameters"),
                          "wall_time": time.perf_counter() - tic}
    except EquilibriumError as err:        # no equilibrium for this starting design
        return "failed", {"error": f"{type(err).__name__}: {err}", "status": "error",
                          "iterations": None, "last_parameters": None,
                          "wall_time": time.perf_counter() - tic,
                          "traceback": traceback.format_exc()}
    return "ok", res


def _remote_solve(problem_blob, transcription, options, solve_kwargs):
    # runs on a Dask worker: the problem and the result cross the wire CasADi-pickled; the
    # result goes without its problem (the caller has it) and its transcribed NLP
    from ..threads import thread_limit

    problem = _loads(problem_blob)
    with thread_limit(1 if options.threads is None else options.threads):
        kind, out = _solve_record(problem, transcription, options, solve_kwargs)
    if kind == "ok":
        out = _dumps(dataclasses.replace(out, problem=None, _tp=None))
    return kind, out


def _connect(scheduler, n_workers, n_tasks):
    from ..studies import runner

    if isinstance(scheduler, str) and scheduler == "local":
        scheduler = None                        # the studies' local cluster
    return runner._connect(scheduler, n_workers=n_workers, n_pending=n_tasks,
                           connect_timeout=30.0, worker_timeout=120.0, cluster_options=None)


def solve_many(problems: Sequence[DesignProblem],
               transcription: Transcription | str | Sequence[Transcription | str] = "auto",
               options: IpoptOptions | Sequence[IpoptOptions] | None = None, *,
               scheduler: str | distributed.Client | None = None, n_workers: int | None = None,
               backoff_rounds: int = 3, warm_backoff: bool = True
               ) -> list[tuple[str, DesignResult | dict[str, Any]]]:
    """:func:`solve` every problem of ``problems``, serially or on a Dask cluster.

    Parameters
    ----------
    problems : sequence of DesignProblem
    transcription : Transcription, 'auto' or list of them
        As in :func:`solve` (default ``'auto'``): the same for all, or one per problem.
    options : IpoptOptions or list of them, optional
        As in :func:`solve` (default ``IpoptOptions()``): the same for all, or one per
        problem.
    scheduler : None, 'local', str or distributed.Client, keyword-only
        ``None``: one after the other in this process. ``'local'``: a local Dask cluster
        of ``n_workers`` single-threaded worker processes (default: one per CPU, at most
        one per problem) with
        :data:`passenger_ocp.studies.runner.LOCAL_CLUSTER_CONFIG`, closed afterwards. A
        ``tcp://host:port`` address or a ``distributed.Client``: that cluster (the studies' scheduler,
        :mod:`passenger_ocp.studies`).
    n_workers : int, optional, keyword-only
        Workers of the local cluster.
    backoff_rounds, warm_backoff : keyword-only
        Passed to :func:`solve`.

    Returns
    -------
    list of (str, object)
        Per problem, in order: ``('ok', DesignResult)`` or ``('failed', dict)`` with
        ``error``, ``status``, ``iterations``, ``last_parameters``, ``wall_time``. A result
        computed on Dask has no transcribed NLP attached (``sample(grid='verified')``
        works, the NLP grids do not).

    Raises
    ------
    ParameterError
        A problem that is not a DesignProblem, bad options.
    StudyDependencyError
        A Dask scheduler is asked for and Dask is not installed.
    """
    flag("warm_backoff", warm_backoff)
    int_at_least("backoff_rounds", backoff_rounds, 0)
    solve_kwargs = {"backoff_rounds": backoff_rounds, "warm_backoff": warm_backoff}
    problems = [_check_problem(p) for p in problems]
    opts = list(options) if isinstance(options, (list, tuple)) else [options] * len(problems)
    if len(opts) != len(problems):
        raise InputShapeError(f"{len(opts)} IpoptOptions for {len(problems)} problems; give "
                              "one, or one per problem")
    opts = [IpoptOptions() if o is None else o for o in opts]
    for o in opts:
        if not isinstance(o, IpoptOptions):
            raise ParameterError(f"options must be IpoptOptions, got {type(o).__name__}")
    if n_workers is not None:
        int_at_least("n_workers", n_workers, 1)
    if isinstance(transcription, (list, tuple)):
        if len(transcription) != len(problems):
            raise InputShapeError(f"{len(transcription)} transcriptions for {len(problems)} "
                                  "problems; give one, or one per problem")
        trs = list(transcription)
    else:
        trs = [transcription] * len(problems)
    if scheduler is None:
        return [_solve_record(p, t, o, solve_kwargs) for p, t, o in zip(problems, trs, opts)]
    client, own_client, cluster, _, _ = _connect(scheduler, n_workers, len(problems))
    try:
        futures = [client.submit(_remote_solve, _dumps(p), t, o, solve_kwargs, pure=False)
                   for p, t, o in zip(problems, trs, opts)]
        raw = client.gather(futures)
    finally:
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()
    out = []
    for p, (kind, payload) in zip(problems, raw):
        if kind == "ok":
            payload = dataclasses.replace(_loads(payload), problem=p)
        out.append((kind, payload))
    return out


# ---- multi-start ------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class StartRun:
    """One start of a multi-start.

    Attributes
    ----------
    index : int
        Position in :attr:`MultiStartResult.starts`.
    start : dict
        The starting design ``{name: value}`` (variables' units).
    success : bool
        The solve converged and its optimum verified (:attr:`DesignResult.success`).
    status : str
        IPOPT's return status (``'error'`` for a model error before IPOPT ran).
    objective : float
        Verified objective of the optimum (NaN for a failed start).
    iterations : int or None
    wall_time : float
        Wall time of the solve (s).
    optimum : int or None
        Position of its local optimum in :attr:`MultiStartResult.optima` (None: failed).
    parameters : dict or None
        The design the solve ended on (the last iterate for an IPOPT failure, if known).
    error : str or None
        Why the start failed.
    """

    index: int
    start: dict
    success: bool
    status: str
    objective: float
    iterations: int | None
    wall_time: float
    optimum: int | None = None
    parameters: dict | None = None
    error: str | None = None


@dataclasses.dataclass(frozen=True, eq=False)
class LocalOptimum:
    """A distinct verified local optimum of a multi-start.

    Attributes
    ----------
    result : DesignResult
        The best-verified solve that reached it.
    objective : float
        Its verified objective (``result.objective['optimal_verified']``).
    starts : tuple of int
        The starts that reached it.
    """

    result: DesignResult
    objective: float
    starts: tuple

    @property
    def parameters(self) -> dict[str, float]:
        """The optimum's design ``{name: value}``."""
        return dict(self.result.parameters)


def _unit_coordinates(problem, params):
    z = []
    for v in problem.variables:
        lo, hi = v.scaled_bounds()
        z.append((v.to_scaled(params[v.name]) - lo) / (hi - lo))
    return np.asarray(z)


def _group_optima(problem, results, *, design_tol=0.05, objective_rtol=1e-3):
    """Group verified results into distinct local optima (see the module docstring).

    Returns a list of ``(best result, [positions in results])``, best objective first."""
    order = sorted(range(len(results)),
                   key=lambda k: results[k].objective["optimal_verified"])
    groups = []
    for k in order:
        r = results[k]
        z, J = _unit_coordinates(problem, r.parameters), r.objective["optimal_verified"]
        for g in groups:
            rep = results[g[0]]
            Jr = rep.objective["optimal_verified"]
            if np.max(np.abs(z - _unit_coordinates(problem, rep.parameters))) <= design_tol \
                    and abs(J - Jr) <= objective_rtol * abs(Jr):
                g.append(k)
                break
        else:
            groups.append([k])
    return [(results[g[0]], g) for g in groups]


@dataclasses.dataclass(frozen=True, eq=False)
class MultiStartResult:
    """Outcome of :func:`multi_start`.

    Attributes
    ----------
    optima : tuple of LocalOptimum
        The distinct verified local optima, best (lowest verified objective) first.
    runs : tuple of StartRun
        Every start, in order, with its outcome.
    starts : numpy.ndarray
        ``(n, n_variables)`` starting designs.
    variable_names : tuple of str
    method : str
        How the starts were made (``'sobol'``, ``'lhs'`` or ``'given'``).
    seed : int or None
    mode : str
        ``'serial'`` or ``'dask'``.
    wall_time : float
        Wall time of the whole multi-start (s).
    """

    optima: tuple
    runs: tuple
    starts: np.ndarray
    variable_names: tuple
    method: str
    seed: int | None
    mode: str
    wall_time: float

    @property
    def best(self) -> DesignResult:
        """The :class:`DesignResult` of the best verified optimum.

        Raises
        ------
        SolverError
            No start reached a verified optimum (every failure is in the message).
        """
        if not self.optima:
            why = "; ".join(f"start {r.index}: {r.error}" for r in self.runs)
            raise SolverError(f"no start of the multi-start reached a verified optimum ({why})",
                              status="no_verified_optimum", stats={})
        return self.optima[0].result

    @property
    def failures(self) -> tuple[StartRun, ...]:
        """The starts that did not reach a verified optimum."""
        return tuple(r for r in self.runs if not r.success)

    @property
    def objectives(self) -> list[float]:
        """Verified objectives of the distinct optima, best first."""
        return [o.objective for o in self.optima]

    def summary(self) -> str:
        """A human-readable report: the optima, then every start."""
        n = len(self.runs)
        lines = [f"multi-start: {n} starts ({self.method}, seed {self.seed}, {self.mode}), "
                 f"{len(self.optima)} distinct verified optima, {len(self.failures)} failed, "
                 f"{self.wall_time:.1f} s"]
        for k, o in enumerate(self.optima):
            p = ", ".join(f"{a}={b:.6g}" for a, b in o.parameters.items())
            lines.append(f"  optimum {k}: verified {o.objective:.6g} from starts "
                         f"{', '.join(map(str, o.starts))}: {p}")
        for r in self.runs:
            if r.success:
                lines.append(f"  start {r.index}: {r.status}, {r.iterations} iterations, "
                             f"{r.wall_time:.1f} s -> optimum {r.optimum} "
                             f"({r.objective:.6g})")
            else:
                lines.append(f"  start {r.index}: FAILED ({r.status}, {r.wall_time:.1f} s): "
                             f"{r.error}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able summary (each optimum's ``DesignResult.to_dict()`` included)."""
        return {"method": self.method, "seed": self.seed, "mode": self.mode,
                "wall_time": self.wall_time, "variables": list(self.variable_names),
                "starts": self.starts.tolist(),
                "optima": [{"objective": o.objective, "starts": list(o.starts),
                            "parameters": o.parameters, "result": o.result.to_dict()}
                           for o in self.optima],
                "runs": [dataclasses.asdict(r) for r in self.runs]}


def _why_invalid(res):
    reasons = [f"constraint {c.name} ({c.scenario}) violated in the exact re-simulation "
               f"(margin {c.margin:.3g})" for c in res.constraints if not c.satisfied]
    for scen, run in res.verification.get("optimal", {}).items():
        verdict = getattr(run.result, "verdict", None)
        if verdict is not None and not verdict.valid:
            reasons += [f"scenario {scen}: {r}" for r in verdict.reasons]
    return "; ".join(reasons) or "the optimum did not verify"


def _starts_array(problem, starts, seed, method):
    names = problem.variable_names
    if isinstance(starts, (int, np.integer)) and not isinstance(starts, bool):
        return start_points(problem, int(starts), seed=seed, method=method), method
    if isinstance(starts, (str, bytes, bool)) or starts is None:
        raise ParameterError(f"starts must be a number of starts or an array of starting "
                             f"designs, got {starts!r}")
    if isinstance(starts, Sequence) and starts and isinstance(starts[0], Mapping):
        rows = [with_initial(problem, s).initial_parameters() for s in starts]
        idx = [problem.plant.p_names.index(n) for n in names]
        arr = np.asarray([r[idx] for r in rows])
    else:
        try:
            arr = np.asarray(starts, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"starts must be a number of starts or an array of "
                                 f"starting designs, got {starts!r}") from None
        if arr.ndim == 1 and len(names) == 1:
            arr = arr[:, None]
        if arr.ndim != 2 or arr.shape[1] != len(names) or arr.shape[0] < 1:
            raise InputShapeError(f"starts must be an (n, {len(names)}) array of designs "
                                  f"({', '.join(names)}), got shape {arr.shape}")
    for row in arr:
        with_initial(problem, row)                     # bounds checked, with the name
    return arr, "given"


def multi_start(problem: DesignProblem,
                starts: int | ArrayLike | Sequence[Mapping[str, float]] = 8, *,
                seed: int | None = 0, method: str = "sobol",
                transcription: Transcription | str = "auto", options: IpoptOptions | None = None,
                scheduler: str | distributed.Client | None = None, n_workers: int | None = None,
                include_initial: bool = False, design_tol: float = 0.05,
                objective_rtol: float = 1e-3, backoff_rounds: int = 3) -> MultiStartResult:
    """Solve ``problem`` from many starting designs; every distinct verified local optimum.

    Parameters
    ----------
    problem : DesignProblem
    starts : int or array_like, optional
        The number of starting designs made by :func:`start_points` (default 8), or the
        designs themselves: an ``(n, n_variables)`` array (variables' units, in the order
        of ``problem.variables``) or a sequence of ``{name: value}`` mappings.
    seed : int or None, keyword-only
        Seed of the start points (default 0).
    method : {'sobol', 'lhs'}, keyword-only
        Sampling of the start points (default scrambled Sobol).
    transcription, options : keyword-only
        As in :func:`solve` (default ``'auto'``, ``IpoptOptions()``).
    scheduler : None, 'local', str or distributed.Client, keyword-only
        Where the solves run (:func:`solve_many`; default serially in this process).
    n_workers : int, optional, keyword-only
        Workers of a local Dask cluster.
    include_initial : bool, keyword-only
        Also start from ``problem``'s own initial design (first; default False).
    design_tol : float, keyword-only
        Largest difference of two optima in any design coordinate, scaled to the unit box
        in the optimizer's coordinates, for them to be the same optimum (default 0.05).
    objective_rtol : float, keyword-only
        Largest relative difference of their verified objectives (default 1e-3).
    backoff_rounds : int, keyword-only
        Passed to :func:`solve`.

    Returns
    -------
    MultiStartResult
        ``optima`` ranked by verified objective, each with its :class:`DesignResult`;
        ``runs`` with every start's outcome; ``failures``.

    Raises
    ------
    ParameterError
        Bad options, or a starting design outside the bounds.
    InputShapeError
        A starts array of the wrong shape.

    Example
    -------
    >>> ms = multi_start(seat_problem(), starts=8, seed=3)             # doctest: +SKIP
    >>> print(ms.summary())
    """
    problem = _check_problem(problem)
    flag("include_initial", include_initial)
    design_tol = number("design_tol", design_tol, positive=True)
    objective_rtol = number("objective_rtol", objective_rtol, positive=True)
    arr, how = _starts_array(problem, starts, seed, method)
    if include_initial:
        init = problem.initial_parameters()
        arr = np.vstack([[init[problem.plant.p_names.index(n)] for n in problem.variable_names],
                         arr])
    tic = time.perf_counter()
    problems = [with_initial(problem, row) for row in arr]
    records = solve_many(problems, transcription, options, scheduler=scheduler,
                         n_workers=n_workers, backoff_rounds=backoff_rounds)
    names = problem.variable_names
    good = [(k, out) for k, (kind, out) in enumerate(records) if kind == "ok" and out.success]
    groups = _group_optima(problem, [r for _, r in good], design_tol=design_tol,
                          objective_rtol=objective_rtol)
    where = {}
    optima = []
    for j, (rep, members) in enumerate(groups):
        idx = tuple(sorted(good[m][0] for m in members))
        for k in idx:
            where[k] = j
        optima.append(LocalOptimum(rep, float(rep.objective["optimal_verified"]), idx))
    runs = []
    for k, (kind, out) in enumerate(records):
        start = {n: float(x) for n, x in zip(names, arr[k])}
        if kind == "ok":
            err = None
            if not out.success:
                err = _why_invalid(out)
            runs.append(StartRun(k, start, bool(out.success), out.status,
                                 float(out.objective["optimal_verified"]) if out.success
                                 else math.nan, out.iterations,
                                 float(out.timings.get("total", math.nan)), where.get(k),
                                 dict(out.parameters), err))
        else:
            runs.append(StartRun(k, start, False, out["status"], math.nan, out["iterations"],
                                 float(out["wall_time"]), None, out["last_parameters"],
                                 out["error"]))
    mode = "serial" if scheduler is None else "dask"
    return MultiStartResult(tuple(optima), tuple(runs), arr, names, how,
                            seed if how != "given" else None, mode,
                            time.perf_counter() - tic)
