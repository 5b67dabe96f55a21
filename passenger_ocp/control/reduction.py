"""Model reduction by balanced truncation, with the a-priori error bound.

For an asymptotically stable ``G`` with Hankel singular values
``sigma_1 >= ... >= sigma_n``, the balanced truncation ``G_r`` of order ``r`` satisfies

.. math::

    \\sigma_{r+1} \\le \\|G - G_r\\|_\\infty \\le 2 \\sum_{i > r} \\sigma_i

(the lower bound holds for every order-``r`` approximation). :func:`balanced_truncation`
uses SLICOT's square-root method (``AB09AD`` through ``slycot``, the optional extra
``control``) and reports the upper bound as :attr:`ReducedModel.error_bound`, in the units
of the system's outputs per unit of its inputs: scale the plant first
(:meth:`passenger_ocp.control.ControlPlant.scaled`) to make the bound mean the same for
every channel.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputShapeError, ParameterError

if TYPE_CHECKING:
    import control

__all__ = ["ReducedModel", "balanced_truncation", "hankel_singular_values"]


@dataclasses.dataclass(frozen=True, eq=False)
class ReducedModel:
    """A balanced truncation and its error bound.

    Attributes
    ----------
    sys : control.StateSpace
        The reduced model (same input and output names, states ``b_0 ...``; ``D``
        unchanged).
    order, full_order : int
    hsv : numpy.ndarray
        Hankel singular values of the full model, largest first.
    error_bound : float
        ``2 * sum(hsv[order:])``: ``||G - G_r||_inf`` is at most this (and at least
        ``hsv[order]``).
    """

    sys: control.StateSpace
    order: int
    full_order: int
    hsv: np.ndarray
    error_bound: float

    @property
    def lower_bound(self) -> float:
        """``hsv[order]`` (0 if nothing was discarded): no order-``r`` model does better."""
        return float(self.hsv[self.order]) if self.order < self.full_order else 0.0

    def __repr__(self):
        return (f"ReducedModel(order={self.order} of {self.full_order}, "
                f"error_bound={self.error_bound:.3e})")


def _ab09ad(A, B, C, nr):
    """SLICOT AB09AD (square-root balance & truncate); its warning that ``nr`` exceeds the
    minimal order is expected here (the order is then the minimal one, reported)."""
    slycot = _slycot()
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=slycot.exceptions.SlycotResultWarning)
        return slycot.ab09ad("C", "B", "S", n, m, p, A.copy(), B.copy(), C.copy(), nr=nr)


def _slycot():
    try:
        import slycot
    except ImportError:  # pragma: no cover - depends on the environment
        raise ImportError("balanced truncation needs slycot: install the optional extra "
                          "'control' (pip install passenger_ocp[control])") from None
    return slycot


def _stable_ss(sys):
    import control

    if not isinstance(sys, control.StateSpace):
        raise InputShapeError(f"sys must be a control.StateSpace, got {type(sys).__name__}")
    if not sys.isctime():
        raise InputShapeError("balanced truncation here is for continuous-time systems")
    A = np.asarray(sys.A, dtype=float)
    if A.shape[0] == 0:
        raise InputShapeError("sys has no states to reduce")
    lam = np.linalg.eigvals(A)
    if np.any(lam.real >= 0):
        bad = lam[lam.real >= 0]
        raise ParameterError(f"balanced truncation needs an asymptotically stable system; "
                             f"{sys.name} has poles {', '.join(f'{z:.4g}' for z in bad[:6])}"
                             f" (build it with passenger_ocp.control.control_plant)")
    return A, np.asarray(sys.B, dtype=float), np.asarray(sys.C, dtype=float)


def hankel_singular_values(sys: control.StateSpace) -> np.ndarray:
    """Hankel singular values of a stable ``control.StateSpace``, largest first (SLICOT
    square-root method)."""
    A, B, C = _stable_ss(sys)
    *_, hsv = _ab09ad(A, B, C, A.shape[0])
    return np.asarray(hsv, dtype=float)


def balanced_truncation(sys: control.StateSpace, order: int | None = None, *,
                        tol: float | None = None
                        ) -> ReducedModel:
    """Balanced truncation of a stable linear system with its error bound.

    Parameters
    ----------
    sys : control.StateSpace
        Asymptotically stable, continuous time, named signals.
    order : int, optional
        Order of the reduced model, ``1 <= order <= n`` (an order above the minimal one
        gives the minimal one: :attr:`ReducedModel.order` says which).
    tol : float, optional, keyword-only
        Instead of ``order``: the smallest order whose bound ``2 sum(discarded hsv)`` is
        at most ``tol`` (in the system's output units per input unit).

    Returns
    -------
    ReducedModel

    Raises
    ------
    ParameterError
        Neither or both of ``order`` and ``tol``, an order outside ``[1, n]``, a ``tol``
        that is not positive, or an unstable system.
    InputShapeError
        Not a continuous-time ``control.StateSpace``.
    ImportError
        slycot is not installed.
    """
    import control

    A, B, C = _stable_ss(sys)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    if (order is None) == (tol is None):
        raise ParameterError("give exactly one of order and tol")
    hsv = hankel_singular_values(sys)
    tail = np.concatenate([np.cumsum(hsv[::-1])[::-1], [0.0]])   # tail[r] = sum hsv[r:]
    if tol is not None:
        if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating)) \
                or not math.isfinite(tol) or tol <= 0:
            raise ParameterError(f"tol must be a positive error bound, got {tol!r}")
        order = int(np.flatnonzero(2.0 * tail <= tol)[0])
        order = max(order, 1)
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) \
            or not 1 <= order <= n:
        raise ParameterError(f"order must be an integer in [1, {n}] (the order of "
                             f"{sys.name}), got {order!r}")
    nr, Ar, Br, Cr, _ = _ab09ad(A, B, C, int(order))
    nr = int(nr)
    red = control.ss(Ar[:nr, :nr], Br[:nr, :], Cr[:, :nr], np.asarray(sys.D),
                     inputs=list(sys.input_labels), outputs=list(sys.output_labels),
                     states=[f"b_{i}" for i in range(nr)], name=f"{sys.name}_reduced")
    return ReducedModel(red, nr, n, hsv, float(2.0 * tail[nr]))
