"""ISO 2631-1 a_w / VDV, SEAT and lumbar-load objectives: transcribed with the exact
weighting filters, verified with the sampled-signal metrics."""

import math

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from passenger_ocp.comfort.iso2631 import rms, vdv, weight_signal, weighting_state_space
from passenger_ocp.errors import ParameterError, SignalError
from passenger_ocp.ocp import (AugmentedPlant, Collocation, ComfortObjective, DesignProblem,
                               IpoptOptions, LumbarLoad, MultipleShooting, OdePlant,
                               PassengerPlant, Scenario, SEATValue, SingleShooting,
                               VehiclePassengerPlant, VibrationDoseValue, WeightedAcceleration,
                               design_metrics, lumbar_peak_constraints, metric_objective,
                               default_road_scenario, seat_problem, solve, weighting_filter)

K, C, M = 40e3, 800.0, 80.0          # N/m, N s/m, kg


def _seat_plant():
    """1-DOF seat on a base acceleration: states relative displacement and velocity."""
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 3)
    acc = -(p[0] * x[0] + p[1] * x[1]) / p[2]          # absolute seat acceleration
    f = ca.Function("f", [x, u, p], [ca.vertcat(x[1], acc - u[0])])
    y = ca.Function("y", [x, u, p], [acc])
    eq = ca.Function("eq", [p], [ca.DM.zeros(2)])
    return OdePlant(f, ["rel", "rel_vel"], ["base_acc"], ["k", "c", "m"], [K, C, M],
                    outputs=y, output_names=["seat_acc_z"], equilibrium=eq,
                    parameter_kinds={"c": "nonneg", "k": "pos", "m": "pos"})


def _velocity_seat_plant():
    """The same seat driven by the base velocity (floor acceleration = its derivative)."""
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 3)
    acc = (-p[0] * x[0] - p[1] * (x[1] - u[0])) / p[2]   # x = (rel disp, seat velocity)
    f = ca.Function("f", [x, u, p], [ca.vertcat(x[1] - u[0], acc)])
    y = ca.Function("y", [x, u, p], [acc])
    return OdePlant(f, ["rel", "seat_vel"], ["base_vel"], ["k", "c", "m"], [K, C, M],
                    outputs=y, output_names=["seat_acc_z"],
                    equilibrium=ca.Function("eq", [p], [ca.DM.zeros(2)]))


def _bump(t, t0=0.3, width=0.08, amp=8.0):
    """A smooth acceleration pulse (m/s^2) followed by its opposite."""
    return amp * (np.exp(-((t - t0) / width) ** 2) - np.exp(-((t - t0 - 3 * width) / width)
                                                            ** 2))


def _short_scenario(n=801, duration=2.0):
    t = np.linspace(0.0, duration, n)
    return Scenario("pulse", t, _bump(t) + 2.0 * np.sin(2 * np.pi * 6.0 * t) * (t > 0.8),
                    hold="spline")


# ------------------------------------------------------------------------------------------
# the filters
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["Wk", "Wd", "Wc"])
def test_weighting_filter_is_the_analog_weighting_and_its_derivative_form(name):
    f = np.array([0.3, 1.0, 4.0, 12.5, 40.0, 100.0])
    ref = weighting_state_space(name).frequency_response(f)
    for derivative, factor in ((False, 1.0), (True, None)):
        flt = weighting_filter(name, "v", kind="input", derivative=derivative, high_pass=True,
                               low_pass=True)
        x, v = ca.SX.sym("x", flt.nx), ca.SX.sym("v")
        xd, z = flt.function(x, v)
        A, B = (np.array(ca.DM(ca.evalf(ca.jacobian(xd, s)))) for s in (x, v))
        Cm, D = (np.array(ca.DM(ca.evalf(ca.jacobian(z, s)))) for s in (x, v))
        H = np.array([(Cm @ np.linalg.solve(2j * np.pi * fi * np.eye(flt.nx) - A, B) + D)[0, 0]
                      for fi in f])
        want = ref if not derivative else ref * 2j * np.pi * f
        np.testing.assert_allclose(H, want, rtol=1e-10)
        # the state at rest for a constant drive: xdot = 0
        xs = np.asarray(flt.steady(2.5)).ravel()
        assert np.max(np.abs(np.asarray(flt.function(xs, 2.5)[0]))) < 1e-9
    assert weighting_filter(name, "a", low_pass=False).name == f"{name}[a]/no-low-pass"


