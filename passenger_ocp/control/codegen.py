"""Dependency-free C code of controllers and models (CasADi code generation).

* :func:`controller_function` -- a linear :class:`~passenger_ocp.control.Controller` as a
  CasADi function: continuous ``(xk, m) -> (xk_dot, u)`` or, sampled (zero-order hold, or
  a controller that already is discrete), ``(xk, m) -> (xk_next, u)``;
* :func:`model_functions` -- ``dynamics`` and ``outputs`` ``(x, u, p)`` of a
  :class:`~passenger_ocp.PassengerModel` (or a ``vehicle.HalfCar`` /
  :class:`~passenger_ocp.coupling.CoupledModel`) renamed ``<name>_dynamics`` and
  ``<name>_outputs``;
* :func:`export_c` -- the C source ``<name>.c`` and header ``<name>.h`` of either
  (CasADi's code generator: plain C99 that needs only ``math.h``), plus a small test
  harness ``<name>_main.c`` that reads the inputs of one function from standard input and
  prints its outputs with ``%.17g`` (a lossless round trip of IEEE doubles);
* :func:`compile_harness` / :func:`run_harness` -- build the harness with the system C
  compiler and call it from Python.

The C interface of each generated function ``f`` is CasADi's: ``f(arg, res, iw, w, mem)``
with ``f_work``, ``f_n_in``, ``f_sparsity_in`` ... (see the header). Inputs and outputs
are the nonzeros of each argument in CasADi's column-major order (dense vectors: all
entries; the model's ``xdot`` and ``y`` may be sparse: structural zeros are not stored).

Harness protocol: ``<exe> <function>``; standard input holds the nonzeros of every input
of that function, in order, separated by white space; standard output has one value per
line, the nonzeros of every output in order.

Example
-------
>>> from passenger_ocp import PassengerModel
>>> ex = export_c(PassengerModel(), "/tmp/passenger_c", name="passenger")  # doctest: +SKIP
>>> exe = compile_harness(ex)                                              # doctest: +SKIP
>>> xdot, = run_harness(exe, "passenger_dynamics", [x, u, p])              # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
import os
import re
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ridecore.model import finite_number

from ..compiled import CompilerUnavailableError, compiler
from ..errors import InputShapeError, ParameterError, SolverError

if TYPE_CHECKING:
    import vehicle
    from numpy.typing import ArrayLike

    from ..coupling import CoupledModel
    from ..model import PassengerModel
    from .controller import Controller

__all__ = [
    "CExport",
    "compile_harness",
    "controller_function",
    "export_c",
    "model_functions",
    "run_harness",
]

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _check_name(name):
    if not isinstance(name, str) or not _NAME.match(name):
        raise ParameterError(f"name must be a C identifier (letters, digits, '_', not "
                             f"starting with a digit), got {name!r}")
    return name


def _controller_matrices(k):
    return (np.asarray(M, dtype=float).reshape(sh) for M, sh in (
        (k.A, (k.nstates, k.nstates)), (k.B, (k.nstates, k.ninputs)),
        (k.C, (k.noutputs, k.nstates)), (k.D, (k.noutputs, k.ninputs))))


def controller_function(controller: Controller, *, sample_time: float | None = None,
                        name: str | None = None) -> ca.Function:
    """A linear controller as a CasADi function.

    Parameters
    ----------
    controller : Controller
        A controller whose law is its linear system ``controller.sys`` (not a receding
        horizon one).
    sample_time : float, optional, keyword-only
        Sample time (s). Given for a continuous controller: its zero-order-hold
        discretization; for a discrete controller it must equal ``controller.sys.dt``.
    name : str, optional, keyword-only
        Function name (a C identifier), default ``controller.name``.

    Returns
    -------
    casadi.Function
        Continuous: ``(xk[n], m[nm]) -> (xk_dot[n], u[nu])``; discrete:
        ``(xk[n], m[nm]) -> (xk_next[n], u[nu])``, with ``m`` the measurements and ``u``
        the controls in the controller's order.

    Raises
    ------
    ParameterError
        A receding-horizon controller, a bad sample time or name.
    """
    import control

    if getattr(controller, "step", None) is not None:
        raise ParameterError(f"controller {controller.name!r} solves an optimization problem "
                             f"at each sample: it has no linear state-space law to generate")
    name = _check_name(controller.name if name is None else name)
    k = controller.sys
    dt = k.dt if k.dt not in (None, 0, True) else None
    if k.dt is True:
        raise ParameterError("the controller is discrete with an unspecified sample time "
                             "(dt=True): give it one")
    if sample_time is not None:
        Ts = finite_number("sample_time", sample_time, positive=True)
        if dt is None:
            k = control.c2d(k, Ts, method="zoh")
            dt = Ts
        elif abs(Ts - dt) > 1e-12 * dt:
            raise ParameterError(f"sample_time {Ts:g} s differs from the discrete "
                                 f"controller's {dt:g} s")
    A, B, C, D = _controller_matrices(k)
    xk = ca.SX.sym("xk", A.shape[0])
    m = ca.SX.sym("m", B.shape[1] if B.size else D.shape[1])
    nxt = ca.mtimes(ca.DM(A), xk) + ca.mtimes(ca.DM(B), m) if A.size else ca.SX(0, 1)
    u = ca.mtimes(ca.DM(C), xk) + ca.mtimes(ca.DM(D), m) if C.size else \
        ca.mtimes(ca.DM(D), m)
    return ca.Function(name, [xk, m], [nxt, u], ["xk", "m"],
                       ["xk_next" if dt else "xk_dot", "u"])


def model_functions(model: PassengerModel | vehicle.HalfCar | CoupledModel, *,
                    name: str | None = None, smooth: bool = False
                    ) -> tuple[ca.Function, ca.Function]:
    """``dynamics`` and ``outputs`` of a model as CasADi functions named for export.

    Parameters
    ----------
    model : PassengerModel, vehicle.HalfCar or CoupledModel
    name : str, optional, keyword-only
        Prefix (a C identifier), default the model's name (``passenger`` ...).
    smooth : bool, keyword-only
        The smooth form (``dynamics_smooth``) instead of the exact one.

    Returns
    -------
    tuple of casadi.Function
        ``<name>_dynamics: (x, u, p) -> (xdot)`` and ``<name>_outputs: (x, u, p) -> (y)``.

    Raises
    ------
    InputShapeError
        Not a model with ``dynamics`` and ``outputs`` functions.
    """
    f = getattr(model, "dynamics_smooth" if smooth else "dynamics", None)
    g = getattr(model, "outputs", None)
    if not isinstance(f, ca.Function) or not isinstance(g, ca.Function):
        raise InputShapeError(f"model must have CasADi dynamics and outputs functions (a "
                              f"PassengerModel, vehicle.HalfCar or CoupledModel), got "
                              f"{type(model).__name__}")
    base = _check_name(name if name is not None else re.sub(r"\W", "_", f.name()))
    out = []
    for fn, suffix, oname in ((f, "dynamics", "xdot"), (g, "outputs", "y")):
        args = [ca.SX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
        out.append(ca.Function(f"{base}_{suffix}", args, [fn(*args)],
                               [fn.name_in(i) for i in range(fn.n_in())], [oname]))
    return tuple(out)


@dataclasses.dataclass(frozen=True)
class CExport:
    """Files written by :func:`export_c`.

    Attributes
    ----------
    directory : pathlib.Path
    source, header : pathlib.Path
        ``<name>.c`` and ``<name>.h`` (CasADi's generated code).
    harness : pathlib.Path or None
        ``<name>_main.c``.
    functions : tuple of str
        The generated functions' names.
    inputs, outputs : dict
        ``{function: ((argument, nonzeros), ...)}``.
    """

    directory: Path
    source: Path
    header: Path
    harness: object
    functions: tuple
    inputs: dict
    outputs: dict


def _functions_of(obj, name, sample_time):
    from .controller import Controller

    if isinstance(obj, Controller):
        return [controller_function(obj, sample_time=sample_time, name=name)]
    if sample_time is not None:
        raise ParameterError("sample_time applies to controllers only")
    if isinstance(obj, ca.Function):
        return [obj]
    if isinstance(obj, (list, tuple)) and obj and all(isinstance(f, ca.Function)
                                                       for f in obj):
        return list(obj)
    return list(model_functions(obj, name=name))


def export_c(obj: Controller | PassengerModel | vehicle.HalfCar | CoupledModel | ca.Function
             | Sequence[ca.Function], directory: str | os.PathLike[str], *,
             name: str | None = None, sample_time: float | None = None,
             harness: bool = True) -> CExport:
    """Generate dependency-free C code of a controller, a model or CasADi functions.

    Parameters
    ----------
    obj : Controller, PassengerModel, vehicle.HalfCar, CoupledModel, casadi.Function or
        a sequence of casadi.Function
        A controller gives :func:`controller_function`, a model the two functions of
        :func:`model_functions`.
    directory : str or path
        Output directory (created).
    name : str, optional, keyword-only
        File stem and (controllers, models) function name or prefix; default the
        controller's or model's name, or the first function's.
    sample_time : float, optional, keyword-only
        Controllers: export the sampled law (see :func:`controller_function`).
    harness : bool, keyword-only
        Also write ``<name>_main.c`` (default True).

    Returns
    -------
    CExport

    Raises
    ------
    ParameterError
        A bad name or sample time, a receding-horizon controller, functions with free
        variables (CasADi cannot generate them).
    InputShapeError
        An object that is none of the above.
    """
    fns = _functions_of(obj, name, sample_time)
    stem = _check_name(name if name is not None else fns[0].name())
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    gen = ca.CodeGenerator(f"{stem}.c", {"with_header": True, "with_export": False})
    for fn in fns:
        if fn.has_free():
            raise ParameterError(f"function {fn.name()!r} has free variables "
                                 f"{fn.get_free()}: it cannot be generated")
        gen.add(fn)
    gen.generate(str(d) + os.sep)
    ins = {f.name(): tuple((f.name_in(i), f.nnz_in(i)) for i in range(f.n_in())) for f in fns}
    outs = {f.name(): tuple((f.name_out(i), f.nnz_out(i)) for i in range(f.n_out()))
            for f in fns}
    main = None
    if harness:
        main = d / f"{stem}_main.c"
        main.write_text(_harness_source(stem, [f.name() for f in fns]))
    return CExport(d, d / f"{stem}.c", d / f"{stem}.h", main, tuple(f.name() for f in fns),
                   ins, outs)


def _harness_source(stem, names):
    calls = "\n".join(
        f'    if (strcmp(argv[1], "{n}") == 0) return run(argv[1], {n}, {n}_work, {n}_n_in, '
        f'{n}_n_out, {n}_sparsity_in, {n}_sparsity_out);' for n in names)
    return f"""/* Test harness of {stem}.c: {stem}_main <function> < inputs
   reads the nonzeros of every input of <function> from stdin (white space separated) and
   prints the nonzeros of every output, one per line, with %.17g. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "{stem}.h"

typedef int (*eval_t)(const casadi_real**, casadi_real**, casadi_int*, casadi_real*, int);
typedef int (*work_t)(casadi_int*, casadi_int*, casadi_int*, casadi_int*);
typedef casadi_int (*count_t)(void);
typedef const casadi_int* (*sp_t)(casadi_int);

/* CasADi's compact sparsity: {{nrow, ncol, 1}} is dense, else {{nrow, ncol, colind, row}} */
static casadi_int nnz(const casadi_int* sp) {{
    casadi_int ncol = sp[1];
    if (sp[2] == 1) return sp[0] * ncol;
    return sp[2 + ncol];
}}

static int run(const char* name, eval_t f, work_t work, count_t n_in, count_t n_out,
               sp_t sp_in, sp_t sp_out) {{
    casadi_int sz_arg, sz_res, sz_iw, sz_w, i, j, n;
    const casadi_real** arg;
    casadi_real** res;
    casadi_int* iw;
    casadi_real* w;
    if (work(&sz_arg, &sz_res, &sz_iw, &sz_w)) return 2;
    arg = (const casadi_real**) calloc(sz_arg > 0 ? sz_arg : 1, sizeof(casadi_real*));
    res = (casadi_real**) calloc(sz_res > 0 ? sz_res : 1, sizeof(casadi_real*));
    iw = (casadi_int*) calloc(sz_iw > 0 ? sz_iw : 1, sizeof(casadi_int));
    w = (casadi_real*) calloc(sz_w > 0 ? sz_w : 1, sizeof(casadi_real));
    for (i = 0; i < n_in(); ++i) {{
        casadi_real* v;
        n = nnz(sp_in(i));
        v = (casadi_real*) calloc(n > 0 ? n : 1, sizeof(casadi_real));
        for (j = 0; j < n; ++j) {{
            if (scanf("%lf", &v[j]) != 1) {{
                fprintf(stderr, "%s: input %ld needs %ld values\\n", name, (long) i, (long) n);
                return 3;
            }}
        }}
        arg[i] = v;
    }}
    for (i = 0; i < n_out(); ++i) {{
        n = nnz(sp_out(i));
        res[i] = (casadi_real*) calloc(n > 0 ? n : 1, sizeof(casadi_real));
    }}
    if (f(arg, res, iw, w, 0)) {{
        fprintf(stderr, "%s: evaluation failed\\n", name);
        return 4;
    }}
    for (i = 0; i < n_out(); ++i) {{
        n = nnz(sp_out(i));
        for (j = 0; j < n; ++j) printf("%.17g\\n", res[i][j]);
    }}
    return 0;
}}

int main(int argc, char** argv) {{
    if (argc != 2) {{
        fprintf(stderr, "usage: %s FUNCTION < inputs\\n", argv[0]);
        return 1;
    }}
{calls}
    fprintf(stderr, "unknown function %s\\n", argv[1]);
    return 1;
}}
"""


def compile_harness(export: CExport, *, executable: str | os.PathLike[str] | None = None,
                    flags: Sequence[str] = ("-O2",)) -> Path:
    """Compile an export's harness with the system C compiler (``$CC``, ``gcc``, ``cc``).

    Parameters
    ----------
    export : CExport
        With a harness (``export_c(..., harness=True)``).
    executable : str or path, optional, keyword-only
        Output path, default ``<directory>/<name>_main``.
    flags : sequence of str, keyword-only
        Compiler flags (``-std=c99 -lm`` are always added).

    Returns
    -------
    pathlib.Path
        The executable.

    Raises
    ------
    CompilerUnavailableError
        No C compiler found, or the compilation failed (its messages attached).
    ParameterError
        An export without a harness.
    """
    if export.harness is None:
        raise ParameterError("the export has no harness: export_c(..., harness=True)")
    cc = compiler()
    if cc is None:
        raise CompilerUnavailableError("no C compiler found ($CC, gcc, cc) to build the "
                                       "harness")
    exe = Path(executable) if executable is not None else \
        export.directory / export.harness.stem
    cmd = [cc, "-std=c99", *flags, str(export.harness), str(export.source),
           "-I", str(export.directory), "-o", str(exe), "-lm"]
    try:
        subprocess.run(cmd, check=True, capture_output=True, text=True)
    except (OSError, subprocess.CalledProcessError) as err:
        msg = getattr(err, "stderr", "") or str(err)
        raise CompilerUnavailableError(f"compiling the harness with {cc} failed: "
                                       f"{msg[-2000:]}") from err
    return exe


def run_harness(executable: str | os.PathLike[str], function: str,
                inputs: Sequence[ArrayLike]) -> np.ndarray:
    """Evaluate one generated function through a compiled harness.

    Parameters
    ----------
    executable : str or path
        From :func:`compile_harness`.
    function : str
        One of :attr:`CExport.functions`.
    inputs : sequence of array_like
        The nonzeros of each input (dense vectors: their entries).

    Returns
    -------
    numpy.ndarray
        The nonzeros of all outputs, in order (:attr:`CExport.outputs` gives the split).

    Raises
    ------
    SolverError
        The harness failed (its message attached).
    """
    text = "\n".join(f"{v:.17g}" for a in inputs for v in np.asarray(a, dtype=float).ravel())
    r = subprocess.run([str(executable), function], input=text + "\n", capture_output=True,
                       text=True, check=False)
    if r.returncode != 0:
        raise SolverError(f"the harness {executable} failed for {function!r} (exit "
                          f"{r.returncode}): {r.stderr.strip()}", status=str(r.returncode))
    return np.array([float(v) for v in r.stdout.split()])
