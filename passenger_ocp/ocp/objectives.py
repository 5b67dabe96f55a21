"""Objectives: what a problem minimizes, expressed for the NLP and evaluated on a verified run.

Every objective is an :class:`Objective` and knows three things about itself:

* :meth:`Objective.check` -- whether a plant can provide what it needs (raises before
  anything is built);
* :meth:`Objective.expression` -- its form inside a transcription, an
  :class:`ObjectiveExpression`: an integrand ``L(x, u, theta, r)`` (a vector of
  quadratures, averaged over the horizon), the reference ``r(x_eq, theta)`` it is measured
  from, and how the scenario's value follows from the averages, ``J = value(m, T)`` with
  ``m = (1/T) * integral L dt`` and ``T`` the horizon;
* :meth:`Objective.evaluate` -- its exact value on a verified (re-simulated) run.

Objectives combine into weighted sums, ``ComfortObjective() + 0.5 * QuadraticObjective(...)``
(:class:`WeightedSum`); the transcriptions see one :class:`ObjectiveExpression` either way.

Example
-------
>>> from passenger_ocp.ocp import ComfortObjective, TravelTime
>>> cost = ComfortObjective() + 0.005 * TravelTime()      # J + 0.005 J/s * T
>>> cost.labels()
['index', 'travel_time']
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError
from ._checks import real

if TYPE_CHECKING:
    from ridecore.response import TimeResponse

    from .plants import Plant, SignalFilter

__all__ = [
    "Objective",
    "ObjectiveExpression",
    "ObjectiveValue",
    "ComfortObjective",
    "QuadraticObjective",
    "TravelTime",
    "WeightedSum",
]


@dataclasses.dataclass(frozen=True, eq=False)
class ObjectiveExpression:
    """An objective in the form the transcriptions use (made by :meth:`Objective.expression`).

    A scenario of horizon ``T`` contributes ``J = value(m, T)``, where
    ``m = (1/T) * integral_0^T L(x, u, theta, r) dt`` are the time averages of the
    integrand's quadratures.

    Attributes
    ----------
    integrand : casadi.Function
        ``(x[nx], u[nu], theta[ntheta], r[nr]) -> (L[nq], terms[nt], e[ne])``: the
        quadratures ``L``, their breakdown ``terms`` and, for a least-squares objective,
        the weighted residuals ``e`` with ``sum(L) == sum(e^2)``.
    reference : casadi.Function
        ``(x_eq[nx], theta[ntheta]) -> r[nr]``: the values the integrand is measured from
        (e.g. the static-equilibrium values of the signals).
    names : tuple of str
        Names of ``terms``.
    value : callable
        ``value(m, T) -> J`` on CasADi (SX, MX, DM) or numpy values.
    parts : tuple of (str, callable)
        The named components of ``value`` (one for a simple objective, one per term of a
        weighted sum, unweighted), each ``(m, T) -> value``.
    least_squares : bool
        ``J == sum(m)`` and ``L == e^2``: a Gauss-Newton Hessian applies.
    """

    integrand: ca.Function
    reference: ca.Function
    names: tuple
    value: Callable
    parts: tuple
    least_squares: bool

    @property
    def nq(self) -> int:
        """Number of quadratures."""
        return int(self.integrand.size1_out(0))

    @property
    def nr(self) -> int:
        """Size of the reference vector."""
        return int(self.integrand.size1_in(3))


@dataclasses.dataclass(frozen=True)
class ObjectiveValue:
    """An objective's value on a verified run (made by :meth:`Objective.evaluate`).

    Attributes
    ----------
    value : float
        The objective (unit of the objective, e.g. J for the comfort index).
    breakdown : dict
        Per-term values (``'<joint>_<direction>'`` for the comfort index).
    parts : dict
        ``{name: value}`` of the named components (unweighted).
    """

    value: float
    breakdown: dict
    parts: dict


def _average(m, T):
    """The (single) time average: the value of a mean-square objective."""
    return m[0] if isinstance(m, np.ndarray) else m


def _symbols(plant, nr):
    return (ca.SX.sym("x", plant.nx), ca.SX.sym("u", plant.nu), ca.SX.sym("theta", plant.ntheta),
            ca.SX.sym("r", nr))


def _window(t, window):
    t = np.asarray(t, dtype=float)
    return (float(t[0]), float(t[-1])) if window is None else tuple(map(float, window))


class Objective(abc.ABC):
    """Base class of the objectives (see the module docstring for the interface).

    Subclasses set :attr:`name` (the label of their value in results) and implement
    :meth:`expression` and :meth:`evaluate`; ``w * objective`` and ``a + b`` build a
    :class:`WeightedSum`.
    """

    #: Label of the objective's value in results (e.g. ``result.terms[name]``).
    name = "objective"

    def check(self, plant: Plant) -> None:
        """Raise ``ParameterError``/``SignalError`` if ``plant`` cannot provide what the
        objective needs (default: nothing to check)."""

    def signal_filters(self, plant: Plant) -> tuple[SignalFilter, ...]:
        """The :class:`~passenger_ocp.ocp.plants.SignalFilter` states the objective needs
        appended to ``plant`` (default none). :attr:`DesignProblem.nlp_plant` appends
        them; :meth:`expression` then receives the augmented plant, whose signals include
        the filters' outputs by name."""
        return ()

    @abc.abstractmethod
    def expression(self, plant: Plant) -> ObjectiveExpression:
        """The :class:`ObjectiveExpression` of this objective for ``plant``."""

    @abc.abstractmethod
    def evaluate(self, plant: Plant, response: TimeResponse, p: ArrayLike, x_eq: ArrayLike,
                 window: tuple[float, float] | None = None) -> ObjectiveValue:
        """Exact value on a verified run.

        Parameters
        ----------
        plant : Plant
        response : ridecore.TimeResponse
            The verified simulation (``.t`` in s and signals by name, as the plant's
            ``simulate`` returns it).
        p : numpy.ndarray
            The plant's parameter vector of the simulated design.
        x_eq : numpy.ndarray
            The static equilibrium the run starts from.
        window : (float, float), optional
            Averaging window (s); default the whole record.

        Returns
        -------
        ObjectiveValue
        """

    def mean_square_parts(self, plant: Plant) -> list[tuple[Any, ...]]:
        """The objective as weighted mean squares of plant signals, what the
        frequency-domain transcription can express: a list of ``(label, weight, signal
        names, signal weights)``, one per component, with the component's value
        ``sum_k w_k E[(y_k - y_k,eq)^2]`` and the objective ``sum weight * value``; a
        fifth entry ``'sqrt'`` makes the component's value the root of that sum (an
        r.m.s.). Raises ParameterError for objectives of another form."""
        raise ParameterError(f"{type(self).__name__} is not a weighted mean square of plant "
                             "signals, which the frequency-domain transcription needs")

    def __rmul__(self, weight):
        return WeightedSum(((weight, self),))

    def __mul__(self, weight):
        return WeightedSum(((weight, self),))

    def __add__(self, other):
        if not isinstance(other, Objective):
            return NotImplemented
        return WeightedSum(_terms_of(self) + _terms_of(other))


