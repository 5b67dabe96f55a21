"""Evaluate functions of the passenger comfort studies (``evaluate(case, seed) -> metrics``).

Every function here is module level (picklable by reference, so Dask workers import it)
and has the same contract as :class:`~passenger_ocp.studies.Study` expects: it takes
the case's parameter values (a dict) and the per-case seed, and returns a dict of
scalar metrics (:data:`METRICS`). Each function carries its default case values as the
attribute ``defaults`` (also :data:`DEFAULTS`; the runner records them, tolerances
included, in the results) and its accepted parameter names as
the attribute ``valid_parameters`` (also :data:`VALID_PARAMETERS`), which
:func:`passenger_ocp.studies.make_study` and :func:`passenger_ocp.studies.cli.study_main` pass to
:class:`Study`, so a misspelt parameter is rejected when the study is defined, before
any case runs; the functions themselves also reject unknown names before any work.

Scenario
--------
The half-car (:mod:`vehicle`) is driven at constant ``speed`` over the road and its
seat-base motion drives the passenger model through
:class:`passenger_ocp.coupling.CoupledModel` (``coupling='one-way'`` by default: the
passenger's reaction on the car is neglected). The coupled system starts at its static
equilibrium moving at ``speed`` and is simulated with the smooth one-sided elements
(``CoupledModel.simulate(..., smooth=True)``, CVODES tolerances ``rtol`` / ``atol``,
default :data:`STUDY_RTOL` / :data:`STUDY_ATOL`).

* ``scenario='hump'``: a :class:`vehicle.CircularHump` (``hump_length``,
  ``hump_height``) starting ``hump_start`` metres ahead of the front axle;
* ``scenario='iso8608'``: an ISO 8608 random road of class ``road_class`` generated
  from ``road_seed`` (the *same* road for every design of a study: common random
  numbers; the per-case seed is not used for the road);
* ``scenario='flat'``: a flat road (the passenger stays at rest; a null check).

``coupling='two-way'`` instead simulates :class:`passenger_ocp.coupling.CoupledModel`
(default half-car, two-way: the seat + passenger load the car, which then pitches and
heaves differently; the vehicle's ``seat_acc_x`` then depends on the design), started at
the coupled static equilibrium; about as fast as one-way with the smooth elements.

Metrics
-------
All are computed over ``settle_time <= t <= duration`` (the weighting filters start at
rest at t = 0 and are run over the whole record; only the evaluation window is cut):

``index`` (J)
    Internal-displacement comfort index: ``0.5 * sum_{j,d} k_jd * mean_t (q_jd(t) -
    q_jd,eq)^2`` over the seven spinal joints L5S1 .. neck and the three directions
    (axial, shear: N/m x m^2; rotary: N m/rad x rad^2), i.e. the time-averaged elastic
    energy of the joints' deviation from their static equilibrium, computed by
    :func:`passenger_ocp.comfort.index.comfort_index` (``k`` = the model's nominal
    stiffness, i.e. the paper's for every design and Monte Carlo sample of a geometry;
    trapezoidal time average).
    ``index_<joint>`` (J) are the per-joint terms (they sum to ``index``).
``awz_seat`` (m/s^2), ``vdvz_seat`` (m/s^1.75), ``mtvvz_seat`` (m/s^2)
    ISO 2631-1 weighted r.m.s., VDV and MTVV (1 s) of the seat-surface vertical
    acceleration (the seat mass's ``seat_acc_z``, i.e. the cushion surface under the
    buttocks) with weighting Wk.
``awx_seat`` (m/s^2), ``vdvx_seat`` (m/s^1.75)
    The same for the fore-aft seat acceleration (the vehicle's ``seat_acc_x`` at the
    seat base; the seat pan is rigid with the car fore-aft) with weighting Wd.
``aw_seat`` (m/s^2)
    Vibration total value ``sqrt(awx^2 + awz^2)`` (multiplying factors k = 1, ISO
    2631-1 comfort, seat surface).
``cushion_travel`` (m)
    Peak-to-peak cushion compression ``max q - min q`` over the window.
``rotation_max`` (rad)
    Largest rotation ``|theta - theta_eq|`` of any body segment: a validity flag (the
    passive passenger has no postural control and can fold forward, see
    ``docs/model.md``).
``upright`` (-)
    1.0 if ``rotation_max`` < :data:`FOLD_LIMIT` (the model's
    ``PassengerModel.max_rotation_deg``, 20 deg), else 0.0; the model's
    ``ModelValidityWarning`` is silenced here because this metric records it. With a
    soft backrest (5 kN/m pads) even a 0.05 m hump at 5 m/s folds the trunk (measured),
    so the default hump is 0.02 m high.

Besides the metrics, the returned mapping holds ``'verdict'``: the run's
:class:`~passenger_ocp.validity.Verdict` as a JSON-able dict (``Verdict.to_dict()``:
``valid``, ``reasons``, ``metrics``, ``thresholds``) of
:func:`passenger_ocp.validity.assess` of the coupled run (fold, lost contact, non-finite
values). The study runner stores a case
whose verdict is not valid as ``'invalid'`` with the reasons.

Parameters (case keys)
----------------------
Scenario: ``scenario``, ``speed`` (m/s), ``duration`` (s), ``dt`` (s, output sample
step; the ISO metrics use ``fs = 1/dt``), ``settle_time`` (s), ``hump_height``,
``hump_length``, ``hump_start`` (m), ``road_class`` ('A'..'H'), ``road_seed``,
``coupling`` ('one-way' default, 'two-way'), ``rtol`` and ``atol`` (CVODES relative and
absolute tolerances, default :data:`STUDY_RTOL` and :data:`STUDY_ATOL`).
Validity: ``validity_<threshold>`` for any field of
:class:`~passenger_ocp.validity.ValidityThresholds` (``validity_max_rotation_deg``, ...;
default the thresholds' defaults).
Passenger: any numeric field of
:class:`~passenger_ocp.parameters.PassengerParameters` (``k_seat``, ``b_seat``,
``m_seat``, ``beta``, ``k_backrest_lumbar``, ``zeta_disc``, ...), plus the shortcuts
``beta_deg`` (backrest inclination, deg), ``k_backrest`` / ``b_backrest`` (both pads,
N/m and N s/m), ``variant`` (a preset of :data:`passenger_ocp.variants.POPULATION`),
``body_mass`` (kg) and ``stature`` (m) (:func:`passenger_ocp.variants.scale_passenger`),
``uncertainty_cov`` (lognormal coefficient of variation of every stiffness/damping
group, :func:`passenger_ocp.variants.sample_uncertainty`) with ``mc_seed`` (int; the
Monte Carlo passenger is drawn from it, so every seat design of a study meets the same
sampled passengers; default: the per-case seed) and ``revision`` (ignored; change it to
invalidate checkpoints).

Caching
-------
Models are built once per worker process and reused: passenger models are cached by
their geometry (everything else is in the numeric parameter vector ``p``, so seat,
backrest, stiffness and mass changes need no rebuild), and vehicle drives (the seat-base
motion) by their scenario values.
"""