def test_augmented_plant_appends_the_filters_and_keeps_the_plant():
    plant = _seat_plant()
    flt = weighting_filter("Wk", "seat_acc_z")
    aug = AugmentedPlant(plant, [flt])
    assert aug.nx == 2 + flt.nx and aug.state_names[:2] == plant.state_names
    assert "Wk[seat_acc_z]" in aug.signal_names
    x = np.r_[0.01, -0.2, np.linspace(0.1, 0.8, flt.nx)]
    xd = np.asarray(aug.rhs()(x, [1.5], plant.p_nominal)).ravel()
    np.testing.assert_allclose(xd[:2], np.asarray(plant.rhs()(x[:2], [1.5],
                                                              plant.p_nominal)).ravel())
    acc = float(plant.signal_function(["seat_acc_z"])(x[:2], [1.5], plant.p_nominal))
    np.testing.assert_allclose(xd[2:], np.asarray(flt.function(x[2:], acc)[0]).ravel())
    np.testing.assert_allclose(aug.equilibrium_state(plant.p_nominal), np.zeros(aug.nx))
    with pytest.raises(ParameterError, match="used twice"):
        AugmentedPlant(plant, [flt, flt])
    with pytest.raises(SignalError, match="no input"):
        AugmentedPlant(plant, [weighting_filter("Wk", "road", kind="input")])


# ------------------------------------------------------------------------------------------
# transcription against the sampled metrics
# ------------------------------------------------------------------------------------------
def _parts_vs_verified(pb, tr):
    tp = tr.build(pb)
    vals = dict(zip(tp.part_names, tp.evaluate(tp.w0).parts[0]))
    run = pb.verify()[pb.scenarios[0].name]
    return vals, run


@pytest.mark.parametrize("tr", [SingleShooting(), Collocation(intervals=200, degree=3),
                                MultipleShooting(intervals=40, max_step=1e-3)],
                         ids=["single", "collocation", "multiple"])
def test_transcribed_aw_and_vdv_equal_the_sampled_metrics_on_a_seat(tr):
    obj = WeightedAcceleration("seat_acc_z") + VibrationDoseValue("seat_acc_z")
    pb = DesignProblem(plant=_seat_plant(), variables={"c": (100.0, 4000.0)},
                       scenarios=[_short_scenario()], objective=obj)
    vals, run = _parts_vs_verified(pb, tr)
    fs = 400.0
    a_w = weight_signal(np.asarray(run.result["seat_acc_z"]), fs, "Wk")
    assert run.parts["aw"] == pytest.approx(rms(a_w), rel=1e-12)
    assert run.parts["vdv"] == pytest.approx(vdv(a_w, fs), rel=1e-12)
    assert vals["aw"] == pytest.approx(run.parts["aw"], rel=0.01)
    assert vals["vdv"] == pytest.approx(run.parts["vdv"], rel=0.01)


def test_point_total_value_uses_the_multiplying_factors():
    plant = _seat_plant()
    sc = _short_scenario()
    one = WeightedAcceleration({"seat_acc_z": ("Wk", 1.0)})
    two = WeightedAcceleration([("seat_acc_z", "Wk", 1.0), ("rel", "Wd", 1.4)])
    p = plant.p_nominal
    res = plant.simulate(sc, p)
    v1 = one.evaluate(plant, res, p, np.zeros(2))
    v2 = two.evaluate(plant, res, p, np.zeros(2))
    a_d = rms(weight_signal(np.asarray(res["rel"]), 400.0, "Wd"))
    assert v2.value == pytest.approx(math.sqrt(v1.value ** 2 + (1.4 * a_d) ** 2), rel=1e-12)
    vd = VibrationDoseValue([("seat_acc_z", "Wk"), ("rel", "Wd", 1.4)]).evaluate(
        plant, res, p, np.zeros(2))
    v_k = vdv(weight_signal(np.asarray(res["seat_acc_z"]), 400.0, "Wk"), 400.0)
    v_d = vdv(weight_signal(np.asarray(res["rel"]), 400.0, "Wd"), 400.0)
    assert vd.value == pytest.approx((v_k ** 4 + (1.4 * v_d) ** 4) ** 0.25, rel=1e-12)
    # a window selects the averaging interval of the weighted signal
    w = one.evaluate(plant, res, p, np.zeros(2), window=(1.0, 2.0))
    a_w = weight_signal(np.asarray(res["seat_acc_z"]), 400.0, "Wk")
    assert w.value == pytest.approx(rms(a_w[np.asarray(res.t) >= 1.0]), rel=1e-12)


