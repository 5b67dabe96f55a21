"""Progress of :func:`~passenger_ocp.ocp.solve`: events per IPOPT iteration and per round.

``solve(..., progress=observer)`` reports to a :class:`Progress` object:

* :meth:`Progress.round_started` with a :class:`RoundEvent` before each IPOPT run (round
  0 is the first solve; rounds 1, 2, ... are constraint back-off restarts, with the
  reason);
* :meth:`Progress.iteration` with an :class:`IterationEvent` at every IPOPT iteration
  (IPOPT's own iteration number, objective, primal and dual infeasibility, barrier
  parameter, elapsed time);
* :meth:`Progress.round_finished` with a :class:`RoundFinished` after each run and its
  verification.

``solve(..., callback=fn)`` is the short form: ``fn(iteration, objective)`` at every
iteration. :class:`ProgressPrinter` prints one line per event.

Example
-------
>>> import sys
>>> from passenger_ocp.ocp import ProgressPrinter
>>> printer = ProgressPrinter(sys.stdout)        # solve(problem, progress=printer)
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

import casadi as ca

__all__ = ["Progress", "IterationEvent", "RoundEvent", "RoundFinished", "ProgressPrinter",
           "CallbackProgress"]


@dataclasses.dataclass(frozen=True)
class IterationEvent:
    """One IPOPT iteration.

    Attributes
    ----------
    round : int
        0 for the first solve, k for the k-th back-off restart.
    iteration : int
        IPOPT's iteration number within the round (0 = the starting point).
    objective : float
        The objective, unscaled (the problem's unit, e.g. J).
    inf_pr, inf_du : float
        IPOPT's primal and dual infeasibility (of its scaled problem).
    mu : float
        IPOPT's barrier parameter.
    elapsed : float
        Wall time since :func:`solve` started (s).
    """

    round: int
    iteration: int
    objective: float
    inf_pr: float
    inf_du: float
    mu: float
    elapsed: float


@dataclasses.dataclass(frozen=True)
class RoundEvent:
    """An IPOPT run is about to start.

    Attributes
    ----------
    round : int
        0 for the first solve, k for the k-th back-off restart.
    max_rounds : int
        The largest round number that may follow (the ``backoff_rounds`` of solve).
    warm : bool
        Restarted from the previous optimum and its multipliers.
    reason : str
        Why the round runs ("first solve", or which verified bounds were violated and how
        far the NLP's bounds moved).
    elapsed : float
        Wall time since :func:`solve` started (s).
    """

    round: int
    max_rounds: int
    warm: bool
    reason: str
    elapsed: float


@dataclasses.dataclass(frozen=True)
class RoundFinished:
    """An IPOPT run and its verification have finished.

    Attributes
    ----------
    round : int
    status : str
        IPOPT's return status.
    iterations : int
    objective : float
        The NLP's objective at the round's optimum (unscaled).
    verified : float
        The verified objective (NaN without verification).
    feasible : bool or None
        Every constraint holds in the verification (None without verification).
    elapsed : float
        Wall time since :func:`solve` started (s).
    """

    round: int
    status: str
    iterations: int
    objective: float
    verified: float
    feasible: bool | None
    elapsed: float


class Progress:
    """Observer of :func:`~passenger_ocp.ocp.solve` (override the events you need)."""

    def round_started(self, event: RoundEvent) -> None:
        """A :class:`RoundEvent`."""

    def iteration(self, event: IterationEvent) -> None:
        """An :class:`IterationEvent`."""

    def round_finished(self, event: RoundFinished) -> None:
        """A :class:`RoundFinished`."""


class CallbackProgress(Progress):
    """``fn(iteration, objective)`` at every IPOPT iteration (``solve(callback=fn)``)."""

    def __init__(self, fn: Callable[[int, float], Any]) -> None:
        if not callable(fn):
            from ..errors import ParameterError

            raise ParameterError(f"callback must be callable, got {fn!r}")
        self.fn = fn

    def iteration(self, event: IterationEvent) -> None:
        self.fn(event.iteration, event.objective)


class ProgressPrinter(Progress):
    """One line per IPOPT iteration and per round on ``stream`` (flushed), e.g.::

        round 0 (first solve)
          it   3  objective 2.145e-03  inf_pr 1.2e-04  inf_du 3.4e-02  mu 1.0e-03  12.4 s

    Parameters
    ----------
    stream : file, optional
        Default ``sys.stdout``.
    every : int, optional
        Print every ``every``-th iteration (default 1).
    """

    def __init__(self, stream: TextIO | None = None, *, every: int = 1) -> None:
        self.stream = stream
        self.every = max(1, int(every))

    def _print(self, text):
        out = self.stream if self.stream is not None else sys.stdout
        print(text, file=out, flush=True)

    def round_started(self, event: RoundEvent) -> None:
        self._print(f"round {event.round}" + (" (warm)" if event.warm else "")
                    + f": {event.reason}")

    def iteration(self, event: IterationEvent) -> None:
        if event.iteration % self.every == 0:
            self._print(f"  it {event.iteration:3d}  objective {event.objective:.6e}  inf_pr "
                        f"{event.inf_pr:.1e}  inf_du {event.inf_du:.1e}  mu {event.mu:.1e}  "
                        f"{event.elapsed:.1f} s")

    def round_finished(self, event: RoundFinished) -> None:
        ver = "" if math.isnan(event.verified) else f", verified {event.verified:.6e}"
        feas = "" if event.feasible is None else (", constraints hold" if event.feasible
                                                  else ", a constraint is violated")
        self._print(f"round {event.round}: {event.status} after {event.iterations} iterations"
                    f"{ver}{feas} ({event.elapsed:.1f} s)")


class Observers(Progress):
    """Several observers as one (what :func:`solve` reports to)."""

    def __init__(self, observers, t_start):
        self.observers = tuple(observers)
        self.t_start = t_start

    def elapsed(self):
        return time.perf_counter() - self.t_start

    def round_started(self, event):
        for o in self.observers:
            o.round_started(event)

    def iteration(self, event):
        for o in self.observers:
            o.iteration(event)

    def round_finished(self, event):
        for o in self.observers:
            o.round_finished(event)


class IterationCallback(ca.Callback):
    """IPOPT's iteration callback: reads the iteration's statistics from ``solver`` (set
    after the solver is created) and reports an :class:`IterationEvent` to ``observers``.

    ``nlp`` is the NLP dict (entries ``'x'``, ``'g'``), ``scale`` the objective scale.
    """

    def __init__(self, nlp, scale, observers, *, name="progress"):
        ca.Callback.__init__(self)
        self.observers = observers
        self.nx = nlp["x"].numel()
        self.ng = nlp["g"].numel()
        self.scale = scale
        self.solver = None
        self.round = 0
        self.construct(name, {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        if n == "f":
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        d = dict(zip(ca.nlpsol_out(), arg))
        it = self.solver.stats().get("iterations", {}) if self.solver is not None else {}

        def last(key):
            v = it.get(key) or [float("nan")]
            return float(v[-1])

        n = len(it.get("obj", ())) - 1
        self.observers.iteration(IterationEvent(
            round=self.round, iteration=max(n, 0), objective=float(d["f"]) * self.scale,
            inf_pr=last("inf_pr"), inf_du=last("inf_du"), mu=last("mu"),
            elapsed=self.observers.elapsed()))
        return [0]