from __future__ import annotations

import collections
import math
import numbers
import warnings
from typing import Any

import numpy as np

from ..errors import ModelValidityWarning, ParameterError
from ..names import BODIES, JOINTS
from ..parameters import PassengerParameters
from ..validity import ValidityThresholds, assess

__all__ = [
    "METRICS",
    "INDEX_JOINTS",
    "FOLD_LIMIT",
    "SCENARIO_PARAMETERS",
    "STUDY_RTOL",
    "STUDY_ATOL",
    "PASSENGER_PARAMETERS",
    "VALIDITY_PARAMETERS",
    "VALID_PARAMETERS",
    "METRIC_UNITS",
    "PARAMETER_UNITS",
    "DEFAULTS",
    "EVALUATORS",
    "ride_comfort",
    "seat_hump",
    "speed_road",
    "backrest",
    "index_vs_iso",
    "population",
    "clear_caches",
]

#: The seven spinal joints of the comfort index.
INDEX_JOINTS = tuple(j for j in JOINTS if j != "seat_pelvis")

#: Metrics returned by every evaluate function of this module.
METRICS = (("index",) + tuple(f"index_{j}" for j in INDEX_JOINTS)
           + ("awz_seat", "vdvz_seat", "mtvvz_seat", "awx_seat", "vdvx_seat", "aw_seat",
              "cushion_travel", "rotation_max", "upright"))

#: Unit of every metric (the module docstring; ``'1'`` = dimensionless).
METRIC_UNITS = {"index": "J", **{f"index_{j}": "J" for j in INDEX_JOINTS},
                "awz_seat": "m/s^2", "vdvz_seat": "m/s^1.75", "mtvvz_seat": "m/s^2",
                "awx_seat": "m/s^2", "vdvx_seat": "m/s^1.75", "aw_seat": "m/s^2",
                "cushion_travel": "m", "rotation_max": "rad", "upright": "1"}

