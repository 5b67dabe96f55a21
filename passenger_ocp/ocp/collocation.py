"""Collocation polynomials, grids and element equations (time- and space-domain collocation).

One element ``[e_k, e_k + h_k]`` of a :class:`CollocationGrid` carries the scaled state at
its start node ``z_0`` and at ``d`` collocation points ``z_1 .. z_d`` (Radau IIA or
Gauss-Legendre points ``tau_1 .. tau_d`` in (0, 1]); the state is the Lagrange polynomial
through them. :meth:`CollocationGrid.element` writes the element's equations:

* collocation residuals ``h f(x_j) / S - sum_r C[r, j] z_r = 0`` (``x = x_ref + S z``);
* the end state ``sum_r D[r] z_r`` (continuity with the next node);
* the quadrature ``sum_j B[j] h q_j`` of an integrand ``q``.

Example
-------
>>> from passenger_ocp.ocp.collocation import CollocationGrid
>>> grid = CollocationGrid.uniform(0.0, 2.0, 4, degree=3)
>>> grid.points.size, grid.node_columns[-1]
(17, 16)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError

__all__ = ["lagrange_polynomials", "lagrange_basis", "collocation_coefficients",
           "refinement_points", "state_scaling", "CollocationGrid"]

SCHEMES = ("radau", "legendre")


def lagrange_polynomials(tau: Sequence[float]) -> list[np.poly1d]:
    """The Lagrange polynomials (``numpy.poly1d``) of the nodes ``tau``."""
    polys = []
    for j in range(len(tau)):
        pl = np.poly1d([1.0])
        for r in range(len(tau)):
            if r != j:
                pl *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        polys.append(pl)
    return polys


def lagrange_basis(tau: Sequence[float], points: Sequence[float]) -> np.ndarray:
    """``L[r, e]``: the Lagrange polynomial of node ``r`` of ``tau`` at ``points[e]``."""
    return np.array([pl(np.asarray(points, dtype=float)) for pl in lagrange_polynomials(tau)]
                    ).reshape(len(tau), len(points))


def collocation_coefficients(d: int, scheme: str
                             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(tau, C, D, B)`` of degree ``d``: nodes ``tau = [0, tau_1 .. tau_d]``, derivative
    matrix ``C[r, j] = l_r'(tau_j)``, continuity ``D[r] = l_r(1)`` and quadrature weights
    ``B[r] = integral_0^1 l_r``."""
    if scheme not in SCHEMES:
        raise ParameterError(f"scheme must be 'radau' or 'legendre', got {scheme!r}")
    tau = [0.0] + list(ca.collocation_points(d, scheme))
    C = np.zeros((d + 1, d + 1))
    D = np.zeros(d + 1)
    B = np.zeros(d + 1)
    for j, pl in enumerate(lagrange_polynomials(tau)):
        D[j] = pl(1.0)
        dp = np.polyder(pl)
        for r in range(d + 1):
            C[j, r] = dp(tau[r])
        B[j] = np.polyint(pl)(1.0)
    return np.array(tau), C, D, B


def refinement_points(tau: Sequence[float], k: int) -> np.ndarray:
    """``k`` evenly spaced points inside each gap of the element's nodes ``tau``."""
    return np.array([tau[j] + (i / (k + 1)) * (tau[j + 1] - tau[j])
                     for j in range(len(tau) - 1) for i in range(1, k + 1)])


def state_scaling(X: ArrayLike, floor: float = 1e-6) -> np.ndarray:
    """Scale of every state: its range over the rows of ``X`` (at least ``floor``)."""
    return np.maximum(np.ptp(X, axis=0), floor)


