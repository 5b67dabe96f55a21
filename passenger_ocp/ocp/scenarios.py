"""Scenarios of the design problems: what the plant is driven with, and ready-made ones.

* :class:`Scenario` -- sampled input histories of a plant over a horizon (validated when
  created), optionally with the :class:`RoadSpectrum` it realizes;
* :func:`base_velocity_scenario` -- any sampled seat-base velocity history;
* :func:`hump_scenario` -- the seat-base motion (heave, cruise, pitch velocities) of the
  default half-car (:mod:`vehicle`) crossing an obstacle at constant speed, simulated
  once with the exact vehicle model (one-way: the seat design does not change it);
* :func:`random_heave_scenario` -- a band-limited random heave velocity;
* :func:`road_scenario` -- the road under both tyres (elevation and rate, rear delayed by
  the wheelbase) for :class:`~passenger_ocp.ocp.plants.VehiclePassengerPlant`, where the
  vehicle itself is part of the design.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputShapeError, ParameterError
from ._checks import positive, real

if TYPE_CHECKING:
    import vehicle

__all__ = ["Scenario", "RoadSpectrum", "base_velocity_scenario", "hump_scenario",
           "random_heave_scenario", "road_scenario", "DEFAULT_SEAT_SCENARIO"]


@dataclasses.dataclass(frozen=True)
class RoadSpectrum:
    """A stationary road: ``G_d(n) = gd_n0 (n / n0)^-waviness`` on ``band`` (cycles/m).

    Attributes
    ----------
    gd_n0 : float
        m^3.
    waviness : float
    n0 : float
        cycles/m.
    band : tuple
        ``(n_min, n_max)`` cycles/m.
    speed : float
        m/s.
    wheelbase : float
        m (rear-tyre delay ``wheelbase / speed``).
    road_class : str or None
    """

    gd_n0: float
    waviness: float
    n0: float
    band: tuple
    speed: float
    wheelbase: float
    road_class: str | None = None

    def __post_init__(self):
        for n in ("gd_n0", "n0", "speed", "wheelbase"):
            v = getattr(self, n)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"RoadSpectrum.{n} must be positive, got {v!r}")
        lo, hi = self.band
        if not 0 < lo < hi:
            raise ParameterError(f"RoadSpectrum.band must be 0 < n_min < n_max, got {self.band}")

    def temporal_psd(self, f: ArrayLike) -> np.ndarray:
        """One-sided PSD of the front-tyre elevation (m^2/Hz) at temporal frequencies f (Hz)."""
        f = np.asarray(f, dtype=float)
        n = f / self.speed
        g = self.gd_n0 * (n / self.n0) ** (-self.waviness) / self.speed
        return np.where((n >= self.band[0]) & (n <= self.band[1]), g, 0.0)

    def frequency_band(self) -> tuple[float, float]:
        """``(f_min, f_max)`` in Hz."""
        return self.band[0] * self.speed, self.band[1] * self.speed


@dataclasses.dataclass(frozen=True, eq=False)
class Scenario:
    """A manoeuvre: sampled input histories of the plant over a horizon.

    Parameters
    ----------
    name : str
        Label (unique within a problem).
    t : array_like, shape (N,)
        Strictly increasing sample times (s); the horizon is ``t[0] .. t[-1]``.
    u : array_like, shape (N, nu)
        The plant's inputs at ``t`` (for the passenger: seat-base ``heave_vel``,
        ``cruise_vel`` in m/s and ``pitch_vel`` in rad/s). A 1-D array is one input.
    weight : float
        Weight of this scenario's objective in the sum over scenarios (> 0, default 1).
    hold : {'auto', 'spline', 'linear'}
        Interpolation of ``u`` between samples, used identically by the transcriptions and
        by the verifying re-simulation: an interpolating cubic B-spline (``'spline'``, what
        :meth:`PassengerModel.simulate` integrates in one CVODES run) or piecewise linear
        (CVODES restarted at every sample, ~10x slower). ``'auto'`` (default): spline with
        at least 8 samples, else linear.
    description : str
        Free text (reported).
    speed : float, optional
        Constant forward speed (m/s) of road scenarios for a vehicle plant
        (:func:`passenger_ocp.ocp.scenarios.road_scenario`); unused otherwise.
    window : (float, float), optional
        Averaging window of the objective in the verifying re-simulation (s), e.g. to skip
        the start-up transient of a random-road run (default: the whole horizon). The
        time-domain transcriptions average over the whole horizon and reject a window.
    spectrum : RoadSpectrum, optional
        The stationary road of which ``u`` is one realization (set by
        :func:`passenger_ocp.ocp.frequency.random_road_scenario`; needed by
        :class:`~passenger_ocp.ocp.frequency.FrequencyDomain`).

    Raises
    ------
    InputShapeError
        Bad or too short time vector, non-finite inputs, wrong shapes.
    ParameterError
        Non-positive or non-finite weight, bad hold, a spectrum that is not a
        :class:`RoadSpectrum`.
    """

    name: str
    t: np.ndarray
    u: np.ndarray
    weight: float = 1.0
    hold: str = "auto"
    description: str = ""
    speed: float | None = None
    window: tuple | None = None
    spectrum: RoadSpectrum | None = None

    def __post_init__(self):
        if self.speed is not None:
            object.__setattr__(self, "speed", real("scenario speed", self.speed))
        if self.spectrum is not None and not isinstance(self.spectrum, RoadSpectrum):
            raise ParameterError(f"scenario {self.name!r}: spectrum must be a RoadSpectrum, got "
                                 f"{type(self.spectrum).__name__}")
        if not isinstance(self.name, str) or not self.name:
            raise InputShapeError(f"scenario name must be a non-empty str, got {self.name!r}")
        t = np.asarray(self.t, dtype=float).ravel()
        if t.size < 2:
            raise InputShapeError(f"scenario {self.name!r} is empty: it needs at least 2 time "
                                  f"samples, got {t.size}")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise InputShapeError(f"scenario {self.name!r}: t must be finite and strictly "
                                  "increasing")
        u = np.asarray(self.u, dtype=float)
        if u.ndim == 1:
            u = u[:, None]
        if u.ndim != 2 or u.shape[0] != t.size:
            raise InputShapeError(f"scenario {self.name!r}: u must have shape (len(t), nu) = "
                                  f"({t.size}, nu), got {np.shape(self.u)}")
        if not np.all(np.isfinite(u)):
            raise InputShapeError(f"scenario {self.name!r}: u must be finite")
        w = real(f"weight of scenario {self.name!r}", self.weight)
        if w <= 0:
            raise ParameterError(f"weight of scenario {self.name!r} must be > 0, got {w}")
        if self.hold not in ("auto", "linear", "spline"):
            raise ParameterError(f"scenario {self.name!r}: hold must be 'auto', 'linear' or "
                                 f"'spline', got {self.hold!r}")
        if self.hold == "auto":
            object.__setattr__(self, "hold", "spline" if t.size >= 8 else "linear")
        if self.hold == "spline" and t.size < 8:
            raise InputShapeError(f"scenario {self.name!r}: hold='spline' needs >= 8 samples")
        if self.window is not None:
            try:
                w0, w1 = (float(v) for v in self.window)
            except (TypeError, ValueError):
                raise InputShapeError(f"scenario {self.name!r}: window must be (t0, t1)") from None
            if not t[0] <= w0 < w1 <= t[-1]:
                raise InputShapeError(f"scenario {self.name!r}: window ({w0}, {w1}) must lie in "
                                      f"[{t[0]:g}, {t[-1]:g}] s")
            object.__setattr__(self, "window", (w0, w1))
        t.setflags(write=False)
        u.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "weight", w)

    @property
    def duration(self) -> float:
        """Horizon length ``t[-1] - t[0]`` (s)."""
        return float(self.t[-1] - self.t[0])

    def input_at(self, times: ArrayLike) -> np.ndarray:
        """Inputs at ``times`` (s), interpolated as the scenario's ``hold`` says; (n, nu)."""
        times = np.asarray(times, dtype=float).ravel()
        if self.hold == "linear":
            return np.column_stack([np.interp(times, self.t, self.u[:, i])
                                    for i in range(self.u.shape[1])])
        import casadi as ca

        spl = ca.interpolant("u_of_t", "bspline", [self.t], self.u.ravel())
        return np.asarray(spl(times[None, :])).reshape(self.u.shape[1], -1).T \
            if self.u.shape[1] > 1 else np.asarray(spl(times[None, :])).reshape(-1, 1)

    def __repr__(self):
        return (f"Scenario({self.name!r}, t=[{self.t[0]:g}, {self.t[-1]:g}] s, "
                f"{self.t.size} samples, nu={self.u.shape[1]}, weight={self.weight:g})")



