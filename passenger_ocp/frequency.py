"""Frequency responses and transmissibilities of the linearized passenger model.

* :func:`frequency_response` evaluates ``G(j w) = C (j w I - A)^-1 B + D`` of any
  :class:`control.StateSpace` (typically from :func:`passenger_ocp.linear.linearize`) on a
  frequency grid, for outputs and inputs selected by name. The default method reduces
  ``A`` once to complex Schur form ``A = Z T Z^H`` (unitary, backward stable) and then
  solves the triangular systems ``(j w I - T) X = Z^H B`` for every frequency and every
  input at once by one vectorized back substitution (``O(n^2)`` per frequency).
* :class:`FrequencyResponse` holds the result: complex response, magnitude, phase and a
  peak finder, signals taken by name.
* The paper's transmissibilities: :func:`joint_transmissibility` (relative displacement
  across a joint over base displacement, Eq. 41), :func:`vertical_transmissibility`
  (vertical centre-of-gravity velocity over heave velocity, Fig. 13 a-b) and
  :func:`seat_to_head_transmissibility` (head acceleration over seat-base heave
  acceleration, STHT, Fig. 13 c-d).
* :func:`eq40_error` is the frequency-averaged relative error of Eq. 40 against a reference
  curve (e.g. from a CSV file read by :func:`load_reference_csv`). The paper's reference
  data (Pranesh et al.) are not distributed with this package.
"""

from __future__ import annotations

import math
import os
from collections.abc import Collection, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from .errors import InputShapeError, SignalError
from .names import BODIES, DIRECTIONS, JOINTS

if TYPE_CHECKING:
    import control

    from .model import Equilibrium, PassengerModel

__all__ = [
    "FrequencyResponse",
    "Peak",
    "frequency_response",
    "log_frequencies",
    "joint_transmissibility",
    "vertical_transmissibility",
    "seat_to_head_transmissibility",
    "eq40_error",
    "load_reference_csv",
    "nonlinear_sine_response",
    "PAPER_BAND",
    "PAPER_EQ40_BAND",
]

#: Frequency range of the paper's frequency responses (Hz).
PAPER_BAND = (0.1, 20.0)
#: Integration band of the paper's Eq. 40 error (Hz).
PAPER_EQ40_BAND = (0.5, 20.0)

_METHODS = ("schur", "lu", "eig")


class Peak(NamedTuple):
    """A resonance peak of one frequency-response magnitude.

    Attributes
    ----------
    frequency : float
        Peak frequency (Hz), refined by a parabola through the three grid points around
        the largest sample in (log f, magnitude).
    magnitude : float
        Magnitude at the refined peak (units of output over input).
    index : int
        Index of the largest grid sample.
    """

    frequency: float
    magnitude: float
    index: int


def log_frequencies(f_min: float = PAPER_BAND[0], f_max: float = PAPER_BAND[1],
                    n: int = 400) -> np.ndarray:
    """Logarithmically spaced frequencies.

    Parameters
    ----------
    f_min, f_max : float, optional
        First and last frequency (Hz), default the paper's 0.1 and 20 Hz.
    n : int, optional
        Number of points (default 400).

    Returns
    -------
    numpy.ndarray
        ``n`` frequencies (Hz).
    """
    if not (f_min > 0 and f_max > f_min and math.isfinite(f_max)):
        raise InputShapeError(f"need 0 < f_min < f_max finite, got {f_min!r}, {f_max!r}")
    if not (isinstance(n, (int, np.integer)) and n >= 2):
        raise InputShapeError(f"n must be an integer >= 2, got {n!r}")
    return np.logspace(math.log10(f_min), math.log10(f_max), int(n))


def _check_freq(freq):
    f = np.asarray(freq, dtype=float)
    if f.ndim == 0:
        f = f[None]
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise InputShapeError("freq must be a non-empty 1-D array of positive finite "
                              f"frequencies in Hz, got shape {np.shape(freq)}")
    return f


def _select(names, wanted, what):
    names = list(names)
    if wanted is None:
        return list(range(len(names)))
    if isinstance(wanted, str):
        wanted = [wanted]
    if not isinstance(wanted, Sequence) or len(wanted) == 0:
        raise SignalError(f"{what}s must be None or a non-empty sequence of names; "
                          f"valid {what}s: {', '.join(names)}")
    idx = []
    for w in wanted:
        if w not in names:
            raise SignalError(f"unknown {what} {w!r}; valid {what}s: {', '.join(names)}")
        idx.append(names.index(w))
    return idx


