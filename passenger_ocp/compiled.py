"""Optional C compilation of CasADi functions, cached on disk.

CasADi evaluates an SX :class:`casadi.Function` in its virtual machine. The same function
generated as C code (:class:`casadi.CodeGenerator`) and compiled with the system C
compiler is about 4x cheaper for the passenger dynamics and about 10x cheaper for their
Jacobian (measured, ``benchmarks/bench_passenger.py``). :func:`compiled` returns such a
compiled copy, loaded with :func:`casadi.external`, together with the function's
Jacobian (``jac_<name>`` in the same library), so that CasADi's AD, and hence the Newton
matrix of CVODES, uses compiled code too.

Compilation is opt-in (``simulate(..., compiled=True)``) and cached: the shared library
is stored in :func:`cache_dir` under a hash of the serialized function, the CasADi
version and the compiler flags, so only the first use of a given function on a machine
pays the compile time (about 5-15 s per function with ``-O1``; a message is logged on
the ``passenger_ocp`` logger at INFO level). Without a C compiler, :func:`compiled`
raises :class:`CompilerUnavailableError` and the callers fall back to the CasADi virtual
machine with a warning.

Environment
-----------
``PASSENGER_OCP_CACHE``
    Cache directory (default ``$XDG_CACHE_HOME/passenger_ocp`` or
    ``~/.cache/passenger_ocp``).
``CC``
    C compiler (default ``gcc``, else ``cc``).
"""

from __future__ import annotations

import collections
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
import time
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .errors import PassengerOCPError

__all__ = ["compiled", "compiled_or_none", "cache_dir", "compiler", "CompilerUnavailableError",
           "call_numeric", "outputs_over"]

_log = logging.getLogger("passenger_ocp")

#: Compiler flags. ``-O1`` compiles the 83-state Jacobian about twice as fast as ``-O3``
#: and runs within 15 % of it; no ``-march=native`` so that a shared cache stays portable.
FLAGS = ("-O1", "-fPIC", "-shared")

_FORMAT = 1            # bump when the generated library's contents change
_loaded: dict[str, ca.Function] = {}   # library path -> Function (one load per process)


class CompilerUnavailableError(PassengerOCPError, RuntimeError):
    """No working C compiler to build a compiled function."""


def cache_dir() -> str:
    """The directory holding compiled libraries (created on demand)."""
    d = os.environ.get("PASSENGER_OCP_CACHE")
    if not d:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"),
                                                                 ".cache")
        d = os.path.join(base, "passenger_ocp")
    return d


def compiler() -> str | None:
    """Path of the C compiler (``$CC``, else ``gcc``, else ``cc``), or None."""
    for cc in (os.environ.get("CC"), "gcc", "cc"):
        if cc and shutil.which(cc):
            return shutil.which(cc)
    return None


def _key(fn, jacobian):
    h = hashlib.sha256()
    h.update(fn.serialize().encode())
    h.update(f"|casadi {ca.__version__}|flags {' '.join(FLAGS)}|format {_FORMAT}"
             f"|jacobian {bool(jacobian)}".encode())
    return h.hexdigest()[:20]


