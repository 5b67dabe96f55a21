"""Tests of the parameter-study runner (passenger_ocp.studies).

The evaluate functions are the closed-form seat-transmissibility demos of
``study_fixtures`` (in this directory); the kill/resume tests run real processes and kill
them with SIGKILL, timing the kill so that no case is between "computed" and
"checkpointed" (the log written by the evaluate function tells the test which cases
are running and since when).
"""

import collections
import importlib.metadata
import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from passenger_ocp.errors import InputShapeError, ParameterError, SignalError
import study_fixtures as _demo
from passenger_ocp.studies import (CaseFailureWarning, CheckpointStore, Sample,
                                   SchedulerUnreachableError, Study, StudyError,
                                   allow_evaluator, case_seed, default_checkpoint_dir,
                                   failed_cases, load_results, load_study_toml,
                                   run_study_from_toml, save_results)

DEMO = "study_fixtures"
TESTS = Path(__file__).resolve().parent
allow_evaluator(*_demo.PATHS)
METRICS = ("peak", "f_peak", "index", "curve")
GRID = {"k_seat": [40e3, 80e3, 120e3], "b_seat": [600.0, 900.0, 1350.0, 2000.0]}  # 12 cases
REPO = Path(__file__).resolve().parents[1]


def grid_study(evaluate="transmissibility", *, grid=None, fixed=None, seed=3, metrics=METRICS,
               name="grid"):
    return Study(name, f"{DEMO}:{evaluate}", grid=GRID if grid is None else grid,
                 fixed=fixed or {}, metrics=metrics, seed=seed)


def result_vars(ds):
    """The computed values (metrics, seeds, status) with their dim coordinates only."""
    out = ds[[*METRICS, "case_seed", "status"]]
    return out.drop_vars([n for n, c in out.coords.items() if not c.dims])


def reference(grid):
    return grid_study(grid=grid).run(parallel=False, checkpoint_dir=None)


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=":0")
    cl = distributed.Client(cluster, set_as_default=False)
    yield cl
    cl.close()
    cluster.close()


@pytest.fixture(scope="module")
def serial_reference():
    return grid_study().run(parallel=False, checkpoint_dir=None)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# ---- demo function ---------------------------------------------------------------------

def test_demo_peak_formula_is_the_maximum():
    case = {"k_seat": 80e3, "b_seat": 900.0, "m_seat": 60.0}
    out = _demo.transmissibility(case, 0)
    wn, zeta = math.sqrt(80e3 / 60.0), 900.0 / (2 * math.sqrt(80e3 * 60.0))
    r = np.linspace(0.01, 5, 200001)
    t = _demo._t(r, zeta)
    assert t.max() <= out["peak"] <= t.max() * (1 + 1e-8)  # closed form = true maximum
    assert out["f_peak"] == pytest.approx(r[t.argmax()] * wn / (2 * math.pi), rel=1e-4)
    assert _demo.transmissibility(case, 5)["index"] == _demo.transmissibility(case, 5)["index"]
    assert _demo.transmissibility(case, 5)["index"] != _demo.transmissibility(case, 6)["index"]


# ---- definitions -------------------------------------------------------------------------

def test_grid_cases_order_seeds_and_keys():
    st = grid_study()
    cases = st.cases()
    assert st.n_cases == len(cases) == 12 and st.dims == ("k_seat", "b_seat")
    assert st.shape == (3, 4)
    assert cases[1].parameters == {"k_seat": 40e3, "b_seat": 900.0}  # C order
    assert cases[4].parameters == {"k_seat": 80e3, "b_seat": 600.0}
    children = np.random.SeedSequence(3).spawn(2)[1].spawn(12)
    for case, child in zip(cases, children):
        w = child.generate_state(2, np.uint32)
        assert case.seed == ((int(w[0]) << 32) | int(w[1])) & (2**63 - 1) == case_seed(3, case.index)
    assert len({c.seed for c in cases}) == 12
    # keys: stable, and change with anything that changes results, not with the name
    assert [c.key for c in grid_study().cases()] == [c.key for c in cases]
    assert grid_study(name="other").fingerprint == st.fingerprint
    for other in (grid_study(seed=4), grid_study(metrics=("peak",)),
                  grid_study(fixed={"m_seat": 70.0}), grid_study("logged_transmissibility"),
                  grid_study(grid={"k_seat": [40e3, 80e3, 120e3], "b_seat": [600.0, 900.0]})):
        assert other.fingerprint != st.fingerprint
        assert not {c.key for c in other.cases()} & {c.key for c in cases}
    assert Study.from_json(st.to_json()) == st


