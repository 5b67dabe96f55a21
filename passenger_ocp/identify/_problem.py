"""The identification problem, its IPOPT solve and the comparison without fitting."""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputShapeError, ParameterError, SolverError
from ..parameters import resolve_passenger
from ._data import Curve, ParameterGroup
from ._linear import _ConditionModel, _modal_setup, _response
from ._result import IdentificationResult

if TYPE_CHECKING:
    from ..parameters import PassengerParameters

class IdentificationProblem:
    """Fit parameter multipliers to measured curves.

    Parameters
    ----------
    curves : sequence of Curve
        The data (names unique).
    parameters : sequence of ParameterGroup or str
        The fitted multipliers; a string ``'k_seat'`` or ``'k_axial_L*'`` is a group of its
        own with the default bounds (0.2-5).
    passenger : PassengerParameters, str or None
        Starting parameter set (a preset name or a TOML file; default ``'paper'``); the
        multipliers act on its entries of the parameter vector (and on the postural-control
        gains of the conditions that have them).
    regularization : float
        ``lambda >= 0``: adds ``lambda * sum(log(multiplier)^2)`` to the objective (pulls
        towards the starting set).
    confidence : float
        Level of the reported confidence intervals (default 0.95).
    compiled : bool
        Evaluate the linearization blocks (and their derivatives) as compiled C code
        (:mod:`passenger_ocp.compiled`; the first use on a machine compiles, about a
        minute per condition, then the library is cached). Same numbers to round-off.
    method : {'auto', 'solve'}
        Frequency response by one eigendecomposition for all frequencies (``'auto'``,
        when its eigenvector basis is well conditioned) or by one linear solve per
        frequency (``'solve'``). Both are exact.

    Examples
    --------
    >>> prob = IdentificationProblem([curve], ["k_axial_*", "b_seat"])   # doctest: +SKIP
    >>> res = prob.solve()                                              # doctest: +SKIP
    >>> res.multipliers, res.eq40                                       # doctest: +SKIP
    """

    def __init__(self, curves: Iterable[Curve], parameters: Iterable[ParameterGroup | str], *,
                 passenger: PassengerParameters | str | Path | None = None,
                 regularization: float = 0.0, confidence: float = 0.95,
                 compiled: bool = False, method: str = "auto") -> None:
        curves = list(curves)
        if not curves:
            raise InputShapeError("an identification needs at least one curve")
        for c in curves:
            if not isinstance(c, Curve):
                raise InputShapeError(f"curves must be Curve objects, got {c!r}")
        names = [c.name for c in curves]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise InputShapeError(f"curve names must be unique; repeated: {', '.join(dup)}")
        groups: list[ParameterGroup] = []
        for g in parameters:
            groups.append(g if isinstance(g, ParameterGroup) else ParameterGroup(str(g)))
        gnames = [g.name for g in groups]
        dup = sorted({n for n in gnames if gnames.count(n) > 1})
        if dup:
            raise ParameterError(f"parameter group names must be unique; repeated: "
                                 f"{', '.join(dup)}")
        if not (isinstance(regularization, (int, float)) and math.isfinite(regularization)
                and regularization >= 0):
            raise ParameterError(f"regularization must be a number >= 0, got "
                                 f"{regularization!r}")
        if not (isinstance(confidence, float) and 0 < confidence < 1):
            raise ParameterError(f"confidence must be in (0, 1), got {confidence!r}")
        if method not in ("auto", "solve"):
            raise ParameterError(f"method must be 'auto' or 'solve', got {method!r}")
        self.method = method
        self.curves = curves
        self.groups = groups
        self.base = resolve_passenger(passenger)
        self.regularization = float(regularization)
        self.confidence = confidence
        # one model per postural structure, one block function per condition
        conds: dict[str, tuple[Any, list[str]]] = {}
        for c in curves:
            conds.setdefault(c.condition.name, (c.condition, []))
            if conds[c.condition.name][0] != c.condition:
                raise InputShapeError(f"two different test conditions are named "
                                      f"{c.condition.name!r}")
            if c.output not in conds[c.condition.name][1]:
                conds[c.condition.name][1].append(c.output)
        models: dict = {}
        self._conds = {}
        for name, (cond, outs) in conds.items():
            self._conds[name] = _ConditionModel(cond, self.base, groups, outs, models)
            if compiled:
                self._conds[name].compile()
        used = np.zeros(len(groups), bool)
        for cm in self._conds.values():
            used |= cm.S.any(axis=0)
        for g, grp in enumerate(groups):
            # every member must exist in at least one condition's model
            allnames = sorted({n for cm in self._conds.values() for n in cm.model.p_names})
            grp.resolve(allnames)
            if not used[g]:
                raise ParameterError(f"parameter group {grp.name!r} scales no parameter in "
                                     "any condition (all its members are fixed by the "
                                     "conditions)")
        bounds = []
        for g, grp in enumerate(groups):
            vals = {}
            for cm in self._conds.values():
                for i in np.nonzero(cm.S[:, g])[0]:
                    vals[cm.model.p_names[i]] = cm.p0[i]
            bounds.append(grp.multiplier_bounds(list(vals.values())))
        self.lower = np.log([b[0] for b in bounds])
        self.upper = np.log([b[1] for b in bounds])
        self._weights = {}
        for c in curves:
            sel = c.in_band
            f = c.freq[sel]
            w = np.zeros_like(f)
            w[1:] += 0.5 * np.diff(f)
            w[:-1] += 0.5 * np.diff(f)
            self._weights[c.name] = np.sqrt(c.weight * w / (f[-1] - f[0]))
        self._cache: dict = {}
        self.n_residuals = sum((2 if c.fit == "complex" else 1) * int(c.in_band.sum())
                               for c in curves) + (len(groups) if self.regularization else 0)
        self.n_evaluations = {"residual": 0, "jacobian": 0}

    @property
    def ntheta(self) -> int:
        """Number of fitted multipliers."""
        return len(self.groups)

    # ---- model responses -----------------------------------------------------------------
    def _responses(self, theta, jac):
        out = {}
        for cname, cm in self._conds.items():
            curves = [c for c in self.curves if c.condition.name == cname]
            fr = np.unique(np.concatenate([c.freq for c in curves]))
            s = 2j * np.pi * fr
            key = (theta.tobytes(), fr.tobytes())
            cached = cm._modal if cm._modal is not None and cm._modal[0] == key else None
            vals, ders = cm.blocks(theta, jac)
            setup = cached[1] if cached is not None else None
            if setup is None and self.method == "auto":
                setup = _modal_setup(vals, s)
                cm._modal = (key, setup)
            G, dG = _response(vals, ders, s, self.method, setup)
            y0 = vals[8][:, 0]
            dy0 = ders[8][:, 0, :] if jac else None
            g = self.base.g
            for c in curves:
                o = cm.outputs.index(c.output)
                idx = np.searchsorted(fr, c.freq)
                T = c.sign * G[o, idx]
                dT = c.sign * dG[o, idx, :] if jac else None
                if c.quantity == "apparent_mass":
                    sc = 2j * np.pi * c.freq
                    T = T / sc
                    dT = dT / sc[:, None] if jac else None
                    if c.normalized:
                        M0 = y0[o] / g
                        if jac:
                            dT = dT / M0 - T[:, None] * (dy0[o] / g / M0 ** 2)[None, :]
                        T = T / M0
                out[c.name] = (T, dT)
        return out

    def responses(self, theta: ArrayLike | None = None) -> dict[str, np.ndarray]:
        """Model responses at each curve's data frequencies: ``{curve: complex array}``."""
        th = self._theta(theta)
        return {k: v[0] for k, v in self._responses(th, False).items()}

    def _theta(self, theta):
        if theta is None:
            return np.zeros(self.ntheta)
        th = np.asarray(theta, dtype=float).ravel()
        if th.shape != (self.ntheta,) or not np.all(np.isfinite(th)):
            raise InputShapeError(f"theta must be {self.ntheta} finite log-multipliers, got "
                                  f"shape {th.shape}")
        return th

    def _assemble(self, theta, jac):
        resp = self._responses(theta, jac)
        r, J = [], []
        for c in self.curves:
            T, dT = resp[c.name]
            sel = c.in_band
            w = self._weights[c.name]
            d = c.complex_data[sel]
            if c.fit == "complex":
                e = (T[sel] - d) / np.abs(d)
                r += [w * e.real, w * e.imag]
                if jac:
                    de = dT[sel] / np.abs(d)[:, None]
                    J += [w[:, None] * de.real, w[:, None] * de.imag]
            else:
                mag = np.abs(T[sel])
                r.append(w * (mag - c.magnitude[sel]) / c.magnitude[sel])
                if jac:
                    dmag = np.real(np.conj(T[sel])[:, None] * dT[sel]) / mag[:, None]
                    J.append(w[:, None] * dmag / c.magnitude[sel][:, None])
        if self.regularization:
            lam = math.sqrt(self.regularization)
            r.append(lam * theta)
            if jac:
                J.append(lam * np.eye(self.ntheta))
        r = np.concatenate(r)
        return r, (np.vstack(J) if jac else None)

    def clear_cache(self) -> None:
        """Forget every cached evaluation (residuals, Jacobians, modal decompositions)."""
        self._cache = {}
        for cm in self._conds.values():
            cm._modal = None

    def residuals(self, theta: ArrayLike | None = None) -> np.ndarray:
        """Weighted residual vector ``r(theta)``: ``0.5 |r|^2`` is the objective."""
        th = self._theta(theta)
        key = ("r", th.tobytes())
        if key not in self._cache:
            jkey = ("J", th.tobytes())
            if jkey in self._cache:
                return self._cache[jkey][0]
            self.n_evaluations["residual"] += 1
            self._cache = {k: v for k, v in self._cache.items() if k[0] == "J"}
            self._cache[key] = self._assemble(th, False)[0]
        return self._cache[key]

    def jacobian(self, theta: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(r, dr/dtheta)`` with exact derivatives (no finite differences)."""
        th = self._theta(theta)
        key = ("J", th.tobytes())
        if key not in self._cache:
            self.n_evaluations["jacobian"] += 1
            self._cache = {k: v for k, v in self._cache.items() if k[0] == "r"}
            self._cache[key] = self._assemble(th, True)
        return self._cache[key]

    def objective(self, theta: ArrayLike | None = None) -> float:
        """``0.5 |r(theta)|^2``."""
        r = self.residuals(theta)
        return 0.5 * float(r @ r)

    def gradient(self, theta: ArrayLike | None = None) -> np.ndarray:
        """Exact gradient ``J^T r`` of :meth:`objective`."""
        r, J = self.jacobian(theta)
        return J.T @ r

    # ---- solve -------------------------------------------------------------------------
    def solve(self, *, start: ArrayLike | None = None, max_iter: int = 200, tol: float = 1e-8,
              print_level: int = 0, hessian: str = "gauss-newton") -> IdentificationResult:
        """Fit with IPOPT (exact gradient, Gauss-Newton Hessian).

        Parameters
        ----------
        start : array_like, optional
            Starting log-multipliers (default 0: the starting parameter set).
        max_iter, tol : int, float
            IPOPT's iteration limit and convergence tolerance.
        print_level : int
            IPOPT's print level (0 silent, 5 per iteration).
        hessian : {'gauss-newton', 'limited-memory'}
            Hessian of the objective given to IPOPT.

        Returns
        -------
        IdentificationResult

        Raises
        ------
        SolverError
            If IPOPT fails (status and iterate attached).
        """
        if hessian not in ("gauss-newton", "limited-memory"):
            raise ParameterError(f"hessian must be 'gauss-newton' or 'limited-memory', got "
                                 f"{hessian!r}")
        if not self.groups:
            raise ParameterError("nothing to fit: the problem has no parameter groups")
        th0 = self._theta(start)
        th0 = np.clip(th0, self.lower, self.upper)
        tic = time.perf_counter()
        cpu = time.process_time()
        solver = _ipopt_solver(self, max_iter=max_iter, tol=tol, print_level=print_level,
                               hessian=hessian)
        try:
            sol = solver(x0=th0, lbx=self.lower, ubx=self.upper)
        except RuntimeError as err:
            raise SolverError(f"IPOPT failed: {err}", status="exception") from err
        stats = solver.stats()
        wall = time.perf_counter() - tic
        cpu = time.process_time() - cpu
        th = np.asarray(sol["x"]).ravel()
        status = stats.get("return_status", "")
        ok = bool(stats.get("success", False))
        res = IdentificationResult(self, th, success=ok, status=status,
                                   iterations=int(stats.get("iter_count", -1)),
                                   wall_time=wall, cpu_time=cpu)
        if not ok:
            raise SolverError(f"IPOPT did not converge: {status} after "
                              f"{res.iterations} iterations (objective "
                              f"{res.objective:.6g})", status=status, stats=dict(stats),
                              last_iterate=res)
        return res


class _Residual(ca.Callback):
    """``r(theta)`` as a CasADi function with an exact Jacobian (for IPOPT)."""

    def __init__(self, problem):
        ca.Callback.__init__(self)
        self.problem = problem
        self.construct("identification_residuals", {})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.problem.ntheta, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(self.problem.n_residuals, 1)

    def eval(self, arg):
        return [self.problem.residuals(np.asarray(arg[0]).ravel())]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self._jac = _ResidualJacobian(self.problem, name, opts)
        return self._jac


class _ResidualJacobian(ca.Callback):
    def __init__(self, problem, name, opts):
        ca.Callback.__init__(self)
        self.problem = problem
        self.construct(name, opts)

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        if i == 0:
            return ca.Sparsity.dense(self.problem.ntheta, 1)
        return ca.Sparsity.dense(self.problem.n_residuals, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(self.problem.n_residuals, self.problem.ntheta)

    def eval(self, arg):
        return [self.problem.jacobian(np.asarray(arg[0]).ravel())[1]]


def _ipopt_solver(problem, *, max_iter, tol, print_level, hessian):
    cb = _Residual(problem)
    th = ca.MX.sym("theta", problem.ntheta)
    r = cb(th)
    f = 0.5 * ca.sumsqr(r)
    opts = {"ipopt.max_iter": int(max_iter), "ipopt.tol": float(tol),
            "ipopt.print_level": int(print_level), "print_time": False,
            "ipopt.sb": "yes"}
    if hessian == "gauss-newton":
        Jr = ca.jacobian(r, th)
        lf = ca.MX.sym("lam_f")
        hl = ca.Function("gauss_newton", [th, ca.MX.sym("p", 0), lf, ca.MX.sym("lam_g", 0)],
                         [ca.triu(lf * ca.mtimes(Jr.T, Jr))],
                         ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        opts["hess_lag"] = hl
    else:
        opts["ipopt.hessian_approximation"] = "limited-memory"
    solver = ca.nlpsol("identify", "ipopt", {"x": th, "f": f}, opts)
    solver._callback = cb          # keep the callback alive as long as the solver
    return solver


def compare(curves: Iterable[Curve], passenger: PassengerParameters | str | Path | None = None
            ) -> dict[str, dict[str, Any]]:
    """Compare a parameter set with measured curves, without fitting.

    Parameters
    ----------
    curves : sequence of Curve
        The data (each with its test condition).
    passenger : PassengerParameters, str or None
        Parameters, a preset name or a TOML file (default ``'paper'``).

    Returns
    -------
    dict
        ``{curve name: {'response': complex array at the curve's frequencies, 'eq40':
        Eq. 40 error of the moduli over the curve's band, 'complex_error': ... (curves
        with a phase) or None}}``.

    Examples
    --------
    >>> from passenger_ocp.reference import reference_curve       # doctest: +SKIP
    >>> compare([reference_curve("iso5982_stht")], "calibrated")  # doctest: +SKIP
    """
    prob = IdentificationProblem(curves, (), passenger=passenger)
    resp = prob.responses()
    return {c.name: {"response": resp[c.name], "eq40": c.eq40(resp[c.name]),
                     "complex_error": (c.complex_error(resp[c.name])
                                       if c.phase is not None else None)}
            for c in prob.curves}


def identify(problem: IdentificationProblem, **options: Any) -> IdentificationResult:
    """Solve an :class:`IdentificationProblem` (``problem.solve(**options)``)."""
    if not isinstance(problem, IdentificationProblem):
        raise InputShapeError(f"problem must be an IdentificationProblem, got "
                              f"{type(problem).__name__}")
    return problem.solve(**options)
