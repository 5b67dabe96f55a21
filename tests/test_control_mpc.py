"""Linear MPC (passenger_ocp.control.mpc): without active constraints it is the discrete
LQR of its reduced model (QP solvers against the Riccati equation); in the nonlinear closed
loop over a bump it holds the force and stroke limits that the unconstrained law
violates; bad limits and infeasible QPs give clear errors."""

import control
import numpy as np
import pytest

import vehicle
from passenger_ocp import PassengerModel
from passenger_ocp.control import (
    balancing_projection,
    control_plant,
    export_c,
    mpc,
    simulate_closed_loop,
)
from passenger_ocp.coupling import CoupledModel
from passenger_ocp.errors import ParameterError, SignalError, SolverError

OUTS = ["passenger_seat_acc_z", "body_acc_z", "body_acc_pitch", "wheel_acc_f", "wheel_acc_r",
        "susp_travel_f", "susp_travel_r", "passenger_cushion_q", "tyre_load_dyn_f",
        "tyre_load_dyn_r"]
PERF = {"passenger_seat_acc_z_w": 0.2, "susp_travel_f": 0.02, "susp_travel_r": 0.02,
        "passenger_cushion_q": 0.005, "tyre_load_dyn_f": 500.0, "tyre_load_dyn_r": 500.0}
CONTROLS = ["front_force", "rear_force", "seat_force"]


@pytest.fixture(scope="module")
def wplant():
    c = CoupledModel(vehicle.HalfCar(actuators=("front", "rear")),
                     PassengerModel(actuators=("seat",)), coupling="two-way")
    p = control_plant(c, disturbances=["road_z_f", "road_z_r"], controls=CONTROLS,
                      outputs=OUTS, speed=20.0)
    return p.weighted(["passenger_seat_acc_z"])


@pytest.mark.parametrize("solver, formulation", [("hpipm", "sparse"), ("daqp", "condensed"),
                                                 ("qpoases", "condensed")])
def test_unconstrained_mpc_is_the_discrete_lqr(solver, formulation, wplant):
    K = mpc(wplant, performance=PERF, control_weight=100.0, sample_time=0.02, horizon=2.0,
            solver=solver, formulation=formulation)
    law = K.step
    assert law.horizon == 100 and K.sys.dt == 0.02
    r = K.report
    assert r["order"] < r["full_order"] and r["error_bound"] <= 0.02 * r["hsv"][0]
    # independent: python-control's discrete Riccati solution on the same model and weights
    Kd, _, _ = control.dlqr(law.Ad, law.Bd, law.Q, law.R, law.N)
    rng = np.random.default_rng(5)
    for _ in range(5):
        xr = 1e-4 * rng.standard_normal(law.Ad.shape[0])     # far from every limit
        u, st = law.solve(xr)
        assert np.max(np.abs(u)) < 0.5 * min(law.force_limits.values())
        np.testing.assert_allclose(u[0], -Kd @ xr, rtol=1e-7,
                                   atol=1e-7 * np.max(np.abs(Kd @ xr)))
    # the projection is a balanced truncation: W^T T = I
    T, W, hsv = balancing_projection(np.asarray(wplant.sys.A), np.asarray(wplant.sys.B),
                                     np.asarray(wplant.sys.C), 12)
    np.testing.assert_allclose(W.T @ T, np.eye(12), atol=1e-8)
    assert np.all(np.diff(hsv) <= 0)


@pytest.mark.slow
def test_mpc_holds_force_and_stroke_limits_in_the_nonlinear_closed_loop(wplant):
    """A 3 cm bump at 20 m/s: the unconstrained law (the discrete LQR, run as a sampled
    linear controller) needs more than 200 N of seat force and 3 mm of seat travel; the MPC
    with those limits keeps both, and its force commands never exceed the limits."""
    limits = {"front_force": 800.0, "rear_force": 800.0, "seat_force": 200.0}
    K = mpc(wplant, performance=PERF, control_weight=100.0, solver="daqp",
            force_limits=limits, stroke_limits={"seat_force": 0.003},
            solver_options={"print_time": False})
    free = type(K)(K.sys, K.measurements, K.controls, "dlqr", {}, K.plant)
    road = vehicle.CosineBump(start=5.0, length=1.0, height=0.03)
    runs = {k.name: simulate_closed_loop(k, road, t_end=1.5, dt=0.005) for k in (free, K)}
    f, m = runs["dlqr"], runs["mpc"]
    assert f.command["passenger_seat_force"] > 1.5 * 200.0
    assert f.travel["passenger_seat_force"] > 1.1 * 0.003
    for c, F in limits.items():
        name = ("passenger_" if c == "seat_force" else "vehicle_") + c
        assert m.command[name] <= F * (1 + 1e-9)
        # the actuators (1000 N, 4000 N) do not saturate: applied = commanded
        np.testing.assert_allclose(m.response[name.replace("_force", "_actuator_force")],
                                   m.response[name], rtol=0, atol=1e-9)
    assert m.command["passenger_seat_force"] > 0.999 * 200.0          # the limit is active
    assert m.travel["passenger_seat_force"] <= 0.003
    assert m.success, m.messages
    assert K.step.timing["calls"] == 75
    assert m.response.stats["samples"] == 75


