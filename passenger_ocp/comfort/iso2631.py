"""ISO 2631-1 / ISO 8041-1 frequency weightings and whole-body vibration metrics.

The frequency weightings are the standards' exact analog filters (ISO 2631-1:1997
Annex A, ISO 8041-1:2017 Table 3 and Formulae (1) to (5)),

.. math::

    H(s) = K\\,H_h(s)\\,H_l(s)\\,H_t(s)\\,H_s(s)

with

* band-limiting high pass :math:`H_h = s^2/(s^2 + \\omega_1 s/Q_1 + \\omega_1^2)`,
* band-limiting low pass :math:`H_l = \\omega_2^2/(s^2 + \\omega_2 s/Q_2 + \\omega_2^2)`
  (both 2nd-order Butterworth, :math:`Q_1 = Q_2 = 1/\\sqrt2`),
* acceleration-velocity transition
  :math:`H_t = (1 + s/\\omega_3)/(1 + s/(\\omega_4 Q_4) + s^2/\\omega_4^2)`,
* upward step
  :math:`H_s = (s^2 + \\omega_5 s/Q_5 + \\omega_5^2)/(s^2 + \\omega_6 s/Q_6 + \\omega_6^2)`
  (gain :math:`(f_5/f_6)^2` at low and 1 at high frequencies),

:math:`\\omega_i = 2\\pi f_i`; a section whose frequency is infinite in the parameter
table is absent (for :math:`f_3 = \\infty` the transition numerator is 1).

The parameter table (Hz; ISO 8041-1:2017 Table 3, identical to ISO 2631-1 Tables A.1/A.2
for the weightings ISO 2631-1 defines)::

    name  f1      f2    f3    f4      Q4    f5      Q5    f6    Q6    K
    Wb    0.4     100   16    16      0.55  2.5     0.90  4.0   0.95  1.024
    Wc    0.4     100   8     8       0.63  -       -     -     -     1
    Wd    0.4     100   2     2       0.63  -       -     -     -     1
    We    0.4     100   1     1       0.63  -       -     -     -     1
    Wf    0.08    0.63  inf   0.25    0.86  0.0625  0.80  0.10  0.80  1
    Wj    0.4     100   -     -       -     3.75    0.91  5.32  0.91  1
    Wk    0.4     100   12.5  12.5    0.63  2.37    0.91  3.35  0.91  1
    Wm    0.7943  100   5.684 5.684   0.50  -       -     -     -     1

(Wm: f1 = 10^-0.1 Hz, f3 = f4 = 1/(0.028 * 2 pi) Hz, ISO 2631-2:2003. Wb: BS 6841 /
ISO 2631-4.)  Wk, Wd, Wf are ISO 2631-1's principal weightings, Wc, We, Wj its
additional ones.

Representations
---------------
* :func:`weighting` -- complex response at frequencies in Hz.
* :func:`weighting_tf`, :func:`weighting_ss` -- ``control.TransferFunction`` /
  ``control.StateSpace``.
* :func:`weighting_state_space`, :func:`casadi_weighting_filter` -- a scaled
  state-space realization (cascade of second-order sections whose states are of the
  order of the input) and a CasADi ``Function('Wk', [x, u], [xdot, y])`` to append to an
  optimal-control model.
* :func:`weighting_sos`, :func:`weight_signal` -- digital filtering of sampled signals
  (bilinear transform with per-section prewarping, optionally at an internally
  oversampled rate; see :func:`weight_signal` for the accuracy statement).

Metrics (ISO 2631-1 clause 6): :func:`rms`, :func:`running_rms`, :func:`mtvv`
(integration time 1 s, linear integration per 6.3.1 Eq. (4) by default),
:func:`vdv`, :func:`crest_factor`, :func:`vibration_total_value`, the multiplying
factors :data:`MULTIPLYING_FACTORS` and the comfort reactions of Annex C
(:func:`comfort_reaction`).  :func:`passenger_comfort` applies all of it to named
acceleration signals of a simulation or optimal-control result.
"""

from __future__ import annotations

import functools
import math
import re
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputShapeError, ParameterError, SignalError

if TYPE_CHECKING:
    import control
    import xarray


def _scipy_signal():
    """``scipy.signal``, imported on first use: it is slow to import, and the design
    problems need only the filters' state-space forms."""
    import scipy.signal

    return scipy.signal


__all__ = [
    "WEIGHTING_NAMES",
    "WeightingParameters",
    "weighting_parameters",
    "third_octave_frequencies",
    "weighting",
    "weighting_tf",
    "weighting_ss",
    "WeightingStateSpace",
    "weighting_state_space",
    "casadi_weighting_filter",
    "weighting_sos",
    "oversampling_factor",
    "weight_signal",
    "rms",
    "running_rms",
    "mtvv",
    "vdv",
    "crest_factor",
    "MULTIPLYING_FACTORS",
    "multiplying_factor",
    "vibration_total_value",
    "COMFORT_REACTIONS",
    "comfort_reaction",
    "default_comfort_channels",
    "SignalComfort",
    "ComfortReport",
    "passenger_comfort",
]

_INF = math.inf
_SQRT1_2 = 1.0 / math.sqrt(2.0)
_TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WeightingParameters:
    """Parameters of an ISO 8041-1 frequency weighting (ISO 8041-1:2017 Table 3).

    Parameters
    ----------
    name : str
        Label of the weighting (used for function and signal names).
    f1, f2 : float
        Band-limiting high-pass and low-pass corner frequencies in Hz. ``f1 = 0`` means
        no high pass, ``f2 = inf`` no low pass.
    f3, f4 : float
        Acceleration-velocity transition frequencies in Hz; ``f4 = inf`` means no
        transition section, ``f3 = inf`` a transition numerator of 1.
    f5, f6 : float
        Upward-step frequencies in Hz; both ``inf`` means no upward step.
    q1, q2, q4, q5, q6 : float
        Quality factors (dimensionless); q1 = q2 = 1/sqrt(2) (Butterworth).
    gain : float
        Overall gain K (dimensionless).
    """

    name: str
    f1: float
    f2: float
    f3: float = _INF
    f4: float = _INF
    q4: float = 1.0
    f5: float = _INF
    q5: float = 1.0
    f6: float = _INF
    q6: float = 1.0
    gain: float = 1.0
    q1: float = _SQRT1_2
    q2: float = _SQRT1_2

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"weighting name must be a non-empty str, got {self.name!r}")
        for fld in ("f1", "f2", "f3", "f4", "f5", "f6", "q1", "q2", "q4", "q5", "q6", "gain"):
            v = getattr(self, fld)
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise ParameterError(
                    f"weighting parameter {fld!r} must be a real number, got {v!r}") from None
            if math.isnan(v) or v < 0.0:
                raise ParameterError(f"weighting parameter {fld!r} must be >= 0 (inf allowed "
                                     f"for frequencies), got {v!r}")
            object.__setattr__(self, fld, v)
        for fld in ("q1", "q2", "q4", "q5", "q6", "gain"):
            v = getattr(self, fld)
            if not (0.0 < v < _INF):
                raise ParameterError(f"weighting parameter {fld!r} must be finite and > 0, "
                                     f"got {v!r}")
        if not math.isfinite(self.f1):
            raise ParameterError(f"f1 must be finite (0 for no high pass), got {self.f1!r}")
        if self.f2 <= self.f1:
            raise ParameterError(f"f2 must exceed f1 (inf for no low pass), got f1={self.f1!r},"
                                 f" f2={self.f2!r}")
        for fld in ("f2", "f3", "f4", "f5", "f6"):
            if getattr(self, fld) == 0.0:
                raise ParameterError(f"weighting parameter {fld!r} must be > 0 (inf for an "
                                     f"absent section), got 0.0")
        if math.isinf(self.f4) and math.isfinite(self.f3):
            raise ParameterError(f"f3={self.f3!r} is finite but f4 is inf; the transition "
                                 "section needs a finite f4")
        if math.isfinite(self.f5) != math.isfinite(self.f6):
            raise ParameterError(f"f5 and f6 must both be finite or both inf, got "
                                 f"f5={self.f5!r}, f6={self.f6!r}")


