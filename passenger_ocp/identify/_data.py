"""Measured curves and fitted parameter groups of an identification problem."""

from __future__ import annotations

import dataclasses
import fnmatch
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..conditions import condition as _condition
from ..errors import InputShapeError, ParameterError
from ..names import BODIES

QUANTITIES = {
    "stht_vertical": ("vertical seat-to-head transmissibility (head / seat-base vertical "
                      "acceleration)", "-"),
    "stht_fore_aft": ("fore-and-aft seat-to-head transmissibility (head fore-aft, forward "
                      "positive, / seat-base vertical acceleration)", "-"),
    "transmissibility": ("transmissibility from the seat-base vertical acceleration to a "
                         "body segment's acceleration ('location', 'direction')", "-"),
    "apparent_mass": ("vertical driving-point apparent mass (force / seat-base vertical "
                      "acceleration); normalized by the static value if 'normalized'",
                      "kg (or - if normalized)"),
}

_DIRECTIONS = ("vertical", "fore_aft")
_FORCES = ("seat_pan", "floor")


# ======================================================================================
# data
# ======================================================================================
def _as_1d(name, what, values):
    try:
        a = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputShapeError(f"curve {name!r}: {what} must be numbers, got "
                              f"{values!r}") from None
    return a


@dataclasses.dataclass(frozen=True)
class Curve:
    """One measured frequency-response curve and how to compare the model with it.

    Parameters
    ----------
    name : str
        Label (unique within a problem).
    quantity : str
        One of :data:`QUANTITIES`.
    freq : array_like
        Frequencies (Hz), strictly increasing, positive.
    magnitude : array_like
        Modulus of the response at ``freq`` (> 0): transmissibilities are ratios (-),
        apparent mass in kg, or normalized (-) if ``normalized``.
    phase : array_like, optional
        Phase (degrees) at ``freq``; with ``fit='complex'`` the complex response is fitted.
    condition : TestCondition or str
        The test condition of the measurement (a :class:`TestCondition` or a built-in
        name); default ``'iso5982'``.
    weight : float
        Weight of the curve's Eq. 40 error in the objective (> 0).
    band : (float, float)
        Frequency band (Hz) of the fit and of the reported Eq. 40 error; at least two
        data points must lie inside.
    location : str
        Body for ``quantity='transmissibility'`` (``passenger_ocp.names.BODIES``).
    direction : {'vertical', 'fore_aft'}
        Direction of the body's response for ``'transmissibility'`` (fore-aft: forward
        positive).
    normalized : bool
        Apparent mass divided by its static value (the seated mass).
    force : {'seat_pan', 'floor'}
        Apparent mass measured at the seat pan (force on the body, default) or under the
        seat (floor load, including the seat mass).
    fit : {'magnitude', 'complex'}
        Fit the modulus (default) or the complex response (needs ``phase``).
    source : str
        Provenance (where every number comes from).
    """

    name: str
    quantity: str
    freq: np.ndarray
    magnitude: np.ndarray
    phase: np.ndarray | None = None
    condition: object = "iso5982"
    weight: float = 1.0
    band: tuple = (0.5, 20.0)
    location: str = "head"
    direction: str = "vertical"
    normalized: bool = False
    force: str = "seat_pan"
    fit: str = "magnitude"
    source: str = ""

    def __post_init__(self):
        n = self.name
        if not isinstance(n, str) or not n:
            raise InputShapeError(f"curve name must be a non-empty string, got {n!r}")
        if self.quantity not in QUANTITIES:
            raise InputShapeError(f"curve {n!r}: unknown quantity {self.quantity!r}; valid "
                                  f"quantities: {', '.join(QUANTITIES)}")
        f = _as_1d(n, "frequencies", self.freq)
        m = _as_1d(n, "magnitudes", self.magnitude)
        if f.size < 2:
            raise InputShapeError(f"curve {n!r}: need at least 2 frequencies, got {f.size}")
        if m.shape != f.shape:
            raise InputShapeError(f"curve {n!r}: {m.size} magnitudes for {f.size} "
                                  "frequencies")
        for i, v in enumerate(f):
            if not math.isfinite(v):
                raise InputShapeError(f"curve {n!r}: frequency {v:g} in row {i + 1} is not "
                                      "a finite number")
            if v <= 0:
                raise InputShapeError(f"curve {n!r}: frequency {v:g} Hz in row {i + 1} must "
                                      "be positive")
            if i and v <= f[i - 1]:
                raise InputShapeError(f"curve {n!r}: frequencies must increase strictly; "
                                      f"{v:g} Hz in row {i + 1} follows {f[i - 1]:g} Hz")
        for i, v in enumerate(m):
            if not math.isfinite(v):
                raise InputShapeError(f"curve {n!r}: magnitude {v:g} at {f[i]:g} Hz (row "
                                      f"{i + 1}) is not a finite number")
            if v <= 0:
                raise InputShapeError(f"curve {n!r}: magnitude {v:g} at {f[i]:g} Hz (row "
                                      f"{i + 1}) must be positive (a modulus; Eq. 40 divides "
                                      "by it)")
        ph = None
        if self.phase is not None:
            ph = _as_1d(n, "phases", self.phase)
            if ph.shape != f.shape:
                raise InputShapeError(f"curve {n!r}: {ph.size} phases for {f.size} "
                                      "frequencies")
            for i, v in enumerate(ph):
                if not math.isfinite(v):
                    raise InputShapeError(f"curve {n!r}: phase {v:g} at {f[i]:g} Hz (row "
                                          f"{i + 1}) is not a finite number")
        object.__setattr__(self, "freq", f)
        object.__setattr__(self, "magnitude", m)
        object.__setattr__(self, "phase", ph)
        object.__setattr__(self, "condition", _condition(self.condition))
        if not (isinstance(self.weight, (int, float)) and math.isfinite(self.weight)
                and self.weight > 0):
            raise InputShapeError(f"curve {n!r}: weight must be a positive number, got "
                                  f"{self.weight!r}")
        try:
            f0, f1 = (float(b) for b in self.band)
        except (TypeError, ValueError):
            raise InputShapeError(f"curve {n!r}: band must be two frequencies in Hz, got "
                                  f"{self.band!r}") from None
        if not (0 < f0 < f1 and math.isfinite(f1)):
            raise InputShapeError(f"curve {n!r}: band {self.band!r} must satisfy "
                                  "0 < f_low < f_high")
        inside = np.count_nonzero((f >= f0) & (f <= f1))
        if inside < 2:
            raise InputShapeError(f"curve {n!r}: band {f0:g}-{f1:g} Hz contains {inside} "
                                  f"data point(s) (data cover {f[0]:g}-{f[-1]:g} Hz); need "
                                  "at least 2")
        object.__setattr__(self, "band", (f0, f1))
        if self.quantity == "transmissibility" and self.location not in BODIES:
            raise InputShapeError(f"curve {n!r}: unknown location {self.location!r}; valid "
                                  f"locations: {', '.join(BODIES)}")
        if self.direction not in _DIRECTIONS:
            raise InputShapeError(f"curve {n!r}: direction must be one of {_DIRECTIONS}, "
                                  f"got {self.direction!r}")
        if self.force not in _FORCES:
            raise InputShapeError(f"curve {n!r}: force must be one of {_FORCES}, got "
                                  f"{self.force!r}")
        if self.fit not in ("magnitude", "complex"):
            raise InputShapeError(f"curve {n!r}: fit must be 'magnitude' or 'complex', got "
                                  f"{self.fit!r}")
        if self.fit == "complex" and ph is None:
            raise InputShapeError(f"curve {n!r}: fit='complex' needs a phase column")
        if not isinstance(self.normalized, bool):
            raise InputShapeError(f"curve {n!r}: normalized must be true or false, got "
                                  f"{self.normalized!r}")

    # ---- what the model must give ------------------------------------------------------
    @property
    def output(self) -> str:
        """The model output the curve compares with."""
        q = self.quantity
        if q == "stht_vertical":
            return "head_vel_z"
        if q == "stht_fore_aft":
            return "head_vel_x"
        if q == "transmissibility":
            return f"{self.location}_vel_{'z' if self.direction == 'vertical' else 'x'}"
        return "seat_pelvis_axial_force" if self.force == "seat_pan" else "floor_load"

    @property
    def sign(self) -> float:
        """Sign between the model output and the data's convention (fore-aft: the model's
        x points rearward, the data's forward)."""
        fore = self.quantity == "stht_fore_aft" or (
            self.quantity == "transmissibility" and self.direction == "fore_aft")
        return -1.0 if fore else 1.0

    @property
    def in_band(self) -> np.ndarray:
        """Boolean mask of the data frequencies inside the band."""
        return (self.freq >= self.band[0]) & (self.freq <= self.band[1])

    @property
    def complex_data(self) -> np.ndarray:
        """The data as complex numbers (magnitude and phase; phase 0 if absent)."""
        ph = np.zeros_like(self.freq) if self.phase is None else np.radians(self.phase)
        return self.magnitude * np.exp(1j * ph)

    def eq40(self, model_response: np.ndarray) -> float:
        """Eq. 40 error of model moduli at :attr:`freq` against the data, over the band.

        The model is evaluated at the data frequencies, so no interpolation of either
        curve enters: trapezoidal rule in f over the in-band points (``docs/fidelity.md``).
        """
        sel = self.in_band
        f = self.freq[sel]
        e = (np.abs(model_response[sel]) - self.magnitude[sel]) / self.magnitude[sel]
        return float(math.sqrt(np.trapezoid(e ** 2, f) / (f[-1] - f[0])))

    def complex_error(self, model_response: np.ndarray) -> float:
        """Eq. 40 with the complex difference: ``sqrt(int |G - Gd|^2/|Gd|^2 df / df)``."""
        sel = self.in_band
        f = self.freq[sel]
        d = self.complex_data[sel]
        e = np.abs(model_response[sel] - d) / np.abs(d)
        return float(math.sqrt(np.trapezoid(e ** 2, f) / (f[-1] - f[0])))