class FrequencyResponse:
    """Complex frequency response of a multi-input multi-output linear model.

    Parameters
    ----------
    freq : array_like, shape (nf,)
        Frequencies (Hz).
    response : array_like, shape (ny, nu, nf)
        Complex response ``G(j 2 pi f)`` (units of output over input).
    output_names, input_names : sequence of str
        Names of the rows and columns.

    Examples
    --------
    >>> fr = joint_transmissibility(model, log_frequencies())      # doctest: +SKIP
    >>> fr.magnitude("L4L5_axial", "heave_disp")                    # doctest: +SKIP
    >>> fr.peak("L4L5_axial", "heave_disp").frequency               # doctest: +SKIP
    """

    def __init__(self, freq: ArrayLike, response: ArrayLike, output_names: Sequence[str],
                 input_names: Sequence[str]) -> None:
        self.freq = _check_freq(freq)
        self.response = np.asarray(response, dtype=complex)
        self.output_names = tuple(output_names)
        self.input_names = tuple(input_names)
        if self.response.shape != (len(self.output_names), len(self.input_names),
                                   self.freq.size):
            raise InputShapeError(
                f"response must have shape (ny, nu, nf) = ({len(self.output_names)}, "
                f"{len(self.input_names)}, {self.freq.size}), got {self.response.shape}")

    @property
    def omega(self) -> np.ndarray:
        """Angular frequencies (rad/s)."""
        return 2 * np.pi * self.freq

    def _ij(self, output, input):
        if output not in self.output_names:
            raise SignalError(f"unknown output {output!r}; valid outputs: "
                              f"{', '.join(self.output_names)}")
        if input not in self.input_names:
            raise SignalError(f"unknown input {input!r}; valid inputs: "
                              f"{', '.join(self.input_names)}")
        return self.output_names.index(output), self.input_names.index(input)

    def __getitem__(self, key):
        """``fr[output, input]``: the complex response (nf,)."""
        if not (isinstance(key, tuple) and len(key) == 2):
            raise SignalError("index a FrequencyResponse as fr[output_name, input_name]")
        i, j = self._ij(*key)
        return self.response[i, j]

    def magnitude(self, output: str, input: str) -> np.ndarray:
        """Magnitude ``|G|`` of one output over one input (units of output over input)."""
        return np.abs(self[output, input])

    def phase(self, output: str, input: str, *, deg: bool = True,
              unwrap: bool = True) -> np.ndarray:
        """Phase of one output over one input (degrees, or rad with ``deg=False``)."""
        ph = np.angle(self[output, input])
        if unwrap:
            ph = np.unwrap(ph)
        return np.degrees(ph) if deg else ph

    def peak(self, output: str, input: str, *,
             band: tuple[float, float] | None = None) -> Peak:
        """The largest peak of ``|G|`` within ``band`` (Hz, default the whole grid).

        Returns
        -------
        Peak
            Frequency (Hz, parabolic refinement in log f), magnitude and grid index. If
            the largest value lies on the edge of the band, the edge sample is returned
            unrefined.
        """
        mag = self.magnitude(output, input)
        sel = np.ones(self.freq.size, bool)
        if band is not None:
            lo, hi = band
            sel = (self.freq >= lo) & (self.freq <= hi)
            if np.count_nonzero(sel) == 0:
                raise InputShapeError(f"band {band} contains no frequency of the grid")
        idx = np.nonzero(sel)[0]
        k = int(idx[np.argmax(mag[idx])])
        if k == idx[0] or k == idx[-1]:
            return Peak(float(self.freq[k]), float(mag[k]), k)
        x = np.log(self.freq[k - 1:k + 2])
        y = mag[k - 1:k + 2]
        c2, c1, c0 = np.polyfit(x, y, 2)
        if c2 >= 0:
            return Peak(float(self.freq[k]), float(mag[k]), k)
        xs = -c1 / (2 * c2)
        return Peak(float(np.exp(xs)), float(c0 + c1 * xs + c2 * xs * xs), k)

    def peaks(self, output: str, input: str, *, band: tuple[float, float] | None = None,
              min_prominence: float = 0.0) -> list[Peak]:
        """Every local maximum of ``|G|`` within ``band``, largest first.

        Parameters
        ----------
        band : (float, float), optional
            Frequency band (Hz).
        min_prominence : float, optional
            Minimum prominence (magnitude units, scipy.signal.find_peaks).

        Returns
        -------
        list of Peak
        """
        from scipy.signal import find_peaks

        mag = self.magnitude(output, input)
        k, _ = find_peaks(mag, prominence=min_prominence)
        out = []
        for i in k:
            f = self.freq[i]
            if band is not None and not (band[0] <= f <= band[1]):
                continue
            sub = FrequencyResponse(self.freq[i - 1:i + 2], self.response[:, :, i - 1:i + 2],
                                    self.output_names, self.input_names)
            pk = sub.peak(output, input)
            out.append(Peak(pk.frequency, pk.magnitude, int(i)))
        return sorted(out, key=lambda p: -p.magnitude)

    def select(self, *, outputs: Sequence[str] | None = None,
               inputs: Sequence[str] | None = None) -> FrequencyResponse:
        """A new FrequencyResponse with a subset of outputs and inputs (by name)."""
        oi = _select(self.output_names, outputs, "output")
        ii = _select(self.input_names, inputs, "input")
        return FrequencyResponse(self.freq, self.response[np.ix_(oi, ii)],
                                 [self.output_names[i] for i in oi],
                                 [self.input_names[i] for i in ii])

    def to_frd(self) -> control.FrequencyResponseData:
        """The response as a :class:`control.FrequencyResponseData` (omega in rad/s)."""
        import control as ct

        return ct.frd(self.response, self.omega, outputs=list(self.output_names),
                      inputs=list(self.input_names))

    def __repr__(self):
        return (f"FrequencyResponse({len(self.output_names)} outputs x "
                f"{len(self.input_names)} inputs, {self.freq.size} frequencies "
                f"{self.freq[0]:g}-{self.freq[-1]:g} Hz)")