_PARAMETERS = {
    "Wb": WeightingParameters("Wb", 0.4, 100.0, 16.0, 16.0, 0.55, 2.5, 0.90, 4.0, 0.95,
                              gain=1.024),
    "Wc": WeightingParameters("Wc", 0.4, 100.0, 8.0, 8.0, 0.63),
    "Wd": WeightingParameters("Wd", 0.4, 100.0, 2.0, 2.0, 0.63),
    "We": WeightingParameters("We", 0.4, 100.0, 1.0, 1.0, 0.63),
    "Wf": WeightingParameters("Wf", 0.08, 0.63, _INF, 0.25, 0.86, 0.0625, 0.80, 0.10, 0.80),
    "Wj": WeightingParameters("Wj", 0.4, 100.0, _INF, _INF, 1.0, 3.75, 0.91, 5.32, 0.91),
    "Wk": WeightingParameters("Wk", 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91),
    "Wm": WeightingParameters("Wm", 10.0 ** -0.1, 100.0, 1.0 / (0.028 * _TWO_PI),
                              1.0 / (0.028 * _TWO_PI), 0.5),
}

#: Names of the implemented weightings.
WEIGHTING_NAMES = tuple(sorted(_PARAMETERS))


def weighting_parameters(name: str | WeightingParameters) -> WeightingParameters:
    """Return the :class:`WeightingParameters` of a weighting.

    Parameters
    ----------
    name : str or WeightingParameters
        One of :data:`WEIGHTING_NAMES`, or a parameter set (returned unchanged).

    Returns
    -------
    WeightingParameters

    Raises
    ------
    ParameterError
        For an unknown name; the message lists the valid names.
    """
    if isinstance(name, WeightingParameters):
        return name
    if isinstance(name, str) and name in _PARAMETERS:
        return _PARAMETERS[name]
    raise ParameterError(f"unknown frequency weighting {name!r}; valid names are "
                         f"{', '.join(WEIGHTING_NAMES)} (or a WeightingParameters)")


_NOMINAL_MANTISSA = (1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)


def third_octave_frequencies(band_numbers: ArrayLike, *, nominal: bool = False) -> np.ndarray:
    """One-third-octave band centre frequencies (IEC 61260-1 base-10 system).

    Parameters
    ----------
    band_numbers : int or array_like of int
        Band numbers n (n = 0 is 1 Hz).
    nominal : bool, keyword-only
        False (default): the exact centre 10^(n/10) Hz, at which ISO 8041-1 Annex B
        tabulates its weighting factors. True: the nominal (preferred-number) label,
        e.g. 3.15 Hz for n = 5 (exact 3.1623 Hz).

    Returns
    -------
    numpy.ndarray
        Frequencies in Hz, same shape as ``band_numbers``.
    """
    n = np.asarray(band_numbers)
    if n.size and (not np.issubdtype(n.dtype, np.integer)):
        if not np.all(np.isfinite(n)) or np.any(n != np.round(n)):
            raise InputShapeError(f"band_numbers must be integers, got {band_numbers!r}")
        n = n.astype(int)
    if not nominal:
        return 10.0 ** (n / 10.0)
    dec, idx = np.divmod(n, 10)
    return np.asarray(_NOMINAL_MANTISSA)[idx] * 10.0 ** dec.astype(float)


# --------------------------------------------------------------------------------------
# Analog sections
# --------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=256)
def _sections(params, high_pass, low_pass):
    """Second-order sections ``(label, b, a, f_warp)`` in s, highest power first."""
    p = params
    out = []
    if high_pass and p.f1 > 0.0:
        w1 = _TWO_PI * p.f1
        out.append(("high_pass", (1.0, 0.0, 0.0), (1.0, w1 / p.q1, w1 * w1), p.f1))
    if low_pass and math.isfinite(p.f2):
        w2 = _TWO_PI * p.f2
        out.append(("low_pass", (0.0, 0.0, w2 * w2), (1.0, w2 / p.q2, w2 * w2), p.f2))
    if math.isfinite(p.f4):
        w4 = _TWO_PI * p.f4
        if math.isfinite(p.f3):
            w3 = _TWO_PI * p.f3
            b = (0.0, w4 * w4 / w3, w4 * w4)
        else:
            b = (0.0, 0.0, w4 * w4)
        out.append(("transition", b, (1.0, w4 / p.q4, w4 * w4), p.f4))
    if math.isfinite(p.f5):
        w5, w6 = _TWO_PI * p.f5, _TWO_PI * p.f6
        out.append(("step", (1.0, w5 / p.q5, w5 * w5), (1.0, w6 / p.q6, w6 * w6),
                    math.sqrt(p.f5 * p.f6)))
    return tuple(out)


def _check_bool(value, what):
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{what} must be True or False, got {value!r}")
    return bool(value)


def _resolve(name, high_pass, low_pass):
    params = weighting_parameters(name)
    return params, _check_bool(high_pass, "high_pass"), _check_bool(low_pass, "low_pass")


def _finite_array(x, what):
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise InputShapeError(f"{what} must be a real numeric array, got {type(x).__name__}"
                              ) from None
    if not np.all(np.isfinite(a)):
        raise InputShapeError(f"{what} must be finite; it has {np.count_nonzero(~np.isfinite(a))}"
                              " non-finite entries")
    return a


def _check_fs(fs):
    try:
        v = float(fs)
    except (TypeError, ValueError):
        raise ParameterError(f"sampling frequency fs must be a real number in Hz, got {fs!r}"
                             ) from None
    if not (0.0 < v < _INF):
        raise ParameterError(f"sampling frequency fs must be finite and > 0 Hz, got {fs!r}")
    return v