#: Keyword arguments of :func:`hump_scenario` used by the seat-design defaults: a 3 cm,
#: 0.5 m long cosine bump at 10 m/s (36 km/h), 2.5 s.
DEFAULT_SEAT_SCENARIO = {"speed": 10.0, "length": 0.5, "height": 0.03, "shape": "cosine",
                         "duration": 2.5, "dt": 1e-3, "lead": 0.2}


def _grid(duration, dt):
    duration, dt = positive("duration", duration), positive("dt", dt)
    n = int(round(duration / dt))
    if n < 1:
        raise InputShapeError(f"duration {duration} s is shorter than one step dt = {dt} s")
    return np.linspace(0.0, n * dt, n + 1)


def base_velocity_scenario(name: str, t: ArrayLike, *, heave: ArrayLike | None = None,
                           cruise: ArrayLike | None = None, pitch: ArrayLike | None = None,
                           weight: float = 1.0, hold: str = "auto",
                           description: str = "") -> Scenario:
    """A passenger scenario from seat-base velocity histories.

    Parameters
    ----------
    name : str
    t : array_like
        Sample times (s).
    heave, cruise, pitch : array_like, optional
        ``heave_vel`` (m/s, up), ``cruise_vel`` (m/s, along the passenger's +x, i.e.
        rearward) and ``pitch_vel`` (rad/s); missing channels are zero.
    weight, hold, description
        See :class:`Scenario`.
    """
    t = np.asarray(t, dtype=float).ravel()
    chans = []
    for n, v in (("heave", heave), ("cruise", cruise), ("pitch", pitch)):
        if v is None:
            chans.append(np.zeros(t.size))
        else:
            v = np.asarray(v, dtype=float).ravel()
            if v.shape != t.shape:
                raise InputShapeError(f"{n} must have {t.size} samples, got {v.size}")
            chans.append(v)
    return Scenario(name, t, np.column_stack(chans), weight=weight, hold=hold,
                    description=description)


