"""Frequency-domain design for stationary random roads (ISO 8608).

:class:`FrequencyDomain` is a :class:`~passenger_ocp.ocp.transcription.Transcription`:
``solve(problem, FrequencyDomain(), options)`` optimizes the design variables on the
*expected* objective of the plant linearized at its moving operating point, for the
road spectrum each scenario carries (:func:`random_road_scenario`); path constraints
become ``sigma_factor``-sigma bounds. :func:`solve` re-simulates each scenario's road
realization with the exact nonlinear model. :func:`expected_values` gives the expected
objective, mean squares and sigmas of a design. Theory, accuracy and its limits
(measured per ISO road class): ``docs/ocp.md``.

Example
-------
>>> from passenger_ocp.ocp import FrequencyDomain, random_road_scenario, solve, suspension_problem
>>> pb = suspension_problem(scenarios=[random_road_scenario("B", speed=15.0, duration=40.0)])
>>> r = solve(pb, FrequencyDomain(frequencies=100))                  # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputShapeError, ParameterError
from .problem import DesignProblem
from .scenarios import RoadSpectrum
from .transcription import (Transcription, TranscribedProblem, design_block,
                            evaluation_function, metric_rows)

if TYPE_CHECKING:
    from .options import IpoptOptions
    from .scenarios import Scenario

__all__ = ["random_road_scenario", "FrequencyDomain", "expected_values"]


def random_road_scenario(road_class: str = "B", *, speed: float = 10.0,
                         duration: float = 30.0, seed: int = 1, dt: float = 2e-3,
                         settle: float = 3.0, band: tuple[float, float] = (0.011, 2.83),
                         weight: float = 1.0, name: str | None = None) -> Scenario:
    """An ISO 8608 random-road scenario: its spectrum and one realization.

    Parameters
    ----------
    road_class : str
        ISO 8608 class ('A'..'H'; G_d(n0) the class's geometric mean, waviness 2).
    speed : float
        m/s.
    duration : float
        Length of the realization in time (s); the road is ``speed * duration + 10`` m.
    seed : int
    dt : float
        Sample step (s).
    settle : float
        Start of the averaging window of the time-domain verification (s): the run
        starts at rest and needs a few seconds to become stationary (the scenario's
        ``window`` is ``(settle, duration)``).
    band : tuple
        Spatial band (cycles/m).

    Returns
    -------
    Scenario
        With ``speed``, the averaging ``window`` and the ``spectrum``
        (:class:`RoadSpectrum`) set.
    """
    import vehicle

    from .scenarios import road_scenario

    prm = vehicle.HalfCarParameters()
    L = prm.a + prm.b
    road = vehicle.iso8608(road_class, length=speed * duration + L + 10.0, seed=seed,
                           band=band)
    sc = road_scenario(road, speed=speed, duration=duration, dt=dt, lead=L + 5.0,
                       weight=weight,
                       name=name or f"iso8608_{road_class}_{speed:g}mps_seed{seed}")
    spec = RoadSpectrum(road.gd_n0, road.waviness, road.n0, tuple(road.band), float(speed),
                        float(L), road.road_class)
    return dataclasses.replace(sc, window=(float(settle), float(sc.t[-1])), spectrum=spec)


def _spectrum_of(sc):
    spec = sc.spectrum
    if spec is None:
        raise InputShapeError(f"scenario {sc.name!r} has no road spectrum: build it with "
                              "random_road_scenario()")
    return spec


@dataclasses.dataclass(frozen=True)
class FrequencyDomain(Transcription):
    """Frequency-domain "transcription" for stationary random roads.

    The design is optimized on the expected (stationary, linearized) objective; path
    constraints become ``sigma_factor``-sigma bounds. ``solve`` re-simulates the
    scenario's road realization with the exact nonlinear model.

    Parameters
    ----------
    frequencies : int
        Number of log-spaced frequencies over the road band (>= 8, default 200).
    f_min, f_max : float, optional
        Clip the band (Hz).
    sigma_factor : float
        Path constraints hold at ``y_eq +- sigma_factor * sigma_y`` (default 3); the
        verification then checks the same on the time-domain run (mean +- 3 std over the
        scenario's window), not its peaks.
    hessian_approximation : {'limited-memory', 'exact'}
        Overrides :class:`IpoptOptions`' choice (default L-BFGS).
    parallelization : {'serial', 'thread'}

    Raises
    ------
    ParameterError
        An option of the wrong type or out of range.

    Example
    -------
    >>> pb = suspension_problem(scenarios=[random_road_scenario("B", speed=15.0)])  # doctest: +SKIP
    >>> solve(pb, FrequencyDomain(frequencies=100))                               # doctest: +SKIP
    """

    frequencies: int = 200
    f_min: float | None = None
    f_max: float | None = None
    sigma_factor: float = 3.0
    hessian_approximation: str = "limited-memory"
    parallelization: str = "thread"

    def __post_init__(self):
        if self.hessian_approximation not in ("limited-memory", "exact"):
            raise ParameterError("hessian_approximation must be 'limited-memory' or 'exact', "
                                 f"got {self.hessian_approximation!r}")
        if isinstance(self.frequencies, bool) or not isinstance(self.frequencies, int) \
                or self.frequencies < 8:
            raise ParameterError(f"frequencies must be an int >= 8, got {self.frequencies!r}")
        if not (isinstance(self.sigma_factor, (int, float)) and self.sigma_factor > 0):
            raise ParameterError(f"sigma_factor must be > 0, got {self.sigma_factor!r}")
        if self.parallelization not in ("serial", "thread"):
            raise ParameterError("parallelization must be 'serial' or 'thread'")

    def grid(self, spec: RoadSpectrum) -> tuple[np.ndarray, np.ndarray]:
        """Frequencies (Hz) and trapezoid weights (Hz) for a :class:`RoadSpectrum`."""
        lo, hi = spec.frequency_band()
        lo = max(lo, self.f_min) if self.f_min is not None else lo
        hi = min(hi, self.f_max) if self.f_max is not None else hi
        f = np.geomspace(lo, hi, self.frequencies)
        w = np.zeros_like(f)
        df = np.diff(f)
        w[:-1] += 0.5 * df
        w[1:] += 0.5 * df
        return f, w

    def build(self, problem: DesignProblem) -> FrequencyProblem:
        """Transcribe ``problem``; returns a :class:`TranscribedProblem` (of expected
        values, without time trajectories)."""
        return _build(problem, self)

    def solver_options(self, options: IpoptOptions) -> dict[str, Any]:
        opts = options.to_casadi()
        opts["ipopt.hessian_approximation"] = self.hessian_approximation
        return opts

    def constraint_extremes(self, values: ArrayLike, t: ArrayLike,
                            window: tuple[float, float] | None) -> tuple[float, float]:
        """Mean -+ ``sigma_factor`` standard deviations of the verified signal over the
        scenario's averaging window (what the frequency-domain bound constrains)."""
        y = np.asarray(values, dtype=float)
        if window is not None:
            t = np.asarray(t)
            y = y[(t >= window[0]) & (t <= window[1])]
        mu, sd = float(np.mean(y)), float(np.std(y))
        return mu - self.sigma_factor * sd, mu + self.sigma_factor * sd


def _linearization(plant, names):
    """``lin(x0, u0, theta) -> (A, B, C, D)`` of the plant's rhs and the named signals."""
    x = ca.SX.sym("x", plant.nx)
    u = ca.SX.sym("u", plant.nu)
    th = ca.SX.sym("theta", plant.ntheta)
    f = plant.rhs()(x, u, th)
    y = plant.signal_function(list(names))(x, u, th)
    return ca.Function("linearization", [x, u, th],
                       [ca.jacobian(f, x), ca.jacobian(f, u), ca.jacobian(y, x),
                        ca.jacobian(y, u), y], ["x", "u", "theta"], ["A", "B", "C", "D", "y"])


def _road_columns(plant):
    names = plant.input_names
    need = ("road_z_f", "road_z_r", "road_vz_f", "road_vz_r")
    for n in need:
        if n not in names:
            raise ParameterError(f"{plant.name} has no road input {n!r}: the frequency-domain "
                                 "design needs a vehicle plant (VehiclePassengerPlant)")
    return [names.index(n) for n in need]


def _mean_squares(A, B, C, D, cols, freqs, weights, psd, tau, parallel):
    """MX: mean squares of the signals ``C x + D u`` (vector) for the road spectrum."""
    nx = A.size1()
    ny = C.size1()
    Bc = ca.horzcat(*[B[:, j] for j in cols])                   # nx x 4
    Dc = ca.horzcat(*[D[:, j] for j in cols])                   # ny x 4
    Am = ca.MX.sym("A", A.sparsity())
    Bm = ca.MX.sym("B", Bc.sparsity())
    Cm = ca.MX.sym("C", C.sparsity())
    Dm = ca.MX.sym("D", Dc.sparsity())
    om = ca.MX.sym("omega")
    br = ca.MX.sym("br", 4)
    bi = ca.MX.sym("bi", 4)
    wg = ca.MX.sym("weight")
    I = ca.MX(ca.DM.eye(nx))
    M = ca.vertcat(ca.horzcat(-Am, -om * I), ca.horzcat(om * I, -Am))
    rhs = ca.vertcat(ca.mtimes(Bm, br), ca.mtimes(Bm, bi))
    X = ca.solve(M, rhs, "csparse")
    Yr = ca.mtimes(Cm, X[:nx]) + ca.mtimes(Dm, br)
    Yi = ca.mtimes(Cm, X[nx:]) + ca.mtimes(Dm, bi)
    one = ca.Function("psd_point", [Am, Bm, Cm, Dm, om, br, bi, wg], [wg * (Yr ** 2 + Yi ** 2)])
    nf = freqs.size
    w = 2 * np.pi * freqs
    # road input vector per unit front elevation: (1, e^{-jw tau}, jw, jw e^{-jw tau})
    c, s = np.cos(w * tau), -np.sin(w * tau)
    BR = np.vstack([np.ones(nf), c, np.zeros(nf), -w * s])
    BI = np.vstack([np.zeros(nf), s, w, w * c])
    fm = one.map(nf, parallel, 2) if parallel == "thread" else one.map(nf)
    out = fm(A, Bc, C, Dc, ca.DM(w).T, ca.DM(BR), ca.DM(BI), ca.DM(weights * psd).T)
    return ca.sum2(out)                                          # ny x 1


def expected_values(problem: DesignProblem, parameters: Mapping[str, float] | None = None,
                    transcription: FrequencyDomain | None = None
                    ) -> dict[str, dict[str, Any]]:
    """Stationary mean squares, expected objective and constraint sigmas of a design.

    Returns
    -------
    dict
        ``{scenario: {'objective': J, 'terms': {...}, 'sigma': {signal: sigma},
        'mean': {signal: y_eq}}}``.
    """
    tr = FrequencyDomain() if transcription is None else transcription
    tp = tr.build(problem)
    p = problem.initial_parameters() if parameters is None else problem.parameters_with(parameters)
    w = tp.w0.copy()
    for k, v in enumerate(problem.variables):
        w[k] = v.to_scaled(float(p[problem.plant.p_names.index(v.name)]))
    return tp.details(w)


def _build(problem, tr):
    if not isinstance(problem, DesignProblem):
        raise ParameterError(f"expected a DesignProblem, got {type(problem).__name__}")
    tic = time.perf_counter()
    pb, plant = problem, problem.nlp_plant
    cols = _road_columns(plant)
    db = design_block(pb)
    P, x_eq, w0 = db.P, db.x_eq, db.w0
    thf = plant.theta_function()
    # the objective as weighted mean squares of signals, per component
    mparts = [tuple(mp) + (None,) * (5 - len(mp))
              for mp in pb.nlp_objective.mean_square_parts(plant)]
    sig_names = [n for _, _, names, _, _ in mparts for n in names]
    con_names = [plant.resolve_signal(c.signal) for c in pb.constraints]
    all_names = list(dict.fromkeys(sig_names + con_names))
    lin = _linearization(plant, all_names)
    g_list, lbg, ubg = [db.g_eq], [0.0] * db.g_eq.numel(), [0.0] * db.g_eq.numel()
    J_terms, parts, details, cmaxs, cmins = [], [], [], [], []
    backoff_rows = {}
    for sc in pb.scenarios:
        spec = _spectrum_of(sc)
        x0 = plant.initial_state(x_eq, sc)
        u0 = ca.DM.zeros(plant.nu)                 # road inputs: zero mean
        theta = thf(P, x0, u0)
        A, B, C, D, y0 = lin(x0, u0, theta)
        f, wq = tr.grid(spec)
        psd = spec.temporal_psd(f)
        ms = _mean_squares(A, B, C, D, cols, f, wq, psd, spec.wheelbase / spec.speed,
                           tr.parallelization)
        idx = [all_names.index(n) for n in sig_names]
        comp, terms = [], []
        for _, w_part, names, weights, transform in mparts:
            tp_ = [weights[i] * ms[all_names.index(n)] for i, n in enumerate(names)]
            c_ms = ca.sum1(ca.vertcat(*tp_))
            comp.append(ca.sqrt(c_ms) if transform == "sqrt" else c_ms)
            terms += [w_part * t for t in tp_] if len(mparts) > 1 else tp_
        terms = ca.vertcat(*terms)
        J = sum(w_part * c for (_, w_part, _, _, _), c in zip(mparts, comp)) \
            if len(mparts) > 1 else comp[0]
        J_terms.append(J)
        parts.append(ca.vertcat(*comp))
        metric_rows(pb, sc, parts[-1], g_list, lbg, ubg, backoff_rows)
        sig = ca.sqrt(ms + 1e-30)
        cmax, cmin = [], []
        for c, n in zip(pb.constraints, con_names):
            j = all_names.index(n)
            mean = y0[j]
            hi_v = mean + tr.sigma_factor * sig[j]
            lo_v = mean - tr.sigma_factor * sig[j]
            cmax.append(hi_v)
            cmin.append(lo_v)
            scl = max(abs(b) for b in (c.lower, c.upper) if b is not None) or 1.0
            if c.relative:
                hi_v, lo_v = hi_v - mean, lo_v - mean
            if c.upper is not None:
                g_list.append(hi_v / scl)
                lbg.append(-np.inf)
                ubg.append(c.upper / scl)
            if c.lower is not None:
                g_list.append(lo_v / scl)
                lbg.append(c.lower / scl)
                ubg.append(np.inf)
        cmaxs.append(ca.vertcat(*cmax) if cmax else ca.DM.zeros(0))
        cmins.append(ca.vertcat(*cmin) if cmin else ca.DM.zeros(0))
        details.append((sc.name, terms, sig, y0, idx))
    w = ca.vertcat(db.s, db.we)
    J_total = sum(sc.weight * J for sc, J in zip(pb.scenarios, J_terms))
    g = ca.vertcat(*g_list)
    ev0 = ca.Function("J0", [w], [J_total])
    J0 = float(ev0(np.array(w0)))
    J_scale = J0 if J0 > 0 else 1.0
    nlp = {"x": w, "f": J_total / J_scale, "g": g}
    eval_fn = evaluation_function(w, J_total, J_terms, parts, db, cmaxs, cmins,
                                  len(pb.constraints))
    det_fn = ca.Function("details", [w], [e for d in details for e in (d[1], d[2], d[3])])
    return FrequencyProblem(
        problem=pb, transcription=tr, nlp=nlp, w0=np.array(w0, float),
        lbw=np.array(db.lbw, float), ubw=np.array(db.ubw, float), lbg=np.array(lbg, float),
        ubg=np.array(ubg, float),
        sizes={"variables": int(w.numel()), "constraints": int(g.numel()),
               "design": db.n_design, "equilibrium": db.eq.nw, "frequencies": tr.frequencies},
        build_time=time.perf_counter() - tic, J0=J0, J_scale=J_scale, eval_fn=eval_fn,
        parameter_fn=ca.Function("parameters", [w], [P]),
        part_names=tuple(label for label, _, _, _, _ in mparts),
        equilibrium_description=db.eq.description, eq_block=db.eq, n_design=db.n_design,
        constraint_names=tuple(c.name for c in pb.constraints),
        objective_names=tuple(sig_names), details_fn=det_fn,
        details_layout=[(d[0], d[4]) for d in details], signal_names=tuple(all_names),
        backoff_rows=backoff_rows)


@dataclasses.dataclass(eq=False)
class FrequencyProblem(TranscribedProblem):
    """A :class:`TranscribedProblem` of expected values, without time trajectories.

    Attributes
    ----------
    details_fn : casadi.Function
        ``w -> (terms, sigma, mean)`` per scenario.
    details_layout : list
        ``(scenario, objective signal indices)`` per scenario.
    signal_names : tuple of str
        The signals of ``sigma`` and ``mean`` (objective and constraints).
    """

    details_fn: ca.Function = None
    details_layout: list = dataclasses.field(default_factory=list)
    signal_names: tuple = ()

    def trajectory(self, w: ArrayLike, block_index: int) -> tuple[np.ndarray, np.ndarray]:
        raise ParameterError("a frequency-domain design has no optimizer trajectory; use "
                             "grid='verified'")

    def sample(self, name: str, w: ArrayLike, block_index: int, grid: str
               ) -> tuple[np.ndarray, np.ndarray]:
        return self.trajectory(w, block_index)

    def details(self, w: ArrayLike) -> dict[str, dict[str, Any]]:
        """``{scenario: {'objective', 'terms', 'sigma', 'mean'}}`` at ``w``."""
        meta, all_names, sig_names = self.details_layout, self.signal_names, \
            self.objective_names
        out = self.details_fn(w)
        res = {}
        for k, (name, idx) in enumerate(meta):
            terms = np.asarray(out[3 * k]).ravel()
            sig = np.asarray(out[3 * k + 1]).ravel()
            mean = np.asarray(out[3 * k + 2]).ravel()
            res[name] = {"objective": float(terms.sum()),
                         "terms": dict(zip(sig_names, map(float, terms))),
                         "sigma": dict(zip(all_names, map(float, sig))),
                         "mean": dict(zip(all_names, map(float, mean)))}
        return res