def test_latin_hypercube_sample_is_stratified_and_seeded():
    ranges = {"k_seat": (1e4, 1e6), "b_seat": (500.0, 2000.0)}
    st = Study("lhs", f"{DEMO}:transmissibility", metrics=("peak",), seed=11,
               sample=Sample.latin_hypercube(ranges, n=10, log=("k_seat",)))
    pts = np.array([[c.parameters["k_seat"], c.parameters["b_seat"]] for c in st.cases()])
    u_k = (np.log(pts[:, 0]) - math.log(1e4)) / (math.log(1e6) - math.log(1e4))
    u_b = (pts[:, 1] - 500.0) / 1500.0
    for u in (u_k, u_b):
        assert sorted(np.floor(u * 10).astype(int)) == list(range(10))  # one point per stratum
    again = Study("lhs", f"{DEMO}:transmissibility", metrics=("peak",), seed=11,
                  sample={"method": "lhs", "n": 10, "ranges": ranges, "log": ["k_seat"]})
    assert [c.params for c in again.cases()] == [c.params for c in st.cases()]
    reseeded = Study("lhs", f"{DEMO}:transmissibility", metrics=("peak",), seed=12,
                     sample=st.sample)
    assert [c.params for c in reseeded.cases()] != [c.params for c in st.cases()]
    rnd = Study("rnd", f"{DEMO}:transmissibility", metrics=("peak",),
                sample=Sample.random(ranges, n=50))
    vals = np.array([c.parameters["b_seat"] for c in rnd.cases()])
    assert vals.min() >= 500.0 and vals.max() <= 2000.0 and len(set(vals)) == 50


def test_explicit_cases_and_sample_dataset():
    sample = Sample.from_cases([{"k_seat": 5e4, "b_seat": 800.0}, {"k_seat": 9e4, "b_seat": 1e3}])
    st = Study("cases", f"{DEMO}:transmissibility", sample=sample, metrics=("peak", "curve"))
    ds = st.run(parallel=False, checkpoint_dir=None)
    assert ds["peak"].dims == ("case",) and list(ds["k_seat"].values) == [5e4, 9e4]
    assert ds["curve"].dims == ("case", "curve_dim_0") and ds["curve"].shape == (2, 40)
    expected = _demo.transmissibility({"k_seat": 9e4, "b_seat": 1e3}, case_seed(0, 1))["peak"]
    assert ds["peak"].values[1] == expected
    assert Study.from_json(ds.attrs["study_definition"]) == st


VALID = ("k_seat", "b_seat", "m_seat", "noise")