def _schur_response(A, B, C, D, s):
    """``C (s I - A)^-1 B + D`` for every s, via the complex Schur form of A."""
    n, nu, nf = A.shape[0], B.shape[1], s.size
    if n == 0:
        return np.repeat(D[:, :, None].astype(complex), nf, axis=2)
    T, Z = sla.schur(A, output="complex")
    Bt = Z.conj().T @ B                               # (n, nu)
    Ct = C @ Z                                        # (ny, n)
    inv = 1.0 / (s[None, :] - np.diag(T)[:, None])    # (n, nf)
    # X[k] holds the k-th row of the solution for every (input, frequency): (n, nu * nf)
    X = np.empty((n, nu * nf), dtype=complex)
    Bb = np.repeat(Bt, nf, axis=1)
    inv = np.tile(inv, (1, nu))
    X[n - 1] = Bb[n - 1] * inv[n - 1]
    for k in range(n - 2, -1, -1):
        X[k] = (Bb[k] + T[k, k + 1:] @ X[k + 1:]) * inv[k]
    G = (Ct @ X).reshape(C.shape[0], nu, nf)
    return G + D[:, :, None]


def _lu_response(A, B, C, D, s):
    n = A.shape[0]
    M = s[:, None, None] * np.eye(n) - A[None]
    X = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (s.size,) + B.shape))
    return np.einsum("yn,fnu->yuf", C, X) + D[:, :, None]


def _eig_response(A, B, C, D, s):
    lam, V = np.linalg.eig(A)
    cond = np.linalg.cond(V)
    if not np.isfinite(cond) or cond > 1e8:
        raise InputShapeError(f"method='eig' needs a well-conditioned eigenvector basis; "
                              f"cond(V) = {cond:.2e}: use method='schur'")
    CV = C @ V
    WB = np.linalg.solve(V, B)
    R = 1.0 / (s[None, :] - lam[:, None])
    G = np.stack([CV @ (WB[:, j, None] * R) for j in range(B.shape[1])], axis=1)
    return G + D[:, :, None]