#: Scenario parameters (see the module docstring).
SCENARIO_PARAMETERS = ("scenario", "speed", "duration", "dt", "settle_time", "hump_height",
                       "hump_length", "hump_start", "road_class", "road_seed", "coupling",
                       "rtol", "atol")

#: Default CVODES tolerances of the study evaluators (the choice and the accuracy study
#: behind it: ``docs/model.md``, "Tolerances by purpose").
STUDY_RTOL, STUDY_ATOL = 1e-6, 1e-8

_SHORTCUTS = ("beta_deg", "k_backrest", "b_backrest", "variant", "body_mass", "stature",
              "uncertainty_cov", "mc_seed", "revision", "passenger")

#: Passenger parameters: numeric fields of PassengerParameters and the shortcuts.
PASSENGER_PARAMETERS = tuple(n for n in PassengerParameters.field_names()) + _SHORTCUTS

#: Validity thresholds as case parameters: ``validity_<field of ValidityThresholds>``.
VALIDITY_PARAMETERS = tuple(f"validity_{n}" for n in ValidityThresholds.field_names())

_SCENARIOS = ("hump", "iso8608", "flat")
_ROAD_CLASSES = tuple("ABCDEFGH")

_BASE_DEFAULTS = {"scenario": "hump", "speed": 5.0, "duration": 3.5, "dt": 0.005,
                  "settle_time": 0.25, "hump_height": 0.02, "hump_length": 3.7,
                  "hump_start": 2.5, "road_class": "C", "road_seed": 1,
                  "coupling": "one-way", "rtol": STUDY_RTOL, "atol": STUDY_ATOL}

#: Segment rotation (rad) above which a run counts as folded (metric ``upright`` = 0):
#: the model's ``PassengerModel.max_rotation_deg`` (20 deg).
FOLD_LIMIT = math.radians(20.0)

#: Default case values of each evaluate function (by function name).
DEFAULTS = {
    "ride_comfort": dict(_BASE_DEFAULTS),
    "seat_hump": dict(_BASE_DEFAULTS),
    "speed_road": {**_BASE_DEFAULTS, "scenario": "iso8608", "speed": 20.0, "duration": 3.0},
    "backrest": dict(_BASE_DEFAULTS),
    "index_vs_iso": dict(_BASE_DEFAULTS),
    "population": dict(_BASE_DEFAULTS),
}

#: Unit of every numeric case parameter (``'1'`` = dimensionless).
PARAMETER_UNITS = {
    "speed": "m/s", "duration": "s", "dt": "s", "settle_time": "s", "hump_height": "m",
    "hump_length": "m", "hump_start": "m", "road_seed": "1", "beta_deg": "deg",
    "k_backrest": "N/m", "b_backrest": "N s/m", "body_mass": "kg", "stature": "m",
    "uncertainty_cov": "1", "mc_seed": "1", "revision": "1", "rtol": "1", "atol": "1",
    **{row[0]: row[2] for row in PassengerParameters.describe()}}

#: Accepted case keys of each evaluate function (by function name).
VALID_PARAMETERS = {name: frozenset(SCENARIO_PARAMETERS + PASSENGER_PARAMETERS
                                   + VALIDITY_PARAMETERS) for name in DEFAULTS}

_CACHE_SIZE = 8
_MODELS: collections.OrderedDict = collections.OrderedDict()
_DRIVES: collections.OrderedDict = collections.OrderedDict()


def clear_caches() -> None:
    """Forget the models and drives cached in this process."""
    _MODELS.clear()
    _DRIVES.clear()


def _cached(cache, key, build):
    if key in cache:
        cache.move_to_end(key)
        return cache[key]
    value = build()
    cache[key] = value
    while len(cache) > _CACHE_SIZE:
        cache.popitem(last=False)
    return value


# --------------------------------------------------------------------------------------
# case parsing (all validation happens here, before any model is built or run)
# --------------------------------------------------------------------------------------

def _number(case, name, *, positive=False, nonneg=False):
    v = case[name]
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
        raise ParameterError(f"parameter {name!r} must be a finite number, got {v!r}")
    v = float(v)
    if positive and v <= 0.0:
        raise ParameterError(f"parameter {name!r} must be > 0, got {v!r}")
    if nonneg and v < 0.0:
        raise ParameterError(f"parameter {name!r} must be >= 0, got {v!r}")
    return v


