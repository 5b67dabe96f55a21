"""Running a :class:`~passenger_ocp.studies.Study`: serial or on Dask, checkpointed, resumable.

:func:`run_study` evaluates every case that has no checkpoint yet, persists each
finished case immediately (see :mod:`passenger_ocp.studies.checkpoint`) and returns a
labelled :class:`xarray.Dataset`:

* grid studies: one dimension per grid parameter (coordinates = the grid values);
* sampled studies: a ``case`` dimension with one coordinate per parameter;
* one data variable per metric (array metrics get extra dims ``<metric>_dim_<k>``),
  plus ``status`` (``'ok'``/``'invalid'``/``'failed'``/``'missing'``; NaN/inf metrics
  or a failed validity verdict are ``'invalid'``, never ``'ok'``), ``error``, ``case_seed``, ``case_key``,
  ``attempts``, ``duration_s`` and ``worker`` (``host:pid`` that computed the case);
* fixed parameter values as scalar coordinates;
* ``attrs``: versions and git revision (:func:`~.metadata.environment_metadata`), the
  study definition as JSON, its fingerprint, timestamps, timings (``wall_time_s``,
  ``compute_time_s``, ``cases_per_minute``, ``case_time_total_s``), counts
  (``n_cases``, ``n_computed``, ``n_from_checkpoint``, ``n_failed``, ``n_invalid``,
  ``n_stale_checkpoint_versions``), ``threads`` (BLAS/OpenMP threads per worker; 0: the
  libraries' default), ``evaluator_defaults`` (JSON of the evaluate function's
  ``defaults`` attribute, e.g. its integration tolerances; '' if it has none) and
  ``run_mode``
  (``'serial'``, ``'local-cluster'``, ``'scheduler'``, or ``'checkpoint'`` when every
  case was loaded from checkpoints).

Which process computes a case never changes its result: each case gets its own seed
derived from the study seed and its index (:func:`~.spec.case_seed`).
"""

from __future__ import annotations

import collections
import datetime
import logging
import math
import numbers
import os
import socket
import sys
import time
import traceback as traceback_mod
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputShapeError, ParameterError, SignalError
from .checkpoint import CaseResult, CheckpointStore
from .exceptions import (CaseFailureWarning, SchedulerUnreachableError, StudyDependencyError,
                         StudyError)
from .metadata import environment_metadata

if TYPE_CHECKING:
    import distributed
    import xarray

    from .spec import Study

__all__ = [
    "execute",
    "execute_case",
    "build_dataset",
    "save_results",
    "load_results",
    "failed_cases",
    "default_checkpoint_dir",
    "LOCAL_CLUSTER_CONFIG",
]

#: Dask settings of the local clusters the package starts (studies, multi-start, Pareto
#: fronts): the workers' statistical profiler off. It takes the GIL every 10 ms, which
#: slows short cases and Python callbacks inside IPOPT (``docs/studies.md``).
LOCAL_CLUSTER_CONFIG = {"distributed.worker.profile.enabled": False}

_log = logging.getLogger(__name__)
_TRACEBACK_LIMIT = 20_000
_POLL_S = 2.0             # how often a parallel run checks that the cluster has workers
_BATCH_TARGET_S = 0.25    # s: short cases go to a worker in batches lasting about this long
_BATCH_MAX = 16           # cases per Dask task at most
_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))


def _utc_now():
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="milliseconds")


def _external_stacklevel():
    """stacklevel of the first frame outside this subpackage (for warnings)."""
    level, frame = 1, sys._getframe(1)
    while frame is not None and frame.f_code.co_filename.startswith(_PACKAGE_DIR):
        frame = frame.f_back
        level += 1
    return level


def _describe(index, arguments):
    return f"case {index} {arguments!r}"


# --------------------------------------------------------------------------------------
# one case (runs on a worker)
# --------------------------------------------------------------------------------------

def _metrics_of(raw, metrics, index, arguments):
    if not isinstance(raw, Mapping):
        raise SignalError(f"evaluate must return a mapping of metric -> value, got "
                          f"{type(raw).__name__} for {_describe(index, arguments)}")
    out = {}
    for name in metrics:
        if name not in raw:
            returned = ", ".join(sorted(map(str, raw))) or "(nothing)"
            raise SignalError(f"metric {name!r} missing from the result of "
                              f"{_describe(index, arguments)}; evaluate returned: {returned}")
        arr = np.asarray(raw[name])
        if arr.dtype.kind not in "biuf":
            raise SignalError(f"metric {name!r} of {_describe(index, arguments)} must be real "
                              f"numbers, got {type(raw[name]).__name__} "
                              f"{str(raw[name])[:80]!r}")
        out[name] = arr.astype(float)
    return out


