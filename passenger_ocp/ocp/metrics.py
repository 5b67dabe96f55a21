"""The metrics engineers are judged by, as design objectives: ISO 2631-1 weighted r.m.s.
acceleration and vibration total value, vibration dose value, SEAT value, lumbar load.

Inside the NLP the ISO 2631-1 frequency weightings are the exact analog filters of
:func:`passenger_ocp.comfort.iso2631.weighting_state_space`: every objective declares
its filters (:meth:`~passenger_ocp.ocp.Objective.signal_filters`), the problem appends
them to the plant's state (:class:`~passenger_ocp.ocp.plants.AugmentedPlant`), and
every transcription -- collocation, multiple and single shooting, and the
frequency-domain one, where the filter's transfer function multiplies the plant's --
integrates them like the plant's own states. The filters are driven by plant signals
that are exact functions of the state and input (the passenger's accelerations
``seat_acc_z``, ``pelvis_acc_x``, ... are rows of the dynamics' right-hand side), or by
the derivative of a velocity input (the seat base: the filter realizes ``s W(s)``).

Verification applies the sampled-signal implementation
(:func:`~passenger_ocp.comfort.iso2631.weight_signal`, then
:func:`~passenger_ocp.comfort.iso2631.rms` / :func:`~passenger_ocp.comfort.iso2631.vdv`)
to the re-simulated run; ``DesignResult.term(name)`` holds both values
(``optimizer`` / ``verified``), their difference is the transcription's error.

Objectives (name, unit):

* :class:`WeightedAcceleration` -- ``'aw'``, m/s^2: the weighted r.m.s. acceleration of
  one channel, or the point vibration total value ``a_v = sqrt(sum k_i^2 a_wi^2)`` of
  several with the standard's multiplying factors;
* :class:`VibrationDoseValue` -- ``'vdv'``, m/s^1.75: ``(int a_w^4 dt)^(1/4)``, several
  channels combined as ``(sum k_i^4 VDV_i^4)^(1/4)``;
* :class:`SEATValue` -- ``'seat'``, 1: weighted r.m.s. at the seat surface over that at
  the seat base;
* :class:`LumbarLoad` -- ``'lumbar'``, N: r.m.s. deviation of the model's lumbar joint
  forces from their static values (peaks by :func:`lumbar_peak_constraints`, a
  fatigue-type dose reported on the verified run).

Example
-------
>>> from passenger_ocp.ocp import ComfortObjective, WeightedAcceleration
>>> cost = ComfortObjective() + 0.5 * WeightedAcceleration("seat_acc_z")  # J + 0.5 J s^2/m * a_w
>>> cost.labels()
['index', 'aw']
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..comfort.iso2631 import (default_comfort_channels, rms, vdv, weight_signal,
                               weighting_parameters, weighting_state_space)
from ..errors import ParameterError, SignalError
from ._checks import flag, real
from .objectives import ComfortObjective, Objective, ObjectiveExpression, ObjectiveValue
from .plants import SignalFilter
from .problem import PathConstraint

if TYPE_CHECKING:
    from ridecore.response import TimeResponse

    from .plants import Plant
    from .problem import DesignProblem
    from .result import DesignVerification

__all__ = [
    "WeightedAcceleration",
    "VibrationDoseValue",
    "SEATValue",
    "LumbarLoad",
    "LUMBAR_SIGNALS",
    "METRICS",
    "METRIC_UNITS",
    "metric_objective",
    "lumbar_peak_constraints",
    "design_metrics",
    "weighting_filter",
]

#: Names of the metric objectives (``metric_objective``, the CLI's ``--objective``).
METRICS = ("index", "aw", "vdv", "seat", "lumbar")

#: Unit of every metric.
METRIC_UNITS = {"index": "J", "aw": "m/s^2", "vdv": "m/s^1.75", "seat": "1", "lumbar": "N"}

#: Default signals of :class:`LumbarLoad`: axial and shear force of the two lowest
#: lumbar joints (N).
LUMBAR_SIGNALS = ("L5S1_axial_force", "L5S1_shear_force", "L4L5_axial_force",
                  "L4L5_shear_force")


# ------------------------------------------------------------------------------------------
# the filters
# ------------------------------------------------------------------------------------------
def weighting_filter(weighting: str, source: str, *, kind: str = "signal",
                     derivative: bool = False, high_pass: bool = True,
                     low_pass: bool = True) -> SignalFilter:
    """The ISO 2631-1 weighting ``weighting`` as a
    :class:`~passenger_ocp.ocp.plants.SignalFilter` driven by ``source``.

    Parameters
    ----------
    weighting : str
        One of :data:`passenger_ocp.comfort.iso2631.WEIGHTING_NAMES` (``'Wk'``, ``'Wd'``,
        ``'Wc'``, ...).
    source : str
        Canonical plant signal (``kind='signal'``) or input (``kind='input'``) name.
    kind : {'signal', 'input'}, keyword-only
    derivative : bool, keyword-only
        The source is a velocity (m/s): the filter realizes ``s W(s)``, i.e. ``W`` applied
        to its derivative (``W`` must be strictly proper; of the standard's weightings
        only Wj without its low-pass section is not).
    high_pass, low_pass : bool, keyword-only
        The weighting's band-limiting sections (see
        :func:`~passenger_ocp.comfort.iso2631.weighting_state_space`).

    Returns
    -------
    SignalFilter
        Output named ``'<weighting>[<source>]'`` (``'<weighting>[d/dt <source>]'`` with
        ``derivative``; a ``'/no-high-pass'``, ``'/no-low-pass'`` suffix without those
        sections), in m/s^2.

    Raises
    ------
    ParameterError
        Unknown weighting, non-bool flags, ``derivative`` of a weighting with a direct
        feed-through.

    Example
    -------
    >>> weighting_filter("Wk", "seat_acc_z").name
    'Wk[seat_acc_z]'
    """
    flag("derivative", derivative)
    ss = weighting_state_space(weighting, high_pass=high_pass, low_pass=low_pass)
    A, B, C, D = ss.A, ss.B, ss.C, ss.D
    if derivative:
        if abs(float(D[0, 0])) > 0:
            raise ParameterError(f"weighting {ss.name} (low_pass={low_pass}) has a direct "
                                 "feed-through: it cannot weight the derivative of a "
                                 "velocity (use low_pass=True)")
        C, D = C @ A, C @ B
    name = f"{ss.name}[{'d/dt ' if derivative else ''}{source}]"
    name += "" if high_pass else "/no-high-pass"
    name += "" if low_pass else "/no-low-pass"
    x = ca.SX.sym("x", ss.nx)
    v = ca.SX.sym("v")
    fun = ca.Function("weighting", [x, v], [ca.mtimes(ca.DM(A), x) + ca.DM(B) * v,
                                            ca.mtimes(ca.DM(C), x) + float(D[0, 0]) * v],
                      ["x", "v"], ["xdot", "z"])
    steady = ca.Function("weighting_steady", [v], [ca.DM(-np.linalg.solve(A, B)) * v],
                         ["v"], ["x"])
    return SignalFilter(name, source, kind, fun, steady, tuple(ss.state_names), "m/s^2")


def _resolve(plant, signal):
    """``plant``'s name of ``signal``; a name that is ambiguous or unknown in a plant with
    a passenger is tried as the passenger's (``seat_acc_z`` of a vehicle plant is the
    passenger's seat, ``passenger_seat_acc_z``)."""
    try:
        return plant.resolve_signal(signal)
    except SignalError:
        if plant.passenger is None:
            raise
        try:
            return plant.passenger_signal(signal)
        except (SignalError, ParameterError):
            pass
        raise