def frequency_response(sys: control.StateSpace, freq: ArrayLike, *,
                       outputs: Sequence[str] | None = None,
                       inputs: Sequence[str] | None = None,
                       method: str = "schur") -> FrequencyResponse:
    """Frequency response of a continuous-time state-space model, by signal name.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time linear model (e.g. from :func:`passenger_ocp.linear.linearize`;
        use ``minimal=True`` for speed).
    freq : array_like
        Frequencies (Hz), positive.
    outputs, inputs : sequence of str, optional, keyword-only
        Names of the outputs and inputs to evaluate (default: all).
    method : {'schur', 'lu', 'eig'}, optional, keyword-only
        ``'schur'`` (default): one complex Schur reduction, then one vectorized triangular
        solve for every frequency and input. ``'lu'``: one complex LU per frequency
        (``numpy.linalg.solve``, batched). ``'eig'``: modal sum, fastest, only for a
        well-conditioned eigenvector basis (checked). All three agree to rounding for
        this model (see ``tests/test_linear.py``).

    Returns
    -------
    FrequencyResponse
        ``response[i, j, k] = G_ij(j 2 pi f_k)`` in units of output ``i`` over input ``j``.
    """
    import control as ct

    if not isinstance(sys, ct.StateSpace):
        raise InputShapeError(f"sys must be a control.StateSpace, got {type(sys).__name__}")
    if not sys.isctime():
        raise InputShapeError("sys must be a continuous-time system")
    if method not in _METHODS:
        raise InputShapeError(f"method must be one of {_METHODS}, got {method!r}")
    f = _check_freq(freq)
    oi = _select(sys.output_labels, outputs, "output")
    ii = _select(sys.input_labels, inputs, "input")
    A = np.asarray(sys.A, dtype=float)
    B = np.asarray(sys.B, dtype=float)[:, ii]
    C = np.asarray(sys.C, dtype=float)[oi]
    D = np.asarray(sys.D, dtype=float)[np.ix_(oi, ii)]
    s = 2j * np.pi * f
    fun = {"schur": _schur_response, "lu": _lu_response, "eig": _eig_response}[method]
    G = fun(A, B, C, D, s)
    return FrequencyResponse(f, G, [sys.output_labels[i] for i in oi],
                             [sys.input_labels[i] for i in ii])


# ----------------------------------------------------------------------------------
# the paper's transmissibilities
# ----------------------------------------------------------------------------------
def _names_subset(given, allowed, what):
    if given is None:
        return list(allowed)
    if isinstance(given, str):
        given = [given]
    out = []
    for g in given:
        if g not in allowed:
            raise SignalError(f"unknown {what} {g!r}; valid {what}s: {', '.join(allowed)}")
        out.append(g)
    if not out:
        raise SignalError(f"need at least one {what}; valid {what}s: {', '.join(allowed)}")
    return out


def joint_transmissibility(model: PassengerModel, freq: ArrayLike, *,
                           joints: Sequence[str] | None = None,
                           directions: Sequence[str] | None = None,
                           inputs: Sequence[str] | None = None,
                           eq: Equilibrium | None = None,
                           engaged: Collection[str] | None = None) -> FrequencyResponse:
    """Non-dimensional joint transmissibility (Figs. 16-18, Eq. 41).

    Relative displacement across each joint (``{joint}_{direction}``: axial and shear in
    m, rotary in rad) over the seat-base displacement (``heave_disp``, ``cruise_disp`` in
    m, ``pitch_disp`` in rad). By Eq. 41 this equals the relative velocity across the
    joint over the base velocity, because ``G_disp(s) = s G_vel(s)`` for both numerator
    and denominator.

    Parameters
    ----------
    model : passenger_ocp.PassengerModel
    freq : array_like
        Frequencies (Hz).
    joints : sequence of str, optional
        Joints (default all of :data:`passenger_ocp.names.JOINTS`).
    directions : sequence of str, optional
        Subset of ``('axial', 'shear', 'rotary')`` (default all).
    inputs : sequence of str, optional
        Subset of ``('heave', 'cruise', 'pitch')`` (default all).
    eq : Equilibrium, optional
        Operating point (default ``model.equilibrium()``).
    engaged : collection of str, optional
        One-sided elements at their kink to linearize as engaged (see
        :func:`passenger_ocp.linear.linearize`).

    Returns
    -------
    FrequencyResponse
        Outputs ``{joint}_{direction}``, inputs ``{input}_disp``; m/m or rad/rad for the
        direct pairs (rad/m or m/rad for the cross pairs).
    """
    from .linear import BASE_CHANNELS, linearize

    js = _names_subset(joints, JOINTS, "joint")
    ds = _names_subset(directions, DIRECTIONS, "direction")
    ins = _names_subset(inputs, BASE_CHANNELS, "input")
    outs = [f"{j}_{d}" for j in js for d in ds]
    sys = linearize(model, eq, minimal=True, inputs=[f"{c}_disp" for c in ins],
                    outputs=outs, engaged=engaged)
    return frequency_response(sys, freq)


