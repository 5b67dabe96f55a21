"""The validity verdict: folded passengers, lost contacts and non-finite values are never a
valid (successful) result; thresholds are configurable."""

import dataclasses
import math

import numpy as np
import pytest

import vehicle
from passenger_ocp import ModelValidityWarning, PassengerModel
from passenger_ocp.errors import ParameterError, SignalError
from passenger_ocp.validity import ValidityThresholds, Verdict, assess
from ridecore import TimeResponse


@pytest.fixture(scope="module")
def model():
    return PassengerModel()


def _bump_run(model, length, height, speed, smooth=True):
    """The passenger on the default half-car over a 1-cos bump 5 m ahead."""
    road = vehicle.CosineBump(start=5.0, length=length, height=height)
    vr = vehicle.simulate(road, speed=speed, t_end=(5.0 + length + 9.0) / speed + 1.0, dt=2e-3)
    u = np.column_stack([vr["heave_vel"], vr["cruise_vel"], vr["pitch_vel"]])
    with _quiet():
        return model.simulate(vr["t"], u, smooth=smooth)


class _quiet:
    def __enter__(self):
        import warnings
        self._cm = warnings.catch_warnings()
        self._cm.__enter__()
        warnings.simplefilter("ignore", ModelValidityWarning)

    def __exit__(self, *exc):
        return self._cm.__exit__(*exc)


@pytest.fixture(scope="module")
def upright(model):
    # 3.7 m x 0.12 m at 5 m/s: 18.5 deg, the thoracic pad unloaded ~0.6 s (docs/model.md)
    return _bump_run(model, 3.7, 0.12, 5.0)


@pytest.fixture(scope="module")
def folded(model):
    # 3.7 m x 0.15 m at 5 m/s: the passive trunk folds (188 deg, docs/model.md)
    return _bump_run(model, 3.7, 0.15, 5.0)


def test_rest_is_valid(model):
    res = model.simulate(np.linspace(0.0, 0.5, 51), np.zeros(3))
    v = res.verdict
    assert isinstance(v, Verdict) and v.valid and bool(v) and v.reasons == ()
    assert v.metrics["max_rotation_deg"] < 1e-6
    assert v.metrics["cushion_unloaded"] == 0.0
    assert v.metrics["backrest_lumbar_unloaded"] == v.metrics["backrest_thoracic_unloaded"] == 0.0
    assert v.metrics["nonfinite_samples"] == 0 and v.metrics["skipped"] == ()
    assert str(v) == "valid"


def test_upright_run_is_valid_and_rotation_agrees_with_posture_deviation(model, upright):
    v = upright.verdict
    assert v.valid, v.reasons
    # two computations of the largest rotation agree
    assert v.metrics["max_rotation_deg"] == pytest.approx(model.posture_deviation(upright),
                                                          rel=1e-12)
    assert 15.0 < v.metrics["max_rotation_deg"] < 20.0
    # the thoracic pad does unload, for less than the default 1 s
    assert 0.3 < v.metrics["backrest_thoracic_unloaded"] < 1.0


def test_fold_is_invalid_with_the_rotation_in_the_reason(model, folded):
    v = folded.verdict
    assert not v.valid and not bool(v)
    rot = model.posture_deviation(folded)
    assert rot > 150.0
    assert v.metrics["max_rotation_deg"] == pytest.approx(rot, rel=1e-12)
    msg = "; ".join(v.reasons)
    assert f"rotated {rot:.1f} deg" in msg and "limit 20 deg" in msg and "folded" in msg
    assert "backrest pad" in msg          # the trunk left the backrest, > 1 s
    assert str(v).startswith("invalid: ")
    # the rotation is measured from the initial orientation: the segment and time named
    seg, t = v.metrics["max_rotation_segment"], v.metrics["max_rotation_time"]
    i = int(np.searchsorted(folded.t, t))
    assert math.degrees(abs(folded[f"{seg}_theta"][i] - folded[f"{seg}_theta"][0])) \
        == pytest.approx(rot, rel=1e-12)


def test_thresholds_are_configurable(model, upright, folded):
    # a looser rotation limit accepts the rotation but the pads still fail the fold
    v = assess(folded, model, ValidityThresholds(max_rotation_deg=360.0))
    assert not v.valid and not any("rotated" in r for r in v.reasons)
    v = assess(folded, model, {"max_rotation_deg": 360.0, "max_pad_unloaded": 100.0,
                               "max_cushion_unloaded": 100.0})
    assert v.valid
    # a tighter pad limit rejects the upright run, naming the pad and the duration
    dur = upright.verdict.metrics["backrest_thoracic_unloaded"]
    v = assess(upright, model, ValidityThresholds(max_pad_unloaded=0.5 * dur))
    assert not v.valid
    assert any(r.startswith("backrest pad 'backrest_thoracic'") and f"{dur:.3g} s" in r
               for r in v.reasons)
    v = assess(upright, model, ValidityThresholds(max_rotation_deg=10.0))
    assert any("beyond the passive model's range of validity" in r for r in v.reasons)
    # the model's own thresholds are the default of simulate's verdict
    m2 = PassengerModel()
    m2.validity_thresholds = ValidityThresholds(max_rotation_deg=5.0)
    assert not assess(upright, m2).valid
    assert assess(upright, m2).thresholds.max_rotation_deg == 5.0