def _integer(case, name):
    v = case[name]
    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or v < 0:
        raise ParameterError(f"parameter {name!r} must be a non-negative integer, got {v!r}")
    return int(v)


def _parse(case, func):
    """(scenario tuple, PassengerParameters, uncertainty (cov, seed) or None)."""
    valid = VALID_PARAMETERS[func]
    unknown = sorted(set(case) - valid)
    if unknown:
        import difflib

        hints = [f"{u!r} (did you mean {c[0]!r}?)" if (c := difflib.get_close_matches(
            u, sorted(valid), n=1)) else repr(u) for u in unknown]
        raise ParameterError(f"unknown parameter(s) {', '.join(hints)} for evaluator "
                             f"{func!r}; valid parameters are: {', '.join(sorted(valid))}")
    c = {**DEFAULTS[func], **case}
    scenario = c["scenario"]
    if scenario not in _SCENARIOS:
        raise ParameterError(f"parameter 'scenario' must be one of {_SCENARIOS}, got "
                             f"{scenario!r}")
    speed = _number(c, "speed", positive=True)
    duration = _number(c, "duration", positive=True)
    dt = _number(c, "dt", positive=True)
    settle = _number(c, "settle_time", nonneg=True)
    if dt > 0.01:
        raise ParameterError(f"parameter 'dt' must be <= 0.01 s (fs >= 100 Hz for the ISO "
                             f"weightings), got {dt!r}")
    if duration < settle + max(20 * dt, 1.0):
        raise ParameterError(f"parameter 'duration'={duration!r} s must exceed settle_time="
                             f"{settle!r} s by at least 1 s (the MTVV's integration time) and "
                             "20 samples")
    if scenario == "hump":
        road = ("hump", _number(c, "hump_height", nonneg=True),
                _number(c, "hump_length", positive=True), _number(c, "hump_start", nonneg=True))
    elif scenario == "iso8608":
        cls = c["road_class"]
        if not isinstance(cls, str) or cls.upper() not in _ROAD_CLASSES:
            raise ParameterError(f"parameter 'road_class' must be one of "
                                 f"{', '.join(_ROAD_CLASSES)}, got {cls!r}")
        road = ("iso8608", cls.upper(), _integer(c, "road_seed"))
    else:
        road = ("flat",)
    drive = (road, speed, duration, dt)
    tols = (_number(c, "rtol", positive=True), _number(c, "atol", positive=True))
    if not tols[0] < 1e-2:
        raise ParameterError(f"parameter 'rtol' must be < 1e-2, got {tols[0]!r}")
    coupling = c["coupling"]
    if coupling not in ("one-way", "two-way"):
        raise ParameterError(f"parameter 'coupling' must be 'one-way' or 'two-way', got "
                             f"{coupling!r}")

    # passenger parameters (``passenger``: a preset name or a parameter TOML file)
    if "passenger" in c:
        from ..parameters import resolve_passenger

        if "variant" in c or "body_mass" in c or "stature" in c:
            raise ParameterError("give either 'passenger' or 'variant'/'body_mass'/'stature', "
                                 "not both")
        params = resolve_passenger(c["passenger"])
    else:
        params = PassengerParameters()
    if "variant" in c or "body_mass" in c or "stature" in c:
        from ..variants import population_variant, scale_passenger

        if "variant" in c:
            if "body_mass" in c or "stature" in c:
                raise ParameterError("give either 'variant' or 'body_mass'/'stature', not both")
            params = population_variant(c["variant"])
        else:
            params = scale_passenger(
                body_mass=_number(c, "body_mass") if "body_mass" in c else None,
                stature=_number(c, "stature") if "stature" in c else None)
    changes = {n: c[n] for n in PassengerParameters.field_names() if n in c}
    if "beta_deg" in c:
        if "beta" in c:
            raise ParameterError("give either 'beta' (rad) or 'beta_deg' (deg), not both")
        changes["beta"] = math.radians(_number(c, "beta_deg"))
    for short, unit in (("k_backrest", "k"), ("b_backrest", "b")):
        if short in c:
            v = _number(c, short, nonneg=True)
            for pad in ("backrest_lumbar", "backrest_thoracic"):
                if f"{unit}_{pad}" in c:
                    raise ParameterError(f"give either {short!r} or {unit}_{pad!r}, not both")
                changes[f"{unit}_{pad}"] = v
    params = params.replace(**changes)          # ParameterError names a bad value
    unc = None
    if "uncertainty_cov" in c:
        cov = _number(c, "uncertainty_cov", nonneg=True)
        unc = (cov, _integer(c, "mc_seed") if "mc_seed" in c else None)
        from ..variants import uncertainty_factors

        uncertainty_factors(cov, n=1, seed=0)   # validates cov
    elif "mc_seed" in c:
        _integer(c, "mc_seed")
    limits = ValidityThresholds(**{n[len("validity_"):]: c[n] for n in VALIDITY_PARAMETERS
                                   if n in c})
    return drive, settle, params, unc, coupling, limits, tols