def load_curve_csv(path: str | os.PathLike[str], **meta: Any) -> Curve:
    """Read a curve from a CSV file (``docs/fidelity.md``, "Data format").

    Columns: ``frequency_hz, magnitude[, phase_deg]``, comma or white-space separated;
    ``#`` starts a comment; a header line of names is skipped. Every other line must be
    numbers.

    Parameters
    ----------
    path : str or Path
        The CSV file.
    **meta
        The :class:`Curve` fields other than the data (``name``, ``quantity``, ...);
        ``name`` defaults to the file's stem.

    Returns
    -------
    Curve

    Raises
    ------
    InputShapeError
        For an unreadable file or a line that is not numbers (names the line), and every
        data error of :class:`Curve`.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as err:
        raise InputShapeError(f"cannot read curve file {str(path)!r}: {err}") from None
    rows: list[list[float]] = []
    header_seen = False
    for k, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.replace(";", ",").replace(",", " ").split()
        try:
            vals = [float(v) for v in parts]
        except ValueError:
            if not rows and not header_seen:
                header_seen = True
                continue
            raise InputShapeError(f"{path}: line {k} is not numbers: {raw.strip()!r}") from None
        if len(vals) not in (2, 3):
            raise InputShapeError(f"{path}: line {k} has {len(vals)} columns, expected "
                                  "frequency_hz, magnitude[, phase_deg]")
        if rows and len(vals) != len(rows[0]):
            raise InputShapeError(f"{path}: line {k} has {len(vals)} columns, earlier lines "
                                  f"have {len(rows[0])}")
        rows.append(vals)
    if not rows:
        raise InputShapeError(f"{path}: no data rows")
    data = np.array(rows)
    meta = dict(meta)
    meta.setdefault("name", path.stem)
    phase = data[:, 2] if data.shape[1] == 3 else None
    return Curve(freq=data[:, 0], magnitude=data[:, 1], phase=phase, **meta)


@dataclasses.dataclass(frozen=True)
class ParameterGroup:
    """Parameters fitted with one common multiplier.

    Parameters
    ----------
    name : str
        Label of the multiplier.
    members : tuple of str
        Names of entries of the model's parameter vector, or shell-style patterns
        (``'k_axial_L*'``); each must match at least one entry.
    lower, upper : float
        Bounds of the multiplier (0 < lower < upper); a start outside them is moved onto
        the nearer bound.
    range : (float, float), optional
        Bounds on the *values* instead (units of the members, e.g. N/m): every member
        stays within ``[range[0], range[1]]``, i.e. the multiplier within
        ``[range[0] / min(start values), range[1] / max(start values)]``. Overrides
        ``lower`` and ``upper``; used for documented physiological ranges.
    note : str
        Where the range comes from (reported).
    """

    name: str
    members: tuple = ()
    lower: float = 0.2
    upper: float = 5.0
    range: tuple | None = None
    note: str = ""

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"parameter group name must be a non-empty string, got "
                                 f"{self.name!r}")
        mem = self.members or (self.name,)
        if isinstance(mem, str):
            mem = (mem,)
        object.__setattr__(self, "members", tuple(mem))
        lo, hi = self.lower, self.upper
        if not (isinstance(lo, (int, float)) and isinstance(hi, (int, float))
                and 0 < lo < hi and math.isfinite(hi)):
            raise ParameterError(f"parameter group {self.name!r}: bounds must satisfy "
                                 f"0 < lower < upper, got lower={lo!r}, upper={hi!r}")
        if self.range is not None:
            try:
                a, b = (float(v) for v in self.range)
            except (TypeError, ValueError):
                raise ParameterError(f"parameter group {self.name!r}: range must be two "
                                     f"numbers, got {self.range!r}") from None
            if not (0 < a < b and math.isfinite(b)):
                raise ParameterError(f"parameter group {self.name!r}: range must satisfy "
                                     f"0 < low < high, got {self.range!r}")
            object.__setattr__(self, "range", (a, b))

    def multiplier_bounds(self, values: ArrayLike) -> tuple[float, float]:
        """``(lower, upper)`` of the multiplier given the members' start values."""
        if self.range is None:
            return self.lower, self.upper
        v = np.asarray(values, dtype=float)
        if v.size == 0 or np.any(v <= 0):
            raise ParameterError(f"parameter group {self.name!r}: a value range needs "
                                 f"positive start values, got {v.tolist()}")
        lo, hi = self.range[0] / v.min(), self.range[1] / v.max()
        if not lo < hi:
            raise ParameterError(f"parameter group {self.name!r}: no common multiplier keeps "
                                 f"every member ({v.min():g}-{v.max():g}) within the range "
                                 f"{self.range[0]:g}-{self.range[1]:g}")
        return lo, hi

    def matches(self, names: Sequence[str]) -> list[str]:
        """The entries of ``names`` matched by the members (possibly none)."""
        out = []
        for pat in self.members:
            out += [n for n in names if fnmatch.fnmatchcase(n, pat) and n not in out]
        return out

    def resolve(self, names: Sequence[str]) -> list[str]:
        """The entries of ``names`` this group scales (ParameterError if a member matches
        nothing)."""
        out = []
        for pat in self.members:
            hit = [n for n in names if fnmatch.fnmatchcase(n, pat)]
            if not hit:
                raise ParameterError(f"parameter group {self.name!r}: unknown parameter "
                                     f"{pat!r}; valid names are the model's p_names, e.g. "
                                     f"{', '.join(names[:12])}, ...")
            out += [h for h in hit if h not in out]
        return out