def test_seat_value_of_a_rigid_seat_is_one():
    x = ca.SX.sym("x", 1)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 1)
    f = ca.Function("f", [x, u, p], [u[0] + 0 * p[0]])            # the seat moves with the base
    rigid = OdePlant(f, ["seat_vel"], ["base_acc"], ["m"], [10.0],
                     outputs=ca.Function("y", [x, u, p], [f(x, u, p)]),
                     output_names=["seat_acc_z"],
                     equilibrium=ca.Function("eq", [p], [ca.DM.zeros(1)]))
    obj = SEATValue("seat_acc_z", "base_acc", floor_kind="acceleration", weighting="Wk")
    pb = DesignProblem(plant=rigid, variables={"m": (1.0, 20.0)},
                       scenarios=[_short_scenario()], objective=obj)
    for tr in (SingleShooting(), Collocation(intervals=100)):
        vals, run = _parts_vs_verified(pb, tr)
        assert vals["seat"] == pytest.approx(1.0, abs=1e-6)
        assert run.parts["seat"] == pytest.approx(1.0, abs=1e-6)


def test_seat_value_with_a_velocity_floor_matches_the_acceleration_floor():
    """The floor's weighted acceleration from the velocity input (filter s W(s)) equals
    the one of the same seat driven by the acceleration."""
    t = np.linspace(0.0, 2.0, 801)
    acc = _bump(t)
    vel = np.concatenate([[0.0], np.cumsum(0.5 * (acc[1:] + acc[:-1]) * np.diff(t))])
    pa = DesignProblem(plant=_seat_plant(), variables={"c": (100.0, 4000.0)},
                       scenarios=[Scenario("a", t, acc, hold="spline")],
                       objective=SEATValue(floor="base_acc", floor_kind="acceleration"))
    pv = DesignProblem(plant=_velocity_seat_plant(), variables={"c": (100.0, 4000.0)},
                       scenarios=[Scenario("v", t, vel, hold="spline")],
                       objective=SEATValue(floor="base_vel"))
    va, ra = _parts_vs_verified(pa, SingleShooting())
    vv, rv = _parts_vs_verified(pv, SingleShooting())
    assert vv["seat"] == pytest.approx(va["seat"], rel=2e-3)
    assert rv.parts["seat"] == pytest.approx(ra.parts["seat"], rel=2e-3)
    assert vv["seat"] == pytest.approx(rv.parts["seat"], rel=0.01)