def _terms_of(obj):
    return tuple(obj.terms) if isinstance(obj, WeightedSum) else ((1.0, obj),)


class _MeanSquare(Objective):
    """Shared form of the mean-square objectives: ``(1/T) integral sum_k w_k (y_k - r_k)^2 dt``
    over plant signals ``y_k``; subclasses give the signals, weights and reference."""

    @abc.abstractmethod
    def _signals(self, plant):
        """``(plant signal names, weights, term names)``."""

    def _reference_is_equilibrium(self):
        return True

    @abc.abstractmethod
    def _integrand(self, y, r, wv):
        """``(L, terms, e)`` of signals ``y`` against ``r`` with weights ``wv``."""

    def expression(self, plant: Plant) -> ObjectiveExpression:
        names, weights, term_names = self._signals(plant)
        sig = plant.signal_function(list(names))
        x, u, th, r = _symbols(plant, len(names))
        L, terms, e = self._integrand(sig(x, u, th), r, ca.DM(list(weights)))
        integrand = ca.Function("objective_integrand", [x, u, th, r], [L, terms, e],
                                ["x", "u", "theta", "r"], ["L", "terms", "e"])
        ref_expr = sig(x, ca.DM.zeros(plant.nu), th) if self._reference_is_equilibrium() \
            else ca.DM.zeros(len(names))
        reference = ca.Function("objective_reference", [x, th], [ref_expr], ["x_eq", "theta"],
                                ["r"])
        return ObjectiveExpression(integrand, reference, tuple(term_names), _average,
                                   ((self.name, _average),), True)

    def mean_square_parts(self, plant: Plant) -> list[tuple[Any, ...]]:
        names, weights, _ = self._signals(plant)
        return [(self.name, 1.0, list(names), np.asarray(weights, dtype=float))]


