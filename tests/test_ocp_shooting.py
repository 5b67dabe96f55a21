"""Single shooting with CVODES sensitivities, and the automatic choice of a transcription.

Known answers: the single-DOF seat of ``test_ocp_framework`` (optimal damping found by
brute force with scipy, independently of CasADi) must be reached by single shooting,
its derivatives must match finite differences of its own functions, and on the seat
design single shooting and collocation, two independent transcriptions, must reach the
same verified optimum with the travel limit verified.
"""

import math

import casadi as ca
import numpy as np
import pytest
from test_ocp_framework import WR, brute_force_damping, sdof_plant, sine_scenario

from passenger_ocp.errors import ParameterError
from passenger_ocp.ocp import (Collocation, DesignProblem, FrequencyDomain, IpoptOptions,
                               PathConstraint, QuadraticObjective, SingleShooting,
                               choose_transcription, random_road_scenario, seat_problem,
                               solve, suspension_problem)
from passenger_ocp.ocp.auto import AUTO_MAX_DESIGN_VARIABLES, AUTO_MAX_HORIZON
from passenger_ocp.ocp.cli import _transcription


@pytest.fixture(scope="module")
def plant():
    return sdof_plant()


def sdof_problem(plant, variables=None, constraints=()):
    return DesignProblem(plant=plant, variables=variables or {"c": (0.2, 20.0)},
                         scenarios=[sine_scenario()],
                         objective=QuadraticObjective({"acc": 1.0, "rel": WR}),
                         constraints=constraints)


@pytest.fixture(scope="module")
def known():
    return brute_force_damping()


@pytest.fixture(scope="module")
def shot(plant):
    pb = sdof_problem(plant)
    return {"rootfinder": solve(pb, SingleShooting()),
            "equations": solve(pb, SingleShooting(equilibrium="equations")),
            "exact": solve(pb, SingleShooting(hessian="exact")),
            "collocation": solve(pb, Collocation(intervals=80, degree=3))}


# ---- options -----------------------------------------------------------------------------
@pytest.mark.parametrize("kw, bad", [
    ({"hessian": "newton"}, "newton"),
    ({"hessian": "gauss-newton"}, "gauss-newton"),
    ({"equilibrium": "guess"}, "guess"),
    ({"rtol": 0.0}, "0.0"),
    ({"rtol": 2.0}, "2.0"),
    ({"atol": "1e-8"}, "1e-8"),
    ({"rtol": True}, "True"),
    ({"output_step": -0.01}, "-0.01"),
    ({"max_step": 0.0}, "0.0"),
    ({"max_step": float("nan")}, "nan"),
    ({"second_order_correction": 1}, "1"),
    ({"acceptable_iter": 0}, "0"),
])
def test_bad_options_name_the_value(kw, bad):
    with pytest.raises(ParameterError, match=bad):
        SingleShooting(**kw)


def test_bad_transcription_argument(plant):
    with pytest.raises(ParameterError, match="'fastest'"):
        solve(sdof_problem(plant), "fastest")
    with pytest.raises(ParameterError, match="auto"):
        choose_transcription("not a problem")


# ---- the NLP: variables, grid and derivatives ------------------------------------------------
def test_nlp_has_only_the_design_and_constraints_on_the_output_grid(plant):
    pb = sdof_problem(plant, constraints=[PathConstraint("rel", lower=-0.3, upper=0.0)])
    tp = SingleShooting().build(pb)
    n = pb.scenarios[0].t.size
    assert tp.sizes["variables"] == 1 and tp.sizes["equilibrium"] == 0
    assert tp.sizes["output_points_per_scenario"] == [n]
    assert tp.nlp["g"].numel() == n                    # one row per output point
    assert tp.backoff_rows[("sine", "rel")].rows.size == n
    tq = SingleShooting(equilibrium="equations", output_step=0.01).build(pb)
    assert tq.sizes["variables"] == 3 and tq.sizes["equilibrium"] == 2
    assert tq.sizes["output_points_per_scenario"] == [401]
    # the equilibrium equations come first, then the 401 constraint rows
    assert tq.nlp["g"].numel() == 2 + 401