def hump_scenario(*, speed: float = 10.0, length: float = 0.5, height: float = 0.03,
                  shape: str = "cosine", duration: float = 2.5, dt: float = 1e-3,
                  lead: float = 0.2, channels: Sequence[str] = ("heave", "cruise", "pitch"),
                  vehicle_params: vehicle.HalfCarParameters | None = None,
                  name: str | None = None, weight: float = 1.0) -> Scenario:
    """Seat-base velocities of the default half-car crossing an obstacle.

    Parameters
    ----------
    speed : float
        Constant forward speed (m/s).
    length, height : float
        Obstacle length and height (m).
    shape : {'cosine', 'circular'}
        A (1 - cos) bump (:class:`vehicle.CosineBump`) or a round-top road hump
        (:class:`vehicle.CircularHump`).
    duration, dt : float
        Horizon and sample step (s).
    lead : float
        Time before the front tyre reaches the obstacle (s).
    channels : sequence of {'heave', 'cruise', 'pitch'}
        Which seat-base velocities to keep (the others are set to their constant values:
        zero heave/pitch, cruise = -speed).
    vehicle_params : vehicle.HalfCarParameters, optional
    name : str, optional
    weight : float

    Returns
    -------
    Scenario
        Passenger inputs; ``cruise_vel`` includes the steady ``-speed`` (the passenger
        starts in steady translation with the car).
    """
    import vehicle

    speed = positive("speed", speed)
    length, height = positive("length", length), positive("height", height)
    lead = float(lead)
    for c in channels:
        if c not in ("heave", "cruise", "pitch"):
            raise ParameterError(f"unknown channel {c!r}; valid: heave, cruise, pitch")
    start = speed * lead
    if shape == "cosine":
        road = vehicle.CosineBump(start=start, length=length, height=height)
    elif shape == "circular":
        road = vehicle.CircularHump(start=start, length=length, height=height)
    else:
        raise ParameterError(f"shape must be 'cosine' or 'circular', got {shape!r}")
    t = _grid(duration, dt)
    res = vehicle.simulate(road, params=vehicle_params, speed=speed, t=t)
    u = np.column_stack([res["heave_vel"], res["cruise_vel"], res["pitch_vel"]])
    keep = {"heave": 0, "cruise": 1, "pitch": 2}
    for c, i in keep.items():
        if c not in channels:
            u[:, i] = -speed if i == 1 else 0.0
    name = name or f"{shape}_bump_{height * 100:g}cm_{speed:g}mps"
    desc = (f"half-car over a {shape} obstacle {length:g} m long, {height:g} m high at "
            f"{speed:g} m/s; seat-base velocities {', '.join(channels)}")
    return Scenario(name, t, u, weight=weight, description=desc)