def _invalid_reasons(raw, values):
    """Why a case's result is not valid: non-finite metrics, or the evaluator's verdict
    (``raw['verdict']`` with ``valid`` false, e.g. a folded passenger)."""
    reasons = []
    for name, arr in values.items():
        bad = ~np.isfinite(arr)
        if np.any(bad):
            first = arr[bad].ravel()[0] if arr.ndim else arr
            reasons.append(f"metric {name!r} is not finite ({float(first)!r})")
    verdict = raw.get("verdict") if isinstance(raw, Mapping) else None
    if verdict is not None:
        valid = verdict.get("valid") if isinstance(verdict, Mapping) else getattr(
            verdict, "valid", None)
        why = verdict.get("reasons", ()) if isinstance(verdict, Mapping) else getattr(
            verdict, "reasons", ())
        if valid is False or valid == 0:
            reasons += [str(r) for r in why] or ["the evaluator's validity verdict failed"]
    return reasons


def execute_case(evaluate: Callable[[dict, int], Mapping[str, Any]], case_key: str, index: int,
                 arguments: dict[str, Any], seed: int, metrics: Sequence[str], *,
                 retries: int = 0) -> CaseResult:
    """Evaluate one case, catching its failures (what a worker runs for every case).

    Parameters
    ----------
    evaluate : callable
        ``evaluate(case: dict, seed: int) -> Mapping``.
    case_key : str
        :attr:`Case.key`.
    index : int
        Case index.
    arguments : dict
        Values passed to ``evaluate`` (a fresh copy is passed to every attempt).
    seed : int
        Per-case seed.
    metrics : sequence of str
        Metrics to extract from the returned mapping.
    retries : int, optional
        Further attempts after an exception (same seed; helps only with transient
        failures).

    Returns
    -------
    CaseResult
        ``status='ok'`` with finite metrics; ``'invalid'`` with the metrics when one is
        not finite (NaN/inf is never ``'ok'``) or the returned ``'verdict'`` is not
        valid, the reasons in ``error``; ``'failed'`` if every attempt raised;
        ``'broken'`` (never checkpointed; the runner raises) if evaluate broke its
        contract (missing metric, non-numeric value).
    """
    started = _utc_now()
    t0 = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    error = tb = ""
    attempts = 0
    for attempts in range(1, retries + 2):
        try:
            raw = evaluate(dict(arguments), seed)
        except Exception as exc:  # noqa: BLE001 - every failure of a case is recorded
            error = f"{type(exc).__name__}: {exc}"
            tb = traceback_mod.format_exc()[-_TRACEBACK_LIMIT:]
            continue
        try:
            values = _metrics_of(raw, metrics, index, arguments)
        except SignalError as exc:
            return CaseResult(key=case_key, index=index, status="broken", error=str(exc),
                              attempts=attempts, duration_s=time.perf_counter() - t0,
                              started_utc=started, finished_utc=_utc_now(), worker=worker,
                              persist=False)
        reasons = _invalid_reasons(raw, values)
        return CaseResult(key=case_key, index=index, status="invalid" if reasons else "ok",
                          metrics=values, error="; ".join(reasons), attempts=attempts,
                          duration_s=time.perf_counter() - t0, started_utc=started,
                          finished_utc=_utc_now(), worker=worker)
    return CaseResult(key=case_key, index=index, status="failed", error=error, traceback=tb,
                      attempts=attempts, duration_s=time.perf_counter() - t0,
                      started_utc=started, finished_utc=_utc_now(), worker=worker)


def _execute_remote(evaluate, cases, metrics, retries, threads):
    # one Dask task: a batch of (key, index, arguments, seed), evaluated in order;
    # positional arguments because Client.submit reserves the keywords `key` and `retries`
    from ..threads import thread_limit

    with thread_limit(threads):
        return [execute_case(evaluate, key, index, arguments, seed, metrics, retries=retries)
                for key, index, arguments, seed in cases]