# ------------------------------------------------------------------------------------------
# known answer: optimal damping of a seat against the ISO-weighted r.m.s.
# ------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_iso_weighted_optimal_damping_equals_the_frequency_domain_brute_force():
    """A Schroeder multisine of equal amplitudes, 0.5..20 Hz every 0.05 Hz (broadband),
    two periods with a 2 s raised-cosine start: the OCP's optimal damping against a_w(Wk)
    equals the minimizer of the steady-state sum_k |H(j w_k) W_k(j w_k)|^2 / 2."""
    period, fs = 20.0, 200.0
    fk = np.arange(10, 401) / period                       # 0.5 .. 20 Hz
    ph = -np.pi * np.arange(fk.size) * (np.arange(fk.size) + 1) / fk.size
    t = np.arange(0.0, 2 * period + 1e-9, 1.0 / fs)
    ramp = 0.5 - 0.5 * np.cos(np.pi * np.clip(t / 2.0, 0.0, 1.0))
    a0 = ramp * np.sum(np.cos(2 * np.pi * fk[None, :] * t[:, None] + ph[None, :]), axis=1)
    pb = DesignProblem(plant=_seat_plant(), variables={"c": (100.0, 4000.0, 800.0)},
                       scenarios=[Scenario("multisine", t, a0, hold="spline")],
                       objective=WeightedAcceleration("seat_acc_z"))
    r = solve(pb, SingleShooting(), IpoptOptions(max_iter=100, print_level=0))
    assert r.success
    Wj = weighting_state_space("Wk").frequency_response(fk)
    w = 2 * np.pi * fk

    def ms(c):
        H = (1j * w * c + K) / (-M * w ** 2 + 1j * w * c + K)
        return float(np.sum(np.abs(H * Wj) ** 2) / 2)

    best = minimize_scalar(ms, bounds=(100.0, 4000.0), method="bounded",
                           options={"xatol": 1e-3})
    assert r.parameters["c"] == pytest.approx(best.x, rel=0.01)
    aw = r.term("aw")
    assert aw["optimizer"] == pytest.approx(aw["verified"], rel=1e-3)
    assert aw["verified"] < aw["initial_verified"]


# ------------------------------------------------------------------------------------------
# the passenger
# ------------------------------------------------------------------------------------------
def test_passenger_aw_vdv_seat_lumbar_transcribed_equal_the_sampled_ones():
    obj = (WeightedAcceleration("seat_acc_z") + WeightedAcceleration("pelvis_acc_x")
           + VibrationDoseValue("seat_acc_z") + VibrationDoseValue("pelvis_acc_x")
           + SEATValue() + LumbarLoad())
    pb = seat_problem(variables=["k_seat", "b_seat"], objective=obj)
    vals, run = _parts_vs_verified(pb, SingleShooting())
    for name in ("aw", "aw#2", "vdv", "vdv#2", "seat", "lumbar"):
        assert vals[name] == pytest.approx(run.parts[name], rel=0.01), name
    res = run.result
    fs = 1.0 / float(np.mean(np.diff(res.t)))
    assert run.parts["aw"] == pytest.approx(
        rms(weight_signal(np.asarray(res["seat_acc_z"]), fs, "Wk")), rel=1e-12)
    assert run.parts["aw#2"] == pytest.approx(
        rms(weight_signal(np.asarray(res["pelvis_acc_x"]), fs, "Wd")), rel=1e-12)
    # the lumbar dose: (sum of sixth powers of the half-cycle peaks)^(1/6), recomputed
    plant = pb.plant
    p = pb.initial_parameters()
    F_eq = plant.signal_values(["L5S1_axial_force"], run.x_eq[None, :],
                               np.zeros((1, plant.nu)), p)[0, 0]
    d = np.asarray(res["L5S1_axial_force"]) - F_eq
    peaks, cur = [], abs(d[0])
    for a, b in zip(d[:-1], d[1:]):
        if (a < 0) != (b < 0):
            peaks.append(cur)
            cur = abs(b)
        else:
            cur = max(cur, abs(b))
    peaks.append(cur)
    assert run.breakdown["L5S1_axial_force_dose"] == pytest.approx(
        np.sum(np.array(peaks) ** 6) ** (1 / 6), rel=1e-12)
    assert run.breakdown["L5S1_axial_force_peak"] == pytest.approx(np.max(np.abs(d)),
                                                                   rel=1e-12)
    m = design_metrics(pb, pb.verify())
    assert set(m[pb.scenarios[0].name]) == {"index", "aw", "vdv", "seat", "lumbar"}
    assert m[pb.scenarios[0].name]["aw"] == {"value": run.parts["aw"], "unit": "m/s^2"}


@pytest.mark.slow
def test_optimized_seat_has_a_lower_seat_value_than_the_initial_one():
    pb = seat_problem(variables=["k_seat", "b_seat"], objective=SEATValue())
    r = solve(pb, SingleShooting(), IpoptOptions(max_iter=60, print_level=0))
    assert r.success
    s = r.term("seat")
    assert s["verified"] < s["initial_verified"]
    assert s["optimizer"] == pytest.approx(s["verified"], rel=0.01)