@dataclasses.dataclass(frozen=True)
class ComfortObjective(_MeanSquare):
    """The internal-displacement comfort index (:mod:`passenger_ocp.comfort.index`), in J.

    The time average of ``sum_k w_k (q_k - q_k,eq)^2`` over the selected joint
    relative displacements ``q_k`` (m, rad) of the passenger, ``q_k,eq`` their values in
    the static equilibrium *of the design being evaluated*, ``w_k = k_k / 2`` by default.

    Parameters
    ----------
    joints, directions : tuple of str, optional
        Terms of the index (default the seven spinal joints, all three directions).
    weights : None, 'stiffness', 'unit' or mapping
        See :func:`passenger_ocp.comfort.index.comfort_weights`.

    Raises
    ------
    SignalError
        Unknown joints or directions.
    ParameterError
        Bad weights (when checked against a plant), or a plant without a passenger.
    """

    joints: tuple | None = None
    directions: tuple | None = None
    weights: object = None

    name = "index"

    def __post_init__(self):
        from ..comfort.index import comfort_terms

        if self.joints is not None:
            object.__setattr__(self, "joints", tuple(self.joints) if not isinstance(
                self.joints, str) else (self.joints,))
        if self.directions is not None:
            object.__setattr__(self, "directions", tuple(self.directions) if not isinstance(
                self.directions, str) else (self.directions,))
        comfort_terms(self.joints, self.directions)
        if isinstance(self.weights, Mapping):
            object.__setattr__(self, "weights", tuple(sorted(self.weights.items())))

    def weight_spec(self) -> Mapping[str, float] | str | None:
        """Weights in the form :func:`~passenger_ocp.comfort.index.comfort_weights` takes."""
        if isinstance(self.weights, tuple):
            return dict(self.weights)
        return self.weights

    def _weights(self, model):
        from ..comfort.index import comfort_weights

        return comfort_weights(model, joints=self.joints, directions=self.directions,
                               weights=self.weight_spec())

    def check(self, plant: Plant) -> None:
        model = plant.passenger
        if model is None:
            raise ParameterError(f"{plant.name} has no passenger: use a QuadraticObjective")
        self._weights(model)

    def _signals(self, plant):
        w = self._weights(plant.passenger)
        return [plant.passenger_signal(n) for n in w], list(w.values()), tuple(w)

    def _integrand(self, y, r, wv):
        terms = wv * (y - r) ** 2
        return ca.sum1(terms), terms, ca.sqrt(wv) * (y - r)

    def evaluate(self, plant: Plant, response: TimeResponse, p: ArrayLike, x_eq: ArrayLike,
                 window: tuple[float, float] | None = None) -> ObjectiveValue:
        from ..comfort.index import comfort_index

        pp, xp, rp = plant.passenger_parts(p, x_eq, response)
        ci = comfort_index(rp, plant.passenger, eq=xp, p=pp, joints=self.joints,
                           directions=self.directions, weights=self.weight_spec(),
                           window=window)
        return ObjectiveValue(float(ci.total), dict(ci.terms), {self.name: float(ci.total)})