def random_heave_scenario(*, rms: float = 0.05, band: tuple[float, float] = (1.0, 20.0),
                          duration: float = 3.0, dt: float = 1e-3, seed: int | None = 0,
                          name: str | None = None, weight: float = 1.0) -> Scenario:
    """Band-limited random seat-base heave velocity (zero cruise and pitch).

    A sum of cosines with equal amplitudes at the FFT frequencies inside ``band`` (Hz) and
    random phases (reproducible from ``seed``), scaled to ``rms`` (m/s) and faded in and
    out over 0.1 s so that it starts and ends at rest.
    """
    rms = positive("rms", rms)
    lo, hi = (float(b) for b in band)
    if not 0 < lo < hi:
        raise ParameterError(f"band must be 0 < low < high (Hz), got {band!r}")
    t = _grid(duration, dt)
    n = t.size
    f = np.fft.rfftfreq(n, dt)
    rng = np.random.default_rng(seed)
    spec = np.where((f >= lo) & (f <= hi), 1.0, 0.0) * np.exp(2j * np.pi * rng.random(f.size))
    w = np.fft.irfft(spec, n)
    ramp = np.clip(np.minimum(t, t[-1] - t) / 0.1, 0, 1)
    w = w * ramp
    w *= rms / np.sqrt(np.mean(w ** 2))
    return base_velocity_scenario(name or f"random_heave_{rms:g}mps", t, heave=w, weight=weight,
                                  description=f"band-limited random heave {lo:g}-{hi:g} Hz, "
                                              f"rms {rms:g} m/s, seed {seed}")


def road_scenario(road: vehicle.RoadProfile, *, speed: float, duration: float,
                  dt: float = 1e-3, lead: float = 0.0, wheelbase: float | None = None,
                  name: str | None = None, weight: float = 1.0) -> Scenario:
    """Road inputs of :class:`VehiclePassengerPlant` at constant speed.

    The front tyre is at distance ``lead_distance + speed * t``; the rear one a wheelbase
    behind (default: the default :class:`vehicle.HalfCarParameters`' ``a + b``). The
    scenario's inputs are the vehicle's 8 inputs with ``road_z_f``, ``road_z_r`` (m) and
    ``road_vz_f``, ``road_vz_r`` (m/s) filled in.

    Parameters
    ----------
    road : vehicle.RoadProfile
    speed : float
        m/s.
    duration, dt : float
        s.
    lead : float
        Distance (m) of the front tyre along the road at t = 0 (default 0).
    """
    import vehicle

    if not isinstance(road, vehicle.RoadProfile):
        raise InputShapeError(f"road must be a vehicle.RoadProfile, got {type(road).__name__}")
    speed = positive("speed", speed)
    t = _grid(duration, dt)
    if wheelbase is None:
        pr = vehicle.HalfCarParameters()
        wheelbase = pr.a + pr.b
    s_f = float(lead) + speed * t
    s_r = s_f - float(wheelbase)
    u = np.zeros((t.size, len(vehicle.input_names)))
    ii = {n: i for i, n in enumerate(vehicle.input_names)}
    u[:, ii["road_z_f"]] = road.elevation(s_f)
    u[:, ii["road_z_r"]] = road.elevation(s_r)
    u[:, ii["road_vz_f"]] = road.slope(s_f) * speed
    u[:, ii["road_vz_r"]] = road.slope(s_r) * speed
    return Scenario(name or f"road_{speed:g}mps", t, u, weight=weight,
                    description=f"{road!r} at {speed:g} m/s, wheelbase {wheelbase:g} m",
                    speed=speed)
