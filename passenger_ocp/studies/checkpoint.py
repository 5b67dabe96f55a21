"""Per-case checkpoints of a study: one small file per finished case, written atomically.

Layout of a checkpoint directory::

    <checkpoint_dir>/
        .lock                    exclusive flock of the running runner (pid inside)
        study-<fingerprint16>.json   definition of every study that wrote here
        cases/<key>.npz          one file per finished case (ok or failed)
        cases/.tmp-*             partial writes of a killed run (removed on next open)

A case file is a NumPy ``.npz`` archive (read with ``allow_pickle=False``):

* ``__meta__`` -- 0-d unicode array holding JSON: ``format, key, fingerprint, study,
  index, params, seed, status ('ok'|'invalid'|'failed'), error, traceback, attempts,
  duration_s, started_utc, finished_utc, worker, evaluator`` (path, source hash,
  package version) and ``content_sha256`` (:func:`content_sha256` of the rest and of
  the metrics: a file whose content does not match is set aside and recomputed);
* ``metric_<name>`` -- float64 array of every metric (absent for failed cases).

It is written to ``cases/.tmp-<key>-<random>``, flushed, fsync'ed and moved into place
with :func:`os.replace`, so a file either exists complete or not at all, whatever
moment a process is killed. ``<key>`` is :attr:`Case.key`, a hash of the study
fingerprint, case index, parameter values and seed, so files of other definitions are
never mistaken for this one's.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
import uuid
import warnings
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .exceptions import StaleCheckpointWarning, StudyError

if TYPE_CHECKING:
    from .spec import Case, Study

try:  # POSIX advisory locks; released by the kernel when the process dies (even SIGKILL)
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

__all__ = ["CheckpointStore", "CaseResult", "CHECKPOINT_FORMAT", "atomic_write",
           "content_sha256"]

#: Version of the case-file format.
CHECKPOINT_FORMAT = 2


def content_sha256(meta: Mapping[str, Any], metrics: Mapping[str, ArrayLike]) -> str:
    """SHA-256 of a case file's content: its metadata (without the hash itself) and every
    metric array (name, dtype, shape, bytes), in name order."""
    import hashlib

    h = hashlib.sha256(json.dumps({k: v for k, v in meta.items() if k != "content_sha256"},
                                  sort_keys=True).encode())
    for name in sorted(metrics):
        a = np.ascontiguousarray(np.asarray(metrics[name], dtype=float))
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()



def atomic_write(path: str | os.PathLike[str], write: Callable[[IO[bytes]], object]) -> None:
    """Write a file atomically: temp file in the same directory, fsync, ``os.replace``.

    Parameters
    ----------
    path : str or os.PathLike
        Final path.
    write : callable
        ``write(binary_file_object)`` writes the content.
    """
    path = Path(path)
    tmp = path.parent / f".tmp-{path.name}-{uuid.uuid4().hex[:12]}"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    _fsync_dir(path.parent)


def _fsync_dir(directory):
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class CaseResult:
    """Outcome of one case (what a worker returns and a checkpoint file holds).

    Parameters
    ----------
    key : str
        :attr:`Case.key`.
    index : int
        Case index.
    status : {'ok', 'failed', 'invalid'}
        ``'failed'``: evaluate raised (after all retries) or the case killed its worker;
        ``'invalid'``: evaluate broke its contract (e.g. a metric missing); never
        checkpointed, the runner raises.
    metrics : dict of str to numpy.ndarray
        Metric values (float64); empty unless ``status == 'ok'``.
    error : str
        ``'ExceptionType: message'`` of the last failure, else ``''``.
    traceback : str
        Formatted traceback of the last failure (truncated), else ``''``.
    attempts : int
        Number of calls of evaluate.
    duration_s : float
        Wall time of all attempts on the worker, s.
    started_utc, finished_utc : str
        ISO-8601 UTC timestamps.
    worker : str
        ``host:pid`` of the process that ran it.
    persist : bool
        False for outcomes that must not be checkpointed (lost workers).
    """

    key: str
    index: int
    status: str
    metrics: dict = dataclasses.field(default_factory=dict)
    error: str = ""
    traceback: str = ""
    attempts: int = 0
    duration_s: float = 0.0
    started_utc: str = ""
    finished_utc: str = ""
    worker: str = ""
    persist: bool = True


class CheckpointStore:
    """The checkpoint directory of a study (see the module docstring for the format).

    Use as a context manager: entering takes an exclusive lock on the directory (a
    second runner on the same directory gets :class:`StudyError`), writes the study
    definition and removes partial writes of killed runs.

    Parameters
    ----------
    directory : str or os.PathLike
        Checkpoint directory (created if missing).
    study : Study
        The study whose cases are stored.
    """

    def __init__(self, directory: str | os.PathLike[str], *, study: Study) -> None:
        self.stale = 0
        self.directory = Path(directory)
        self.cases_dir = self.directory / "cases"
        self.study = study
        self._lock_fh = None

    # ---- lifecycle ---------------------------------------------------------------------
    def __enter__(self):
        self.open()
        return self

    def __exit__(self, *exc):
        self.close()

    def open(self) -> None:
        """Create the directory, take the lock, record the definition, clean temp files."""
        self.cases_dir.mkdir(parents=True, exist_ok=True)
        self._lock()
        definition = self.directory / f"study-{self.study.fingerprint[:16]}.json"
        if not definition.exists():
            payload = {"fingerprint": self.study.fingerprint, "format": CHECKPOINT_FORMAT,
                       "definition": self.study.to_dict(),
                       "evaluator": self.study.evaluator_identity}
            atomic_write(definition, lambda fh: fh.write(
                json.dumps(payload, indent=2).encode()))
        for tmp in self.cases_dir.glob(".tmp-*"):
            try:
                tmp.unlink()
            except FileNotFoundError:  # pragma: no cover
                pass
        self.stale = self._stale_definitions()
        if self.stale:
            warnings.warn(
                f"checkpoint directory {str(self.directory)!r} holds checkpoints of "
                f"{self.stale} other version(s) of this study (another evaluator source, "
                "package version or definition); they are not reused: every case without "
                "a checkpoint of this version is recomputed", StaleCheckpointWarning,
                stacklevel=3)

    def _stale_definitions(self):
        """How many other study definitions with this study's name wrote here."""
        n = 0
        for f in self.directory.glob("study-*.json"):
            if f.name == f"study-{self.study.fingerprint[:16]}.json":
                continue
            try:
                payload = json.loads(f.read_text())
            except (OSError, ValueError):
                continue
            definition = payload.get("definition", {}) if isinstance(payload, dict) else {}
            if definition.get("name") == self.study.name:
                n += 1
        return n

    def close(self) -> None:
        """Release the lock."""
        if self._lock_fh is not None:
            if fcntl is not None:
                fcntl.flock(self._lock_fh.fileno(), fcntl.LOCK_UN)
            self._lock_fh.close()
            self._lock_fh = None

    def _lock(self):
        if fcntl is None:  # pragma: no cover
            return
        fh = open(self.directory / ".lock", "a+")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "unknown"
            fh.close()
            raise StudyError(f"checkpoint directory {str(self.directory)!r} is in use by another "
                             f"run (pid {holder}); wait for it or use another directory") from None
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
        self._lock_fh = fh

    # ---- cases -------------------------------------------------------------------------
    def path(self, key: str) -> Path:
        """Path of the file of the case with checkpoint key ``key``."""
        return self.cases_dir / f"{key}.npz"

    def save(self, case: Case, result: CaseResult) -> None:
        """Persist a finished case atomically.

        Parameters
        ----------
        case : Case
        result : CaseResult
        """
        meta = {"format": CHECKPOINT_FORMAT, "key": case.key,
                "fingerprint": self.study.fingerprint, "study": self.study.name,
                "index": case.index, "params": case.parameters, "seed": case.seed,
                "status": result.status, "error": result.error,
                "traceback": result.traceback, "attempts": result.attempts,
                "duration_s": result.duration_s, "started_utc": result.started_utc,
                "finished_utc": result.finished_utc, "worker": result.worker,
                "evaluator": self.study.evaluator_identity}
        metrics = {name: np.asarray(value, dtype=float)
                   for name, value in result.metrics.items()}
        meta["content_sha256"] = content_sha256(meta, metrics)
        arrays = {"__meta__": np.array(json.dumps(meta))}
        for name, value in metrics.items():
            arrays[f"metric_{name}"] = value
        atomic_write(self.path(case.key), lambda fh: np.savez(fh, **arrays))

    def load(self, case: Case) -> CaseResult | None:
        """The checkpointed result of ``case``, or None if it has none.

        A file that cannot be read or belongs to another definition is renamed to
        ``<key>.npz.bad-<time>`` with a warning, and the case counts as not finished.

        Returns
        -------
        CaseResult or None
        """
        path = self.path(case.key)
        if not path.exists():
            return None
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["__meta__"][()]))
                metrics = {k[len("metric_"):]: z[k] for k in z.files if k.startswith("metric_")}
            if (meta.get("format") != CHECKPOINT_FORMAT or meta.get("key") != case.key
                    or meta.get("fingerprint") != self.study.fingerprint
                    or meta.get("index") != case.index
                    or meta.get("status") not in ("ok", "invalid", "failed")):
                raise ValueError("checkpoint does not belong to this case")
            if meta.get("content_sha256") != content_sha256(meta, metrics):
                raise ValueError("its content does not match its content hash")
        except Exception as exc:  # noqa: BLE001 - any unreadable file is set aside
            bad = path.with_name(f"{path.name}.bad-{time.strftime('%Y%m%dT%H%M%S')}")
            os.replace(path, bad)
            warnings.warn(f"checkpoint {str(path)!r} of case {case.index} is unreadable "
                          f"({exc}); moved to {bad.name!r}, the case will be recomputed",
                          RuntimeWarning, stacklevel=2)
            return None
        return CaseResult(key=case.key, index=case.index, status=meta["status"],
                          metrics=metrics, error=meta["error"], traceback=meta["traceback"],
                          attempts=meta["attempts"], duration_s=meta["duration_s"],
                          started_utc=meta["started_utc"], finished_utc=meta["finished_utc"],
                          worker=meta["worker"])

    def completed(self, cases: Iterable[Case]) -> dict[str, CaseResult]:
        """Checkpointed results of ``cases`` (dict key -> CaseResult)."""
        present = set(os.listdir(self.cases_dir)) if self.cases_dir.is_dir() else set()
        out = {}
        for case in cases:
            if f"{case.key}.npz" not in present:
                continue
            res = self.load(case)
            if res is not None:
                out[case.key] = res
        return out