@pytest.mark.parametrize("kwargs, fragments", [
    ({"grid": {"k_set": [1.0]}, "valid_parameters": VALID},
     ["'k_set'", "did you mean 'k_seat'", "b_seat, k_seat, m_seat, noise"]),
    ({"grid": {"k_seat": [1.0]}, "fixed": {"mass": 1.0}, "valid_parameters": VALID},
     ["'mass'", "fixed", "valid parameters are: b_seat"]),
    ({"sample": Sample.random({"speed": (1, 2)}, n=3), "valid_parameters": VALID},
     ["'speed'", "sample"]),
    ({"grid": {}}, ["empty grid"]),
    ({"grid": {"k_seat": []}}, ["empty grid", "'k_seat'"]),
    ({"grid": [("k_seat", [1.0]), ("k_seat", [2.0])]}, ["duplicate", "'k_seat'"]),
    ({"grid": {"k_seat": [1.0]}, "fixed": {"k_seat": 2.0}}, ["both varied and fixed", "k_seat"]),
    ({"grid": {"k_seat": [1.0, 1.0]}}, ["duplicate value", "k_seat"]),
    ({"grid": {"k_seat": [1.0, "soft"]}}, ["mix", "k_seat"]),
    ({"grid": {"k_seat": [1.0, float("nan")]}}, ["not finite"]),
    ({"grid": {"k_seat": [1.0]}, "metrics": ("peak", "peak")}, ["duplicate metric", "'peak'"]),
    ({"grid": {"k_seat": [1.0]}, "metrics": "peak"}, ["sequence of names"]),
    ({"grid": {"k_seat": [1.0]}, "metrics": ()}, ["at least one metric"]),
    ({"grid": {"k_seat": [1.0]}, "metrics": ("status",)}, ["reserved", "'status'"]),
    ({"grid": {"k_seat": [1.0]}, "sample": Sample.random({"b": (1, 2)}, n=2)}, ["exactly one"]),
    ({}, ["exactly one"]),
    ({"grid": {"k_seat": [1.0]}, "seed": -1}, ["seed"]),
    ({"grid": {"k_seat": [1.0]}, "seed": True}, ["seed"]),
    ({"grid": {"k seat": [1.0]}}, ["'k seat'", "identifier"]),
])
def test_invalid_definitions_raise_parameter_error(kwargs, fragments):
    kwargs = {"metrics": ("peak",), **kwargs}
    with pytest.raises(ParameterError) as info:
        Study("bad", f"{DEMO}:transmissibility", **kwargs)
    for fragment in fragments:
        assert fragment in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("make, fragments", [
    (lambda: Sample.random({"k": (2.0, 1.0)}, n=3), ["low < high"]),
    (lambda: Sample.latin_hypercube({"k": (0.0, 1.0)}, n=3, log=("k",)), ["low > 0"]),
    (lambda: Sample.latin_hypercube({"k": (1.0, 2.0)}, n=0), ["positive integer"]),
    (lambda: Sample(method="sobol", n=3, ranges={"k": (1, 2)}), ["'sobol'", "lhs, random, cases"]),
    (lambda: Sample.from_cases([{"k": 1.0}, {"b": 2.0}]), ["case 1", "missing ['k']"]),
    (lambda: Sample.from_dict({"method": "lhs", "n": 3, "range": {}}), ["'range'", "'ranges'"]),
    (lambda: Study("bad", lambda c, s: {}, grid={"k": [1]}, metrics=("m",)), ["module-level"]),
    (lambda: Study("bad", f"{DEMO}:transmisibility", grid={"k": [1]}, metrics=("m",)),
     ["'study_fixtures:transmisibility' is not an allowed evaluator", "--allow-evaluator"]),
    (lambda: allow_evaluator(f"{DEMO}:transmisibility") or Study(
        "bad", f"{DEMO}:transmisibility", grid={"k": [1]}, metrics=("m",)),
     ["'transmisibility' not found", "did you mean 'transmissibility'"]),
    (lambda: allow_evaluator("no_such_module_xyz:f") or Study(
        "bad", "no_such_module_xyz:f", grid={"k": [1]}, metrics=("m",)),
     ["cannot import"]),
    (lambda: Study("bad name", f"{DEMO}:transmissibility", grid={"k": [1]}, metrics=("m",)),
     ["study name"]),
    (lambda: Study.from_dict({"name": "x", "evaluate": f"{DEMO}:transmissibility",
                              "metrics": ["peak"], "grid": {"k_seat": [1.0]}, "workers": 2}),
     ["'workers'", "valid study keys"]),
])
def test_invalid_samples_and_callables(make, fragments):
    with pytest.raises(ParameterError) as info:
        make()
    for fragment in fragments:
        assert fragment in str(info.value)


def test_unknown_keyword_arguments_are_rejected(tmp_path):
    with pytest.raises(TypeError):
        Study("x", f"{DEMO}:transmissibility", grid={"k_seat": [1.0]}, metrics=("peak",),
              seeds=1)
    with pytest.raises(TypeError):
        grid_study().run(parallel=False, workers=2)
    with pytest.raises(TypeError):
        Sample.latin_hypercube({"k": (1, 2)}, 3)  # n is keyword-only