@dataclasses.dataclass(frozen=True)
class QuadraticObjective(_MeanSquare):
    """Time average of weighted squared plant signals (for any plant).

    ``J = (1/T) * integral sum_k w_k (y_k(t) - r_k)^2 dt`` with ``r_k`` the signal's
    static-equilibrium value (``reference='equilibrium'``) or 0 (``'zero'``); the unit
    is the weight's unit times the signal's squared.

    Parameters
    ----------
    weights : mapping
        ``{signal name: weight >= 0}`` (at least one positive).
    reference : {'equilibrium', 'zero'}

    Raises
    ------
    ParameterError
        No positive weight, a negative or non-finite weight, a bad reference.
    SignalError
        A signal the plant does not have (when checked against a plant).
    """

    weights: tuple
    reference: str = "equilibrium"

    name = "quadratic"

    def __post_init__(self):
        w = self.weights
        if isinstance(w, Mapping):
            w = tuple(w.items())
        w = tuple((str(k), real(f"weight of {k!r}", v)) for k, v in w)
        if not w or all(v == 0 for _, v in w):
            raise ParameterError("QuadraticObjective needs at least one positive weight")
        for k, v in w:
            if v < 0:
                raise ParameterError(f"weight of {k!r} must be >= 0, got {v}")
        if self.reference not in ("equilibrium", "zero"):
            raise ParameterError(f"reference must be 'equilibrium' or 'zero', got {self.reference!r}")
        object.__setattr__(self, "weights", w)

    def check(self, plant: Plant) -> None:
        for k, _ in self.weights:
            plant.resolve_signal(k)

    def _reference_is_equilibrium(self):
        return self.reference == "equilibrium"

    def _signals(self, plant):
        names = [plant.resolve_signal(k) for k, _ in self.weights]
        return names, [v for _, v in self.weights], tuple(names)

    def _integrand(self, y, r, wv):
        e = ca.sqrt(wv) * (y - r)
        terms = e ** 2
        return ca.sum1(terms), terms, e

    def evaluate(self, plant: Plant, response: TimeResponse, p: ArrayLike, x_eq: ArrayLike,
                 window: tuple[float, float] | None = None) -> ObjectiveValue:
        t = np.asarray(response.t)
        sel = slice(None) if window is None else (t >= window[0]) & (t <= window[1])
        T = t[sel][-1] - t[sel][0]
        names = [plant.resolve_signal(k) for k, _ in self.weights]
        if self.reference == "equilibrium":
            ref = plant.signal_values(names, np.asarray(x_eq)[None, :], np.zeros((1, plant.nu)),
                                      p)[0]
        else:
            ref = np.zeros(len(names))
        br = {}
        for (_, w), n, r0 in zip(self.weights, names, ref):
            br[n] = w * float(np.trapezoid((np.asarray(response[n])[sel] - r0) ** 2, t[sel])) / T
        total = float(sum(br.values()))
        return ObjectiveValue(total, br, {self.name: total})


def _horizon(m, T):
    return T


@dataclasses.dataclass(frozen=True)
class TravelTime(Objective):
    """The horizon ``T`` itself (s): the travel time of a free-horizon problem such as the
    speed profile (:class:`~passenger_ocp.ocp.SpeedProblem`); a constant in fixed-horizon
    problems.

    Example
    -------
    >>> from passenger_ocp.ocp import ComfortObjective, TravelTime
    >>> cost = ComfortObjective() + 0.005 * TravelTime()     # index (J) + 0.005 J/s * T
    """

    name = "travel_time"

    def expression(self, plant: Plant) -> ObjectiveExpression:
        x, u, th, r = _symbols(plant, 0)
        none = ca.SX(0, 1)
        integrand = ca.Function("objective_integrand", [x, u, th, r], [none, none, none],
                                ["x", "u", "theta", "r"], ["L", "terms", "e"])
        reference = ca.Function("objective_reference", [x, th], [none], ["x_eq", "theta"], ["r"])
        return ObjectiveExpression(integrand, reference, (), _horizon,
                                   ((self.name, _horizon),), False)

    def evaluate(self, plant: Plant, response: TimeResponse, p: ArrayLike, x_eq: ArrayLike,
                 window: tuple[float, float] | None = None) -> ObjectiveValue:
        t0, t1 = _window(response.t, window)
        return ObjectiveValue(t1 - t0, {}, {self.name: t1 - t0})