@dataclasses.dataclass(frozen=True, eq=False)
class CollocationGrid:
    """Collocation elements between ``edges`` (of time or distance).

    Parameters
    ----------
    edges : array_like, shape (N + 1,)
        Strictly increasing element boundaries.
    degree : int
        Collocation points per element.
    scheme : {'radau', 'legendre'}
    h : array_like, shape (N,), optional
        Element lengths (default ``diff(edges)``; a uniform grid passes its exact step).

    Attributes
    ----------
    tau, C, D, B : numpy.ndarray
        :func:`collocation_coefficients`.
    points : numpy.ndarray, shape (N (d + 1) + 1,)
        Where the state variables sit: per element its start node and its ``d`` points,
        then the last edge.
    kinds : numpy.ndarray
        0 for a node, 1 for a collocation point.
    node_columns : numpy.ndarray, shape (N + 1,)
        Columns of ``points`` that are nodes (element starts, then the last edge).
    collocation_columns : numpy.ndarray, shape (N, d)
    """

    edges: np.ndarray
    degree: int
    scheme: str = "radau"
    h: np.ndarray | None = None

    def __post_init__(self):
        edges = np.asarray(self.edges, dtype=float).ravel()
        if edges.size < 2 or np.any(np.diff(edges) <= 0):
            raise ParameterError("a collocation grid needs at least 2 strictly increasing edges")
        h = np.diff(edges) if self.h is None else np.asarray(self.h, dtype=float).ravel()
        tau, C, D, B = collocation_coefficients(self.degree, self.scheme)
        N, d = h.size, self.degree
        pts = np.concatenate([np.concatenate([[edges[k]], edges[k] + h[k] * tau[1:]])
                              for k in range(N)] + [[edges[-1]]])
        for name, v in (("edges", edges), ("h", h), ("tau", tau), ("C", C), ("D", D),
                        ("B", B), ("points", pts),
                        ("kinds", np.concatenate([np.r_[0, np.ones(d, int)] for _ in range(N)]
                                                 + [[0]])),
                        ("node_columns", (d + 1) * np.arange(N + 1)),
                        ("collocation_columns",
                         (d + 1) * np.arange(N)[:, None] + np.arange(1, d + 1)[None, :])):
            object.__setattr__(self, name, v)

    @classmethod
    def uniform(cls, start: float, length: float, n: int, *, degree: int = 3,
                scheme: str = "radau") -> CollocationGrid:
        """``n`` equal elements over ``[start, start + length]``."""
        h = length / n
        edges = np.concatenate([start + h * np.arange(n), [start + length]])
        return cls(edges, degree, scheme, h=np.full(n, h))

    @property
    def n_elements(self) -> int:
        """Number of elements ``N``."""
        return int(self.h.size)

    def split(self, Z: ca.MX | ca.SX | ca.DM | np.ndarray
              ) -> tuple[ca.MX | ca.SX | ca.DM | np.ndarray, ...]:
        """``(start nodes, collocation points, end nodes)`` of the state matrix ``Z``
        (columns = :attr:`points`): ``Z[:, node_columns[:-1]]``, the ``d`` points of every
        element in order, ``Z[:, node_columns[1:]]`` (one slicing node each)."""
        nc = [int(c) for c in self.node_columns]
        return (Z[:, nc[:-1]], Z[:, [int(c) for c in self.collocation_columns.ravel()]],
                Z[:, nc[1:]])

    def element(self, zk: Sequence[ca.MX | ca.SX], h: float | ca.MX | ca.SX,
                S: ca.DM | np.ndarray,
                point: Callable[[int], tuple[ca.MX | ca.SX, ca.MX | ca.SX | None]]
                ) -> tuple[list[ca.MX | ca.SX], ca.MX | ca.SX, ca.MX | ca.SX | float]:
        """The equations of one element.

        Parameters
        ----------
        zk : sequence of CasADi
            ``[z_0, z_1 .. z_d]`` scaled states (CasADi) at the start node and the points.
        h : float or CasADi scalar
            Element length.
        S : casadi.DM
            State scaling (``x = x_ref + S z``).
        point : callable
            ``point(j) -> (xdot, q)`` at collocation point ``j = 1 .. d``: the state
            derivative (w.r.t. the grid's variable) and the integrand (or None).

        Returns
        -------
        residuals : list
            ``h xdot_j / S - sum_r C[r, j] z_r`` for ``j = 1 .. d``.
        z_end : CasADi
            The state at the element's end, ``sum_r D[r] z_r``.
        quadrature : CasADi or float
            ``sum_j B[j] h q_j``.
        """
        C, D, B, d = self.C, self.D, self.B, self.degree
        res, quad = [], 0
        for j in range(1, d + 1):
            zp = sum(C[r, j] * zk[r] for r in range(d + 1))
            f, q = point(j)
            res.append(h * f / S - zp)
            if q is not None:
                quad = quad + B[j] * h * q
        zend = sum(D[r] * zk[r] for r in range(d + 1))
        return res, zend, quad