def vertical_transmissibility(model: PassengerModel, freq: ArrayLike, *,
                              bodies: Sequence[str] = ("L5", "L3"),
                              eq: Equilibrium | None = None,
                              engaged: Collection[str] | None = None) -> FrequencyResponse:
    """Vertical transmissibility of body centres of gravity (Fig. 13 a-b).

    Vertical (base z) velocity of each body's centre of gravity over the seat-base heave
    velocity, ``{body}_vel_z / heave_vel`` (m/s per m/s; equal to the displacement and
    to the acceleration transmissibility).

    Parameters
    ----------
    model : passenger_ocp.PassengerModel
    freq : array_like
        Frequencies (Hz).
    bodies : sequence of str, optional
        Bodies (default ``('L5', 'L3')``, the paper's Fig. 13 a-b).
    eq, engaged : optional
        See :func:`joint_transmissibility`.

    Returns
    -------
    FrequencyResponse
        Outputs ``{body}_vel_z``, input ``heave_vel``.
    """
    from .linear import linearize

    bs = _names_subset(bodies, BODIES, "body")
    sys = linearize(model, eq, minimal=True, inputs=["heave_vel"],
                    outputs=[f"{b}_vel_z" for b in bs], engaged=engaged)
    return frequency_response(sys, freq)


def seat_to_head_transmissibility(model: PassengerModel, freq: ArrayLike, *,
                                  eq: Equilibrium | None = None,
                                  engaged: Collection[str] | None = None
                                  ) -> FrequencyResponse:
    """Seat-to-head transmissibility, STHT (Fig. 13 c-d).

    Head centre-of-gravity acceleration, vertical (``head_acc_z``) and fore-aft
    (``head_acc_x``, base x, positive towards the passenger's back), over the seat-base
    heave acceleration ``heave_acc`` (m/s^2 per m/s^2).

    Returns
    -------
    FrequencyResponse
        Outputs ``head_acc_z``, ``head_acc_x``; input ``heave_acc``.
    """
    from .linear import linearize

    sys = linearize(model, eq, minimal=True, inputs=["heave_acc"],
                    outputs=["head_acc_z", "head_acc_x"], engaged=engaged)
    return frequency_response(sys, freq)


