"""Population-robust design: the seat for several passengers, each scored with its own
index weights; the worst case is no worse than under the nominal passenger's optimum."""

import numpy as np
import pytest

from passenger_ocp.errors import ParameterError
from passenger_ocp.model import PassengerModel
from passenger_ocp.ocp import seat_problem, solve
from passenger_ocp.ocp.robust import AGGREGATES, RobustResult, passenger_problems, robust_design
from passenger_ocp.comfort.index import comfort_weights
from passenger_ocp.variants import population_variant, sample_uncertainty

PASSENGERS = ["female_5th", "reference", "male_95th"]


def small_seat(travel_limit=0.02):
    return seat_problem(variables=["k_seat", "b_seat"], travel_limit=travel_limit)


def test_each_passenger_keeps_its_own_model_and_weights():
    pbs = passenger_problems(small_seat(), PASSENGERS)
    assert list(pbs) == PASSENGERS
    w = {n: comfort_weights(pb.plant.passenger) for n, pb in pbs.items()}
    # stiffness weights k/2 scale with the body mass (scaling law k ~ m)
    ratio = w["male_95th"]["L5S1_axial"] / w["female_5th"]["L5S1_axial"]
    m = {n: population_variant(n).body_mass for n in ("male_95th", "female_5th")}
    assert ratio == pytest.approx(m["male_95th"] / m["female_5th"], rel=1e-9)
    samples, _ = sample_uncertainty(cov=0.2, n=2, seed=3)
    pbs = passenger_problems(small_seat(), {"a": samples[0], "b": PassengerModel(samples[1])})
    assert set(pbs) == {"a", "b"}


def test_bad_input():
    with pytest.raises(ParameterError, match="aggregate"):
        robust_design(small_seat(), PASSENGERS, aggregate="median")
    with pytest.raises(ParameterError, match="unknown population variant"):
        robust_design(small_seat(), ["giant"])
    with pytest.raises(ParameterError, match="weights"):
        robust_design(small_seat(), PASSENGERS, weights={"reference": 1.0})
    with pytest.raises(ParameterError, match="k must be"):
        robust_design(small_seat(), PASSENGERS, aggregate="mean_std", k=-1.0)
    with pytest.raises(ParameterError, match="twice"):
        passenger_problems(small_seat(), ["reference", "reference"])
    assert AGGREGATES == ("mean", "mean_std", "worst")


@pytest.fixture(scope="module")
def nominal():
    return solve(small_seat(), "auto")


@pytest.mark.slow
def test_worst_case_design_is_no_worse_for_the_worst_passenger():
    # a travel limit that the nominal optimum meets for every passenger, so that it is a
    # feasible point of the worst-case problem
    pb = small_seat(travel_limit=0.05)
    nominal = solve(pb, "auto")
    r = robust_design(pb, PASSENGERS, aggregate="worst")
    print(r.summary())
    assert isinstance(r, RobustResult) and r.success
    at_nominal = r.evaluate(nominal.parameters)
    for pbi in r.problems.values():
        run = next(iter(pbi.verify(nominal.parameters).values()))
        assert run.result["cushion_q"].max() <= 0.05
    name, worst = r.worst
    assert name == "male_95th"
    assert worst <= max(at_nominal.values()) * (1 + 1e-6)
    assert r.objective["verified"] == pytest.approx(worst, rel=1e-12)
    # the verified per-passenger values are each passenger's own verification
    for n, pbi in r.problems.items():
        assert r.per_passenger[n] == pytest.approx(pbi.verify(r.parameters).total, rel=1e-9)
    assert all(reps.satisfied for reps in r.constraints.values())


@pytest.mark.slow
def test_nominal_optimum_is_infeasible_for_the_heavy_passenger(nominal):
    # with the default 20 mm limit the nominal optimum (limit active for the reference
    # passenger) sags the 95th-percentile male's cushion past it: the robust design must
    # be stiffer, and its worst case is then above the nominal design's (infeasible) one
    heavy = passenger_problems(small_seat(), ["male_95th"])["male_95th"]
    run = heavy.verify(nominal.parameters)
    q = next(iter(run.values())).result["cushion_q"]
    assert q.max() > 0.02
    r = robust_design(small_seat(), PASSENGERS, aggregate="worst")
    assert r.success and r.parameters["k_seat"] > nominal.parameters["k_seat"]
    assert r.constraints["male_95th"].satisfied


@pytest.mark.slow
def test_mean_and_mean_std_designs(nominal):
    wts = {"female_5th": 1.0, "reference": 2.0, "male_95th": 1.0}
    rm = robust_design(small_seat(), PASSENGERS, aggregate="mean", weights=wts)
    rs = robust_design(small_seat(), PASSENGERS, aggregate="mean_std", k=2.0, weights=wts,
                       transcription="auto", options=None)
    assert rm.success and rs.success
    assert rm.weights["reference"] == pytest.approx(0.5)
    for r in (rm, rs):
        vals = np.array([r.per_passenger[n] for n in PASSENGERS])
        w = np.array([0.25, 0.5, 0.25])
        mean = float(w @ vals)
        expect = mean if r.aggregate == "mean" else mean + 2.0 * float(
            np.sqrt(w @ (vals - mean) ** 2))
        assert r.objective["verified"] == pytest.approx(expect, rel=1e-12)
    # each design is (locally) best for its own aggregate
    mean_of = lambda d: 0.25 * d["female_5th"] + 0.5 * d["reference"] + 0.25 * d["male_95th"]
    assert mean_of(rm.per_passenger) <= mean_of(rs.per_passenger) * (1 + 1e-4)
    assert rm.to_dict()["aggregate"] == "mean"