def _batch_size(mean_duration: float | None, remaining: int, nthreads: int) -> int:
    """Cases per Dask task: 1 while no case's duration (s) is known, then enough short
    cases for a task of about ``_BATCH_TARGET_S`` (at most ``_BATCH_MAX``), while leaving
    at least two tasks per worker thread among the ``remaining`` cases not yet submitted."""
    if mean_duration is None:
        return 1
    size = min(math.ceil(_BATCH_TARGET_S / max(mean_duration, 1e-6)), _BATCH_MAX,
               remaining // (2 * nthreads))
    return max(1, size)


# --------------------------------------------------------------------------------------
# progress
# --------------------------------------------------------------------------------------

class _Progress:
    """tqdm bar when tqdm is installed, else a line on stderr every few seconds."""

    def __init__(self, *, total, desc, enabled):
        self.total, self.desc, self.enabled = total, desc, enabled
        self.n = 0
        self.t0 = self.last = time.monotonic()
        self.bar = None
        if enabled and total:
            try:
                from tqdm import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, desc=desc, unit="case", file=sys.stderr)

    def update(self):
        self.n += 1
        if self.bar is not None:
            self.bar.update(1)
        elif self.enabled:
            now = time.monotonic()
            if now - self.last >= 5.0 or self.n == self.total:
                rate = 60.0 * self.n / max(now - self.t0, 1e-9)
                print(f"{self.desc}: {self.n}/{self.total} cases ({rate:.1f} cases/min)",
                      file=sys.stderr, flush=True)
                self.last = now

    def close(self):
        if self.bar is not None:
            self.bar.close()


# --------------------------------------------------------------------------------------
# executors
# --------------------------------------------------------------------------------------

def _available_cpus():
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


#: Address schemes of the Dask schedulers a study can connect to.
SCHEDULER_SCHEMES = ("tcp", "tls")