@pytest.mark.parametrize("options, fragment", [
    ({"n_workers": 0}, "n_workers"),
    ({"retries": -1}, "retries"),
    ({"parallel": "yes"}, "parallel"),
    ({"parallel": False, "scheduler": "tcp://127.0.0.1:1"}, "parallel=False"),
    ({"scheduler": "tcp://127.0.0.1:1", "n_workers": 2}, "n_workers"),
    ({"connect_timeout": 0}, "connect_timeout"),
    ({"scheduler": 8786}, "scheduler must be"),
    ({"scheduler": "not-an-address"}, "invalid scheduler address"),
])
def test_bad_run_options_raise_before_any_work(tmp_path, options, fragment):
    log = tmp_path / "log.jsonl"
    st = grid_study("logged_transmissibility", fixed={"log_path": str(log), "delay": 0.0})
    with pytest.raises(ParameterError, match=fragment):
        st.run(checkpoint_dir=tmp_path / "ck", **options)
    assert not log.exists()
    assert not list((tmp_path / "ck").glob("cases/*.npz"))


def test_unreachable_scheduler_raises_before_any_work(tmp_path):
    log = tmp_path / "log.jsonl"
    st = grid_study("logged_transmissibility", fixed={"log_path": str(log), "delay": 0.0})
    address = f"tcp://127.0.0.1:{free_port()}"
    t0 = time.monotonic()
    with pytest.raises(SchedulerUnreachableError, match="unreachable") as info:
        st.run(scheduler=address, connect_timeout=1.0, checkpoint_dir=tmp_path / "ck")
    assert time.monotonic() - t0 < 5.0
    assert isinstance(info.value, ConnectionError) and address in str(info.value)
    assert not log.exists()
    assert not list((tmp_path / "ck").glob("cases/*.npz"))


def test_missing_metric_raises_signal_error(tmp_path, client):
    st = grid_study(metrics=("peak", "rms"))
    for options in ({"parallel": False}, {"scheduler": client}):
        with pytest.raises(SignalError) as info:
            st.run(checkpoint_dir=tmp_path / "ck", **options)
        msg = str(info.value)
        assert "'rms'" in msg and "curve, f_peak, index, peak" in msg
        assert not list((tmp_path / "ck").glob("cases/*.npz"))


def test_inconsistent_metric_shape_raises(tmp_path):
    with pytest.raises(InputShapeError, match="'curve'"):
        grid_study("ragged_transmissibility").run(parallel=False, checkpoint_dir=None)


# ---- results -----------------------------------------------------------------------------

def test_serial_results_values_and_metadata(serial_reference):
    ds, st = serial_reference, grid_study()
    assert ds["peak"].dims == ("k_seat", "b_seat")
    assert list(ds["k_seat"].values) == GRID["k_seat"]
    assert list(ds["b_seat"].values) == GRID["b_seat"]
    assert ds["curve"].dims == ("k_seat", "b_seat", "curve_dim_0")
    for case in st.cases():
        expected = _demo.transmissibility(case.arguments, case.seed)
        at = ds.sel(case.parameters)
        for m in METRICS:
            np.testing.assert_array_equal(at[m].values, expected[m])
        assert at["case_seed"].item() == case.seed and at["status"].item() == "ok"
    a = ds.attrs
    assert a["passenger_ocp_version"] == __import__("passenger_ocp").__version__
    assert a["casadi_version"] == importlib.metadata.version("casadi")
    assert a["control_version"] == importlib.metadata.version("control")
    assert a["ipopt_version"].count(".") == 2
    rev = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True,
                         text=True)
    assert a["git_revision"] == (rev.stdout.strip() if rev.returncode == 0 else "unknown")
    assert Study.from_json(a["study_definition"]) == st
    assert a["study_fingerprint"] == st.fingerprint
    assert a["n_cases"] == a["n_computed"] == 12 and a["n_failed"] == 0
    assert a["wall_time_s"] > 0 and a["cases_per_minute"] > 0 and a["run_mode"] == "serial"
    assert a["started_utc"] <= a["finished_utc"]


