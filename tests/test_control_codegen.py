"""Generated C code (passenger_ocp.control.codegen): the passenger model's dynamics and
outputs and linear controllers (continuous and sampled) compiled with gcc through the
harness reproduce the Python values to 1e-12."""

import control
import numpy as np
import pytest

from passenger_ocp import PassengerModel
from passenger_ocp.compiled import CompilerUnavailableError, compiler
from passenger_ocp.control import codegen, control_plant, lqr, skyhook
from passenger_ocp.control.codegen import (
    compile_harness,
    controller_function,
    export_c,
    model_functions,
    run_harness,
)
from passenger_ocp.errors import InputShapeError, ParameterError, SolverError

needs_cc = pytest.mark.skipif(compiler() is None, reason="no C compiler")


@pytest.fixture(scope="module")
def seat_lqr():
    plant = control_plant(PassengerModel(actuators=("seat",)), disturbances=["heave_acc"],
                          controls=["seat_force"],
                          outputs=["seat_acc_z", "head_acc_z", "cushion_q"])
    wp = plant.weighted(["seat_acc_z"])
    return lqr(wp, performance={"seat_acc_z_w": 0.1, "cushion_q": 0.02}, control_weight=10.0)


def _close(c, r, tol=1e-12):
    r = np.asarray(r, dtype=float).ravel()
    assert c.shape == r.shape
    scale = max(np.max(np.abs(r)), 1e-300)
    # relative to each value, absolute (relative to the largest) for values near zero
    np.testing.assert_array_less(np.abs(c - r), tol * np.maximum(np.abs(r), scale * 1e-3)
                                 + 1e-300)


@needs_cc
def test_passenger_model_c_code_reproduces_python(tmp_path):
    m = PassengerModel(actuators=("seat",))
    ex = export_c(m, tmp_path / "c", name="seat_model", harness=True)
    assert ex.functions == ("seat_model_dynamics", "seat_model_outputs")
    assert ex.inputs["seat_model_dynamics"] == (("x", m.nx), ("u", m.nu), ("p", m.p.size))
    src = ex.source.read_text()
    assert "#include <math.h>" in src and "casadi.h" not in src     # dependency-free
    exe = compile_harness(ex, executable=tmp_path / "harness", flags=("-O2",))
    rng = np.random.default_rng(7)
    x0 = np.asarray(m.equilibrium(m.p).x).ravel()
    p = np.asarray(m.p).ravel()
    for trial in range(3):
        x = x0 + 1e-2 * rng.standard_normal(m.nx)
        u = rng.standard_normal(m.nu)
        u[m.input_index("seat_force")] = 2000.0 * (trial - 1)     # saturated at +-1000 N
        for fn, py in zip(ex.functions, (m.dynamics, m.outputs)):
            _close(run_harness(exe, fn, [x, u, p]), py(x, u, p).nonzeros())
    dyn, out = model_functions(m, name="pm", smooth=True)
    assert dyn.name() == "pm_dynamics" and out.name_out(0) == "y"
    np.testing.assert_array_equal(np.asarray(dyn(x0, u, p)),
                                  np.asarray(m.dynamics_smooth(x0, u, p)))


@needs_cc
@pytest.mark.parametrize("sampled", [False, True])
def test_controller_c_code_reproduces_python(sampled, seat_lqr, tmp_path):
    K = seat_lqr
    Ts = 0.01 if sampled else None
    ex = export_c(K, tmp_path, name="ctrl", sample_time=Ts)
    exe = compile_harness(ex)
    k = control.c2d(K.sys, Ts, method="zoh") if sampled else K.sys
    A, B, C, D = (np.asarray(M) for M in (k.A, k.B, k.C, k.D))
    rng = np.random.default_rng(3)
    for _ in range(3):
        xk = rng.standard_normal(A.shape[0])
        m = rng.standard_normal(B.shape[1])
        c = run_harness(exe, "ctrl", [xk, m])
        # independent reference: python-control's own matrices (and its c2d)
        _close(c[:xk.size], A @ xk + B @ m)
        _close(c[xk.size:], C @ xk + D @ m)
    f = controller_function(K, sample_time=Ts, name="k2")
    assert f.name_out(0) == ("xk_next" if sampled else "xk_dot")


def test_codegen_errors(seat_lqr, tmp_path, monkeypatch):
    with pytest.raises(ParameterError, match="C identifier"):
        export_c(seat_lqr, tmp_path, name="2bad")
    with pytest.raises(InputShapeError, match="CasADi dynamics and outputs"):
        export_c(object(), tmp_path)
    with pytest.raises(ParameterError, match="sample_time must be > 0"):
        controller_function(seat_lqr, sample_time=-1.0)
    with pytest.raises(ParameterError, match="sample_time applies to controllers only"):
        export_c(PassengerModel(), tmp_path, sample_time=0.01)
    dk = skyhook(seat_lqr.plant, seat=100.0)
    dk = type(dk)(control.c2d(dk.sys, 0.01), dk.measurements, dk.controls, "sky", {},
                  dk.plant)
    with pytest.raises(ParameterError, match="differs from the discrete"):
        controller_function(dk, sample_time=0.02)
    ex = export_c(dk, tmp_path, harness=False)
    with pytest.raises(ParameterError, match="no harness"):
        compile_harness(ex)
    ex = export_c(dk, tmp_path / "h")
    monkeypatch.setattr(codegen, "compiler", lambda: None)
    with pytest.raises(CompilerUnavailableError, match="no C compiler"):
        compile_harness(ex)


@needs_cc
def test_harness_reports_missing_inputs(seat_lqr, tmp_path):
    ex = export_c(seat_lqr, tmp_path, name="k")
    exe = compile_harness(ex)
    with pytest.raises(SolverError, match="needs"):
        run_harness(exe, "k", [[1.0]])