def weighting(name: str | WeightingParameters, f: ArrayLike, *, high_pass: bool = True,
              low_pass: bool = True) -> complex | np.ndarray:
    """Complex frequency response of a weighting, :math:`H(j 2 \\pi f)`.

    Parameters
    ----------
    name : str or WeightingParameters
        Weighting, one of :data:`WEIGHTING_NAMES` (e.g. ``'Wk'``).
    f : float or array_like
        Frequencies in Hz (finite).
    high_pass, low_pass : bool, keyword-only
        Include the band-limiting high pass / low pass (default True, as the
        standard defines the weighting).

    Returns
    -------
    complex or numpy.ndarray of complex
        Dimensionless response, same shape as ``f``; ``abs()`` is the weighting factor
        of ISO 8041-1 Annex B, ``np.angle()`` its phase.

    Raises
    ------
    ParameterError
        Unknown weighting name.
    InputShapeError
        Non-finite frequencies.
    """
    params, high_pass, low_pass = _resolve(name, high_pass, low_pass)
    fa = _finite_array(f, "frequency f")
    s = 1j * _TWO_PI * fa
    h = np.full(fa.shape, params.gain, dtype=complex)
    for _, b, a, _fw in _sections(params, high_pass, low_pass):
        h = h * (np.polyval(b, s) / np.polyval(a, s))
    return h[()] if h.ndim == 0 else h


def _polynomials(params, high_pass, low_pass):
    num, den = np.array([params.gain]), np.array([1.0])
    for _, b, a, _fw in _sections(params, high_pass, low_pass):
        num, den = np.polymul(num, b), np.polymul(den, a)
    num = np.trim_zeros(num, "f")
    return num, den


def weighting_tf(name: str | WeightingParameters, *, high_pass: bool = True, low_pass: bool = True,
                 inputs: str = "u", outputs: str = "y") -> control.TransferFunction:
    """The weighting as a python-control ``TransferFunction`` (continuous time, s in rad/s).

    Parameters
    ----------
    name : str or WeightingParameters
        Weighting, one of :data:`WEIGHTING_NAMES`.
    high_pass, low_pass : bool, keyword-only
        Include the band-limiting sections.
    inputs, outputs : str, keyword-only
        Signal names (python-control reserves ``.``; use ``_``).

    Returns
    -------
    control.TransferFunction
        Dimensionless SISO transfer function named after the weighting.
    """
    import control

    params, high_pass, low_pass = _resolve(name, high_pass, low_pass)
    num, den = _polynomials(params, high_pass, low_pass)
    return control.tf(num, den, name=params.name, inputs=inputs, outputs=outputs)