# --------------------------------------------------------------------------------------
# models and drives
# --------------------------------------------------------------------------------------

def _passenger_model(geometry):
    from ..model import PassengerModel

    return _cached(_MODELS, geometry, lambda: PassengerModel(
        PassengerParameters(geometry=geometry)))


def _road(road_spec, length):
    import vehicle

    if road_spec[0] == "hump":
        _, height, hlen, start = road_spec
        return (vehicle.CircularHump(start=start, length=hlen, height=height)
                if height > 0 else vehicle.FlatRoad())
    if road_spec[0] == "iso8608":
        return vehicle.iso8608(road_spec[1], length=length, seed=road_spec[2])
    return vehicle.FlatRoad()


def _coupled_model(geometry, drive, coupling):
    """The CoupledModel (``coupling`` 'one-way' or 'two-way') of the default half-car and a
    passenger, with the drive's road built in."""
    def build():
        import vehicle

        from ..coupling import CoupledModel

        road_spec, speed, duration, _ = drive
        road = _road(road_spec, speed * duration + 20.0)
        return CoupledModel(vehicle.HalfCarParameters(), _passenger_model(geometry),
                            coupling=coupling, road=road)

    return _cached(_MODELS, (coupling, geometry, drive), build)


def _index(result, model, x_eq, pv, i0):
    """(index J, {joint: J}) over samples ``i0:`` of ``result``: the default terms of
    :func:`passenger_ocp.comfort.index.comfort_index` (joints L5S1..neck, every
    direction, weights k/2 from the model's nominal stiffness, trapezoidal average)."""
    from ..comfort.index import comfort_index

    t = np.asarray(result.t)
    ci = comfort_index(result, model, eq=x_eq, p=pv, window=(float(t[i0]), float(t[-1])))
    return ci.total, {j: float(ci.per_joint[j]) for j in INDEX_JOINTS}


def _metrics(index, sig, sig_eq, seat_acc_x, fs, i0):
    """Metrics from the index and passenger signal getters ``sig(name)``, ``sig_eq(name)``."""
    from ..comfort import mtvv, rms, vdv, weight_signal

    total, per = index
    out = {"index": total}
    out.update({f"index_{j}": v for j, v in per.items()})
    awz = weight_signal(sig("seat_acc_z"), fs, "Wk")[i0:]
    awx = weight_signal(seat_acc_x, fs, "Wd")[i0:]
    out["awz_seat"] = rms(awz)
    out["vdvz_seat"] = vdv(awz, fs)
    out["mtvvz_seat"] = mtvv(awz, fs)
    out["awx_seat"] = rms(awx)
    out["vdvx_seat"] = vdv(awx, fs)
    out["aw_seat"] = math.hypot(out["awx_seat"], out["awz_seat"])
    q = sig("cushion_q")[i0:]
    out["cushion_travel"] = float(np.max(q) - np.min(q))
    out["rotation_max"] = max(float(np.max(np.abs(sig(f"{b}_theta")[i0:]
                                                   - sig_eq(f"{b}_theta")))) for b in BODIES)
    out["upright"] = float(out["rotation_max"] < FOLD_LIMIT)
    return {name: float(v) for name, v in out.items()}


