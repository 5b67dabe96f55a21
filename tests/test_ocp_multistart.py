"""Multi-start: start points, grouping into distinct optima, failures, the seat problem's
known local optima (slow)."""

import numpy as np
import pytest

from passenger_ocp.errors import InputShapeError, ParameterError
from passenger_ocp.ocp import IpoptOptions, SingleShooting, seat_problem
from passenger_ocp.ocp.multistart import (LocalOptimum, MultiStartResult, StartRun,
                                          multi_start, solve_many, start_points, with_initial)

from test_ocp_framework import brute_force_damping, sdof_plant
from test_ocp_shooting import sdof_problem


@pytest.fixture(scope="module")
def sdof():
    return sdof_problem(sdof_plant())


@pytest.mark.parametrize("method", ["sobol", "lhs"])
def test_start_points_fill_the_box_in_log_coordinates(method):
    pb = seat_problem()
    a = start_points(pb, 16, seed=4, method=method)
    assert a.shape == (16, 6)
    for j, v in enumerate(pb.variables):
        assert np.all(a[:, j] > v.lower) and np.all(a[:, j] < v.upper)
        z = (np.log(a[:, j]) - np.log(v.lower)) / (np.log(v.upper) - np.log(v.lower))
        # 16 stratified points: every quarter of each log axis holds exactly 4 of them
        assert np.bincount(np.minimum((z * 4).astype(int), 3), minlength=4).tolist() \
            == [4, 4, 4, 4]
    np.testing.assert_array_equal(a, start_points(pb, 16, seed=4, method=method))
    assert not np.allclose(a, start_points(pb, 16, seed=5, method=method))


def test_start_points_and_starts_reject_bad_input(sdof):
    with pytest.raises(ParameterError, match="number of starts"):
        start_points(sdof, 0)
    with pytest.raises(ParameterError, match="method"):
        start_points(sdof, 4, method="grid")
    with pytest.raises(ParameterError, match="seed"):
        start_points(sdof, 4, seed=1.5)
    with pytest.raises(ParameterError, match="outside"):
        multi_start(sdof, [[50.0]])
    with pytest.raises(InputShapeError, match="array"):
        multi_start(sdof, [[1.0, 2.0]])
    with pytest.raises(ParameterError, match="starts must be"):
        multi_start(sdof, "eight")
    with pytest.raises(ParameterError, match="design_tol"):
        multi_start(sdof, 2, design_tol=0.0)
    with pytest.raises(ParameterError, match="n_workers"):
        solve_many([sdof], scheduler="local", n_workers=0)
    with pytest.raises(ParameterError, match="warm_backoff"):
        solve_many([sdof], warm_backoff=1)
    with pytest.raises(ParameterError, match="not a design variable"):
        with_initial(sdof, {"k": 10.0})


def test_with_initial_changes_only_the_start(sdof):
    pb = with_initial(sdof, {"c": 2.5})
    assert pb.variables[0].initial == 2.5 and pb.variables[0].lower == sdof.variables[0].lower
    assert with_initial(sdof, [7.0]).variables[0].initial == 7.0
    assert sdof.variables[0].initial == 5.0


def test_sdof_starts_all_reach_the_brute_force_optimum(sdof):
    c_star, J_star = brute_force_damping()
    ms = multi_start(sdof, starts=[[0.5], [3.0], [15.0]], transcription=SingleShooting(),
                     include_initial=True, objective_rtol=1e-3, design_tol=0.01)
    assert isinstance(ms, MultiStartResult) and ms.method == "given" and ms.mode == "serial"
    assert ms.starts[:, 0].tolist() == [5.0, 0.5, 3.0, 15.0]
    assert len(ms.optima) == 1 and ms.failures == ()
    opt = ms.optima[0]
    assert isinstance(opt, LocalOptimum) and opt.starts == (0, 1, 2, 3)
    assert opt.parameters["c"] == pytest.approx(c_star, rel=1e-3)
    assert opt.objective == pytest.approx(J_star, rel=1e-4)
    assert ms.best is opt.result and ms.best.success
    assert all(isinstance(r, StartRun) and r.optimum == 0 for r in ms.runs)
    assert "1 distinct verified optima" in ms.summary()
    d = ms.to_dict()
    assert d["optima"][0]["starts"] == [0, 1, 2, 3] and len(d["runs"]) == 4


def test_failed_starts_are_reported_not_hidden(sdof):
    # two IPOPT iterations cannot converge: every start fails and says why
    ms = multi_start(sdof, starts=2, seed=1, method="lhs", transcription=SingleShooting(),
                     options=IpoptOptions(max_iter=2), backoff_rounds=0)
    assert ms.optima == () and len(ms.failures) == 2
    assert all("Maximum_Iterations_Exceeded" in r.status for r in ms.failures)
    assert all(r.error and r.parameters is not None for r in ms.failures)
    with pytest.raises(Exception, match="no start of the multi-start"):
        ms.best


@pytest.mark.slow
def test_sdof_multi_start_on_a_local_dask_cluster(sdof):
    pytest.importorskip("distributed")
    serial = multi_start(sdof, starts=2, seed=2, transcription=SingleShooting())
    ms = multi_start(sdof, starts=2, seed=2, transcription=SingleShooting(),
                     scheduler="local", n_workers=2)
    assert ms.mode == "dask" and len(ms.optima) == 1
    assert ms.best.problem.variable_names == sdof.variable_names
    assert ms.optima[0].objective == pytest.approx(serial.optima[0].objective, rel=1e-9)
    t, q = ms.best.sample("rel")
    assert len(t) == len(q) > 100


@pytest.mark.slow
def test_seat_multi_start_finds_the_known_local_optima():
    # the default seat problem (paper passenger, single shooting via 'auto')
    ms = multi_start(seat_problem(), starts=8, seed=0)
    print(ms.summary())
    J = ms.objectives
    assert J[0] == pytest.approx(1.3025e-3, rel=1e-3)       # the best known optimum
    assert len(J) >= 2
    assert any(j == pytest.approx(1.376e-3, rel=5e-3) or j == pytest.approx(1.60e-3, rel=1e-2)
               for j in J[1:])
    for o in ms.optima:                                      # every optimum verified
        assert o.result.success and o.result.constraints.satisfied
        assert o.objective == o.result.objective["optimal_verified"]


def test_cli_rejects_a_bad_number_of_starts(tmp_path, capsys):
    from passenger_ocp.ocp.cli import design_seat_main

    assert design_seat_main(["--starts", "0", "--output", str(tmp_path / "o"),
                             "--no-plots"]) == 3
    assert "number of starts" in capsys.readouterr().err


@pytest.mark.slow
def test_cli_multi_start_writes_every_optimum(tmp_path, capsys):
    import json

    from passenger_ocp.ocp.cli import design_seat_main

    out = tmp_path / "ms"
    code = design_seat_main(["--variables", "k_seat,b_seat", "--duration", "0.8",
                             "--starts", "2", "--seed", "1", "--output", str(out),
                             "--no-plots", "--quiet"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    ms = summary["multi_start"]
    assert len(ms["runs"]) == 2 and ms["seed"] == 1
    assert summary["objective"]["optimal_verified"] == pytest.approx(
        ms["optima"][0]["objective"], rel=1e-12)
    assert "multi-start: 2 starts" in capsys.readouterr().out