# ------------------------------------------------------------------------------------------
# errors and by-name construction
# ------------------------------------------------------------------------------------------
def test_metric_objective_by_name_and_unknown_names():
    assert isinstance(metric_objective("index"), ComfortObjective)
    assert isinstance(metric_objective("lumbar"), LumbarLoad)
    with pytest.raises(ParameterError, match="unknown metric 'comfort'.*index, aw, vdv"):
        metric_objective("comfort")
    with pytest.raises(ParameterError, match="unknown frequency weighting 'Wz'"):
        WeightedAcceleration({"seat_acc_z": "Wz"})
    with pytest.raises(ParameterError, match="no default ISO 2631-1 weighting"):
        WeightedAcceleration("cushion_q")
    with pytest.raises(ParameterError, match="factor of 'seat_acc_z' must be > 0"):
        WeightedAcceleration({"seat_acc_z": ("Wk", 0.0)})
    with pytest.raises(ParameterError, match="floor_kind"):
        SEATValue(floor_kind="jerk")
    with pytest.raises(ParameterError, match="direct feed-through"):
        weighting_filter("Wj", "v", derivative=True, low_pass=False)
    with pytest.raises(ParameterError, match="> 0 N"):
        lumbar_peak_constraints(-1.0)
    cons = lumbar_peak_constraints(250.0, signals=["L5S1_axial_force"])
    assert cons[0].relative and (cons[0].lower, cons[0].upper) == (-250.0, 250.0)


def test_seat_value_needs_a_seat_problem():
    sc = default_road_scenario(duration=0.5)
    with pytest.raises(ParameterError, match="SEAT value needs a seat problem"):
        DesignProblem(plant=VehiclePassengerPlant(), variables={"k_f": (1e4, 1e5)},
                      scenarios=[sc], objective=SEATValue())
    with pytest.raises(ParameterError, match="SEAT value needs a seat problem"):
        DesignProblem(plant=_seat_plant(), variables={"c": (100.0, 4000.0)},
                      scenarios=[_short_scenario()], objective=SEATValue())
    with pytest.raises(ParameterError, match="lumbar load needs a plant with a passenger"):
        DesignProblem(plant=_seat_plant(), variables={"c": (100.0, 4000.0)},
                      scenarios=[_short_scenario()], objective=LumbarLoad())
    with pytest.raises(SignalError, match="unknown signal 'head_acc_q'"):
        DesignProblem(plant=PassengerPlant(), variables={"k_seat": (2e4, 2e5)},
                      scenarios=[Scenario("rest", np.linspace(0.0, 1.0, 11), np.zeros((11, 3)))],
                      objective=WeightedAcceleration({"head_acc_q": "Wk"}))


def test_sampled_metrics_need_a_uniform_run():
    from passenger_ocp.ocp import QuadraticObjective

    plant = _seat_plant()
    t = np.r_[np.linspace(0.0, 1.0, 401), np.linspace(1.01, 2.0, 100)]
    sc = Scenario("uneven", t, _bump(t), hold="spline")
    res = plant.simulate(sc, plant.p_nominal)
    with pytest.raises(SignalError, match="uniformly sampled"):
        WeightedAcceleration("seat_acc_z").evaluate(plant, res, plant.p_nominal, np.zeros(2))
    pb = DesignProblem(plant=plant, variables={"c": (100.0, 4000.0)}, scenarios=[sc],
                       objective=QuadraticObjective({"rel": 1.0}))
    m = design_metrics(pb, pb.verify())["uneven"]
    assert set(m) == {"aw", "vdv"}                       # no passenger, no seat base input
    assert m["aw"]["value"] is None and "uniformly sampled" in m["aw"]["error"]


@pytest.mark.slow
def test_frequency_domain_aw_multiplies_the_transfer_function_by_the_weighting():
    """FrequencyDomain's expected a_w (the weighting filter inside the linearized plant)
    against the sampled a_w of a 40 s exact nonlinear run on a realization of the road."""
    from passenger_ocp.ocp import FrequencyDomain, random_road_scenario
    from passenger_ocp.ocp.suspension import suspension_problem

    road = random_road_scenario("B", speed=15.0, duration=40.0, seed=2)
    pb = suspension_problem(scenarios=[road], objective=WeightedAcceleration("seat_acc_z"))
    tp = FrequencyDomain(frequencies=100).build(pb)
    fd = float(tp.evaluate(tp.w0).parts[0][0])
    td = pb.verify()[road.name].parts["aw"]
    assert fd == pytest.approx(td, rel=0.03)