def test_parallel_local_cluster_matches_serial(tmp_path, serial_reference):
    ds = grid_study().run(n_workers=2, checkpoint_dir=tmp_path / "ck")
    xr.testing.assert_equal(result_vars(ds), result_vars(serial_reference))
    assert ds.attrs["run_mode"] == "local-cluster" and ds.attrs["n_workers"] == 2
    pids = {w.split(":")[1] for w in ds["worker"].values.ravel()}
    assert str(os.getpid()) not in pids and len(pids) == 2
    assert len(list((tmp_path / "ck" / "cases").glob("*.npz"))) == 12


def test_short_cases_go_to_the_workers_in_batches(tmp_path, client):
    distributed = pytest.importorskip("distributed")
    grid = {"k_seat": list(np.linspace(30e3, 150e3, 6)),
            "b_seat": list(np.linspace(400.0, 2400.0, 10))}               # 60 cases of ~0.1 ms
    with distributed.get_task_stream(client) as stream:
        ds = grid_study(grid=grid).run(scheduler=client, checkpoint_dir=tmp_path / "ck")
    tasks = [t for t in stream.data if str(t["key"]).startswith("grid-")]
    assert 8 <= len(tasks) < 30          # the first window case by case, then batches
    xr.testing.assert_equal(result_vars(ds), result_vars(reference(grid)))
    assert len(list((tmp_path / "ck" / "cases").glob("*.npz"))) == 60


def test_batch_size_rule():
    from passenger_ocp.studies.runner import _BATCH_MAX, _BATCH_TARGET_S, _batch_size

    assert _batch_size(None, 1000, 2) == 1                     # duration not yet known
    assert _batch_size(0.06, 1000, 2) == math.ceil(_BATCH_TARGET_S / 0.06)
    assert _batch_size(1e-5, 1000, 2) == _BATCH_MAX
    assert _batch_size(0.0, 1000, 2) == _BATCH_MAX             # instantaneous cases
    assert _batch_size(2.0, 1000, 2) == 1                      # long cases one by one
    assert _batch_size(1e-5, 12, 2) == 3                       # two tasks per worker left
    assert _batch_size(1e-5, 3, 2) == 1


def test_existing_scheduler_by_address_matches_serial(tmp_path, client, serial_reference):
    address = client.scheduler.address
    ds = grid_study().run(scheduler=address, checkpoint_dir=tmp_path / "ck")
    xr.testing.assert_equal(result_vars(ds), result_vars(serial_reference))
    assert ds.attrs["run_mode"] == "scheduler" and ds.attrs["scheduler_address"] == address
    assert client.status == "running"  # the user's cluster is left alone


def test_netcdf_round_trip_preserves_values_and_metadata(tmp_path, serial_reference):
    path = save_results(serial_reference, tmp_path / "sub" / "res.nc")
    loaded = load_results(path)
    xr.testing.assert_identical(loaded, serial_reference)
    assert loaded.attrs == serial_reference.attrs
    assert Study.from_json(loaded.attrs["study_definition"]) == grid_study()
    assert not list(path.parent.glob(".tmp-*"))
    # strings, ints and bools as grid values and fixed values survive too
    mixed = Study("mixed", f"{DEMO}:transmissibility", metrics=("peak", "curve"),
                  grid={"k_seat": [4e4, 8e4], "label": ["soft", "hard"], "n_el": [1, 2]},
                  fixed={"b_seat": 900.0, "flag": True, "tag": "v1"})
    ds = mixed.run(parallel=False, checkpoint_dir=None)
    xr.testing.assert_identical(load_results(save_results(ds, tmp_path / "mixed.nc")), ds)
    assert ds["label"].values.tolist() == ["soft", "hard"] and ds["flag"].item() is True


def test_atomic_write_leaves_nothing_behind_on_failure(tmp_path):
    from passenger_ocp.studies.checkpoint import atomic_write

    target = tmp_path / "f.bin"
    atomic_write(target, lambda fh: fh.write(b"old"))

    def broken(fh):
        fh.write(b"partial")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        atomic_write(target, broken)
    assert target.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["f.bin"]


