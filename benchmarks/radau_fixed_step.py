"""Fixed-step 3-stage Radau IIA in compiled code: the fast-mode candidate measured by
``bench_fixed_step.py`` (issue #2). It is *not* part of the package: measured, it is no
faster than the compiled adaptive CVODES path at the accuracy the issue asks for (see
``benchmarks/results/bench_fixed_step.txt`` and ``docs/model.md``, simulation cost).

Method
------
Radau IIA with 3 stages (order 5, L-stable, stiffly accurate) and a constant step ``h``.
Each step solves the stage equations by a fixed number of simplified Newton iterations
(Jacobian of the dynamics at the step's start, transformed with the eigenstructure of the
Radau matrix into one real ``n x n`` and one complex ``n x n`` system, Hairer & Wanner,
*Solving ODEs II*, IV.8). Both Newton matrices are factorized by a sparse LU without
pivoting in a minimum-degree order, written out as straight-line CasADi SX, so that one
step is one call of a compiled function (:func:`passenger_ocp.compiled.compiled`). There
is no error control; each step returns the size of its last Newton correction relative
to ``atol + rtol |x|``.
"""

from __future__ import annotations

import numpy as np
import casadi as ca

__all__ = ["RADAU_A", "RADAU_C", "radau_step_function"]

_S6 = np.sqrt(6.0)
#: Radau IIA (3 stages) nodes and coefficients.
RADAU_C = np.array([(4.0 - _S6) / 10.0, (4.0 + _S6) / 10.0, 1.0])
RADAU_A = np.array([[(88.0 - 7.0 * _S6) / 360.0, (296.0 - 169.0 * _S6) / 1800.0,
                     (-2.0 + 3.0 * _S6) / 225.0],
                    [(296.0 + 169.0 * _S6) / 1800.0, (88.0 + 7.0 * _S6) / 360.0,
                     (-2.0 - 3.0 * _S6) / 225.0],
                    [(16.0 - _S6) / 36.0, (16.0 + _S6) / 36.0, 1.0 / 9.0]])


def _transform():
    """Real T with T^-1 A^-1 T = blockdiag(gamma, [[a, b], [c, d]])."""
    Ai = np.linalg.inv(RADAU_A)
    w, V = np.linalg.eig(Ai)
    ir = int(np.argmin(np.abs(w.imag)))
    ic = [i for i in range(3) if i != ir and w[i].imag > 0][0]
    T = np.column_stack([V[:, ir].real, V[:, ic].real, V[:, ic].imag])
    lam = np.linalg.solve(T, Ai @ T)
    assert np.max(np.abs(lam[0, 1:])) < 1e-10 and np.max(np.abs(lam[1:, 0])) < 1e-10
    lam[0, 1:] = lam[1:, 0] = 0.0
    return T, np.linalg.inv(T), lam


def _min_degree(adj):
    """Greedy minimum-degree elimination order of a symmetric pattern (list of sets)."""
    adj = [set(a) - {i} for i, a in enumerate(adj)]
    alive = set(range(len(adj)))
    order = []
    while alive:
        k = min(alive, key=lambda i: (len(adj[i]), i))
        order.append(k)
        alive.discard(k)
        nb = adj[k]
        for i in nb:
            adj[i] |= nb
            adj[i].discard(i)
            adj[i].discard(k)
        adj[k] = set()
    return order


