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

import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
import time
import warnings

import casadi as ca

from .errors import PassengerOCPError

__all__ = ["compiled", "compiled_or_none", "cache_dir", "compiler", "CompilerUnavailableError"]

_log = logging.getLogger("passenger_ocp")

#: Compiler flags. ``-O1`` compiles the 83-state Jacobian about twice as fast as ``-O3``
#: and runs within 15 % of it; no ``-march=native`` so that a shared cache stays portable.
FLAGS = ("-O1", "-fPIC", "-shared")

_FORMAT = 1            # bump when the generated library's contents change
_loaded = {}           # library path -> casadi.Function (one load per process)


class CompilerUnavailableError(PassengerOCPError, RuntimeError):
    """No working C compiler to build a compiled function."""


def cache_dir():
    """The directory holding compiled libraries (created on demand)."""
    d = os.environ.get("PASSENGER_OCP_CACHE")
    if not d:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"),
                                                                 ".cache")
        d = os.path.join(base, "passenger_ocp")
    return d


def compiler():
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


def compiled_or_none(fn, *, stacklevel=2):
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


def compiled(fn, *, jacobian=True):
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