# ----------------------------------------------------------------------------------
# Eq. 40
# ----------------------------------------------------------------------------------
def load_reference_csv(path: str | os.PathLike[str], *,
                       delimiter: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Read a reference transmissibility curve: two columns, frequency (Hz), magnitude.

    Lines that do not parse as two numbers (a header, comments starting with ``#``) are
    skipped. The delimiter is a comma, a semicolon or white space (auto-detected unless
    given).

    Returns
    -------
    freq, magnitude : numpy.ndarray
        Sorted by frequency.
    """
    text = Path(path).read_text()
    rows = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        if delimiter is not None:
            parts = line.split(delimiter)
        else:
            parts = line.replace(";", ",").replace(",", " ").split()
        try:
            vals = [float(v) for v in parts]
        except ValueError:
            continue
        if len(vals) < 2:
            continue
        rows.append(vals[:2])
    if len(rows) < 2:
        raise InputShapeError(f"{path}: need at least two rows of (frequency Hz, magnitude)")
    data = np.array(rows)
    order = np.argsort(data[:, 0])
    return data[order, 0], data[order, 1]


def _loglog_interp(f_new, f, mag):
    return np.exp(np.interp(np.log(f_new), np.log(f), np.log(mag)))


def eq40_error(freq: ArrayLike, magnitude: ArrayLike, ref_freq: ArrayLike,
               ref_magnitude: ArrayLike, *,
               band: tuple[float, float] = PAPER_EQ40_BAND) -> float:
    """Frequency-averaged relative error of Eq. 40.

    ``eps = sqrt( int_{f0}^{f_inf} ((T - T_ref) / T_ref)^2 df / (f_inf - f0) )``

    (the paper prints the lower limit of the integral as 0 but divides by
    ``f_inf - f0``; the integral is taken over the band ``[f0, f_inf]``).

    Parameters
    ----------
    freq, magnitude : array_like
        The model curve (Hz, magnitude), e.g. ``fr.freq, fr.magnitude(...)``; a grid
        covering the band.
    ref_freq, ref_magnitude : array_like
        The reference curve (Hz, magnitude > 0), e.g. from :func:`load_reference_csv`;
        must cover the band.
    band : (float, float), optional
        ``(f0, f_inf)`` in Hz, default (0.5, 20).

    Returns
    -------
    float
        ``eps`` (a fraction: 0.06 means 6 %).

    Notes
    -----
    The model is interpolated to the reference frequencies (linear in log f of
    log magnitude); the reference is interpolated the same way to the band edges. The
    integrand is then integrated with the trapezoidal rule in f over the reference
    frequencies inside the band plus the two band edges. Interpolating the model, not the
    reference, keeps the reference data as measured; evaluate the model on a fine grid
    (or at the reference frequencies) so that its interpolation error is negligible.
    """
    f = _check_freq(freq)
    mag = np.asarray(magnitude, dtype=float)
    fr = _check_freq(ref_freq)
    mr = np.asarray(ref_magnitude, dtype=float)
    if mag.shape != f.shape or mr.shape != fr.shape:
        raise InputShapeError("each magnitude must match its frequency array in shape")
    if not (np.all(np.isfinite(mag)) and np.all(mag > 0) and np.all(np.isfinite(mr))
            and np.all(mr > 0)):
        raise InputShapeError("magnitudes must be positive and finite")
    if np.any(np.diff(f) <= 0) or np.any(np.diff(fr) <= 0):
        raise InputShapeError("frequencies must be strictly increasing")
    f0, f1 = map(float, band)
    if not (0 < f0 < f1):
        raise InputShapeError(f"band must satisfy 0 < f0 < f_inf, got {band}")
    tol = 1e-9 * f1
    if fr[0] > f0 + tol or fr[-1] < f1 - tol:
        raise InputShapeError(f"the reference covers {fr[0]:g}-{fr[-1]:g} Hz, not the band "
                              f"{f0:g}-{f1:g} Hz: narrow the band")
    inside = fr[(fr > f0) & (fr < f1)]
    grid = np.concatenate([[f0], inside, [f1]])
    if f[0] > grid[0] + tol or f[-1] < grid[-1] - tol:
        raise InputShapeError(f"the model curve covers {f[0]:g}-{f[-1]:g} Hz, not the band "
                              f"{f0:g}-{f1:g} Hz")
    t_ref = _loglog_interp(grid, fr, mr)
    t_mod = _loglog_interp(grid, f, mag)
    integrand = ((t_mod - t_ref) / t_ref) ** 2
    return float(math.sqrt(np.trapezoid(integrand, grid) / (f1 - f0)))


# ----------------------------------------------------------------------------------
# nonlinear cross-check
# ----------------------------------------------------------------------------------
def nonlinear_sine_response(model: PassengerModel, freq: ArrayLike, channel: str,
                            amplitude: float, *, outputs: Sequence[str],
                            eq: Equilibrium | None = None, periods: int = 3,
                            fit_periods: int = 2, samples_per_period: int = 48,
                            start: str = "linear", rtol: float = 1e-8,
                            atol: float = 1e-12) -> FrequencyResponse:
    """Steady-state response of the *nonlinear* model to small seat-base sinusoids.

    For every frequency ``f`` the model is driven by the base velocity
    ``u_c(t) = w a sin(w t)`` on one channel (``w = 2 pi f``: a base displacement of
    amplitude ``a``), simulated with CVODES (:meth:`PassengerModel.simulate`, exact
    one-sided elements), and the output deviations are fitted by least squares on
    ``(1, sin w t, cos w t)`` over the last ``fit_periods`` whole periods.

    Parameters
    ----------
    model : passenger_ocp.PassengerModel
    freq : array_like
        Frequencies (Hz).
    channel : {'heave', 'cruise', 'pitch'}
        Driven input channel.
    amplitude : float
        Base displacement amplitude ``a`` (m for heave and cruise, rad for pitch).
    outputs : sequence of str, keyword-only
        Output names to fit.
    eq : Equilibrium, optional
        Operating point (default ``model.equilibrium()``).
    periods, fit_periods : int, optional
        Simulated and fitted number of periods (default 3 and 2).
    samples_per_period : int, optional
        Input samples per period (default 48). ``simulate`` interpolates the input
        linearly between samples; the fundamental of that interpolant is the sinusoid
        scaled by ``sinc^2(pi / N)`` (exactly, no phase shift), which is divided out.
    start : {'linear', 'rest'}, optional
        ``'linear'`` (default): start on the periodic orbit of the linearization
        (``x0 + Im((j w I - A)^-1 B u_hat)``), so that only the nonlinear part of the
        response has a transient and a few periods suffice; a wrong linearization
        shows up as a transient that the fit does not remove. ``'rest'``: start at the
        equilibrium (needs ``periods`` long enough for the slowest mode, time constant
        about 2 s, to decay).
    rtol, atol : float, optional
        CVODES tolerances.

    Returns
    -------
    FrequencyResponse
        Fitted output phasors divided by the base-velocity phasor: an estimate of the
        velocity-input frequency response (input ``{channel}_vel``), directly comparable
        with :func:`frequency_response` of ``linearize(model, inputs='velocity')``.
    """
    from .linear import BASE_CHANNELS, linearize

    f = _check_freq(freq)
    if channel not in BASE_CHANNELS:
        raise SignalError(f"unknown channel {channel!r}; valid channels: "
                          f"{', '.join(BASE_CHANNELS)}")
    if not (isinstance(amplitude, (int, float)) and math.isfinite(amplitude)
            and amplitude > 0):
        raise InputShapeError(f"amplitude must be a positive number, got {amplitude!r}")
    for name, v, lo in (("periods", periods, 1), ("fit_periods", fit_periods, 1),
                        ("samples_per_period", samples_per_period, 8)):
        if not (isinstance(v, (int, np.integer)) and v >= lo):
            raise InputShapeError(f"{name} must be an integer >= {lo}, got {v!r}")
    if fit_periods > periods:
        raise InputShapeError(f"fit_periods ({fit_periods}) must not exceed periods "
                              f"({periods})")
    if start not in ("linear", "rest"):
        raise InputShapeError(f"start must be 'linear' or 'rest', got {start!r}")
    if eq is None:
        eq = model.equilibrium()
    full, info = linearize(model, eq, outputs=outputs, return_info=True)
    ch = BASE_CHANNELS.index(channel)
    x0 = info.x0
    y0 = info.y0
    A = np.asarray(full.A)
    bc = np.asarray(full.B)[:, ch]
    N = int(samples_per_period)
    kappa = (math.sin(math.pi / N) / (math.pi / N)) ** 2
    G = np.empty((len(full.output_labels), 1, f.size), dtype=complex)
    for k, fk in enumerate(f):
        w = 2 * math.pi * fk
        t = np.arange(periods * N + 1) / (N * fk)
        u = np.zeros((t.size, 3))
        u[:, ch] = w * amplitude * np.sin(w * t)
        uhat = w * amplitude * kappa             # phasor of the fundamental (Im convention)
        if start == "linear":
            X = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, bc * uhat)
            xs = x0 + X.imag
        else:
            xs = x0
        res = model.simulate(t, u, x0=xs, rtol=rtol, atol=atol)
        sel = t >= t[-1] - fit_periods / fk - 1e-9 / fk
        M = np.column_stack([np.ones(sel.sum()), np.sin(w * t[sel]), np.cos(w * t[sel])])
        Y = np.column_stack([res[o][sel] - y0[i] for i, o in enumerate(full.output_labels)])
        c = np.linalg.lstsq(M, Y, rcond=None)[0]
        G[:, 0, k] = (c[1] + 1j * c[2]) / uhat
    return FrequencyResponse(f, G, full.output_labels, [f"{channel}_vel"])
