"""Pareto fronts by the epsilon-constraint method: an SDOF seat (damping trades transmitted
acceleration against rebound travel above resonance), its ends against independent
scalar searches; the seat problem's index vs seat-travel front (slow)."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from passenger_ocp.errors import ParameterError
from passenger_ocp.ocp import (DesignProblem, IpoptOptions, PathConstraint, QuadraticObjective,
                               SingleShooting, seat_problem)
from passenger_ocp.ocp.pareto import (FRONT_METRICS, Metric, MetricTranscription, ParetoFront,
                                      ParetoPoint, metric, metric_value, pareto_front)

from test_ocp_framework import sdof_plant, sine_scenario

ACC = Metric("acc_ms", "m^2/s^4", objective=QuadraticObjective({"acc": 1.0}),
             description="mean-square absolute acceleration")
REL = Metric("rel_peak", "m", constraint="rel_peak")


@pytest.fixture(scope="module")
def sdof():
    # excitation 2.5 Hz above the 1.5 Hz resonance: more damping transmits more
    # acceleration and lets the mass rebound less
    return DesignProblem(plant=sdof_plant(), variables={"c": (0.5, 20.0)},
                         scenarios=[sine_scenario()], objective=QuadraticObjective({"acc": 1.0}),
                         constraints=[PathConstraint("rel", upper=0.0, name="rel_peak")])


@pytest.fixture(scope="module")
def front(sdof):
    return pareto_front(sdof, ACC, REL, points=5, transcription=SingleShooting())


def _scan(sdof, fn):
    """Independent scalar minimization over c of fn(verification) (exact simulations)."""
    def f(c):
        return fn(sdof.verify({"c": c}))
    return minimize_scalar(f, bounds=(0.5, 20.0), method="bounded", options={"xatol": 1e-4})


@pytest.mark.slow
def test_front_is_monotone_and_its_ends_are_the_single_objective_optima(sdof, front):
    assert isinstance(front, ParetoFront) and front.mode == "warm"
    assert [m.name for m in front.metrics] == ["acc_ms", "rel_peak"]
    assert len(front.points) == 5 and all(isinstance(p, ParetoPoint) for p in front.points)
    assert all(p.success for p in front.points), front.summary()
    assert front.is_monotone()
    a, b = front.values("acc_ms"), front.values("rel_peak")
    assert np.all(np.diff(a) > 0) and np.all(np.diff(b) < 0)       # a real trade-off
    # ends against scalar searches on the exact model
    acc_opt = _scan(sdof, lambda v: v.total)
    rel_opt = _scan(sdof, lambda v: float(np.max(next(iter(v.values())).result["rel"])))
    assert a[0] == pytest.approx(acc_opt.fun, rel=1e-3)
    assert b[-1] == pytest.approx(rel_opt.fun, rel=1e-2)
    assert metric_value(front.optima["rel_peak"], REL) == pytest.approx(rel_opt.fun, rel=1e-3)
    assert metric_value(front.optima["acc_ms"], ACC) == pytest.approx(a[0], rel=1e-12)
    # one variable: on the interior points the bound is active
    for p in front.points[1:]:
        assert p.values["rel_peak"] == pytest.approx(p.level, rel=1e-3)
        assert p.values["rel_peak"] <= p.level + 1e-4 * abs(p.level)


@pytest.mark.slow
def test_front_tables_and_files(front, tmp_path):
    df = front.to_pandas()
    assert list(df["point"]) == [0, 1, 2, 3, 4] and "c" in df.columns
    assert df.attrs["units"] == {"acc_ms": "m^2/s^4", "rel_peak": "m"}
    path = front.to_csv(tmp_path / "front.csv")
    text = path.read_text().splitlines()
    assert text[0] == "# units: acc_ms [m^2/s^4], rel_peak [m]"
    import pandas as pd

    back = pd.read_csv(path, comment="#")
    np.testing.assert_allclose(back["rel_peak"], df["rel_peak"], rtol=1e-12)
    pytest.importorskip("xarray")
    nc = front.to_netcdf(tmp_path / "front.nc")
    import xarray as xr

    ds = xr.open_dataset(nc, engine="h5netcdf")
    assert ds["rel_peak"].attrs["units"] == "m" and ds.attrs["minimized"] == "acc_ms"
    np.testing.assert_allclose(ds["acc_ms"].values, df["acc_ms"].values, rtol=1e-12)
    ds.close()
    import matplotlib

    matplotlib.use("Agg")
    ax = front.plot()
    assert ax.get_xlabel() == "acc_ms [m^2/s^4]" and ax.get_ylabel() == "rel_peak [m]"
    assert "rel_peak" in front.summary()


def test_metrics_and_bad_input(sdof):
    assert metric("index") is FRONT_METRICS["index"] and metric(REL) is REL
    assert metric("rel_peak", problem=sdof).constraint == "rel_peak"
    with pytest.raises(ParameterError, match="unknown metric"):
        metric("comfort")
    with pytest.raises(ParameterError, match="exactly one"):
        Metric("x", "m")
    with pytest.raises(ParameterError, match="two different metrics"):
        pareto_front(sdof, ACC, ACC)
    with pytest.raises(ParameterError, match="does not have"):
        pareto_front(sdof, ACC, "seat_travel")
    with pytest.raises(ParameterError, match="points"):
        pareto_front(sdof, ACC, REL, points=1)
    with pytest.raises(ParameterError, match="peak_options"):
        pareto_front(sdof, ACC, REL, peak_options="loose")
    with pytest.raises(ParameterError, match="epigraph= and/or bound="):
        MetricTranscription(SingleShooting())


@pytest.mark.slow
def test_minimizing_the_peak_with_the_mean_square_bounded(sdof, front):
    # the other way round: an epigraph objective and an objective component as a row
    f2 = pareto_front(sdof, REL, ACC, points=3, transcription=SingleShooting(),
                      warm=False, epsilon_slack=1e-3, level_rtol=1e-4,
                      peak_options=IpoptOptions(tol=1e-4, acceptable_tol=1e-3))
    assert f2.mode == "cold" and all(p.success for p in f2.points), f2.summary()
    assert f2.is_monotone()
    # its ends are the same two optima as the other front's
    assert f2.values("rel_peak")[0] == pytest.approx(front.values("rel_peak")[-1], rel=1e-2)
    assert f2.values("acc_ms")[-1] == pytest.approx(front.values("acc_ms")[0], rel=1e-2)


@pytest.mark.slow
def test_front_on_dask_matches_the_warm_front(sdof, front):
    pytest.importorskip("distributed")
    fd = pareto_front(sdof, ACC, REL, points=5, transcription=SingleShooting(),
                      scheduler="local", n_workers=2)
    assert fd.mode == "dask" and all(p.success for p in fd.points)
    np.testing.assert_allclose(fd.values("rel_peak"), front.values("rel_peak"), rtol=1e-4)
    np.testing.assert_allclose(fd.values("acc_ms"), front.values("acc_ms"), rtol=1e-4)


@pytest.mark.slow
def test_seat_index_vs_seat_travel_front():
    f = pareto_front(seat_problem(), "index", "seat_travel", points=6)
    print(f.summary())
    assert all(p.success for p in f.points), f.summary()
    assert f.is_monotone()
    ia, ib = f.optima["index"], f.optima["seat_travel"]
    assert f.values("index")[0] == pytest.approx(ia.objective["optimal_verified"], rel=1e-2)
    assert f.values("seat_travel")[-1] == pytest.approx(metric_value(ib, "seat_travel"),
                                                        rel=1e-2)
    # the travel limit of the default problem is active at the index optimum
    assert f.values("seat_travel")[0] == pytest.approx(0.02, rel=1e-3)
    assert all(math.isfinite(v) for v in f.values("index"))


def test_cli_pareto_rejects_bad_input(tmp_path, capsys):
    from passenger_ocp.ocp.cli import design_seat_main
    from passenger_ocp.ocp.cli import pareto_main

    assert design_seat_main(["--pareto", "index", "--output", str(tmp_path / "o")]) == 3
    assert "two metrics" in capsys.readouterr().err
    cfg = tmp_path / "p.toml"
    cfg.write_text('[pareto]\nmetrics = ["index"]\n')
    assert pareto_main([str(cfg)]) == 3
    assert "two metric names" in capsys.readouterr().err
    cfg.write_text('[pareto]\nmetrics = ["index", "seat_travel"]\npoint = 4\n')
    assert pareto_main([str(cfg), "--output", str(tmp_path / "o")]) == 3
    assert "valid keys" in capsys.readouterr().err


@pytest.mark.slow
def test_cli_pareto_writes_the_front(tmp_path, capsys):
    import json

    from passenger_ocp.cli import main

    cfg = tmp_path / "front.toml"
    cfg.write_text('[design]\nvariables = ["k_seat", "b_seat"]\n'
                   '[[scenario]]\nkind = "hump"\nduration = 0.8\n'
                   '[pareto]\nproblem = "seat"\nmetrics = ["index", "seat_travel"]\n'
                   'points = 3\nwarm = true\n')
    out = tmp_path / "out"
    assert main(["pareto", str(cfg), "--output", str(out), "--points", "3", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] and len(summary["points"]) == 3
    idx = [p["index"] for p in summary["points"]]
    trav = [p["seat_travel"] for p in summary["points"]]
    assert idx == sorted(idx) and trav == sorted(trav, reverse=True)
    for f in ("front.csv", "front.png"):
        assert (out / f).stat().st_size > 100
    assert "Pareto front" in capsys.readouterr().out


@pytest.mark.slow
def test_seat_index_vs_iso_weighted_acceleration_front():
    # an objective metric as the bounded one (a bound row in the NLP): the ISO 2631-1
    # weighted r.m.s. seat acceleration of passenger_ocp.ocp.metrics
    f = pareto_front(seat_problem(variables=["k_seat", "b_seat"]), "index", "aw", points=4,
                     epsilon_slack=1e-2)
    print(f.summary())
    assert all(p.success for p in f.points), f.summary()
    assert f.is_monotone() and f.metrics[1].unit == "m/s^2"
    aw_opt = metric_value(f.optima["aw"], "aw")
    assert f.values("index")[0] == pytest.approx(
        f.optima["index"].objective["optimal_verified"], rel=1e-9)
    assert aw_opt <= f.values("aw")[-1] <= aw_opt * (1 + 1e-2) + 1e-4 * aw_opt
    # the bound row is verified: every point's a_w within its level
    for p in f.points[1:]:
        assert p.values["aw"] <= p.level * (1 + 1e-4)


def test_front_metrics_are_the_metric_objectives_and_seat_travel():
    # one name per metric: the package's METRICS are the metric objectives, and a front
    # knows each of them (with its unit) plus the seat problems' peak travel
    import passenger_ocp.ocp as ocp
    from passenger_ocp.ocp.metrics import METRIC_UNITS, METRICS as OBJECTIVE_METRICS

    assert ocp.METRICS is OBJECTIVE_METRICS
    assert list(FRONT_METRICS) == [*OBJECTIVE_METRICS, "seat_travel"]
    for name in OBJECTIVE_METRICS:
        m = metric(name)
        assert m.kind == "objective" and m.unit == METRIC_UNITS[name]
    assert metric("seat_travel").kind == "peak"
    with pytest.raises(ParameterError, match="'vibration'.*aw, vdv, seat, lumbar, seat_travel"):
        metric("vibration")