# --------------------------------------------------------------------------------------
# State space
# --------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class WeightingStateSpace:
    """State-space realization ``xdot = A x + B u``, ``y = C x + D u`` of a weighting.

    The realization is a cascade of the standard's second-order sections (high pass,
    low pass, transition, step), each in a scaled form whose two states are of the
    order of the section's input (``x1 = w0^2 z``, ``x2 = w0 dz/dt`` for
    ``z'' + a1 z' + w0^2 z = input``), which keeps an optimal-control problem
    well scaled. ``u`` and ``y`` carry the units of the weighted quantity (m/s^2 or
    rad/s^2); time is in seconds.

    Attributes
    ----------
    name : str
        Weighting name.
    A, B, C, D : numpy.ndarray
        Matrices of shape (n, n), (n, 1), (1, n), (1, 1); A in 1/s.
    state_names : tuple of str
        ``'<section>_x1'``, ``'<section>_x2'`` per section.
    """

    name: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple = field(default=())

    @property
    def nx(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    def frequency_response(self, f: ArrayLike) -> complex | np.ndarray:
        """Complex response ``C (j 2 pi f I - A)^-1 B + D`` at frequencies ``f`` in Hz."""
        fa = _finite_array(f, "frequency f")
        flat = fa.reshape(-1)
        out = np.empty(flat.shape, dtype=complex)
        eye = np.eye(self.nx)
        for i, fi in enumerate(flat):
            out[i] = (self.C @ np.linalg.solve(1j * _TWO_PI * fi * eye - self.A, self.B)
                      + self.D)[0, 0]
        out = out.reshape(fa.shape)
        return out[()] if out.ndim == 0 else out

    def casadi_function(self, *, function_name: str | None = None) -> ca.Function:
        """Build ``ca.Function(name, [x, u], [xdot, y], ['x', 'u'], ['xdot', 'y'])``.

        Parameters
        ----------
        function_name : str, optional, keyword-only
            Name of the CasADi function (default: the weighting name).

        Returns
        -------
        casadi.Function
            Inputs ``x`` (nx x 1 states), ``u`` (scalar unweighted acceleration);
            outputs ``xdot`` (nx x 1, per second) and ``y`` (scalar weighted
            acceleration, same unit as ``u``).
        """
        fname = self.name if function_name is None else function_name
        if not isinstance(fname, str) or not fname:
            raise ParameterError(f"function_name must be a non-empty str, got {fname!r}")
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u")
        xdot = ca.mtimes(ca.DM(self.A), x) + ca.DM(self.B) * u
        y = ca.mtimes(ca.DM(self.C), x) + float(self.D[0, 0]) * u
        return ca.Function(fname, [x, u], [xdot, y], ["x", "u"], ["xdot", "y"])

    def to_control(self, *, inputs: str = "u", outputs: str = "y") -> control.StateSpace:
        """The realization as a ``control.StateSpace`` with named signals and states."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, name=self.name, inputs=inputs,
                          outputs=outputs, states=[f"{self.name}_{s}" for s in self.state_names])


def _section_ss(b, a):
    a1, a0 = a[1], a[2]
    w0 = math.sqrt(a0)
    b2, b1, b0 = b
    A = np.array([[0.0, w0], [-w0, -a1]])
    B = np.array([[0.0], [w0]])
    C = np.array([[(b0 - b2 * a0) / a0, (b1 - b2 * a1) / w0]])
    D = np.array([[b2]])
    return A, B, C, D


def weighting_state_space(name: str | WeightingParameters, *, high_pass: bool = True,
                          low_pass: bool = True) -> WeightingStateSpace:
    """Scaled state-space realization of a weighting (see :class:`WeightingStateSpace`).

    Parameters
    ----------
    name : str or WeightingParameters
        Weighting, one of :data:`WEIGHTING_NAMES`.
    high_pass, low_pass : bool, keyword-only
        Include the band-limiting sections. For an optimal-control problem on a
        coarse time grid, ``low_pass=False`` removes the stiff 100 Hz poles
        (628 rad/s) at the price of the band limitation above ~50 Hz.

    Returns
    -------
    WeightingStateSpace
    """
    params, high_pass, low_pass = _resolve(name, high_pass, low_pass)
    A = np.zeros((0, 0))
    B = np.zeros((0, 1))
    C = np.zeros((1, 0))
    D = np.array([[1.0]])
    names = []
    for label, b, a, _fw in _sections(params, high_pass, low_pass):
        Ak, Bk, Ck, Dk = _section_ss(b, a)
        n = A.shape[0]
        A = np.block([[A, np.zeros((n, 2))], [Bk @ C, Ak]])
        B = np.vstack([B, Bk @ D])
        C = np.hstack([Dk @ C, Ck])
        D = Dk @ D
        names += [f"{label}_x1", f"{label}_x2"]
    return WeightingStateSpace(params.name, A, B, C * params.gain, D * params.gain,
                               tuple(names))


def weighting_ss(name: str | WeightingParameters, *, high_pass: bool = True, low_pass: bool = True,
                 inputs: str = "u", outputs: str = "y") -> control.StateSpace:
    """The weighting as a python-control ``StateSpace`` (the scaled cascade realization).

    Parameters
    ----------
    name : str or WeightingParameters
        Weighting, one of :data:`WEIGHTING_NAMES`.
    high_pass, low_pass : bool, keyword-only
        Include the band-limiting sections.
    inputs, outputs : str, keyword-only
        Signal names.

    Returns
    -------
    control.StateSpace
    """
    return weighting_state_space(name, high_pass=high_pass, low_pass=low_pass).to_control(
        inputs=inputs, outputs=outputs)


def casadi_weighting_filter(name: str | WeightingParameters, *, high_pass: bool = True,
                            low_pass: bool = True,
                            function_name: str | None = None) -> ca.Function:
    """CasADi state-space filter of a weighting, to append to an optimal-control model.

    Returns ``ca.Function(name, [x, u], [xdot, y], ['x', 'u'], ['xdot', 'y'])`` of the
    realization of :func:`weighting_state_space`: augment the model state with ``x``
    (initial value 0 = filter at rest), drive ``u`` with the model's acceleration
    (m/s^2) and use ``y`` (weighted acceleration, m/s^2) in the cost, e.g. the
    integral of ``y**2`` is ``T * a_w,rms**2``.

    Parameters
    ----------
    name : str or WeightingParameters
        Weighting, one of :data:`WEIGHTING_NAMES`.
    high_pass, low_pass : bool, keyword-only
        Include the band-limiting sections (see :func:`weighting_state_space`).
    function_name : str, optional, keyword-only
        Name of the function (default: the weighting name).

    Returns
    -------
    casadi.Function
    """
    return weighting_state_space(name, high_pass=high_pass, low_pass=low_pass
                                 ).casadi_function(function_name=function_name)


# --------------------------------------------------------------------------------------
# Digital filtering
# --------------------------------------------------------------------------------------
def _sos(params, fs, prewarp, high_pass, low_pass):
    """Fresh (writable) copy of the cached second-order sections."""
    return _sos_cached(params, fs, prewarp, high_pass, low_pass).copy()


@functools.lru_cache(maxsize=256)
def _sos_cached(params, fs, prewarp, high_pass, low_pass):
    rows = []
    for i, (_label, b, a, fw) in enumerate(_sections(params, high_pass, low_pass)):
        if prewarp and fw < 0.5 * fs:
            fs_eff = math.pi * fw / math.tan(math.pi * fw / fs)
        else:
            fs_eff = fs
        bz, az = _scipy_signal().bilinear(np.asarray(b, float), np.asarray(a, float), fs=fs_eff)
        bz = np.concatenate([np.zeros(3 - bz.size), bz]) if bz.size < 3 else bz
        if i == 0:
            bz = bz * params.gain
        rows.append(np.concatenate([bz, az]))
    if not rows:
        rows.append(np.array([params.gain, 0.0, 0.0, 1.0, 0.0, 0.0]))
    return np.array(rows)


def weighting_sos(name: str | WeightingParameters, fs: float, *, prewarp: bool = True,
                  high_pass: bool = True, low_pass: bool = True) -> np.ndarray:
    """Digital second-order sections of a weighting (bilinear transform).

    Each analog section is mapped with the bilinear transform, prewarped at its own
    characteristic frequency (f1, f2, f4 and sqrt(f5 f6)) when that lies below fs/2.
    The digital response equals the analog one at those frequencies and
    increasingly deviates towards fs/2 (frequency warping); see
    :func:`weight_signal` for an accurate method.

    Parameters
    ----------
    name : str or WeightingParameters
        Weighting, one of :data:`WEIGHTING_NAMES`.
    fs : float
        Sampling frequency in Hz.
    prewarp : bool, keyword-only
        Prewarp each section (default True).
    high_pass, low_pass : bool, keyword-only
        Include the band-limiting sections.

    Returns
    -------
    numpy.ndarray
        Array of shape (n_sections, 6) for ``scipy.signal.sosfilt``.
    """
    params, high_pass, low_pass = _resolve(name, high_pass, low_pass)
    return _sos(params, _check_fs(fs), _check_bool(prewarp, "prewarp"), high_pass, low_pass)


_FIR_TAPS_PER_FACTOR = 48
_FIR_KAISER_BETA = 9.0
_FIR_CUTOFF = 0.75  # fraction of the original Nyquist frequency


@functools.lru_cache(maxsize=64)
def _interpolation_fir(factor):
    h = _scipy_signal().firwin(_FIR_TAPS_PER_FACTOR * factor + 1, _FIR_CUTOFF / factor,
                    window=("kaiser", _FIR_KAISER_BETA))
    return h


_OVERSAMPLING_CANDIDATES = (1, 2, 4, 8, 16, 32, 64)
_ACCURACY_TOL = 2e-3
_ACCURACY_FLOOR = 1e-2


def _lowest_frequency(params, high_pass, low_pass):
    fr = [fw for _, _, _, fw in _sections(params, high_pass, low_pass)]
    fr += [params.f5, params.f3] if math.isfinite(params.f5) else []
    fr = [v for v in fr if math.isfinite(v) and v > 0.0]
    return min(fr) if fr else 1.0


def _chain_error(params, fs, factor, high_pass, low_pass, grid, w_ref, scale):
    fsi = factor * fs
    sos = _sos(params, fsi, True, high_pass, low_pass)
    _, hd = _scipy_signal().sosfreqz(sos, worN=grid, fs=fsi)
    if factor > 1:
        h = _interpolation_fir(factor)
        _, hf = _scipy_signal().freqz(h, worN=grid, fs=fsi)
        hd = hd * hf * np.exp(1j * _TWO_PI * grid * ((h.size - 1) // 2) / fsi)
    return float(np.max(np.abs(hd - w_ref) / scale))


@functools.lru_cache(maxsize=256)
def _oversampling(params, fs, high_pass, low_pass):
    f_hi = 0.25 * fs
    f_lo = min(0.25 * _lowest_frequency(params, high_pass, low_pass), 0.01 * f_hi)
    grid = np.geomspace(f_lo, f_hi, 400)
    wide = np.geomspace(1e-3 * f_lo, max(1e3 * f_lo, 100.0 * f_hi), 2000)
    wmax = float(np.max(np.abs(weighting(params, wide, high_pass=high_pass,
                                         low_pass=low_pass))))
    w_ref = weighting(params, grid, high_pass=high_pass, low_pass=low_pass)
    scale = np.maximum(np.abs(w_ref), _ACCURACY_FLOOR * wmax)
    err = _INF
    for factor in _OVERSAMPLING_CANDIDATES:
        err = _chain_error(params, fs, factor, high_pass, low_pass, grid, w_ref, scale)
        if err <= _ACCURACY_TOL:
            return factor, err
    return _OVERSAMPLING_CANDIDATES[-1], err


def oversampling_factor(name: str | WeightingParameters, fs: float, *, high_pass: bool = True,
                        low_pass: bool = True) -> tuple[int, float]:
    """Oversampling factor :func:`weight_signal` uses, and the accuracy it achieves.

    The factor is the smallest of 1, 2, 4, ..., 64 for which the digital chain
    (interpolation filter and prewarped bilinear sections at ``factor * fs``)
    matches the analog weighting for all frequencies up to fs/4 with an error of at
    most 0.2 % of ``max(|W(f)|, 0.01 * max_f |W|)``. If even 64 does not reach it, 64
    is used and a ``RuntimeWarning`` is issued by :func:`weight_signal`.

    Parameters
    ----------
    name : str or WeightingParameters
        Weighting, one of :data:`WEIGHTING_NAMES`.
    fs : float
        Sampling frequency of the signal in Hz.
    high_pass, low_pass : bool, keyword-only
        Include the band-limiting sections.

    Returns
    -------
    factor : int
        Oversampling factor.
    error : float
        Achieved maximum error (relative, in the sense above) up to fs/4.
    """
    params, high_pass, low_pass = _resolve(name, high_pass, low_pass)
    return _oversampling(params, _check_fs(fs), high_pass, low_pass)


_FILTER_METHODS = ("oversampled", "bilinear")


def weight_signal(a: ArrayLike, fs: float, name: str | WeightingParameters, *,
                  method: str = "oversampled", axis: int = -1, high_pass: bool = True,
                  low_pass: bool = True) -> np.ndarray:
    """Frequency-weight a sampled signal with an ISO 2631-1 / ISO 8041-1 weighting.

    The filter starts at rest (zero initial state) at the first sample, as a
    weighting network switched on at t = 0. Two implementations:
    ``'oversampled'`` (default)
        The signal is interpolated by an integer factor M
        (``scipy.signal.resample_poly`` with a Kaiser-window FIR, beta = 9,
        48 M + 1 taps, cut-off 0.75 * fs/2, zero phase), filtered by the prewarped
        bilinear sections at ``M * fs`` and decimated back to the original samples.
        M is chosen per weighting and fs by :func:`oversampling_factor` so that the
        realized response matches the analog weighting within 0.2 % of ``|W(f)|``
        (or 0.002 % of the weighting's maximum where ``|W(f)|`` < 1 % of it) for all
        0 < f <= fs/4. Components above ~0.3 fs are attenuated by the interpolation
        filter. The interpolation is non-causal over 24 samples (offline analysis).
    ``'bilinear'``
        Causal, prewarped bilinear sections at ``fs`` only
        (:func:`weighting_sos`); accurate only well below fs/2: for the whole-body
        weightings the error between 0.1 and 100 Hz is up to about 5 % at
        fs = 800 Hz, 1.3 % at 1600 Hz and 0.3 % at 3200 Hz.

    Parameters
    ----------
    a : array_like
        Signal, e.g. acceleration in m/s^2 (or rad/s^2), sampled along ``axis``.
    fs : float
        Sampling frequency in Hz.
    name : str or WeightingParameters
        Weighting, one of :data:`WEIGHTING_NAMES` (e.g. ``'Wk'``).
    method : {'oversampled', 'bilinear'}, keyword-only
        Filter implementation (see above).
    axis : int, keyword-only
        Time axis of ``a``.
    high_pass, low_pass : bool, keyword-only
        Include the band-limiting sections.

    Returns
    -------
    numpy.ndarray
        Weighted signal, same shape and unit as ``a``.
    """
    params, high_pass, low_pass = _resolve(name, high_pass, low_pass)
    fs = _check_fs(fs)
    x = _finite_array(a, "signal a")
    if x.ndim == 0 or x.shape[axis] < 2:
        raise InputShapeError(f"signal a must have >= 2 samples along axis {axis}, got shape "
                              f"{x.shape}")
    if method not in _FILTER_METHODS:
        raise ParameterError(f"unknown filter method {method!r}; valid: "
                             f"{', '.join(_FILTER_METHODS)}")
    if method == "bilinear":
        return _scipy_signal().sosfilt(_sos(params, fs, True, high_pass, low_pass), x, axis=axis)
    factor, err = _oversampling(params, fs, high_pass, low_pass)
    if err > _ACCURACY_TOL:
        warnings.warn(f"weighting {params.name} at fs = {fs:g} Hz: the oversampled filter "
                      f"reaches only {err:.2%} accuracy up to fs/4 (target "
                      f"{_ACCURACY_TOL:.1%})", RuntimeWarning, stacklevel=2)
    sos = _sos(params, factor * fs, True, high_pass, low_pass)
    if factor == 1:
        return _scipy_signal().sosfilt(sos, x, axis=axis)
    up = _scipy_signal().resample_poly(x, factor, 1, axis=axis,
                                      window=_interpolation_fir(factor).copy())
    y = _scipy_signal().sosfilt(sos, up, axis=axis)
    idx = [slice(None)] * y.ndim
    idx[axis] = slice(None, None, factor)
    return np.ascontiguousarray(y[tuple(idx)])


# --------------------------------------------------------------------------------------
# Metrics (ISO 2631-1 clause 6)
# --------------------------------------------------------------------------------------
def _signal(a_w, what="weighted signal a_w"):
    x = _finite_array(a_w, what)
    if x.ndim == 0 or x.shape[-1] < 1:
        raise InputShapeError(f"{what} must have at least one sample along its last axis, "
                              f"got shape {x.shape}")
    return x


def _scalar(v):
    return float(v) if np.ndim(v) == 0 else v


def rms(a_w: ArrayLike) -> float | np.ndarray:
    """Weighted r.m.s. value, ISO 2631-1 Eq. (1): ``sqrt(1/T int a_w^2 dt)``.

    Parameters
    ----------
    a_w : array_like
        Frequency-weighted signal (m/s^2 or rad/s^2), uniformly sampled along the
        last axis.

    Returns
    -------
    float or numpy.ndarray
        r.m.s. value in the unit of ``a_w``.
    """
    x = _signal(a_w)
    return _scalar(np.sqrt(np.mean(x * x, axis=-1)))


_RUNNING_METHODS = ("linear", "exponential")


def _check_tau(integration_time):
    try:
        v = float(integration_time)
    except (TypeError, ValueError):
        raise ParameterError(f"integration_time must be a real number in s, got "
                             f"{integration_time!r}") from None
    if not (0.0 < v < _INF):
        raise ParameterError(f"integration_time must be finite and > 0 s, got "
                             f"{integration_time!r}")
    return v


def running_rms(a_w: ArrayLike, fs: float, *, integration_time: float = 1.0,
                method: str = "linear") -> np.ndarray:
    """Running r.m.s. value, ISO 2631-1 6.3.1.

    ``'linear'`` (Eq. (4)): ``a_w(t0) = sqrt(1/tau int_{t0-tau}^{t0} a_w^2 dt)``,
    evaluated at every sample with the window ``N = round(tau fs)`` samples
    (``tau_eff = N / fs``) and the signal taken as zero before the first sample.
    ``'exponential'`` (Eq. (5), ISO 8041-1 Annex D):
    ``a_w(t0) = sqrt(1/tau int_{-inf}^{t0} a_w^2 exp((t - t0)/tau) dt)``, discretized
    exactly for a piecewise-constant ``a_w^2``.

    Parameters
    ----------
    a_w : array_like
        Frequency-weighted signal (m/s^2), sampled along the last axis.
    fs : float
        Sampling frequency in Hz.
    integration_time : float, keyword-only
        tau in s (1 s, "slow", recommended by ISO 2631-1 for the MTVV).
    method : {'linear', 'exponential'}, keyword-only
        Averaging.

    Returns
    -------
    numpy.ndarray
        Running r.m.s. at every sample, same shape and unit as ``a_w``.
    """
    x = _signal(a_w)
    fs = _check_fs(fs)
    tau = _check_tau(integration_time)
    if method not in _RUNNING_METHODS:
        raise ParameterError(f"unknown running r.m.s. method {method!r}; valid: "
                             f"{', '.join(_RUNNING_METHODS)}")
    sq = x * x
    if method == "linear":
        n = max(1, int(round(tau * fs)))
        c = np.cumsum(sq, axis=-1)
        lagged = np.zeros_like(c)
        if c.shape[-1] > n:
            lagged[..., n:] = c[..., :-n]
        ms = (c - lagged) / n
    else:
        alpha = math.exp(-1.0 / (tau * fs))
        ms = _scipy_signal().lfilter([1.0 - alpha], [1.0, -alpha], sq, axis=-1)
    return np.sqrt(np.maximum(ms, 0.0))


def mtvv(a_w: ArrayLike, fs: float, *, integration_time: float = 1.0,
         method: str = "linear") -> float | np.ndarray:
    """Maximum transient vibration value, ISO 2631-1 Eq. (6): max of :func:`running_rms`.

    Parameters
    ----------
    a_w : array_like
        Frequency-weighted signal (m/s^2), sampled along the last axis.
    fs : float
        Sampling frequency in Hz.
    integration_time : float, keyword-only
        tau in s (default 1 s per ISO 2631-1 6.3.1).
    method : {'linear', 'exponential'}, keyword-only
        Averaging of the running r.m.s. (default linear, Eq. (4)).

    Returns
    -------
    float or numpy.ndarray
        MTVV in the unit of ``a_w``.

    Raises
    ------
    InputShapeError
        The signal is shorter than the integration time (its running r.m.s. never
        averages over a full window, so the maximum would be a silent underestimate).
    """
    r = running_rms(a_w, fs, integration_time=integration_time, method=method)
    n = r.shape[-1]
    need = int(round(_check_tau(integration_time) * _check_fs(fs)))
    if n < need:
        raise InputShapeError(f"MTVV needs a signal at least as long as its integration "
                              f"time ({integration_time!r} s = {need} samples at "
                              f"{float(fs):g} Hz), got {n} samples ({n / float(fs):.4g} s)")
    return _scalar(np.max(r, axis=-1))


def vdv(a_w: ArrayLike, fs: float) -> float | np.ndarray:
    """Fourth-power vibration dose value, ISO 2631-1 Eq. (8): ``(int a_w^4 dt)^(1/4)``.

    Parameters
    ----------
    a_w : array_like
        Frequency-weighted acceleration (m/s^2), sampled along the last axis.
    fs : float
        Sampling frequency in Hz.

    Returns
    -------
    float or numpy.ndarray
        VDV in m/s^1.75 (for ``a_w`` in m/s^2).
    """
    x = _signal(a_w)
    fs = _check_fs(fs)
    return _scalar((np.sum(x ** 4, axis=-1) / fs) ** 0.25)


def crest_factor(a_w: ArrayLike) -> float | np.ndarray:
    """Crest factor, ISO 2631-1 6.2.1: max ``|a_w|`` divided by the r.m.s. value.

    Parameters
    ----------
    a_w : array_like
        Frequency-weighted signal, sampled along the last axis.

    Returns
    -------
    float or numpy.ndarray
        Dimensionless crest factor.

    Raises
    ------
    InputShapeError
        A signal that is zero throughout (its r.m.s. value is 0: no crest factor).
    """
    x = _signal(a_w)
    r = np.sqrt(np.mean(x * x, axis=-1))
    if np.any(r == 0):
        n = int(np.count_nonzero(r == 0))
        raise InputShapeError("the crest factor is undefined for a signal that is zero "
                              "throughout (r.m.s. value 0)" + (
                                  f": {n} of {r.size} signals" if np.ndim(r) else ""))
    peak = np.max(np.abs(x), axis=-1)
    return _scalar(peak / r)


# --------------------------------------------------------------------------------------
# Multiplying factors, total value, comfort reactions
# --------------------------------------------------------------------------------------
#: ISO 2631-1:1997 multiplying factors ``(purpose, position, axis) -> (weighting, k)``.
#: Comfort (8.2.2, 8.2.3): seat surface translational x, y: Wd, k = 1; z: Wk, k = 1;
#: seat surface rotational rx (roll), ry (pitch), rz (yaw): We, k = 0.63, 0.4,
#: 0.2 m/rad; backrest x: Wc, k = 0.8; y: Wd, 0.5; z: Wd, 0.4; feet x, y: Wk, 0.25;
#: z: Wk, 0.4. Health (7.2.3, seat surface): x, y: Wd, k = 1.4; z: Wk, k = 1.
#: Motion sickness (9.2.2): z: Wf, k = 1. (Axes of ISO 2631-1 Figure 1: x back-to-chest,
#: y right-to-left, z buttocks-to-head; the sign does not matter for these metrics.)
MULTIPLYING_FACTORS = {
    ("comfort", "seat", "x"): ("Wd", 1.0),
    ("comfort", "seat", "y"): ("Wd", 1.0),
    ("comfort", "seat", "z"): ("Wk", 1.0),
    ("comfort", "seat", "rx"): ("We", 0.63),
    ("comfort", "seat", "ry"): ("We", 0.4),
    ("comfort", "seat", "rz"): ("We", 0.2),
    ("comfort", "backrest", "x"): ("Wc", 0.8),
    ("comfort", "backrest", "y"): ("Wd", 0.5),
    ("comfort", "backrest", "z"): ("Wd", 0.4),
    ("comfort", "feet", "x"): ("Wk", 0.25),
    ("comfort", "feet", "y"): ("Wk", 0.25),
    ("comfort", "feet", "z"): ("Wk", 0.4),
    ("health", "seat", "x"): ("Wd", 1.4),
    ("health", "seat", "y"): ("Wd", 1.4),
    ("health", "seat", "z"): ("Wk", 1.0),
    ("motion_sickness", "seat", "z"): ("Wf", 1.0),
}


def multiplying_factor(position: str, axis: str, *,
                       purpose: str = "comfort") -> tuple[str, float]:
    """Weighting and multiplying factor of ISO 2631-1 for a position and axis.

    Parameters
    ----------
    position : {'seat', 'backrest', 'feet'}
        Measuring position (seat = seat surface under the ischial tuberosities).
    axis : {'x', 'y', 'z', 'rx', 'ry', 'rz'}
        Basicentric axis (r* = rotation about it).
    purpose : {'comfort', 'health', 'motion_sickness'}, keyword-only
        Evaluation (default comfort).

    Returns
    -------
    weighting : str
        Frequency weighting name.
    k : float
        Multiplying factor (dimensionless; m/rad for rotations).

    Raises
    ------
    ParameterError
        If ISO 2631-1 defines no factor for the combination; lists the valid ones.
    """
    key = (purpose, position, axis)
    if key not in MULTIPLYING_FACTORS:
        valid = ", ".join("/".join(k) for k in MULTIPLYING_FACTORS)
        raise ParameterError(f"no ISO 2631-1 multiplying factor for purpose={purpose!r}, "
                             f"position={position!r}, axis={axis!r}; valid combinations: {valid}")
    return MULTIPLYING_FACTORS[key]


def vibration_total_value(values: ArrayLike, factors: ArrayLike | None = None) -> float:
    """Vibration total value, ISO 2631-1 Eq. (9): ``sqrt(sum (k_i a_wi)^2)``.

    Parameters
    ----------
    values : array_like
        Weighted r.m.s. values a_wi of the axes (m/s^2; rotations in rad/s^2).
    factors : array_like, optional
        Multiplying factors k_i (default 1), same length as ``values``.

    Returns
    -------
    float
        Total value in m/s^2.
    """
    v = _finite_array(values, "values").reshape(-1)
    k = np.ones_like(v) if factors is None else _finite_array(factors, "factors").reshape(-1)
    if k.shape != v.shape:
        raise InputShapeError(f"factors must have the length of values ({v.size}), got "
                              f"{k.size}")
    return float(np.sqrt(np.sum((k * v) ** 2)))


#: ISO 2631-1:1997 Annex C.2.3 likely reactions to the overall vibration total value
#: (m/s^2), as ``(lower, upper, label)``; the bands overlap.
COMFORT_REACTIONS = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, _INF, "extremely uncomfortable"),
)


def comfort_reaction(a_v: float) -> tuple[str, ...]:
    """Likely comfort reactions of ISO 2631-1 Annex C for a vibration total value.

    The Annex C bands overlap; every band with ``lower <= a_v < upper`` is returned
    (half-open bands, so 0.315 m/s^2 is "a little uncomfortable" and 2.5 m/s^2 only
    "extremely uncomfortable"), mildest first.

    Parameters
    ----------
    a_v : float
        Overall vibration total value (or weighted r.m.s.) in m/s^2, >= 0.

    Returns
    -------
    tuple of str
        One or two labels.
    """
    try:
        v = float(a_v)
    except (TypeError, ValueError):
        raise ParameterError(f"a_v must be a real number in m/s^2, got {a_v!r}") from None
    if not (0.0 <= v < _INF):
        raise ParameterError(f"a_v must be finite and >= 0 m/s^2, got {a_v!r}")
    return tuple(label for lo, hi, label in COMFORT_REACTIONS if lo <= v < hi)


# --------------------------------------------------------------------------------------
# Passenger comfort
# --------------------------------------------------------------------------------------
_ISO_POSITIONS = ("seat", "backrest", "feet")
_BODY_SEGMENTS = ("pelvis", "L5", "L4", "L3", "L2", "L1", "thorax", "head")
_ACC_RE = re.compile(r"^(?P<loc>.+)_acc_(?P<axis>[xyz])$")
_ROT_RE = re.compile(r"^(?P<loc>.+)_alpha(?:_(?P<axis>[xyz]))?$")


def default_comfort_channels(names: Iterable[str], *, body_segments: bool = False
                             ) -> dict[str, tuple[str, float]]:
    """Comfort weightings and factors for signal names of the passenger model.

    Names ``<position>_acc_<x|y|z>`` (m/s^2) at the ISO 2631-1 positions ``seat``,
    ``backrest`` and ``feet`` get the factors of :data:`MULTIPLYING_FACTORS`
    (comfort); ``seat_alpha_<x|y|z>`` (rad/s^2) the rotational ones, and
    ``seat_alpha`` (the sagittal model's pitch) that of ``ry``. With
    ``body_segments=True``, translational accelerations of the body segments
    (pelvis ... head) get the seat-surface weightings Wk (z) / Wd (x, y) with k = 1,
    a common convention of biodynamic studies that ISO 2631-1 does not define;
    their total value is not an ISO quantity. Other names are skipped.

    Parameters
    ----------
    names : iterable of str
        Signal names.
    body_segments : bool, keyword-only
        Also map body-segment accelerations (default False).

    Returns
    -------
    dict
        ``name -> (weighting, k)``.
    """
    body_segments = _check_bool(body_segments, "body_segments")
    out = {}
    for nm in names:
        if not isinstance(nm, str):
            raise ParameterError(f"signal names must be str, got {nm!r}")
        m = _ACC_RE.match(nm)
        if m:
            loc, axis = m["loc"], m["axis"]
            if loc in _ISO_POSITIONS:
                out[nm] = MULTIPLYING_FACTORS[("comfort", loc, axis)]
            elif body_segments and loc in _BODY_SEGMENTS:
                out[nm] = ("Wk", 1.0) if axis == "z" else ("Wd", 1.0)
            continue
        m = _ROT_RE.match(nm)
        if m and m["loc"] == "seat":
            out[nm] = MULTIPLYING_FACTORS[("comfort", "seat", "r" + (m["axis"] or "y"))]
    return out


@dataclass(frozen=True)
class SignalComfort:
    """ISO 2631-1 metrics of one signal.

    Attributes
    ----------
    name : str
        Signal name.
    weighting : str
        Frequency weighting applied.
    factor : float
        Multiplying factor k (dimensionless; m/rad for rotations).
    rms : float
        k times the weighted r.m.s. value (m/s^2).
    vdv : float
        k times the VDV of the weighted signal (m/s^1.75).
    mtvv : float or None
        k times the MTVV (m/s^2); None when the evaluated signal is shorter than the
        integration time (no full running-r.m.s. window).
    crest_factor : float or None
        Crest factor of the weighted signal (dimensionless, unaffected by k); None when
        the weighted signal is zero throughout.
    duration : float
        Evaluated duration in s.
    """

    name: str
    weighting: str
    factor: float
    rms: float
    vdv: float
    mtvv: float | None
    crest_factor: float | None
    duration: float


@dataclass(frozen=True)
class ComfortReport:
    """Result of :func:`passenger_comfort`.

    Attributes
    ----------
    signals : dict
        ``name -> SignalComfort``.
    fs : float
        Sampling frequency in Hz.
    integration_time : float
        MTVV integration time in s.
    """

    signals: dict
    fs: float
    integration_time: float

    def _select(self, names):
        if names is None:
            names = list(self.signals)
        names = [names] if isinstance(names, str) else list(names)
        missing = [n for n in names if n not in self.signals]
        if missing:
            raise SignalError(f"signals {missing} are not in the report; available: "
                              f"{', '.join(self.signals)}")
        if not names:
            raise SignalError("no signals selected for the total value")
        return names

    def total_value(self, names: Iterable[str] | None = None, *, metric: str = "rms") -> float:
        """Vibration total value (ISO 2631-1 Eq. (9)) of the k-weighted values of ``names``.

        Parameters
        ----------
        names : iterable of str, optional
            Signals to combine (default all in the report; meaningful for the ISO
            positions seat/backrest/feet -- the overall total value of 8.2.3).
        metric : {'rms', 'vdv', 'mtvv'}, keyword-only
            Quantity to combine (for 'vdv' this is the root-sum-of-squares of the
            axis values, not the fourth-power sum).

        Returns
        -------
        float
            m/s^2 (m/s^1.75 for 'vdv').

        Raises
        ------
        InputShapeError
            ``metric='mtvv'`` and a signal shorter than the integration time.
        """
        if metric not in ("rms", "vdv", "mtvv"):
            raise ParameterError(f"unknown metric {metric!r}; valid: rms, vdv, mtvv")
        sel = self._select(names)
        vals = [getattr(self.signals[n], metric) for n in sel]
        if any(v is None for v in vals):
            short = [n for n, v in zip(sel, vals) if v is None]
            raise InputShapeError(f"no {metric} for signal(s) {', '.join(short)}: shorter than "
                                  f"the integration time ({self.integration_time:g} s)")
        return vibration_total_value(vals)

    def comfort_reaction(self, names: Iterable[str] | None = None) -> tuple[str, ...]:
        """Annex C comfort reactions of :meth:`total_value` (r.m.s.) of ``names``."""
        return comfort_reaction(self.total_value(names))


def _extract(result, fs):
    """Signals ``name -> 1-D array`` and fs from a mapping or an xarray Dataset."""
    if hasattr(result, "data_vars") and hasattr(result, "coords"):
        arrays = {str(n): np.asarray(result[n].values) for n in result.data_vars}
        time = np.asarray(result.coords["time"].values) if "time" in result.coords else None
    elif isinstance(result, Mapping):
        arrays = {k: v for k, v in result.items() if k != "time"}
        time = np.asarray(result["time"]) if "time" in result else None
    else:
        raise ParameterError(f"result must be a mapping name -> array or an xarray.Dataset, "
                             f"got {type(result).__name__}")
    if fs is None:
        if time is None:
            raise ParameterError("fs is None and result has no 'time'; pass fs in Hz")
        t = _finite_array(time, "time")
        if t.ndim != 1 or t.size < 2:
            raise InputShapeError(f"time must be 1-D with >= 2 samples, got shape {t.shape}")
        dt = np.diff(t)
        if np.any(dt <= 0) or np.ptp(dt) > 1e-6 * np.mean(dt):
            raise InputShapeError("time must be uniformly increasing to infer fs (resample the"
                                  f" result first); dt ranges from {dt.min()!r} to {dt.max()!r}")
        fs = 1.0 / float(np.mean(dt))
    return arrays, _check_fs(fs)


def passenger_comfort(result: Mapping[str, ArrayLike] | xarray.Dataset, fs: float | None = None,
                      channels: Mapping[str, tuple[str, float]] | None = None, *,
                      integration_time: float = 1.0, settle_time: float = 0.0,
                      method: str = "oversampled") -> ComfortReport:
    """ISO 2631-1 weighted r.m.s., VDV, MTVV and crest factor of named passenger signals.

    Parameters
    ----------
    result : mapping or xarray.Dataset
        Named, uniformly sampled signals ``name -> 1-D array`` (accelerations in m/s^2,
        angular accelerations in rad/s^2), e.g. ``{'seat_acc_z': ..., 'head_acc_x': ...}``.
        A ``'time'`` entry (s) or coordinate is used to infer ``fs`` when ``fs`` is None.
    fs : float, optional
        Sampling frequency in Hz.
    channels : mapping, optional
        ``name -> (weighting, k)``, e.g. ``{'seat_acc_z': ('Wk', 1.0),
        'backrest_acc_x': ('Wc', 0.8)}``. Default :func:`default_comfort_channels` of
        the names in ``result`` (ISO positions only).
    integration_time : float, keyword-only
        MTVV integration time in s (default 1 s, linear integration).
    settle_time : float, keyword-only
        Initial time in s excluded from the metrics after filtering (filter start-up
        transient), default 0.
    method : {'oversampled', 'bilinear'}, keyword-only
        Filter implementation of :func:`weight_signal`.

    Returns
    -------
    ComfortReport
        Per-signal :class:`SignalComfort`; ``report.total_value()`` gives the vibration
        total value and ``report.comfort_reaction()`` the Annex C labels.

    Raises
    ------
    SignalError
        A channel is not in ``result`` (the message lists the available names).
    ParameterError, InputShapeError
        Invalid weighting, factor, fs, times or signal arrays.
    """
    arrays, fs = _extract(result, fs)
    tau = _check_tau(integration_time)
    try:
        settle = float(settle_time)
    except (TypeError, ValueError):
        raise ParameterError(f"settle_time must be a real number in s, got {settle_time!r}"
                             ) from None
    if not (0.0 <= settle < _INF):
        raise ParameterError(f"settle_time must be finite and >= 0 s, got {settle_time!r}")
    if channels is None:
        channels = default_comfort_channels(arrays)
        if not channels:
            raise SignalError("no signal of result has an ISO 2631-1 position name "
                              "(<seat|backrest|feet>_acc_<x|y|z>); pass channels explicitly. "
                              f"Available: {', '.join(arrays)}")
    elif not isinstance(channels, Mapping):
        raise ParameterError(f"channels must be a mapping name -> (weighting, k), got "
                             f"{type(channels).__name__}")
    out = {}
    for nm, spec in channels.items():
        if nm not in arrays:
            raise SignalError(f"channel {nm!r} is not in result; available: "
                              f"{', '.join(arrays)}")
        if not (isinstance(spec, (tuple, list)) and len(spec) == 2):
            raise ParameterError(f"channel {nm!r}: spec must be (weighting, k), got {spec!r}")
        wname, k = spec
        params = weighting_parameters(wname)
        try:
            k = float(k)
        except (TypeError, ValueError):
            raise ParameterError(f"channel {nm!r}: multiplying factor must be a number, got "
                                 f"{spec[1]!r}") from None
        if not (0.0 < k < _INF):
            raise ParameterError(f"channel {nm!r}: multiplying factor must be finite and > 0, "
                                 f"got {spec[1]!r}")
        x = _finite_array(arrays[nm], f"signal {nm!r}")
        if x.ndim != 1:
            raise InputShapeError(f"signal {nm!r} must be 1-D, got shape {x.shape}")
        aw = weight_signal(x, fs, params, method=method)
        i0 = int(round(settle * fs))
        if i0 >= aw.size - 1:
            raise ParameterError(f"settle_time={settle!r} s leaves fewer than 2 samples of "
                                 f"signal {nm!r} ({aw.size / fs:.6g} s long)")
        aw = aw[i0:]
        r = rms(aw)
        full = aw.size >= int(round(tau * fs))
        out[nm] = SignalComfort(name=nm, weighting=params.name, factor=k, rms=k * r,
                                vdv=k * vdv(aw, fs),
                                mtvv=k * mtvv(aw, fs, integration_time=tau) if full else None,
                                crest_factor=crest_factor(aw) if r > 0 else None,
                                duration=aw.size / fs)
    return ComfortReport(signals=out, fs=fs, integration_time=tau)