def test_sampled_unconstrained_mpc_equals_the_linear_discrete_controller(wplant):
    """The same nonlinear run with the MPC (no constraint active) and with its linear
    unconstrained law: identical commands (QP solver against matrix products)."""
    K = mpc(wplant, performance=PERF, control_weight=100.0, solver="hpipm")
    free = type(K)(K.sys, K.measurements, K.controls, "dlqr", {}, K.plant)
    road = vehicle.CosineBump(start=2.0, length=1.0, height=0.005)
    a = simulate_closed_loop(K, road, t_end=0.4, dt=0.01, compiled=False)
    b = simulate_closed_loop(free, road, t_end=0.4, dt=0.01)
    for c in a.command:
        assert a.command[c] > 1.0
        np.testing.assert_allclose(a.response[c], b.response[c], rtol=1e-7,
                                   atol=1e-7 * a.command[c])


def test_mpc_errors(wplant):
    with pytest.raises(ParameterError, match="infeasible: its actuator saturates at 1000"):
        mpc(wplant, performance=PERF, force_limits={"seat_force": 1500.0})
    with pytest.raises(ParameterError, match="stroke limit of 'passenger_seat_force' must be > 0"):
        mpc(wplant, performance=PERF, stroke_limits={"seat_force": 0.0})
    with pytest.raises(ParameterError, match="whole number"):
        mpc(wplant, performance=PERF, sample_time=0.03, horizon=1.0)
    with pytest.raises(ParameterError, match="solver must be one of"):
        mpc(wplant, performance=PERF, solver="gurobi")
    with pytest.raises(ParameterError, match="hpipm solves the sparse"):
        mpc(wplant, performance=PERF, solver="hpipm", formulation="condensed")
    with pytest.raises(ParameterError, match=r"order must be an integer in \[1, "):
        mpc(wplant, performance=PERF, order=500)
    with pytest.raises(SignalError, match="not a control"):
        mpc(wplant, performance=PERF, stroke_limits={"body_acc_z": 0.01})
    c = CoupledModel(vehicle.HalfCar(actuators=("front", "rear")),
                     PassengerModel(actuators=("seat",)), coupling="two-way")
    p = control_plant(c, disturbances=["road_z_f"], controls=["seat_force"],
                      outputs=["passenger_seat_acc_z"], speed=20.0).weighted(
        ["passenger_seat_acc_z"])
    with pytest.raises(SignalError, match="passenger_cushion_q.*add it to outputs"):
        mpc(p, performance={"passenger_seat_acc_z_w": 0.2})
    K = mpc(wplant, performance=PERF, control_weight=100.0, order=10, solver="daqp",
            force_limits={"seat_force": 10.0}, stroke_limits={"seat_force": 1e-4})
    # from a state whose predicted seat travel leaves 0.1 mm faster than 10 N can stop it
    with pytest.raises(SolverError, match="cannot hold the stroke limits"):
        K.step.solve(1e3 * np.ones(K.step.Ad.shape[0]))
    # closed form: dx/dt = -x + u, y = x per channel has Gramians I/2, hsv 1/2
    T, W, hsv = balancing_projection(-np.eye(2), np.eye(2), np.eye(2), 1)
    np.testing.assert_allclose(hsv, [0.5, 0.5])
    with pytest.raises(ParameterError, match="stable system"):
        balancing_projection(np.eye(2), np.eye(2), np.eye(2), 1)
    with pytest.raises(ParameterError, match="no linear state-space law"):
        export_c(K, "/tmp/never_written")
    with pytest.raises(ParameterError, match="sampled"):
        from passenger_ocp.control import closed_loop
        closed_loop(wplant, K)


def test_move_blocking_holds_the_input_over_each_block(wplant):
    """Blocks of one stage reproduce the unblocked MPC (the discrete LQR); longer blocks
    hold the input constant over each block."""
    K1 = mpc(wplant, performance=PERF, control_weight=100.0, solver="daqp",
             move_blocks=[1] * 100)
    Kd, _, _ = control.dlqr(K1.step.Ad, K1.step.Bd, K1.step.Q, K1.step.R, K1.step.N)
    xr = 1e-4 * np.random.default_rng(2).standard_normal(K1.step.Ad.shape[0])
    u1, _ = K1.step.solve(xr)
    np.testing.assert_allclose(u1[0], -Kd @ xr, rtol=1e-7, atol=1e-7 * np.max(np.abs(Kd @ xr)))
    blocks = [1, 1, 2, 4, 8, 16, 68]
    Kb = mpc(wplant, performance=PERF, control_weight=100.0, solver="qpoases",
             move_blocks=blocks)
    ub, _ = Kb.step.solve(xr)
    edges = np.cumsum([0] + blocks)
    for a, b in zip(edges[:-1], edges[1:]):
        np.testing.assert_array_equal(ub[a:b], np.broadcast_to(ub[a], (b - a, 3)))
    with pytest.raises(ParameterError, match="summing to the 100 stages"):
        mpc(wplant, performance=PERF, solver="daqp", move_blocks=[1, 2])
    with pytest.raises(ParameterError, match="needs formulation='condensed'"):
        mpc(wplant, performance=PERF, solver="hpipm", move_blocks=[100])
