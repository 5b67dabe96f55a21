"""Study runner: no code from configs, code-version-safe checkpoints, no lost results,
bounded waits on the scheduler (docs/cli.md, 'study')."""

import importlib
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import study_fixtures
from passenger_ocp.errors import ParameterError
from passenger_ocp.studies import (SchedulerUnreachableError, StaleCheckpointWarning, Study,
                                   StudyError, allow_evaluator, load_results, run_study)
from passenger_ocp.studies import runner as runner_mod

REPO = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent
allow_evaluator(*study_fixtures.PATHS)
GRID = {"k_seat": [4e4, 6e4, 8e4, 1e5, 1.2e5], "b_seat": [600.0, 900.0]}   # 10 cases


def run_cli(args, cwd, pythonpath=(REPO, TESTS)):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(map(str, pythonpath))}
    return subprocess.run([sys.executable, "-m", "passenger_ocp", "study", *args], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=120)


def test_subprocess_popen_is_refused_and_runs_nothing(tmp_path):
    toml = tmp_path / "evil.toml"
    toml.write_text('name = "evil"\nevaluate = "subprocess:Popen"\nmetrics = ["x"]\n'
                    'parallel = false\n[grid]\nargs = ["touch pwned_by_study_toml"]\n'
                    '[fixed]\nshell = true\n')
    proc = run_cli([str(toml)], tmp_path)
    assert proc.returncode == 3
    assert "'subprocess:Popen' is not an allowed evaluator" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "pwned_by_study_toml").exists()


def test_no_import_from_the_current_directory(tmp_path):
    (tmp_path / "evil.py").write_text("open('imported_evil', 'w').close()\n"
                                      "def run(case, seed):\n    return {'x': 1.0}\n")
    toml = tmp_path / "evil.toml"
    toml.write_text('name = "evil"\nevaluate = "evil:run"\nmetrics = ["x"]\n'
                    'parallel = false\n[grid]\nk = [1.0]\n')
    proc = run_cli([str(toml)], tmp_path)              # not allowed: refused
    assert proc.returncode == 3 and "not an allowed evaluator" in proc.stderr
    proc = run_cli([str(toml), "--allow-evaluator", "evil:run"], tmp_path)
    assert proc.returncode == 3 and "cannot import module 'evil'" in proc.stderr
    assert not (tmp_path / "imported_evil").exists()
    # on PYTHONPATH explicitly and allowed explicitly: it runs
    proc = run_cli([str(toml), "--allow-evaluator", "evil:run", "--no-checkpoint"], tmp_path,
                   pythonpath=(REPO, tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "imported_evil").exists()


def _write_evaluator(path, factor):
    path.write_text(f"import study_fixtures\n\ndef evaluate(case, seed):\n"
                    f"    out = study_fixtures.transmissibility(case, seed)\n"
                    f"    return {{'peak': {factor} * out['peak']}}\n")


def test_changed_evaluator_recomputes_every_case(tmp_path, monkeypatch):
    module = tmp_path / "versioned_eval.py"
    _write_evaluator(module, 1.0)
    monkeypatch.syspath_prepend(str(tmp_path))
    allow_evaluator("versioned_eval:evaluate")
    mod = importlib.import_module("versioned_eval")
    st = Study("versioned", mod.evaluate, grid=GRID, metrics=("peak",))
    first = run_study(st, parallel=False, checkpoint_dir=tmp_path / "ck")
    assert first.attrs["n_computed"] == 10
    _write_evaluator(module, 2.0)                       # the code changes
    os.utime(module, ns=(time.time_ns(), time.time_ns() + 10**9))
    mod = importlib.reload(mod)
    st2 = Study("versioned", mod.evaluate, grid=GRID, metrics=("peak",))
    assert st2.fingerprint != st.fingerprint
    with pytest.warns(StaleCheckpointWarning, match="1 other version"):
        second = run_study(st2, parallel=False, checkpoint_dir=tmp_path / "ck")
    assert second.attrs["n_computed"] == 10 and second.attrs["n_from_checkpoint"] == 0
    assert second.attrs["n_stale_checkpoint_versions"] == 1
    np.testing.assert_allclose(second["peak"].values, 2.0 * first["peak"].values)
    with pytest.warns(StaleCheckpointWarning, match="1 other version"):   # still there
        again = run_study(st2, parallel=False, checkpoint_dir=tmp_path / "ck")
    assert again.attrs["n_from_checkpoint"] == 10 and again.attrs["n_computed"] == 0


def test_package_version_is_part_of_the_key(monkeypatch):
    import passenger_ocp

    st = Study("v", study_fixtures.transmissibility, grid=GRID, metrics=("peak",))
    keys = {c.key for c in st.cases()}
    monkeypatch.setattr(passenger_ocp, "__version__", "99.0")
    other = Study("v", study_fixtures.transmissibility, grid=GRID, metrics=("peak",))
    assert other.evaluator_identity["package_version"] == "99.0"
    assert not keys & {c.key for c in other.cases()}


def test_rewritten_checkpoint_with_valid_metadata_is_recomputed(tmp_path):
    st = Study("tamper", study_fixtures.transmissibility, grid=GRID, metrics=("peak",))
    ref = run_study(st, parallel=False, checkpoint_dir=tmp_path / "ck")
    path = sorted((tmp_path / "ck" / "cases").glob("*.npz"))[0]
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["metric_peak"] = arrays["metric_peak"] * 10.0        # another value, same meta
    np.savez(path, **arrays)
    with pytest.warns(RuntimeWarning, match="content does not match its content hash"):
        ds = run_study(st, parallel=False, checkpoint_dir=tmp_path / "ck")
    assert ds.attrs["n_computed"] == 1 and ds.attrs["n_from_checkpoint"] == 9
    np.testing.assert_array_equal(ds["peak"].values, ref["peak"].values)


@pytest.mark.parametrize("make", [lambda t: t / "afile", lambda t: t / "afile" / "res.nc",
                                  lambda t: Path("/proc/passenger_ocp/res.nc"), lambda t: t])
def test_unwritable_output_is_detected_before_the_first_case(tmp_path, make):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "afile").chmod(0o444) if os.geteuid() != 0 else None
    log = tmp_path / "log.jsonl"
    st = Study("out", study_fixtures.logged_transmissibility, grid=GRID, metrics=("peak",),
               fixed={"log_path": str(log)})
    out = make(tmp_path)
    if out == tmp_path / "afile" and os.geteuid() == 0:
        pytest.skip("root can write a read-only file")
    with pytest.raises(ParameterError) as info:
        run_study(st, parallel=False, checkpoint_dir=tmp_path / "ck", output=out)
    assert str(out) in str(info.value)
    assert not log.exists()