def _is_numeric(m):
    return isinstance(m, (np.ndarray, float, int, np.floating))


def _total(m):
    return float(np.sum(m)) if _is_numeric(m) else ca.sum1(m)


def _root(v, n):
    return float(v) ** (1.0 / n) if _is_numeric(v) else v ** (1.0 / n)


def _sample_rate(t):
    t = np.asarray(t, dtype=float)
    dt = np.diff(t)
    if dt.size < 1 or np.ptp(dt) > 1e-9 * max(float(np.mean(dt)), 1e-300):
        raise SignalError("the ISO metrics need a uniformly sampled verified run; the run's "
                          "time steps range from "
                          f"{float(np.min(dt)):.6g} to {float(np.max(dt)):.6g} s")
    return 1.0 / float(np.mean(dt))


def _selection(t, window):
    t = np.asarray(t, dtype=float)
    if window is None:
        return slice(None)
    return (t >= window[0]) & (t <= window[1])


def _default_weighting(signal):
    base = signal.split("passenger_", 1)[-1]
    ch = default_comfort_channels([base], body_segments=True)
    if base not in ch:
        raise ParameterError(f"no default ISO 2631-1 weighting for signal {signal!r}; give "
                             "{signal: weighting} or {signal: (weighting, factor)}")
    return ch[base]