# ------------------------------------------------------------------------------------------
# metrics as constraints
# ------------------------------------------------------------------------------------------
def _travel_vs_aw_problem(k0=4e4):
    """Minimize the seat's relative travel (wants a stiff seat) with a_w <= 2.3 m/s^2
    (wants a soft one): the bound is active."""
    from passenger_ocp.ocp import MetricConstraint, QuadraticObjective

    return DesignProblem(plant=_seat_plant(), variables={"k": (5e3, 6e4, k0)},
                         scenarios=[_short_scenario()],
                         objective=QuadraticObjective({"rel": 1.0}),
                         constraints=[MetricConstraint(WeightedAcceleration("seat_acc_z"),
                                                       upper=2.3)])


def _largest_feasible_stiffness(limit=2.3):
    """Bisection on the verified a_w(k) (increasing on 20..30 kN/m)."""
    plant, sc, aw = _seat_plant(), _short_scenario(), WeightedAcceleration("seat_acc_z")

    def a(k):
        p = plant.p_nominal.copy()
        p[0] = k
        return aw.evaluate(plant, plant.simulate(sc, p), p, np.zeros(2)).value

    lo, hi = 2e4, 3e4
    assert a(lo) < limit < a(hi)
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if a(mid) < limit else (lo, mid)
    return 0.5 * (lo + hi)


def _check_metric_constraint(r, k_star):
    assert r.success
    rep = r.constraints["aw_limit"]
    assert rep.satisfied and rep.signal == "aw" and rep.upper == 2.3
    aw = r.term("aw")                                  # the constrained metric, reported
    assert aw["verified"] <= 2.3 + rep.tolerance
    assert aw["optimizer"] == pytest.approx(2.3, rel=1e-3)         # active
    assert rep.verified_max == aw["verified"]
    assert r.parameters["k"] == pytest.approx(k_star, rel=0.01)
    assert r.objective["optimal_verified"] == pytest.approx(r.term("quadratic")["verified"])


def test_metric_constraint_holds_a_w_at_its_bound_single_shooting():
    r = solve(_travel_vs_aw_problem(), SingleShooting(), IpoptOptions(max_iter=100,
                                                                      print_level=0))
    _check_metric_constraint(r, _largest_feasible_stiffness())


@pytest.mark.slow
def test_metric_constraint_holds_a_w_at_its_bound_collocation():
    """From a feasible start (a_w(k) has a local minimum of about 2.38 m/s^2 near
    50 kN/m, above the bound: from k = 40 kN/m collocation's IPOPT ends there, locally
    infeasible)."""
    r = solve(_travel_vs_aw_problem(k0=1.5e4), Collocation(intervals=100),
              IpoptOptions(max_iter=100, print_level=0))
    _check_metric_constraint(r, _largest_feasible_stiffness())


def test_collocation_lifts_nonlinear_averages_into_variables():
    """An r.m.s. objective or constraint: the averages m = Q/T are NLP variables with
    their equations (otherwise the exact Hessian of sqrt(Q/T) is dense in every state)."""
    pb = _travel_vs_aw_problem()
    tp = Collocation(intervals=50).build(pb)
    assert tp.sizes["variables"] == 1 + 10 * 201 + 2       # k, the states, two averages
    ss = SingleShooting().build(pb)
    assert ss.sizes["variables"] == 1
    v_c, v_s = tp.evaluate(tp.w0), ss.evaluate(ss.w0)
    assert v_c.parts[0][1] == pytest.approx(v_s.parts[0][1], rel=0.02)
    assert tp.lbg[-1] == -np.inf and tp.ubg[-1] == pytest.approx(1.0)    # a_w / 2.3 <= 1


