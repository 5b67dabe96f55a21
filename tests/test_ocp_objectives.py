"""Objectives that express themselves, and the structure of the optimal-control package."""

import ast
import dataclasses
import pathlib

import casadi as ca
import numpy as np
import pytest

from passenger_ocp.errors import ParameterError
from passenger_ocp.ocp import (ComfortObjective, DesignProblem, OdePlant, QuadraticObjective,
                               Scenario, TravelTime, WeightedSum, random_road_scenario)

OCP = pathlib.Path(__file__).resolve().parents[1] / "passenger_ocp" / "ocp"


def _sibling_imports(path):
    """Modules of passenger_ocp.ocp imported anywhere in ``path`` (top level or inside
    functions), except type-only imports (``if TYPE_CHECKING:`` blocks, never executed)."""
    tree = ast.parse(path.read_text())
    type_only = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) \
                and node.test.id == "TYPE_CHECKING":
            type_only.update(id(n) for b in node.body for n in ast.walk(b))
    out = set()
    for node in ast.walk(tree):
        if id(node) in type_only:
            continue
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                out.add(node.module.split(".")[0])
            else:
                out.update(a.name for a in node.names)
    return out


def test_no_module_of_the_ocp_package_imports_one_that_imports_it_back():
    graph = {p.stem: _sibling_imports(p) for p in OCP.glob("*.py") if p.stem != "__init__"}
    for a, deps in graph.items():
        for b in deps:
            assert a not in graph.get(b, set()), f"{a} and {b} import each other"
    assert "problem" not in graph["plants"] and "objectives" not in graph["plants"]


def _sdof():
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    p = ca.SX.sym("p", 3)
    acc = (-p[0] * x[0] - p[1] * (x[1] - u[0])) / p[2]
    f = ca.Function("f", [x, u, p], [ca.vertcat(x[1] - u[0], acc)])
    y = ca.Function("y", [x, u, p], [acc])
    return OdePlant(f, ["rel", "vel"], ["base_vel"], ["k", "c", "m"], [100.0, 2.0, 1.0],
                    outputs=y, output_names=["acc"], parameter_kinds={"c": "nonneg"})


def test_weighted_sum_is_the_weighted_sum_of_its_terms_in_the_nlp_and_on_a_run():
    plant = _sdof()
    t = np.linspace(0.0, 2.0, 401)
    sc = Scenario("sine", t, 0.1 * np.sin(2 * np.pi * 1.5 * t))
    a, b = QuadraticObjective({"acc": 1.0}), QuadraticObjective({"rel": 1.0}, reference="zero")
    cost = 2.0 * a + 0.5 * b
    assert isinstance(cost, WeightedSum) and cost.labels() == ["quadratic", "quadratic#2"]
    pb = DesignProblem(plant=plant, variables={"c": (0.5, 5.0)}, scenarios=[sc], objective=cost)
    p = pb.initial_parameters()
    x_eq = plant.equilibrium_state(p)
    res = plant.simulate(sc, p)
    va, vb, vc = (o.evaluate(plant, res, p, x_eq) for o in (a, b, cost))
    assert vc.value == pytest.approx(2.0 * va.value + 0.5 * vb.value, rel=1e-14)
    assert vc.parts == {"quadratic": va.value, "quadratic#2": vb.value}
    # the NLP integrand: one quadrature per term, value = the weighted sum of the averages
    ex = cost.expression(plant)
    assert ex.nq == 2 and ex.least_squares
    m = np.array([3.0, 4.0])
    assert ex.value(m, 2.0) == pytest.approx(2.0 * 3.0 + 0.5 * 4.0)
    assert [f(m, 2.0) for _, f in ex.parts] == [3.0, 4.0]
    xs = np.array([0.01, -0.2])
    th = p
    r = np.asarray(ex.reference(x_eq, th)).ravel()
    L, _, e = (np.asarray(v).ravel() for v in ex.integrand(xs, [0.05], th, r))
    La, _, _ = (np.asarray(v).ravel() for v in a.expression(plant).integrand(
        xs, [0.05], th, r[:1]))
    assert L[0] == pytest.approx(La[0], rel=1e-14) and L[1] == pytest.approx(xs[0] ** 2)
    assert np.sum(e ** 2) == pytest.approx(2.0 * L[0] + 0.5 * L[1], rel=1e-12)


def test_travel_time_is_the_horizon():
    plant = _sdof()
    t = np.linspace(0.0, 2.0, 201)

    class Run:
        pass

    run = Run()
    run.t = t
    v = TravelTime().evaluate(plant, run, None, None, window=(0.5, 1.75))
    assert v.value == 1.25 and v.parts == {"travel_time": 1.25}
    ex = TravelTime().expression(plant)
    assert ex.nq == 0 and ex.value(np.zeros(0), 7.5) == 7.5 and not ex.least_squares


@pytest.mark.parametrize("bad, match", [
    (((-1.0, QuadraticObjective({"acc": 1.0})),), ">= 0"),
    (((0.0, QuadraticObjective({"acc": 1.0})),), "positive weight"),
    (((1.0, "index"),), "adds Objectives"),
    ((), "positive weight"),
])
def test_weighted_sum_validation(bad, match):
    with pytest.raises(ParameterError, match=match):
        WeightedSum(bad)


def test_comfort_objective_needs_a_passenger():
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ParameterError, match="no passenger"):
        DesignProblem(plant=_sdof(), variables={"c": (1, 10)}, scenarios=[Scenario("s", t, t)],
                      objective=ComfortObjective() + TravelTime())


def test_road_spectrum_is_a_field_and_survives_replace():
    sc = random_road_scenario("B", speed=15.0, duration=4.0, seed=2, settle=1.0)
    assert sc.spectrum is not None and sc.spectrum.road_class == "B"
    moved = dataclasses.replace(sc, weight=2.0)
    assert moved.spectrum == sc.spectrum and moved.weight == 2.0
    with pytest.raises(ParameterError, match="RoadSpectrum"):
        dataclasses.replace(sc, spectrum="class B")
