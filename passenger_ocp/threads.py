"""One control for the BLAS and OpenMP threads of the numerical libraries.

A passenger_ocp process loads up to three OpenBLAS libraries (numpy's, scipy's, and the
one bundled with CasADi, which IPOPT/MUMPS and CVODES's dense LU call) and CasADi's
OpenMP runtime. Each starts as many threads as the machine has cores. On a machine whose
cores are shared with other work, idle BLAS threads busy-wait and small products wait for
threads that are not scheduled; one thread per process is then faster (``docs/model.md``,
"Threads").

``threads=`` (in :meth:`PassengerModel.simulate`, :meth:`CoupledModel.simulate`, the
studies' runner, ``IpoptOptions(threads=...)`` for :func:`passenger_ocp.ocp.solve`) and
``--threads`` on the command line all go through
:func:`thread_limit`: ``None`` leaves the process's current setting, an integer ``n >= 1``
caps every BLAS/OpenMP pool at ``n`` threads for the duration of the call. Study workers
run with 1 thread unless told otherwise.

Example
-------
>>> from passenger_ocp.threads import thread_limit
>>> with thread_limit(1):
...     pass            # numpy, scipy, CasADi/IPOPT/MUMPS run single-threaded here
"""

from __future__ import annotations

import contextlib
import numbers
import threading
from collections.abc import Iterator
from typing import Any

from .errors import ParameterError

__all__ = ["thread_limit", "set_threads", "process_threads", "worker_threads", "thread_info",
           "check_threads"]

#: Threads per study worker process when neither ``threads=`` nor :func:`set_threads`
#: says otherwise.
WORKER_THREADS = 1

_lock = threading.Lock()
_registered = False
_plugins_loaded = False
_process_threads: int | None = None


def check_threads(threads: int | None, *, name: str = "threads") -> int | None:
    """``threads`` if it is None or an integer >= 1, else :class:`ParameterError`.

    Parameters
    ----------
    threads : int or None
        Thread count to validate.
    name : str, keyword-only
        Name used in the error message (e.g. ``'--threads'``).

    Returns
    -------
    int or None

    Raises
    ------
    ParameterError
        ``threads`` is not None and not an integer >= 1.
    """
    if threads is None:
        return None
    if isinstance(threads, bool) or not isinstance(threads, numbers.Integral) or threads < 1:
        raise ParameterError(f"{name} must be a positive integer (threads per process) or "
                             f"None (leave the current setting), got {threads!r}")
    return int(threads)


_cached = (None, -1)      # (controller, len(sys.modules) when it scanned the libraries)


def _controller():
    """threadpoolctl's controller over every BLAS/OpenMP library loaded now, CasADi's
    bundled OpenBLAS included (loaded first, so that it is found). Scanning the loaded
    libraries takes milliseconds, so the controller is kept until modules are imported."""
    global _registered, _cached
    import sys

    import threadpoolctl

    if _cached[0] is not None and _cached[1] == len(sys.modules):
        return _cached[0]

    with _lock:
        if not _registered:
            class _CasadiOpenBLAS(threadpoolctl.OpenBLASController):
                # CasADi ships OpenBLAS as libcasadi-tp-openblas, a name threadpoolctl
                # does not look for
                filename_prefixes = ("libcasadi-tp-openblas",)

            threadpoolctl.register(_CasadiOpenBLAS)
            _registered = True
    _load_casadi_blas()
    ctl = threadpoolctl.ThreadpoolController()
    _cached = (ctl, len(sys.modules))
    return ctl


def _load_casadi_blas():
    """Load the CasADi plugins that bring its OpenBLAS (dense LU, IPOPT), so that a limit
    set now also holds for them when they are first used later."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    import casadi as ca

    _plugins_loaded = True
    ca.has_linsol("lapacklu")     # loads the plugin (and its OpenBLAS) if it exists
    ca.has_nlpsol("ipopt")


@contextlib.contextmanager
def thread_limit(threads: int | None) -> Iterator[None]:
    """Cap the threads of every BLAS and OpenMP library in this process, then restore.

    Inside the block the limit is also the default of the study workers started from this
    process (:func:`worker_threads`).

    Parameters
    ----------
    threads : int or None
        Threads per library (>= 1), or None to change nothing.

    Yields
    ------
    None

    Raises
    ------
    ParameterError
        ``threads`` is not None and not an integer >= 1.

    Example
    -------
    >>> import numpy as np
    >>> with thread_limit(1):
    ...     _ = np.ones((300, 300)) @ np.ones((300, 300))
    """
    global _process_threads
    threads = check_threads(threads)
    if threads is None:
        yield
        return
    ctl = _controller()
    outer = _process_threads
    _process_threads = threads
    try:
        with ctl.limit(limits=threads):
            yield
    finally:
        _process_threads = outer


def set_threads(threads: int) -> list[dict[str, Any]]:
    """Cap the BLAS/OpenMP threads of this process until changed again (the command
    line's ``--threads``). The value is also the default of the study workers started
    from this process (:func:`worker_threads`).

    Parameters
    ----------
    threads : int
        Threads per library (>= 1).

    Returns
    -------
    list of dict
        :func:`thread_info` after the change.

    Raises
    ------
    ParameterError
        ``threads`` is not an integer >= 1.
    """
    threads = check_threads(threads)
    if threads is None:
        raise ParameterError("set_threads needs a positive integer, got None")
    global _process_threads
    ctl = _controller()
    ctl.limit(limits=threads)          # threadpoolctl applies it now; not undone
    _process_threads = threads
    return thread_info()


def process_threads() -> int | None:
    """The limit set by :func:`set_threads` or an enclosing :func:`thread_limit` in this
    process, or None."""
    return _process_threads


def worker_threads(threads: int | None = None) -> int:
    """Threads per study worker: ``threads`` if given, else :func:`process_threads`, else
    :data:`WORKER_THREADS` (1).

    Raises
    ------
    ParameterError
        ``threads`` is not None and not an integer >= 1.
    """
    threads = check_threads(threads)
    if threads is not None:
        return threads
    return _process_threads if _process_threads is not None else WORKER_THREADS


def thread_info() -> list[dict[str, Any]]:
    """The BLAS/OpenMP libraries loaded in this process and their thread counts.

    Returns
    -------
    list of dict
        One dict per library: ``library`` (file name), ``api`` (``'openblas'``,
        ``'openmp'``, ...), ``threads`` (current limit), ``version``.
    """
    import os

    return [{"library": os.path.basename(lib.filepath), "api": lib.internal_api,
             "threads": int(lib.num_threads), "version": lib.version}
            for lib in _controller().lib_controllers]