def _require(module):
    """Import an optional dependency of the studies, or say which extra installs it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise StudyDependencyError(
            f"parameter studies need {module!r}, which is not installed; install the "
            "studies extra: pip install 'passenger-ocp[studies]'") from None


def _parse_scheduler_address(address):
    """``(scheme, host, port)`` of a ``tcp://host:port`` or ``tls://host:port`` address
    (``host:port`` means tcp); ParameterError for anything else."""
    text = address.strip()
    scheme, sep, location = text.partition("://")
    if not sep:
        scheme, location = "tcp", text
    if scheme not in SCHEDULER_SCHEMES:
        raise ParameterError(f"invalid scheduler address {address!r}: scheme {scheme!r} is not "
                             f"supported; use {' or '.join(s + '://host:port' for s in SCHEDULER_SCHEMES)}")
    host, sep, port = location.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ParameterError(f"invalid scheduler address {address!r}: expected "
                             f"{scheme}://host:port with a port 1..65535")
    return scheme, host, int(port)


def _probe_scheduler(address, timeout):
    """Fail fast (before any work) if the scheduler at ``address`` does not answer the
    Dask handshake within ``timeout`` s: closed port, a listener that accepts and never
    answers, one that speaks another protocol."""
    scheme, host, port = _parse_scheduler_address(address)
    t0 = time.monotonic()
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        raise SchedulerUnreachableError(
            f"Dask scheduler {address!r} is unreachable ({exc}); no case was started. "
            "Check the address, or run with scheduler=None for a local cluster") from exc
    if scheme != "tcp":
        return      # tls needs the caller's security settings; distributed checks it
    remaining = max(timeout - (time.monotonic() - t0), 0.5)
    import asyncio
    import concurrent.futures

    async def handshake():
        from distributed.comm import connect

        comm = await connect(f"tcp://{host}:{port}", timeout=remaining)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    def run():
        return asyncio.run(asyncio.wait_for(handshake(), remaining))

    pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)
    try:
        reply = pool.submit(run).result(timeout=remaining + 2.0)
    except (TimeoutError, concurrent.futures.TimeoutError, asyncio.TimeoutError):
        raise SchedulerUnreachableError(
            f"Dask scheduler {address!r} accepted the connection but did not answer the "
            f"handshake within {timeout:g} s; no case was started") from None
    except Exception as exc:  # noqa: BLE001 - anything else: not a Dask scheduler
        raise SchedulerUnreachableError(
            f"{address!r} does not answer like a Dask scheduler ({type(exc).__name__}); no "
            "case was started") from None
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
    if not isinstance(reply, Mapping) or reply.get("type") != "Scheduler":
        raise SchedulerUnreachableError(
            f"{address!r} answered, but not as a Dask scheduler; no case was started")


def _connect(scheduler, *, n_workers, n_pending, connect_timeout, worker_timeout,
             cluster_options):
    """(client, own_client, cluster, mode, address)."""
    distributed = _require("distributed")

    if isinstance(scheduler, distributed.Client):
        return scheduler, False, None, "scheduler", str(scheduler.scheduler.address)
    if isinstance(scheduler, str):
        _probe_scheduler(scheduler, connect_timeout)
        try:
            client = distributed.Client(scheduler, timeout=connect_timeout,
                                        set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise SchedulerUnreachableError(
                f"could not connect to the Dask scheduler {scheduler!r} within "
                f"{connect_timeout} s ({exc}); no case was started") from exc
        try:
            client.wait_for_workers(1, timeout=worker_timeout)
        except (TimeoutError, OSError) as exc:
            client.close()
            raise StudyError(
                f"no Dask worker joined the scheduler {scheduler!r} within {worker_timeout:g} "
                "s (worker_timeout); no case was started. Start workers "
                "(dask worker <address>) or run without a scheduler") from exc
        return client, True, None, "scheduler", scheduler
    n = n_workers if n_workers is not None else max(1, min(_available_cpus(), n_pending))
    options = {"dashboard_address": ":0", **dict(cluster_options or {})}  # no fixed port
    import dask

    with dask.config.set(LOCAL_CLUSTER_CONFIG):
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           **options)
    try:
        client = distributed.Client(cluster, set_as_default=False)
    except BaseException:
        cluster.close()
        raise
    return client, True, cluster, "local-cluster", str(cluster.scheduler_address)


def _run_parallel(study, pending, accept, *, client, retries, worker_timeout, threads):
    import distributed

    killed_worker = getattr(distributed, "KilledWorker", None)
    if killed_worker is None:  # pragma: no cover - older distributed
        from distributed.scheduler import KilledWorker as killed_worker
    nthreads = max(1, sum(client.nthreads().values()))
    window = max(8, 4 * nthreads)
    todo = collections.deque(pending)
    in_flight = {}
    # results come with the completions (one transfer per batch, not one per case)
    ac = distributed.as_completed(loop=client.loop, with_results=True, raise_errors=False)

    time_done, n_done = 0.0, 0      # evaluation time of the finished cases, their number

    def submit_next():
        mean = time_done / n_done if n_done else None
        batch = [todo.popleft()
                 for _ in range(min(_batch_size(mean, len(todo), nthreads), len(todo)))]
        if not batch:
            return
        key = f"{study.name}-{batch[0].key}" + (f"+{len(batch) - 1}" if len(batch) > 1 else "")
        fut = client.submit(_execute_remote, study.evaluate,
                            [(c.key, c.index, c.arguments, c.seed) for c in batch],
                            study.metrics, retries, threads, key=key, pure=False)
        in_flight[fut.key] = (fut, batch)
        ac.add(fut)

    no_workers_since = None
    last_check = time.monotonic()
    try:
        for _ in range(window):
            submit_next()
        while in_flight:
            done = ac.next_batch(block=False)
            if not done:
                time.sleep(0.01)
                if time.monotonic() - last_check < _POLL_S:
                    continue
                # nothing finished for a while: check that somebody is still working on it
                last_check = time.monotonic()
                if client.nthreads():
                    no_workers_since = None
                elif no_workers_since is None:
                    no_workers_since = time.monotonic()
                elif time.monotonic() - no_workers_since > worker_timeout:
                    raise StudyError(
                        f"the Dask cluster has had no workers for {worker_timeout:g} s "
                        "(worker_timeout); finished cases are checkpointed, run the study "
                        "again to resume")
                continue
            for fut, result in done:
                _, batch = in_flight.pop(fut.key)
                if isinstance(result, killed_worker):
                    result = [CaseResult(key=case.key, index=case.index, status="failed",
                                         error=f"KilledWorker: {result}", attempts=1,
                                         finished_utc=_utc_now(), persist=False)
                              for case in batch]
                elif isinstance(result, BaseException):
                    raise StudyError(
                        f"{_describe(batch[0].index, batch[0].arguments)} could not be run "
                        f"on the Dask cluster ({type(result).__name__}: {result}); finished "
                        "cases are checkpointed, run the study again to resume") from result
                else:
                    time_done += sum(r.duration_s for r in result)
                    n_done += len(result)
                fut.release()
                for case, case_result in zip(batch, result):
                    accept(case, case_result)
                submit_next()
    finally:
        if in_flight:
            client.cancel([f for f, _ in in_flight.values()])


# --------------------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------------------

def build_dataset(study: Study, results: Mapping[str, CaseResult], *,
                  attrs: Mapping[str, Any] | None = None) -> xarray.Dataset:
    """Assemble the labelled results Dataset of ``study``.

    Parameters
    ----------
    study : Study
    results : mapping of str to CaseResult
        Results by case key; cases without a result get status ``'missing'``.
    attrs : mapping, optional
        Dataset attributes.

    Returns
    -------
    xarray.Dataset
    """
    import xarray as xr

    cases = study.cases()
    shape, dims = study.shape, study.dims
    n = len(cases)
    metric_shape: dict[str, tuple[int, ...]] = {}
    for res in results.values():
        if res.status in ("ok", "invalid"):
            for m in study.metrics:
                metric_shape.setdefault(m, np.shape(res.metrics[m]))
    data = {}
    for m in study.metrics:
        mshape = metric_shape.get(m, ())
        arr = np.full((n, *mshape), np.nan)
        for case in cases:
            res = results.get(case.key)
            if res is not None and res.status in ("ok", "invalid"):
                arr[case.index] = res.metrics[m]
        extra = tuple(f"{m}_dim_{k}" for k in range(len(mshape)))
        data[m] = ((*dims, *extra), arr.reshape(*shape, *mshape))

    def per_case(fn, dtype):
        return (dims, np.array([fn(results.get(c.key)) for c in cases], dtype=dtype)
                .reshape(shape))

    data["status"] = per_case(lambda r: r.status if r is not None else "missing", str)
    data["error"] = per_case(lambda r: r.error if r is not None else "", str)
    data["attempts"] = per_case(lambda r: r.attempts if r is not None else 0, np.int64)
    data["duration_s"] = per_case(lambda r: r.duration_s if r is not None else np.nan, float)
    data["worker"] = per_case(lambda r: r.worker if r is not None else "", str)
    data["case_seed"] = (dims, np.array([c.seed for c in cases], dtype=np.int64).reshape(shape))
    data["case_key"] = (dims, np.array([c.key for c in cases], dtype=str).reshape(shape))
    if study.grid is not None:
        coords = {name: (name, np.asarray(values)) for name, values in study.grid}
    else:
        coords = {"case": ("case", np.arange(n))}
        for name in study.parameter_names:
            coords[name] = ("case", np.asarray([c.parameters[name] for c in cases]))
    for name, value in study.fixed:
        coords[name] = ((), np.asarray(value))
    ds = xr.Dataset(data_vars=data, coords=coords, attrs=dict(attrs or {}))
    ds["case_seed"].attrs["description"] = (
        "per-case seed: SeedSequence(study seed, spawn_key=(1, case index)) as 63-bit int")
    ds["duration_s"].attrs["units"] = "s"
    # units: from the evaluate function's ``metric_units`` / ``parameter_units`` (every
    # evaluator of passenger_ocp.studies.evaluators declares them)
    mu = dict(getattr(study.evaluate, "metric_units", None) or {})
    pu = dict(getattr(study.evaluate, "parameter_units", None) or {})
    for m in study.metrics:
        if m in mu:
            ds[m].attrs["units"] = mu[m]
    for name in ds.coords:
        if name in pu and ds[name].dtype.kind in "fiu":
            ds[name].attrs["units"] = pu[name]
    missing = [m for m in study.metrics if m not in mu]
    if missing:
        ds.attrs["metrics_without_units"] = ", ".join(missing)
    return ds


def save_results(ds: xarray.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write a results Dataset to NetCDF-4 (h5netcdf engine), atomically.

    Parameters
    ----------
    ds : xarray.Dataset
    path : str or os.PathLike

    Returns
    -------
    pathlib.Path
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".tmp-{path.name}-{os.getpid()}.nc"
    try:
        ds.to_netcdf(tmp, engine="h5netcdf")
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if tmp.exists():
            tmp.unlink()
        raise
    return path


def load_results(path: str | os.PathLike[str]) -> xarray.Dataset:
    """Read a results Dataset written by :func:`save_results` (fully into memory).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    xarray.Dataset
    """
    import xarray as xr

    return xr.load_dataset(path, engine="h5netcdf")


def failed_cases(ds: xarray.Dataset) -> list[dict[str, Any]]:
    """The failed cases of a results Dataset.

    Parameters
    ----------
    ds : xarray.Dataset

    Returns
    -------
    list of dict
        One dict per failed case: its coordinates (parameter values, and ``case`` for
        sampled studies) and ``'error'``.
    """
    status = np.asarray(ds["status"].values).astype(str)
    dims = ds["status"].dims
    varying = [name for name, coord in ds.coords.items() if coord.dims]
    out = []
    for idx in np.argwhere(status == "failed"):
        point = ds.isel(dict(zip(dims, map(int, idx))))
        row = {name: point.coords[name].values.item() for name in varying}
        row["error"] = str(point["error"].values.item())
        out.append(row)
    return out


def default_checkpoint_dir(study: Study, *, root: str | os.PathLike[str] | None = None) -> Path:
    """Default checkpoint directory: ``<root>/.passenger_ocp_studies/<name>-<fp12>``.

    Parameters
    ----------
    study : Study
    root : str or os.PathLike, optional
        Defaults to the current directory.

    Returns
    -------
    pathlib.Path
    """
    root = Path(root) if root is not None else Path.cwd()
    return root / ".passenger_ocp_studies" / f"{study.name}-{study.fingerprint[:12]}"


# --------------------------------------------------------------------------------------
# run
# --------------------------------------------------------------------------------------

def _check_output(output):
    """Output-path problems, detected before the first case (ParameterError)."""

    output = Path(output)
    try:
        return _check_output_path(output)
    except ParameterError as exc:
        raise ParameterError(f"output {str(output)!r} cannot be written: {exc}") from None


def _check_output_path(output):
    from .._cliutil import prepare_output_dir

    if output.is_dir():
        raise ParameterError(f"output {str(output)!r} is a directory; give a file name such "
                             "as results.nc")
    if output.exists() and not os.access(output, os.W_OK):
        raise ParameterError(f"output {str(output)!r} exists and is not writable")
    prepare_output_dir(output.parent, what="directory of the output")
    return output


def _check_options(study, *, parallel, n_workers, scheduler, connect_timeout, retries,
                   rerun_failed, progress, checkpoint_dir, output, cluster_options,
                   worker_timeout, threads):
    from ..threads import check_threads

    check_threads(threads)
    for name, value in (("parallel", parallel), ("rerun_failed", rerun_failed)):
        if not isinstance(value, bool):
            raise ParameterError(f"{name} must be True or False, got {value!r}")
    if progress is not None and not isinstance(progress, bool):
        raise ParameterError(f"progress must be None, True or False, got {progress!r}")
    if n_workers is not None and (isinstance(n_workers, bool) or
                                  not isinstance(n_workers, numbers.Integral) or n_workers < 1):
        raise ParameterError(f"n_workers must be a positive integer or None, got {n_workers!r}")
    if isinstance(retries, bool) or not isinstance(retries, numbers.Integral) or retries < 0:
        raise ParameterError(f"retries must be a non-negative integer, got {retries!r}")
    for name, value in (("connect_timeout", connect_timeout),
                        ("worker_timeout", worker_timeout)):
        if (isinstance(value, bool) or not isinstance(value, numbers.Real)
                or not value > 0 or not math.isfinite(value)):
            raise ParameterError(f"{name} must be a positive number of seconds, got "
                                 f"{value!r}")
    if isinstance(scheduler, str):
        _parse_scheduler_address(scheduler)
    if scheduler is not None:
        if not parallel:
            raise ParameterError("scheduler= was given with parallel=False; drop one of them")
        if n_workers is not None:
            raise ParameterError("n_workers= only applies to the local cluster; the cluster at "
                                 "scheduler= keeps its own workers")
        if cluster_options is not None:
            raise ParameterError("cluster_options= only applies to the local cluster")
        if not isinstance(scheduler, str):
            distributed = _require("distributed")

            if not isinstance(scheduler, distributed.Client):
                raise ParameterError(f"scheduler must be an address such as 'tcp://host:8786' "
                                     f"or a distributed.Client, got {scheduler!r}")
    if not parallel and (n_workers is not None or cluster_options is not None):
        raise ParameterError("n_workers=/cluster_options= were given with parallel=False")
    if cluster_options is not None and not isinstance(cluster_options, Mapping):
        raise ParameterError(f"cluster_options must be a mapping, got {cluster_options!r}")
    for name, value in (("checkpoint_dir", checkpoint_dir), ("output", output)):
        if value is not None and not isinstance(value, (str, os.PathLike)):
            raise ParameterError(f"{name} must be a path or None, got {value!r}")
    if output is not None:
        _check_output(output)


def execute(study: Study, *, checkpoint_dir: str | os.PathLike[str] | None = "auto",
            parallel: bool = True, n_workers: int | None = None,
            scheduler: str | distributed.Client | None = None, connect_timeout: float = 10.0,
            worker_timeout: float = 60.0, retries: int = 0, rerun_failed: bool = False,
            progress: bool | None = None, output: str | os.PathLike[str] | None = None,
            cluster_options: Mapping[str, Any] | None = None,
            threads: int | None = None) -> xarray.Dataset:
    """Run every case of ``study`` not yet checkpointed and return all results (the work
    behind :meth:`Study.run` and :func:`run_study`).

    Parameters
    ----------
    study : Study
        The study.
    checkpoint_dir : str, os.PathLike or None, optional
        Directory of the per-case checkpoints; ``'auto'`` (default) is
        :func:`default_checkpoint_dir` under the current directory; ``None`` disables
        checkpointing (nothing survives an interruption). Running again with the same
        directory resumes: finished cases are loaded, not recomputed.
    parallel : bool, optional
        Evaluate on Dask (default) or serially in this process.
    n_workers : int, optional
        Workers of the local cluster (default: CPUs available, at most the number of
        pending cases). Each worker is a process with one thread.
    scheduler : str or distributed.Client, optional
        Address of an existing Dask scheduler (``'tcp://host:8786'``) or a connected
        client, instead of a local cluster. An unreachable address raises
        :class:`SchedulerUnreachableError` before any case starts.
    connect_timeout : float, optional
        Seconds to wait for the scheduler to accept the connection and answer the Dask
        handshake (a listener that never answers or speaks another protocol raises
        :class:`SchedulerUnreachableError`).
    worker_timeout : float, optional
        Seconds to wait for a worker: at the start (a scheduler without workers raises
        :class:`StudyError`, no case started) and during the run (the cluster lost every
        worker; finished cases stay checkpointed).
    retries : int, optional
        Further attempts of a case whose evaluate raised (same seed).
    rerun_failed : bool, optional
        Re-run cases checkpointed as failed (by default they are reported again).
    progress : bool, optional
        Progress bar (tqdm if installed, else a line on stderr every 5 s); default:
        only when stderr is a terminal.
    output : str or os.PathLike, optional
        Also write the results to this NetCDF file (:func:`save_results`). Its directory
        is created and checked for writing before the first case; if the final write
        fails anyway, the results go to ``results-<name>-<time>.nc`` in the checkpoint
        directory (or the temporary directory) and :class:`StudyError` says where.
    cluster_options : mapping, optional
        Further keyword arguments of :class:`distributed.LocalCluster`.
    threads : int, optional
        BLAS/OpenMP threads per Dask worker while it evaluates a case (default: the
        limit of :func:`passenger_ocp.threads.set_threads` or ``--threads`` if set,
        else 1); in a serial run, the limit in this process (default: unchanged).
        Recorded in the results' ``threads`` attribute.

    Returns
    -------
    xarray.Dataset
        See the module docstring. Failed cases have NaN metrics, ``status='failed'`` and
        the error message; a :class:`CaseFailureWarning` lists them.

    Raises
    ------
    ParameterError
        Invalid options (before any work).
    SchedulerUnreachableError
        The scheduler at ``scheduler`` does not answer (before any work).
    StudyError
        The checkpoint directory is used by another run, or the cluster failed; finished
        cases stay checkpointed.
    SignalError
        ``evaluate`` returned no mapping, missed a metric or returned a non-numeric one.
    InputShapeError
        A metric's shape differs between cases.
    """
    _check_options(study, parallel=parallel, n_workers=n_workers, scheduler=scheduler,
                   connect_timeout=connect_timeout, retries=retries, rerun_failed=rerun_failed,
                   progress=progress, checkpoint_dir=checkpoint_dir, output=output,
                   cluster_options=cluster_options, worker_timeout=worker_timeout,
                   threads=threads)
    _require("xarray")
    from ..threads import process_threads, thread_limit, worker_threads
    started_utc = _utc_now()
    t0 = time.perf_counter()
    cases = study.cases()
    if isinstance(checkpoint_dir, str) and checkpoint_dir == "auto":
        checkpoint_dir = default_checkpoint_dir(study)
    store = CheckpointStore(checkpoint_dir, study=study) if checkpoint_dir is not None else None
    results = {}
    shapes: dict[str, tuple[tuple[int, ...], int]] = {}

    def check_shapes(case, result):
        for m, value in result.metrics.items():
            ref = shapes.setdefault(m, (np.shape(value), case.index))
            if ref[0] != np.shape(value):
                raise InputShapeError(
                    f"metric {m!r} has shape {np.shape(value)} in case {case.index} but "
                    f"{ref[0]} in case {ref[1]}; a metric must have the same shape in "
                    "every case")

    client = cluster = None
    own_client = False
    mode, address, workers = ("serial" if not parallel else "local-cluster"), "", 1
    prog = None
    try:
        if store is not None:
            store.open()
            done = store.completed(cases)
            if rerun_failed:
                done = {k: r for k, r in done.items() if r.status == "ok"}
        else:
            done = {}
        by_key = {c.key: c for c in cases}
        for key, res in done.items():
            if res.status in ("ok", "invalid"):
                check_shapes(by_key[key], res)
        results.update(done)
        pending = [c for c in cases if c.key not in done]
        if done:
            _log.info("study %s: %d of %d cases loaded from %s", study.name, len(done),
                      len(cases), store.directory)

        def accept(case, result):
            if result.status == "broken":
                raise SignalError(result.error)
            if result.status in ("ok", "invalid"):
                check_shapes(case, result)
            if store is not None and result.persist:
                store.save(case, result)
            results[case.key] = result
            prog.update()

        if pending and parallel:
            client, own_client, cluster, mode, address = _connect(
                scheduler, n_workers=n_workers, n_pending=len(pending),
                connect_timeout=connect_timeout, worker_timeout=worker_timeout,
                cluster_options=cluster_options)
            workers = len(client.nthreads())
        if not pending:
            mode, workers = "checkpoint", 0  # every case was loaded, nothing ran
        show = sys.stderr.isatty() if progress is None else progress
        prog = _Progress(total=len(pending), desc=study.name, enabled=show)
        t_compute = time.perf_counter()
        if pending and parallel:
            threads = worker_threads(threads)
            _run_parallel(study, pending, accept, client=client, retries=int(retries),
                          worker_timeout=float(worker_timeout), threads=threads)
        else:
            with thread_limit(threads):
                for case in pending:
                    accept(case, execute_case(study.evaluate, case.key, case.index,
                                              case.arguments, case.seed, study.metrics,
                                              retries=int(retries)))
            threads = threads if threads is not None else process_threads()
        compute_s = time.perf_counter() - t_compute
    finally:
        if prog is not None:
            prog.close()
        if client is not None and own_client:
            client.close()
        if cluster is not None:
            cluster.close()
        if store is not None:
            store.close()

    wall = time.perf_counter() - t0
    n_computed = len(pending)
    n_failed = sum(r.status == "failed" for r in results.values())
    n_invalid = sum(r.status == "invalid" for r in results.values())
    attrs = {
        **environment_metadata(),
        "study_name": study.name,
        "study_description": study.description,
        "study_definition": study.to_json(),
        "study_fingerprint": study.fingerprint,
        "seeding_scheme": study.scheme,
        "run_mode": mode,
        "scheduler_address": address,
        "n_workers": int(workers),
        "checkpoint_dir": str(store.directory) if store is not None else "",
        "started_utc": started_utc,
        "finished_utc": _utc_now(),
        "wall_time_s": float(wall),
        "compute_time_s": float(compute_s),
        "cases_per_minute": float(60.0 * n_computed / compute_s) if compute_s > 0 else 0.0,
        "n_cases": len(cases),
        "n_computed": n_computed,
        "n_from_checkpoint": len(done),
        "n_failed": int(n_failed),
        "n_invalid": int(n_invalid),
        "n_stale_checkpoint_versions": int(store.stale) if store is not None else 0,
        "case_time_total_s": float(sum(r.duration_s for r in results.values())),
        "retries": int(retries),
        "threads": int(threads) if threads is not None else 0,
        "evaluator_defaults": _defaults_json(study.evaluate),
    }
    ds = build_dataset(study, results, attrs=attrs)
    for status, count, verb in (("failed", n_failed, "failed"),
                                ("invalid", n_invalid, "are invalid")):
        if count:
            examples = [f"case {r.index}: {r.error}" for r in
                        sorted((r for r in results.values() if r.status == status),
                               key=lambda r: r.index)[:5]]
            warnings.warn(f"study {study.name!r}: {count} of {len(cases)} cases {verb} "
                          f"(status={status!r} in the results), e.g. " + "; ".join(examples),
                          CaseFailureWarning, stacklevel=_external_stacklevel())
    if output is not None:
        _save_or_fallback(ds, output, store.directory if store is not None else None,
                          study.name)
    return ds


def _defaults_json(evaluate):
    """The evaluator's ``defaults`` mapping (case values it uses when a case does not set
    them, e.g. the integration tolerances) as JSON, or '' if it has none."""
    import json

    defaults = getattr(evaluate, "defaults", None)
    if not isinstance(defaults, Mapping):
        return ""
    return json.dumps({str(k): v for k, v in defaults.items()}, sort_keys=True, default=repr)


def _save_or_fallback(ds, output, checkpoint_dir, name):
    """Write the results; if that fails, write them to a fallback file and raise
    StudyError saying where (finished work is never lost at the last step)."""
    try:
        return save_results(ds, output)
    except Exception as exc:  # noqa: BLE001 - any failure of the final write
        reason = f"{type(exc).__name__}: {exc}"
    import tempfile

    stamp = time.strftime("%Y%m%dT%H%M%S")
    for directory in ([checkpoint_dir] if checkpoint_dir is not None else []) + [
            Path(tempfile.gettempdir())]:
        fallback = Path(directory) / f"results-{name}-{stamp}-{os.getpid()}.nc"
        try:
            save_results(ds, fallback)
        except Exception:  # noqa: BLE001 - try the next place
            continue
        raise StudyError(f"could not write the results to {str(output)!r} ({reason}); all "
                         f"{ds.attrs['n_cases']} results were written to {str(fallback)!r} "
                         "instead")
    raise StudyError(f"could not write the results to {str(output)!r} ({reason}) nor to a "
                     "fallback file; finished cases are checkpointed, run the study again "
                     "with another output to collect them")