def test_muscle_slack_is_reported_and_optional(model, upright):
    v = upright.verdict
    slack = {k: v.metrics[k] for k in v.metrics if k.endswith("_slack")}
    assert len(slack) == 6 and max(slack.values()) > 0.0
    worst = max(slack, key=slack.get)
    v2 = assess(upright, model, ValidityThresholds(max_muscle_slack=0.5 * slack[worst]))
    assert not v2.valid and any(r.startswith(f"muscle {worst[:-6]!r} slack") for r in v2.reasons)


def test_cushion_lift_off(model):
    # 0.5 m x 0.20 m at 5 m/s: the passenger lifts off the cushion for ~0.15 s, upright
    res = _bump_run(model, 0.5, 0.20, 5.0, smooth=False)
    v = res.verdict
    assert v.valid, v.reasons
    dur = v.metrics["cushion_unloaded"]
    assert 0.05 < dur < 0.3
    # exact elements: the cushion force is exactly zero during the lift-off
    f = res["cushion_force"]
    dt = np.diff(res.t)
    zero_time = float(np.sum(dt[f[:-1] <= 0.0]))
    assert zero_time >= 0.9 * dur
    v2 = assess(res, model, ValidityThresholds(max_cushion_unloaded=0.5 * dur))
    assert any(r.startswith(f"cushion unloaded for {dur:.3g} s") for r in v2.reasons)


def test_non_finite_values_are_invalid(model):
    res = model.simulate(np.linspace(0.0, 0.2, 21), np.zeros(3))
    x = res.x.copy()
    x[7:, res.state_names.index("L3_theta")] = np.nan
    bad = TimeResponse(res.t, x, res.u, res.y, state_names=res.state_names,
                       input_names=res.input_names, output_names=res.output_names)
    v = assess(bad, model)
    assert not v.valid and v.metrics["nonfinite_samples"] == 14
    assert any("non-finite values in 14 of 21 samples, first at t = 0.07 s in 'L3_theta'"
               in r for r in v.reasons)


def test_integrator_stopping_early_is_invalid(model):
    res = model.simulate(np.linspace(0.0, 0.2, 21), np.zeros(3))
    early = TimeResponse(res.t, res.x, res.u, res.y, state_names=res.state_names,
                         input_names=res.input_names, output_names=res.output_names,
                         stats={"tcur": 0.1})
    assert any("integrator stopped at t = 0.1 s" in r for r in assess(early, model).reasons)


def test_coupled_run_carries_the_passengers_verdict():
    from passenger_ocp.coupling import CoupledModel

    cm = CoupledModel(vehicle.HalfCarParameters(), PassengerModel(),
                      road=vehicle.CosineBump(start=3.0, length=0.5, height=0.03))
    res = cm.simulate(speed=10.0, t_end=1.0, dt=0.005, smooth=True)
    assert res.verdict.valid, res.verdict.reasons
    again = assess(res.select("passenger"), cm.passenger)
    assert again.metrics == res.verdict.metrics
    assert 0.0 < res.verdict.metrics["max_rotation_deg"] < 5.0


def test_bad_thresholds_and_responses_are_named():
    for bad in (-1.0, 0.0, float("nan"), float("inf"), True, "20"):
        with pytest.raises(ParameterError, match=r"'max_rotation_deg' must be a positive"):
            ValidityThresholds(max_rotation_deg=bad)
    with pytest.raises(ParameterError, match=r"unknown key\(s\) 'max_rotation'.*valid keys"):
        ValidityThresholds.from_mapping({"max_rotation": 30.0})
    with pytest.raises(ParameterError, match="must be a table"):
        ValidityThresholds.from_mapping(5)
    with pytest.raises(ParameterError, match=r"^\[validity\] validity threshold "
                                             r"'max_rotation_deg' .* got 'big'"):
        ValidityThresholds.from_mapping({"max_rotation_deg": "big"})
    assert ValidityThresholds.from_mapping({}) == ValidityThresholds()
    assert dataclasses.replace(ValidityThresholds(), max_pad_unloaded=2).max_pad_unloaded == 2.0
    other = TimeResponse([0.0, 1.0], np.zeros((2, 1)), np.zeros((2, 0)), np.zeros((2, 0)),
                         state_names=["q"], input_names=[], output_names=[])
    with pytest.raises(SignalError, match="no passenger body rotations"):
        assess(other)


def test_verdict_to_dict_is_json():
    import json

    v = Verdict(False, ("x",), {"max_rotation_deg": 30.0, "skipped": ()})
    d = json.loads(json.dumps(v.to_dict()))
    assert d["valid"] is False and d["reasons"] == ["x"]
    assert d["thresholds"]["max_rotation_deg"] == 20.0