def test_derivatives_match_finite_differences(plant):
    # gradient of the objective and Jacobian of the constraints (through the forward
    # sensitivities, the equilibrium rootfinder and the cache) against central
    # differences of the same functions (the CVODES step bounded by the sample spacing, so
    # that the differences do not see step-size changes)
    pb = sdof_problem(plant, variables={"c": (0.2, 20.0), "k": (40.0, 200.0)},
                      constraints=[PathConstraint("rel", lower=-0.3, upper=0.0)])
    tp = SingleShooting(rtol=1e-10, atol=1e-12, max_step=1e-3).build(pb)
    fg = ca.Function("fg", [tp.nlp["x"]], [tp.nlp["f"], tp.nlp["g"]])
    jac = ca.Function("derivatives", [tp.nlp["x"]],
                      [ca.gradient(tp.nlp["f"], tp.nlp["x"]),
                       ca.jacobian(tp.nlp["g"], tp.nlp["x"])])
    w0 = tp.w0 + np.array([0.3, -0.2])
    grad, J = (np.asarray(v) for v in jac(w0))
    h = 1e-4
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        fp, gp = (np.asarray(v) for v in fg(w0 + e))
        fm, gm = (np.asarray(v) for v in fg(w0 - e))
        assert grad[i, 0] == pytest.approx((fp - fm).item() / (2 * h), rel=1e-6)
        np.testing.assert_allclose(J[:, i], ((gp - gm) / (2 * h)).ravel(), rtol=1e-4,
                                   atol=1e-6 * np.abs(J[:, i]).max())
    # each design point is integrated once (w0 and four differences), with
    # sensitivities once (the gradient and the Jacobian share them)
    st = tp.cache.stats()
    assert st["n_sensitivities"] == 1 and st["n_evaluations"] == 5


# ---- known answer ------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("which", ["rootfinder", "equations", "exact"])
def test_known_optimal_damping(shot, known, which):
    c_star, J_star = known
    r = shot[which]
    assert r.success and r.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert r.parameters["c"] == pytest.approx(c_star, rel=1e-3)
    assert r.objective["optimal_verified"] == pytest.approx(J_star, rel=1e-4)
    # the NLP's objective is an integration of the design itself: it equals the verified
    # one up to the integrator tolerance
    assert r.objective["optimal_optimizer"] == pytest.approx(r.objective["optimal_verified"],
                                                             rel=1e-5)


@pytest.mark.slow
def test_agrees_with_collocation(shot):
    a, b = shot["collocation"], shot["rootfinder"]
    assert b.parameters["c"] == pytest.approx(a.parameters["c"], rel=1e-3)
    assert b.objective["optimal_verified"] == pytest.approx(a.objective["optimal_verified"],
                                                            rel=1e-6)
    # equations or rootfinder: the same NLP, solved to IPOPT's acceptable tolerance (the
    # objective is flat at the optimum: 1e-5 in the gradient is ~1e-5 in c)
    assert shot["equations"].parameters["c"] == pytest.approx(b.parameters["c"], rel=1e-4)
    assert shot["equations"].objective["optimal_verified"] == pytest.approx(
        b.objective["optimal_verified"], rel=1e-8)


@pytest.mark.slow
def test_trajectory_grids(shot):
    r = shot["rootfinder"]
    t, rel = r.sample("rel", grid="integrator")
    tv, relv = r.sample("rel")
    assert t.size == tv.size == 4001
    # the NLP's own integration (rtol 1e-6) against the verification (1e-8): same model
    # here, so they differ by the NLP's integration error only
    np.testing.assert_allclose(rel, relv, atol=1e-5 * np.abs(relv).max())
    tc, _ = r.sample("rel", grid="control")
    assert tc.tolist() == [0.0, 4.0]
    st = r.stats["single_shooting"]
    assert st["n_sensitivities"] <= r.iterations + 2
    assert st["n_failures"] == 0


@pytest.mark.slow
def test_path_constraint_holds_on_the_verified_run(plant):
    # a travel limit that binds (the collocation test of the same limit needs refinement
    # points or a back-off): single shooting checks it on the verification's own grid
    pb = sdof_problem(plant, variables={"c": (0.2, 20.0), "k": (40.0, 200.0)},
                      constraints=[PathConstraint("rel", lower=-0.006, upper=0.006,
                                                  relative=True)])
    r = solve(pb, SingleShooting())
    c = r.constraints[0]
    assert r.success and c.satisfied
    assert c.verified_max == pytest.approx(0.006, abs=1e-6) or \
        c.verified_min == pytest.approx(-0.006, abs=1e-6)          # it binds
    assert max(c.optimizer_max - 0.006, -0.006 - c.optimizer_min) <= 1e-8
    assert r.backoff == {}


# ---- the seat design: two transcriptions, one optimum ------------------------------------------
@pytest.fixture(scope="module")
def seat_pair():
    pb = seat_problem()
    opts = IpoptOptions(max_iter=200)
    return solve(pb, SingleShooting(), opts), solve(pb, Collocation(intervals=50), opts)


