"""Solver options of the design problems (IPOPT through CasADi's ``nlpsol``)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from ..errors import ParameterError

__all__ = ["IpoptOptions", "SUCCESS_STATUSES"]

#: IPOPT return statuses that count as a successful solve.
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

_LINEAR_SOLVERS = ("mumps", "ma27", "ma57", "ma77", "ma86", "ma97", "pardiso", "spral")
_HESSIANS = ("exact", "limited-memory")
_MU = ("monotone", "adaptive")
_MU_ORACLES = ("quality-function", "probing", "loqo")


@dataclasses.dataclass(frozen=True)
class IpoptOptions:
    """Options of IPOPT for :func:`passenger_ocp.ocp.solve` (why the defaults: ``docs/ocp.md``).

    Parameters
    ----------
    max_iter : int
        Iteration limit per IPOPT run (default 200).
    tol : float
        IPOPT's overall (scaled) convergence tolerance (default 1e-7).
    acceptable_tol : float
        Tolerance of the "acceptable" termination (default 1e-5).
    acceptable_iter : int
        Consecutive acceptable iterations before IPOPT stops there (default 15).
    constr_viol_tol : float
        Absolute tolerance on the (scaled) constraint violation (default 1e-7).
    print_level : int
        IPOPT's output verbosity 0..12 (default 0: silent; 5 prints every iteration).
    linear_solver : str
        Linear solver of the KKT systems (default ``'mumps'``, which ships with CasADi;
        the HSL solvers need ``libhsl``).
    hessian_approximation : {'exact', 'limited-memory'}
        Exact Hessian of the Lagrangian from CasADi's AD (default) or L-BFGS; a
        transcription may override it (:meth:`Transcription.solver_options`).
    mu_strategy : {'monotone', 'adaptive'}
        Barrier-parameter update (default ``'adaptive'``).
    mu_oracle : {'quality-function', 'probing', 'loqo'}
        How the adaptive strategy picks the barrier parameter (default
        ``'quality-function'``, IPOPT's; ``'probing'`` is Mehrotra's heuristic).
    mu_init : float
        Initial barrier parameter (default 1e-2).
    perturb_inc_fact : float
        Factor (> 1) by which IPOPT raises the Hessian regularization while the KKT matrix
        has the wrong inertia (default 3; IPOPT's own is 8).
    neg_curv_test_tol : float
        IPOPT's inertia-free curvature test (>= 0; IPOPT recommends 1e-12 to 1e-11 when
        used). Default 0: IPOPT's inertia correction.
    max_wall_time : float
        Wall-clock limit in s (default 1e20: none).
    mumps_scaling : int
        MUMPS scaling option (default 8; IPOPT's 77 is automatic).
    mumps_pivot_order : int
        MUMPS ordering (default 5 = METIS; 7 = automatic).
    mumps_permuting_scaling : int
        MUMPS column permutation and scaling before the analysis (default 0: none; IPOPT's
        is 7, automatic).
    bound_relax_factor : float
        IPOPT's relaxation of the bounds (>= 0, default 0: none, so that an optimum at a
        bound stays within it).
    extra : tuple of (str, object)
        Further IPOPT options as ``(name, value)`` pairs, passed verbatim.
    threads : int or None
        BLAS/OpenMP threads (MUMPS's OpenBLAS, numpy) while :func:`solve` runs
        (:func:`passenger_ocp.threads.thread_limit`); default None: the process's setting
        (one thread per core unless ``--threads`` or ``set_threads`` said otherwise).

    Raises
    ------
    ParameterError
        An option of the wrong type or out of range.

    Example
    -------
    >>> opts = IpoptOptions(max_iter=100, print_level=5)
    >>> opts.replace(mu_oracle="probing").to_casadi()["ipopt.mu_oracle"]
    'probing'
    """

    max_iter: int = 200
    tol: float = 1e-7
    acceptable_tol: float = 1e-5
    acceptable_iter: int = 15
    constr_viol_tol: float = 1e-7
    print_level: int = 0
    linear_solver: str = "mumps"
    hessian_approximation: str = "exact"
    mu_strategy: str = "adaptive"
    mu_oracle: str = "quality-function"
    mu_init: float = 1e-2
    perturb_inc_fact: float = 3.0
    neg_curv_test_tol: float = 0.0
    max_wall_time: float = 1e20
    mumps_scaling: int = 8
    mumps_pivot_order: int = 5
    mumps_permuting_scaling: int = 0
    bound_relax_factor: float = 0.0
    extra: tuple = ()
    threads: int | None = None

    def __post_init__(self):
        for name in ("max_iter", "print_level", "acceptable_iter", "mumps_scaling",
                     "mumps_pivot_order", "mumps_permuting_scaling"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int):
                raise ParameterError(f"IpoptOptions.{name} must be an int, got {v!r}")
        if self.max_iter < 0 or self.acceptable_iter < 0:
            raise ParameterError("IpoptOptions.max_iter and acceptable_iter must be >= 0")
        if not 0 <= self.print_level <= 12:
            raise ParameterError(f"IpoptOptions.print_level must be 0..12, got {self.print_level}")
        for name in ("tol", "acceptable_tol", "constr_viol_tol", "mu_init", "max_wall_time"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v <= 0:
                raise ParameterError(f"IpoptOptions.{name} must be a positive finite number, "
                                     f"got {v!r}")
        if self.linear_solver not in _LINEAR_SOLVERS:
            raise ParameterError(f"IpoptOptions.linear_solver must be one of {_LINEAR_SOLVERS}, "
                                 f"got {self.linear_solver!r}")
        if self.hessian_approximation not in _HESSIANS:
            raise ParameterError(f"IpoptOptions.hessian_approximation must be one of "
                                 f"{_HESSIANS}, got {self.hessian_approximation!r}")
        if self.mu_strategy not in _MU:
            raise ParameterError(f"IpoptOptions.mu_strategy must be one of {_MU}, "
                                 f"got {self.mu_strategy!r}")
        if self.mu_oracle not in _MU_ORACLES:
            raise ParameterError(f"IpoptOptions.mu_oracle must be one of {_MU_ORACLES}, "
                                 f"got {self.mu_oracle!r}")
        v = self.perturb_inc_fact
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or v <= 1:
            raise ParameterError(f"IpoptOptions.perturb_inc_fact must be a number > 1, "
                                 f"got {v!r}")
        for name in ("bound_relax_factor", "neg_curv_test_tol"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v < 0:
                raise ParameterError(f"IpoptOptions.{name} must be a number >= 0, got {v!r}")
        from ..threads import check_threads

        check_threads(self.threads, name="IpoptOptions.threads")
        extra = self.extra
        if isinstance(extra, dict):
            extra = tuple(extra.items())
            object.__setattr__(self, "extra", extra)
        for item in extra:
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], str)):
                raise ParameterError(f"IpoptOptions.extra must be (name, value) pairs, got {item!r}")

    def replace(self, **changes: Any) -> IpoptOptions:
        """A copy with the named options changed.

        Raises
        ------
        ParameterError
            An unknown option name (the message lists the valid ones) or a bad value.
        """
        valid = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - valid)
        if unknown:
            raise ParameterError(f"unknown IpoptOptions {unknown}; valid: {', '.join(sorted(valid))}")
        return dataclasses.replace(self, **changes)

    def to_casadi(self) -> dict[str, Any]:
        """The ``nlpsol`` options dict (``ipopt.*`` entries plus CasADi's own)."""
        ip = {
            "max_iter": self.max_iter,
            "tol": self.tol,
            "acceptable_tol": self.acceptable_tol,
            "acceptable_iter": self.acceptable_iter,
            "constr_viol_tol": self.constr_viol_tol,
            "print_level": self.print_level,
            "linear_solver": self.linear_solver,
            "hessian_approximation": self.hessian_approximation,
            "mu_strategy": self.mu_strategy,
            "mu_oracle": self.mu_oracle,
            "mu_init": self.mu_init,
            "max_wall_time": self.max_wall_time,
            "bound_relax_factor": float(self.bound_relax_factor),
            "neg_curv_test_tol": float(self.neg_curv_test_tol),
            "perturb_inc_fact": float(self.perturb_inc_fact),
            "sb": "yes",
        }
        if self.linear_solver == "mumps":
            ip["mumps_scaling"] = self.mumps_scaling
            ip["mumps_pivot_order"] = self.mumps_pivot_order
            ip["mumps_permuting_scaling"] = self.mumps_permuting_scaling
        ip.update(dict(self.extra))
        opts = {f"ipopt.{k}": v for k, v in ip.items()}
        opts["print_time"] = False
        return opts