def test_progress_bar(capsys):
    grid_study(grid={"k_seat": [40e3], "b_seat": [900.0, 1350.0]}).run(
        parallel=False, checkpoint_dir=None, progress=True)
    err = capsys.readouterr().err
    assert "grid" in err and "2/2" in err


# ---- failures, retries, checkpoints -------------------------------------------------------

def test_failed_cases_are_recorded_reported_and_not_rerun(tmp_path):
    st = grid_study("failing_transmissibility", fixed={"fail_above": 90e3})
    ck = tmp_path / "ck"
    with pytest.warns(CaseFailureWarning, match="4 of 12 cases failed"):
        ds = st.run(parallel=False, checkpoint_dir=ck)
    failed = ds["status"].sel(k_seat=120e3)
    assert (failed == "failed").all() and (ds["status"].sel(k_seat=[40e3, 80e3]) == "ok").all()
    assert np.isnan(ds["peak"].sel(k_seat=120e3)).all()
    assert "RuntimeError: demo failure at k_seat=120000.0" in str(ds["error"].values[2, 0])
    rows = failed_cases(ds)
    assert len(rows) == 4 and rows[0]["k_seat"] == 120e3 and "demo failure" in rows[0]["error"]
    assert ds.attrs["n_failed"] == 4
    with pytest.warns(CaseFailureWarning):
        again = st.run(parallel=False, checkpoint_dir=ck)
    assert again.attrs["n_computed"] == 0 and again.attrs["n_from_checkpoint"] == 12
    assert again.attrs["run_mode"] == "checkpoint"
    assert (again["error"] == ds["error"]).all()
    with pytest.warns(CaseFailureWarning):
        rerun = st.run(parallel=False, checkpoint_dir=ck, rerun_failed=True)
    assert rerun.attrs["n_computed"] == 4


def test_retries_recover_transient_failures(tmp_path, client):
    grid = {"k_seat": [40e3, 80e3], "b_seat": [900.0]}
    for i, options in enumerate(({"parallel": False}, {"scheduler": client})):
        for retries in (1, 0):
            counters = tmp_path / f"counters-{i}-{retries}"
            counters.mkdir()
            st = grid_study("flaky_transmissibility", grid=grid,
                            fixed={"counter_dir": str(counters), "fail_times": 1})
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                ds = st.run(checkpoint_dir=None, retries=retries, **options)
            if retries:
                assert (ds["status"] == "ok").all() and (ds["attempts"] == 2).all()
                assert not [w for w in caught if w.category is CaseFailureWarning]
            else:
                assert (ds["status"] == "failed").all() and (ds["attempts"] == 1).all()
                assert "OSError: transient demo failure" in str(ds["error"].values[0, 0])
                assert [w for w in caught if w.category is CaseFailureWarning]


def test_checkpoint_directory_is_locked_against_a_second_run(tmp_path):
    st = grid_study()
    with CheckpointStore(tmp_path / "ck", study=st):
        with pytest.raises(StudyError, match="in use by another run"):
            st.run(parallel=False, checkpoint_dir=tmp_path / "ck")
    assert st.run(parallel=False, checkpoint_dir=tmp_path / "ck").attrs["n_computed"] == 12


def test_corrupt_checkpoint_is_set_aside_and_recomputed(tmp_path, serial_reference):
    st = grid_study()
    ck = tmp_path / "ck"
    st.run(parallel=False, checkpoint_dir=ck)
    victim = ck / "cases" / f"{st.cases()[5].key}.npz"
    victim.write_bytes(b"not a zip file")
    (ck / "cases" / ".tmp-left-by-a-killed-run").write_bytes(b"x")
    with pytest.warns(RuntimeWarning, match="unreadable"):
        ds = st.run(parallel=False, checkpoint_dir=ck)
    assert ds.attrs["n_computed"] == 1 and ds.attrs["n_from_checkpoint"] == 11
    xr.testing.assert_equal(result_vars(ds), result_vars(serial_reference))
    assert not list((ck / "cases").glob(".tmp-*"))
    assert len(list((ck / "cases").glob("*.bad-*"))) == 1