@dataclasses.dataclass(frozen=True)
class WeightedSum(Objective):
    """``J = sum_i w_i J_i``: a weighted sum of objectives (each ``w_i >= 0``, one > 0).

    Usually built with operators: ``ComfortObjective() + 0.5 * QuadraticObjective(...)``.
    Each component keeps its own integrand and reference; results report every
    component's value under its :attr:`~Objective.name` (repeated names get a ``#2``,
    ``#3`` suffix).

    Parameters
    ----------
    terms : sequence of (float, Objective)

    Raises
    ------
    ParameterError
        No terms, a weight that is negative or not finite, all weights zero, or a term
        that is not an Objective.
    """

    terms: tuple

    name = "weighted_sum"

    def __post_init__(self):
        try:
            items = tuple(self.terms)
        except TypeError:
            raise ParameterError(f"terms must be a sequence of (weight, Objective), got "
                                 f"{self.terms!r}") from None
        out = []
        for item in items:
            try:
                w, obj = item
            except (TypeError, ValueError):
                raise ParameterError(f"terms must be (weight, Objective) pairs, got {item!r}") \
                    from None
            if not isinstance(obj, Objective):
                raise ParameterError(f"a weighted sum adds Objectives, got {obj!r}")
            w = real("objective weight", w)
            if w < 0:
                raise ParameterError(f"objective weight must be >= 0, got {w:g}")
            if isinstance(obj, WeightedSum):
                out += [(w * wi, oi) for wi, oi in obj.terms]
            else:
                out.append((w, obj))
        if not out or all(w == 0 for w, _ in out):
            raise ParameterError("a weighted sum needs at least one term with a positive weight")
        object.__setattr__(self, "terms", tuple(out))

    def labels(self) -> list[str]:
        """The name of every term (unique: repeated names get ``#2``, ``#3``)."""
        seen, out = {}, []
        for _, o in self.terms:
            seen[o.name] = seen.get(o.name, 0) + 1
            out.append(o.name if seen[o.name] == 1 else f"{o.name}#{seen[o.name]}")
        return out

    def check(self, plant: Plant) -> None:
        for _, o in self.terms:
            o.check(plant)

    def signal_filters(self, plant: Plant) -> tuple[SignalFilter, ...]:
        out = {}
        for _, o in self.terms:
            for f in o.signal_filters(plant):
                out.setdefault(f.name, f)
        return tuple(out.values())

    def expression(self, plant: Plant) -> ObjectiveExpression:
        exprs = [o.expression(plant) for _, o in self.terms]
        weights = [w for w, _ in self.terms]
        nr = [e.nr for e in exprs]
        x, u, th, r = _symbols(plant, sum(nr))
        Ls, ts, es, refs = [], [], [], []
        k = 0
        for w, ex, n in zip(weights, exprs, nr):
            L, tm, e = ex.integrand(x, u, th, r[k:k + n])
            k += n
            Ls.append(L)
            ts.append(tm)
            es.append(math.sqrt(w) * e)
            refs.append(ex.reference(x, th))
        integrand = ca.Function("objective_integrand", [x, u, th, r],
                                [ca.vertcat(*Ls), ca.vertcat(*ts), ca.vertcat(*es)],
                                ["x", "u", "theta", "r"], ["L", "terms", "e"])
        reference = ca.Function("objective_reference", [x, th], [ca.vertcat(*refs)],
                                ["x_eq", "theta"], ["r"])
        slices, k = [], 0
        for ex in exprs:
            slices.append(slice(k, k + ex.nq))
            k += ex.nq

        def value(m, T):
            return sum(w * ex.value(m[sl], T) for w, ex, sl in zip(weights, exprs, slices))

        parts = []
        for label, ex, sl in zip(self.labels(), exprs, slices):
            f = ex.value
            parts.append((label, lambda m, T, f=f, sl=sl: f(m[sl], T)))
        names = tuple(n for ex in exprs for n in ex.names)
        return ObjectiveExpression(integrand, reference, names, value, tuple(parts),
                                   all(ex.least_squares for ex in exprs))

    def evaluate(self, plant: Plant, response: TimeResponse, p: ArrayLike, x_eq: ArrayLike,
                 window: tuple[float, float] | None = None) -> ObjectiveValue:
        total, breakdown, parts = 0.0, {}, {}
        for (w, o), label in zip(self.terms, self.labels()):
            v = o.evaluate(plant, response, p, x_eq, window)
            total += w * v.value
            for k, b in v.breakdown.items():
                breakdown[k if k not in breakdown else f"{label}:{k}"] = b
            parts[label] = v.value
        return ObjectiveValue(float(total), breakdown, parts)

    def mean_square_parts(self, plant: Plant) -> list[tuple[Any, ...]]:
        out = []
        for (w, o), label in zip(self.terms, self.labels()):
            for part in o.mean_square_parts(plant):
                out.append((label, w * part[1]) + tuple(part[2:]))
        return out