def _channels(spec):
    """``((signal, weighting, factor), ...)`` from a channel specification."""
    if isinstance(spec, str):
        w, k = _default_weighting(spec)
        return ((spec, w, float(k)),)
    if isinstance(spec, Mapping):
        items = list(spec.items())
    else:
        try:
            items = [(c[0], tuple(c[1:]) if len(c) > 2 else c[1]) for c in spec]
        except (TypeError, IndexError):
            raise ParameterError(f"channels must be a signal name, a mapping {{signal: "
                                 f"weighting | (weighting, factor)}} or (signal, weighting"
                                 f"[, factor]) tuples, got {spec!r}") from None
    if not items:
        raise ParameterError("a weighted-acceleration metric needs at least one channel")
    out = []
    for sig, w in items:
        if not isinstance(sig, str) or not sig:
            raise SignalError(f"channel signals must be names, got {sig!r}")
        if w is None:
            w, k = _default_weighting(sig)
        elif isinstance(w, str):
            k = 1.0
        else:
            try:
                w, k = w
            except (TypeError, ValueError):
                raise ParameterError(f"channel {sig!r}: give a weighting name or "
                                     f"(weighting, factor), got {w!r}") from None
        weighting_parameters(w)
        k = real(f"multiplying factor of {sig!r}", k)
        if not k > 0:
            raise ParameterError(f"multiplying factor of {sig!r} must be > 0, got {k:g}")
        out.append((sig, str(w), k))
    return tuple(out)


