"""The result of an identification: multipliers, confidence, fit per curve, reports."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputShapeError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ._problem import IdentificationProblem

class IdentificationResult:
    """Fitted multipliers, their confidence, the fit per curve.

    Attributes
    ----------
    theta : numpy.ndarray
        Fitted log-multipliers.
    multipliers : dict
        ``{group: multiplier}``.
    values : dict
        ``{parameter: fitted value}`` of every scaled entry of the starting set (and of
        the postural gains, per condition model where they exist).
    ci : dict
        ``{group: (low, high)}`` approximate confidence interval of the multiplier at
        ``problem.confidence``.
    std_log : dict
        ``{group: standard error of log(multiplier)}``.
    correlation : numpy.ndarray
        Correlation matrix of the log-multipliers (order of ``problem.groups``).
    eq40 : dict
        ``{curve: Eq. 40 error (fraction) over its band}``, moduli.
    complex_error : dict
        ``{curve: Eq. 40 error of the complex response}`` for curves with a phase.
    objective : float
        ``0.5 |r|^2`` at the optimum.
    success, status, iterations, wall_time, cpu_time
        Solver outcome (IPOPT return status; s).
    params : PassengerParameters
        The starting set with the fitted multipliers applied (passive parameters).
    """

    def __init__(self, problem: IdentificationProblem, theta: ArrayLike, *,
                 success: bool = True, status: str = "", iterations: int = 0,
                 wall_time: float = 0.0, cpu_time: float = 0.0) -> None:
        from scipy.special import stdtrit

        self.problem = problem
        self.theta = np.asarray(theta, dtype=float)
        self.success, self.status, self.iterations = success, status, iterations
        self.wall_time, self.cpu_time = wall_time, cpu_time
        groups = problem.groups
        self.multipliers = {g.name: float(math.exp(t)) for g, t in zip(groups, self.theta)}
        r, J = problem.jacobian(self.theta)
        self.objective = 0.5 * float(r @ r)
        # covariance: sandwich for the trapezoidal weights, sigma^2 from unweighted errors
        Jd, rd, wd = [], [], []
        k = 0
        for c in problem.curves:
            w = problem._weights[c.name]
            reps = 2 if c.fit == "complex" else 1
            for _ in range(reps):
                sl = slice(k, k + w.size)
                Jd.append(J[sl] / w[:, None])
                rd.append(r[sl] / w)
                wd.append(w)
                k += w.size
        Je, e, W = np.vstack(Jd), np.concatenate(rd), np.concatenate(wd)
        H = J.T @ J
        dof = max(e.size - len(groups), 1)
        sigma2 = float(e @ e) / dof
        try:
            Hinv = np.linalg.inv(H)
            cov = sigma2 * Hinv @ (Je.T @ (W[:, None] ** 4 * Je)) @ Hinv
        except np.linalg.LinAlgError:
            cov = np.full((len(groups),) * 2, np.inf)
        self.covariance = cov
        sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
        tq = float(stdtrit(dof, 0.5 + problem.confidence / 2))
        self.std_log = {g.name: float(s) for g, s in zip(groups, sd)}
        self.ci = {g.name: (float(math.exp(t - tq * s)), float(math.exp(t + tq * s)))
                   for g, t, s in zip(groups, self.theta, sd)}
        with np.errstate(invalid="ignore", divide="ignore"):
            self.correlation = cov / np.outer(sd, sd)
        self.sigma = math.sqrt(sigma2)
        resp = problem.responses(self.theta)
        self.model_responses = resp
        self.eq40 = {c.name: c.eq40(resp[c.name]) for c in problem.curves}
        self.complex_error = {c.name: c.complex_error(resp[c.name]) for c in problem.curves
                              if c.phase is not None}
        base = problem.base
        names = base.vector_names()
        pv = base.vector()
        values = {}
        for cm in problem._conds.values():
            scale = np.exp(cm.S @ self.theta)
            for i, nme in enumerate(cm.model.p_names):
                if cm.S[i].any():
                    values[nme] = float(cm.p0[i] * scale[i])
        self.values = values
        S = np.zeros((len(names), len(groups)))
        for g, grp in enumerate(groups):
            for nme in grp.matches(names):
                S[names.index(nme), g] = 1.0
        passive = pv * np.exp(S @ self.theta)
        self.params = base.from_vector(passive)

    # ---- reporting -----------------------------------------------------------------------
    def summary(self) -> str:
        """A multi-line report."""
        p = self.problem
        lines = [f"identification: {self.status} after {self.iterations} iterations, "
                 f"{self.wall_time:.2f} s wall, objective {self.objective:.6g}",
                 f"{'group':24s} {'multiplier':>10s}  {int(p.confidence * 100)} % interval"]
        for g in p.groups:
            lo, hi = self.ci[g.name]
            lines.append(f"{g.name:24s} {self.multipliers[g.name]:10.4f}  "
                         f"[{lo:.4f}, {hi:.4f}]")
        lines.append(f"{'curve':24s} {'Eq. 40':>8s}  band")
        for c in p.curves:
            ce = self.complex_error.get(c.name)
            lines.append(f"{c.name:24s} {100 * self.eq40[c.name]:7.2f} %  "
                         f"{c.band[0]:g}-{c.band[1]:g} Hz"
                         + (f"  (complex {100 * ce:.2f} %)" if ce is not None else ""))
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serializable report."""
        p = self.problem
        return {
            "success": self.success, "status": self.status, "iterations": self.iterations,
            "wall_time_s": self.wall_time, "cpu_time_s": self.cpu_time,
            "objective": self.objective,
            "multipliers": self.multipliers, "confidence": p.confidence,
            "confidence_intervals": {k: list(v) for k, v in self.ci.items()},
            "std_log_multiplier": self.std_log,
            "correlation": {"groups": [g.name for g in p.groups],
                            "matrix": np.nan_to_num(self.correlation).tolist()},
            "values": self.values,
            "eq40": self.eq40, "complex_error": self.complex_error,
            "curves": {c.name: {"quantity": c.quantity, "condition": c.condition.describe(),
                                "band_hz": list(c.band), "weight": c.weight,
                                "source": c.source} for c in p.curves},
            "groups": {g.name: {"members": list(g.members),
                                "multiplier_bounds": [float(math.exp(lo)), float(math.exp(hi))],
                                "value_range": list(g.range) if g.range else None,
                                "note": g.note}
                       for g, lo, hi in zip(p.groups, p.lower, p.upper)},
            "regularization": p.regularization,
        }

    def plot(self, curve: str, *, ax: Axes | Sequence[Axes] | None = None) -> Figure:
        """Plot data and fitted model of one curve (modulus; phase if the data have one).

        Parameters
        ----------
        curve : str
            Name of the curve.
        ax : matplotlib.axes.Axes or sequence of Axes, optional, keyword-only
            Where to draw: the modulus on the first axes, the phase (data with a phase)
            on the second; default a new figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        c = next((k for k in self.problem.curves if k.name == curve), None)
        if c is None:
            raise InputShapeError(f"unknown curve {curve!r}; curves: "
                                  f"{', '.join(k.name for k in self.problem.curves)}")
        start = self.problem.responses(None)[c.name]
        fit = self.model_responses[c.name]
        nrow = 2 if c.phase is not None else 1
        if ax is None:
            fig, axes = plt.subplots(nrow, 1, figsize=(6.4, 3.2 * nrow), sharex=True,
                                     squeeze=False)
            axes = axes[:, 0]
        else:
            axes = np.atleast_1d(ax)
            fig = axes[0].figure
        a = axes[0]
        a.semilogx(c.freq, c.magnitude, "ko", ms=3, label="data")
        a.semilogx(c.freq, np.abs(start), "C1--", label="start")
        a.semilogx(c.freq, np.abs(fit), "C0-",
                   label=f"fit (Eq. 40: {100 * self.eq40[c.name]:.1f} %)")
        for b in c.band:
            a.axvline(b, color="0.8", lw=0.8)
        a.set_ylabel(f"|{c.quantity}|")
        a.set_title(f"{c.name} ({c.condition.name})")
        a.legend(fontsize=8)
        if c.phase is not None and len(axes) > 1:
            b = axes[1]
            b.semilogx(c.freq, c.phase, "ko", ms=3)
            b.semilogx(c.freq, np.degrees(np.unwrap(np.angle(start))), "C1--")
            b.semilogx(c.freq, np.degrees(np.unwrap(np.angle(fit))), "C0-")
            b.set_ylabel("phase (deg)")
        axes[-1].set_xlabel("frequency (Hz)")
        return fig

    def write(self, directory: str | os.PathLike[str]) -> list[Path]:
        """Write ``report.json``, ``fitted_parameters.toml`` and ``fit_<curve>.png``.

        Returns
        -------
        list of pathlib.Path
            The files written.
        """
        import json

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        (out / "report.json").write_text(json.dumps(self.to_dict(), indent=2))
        self.params.to_toml(out / "fitted_parameters.toml")
        files = []
        for c in self.problem.curves:
            fig = self.plot(c.name)
            path = out / f"fit_{c.name}.png"
            fig.savefig(path, dpi=110, bbox_inches="tight")
            plt.close(fig)
            files.append(path)
        return [out / "report.json", out / "fitted_parameters.toml", *files]