def test_failed_final_write_keeps_every_result(tmp_path, monkeypatch):
    st = Study("keep", study_fixtures.transmissibility, grid=GRID, metrics=("peak",))
    target = tmp_path / "res.nc"
    real = runner_mod.save_results

    def failing(ds, path):
        if Path(path) == target:
            raise OSError(28, "No space left on device")
        return real(ds, path)

    monkeypatch.setattr(runner_mod, "save_results", failing)
    with pytest.raises(StudyError) as info:
        run_study(st, parallel=False, checkpoint_dir=tmp_path / "ck", output=target)
    msg = str(info.value)
    assert "No space left on device" in msg and "all 10 results were written to" in msg
    fallback = Path(msg.split("written to ")[1].split("'")[1])
    assert fallback.parent == tmp_path / "ck"
    ds = load_results(fallback)
    assert (ds["status"].values == "ok").all() and np.isfinite(ds["peak"].values).all()


def test_nan_metrics_are_invalid_never_ok(tmp_path):
    st = Study("nan", study_fixtures.nonfinite_transmissibility,
               grid={"k_seat": [4e4, 8e4], "b_seat": [900.0]}, fixed={"nan_above": 5e4},
               metrics=("peak", "curve"))
    with pytest.warns(UserWarning, match="invalid"):
        ds = run_study(st, parallel=False, checkpoint_dir=None)
    assert list(ds["status"].values.ravel()) == ["ok", "invalid"]
    assert "metric 'peak' is not finite (nan)" in ds["error"].values.ravel()[1]
    assert "metric 'curve' is not finite (inf)" in ds["error"].values.ravel()[1]
    assert ds.attrs["n_invalid"] == 1


def _listener(behaviour):
    srv = socket.socket()
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    conns = []

    def serve():
        while True:
            try:
                c, _ = srv.accept()
            except OSError:
                return
            conns.append(c)
            if behaviour == "garbage":
                try:
                    c.sendall(b"\xff" * 64 + b"HTTP/1.1 200 OK\r\n\r\n" * 4)
                except OSError:
                    pass

    threading.Thread(target=serve, daemon=True).start()
    return srv, f"tcp://127.0.0.1:{srv.getsockname()[1]}", conns


@pytest.mark.parametrize("behaviour, fragment", [("silent", "did not answer"),
                                                 ("garbage", "Dask scheduler")])
def test_scheduler_that_does_not_answer_fails_within_its_timeout(tmp_path, behaviour,
                                                                   fragment):
    srv, address, conns = _listener(behaviour)
    st = Study("hang", study_fixtures.transmissibility, grid=GRID, metrics=("peak",))
    t0 = time.monotonic()
    try:
        with pytest.raises(SchedulerUnreachableError, match=fragment):
            run_study(st, scheduler=address, connect_timeout=2.0, checkpoint_dir=None)
    finally:
        srv.close()
        for c in conns:
            c.close()
    assert time.monotonic() - t0 < 30.0


def test_scheduler_without_workers_fails_within_worker_timeout(tmp_path):
    distributed = pytest.importorskip("distributed")
    st = Study("noworkers", study_fixtures.transmissibility, grid=GRID, metrics=("peak",))
    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp",
                                  dashboard_address=":0") as c:
        t0 = time.monotonic()
        with pytest.raises(StudyError, match="no Dask worker joined"):
            run_study(st, scheduler=c.scheduler_address, worker_timeout=2.0,
                      checkpoint_dir=None)
        assert time.monotonic() - t0 < 30.0


@pytest.mark.parametrize("address", ["inproc://x", "ucx://host:1", "ws://h:1", "foo://bar",
                                     "tcp://host", "tcp://host:99999"])
def test_unsupported_scheduler_addresses_are_clear_errors(address):
    st = Study("addr", study_fixtures.transmissibility, grid=GRID, metrics=("peak",))
    with pytest.raises(ParameterError, match="invalid scheduler address"):
        run_study(st, scheduler=address, checkpoint_dir=None)