def test_metric_constraint_errors():
    from passenger_ocp.ocp import MetricConstraint

    with pytest.raises(ParameterError, match="not a weighted sum"):
        MetricConstraint(WeightedAcceleration() + VibrationDoseValue(), upper=1.0)
    with pytest.raises(ParameterError, match="needs a lower or an upper bound"):
        MetricConstraint(VibrationDoseValue())
    with pytest.raises(ParameterError, match="lower bound 2 is above"):
        MetricConstraint(WeightedAcceleration(), lower=2.0, upper=1.0)
    c = MetricConstraint(WeightedAcceleration(), upper=1.0, name="comfort_limit")
    assert c.name == "comfort_limit" and c.scale == 1.0
    with pytest.raises(ParameterError, match="used twice"):
        DesignProblem(plant=_seat_plant(), variables={"c": (100.0, 4000.0)},
                      scenarios=[_short_scenario()], constraints=[c, c],
                      objective=WeightedAcceleration())
    with pytest.raises(ParameterError, match="SEAT value needs a seat problem"):
        DesignProblem(plant=_seat_plant(), variables={"c": (100.0, 4000.0)},
                      scenarios=[_short_scenario()], objective=WeightedAcceleration(),
                      constraints=[MetricConstraint(SEATValue(), upper=1.0)])


# ------------------------------------------------------------------------------------------
# command line and TOML
# ------------------------------------------------------------------------------------------
def test_objective_table_builds_weighted_sums_of_metrics(tmp_path):
    from passenger_ocp.ocp import WeightedSum
    from passenger_ocp.ocp.cli import build_seat_problem_from_config, load_config

    toml = tmp_path / "seat.toml"
    toml.write_text('[design]\nvariables = ["k_seat"]\n[objective]\njoints = ["L5S1"]\n'
                    'index = 1.0\naw = 0.5\nlumbar = 0.01\n')
    pb = build_seat_problem_from_config(load_config(toml))
    assert isinstance(pb.objective, WeightedSum)
    assert pb.objective.labels() == ["index", "aw", "lumbar"]
    assert [w for w, _ in pb.objective.terms] == [1.0, 0.5, 0.01]
    assert pb.objective.terms[0][1].joints == ("L5S1",)
    one = build_seat_problem_from_config({"objective": {"vdv": 1.0}})
    assert isinstance(one.objective, VibrationDoseValue)
    with pytest.raises(ParameterError, match="valid keys|aw"):
        bad = tmp_path / "bad.toml"
        bad.write_text('[objective]\nawv = 1.0\n')
        load_config(bad)
    with pytest.raises(ParameterError, match="aw"):
        build_seat_problem_from_config({"objective": {"aw": -1.0}})


def test_objective_flag_replaces_the_metric_weights_and_rejects_a_seat_value_elsewhere(
        tmp_path, capsys):
    from passenger_ocp.ocp.cli import design_suspension_main

    code = design_suspension_main(["--objective", "seat", "--variables", "k_f",
                                   "--output", str(tmp_path / "o"), "--quiet"])
    assert code == 3
    assert "SEAT value needs a seat problem" in capsys.readouterr().err


@pytest.mark.slow
def test_design_seat_cli_minimizes_aw_and_reports_every_metric(tmp_path):
    import json

    from passenger_ocp.ocp.cli import design_seat_main

    out = tmp_path / "aw"
    code = design_seat_main(["--variables", "k_seat,b_seat", "--objective", "aw",
                             "--duration", "1.2", "--no-plots", "--output", str(out),
                             "--quiet"])
    assert code == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["success"] is True and set(s["terms"]) == {"aw"}
    scen = s["scenarios"][0]["name"]
    for which in ("initial", "optimal"):
        m = s["metrics"][which][scen]
        assert {k: v["unit"] for k, v in m.items()} == {
            "index": "J", "aw": "m/s^2", "vdv": "m/s^1.75", "seat": "1", "lumbar": "N"}
    assert s["metrics"]["optimal"][scen]["aw"]["value"] == pytest.approx(
        s["objective"]["optimal_verified"], rel=1e-12)
    assert s["metrics"]["optimal"][scen]["aw"]["value"] < \
        s["metrics"]["initial"][scen]["aw"]["value"]