@pytest.mark.slow
def test_seat_design_same_verified_optimum_as_collocation(seat_pair):
    ss, co = seat_pair
    assert ss.success and co.success
    # the same local optimum (the problem has others at 1.376e-3 and 1.60e-3 J): the
    # verified indices agree to 0.1 %, the design to a few percent
    assert ss.objective["optimal_verified"] == pytest.approx(co.objective["optimal_verified"],
                                                             rel=1e-3)
    for k in ("k_seat", "k_backrest_lumbar", "k_backrest_thoracic"):
        assert ss.parameters[k] == pytest.approx(co.parameters[k], rel=5e-3)
    for k in ("b_seat", "b_backrest_lumbar", "b_backrest_thoracic"):
        assert ss.parameters[k] == pytest.approx(co.parameters[k], rel=5e-2)
    (c,) = ss.constraints
    assert c.satisfied and 0.0 <= c.verified_min and c.verified_max <= 0.02 + c.tolerance
    assert c.verified_max > 0.0199                       # the travel limit binds
    assert ss.equilibrium["mismatch"] < 1e-9
    # the NLP integrates the smooth model: it matches the exact re-simulation closely
    assert ss.objective["optimal_optimizer"] == pytest.approx(
        ss.objective["optimal_verified"], rel=1e-3)
    st = ss.stats["single_shooting"]
    assert st["n_failures"] == 0 and st["n_sensitivities"] <= ss.iterations + 2


# ---- the automatic choice ----------------------------------------------------------------------
def test_auto_rule(plant):
    assert isinstance(choose_transcription(seat_problem()), SingleShooting)
    assert isinstance(choose_transcription(sdof_problem(plant)), SingleShooting)
    many = seat_problem(include=("mass", "recline"),
                        variables={"k_seat": (20e3, 200e3), "b_seat": (200.0, 4000.0),
                                   "k_backrest_lumbar": (5e3, 8e4),
                                   "b_backrest_lumbar": (50.0, 2e3),
                                   "k_backrest_thoracic": (5e3, 8e4),
                                   "b_backrest_thoracic": (50.0, 2e3),
                                   "k_axial_neck": (1e5, 1e6)})
    assert len(many.variables) > AUTO_MAX_DESIGN_VARIABLES
    assert isinstance(choose_transcription(many), Collocation)
    long = seat_problem(scenarios=[sine_scenario_long()])
    assert long.scenarios[0].duration > AUTO_MAX_HORIZON
    assert isinstance(choose_transcription(long), Collocation)
    rr = suspension_problem(scenarios=[random_road_scenario("B", speed=15.0, duration=8.0)])
    assert isinstance(choose_transcription(rr), FrequencyDomain)
    # the command line: auto by default, collocation when a grid is given
    pb = seat_problem()
    assert isinstance(_transcription({}, pb), SingleShooting)
    assert isinstance(_transcription({"intervals": 30}, pb), Collocation)
    assert isinstance(_transcription({"transcription": "single_shooting"}, pb), SingleShooting)
    with pytest.raises(ParameterError, match="simplex"):
        _transcription({"transcription": "simplex"}, pb)


def sine_scenario_long():
    from passenger_ocp.ocp import base_velocity_scenario

    t = np.linspace(0.0, 12.0, 1201)
    return base_velocity_scenario("long", t, heave=0.05 * np.sin(2 * math.pi * 2.0 * t),
                                  cruise=-10.0 + 0.0 * t)


@pytest.mark.slow
def test_compiled_dynamics_same_optimum(shot, plant, tmp_path, monkeypatch):
    # the C-compiled dynamics and integrand (a fresh cache: compiled here) reach the
    # optimum of the virtual machine's
    from passenger_ocp import compiled as comp

    if comp.compiler() is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("PASSENGER_OCP_CACHE", str(tmp_path))
    r = solve(sdof_problem(plant), SingleShooting(compiled=True))
    ref = shot["rootfinder"]
    assert r.success
    assert r.parameters["c"] == pytest.approx(ref.parameters["c"], rel=1e-6)
    assert r.objective["optimal_verified"] == pytest.approx(ref.objective["optimal_verified"],
                                                            rel=1e-10)
    assert any(p.suffix == ".so" for p in tmp_path.iterdir())


def test_compiled_auto_rule(plant, monkeypatch):
    # 'auto' compiles the passenger plants (83+ states) when a C compiler exists, never the
    # small ODE plants; a bool is taken as given; anything else is a clear error
    from passenger_ocp import compiled as comp
    from passenger_ocp.ocp import PassengerPlant
    from passenger_ocp.ocp.shooting import AUTO_COMPILE_MIN_STATES

    passenger = PassengerPlant()
    assert plant.nx < AUTO_COMPILE_MIN_STATES <= passenger.nx
    auto = SingleShooting()
    assert auto.compiled == "auto"
    assert auto.compiles(plant) is False
    assert auto.compiles(passenger) is (comp.compiler() is not None)
    monkeypatch.setattr(comp, "compiler", lambda: None)
    assert auto.compiles(passenger) is False
    assert SingleShooting(compiled=True).compiles(plant) is True
    assert SingleShooting(compiled=False).compiles(passenger) is False
    with pytest.raises(ParameterError, match="'yes'"):
        SingleShooting(compiled="yes")
    with pytest.raises(ParameterError, match="compiled"):
        SingleShooting(compiled=1)