def call_numeric(fn: ca.Function, inputs: Mapping[str | int, ArrayLike],
                 outputs: Sequence[str | int] | None = None
                 ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Evaluate a CasADi function on numpy arrays through its buffer interface.

    ``fn(...)`` converts every argument to a :class:`casadi.DM` and every result back, which
    for a simulation's trajectory (83 x 2001 values) costs more than evaluating its
    outputs. This passes the numpy memory to CasADi directly.

    Parameters
    ----------
    fn : casadi.Function
        The function to evaluate.
    inputs : mapping of str or int to array_like
        Values of the dense inputs by name or index, each with as many entries as the
        input (a matrix in CasADi's orientation, rows x columns; a vector for a column).
        Inputs not given are zero.
    outputs : sequence of str or int, optional
        Outputs to compute (default all).

    Returns
    -------
    results : dict
        Output name -> ``numpy.ndarray`` of the output's shape (rows x columns; its
        transpose is C-contiguous).
    stats : dict
        ``fn``'s statistics of this call (e.g. the CVODES counters), or {} if it keeps
        none.

    Raises
    ------
    ValueError
        A sparse input or output, or an input with the wrong number of entries.
    RuntimeError
        The evaluation failed (e.g. CVODES did not reach the end); its ``stats``
        attribute holds the statistics up to the failure.

    Example
    -------
    >>> import casadi as ca
    >>> x = ca.SX.sym("x", 2)
    >>> out, _ = call_numeric(ca.Function("f", [x], [2 * x], ["x"], ["y"]), {"x": [1, 2]})
    >>> out["y"].ravel().tolist()
    [2.0, 4.0]
    """
    buf, trigger = fn.buffer()
    keep = []
    for key, value in inputs.items():
        i = key if isinstance(key, int) else fn.index_in(key)
        sp = fn.sparsity_in(i)
        a = np.asarray(value, dtype=float)
        if not sp.is_dense() or a.size != sp.numel():
            raise ValueError(f"input {fn.name_in(i)!r} of {fn.name()!r} needs {sp.numel()} "
                             f"dense entries ({sp.size1()} x {sp.size2()}), got shape "
                             f"{a.shape}")
        a = np.asfortranarray(a.reshape(sp.shape) if a.shape != sp.shape else a)
        flat = a.ravel(order="F")
        keep.append(flat)
        buf.set_arg(i, memoryview(flat))
    names = fn.name_out() if outputs is None else [
        o if isinstance(o, str) else fn.name_out(o) for o in outputs]
    results = {}
    for name in names:
        i = fn.index_out(name)
        sp = fn.sparsity_out(i)
        if not sp.is_dense():
            raise ValueError(f"output {name!r} of {fn.name()!r} is sparse")
        out = np.zeros(sp.shape, order="F")
        buf.set_res(i, memoryview(out.ravel(order="F")))
        results[name] = out
    try:
        trigger()
    except RuntimeError as err:
        err.stats = _buffer_stats(buf)
        raise
    return results, _buffer_stats(buf)


_MAPS: collections.OrderedDict = collections.OrderedDict()  # (id(fn), n) -> (fn, mapped fn)


def outputs_over(fn: ca.Function, X: np.ndarray, U: np.ndarray, p: ArrayLike) -> np.ndarray:
    """``fn(x, u, p)`` at every sample of a trajectory, in one call of compiled code.

    Parameters
    ----------
    fn : casadi.Function
        ``(x[nx], u[nu], p[np]) -> (y[ny])`` with dense inputs and output, e.g. a model's
        ``outputs``.
    X : numpy.ndarray, shape (N, nx)
        States, time-major.
    U : numpy.ndarray, shape (N, nu)
        Inputs, time-major.
    p : numpy.ndarray, shape (np,)
        Parameters (the same at every sample).

    Returns
    -------
    numpy.ndarray, shape (N, ny)

    Example
    -------
    >>> import casadi as ca, numpy as np
    >>> x, u, p = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("p")
    >>> f = ca.Function("g", [x, u, p], [p * x + u])
    >>> outputs_over(f, np.array([[1.0], [2.0]]), np.zeros((2, 1)), np.array([3.0])).ravel()
    array([3., 6.])
    """
    n = int(X.shape[0])
    key = (id(fn), n)
    if key in _MAPS:
        _MAPS.move_to_end(key)
        mapped = _MAPS[key][1]
    else:
        mapped = fn.map(f"{fn.name()}_over", "serial", n, [2], [])
        _MAPS[key] = (fn, mapped)
        while len(_MAPS) > 16:
            _MAPS.popitem(last=False)
    out, _ = call_numeric(mapped, {0: X.T, 1: U.T, 2: p})
    return next(iter(out.values())).T


def _buffer_stats(buf):
    try:
        return dict(buf.stats())
    except RuntimeError:
        return {}


def compiled_or_none(fn: ca.Function, *, stacklevel: int = 2) -> ca.Function | None:
    """:func:`compiled` ``(fn)``, or None with a :class:`RuntimeWarning` when no C compiler
    is available (the fallback of ``simulate(..., compiled=True)``: the caller then uses
    CasADi's virtual machine). ``stacklevel`` is passed to :func:`warnings.warn`, counted
    from the caller of this function."""
    try:
        return compiled(fn)
    except CompilerUnavailableError as err:
        warnings.warn(f"compiled=True: {err}; using CasADi's virtual machine",
                      RuntimeWarning, stacklevel=stacklevel + 1)
        return None


def compiled(fn: ca.Function, *, jacobian: bool = True) -> ca.Function:
    """A compiled copy of the CasADi function ``fn`` (and of its Jacobian).

    Parameters
    ----------
    fn : casadi.Function
        A function without free variables (SX or MX that CasADi can generate as C).
    jacobian : bool, keyword-only
        Also compile ``fn``'s Jacobian (default True; needed for CasADi AD through the
        compiled function, e.g. CVODES's Newton matrix).

    Returns
    -------
    casadi.Function
        ``casadi.external(fn.name(), library)``: same name, inputs, outputs and
        sparsity, evaluated in compiled C; its Jacobian (``jac_<name>``) is compiled too.
        Results agree with ``fn`` to round-off (the compiler may reorder floating-point
        operations).

    Raises
    ------
    CompilerUnavailableError
        No C compiler is found or the compilation fails.
    """
    name = fn.name()
    lib = os.path.join(cache_dir(), f"{name}_{_key(fn, jacobian)}.so")
    if lib in _loaded:
        return _loaded[lib]
    if not os.path.exists(lib):
        cc = compiler()
        if cc is None:
            raise CompilerUnavailableError("no C compiler found ($CC, gcc, cc) to compile "
                                           f"{name!r}")
        os.makedirs(os.path.dirname(lib), exist_ok=True)
        tic = time.perf_counter()
        with tempfile.TemporaryDirectory(dir=os.path.dirname(lib)) as tmp:
            src = f"{name}.c"
            gen = ca.CodeGenerator(src, {"with_header": False})
            gen.add(fn)
            if jacobian:
                gen.add(fn.jacobian())
            gen.generate(tmp + os.sep)
            out = os.path.join(tmp, f"{name}.so")
            try:
                subprocess.run([cc, *FLAGS, os.path.join(tmp, src), "-o", out, "-lm"],
                               check=True, capture_output=True, text=True)
            except (OSError, subprocess.CalledProcessError) as err:
                msg = getattr(err, "stderr", "") or str(err)
                raise CompilerUnavailableError(f"compiling {name!r} with {cc} failed: "
                                               f"{msg[-2000:]}") from err
            os.replace(out, lib)          # atomic: concurrent users see all or nothing
        _log.info("compiled %s in %.1f s -> %s", name, time.perf_counter() - tic, lib)
    f = ca.external(name, lib)
    _loaded[lib] = f
    return f