class SparseLU:
    """Sparse LU factorization without pivoting of an SX matrix, as SX expressions.

    The elimination order is a minimum-degree order of the symmetrized pattern. No
    pivoting: meant for Newton matrices ``c I - J`` of a passive mechanical system
    (checked against ``numpy.linalg.solve`` at the passenger's equilibrium during
    development: 1e-17; not a general-purpose solver)."""

    def __init__(self, M):
        n = M.shape[0]
        sp = M.sparsity()
        r, c = sp.get_triplet()
        rows = [dict() for _ in range(n)]
        for k, (i, j) in enumerate(zip(r, c)):
            rows[i][j] = M.nz[k]
        sym = [set(rw) for rw in rows]
        for i, rw in enumerate(rows):
            for j in rw:
                sym[j].add(i)
        order = _min_degree(sym)
        pos = {k: i for i, k in enumerate(order)}
        colrows = [set() for _ in range(n)]
        for i, rw in enumerate(rows):
            for j in rw:
                colrows[j].add(i)
        L = [dict() for _ in range(n)]
        U = [None] * n
        for k in order:
            rk = rows[k]
            if k not in rk:
                raise ValueError(f"structurally zero pivot at {k}")
            U[k] = rk
            piv = rk[k]
            for i in colrows[k]:
                if pos[i] <= pos[k]:
                    continue
                lik = rows[i].pop(k) / piv
                L[i][k] = lik
                for j, v in rk.items():
                    if j == k:
                        continue
                    if j in rows[i]:
                        rows[i][j] = rows[i][j] - lik * v
                    else:
                        rows[i][j] = -lik * v
                        colrows[j].add(i)
        self.n, self.order, self.L, self.U = n, order, L, U
        self.nnz_factors = sum(len(a) for a in L) + sum(len(a) for a in U)

    def solve(self, b):
        """``M^-1 b`` for an SX column ``b``."""
        z = [None] * self.n
        for k in self.order:
            s = b[k]
            for j, lkj in self.L[k].items():
                s = s - lkj * z[j]
            z[k] = s
        x = [None] * self.n
        for k in reversed(self.order):
            s = z[k]
            for j, ukj in self.U[k].items():
                if j != k:
                    s = s - ukj * x[j]
            x[k] = s / self.U[k][k]
        return ca.vertcat(*x)


def _cmul(a, b):
    return (a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0])


def _cdiv(a, b):
    d = b[0] * b[0] + b[1] * b[1]
    return ((a[0] * b[0] + a[1] * b[1]) / d, (a[1] * b[0] - a[0] * b[1]) / d)


class ComplexShiftLU:
    """Sparse LU without pivoting of ``(sr + i si) I - J`` (``J`` a real SX matrix with a
    structurally full diagonal), in real SX arithmetic on (real, imaginary) pairs; the
    elimination order is a minimum-degree order of ``J``'s symmetrized pattern."""

    def __init__(self, J, sr, si):
        n = J.shape[0]
        sp = J.sparsity()
        r, c = sp.get_triplet()
        rows = [dict() for _ in range(n)]
        for k, (i, j) in enumerate(zip(r, c)):
            rows[i][j] = (-J.nz[k], ca.SX(0))
        for i in range(n):
            re, im = rows[i].get(i, (ca.SX(0), ca.SX(0)))
            rows[i][i] = (re + sr, im + si)
        sym = [set(rw) for rw in rows]
        for i, rw in enumerate(rows):
            for j in rw:
                sym[j].add(i)
        order = _min_degree(sym)
        pos = {k: i for i, k in enumerate(order)}
        colrows = [set() for _ in range(n)]
        for i, rw in enumerate(rows):
            for j in rw:
                colrows[j].add(i)
        L = [dict() for _ in range(n)]
        U = [None] * n
        for k in order:
            rk = rows[k]
            U[k] = rk
            piv = rk[k]
            for i in colrows[k]:
                if pos[i] <= pos[k]:
                    continue
                lik = _cdiv(rows[i].pop(k), piv)
                L[i][k] = lik
                for j, v in rk.items():
                    if j == k:
                        continue
                    lv = _cmul(lik, v)
                    if j in rows[i]:
                        a = rows[i][j]
                        rows[i][j] = (a[0] - lv[0], a[1] - lv[1])
                    else:
                        rows[i][j] = (-lv[0], -lv[1])
                        colrows[j].add(i)
        self.n, self.order, self.L, self.U = n, order, L, U
        self.nnz_factors = sum(len(a) for a in L) + sum(len(a) for a in U)

    def solve(self, br, bi):
        """``M^-1 (br + i bi)`` as (real, imaginary) SX columns."""
        z = [None] * self.n
        for k in self.order:
            s = (br[k], bi[k])
            for j, lkj in self.L[k].items():
                lz = _cmul(lkj, z[j])
                s = (s[0] - lz[0], s[1] - lz[1])
            z[k] = s
        x = [None] * self.n
        for k in reversed(self.order):
            s = z[k]
            for j, ukj in self.U[k].items():
                if j != k:
                    ux = _cmul(ukj, x[j])
                    s = (s[0] - ux[0], s[1] - ux[1])
            x[k] = _cdiv(s, self.U[k][k])
        return ca.vertcat(*[a[0] for a in x]), ca.vertcat(*[a[1] for a in x])