def test_default_checkpoint_dir_is_per_definition(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    st = grid_study(grid={"k_seat": [40e3], "b_seat": [900.0]})
    ds = st.run(parallel=False)
    expected = tmp_path / ".passenger_ocp_studies" / f"grid-{st.fingerprint[:12]}"
    assert default_checkpoint_dir(st) == expected and ds.attrs["checkpoint_dir"] == str(expected)
    assert len(list((expected / "cases").glob("*.npz"))) == 1
    assert json.loads((expected / f"study-{st.fingerprint[:16]}.json").read_text())[
        "definition"] == st.to_dict()


# ---- TOML ----------------------------------------------------------------------------------

def write_toml(path, *, name, evaluate, grid, fixed, extra=""):
    lines = [f'name = "{name}"', f'evaluate = "{DEMO}:{evaluate}"',
             f"metrics = {json.dumps(list(METRICS))}", "seed = 3", extra, "[fixed]"]
    lines += [f"{k} = {json.dumps(v)}" for k, v in fixed.items()]
    lines += ["[grid]"] + [f"{k} = {json.dumps(v)}" for k, v in grid.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_run_study_from_toml(tmp_path, serial_reference):
    toml = write_toml(tmp_path / "study.toml", name="grid", evaluate="transmissibility",
                      grid=GRID, fixed={}, extra='output = "out/res.nc"\nparallel = false')
    ds = run_study_from_toml(toml)
    xr.testing.assert_equal(result_vars(ds), result_vars(serial_reference))
    xr.testing.assert_identical(load_results(tmp_path / "out" / "res.nc"), ds)
    assert (tmp_path / ".passenger_ocp_studies").is_dir()
    bad = write_toml(tmp_path / "bad.toml", name="grid", evaluate="transmissibility",
                     grid=GRID, fixed={}, extra="worker = 2")
    with pytest.raises(ParameterError, match="'worker'.*did you mean 'workers'"):
        run_study_from_toml(bad)
    with pytest.raises(ParameterError, match="'k_seat'"):
        run_study_from_toml(toml, valid_parameters=("b_seat",))


# ---- interruption: killed runner, lost worker ------------------------------------------------

def read_log(path):
    if not path.exists():
        return []
    events = []
    for line in path.read_text().splitlines():
        e = json.loads(line)
        e["id"] = json.dumps(e["case"], sort_keys=True)
        events.append(e)
    return events


def in_flight(events):
    """{case id: (start time, pid)} of cases started and not ended."""
    running = {}
    for e in events:
        if e["event"] == "start":
            running[e["id"]] = (e["t"], e["pid"])
        else:
            running.pop(e["id"], None)
    return running


def wait_for_safe_moment(log, cases_dir, *, n_ended, delay, margin, timeout, alive):
    """Block until >= n_ended cases ended and are all checkpointed, and every running case
    is more than ``margin`` s from its end; returns the running cases."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not alive():
            raise AssertionError("the run ended before it could be interrupted")
        events = read_log(log)
        persisted = len(list(cases_dir.glob("*.npz"))) if cases_dir.is_dir() else 0
        now = time.time()
        ended = sum(e["event"] == "end" for e in events)
        running = in_flight(events)
        if (ended >= n_ended and persisted == ended and running
                and all(now - t < delay - margin for t, _ in running.values())):
            return running
        time.sleep(0.003)
    raise AssertionError("no safe moment to interrupt the run was found")


def process_group_alive(pgid):
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            return True
    return False


def check_exactly_once(log, study, interrupted):
    events = read_log(log)
    ends = collections.Counter(e["id"] for e in events if e["event"] == "end")
    starts = collections.Counter(e["id"] for e in events if e["event"] == "start")
    ids = {json.dumps(c.parameters, sort_keys=True) for c in study.cases()}
    assert set(ends) == ids and len(ids) == study.n_cases
    assert set(ends.values()) == {1}, "a finished case was computed twice"
    for case_id in interrupted:  # the cases killed mid-computation ran again, once
        assert starts[case_id] == 2 and ends[case_id] == 1
    assert sum(starts.values()) == study.n_cases + len(interrupted)


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc and SIGKILL")
@pytest.mark.parametrize("parallel", [False, True], ids=["serial", "two-workers"])
def test_killed_runner_resumes_without_recomputing(tmp_path, parallel, serial_reference):
    delay, margin = (0.4, 0.1) if parallel else (0.25, 0.08)
    grid = GRID if parallel else {"k_seat": [40e3, 80e3], "b_seat": GRID["b_seat"][:3]}
    log = tmp_path / "log.jsonl"
    toml = write_toml(tmp_path / "study.toml", name="killme", evaluate="logged_transmissibility",
                      grid=grid, fixed={"log_path": str(log), "delay": delay},
                      extra=('workers = 2' if parallel else 'parallel = false')
                      + '\ncheckpoint_dir = "ck"\noutput = "res.nc"')
    code = (f"import sys\nsys.path.insert(0, {str(TESTS)!r})\nimport study_fixtures\n"
            "from passenger_ocp.studies import allow_evaluator, run_study_from_toml\n"
            "allow_evaluator(*study_fixtures.PATHS)\nrun_study_from_toml(sys.argv[1])\n")
    with open(tmp_path / "runner.err", "wb") as err:
        proc = subprocess.Popen([sys.executable, "-c", code, str(toml)], cwd=tmp_path,
                                stdout=subprocess.DEVNULL, stderr=err, start_new_session=True)
    try:
        running = wait_for_safe_moment(log, tmp_path / "ck" / "cases",
                                       n_ended=4 if parallel else 2, delay=delay,
                                       margin=margin, timeout=40,
                                       alive=lambda: proc.poll() is None)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    deadline = time.monotonic() + 10
    while process_group_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not process_group_alive(proc.pid), "worker processes outlived the runner"
    assert proc.returncode == -signal.SIGKILL
    n_done = len(list((tmp_path / "ck" / "cases").glob("*.npz")))
    assert 0 < n_done < len(grid["k_seat"]) * len(grid["b_seat"])
    assert not (tmp_path / "res.nc").exists()

    ds = run_study_from_toml(toml)  # restart, in this process
    study, _ = load_study_toml(toml)
    assert ds.attrs["n_from_checkpoint"] == n_done
    assert ds.attrs["n_computed"] == study.n_cases - n_done
    check_exactly_once(log, study, [k for k in running])
    xr.testing.assert_equal(result_vars(ds), result_vars(reference(grid)))
    xr.testing.assert_identical(load_results(tmp_path / "res.nc"), ds)


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses SIGKILL")
def test_lost_worker_is_recovered_without_losing_cases(tmp_path, serial_reference):
    distributed = pytest.importorskip("distributed")
    delay, margin = 0.4, 0.1
    log = tmp_path / "log.jsonl"
    st = grid_study("logged_transmissibility", fixed={"log_path": str(log), "delay": delay})
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, \
            distributed.Client(cluster, set_as_default=False) as cl:
        worker_pids = set(cl.run(os.getpid).values())
        outcome = {}

        def target():
            try:
                outcome["ds"] = st.run(scheduler=cl, checkpoint_dir=tmp_path / "ck")
            except BaseException as exc:  # noqa: BLE001 - re-raised in the test thread
                outcome["error"] = exc

        thread = threading.Thread(target=target)
        thread.start()
        running = wait_for_safe_moment(log, tmp_path / "ck" / "cases", n_ended=2, delay=delay,
                                       margin=margin, timeout=30, alive=thread.is_alive)
        victim_case, (_, victim_pid) = next(iter(running.items()))
        assert victim_pid in worker_pids
        os.kill(victim_pid, signal.SIGKILL)
        thread.join(timeout=60)
        assert not thread.is_alive()
    if "error" in outcome:
        raise outcome["error"]
    ds = outcome["ds"]
    assert (ds["status"] == "ok").all()
    check_exactly_once(log, st, [victim_case])
    xr.testing.assert_equal(result_vars(ds), result_vars(serial_reference))