class _WeightedChannels(Objective):
    """Shared machinery of the metrics of ISO-weighted accelerations."""

    #: Power of the weighted acceleration in the integrand (2: r.m.s., 4: VDV).
    power = 2

    def __post_init__(self):
        object.__setattr__(self, "channels", _channels(self.channels))
        flag("high_pass", self.high_pass)
        flag("low_pass", self.low_pass)

    def _filter(self, plant, signal, weighting):
        return weighting_filter(weighting, _resolve(plant, signal),
                                high_pass=self.high_pass, low_pass=self.low_pass)

    def check(self, plant: Plant) -> None:
        for sig, _, _ in self.channels:
            _resolve(plant, sig)

    def signal_filters(self, plant: Plant) -> tuple[SignalFilter, ...]:
        return tuple(self._filter(plant, s, w) for s, w, _ in self.channels)

    def _value(self, m, T):
        raise NotImplementedError

    def expression(self, plant: Plant) -> ObjectiveExpression:
        names = [f.name for f in self.signal_filters(plant)]
        sig = plant.signal_function(names)
        x, u, th = (ca.SX.sym("x", plant.nx), ca.SX.sym("u", plant.nu),
                    ca.SX.sym("theta", plant.ntheta))
        r = ca.SX.sym("r", 0)
        z = sig(x, u, th)
        kv = ca.DM([k for _, _, k in self.channels])
        e = (kv * z) ** (self.power // 2)
        L = e ** 2
        integrand = ca.Function("objective_integrand", [x, u, th, r], [L, L, e],
                                ["x", "u", "theta", "r"], ["L", "terms", "e"])
        reference = ca.Function("objective_reference", [ca.SX.sym("x_eq", plant.nx),
                                                        ca.SX.sym("theta", plant.ntheta)],
                                [ca.SX(0, 1)], ["x_eq", "theta"], ["r"])
        return ObjectiveExpression(integrand, reference, tuple(names), self._value,
                                   ((self.name, self._value),), False)

    def _weighted(self, plant, response, signal, weighting):
        fs = _sample_rate(response.t)
        a = np.asarray(response[_resolve(plant, signal)], dtype=float)
        return weight_signal(a, fs, weighting, high_pass=self.high_pass,
                             low_pass=self.low_pass), fs


@dataclasses.dataclass(frozen=True)
class WeightedAcceleration(_WeightedChannels):
    """ISO 2631-1 frequency-weighted r.m.s. acceleration ``a_w`` (m/s^2) of one channel,
    or the point vibration total value ``a_v = sqrt(sum_i k_i^2 a_wi^2)`` of several.

    In the NLP: ``a_v = sqrt((1/T) integral sum_i (k_i z_i)^2 dt)`` with ``z_i`` the
    output of the exact analog weighting filter appended to the plant. Verified: the
    sampled weighting :func:`~passenger_ocp.comfort.iso2631.weight_signal` and
    :func:`~passenger_ocp.comfort.iso2631.rms` of the re-simulated signals.

    Parameters
    ----------
    channels : str, mapping or sequence
        A signal name (its weighting and factor from
        :func:`~passenger_ocp.comfort.iso2631.default_comfort_channels`: ``seat_acc_z``
        -> Wk, k = 1; body-segment ``*_acc_x`` -> Wd, ``*_acc_z`` -> Wk, k = 1), a mapping
        ``{signal: weighting | (weighting, k)}`` or ``(signal, weighting[, k])`` tuples
        (default ``'seat_acc_z'``, the seat-pan vertical acceleration).
    high_pass, low_pass : bool, keyword-only
        The weightings' band-limiting sections (default both, as the standard).

    Raises
    ------
    ParameterError
        Unknown weighting, a signal without a default weighting, a factor <= 0.
    SignalError
        A signal the plant does not have (when checked against a plant).

    Example
    -------
    >>> a_v = WeightedAcceleration({"seat_acc_z": ("Wk", 1.0), "pelvis_acc_x": ("Wd", 1.4)})
    """

    channels: object = "seat_acc_z"
    _: dataclasses.KW_ONLY
    high_pass: bool = True
    low_pass: bool = True

    name = "aw"
    power = 2

    def _value(self, m, T):
        return _root(_total(m), 2)

    def evaluate(self, plant: Plant, response: TimeResponse, p: ArrayLike, x_eq: ArrayLike,
                 window: tuple[float, float] | None = None) -> ObjectiveValue:
        br, tot = {}, 0.0
        for sig, w, k in self.channels:
            aw, _ = self._weighted(plant, response, sig, w)
            v = float(rms(aw[_selection(response.t, window)]))
            br[f"{w}[{_resolve(plant, sig)}]"] = v
            tot += (k * v) ** 2
        total = math.sqrt(tot)
        return ObjectiveValue(total, br, {self.name: total})

    def mean_square_parts(self, plant: Plant) -> list[tuple[Any, ...]]:
        names = [f.name for f in self.signal_filters(plant)]
        return [(self.name, 1.0, names, np.array([k * k for _, _, k in self.channels]),
                 "sqrt")]


@dataclasses.dataclass(frozen=True)
class VibrationDoseValue(_WeightedChannels):
    """ISO 2631-1 vibration dose value ``VDV = (integral a_w^4 dt)^(1/4)`` (m/s^1.75);
    several channels combine as ``(sum_i k_i^4 VDV_i^4)^(1/4)``.

    In the NLP: the quadrature of ``(k_i z_i)^4`` of the exact analog weighting filters'
    outputs over the horizon. Verified: :func:`~passenger_ocp.comfort.iso2631.vdv` of
    the sampled weighted signals.

    Parameters
    ----------
    channels : str, mapping or sequence
        As in :class:`WeightedAcceleration` (default ``'seat_acc_z'``).
    high_pass, low_pass : bool, keyword-only

    Raises
    ------
    ParameterError, SignalError
        As :class:`WeightedAcceleration`.

    Example
    -------
    >>> VibrationDoseValue("seat_acc_z").name
    'vdv'
    """

    channels: object = "seat_acc_z"
    _: dataclasses.KW_ONLY
    high_pass: bool = True
    low_pass: bool = True

    name = "vdv"
    power = 4

    def _value(self, m, T):
        return _root(_total(m) * T, 4)

    def evaluate(self, plant: Plant, response: TimeResponse, p: ArrayLike, x_eq: ArrayLike,
                 window: tuple[float, float] | None = None) -> ObjectiveValue:
        br, tot = {}, 0.0
        for sig, w, k in self.channels:
            aw, fs = self._weighted(plant, response, sig, w)
            v = float(vdv(aw[_selection(response.t, window)], fs))
            br[f"{w}[{_resolve(plant, sig)}]"] = v
            tot += (k * v) ** 4
        total = tot ** 0.25
        return ObjectiveValue(total, br, {self.name: total})


@dataclasses.dataclass(frozen=True)
class SEATValue(Objective):
    """SEAT value (seat effective amplitude transmissibility, 1): the weighted r.m.s.
    acceleration at the seat surface over the weighted r.m.s. acceleration at the seat
    base (floor), both with the same weighting.

    Parameters
    ----------
    seat : str
        Plant signal of the seat-surface acceleration (m/s^2; default ``'seat_acc_z'``,
        the seat pan's vertical acceleration of the passenger model).
    floor : str, optional
        The floor: a plant input or signal. Default: the plant's seat-base velocity
        input (``heave_vel`` of :class:`~passenger_ocp.ocp.PassengerPlant`, attribute
        ``floor_velocity_input``); plants without one need ``floor``.
    floor_kind : {'velocity', 'acceleration'}, keyword-only
        Whether ``floor`` is a velocity (m/s; its derivative is weighted: the NLP's
        filter realizes ``s W(s)``, the verification differentiates the sampled input) or
        an acceleration (m/s^2). Default 'velocity'.
    weighting : str, keyword-only
        Default ``'Wk'`` (vertical).

    Raises
    ------
    ParameterError
        A plant that is not a seat problem (no seat-base input and no ``floor``), a bad
        weighting or ``floor_kind``.
    SignalError
        Unknown signals.

    Example
    -------
    >>> SEATValue().name
    'seat'
    """

    seat: str = "seat_acc_z"
    floor: str | None = None
    _: dataclasses.KW_ONLY
    floor_kind: str = "velocity"
    weighting: str = "Wk"

    name = "seat"

    def __post_init__(self):
        weighting_parameters(self.weighting)
        if self.floor_kind not in ("velocity", "acceleration"):
            raise ParameterError(f"floor_kind must be 'velocity' or 'acceleration', got "
                                 f"{self.floor_kind!r}")

    def _floor(self, plant):
        fl = self.floor if self.floor is not None else getattr(plant, "floor_velocity_input",
                                                                None)
        if fl is None:
            raise ParameterError(f"the SEAT value needs a seat problem: {plant.name} has no "
                                 "seat-base input (a PassengerPlant, whose scenario is the "
                                 "seat-base motion), or give floor=<input or signal>")
        if self.floor is None and self.floor_kind != "velocity":
            raise ParameterError("the default floor is the seat-base velocity input; "
                                 "floor_kind='acceleration' needs floor=<name>")
        kind = "input" if fl in plant.input_names else "signal"
        if kind == "signal":
            fl = plant.resolve_signal(fl)
        return fl, kind

    def check(self, plant: Plant) -> None:
        self._floor(plant)
        _resolve(plant, self.seat)

    def signal_filters(self, plant: Plant) -> tuple[SignalFilter, ...]:
        fl, kind = self._floor(plant)
        return (weighting_filter(self.weighting, _resolve(plant, self.seat)),
                weighting_filter(self.weighting, fl, kind=kind,
                                 derivative=self.floor_kind == "velocity"))

    @staticmethod
    def _value(m, T):
        if _is_numeric(m):
            return math.sqrt(float(m[0]) / float(m[1]))
        return ca.sqrt(m[0] / m[1])

    def expression(self, plant: Plant) -> ObjectiveExpression:
        names = [f.name for f in self.signal_filters(plant)]
        sig = plant.signal_function(names)
        x, u, th = (ca.SX.sym("x", plant.nx), ca.SX.sym("u", plant.nu),
                    ca.SX.sym("theta", plant.ntheta))
        r = ca.SX.sym("r", 0)
        z = sig(x, u, th)
        L = z ** 2
        integrand = ca.Function("objective_integrand", [x, u, th, r], [L, L, z],
                                ["x", "u", "theta", "r"], ["L", "terms", "e"])
        reference = ca.Function("objective_reference", [ca.SX.sym("x_eq", plant.nx),
                                                        ca.SX.sym("theta", plant.ntheta)],
                                [ca.SX(0, 1)], ["x_eq", "theta"], ["r"])
        return ObjectiveExpression(integrand, reference, tuple(names), self._value,
                                   ((self.name, self._value),), False)

    def evaluate(self, plant: Plant, response: TimeResponse, p: ArrayLike, x_eq: ArrayLike,
                 window: tuple[float, float] | None = None) -> ObjectiveValue:
        fs = _sample_rate(response.t)
        t = np.asarray(response.t, dtype=float)
        fl, kind = self._floor(plant)
        if kind == "input":
            a_f = np.asarray(response.u, dtype=float)[:, plant.input_names.index(fl)]
        else:
            a_f = np.asarray(response[fl], dtype=float)
        if self.floor_kind == "velocity":
            a_f = np.gradient(a_f, t, edge_order=2)
        a_s = np.asarray(response[_resolve(plant, self.seat)], dtype=float)
        sel = _selection(t, window)
        ws = float(rms(weight_signal(a_s, fs, self.weighting)[sel]))
        wf = float(rms(weight_signal(a_f, fs, self.weighting)[sel]))
        if not wf > 0:
            raise SignalError("the SEAT value needs floor vibration: the weighted floor "
                              "acceleration of the run is zero")
        v = ws / wf
        return ObjectiveValue(v, {"seat_aw": ws, "floor_aw": wf}, {self.name: v})


# ------------------------------------------------------------------------------------------
# lumbar load
# ------------------------------------------------------------------------------------------
def _half_cycle_peaks(d):
    """``max |d|`` in every interval between sign changes of ``d``."""
    s = np.signbit(d)
    cuts = np.flatnonzero(s[1:] != s[:-1]) + 1
    return np.array([np.max(np.abs(seg)) for seg in np.split(d, cuts) if seg.size])


@dataclasses.dataclass(frozen=True)
class LumbarLoad(Objective):
    """Lumbar load (N): the root of the summed mean squares of the deviations of the
    model's lumbar joint forces from their static-equilibrium values,
    ``sqrt(sum_i (1/T) integral (F_i - F_i,eq)^2 dt)``.

    These are the passenger model's own intervertebral joint forces (its spring-damper
    elements), not the spine model of ISO 2631-5. The verified value also reports, per
    signal, its r.m.s. deviation (``<signal>``), its peak ``max |F - F_eq|``
    (``<signal>_peak``; bound it with :func:`lumbar_peak_constraints`) and a fatigue-type
    dose in the spirit of ISO 2631-5, ``(sum_j |dF_j|^6)^(1/6)`` over the half-cycle peaks
    ``dF_j`` of the deviation (``<signal>_dose``), all in N.

    Parameters
    ----------
    signals : sequence of str
        Passenger force signals (default :data:`LUMBAR_SIGNALS`).

    Raises
    ------
    ParameterError
        A plant without a passenger, no signals.
    SignalError
        A signal the passenger does not have (when checked against a plant).

    Example
    -------
    >>> LumbarLoad(["L5S1_axial_force"]).name
    'lumbar'
    """

    signals: tuple = LUMBAR_SIGNALS

    name = "lumbar"

    def __post_init__(self):
        sig = (self.signals,) if isinstance(self.signals, str) else tuple(self.signals)
        if not sig:
            raise ParameterError("LumbarLoad needs at least one force signal")
        object.__setattr__(self, "signals", sig)

    def _names(self, plant):
        if plant.passenger is None:
            raise ParameterError(f"the lumbar load needs a plant with a passenger; "
                                 f"{plant.name} has none")
        return [plant.passenger_signal(s) for s in self.signals]

    def check(self, plant: Plant) -> None:
        self._names(plant)

    @staticmethod
    def _value(m, T):
        return _root(_total(m), 2)

    def expression(self, plant: Plant) -> ObjectiveExpression:
        names = self._names(plant)
        sig = plant.signal_function(names)
        x, u, th = (ca.SX.sym("x", plant.nx), ca.SX.sym("u", plant.nu),
                    ca.SX.sym("theta", plant.ntheta))
        r = ca.SX.sym("r", len(names))
        e = sig(x, u, th) - r
        integrand = ca.Function("objective_integrand", [x, u, th, r], [e ** 2, e ** 2, e],
                                ["x", "u", "theta", "r"], ["L", "terms", "e"])
        xe = ca.SX.sym("x_eq", plant.nx)
        reference = ca.Function("objective_reference", [xe, th],
                                [sig(xe, ca.DM.zeros(plant.nu), th)], ["x_eq", "theta"], ["r"])
        return ObjectiveExpression(integrand, reference, tuple(names), self._value,
                                   ((self.name, self._value),), False)

    def evaluate(self, plant: Plant, response: TimeResponse, p: ArrayLike, x_eq: ArrayLike,
                 window: tuple[float, float] | None = None) -> ObjectiveValue:
        names = self._names(plant)
        t = np.asarray(response.t, dtype=float)
        sel = _selection(t, window)
        ref = plant.signal_values(names, np.asarray(x_eq)[None, :], np.zeros((1, plant.nu)),
                                  p)[0]
        br, tot = {}, 0.0
        T = t[sel][-1] - t[sel][0]
        for n, r0 in zip(names, ref):
            d = np.asarray(response[n], dtype=float)[sel] - r0
            ms = float(np.trapezoid(d ** 2, t[sel])) / T
            tot += ms
            br[n] = math.sqrt(ms)
            br[f"{n}_peak"] = float(np.max(np.abs(d)))
            br[f"{n}_dose"] = float(np.sum(_half_cycle_peaks(d) ** 6) ** (1.0 / 6.0))
        total = math.sqrt(tot)
        return ObjectiveValue(total, br, {self.name: total})


def lumbar_peak_constraints(limit: float, signals: str | Sequence[str] = LUMBAR_SIGNALS
                            ) -> list[PathConstraint]:
    """Path constraints ``|F - F_eq| <= limit`` on the model's lumbar joint forces.

    Parameters
    ----------
    limit : float
        Largest deviation from the static force (N, > 0).
    signals : str or sequence of str
        Force signals (default :data:`LUMBAR_SIGNALS`).

    Returns
    -------
    list of PathConstraint
        ``relative=True`` constraints named ``'<signal>_dev'``.

    Raises
    ------
    ParameterError
        ``limit`` not a positive number.

    Example
    -------
    >>> lumbar_peak_constraints(300.0, ["L5S1_axial_force"])[0].name
    'L5S1_axial_force_dev'
    """
    lim = real("lumbar force limit", limit)
    if not lim > 0:
        raise ParameterError(f"the lumbar force limit must be > 0 N, got {lim:g}")
    sig = (signals,) if isinstance(signals, str) else tuple(signals)
    return [PathConstraint(s, lower=-lim, upper=lim, relative=True) for s in sig]


# ------------------------------------------------------------------------------------------
# by name
# ------------------------------------------------------------------------------------------
def metric_objective(name: str) -> Objective:
    """The objective of metric ``name`` with its defaults.

    Parameters
    ----------
    name : {'index', 'aw', 'vdv', 'seat', 'lumbar'}
        :class:`~passenger_ocp.ocp.ComfortObjective`, :class:`WeightedAcceleration`,
        :class:`VibrationDoseValue`, :class:`SEATValue`, :class:`LumbarLoad`.

    Returns
    -------
    Objective

    Raises
    ------
    ParameterError
        An unknown name (the message lists the valid ones).

    Example
    -------
    >>> metric_objective("aw")
    WeightedAcceleration(channels=(('seat_acc_z', 'Wk', 1.0),), high_pass=True, low_pass=True)
    """
    makers = {"index": ComfortObjective, "aw": WeightedAcceleration,
              "vdv": VibrationDoseValue, "seat": SEATValue, "lumbar": LumbarLoad}
    if name not in makers:
        raise ParameterError(f"unknown metric {name!r}; valid metrics: {', '.join(METRICS)}")
    return makers[name]()


def design_metrics(problem: DesignProblem, verification: DesignVerification
                   ) -> dict[str, dict[str, dict[str, Any]]]:
    """Every metric that applies to ``problem``'s plant, evaluated on a verified design.

    Parameters
    ----------
    problem : DesignProblem
    verification : DesignVerification
        ``problem.verify(...)`` or ``result.verification['initial' | 'optimal']``.

    Returns
    -------
    dict
        ``{scenario: {metric: {'value': float, 'unit': str}}}``; metrics the plant cannot
        provide (e.g. the SEAT value of a vehicle plant) are left out; a metric the run
        cannot give (the ISO metrics of a non-uniformly sampled run) has ``value`` None
        and the reason in ``error``.
    """
    plant = problem.plant
    out = {}
    for sc in problem.scenarios:
        run = verification[sc.name]
        p = problem.parameters_with(verification.design)
        vals = {}
        for m in METRICS:
            obj = metric_objective(m)
            try:
                obj.check(plant)
            except (ParameterError, SignalError):
                continue
            try:
                v = obj.evaluate(plant, run.result, p, run.x_eq, sc.window)
            except SignalError as err:              # e.g. a non-uniformly sampled run
                vals[m] = {"value": None, "unit": METRIC_UNITS[m], "error": str(err)}
                continue
            vals[m] = {"value": float(v.value), "unit": METRIC_UNITS[m]}
        out[sc.name] = vals
    return out