def radau_step_function(f, nx, nu, npar, *, newton_iterations=3, rtol=1e-8, atol=1e-10,
                        name="radau_step"):
    """One Radau IIA step of ``xdot = f(x, u, p)`` as an SX function.

    Parameters
    ----------
    f : casadi.Function
        ``(x, u, p) -> xdot`` (SX-evaluable).
    nx, nu, npar : int
        Sizes of ``x``, ``u``, ``p``.
    newton_iterations : int
        Simplified Newton iterations per step (fixed; no convergence test inside).
    rtol, atol : float
        Scaling of the reported last Newton correction ``max |dZ| / (atol + rtol |x|)``.

    Returns
    -------
    casadi.Function
        ``(x, U, p, h) -> (x_next, newton_correction)`` with ``h`` the step (s) and
        ``U`` (nu x 4) the inputs at ``t, t + c1 h, t + c2 h, t + h``.
    """
    T, Ti, lam = _transform()
    x = ca.SX.sym("x", nx)
    U = ca.SX.sym("U", nu, 4)
    p = ca.SX.sym("p", npar)
    h = ca.SX.sym("h")
    J = ca.jacobian(f(x, U[:, 0], p), x)
    I = ca.SX.eye(nx)
    lu1 = SparseLU(lam[0, 0] / h * I - J)
    # [[a I - J, b I], [-b I, a I - J]] [w2; w3] = [r2; r3]  <=>
    # ((a - i b) I - J)(w2 + i w3) = r2 + i r3
    a, b = lam[1, 1], lam[1, 2]
    assert abs(lam[2, 2] - a) < 1e-12 and abs(lam[2, 1] + b) < 1e-12
    lu2 = ComplexShiftLU(J, a / h, -b / h)
    Z = [ca.SX.zeros(nx) for _ in range(3)]
    dZ = Z
    for _ in range(newton_iterations):
        F = [f(x + Z[i], U[:, i + 1], p) for i in range(3)]
        W = [sum(Ti[a, j] * Z[j] for j in range(3)) for a in range(3)]
        G = [sum(Ti[a, j] * F[j] for j in range(3)) for a in range(3)]
        r1 = G[0] - lam[0, 0] / h * W[0]
        r2 = G[1] - (lam[1, 1] * W[1] + lam[1, 2] * W[2]) / h
        r3 = G[2] - (lam[2, 1] * W[1] + lam[2, 2] * W[2]) / h
        dW = [lu1.solve(r1), *lu2.solve(r2, r3)]
        dZ = [sum(T[i, a] * dW[a] for a in range(3)) for i in range(3)]
        Z = [Z[i] + dZ[i] for i in range(3)]
    xn = x + Z[2]
    scale = atol + rtol * ca.fabs(xn)
    corr = ca.mmax(ca.vertcat(*[ca.fabs(d) / scale for d in dZ]))
    return ca.Function(name, [x, U, p, h], [xn, corr], ["x", "U", "p", "h"], ["xf", "newton"])