def _evaluate(case, seed, func):
    drive, settle, params, unc, coupling, limits, (rtol, atol) = _parse(case, func)
    if unc is not None:
        from ..variants import sample_uncertainty

        cov, mc_seed = unc
        samples, _ = sample_uncertainty(params, cov=cov, n=1,
                                        seed=seed if mc_seed is None else mc_seed)
        params = samples[0]
    pv = params.vector()
    dt = drive[3]
    i0 = int(round(settle / dt))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelValidityWarning)   # recorded as 'upright'
        cm = _coupled_model(params.geometry, drive, coupling)
        model = cm.passenger
        p_all = np.concatenate([np.asarray(cm.p)[:cm.npv], pv])
        speed, duration = drive[1], drive[2]
        ceq = cm.equilibrium(p_all, speed=speed)
        # max_step = dt: CVODES must not step over a short hump
        res = cm.simulate(speed=speed, t_end=duration, dt=dt, p=p_all, smooth=True,
                          max_step=dt, rtol=rtol, atol=atol)
        x_eq = np.asarray(ceq.x)[cm.nxv:]
        seat_acc_x = np.asarray(res["vehicle_seat_acc_x"])
        verdict = assess(res, cm, limits)
        res = res.select("passenger")
        signal = res.__getitem__
    eq_states = dict(zip(model.state_names, x_eq))
    eq_out = model.evaluate_outputs(x_eq, np.zeros(model.nu), pv)

    def at_eq(n):
        return eq_out[n] if n in eq_out else eq_states[n]

    out = _metrics(_index(res, model, x_eq, pv, i0), signal, at_eq, seat_acc_x, 1.0 / dt, i0)
    out["verdict"] = verdict.to_dict()
    return out


# --------------------------------------------------------------------------------------
# the evaluate functions
# --------------------------------------------------------------------------------------

def ride_comfort(case: dict[str, Any], seed: int) -> dict[str, Any]:
    """Comfort metrics of one passenger/seat design on one drive (the general evaluator).

    Parameters
    ----------
    case : dict
        Parameter values (module docstring; defaults :data:`DEFAULTS` ``['ride_comfort']``:
        a 0.02 m x 3.7 m circular hump 2.5 m ahead, at 5 m/s, 3.5 s, dt 5 ms, metrics
        after 0.25 s).
    seed : int
        Per-case seed (used only for the Monte Carlo passenger when ``uncertainty_cov``
        is given without ``mc_seed``).

    Returns
    -------
    dict
        :data:`METRICS` (units in the module docstring) and ``'verdict'`` (the run's
        :class:`~passenger_ocp.validity.Verdict` as a dict, ``Verdict.to_dict()``).

    Raises
    ------
    ParameterError
        Unknown parameter names or invalid values (before any model is built or run).
    SolverError
        If CVODES fails.
    """
    return _evaluate(case, seed, "ride_comfort")


def seat_hump(case: dict[str, Any], seed: int) -> dict[str, Any]:
    """Seat design (``k_seat`` N/m, ``b_seat`` N s/m, ``m_seat`` kg, ...) over a hump.

    Same parameters, defaults and metrics as :func:`ride_comfort`.
    """
    return _evaluate(case, seed, "seat_hump")


def speed_road(case: dict[str, Any], seed: int) -> dict[str, Any]:
    """``speed`` (m/s) x ISO 8608 ``road_class``: defaults ISO 8608 class C, 20 m/s, 3 s.

    Same parameters and metrics as :func:`ride_comfort`; the road is generated from
    ``road_seed`` (default 1), the same for every case.
    """
    return _evaluate(case, seed, "speed_road")


def backrest(case: dict[str, Any], seed: int) -> dict[str, Any]:
    """Backrest inclination (``beta_deg`` deg or ``beta`` rad) x stiffness (``k_backrest``
    N/m, both pads) on the hump (defaults of :func:`ride_comfort`)."""
    return _evaluate(case, seed, "backrest")


def index_vs_iso(case: dict[str, Any], seed: int) -> dict[str, Any]:
    """Designs on hump or ISO road for comparing the index with ISO 2631 a_w and VDV.

    Same parameters, defaults and metrics as :func:`ride_comfort` (give ``scenario``).
    """
    return _evaluate(case, seed, "index_vs_iso")


def population(case: dict[str, Any], seed: int) -> dict[str, Any]:
    """Population variability: ``variant`` (or ``body_mass``, ``stature``) x seat design,
    optionally with ``uncertainty_cov`` and ``mc_seed`` (Monte Carlo passengers).

    Same parameters, defaults and metrics as :func:`ride_comfort`.
    """
    return _evaluate(case, seed, "population")


#: The evaluate functions by name.
EVALUATORS = {f.__name__: f for f in (ride_comfort, seat_hump, speed_road, backrest,
                                      index_vs_iso, population)}
for _name, _fn in EVALUATORS.items():
    _fn.valid_parameters = VALID_PARAMETERS[_name]
    _fn.metrics = METRICS
    _fn.metric_units = METRIC_UNITS
    _fn.parameter_units = PARAMETER_UNITS
    _fn.defaults = DEFAULTS[_name]
del _name, _fn
