"""An active seat from model.linearize() to a verified nonlinear closed loop (LQR, MPC, C).

Usage::

    python examples/control_active_seat.py [--output DIR] [--quick]

Steps, each checked against an independent computation:

1. the raw linearization of the passenger with a seat actuator and its zero eigenvalues
   (the minimal-realization pitfall), then the minimal, stable plant of the half-car +
   passenger with the seat force as control (``control_plant``);
2. an LQR on the ISO-weighted plant: its linear H2 norm against the passive seat;
3. the LQR on the exact nonlinear model over an ISO 8608 class A road at 20 m/s: the
   weighted seat acceleration a_w against the linear closed-loop prediction over the same
   road;
4. an MPC with a 400 N force and a 5.5 mm stroke limit over a 3 cm bump: both hold in the
   nonlinear closed loop (the unconstrained discrete LQR, run alike, exceeds both);
5. the LQR controller as dependency-free C (``export_c``), compiled with the harness when a
   C compiler is present and compared with python-control to 1e-12.

Writes ``summary.json`` (every number above), ``closed_loop.png`` (seat acceleration of the
passive, LQR and MPC runs; seat force and travel against the limits) and the C sources in
``c/`` into the output directory (default ``out/control_active_seat``). ``--quick`` runs
3 s of road instead of 10 s.
"""

import json

import _common as C
import matplotlib

matplotlib.use("Agg")
import control
import matplotlib.pyplot as plt
import numpy as np

import vehicle
from passenger_ocp import PassengerModel
from passenger_ocp.comfort.iso2631 import rms, weight_signal
from passenger_ocp.compiled import CompilerUnavailableError
from passenger_ocp.control import (
    closed_loop,
    compile_harness,
    control_plant,
    export_c,
    h2_norm,
    lqr,
    mpc,
    run_harness,
    simulate_closed_loop,
    skyhook,
)
from passenger_ocp.coupling import CoupledModel

SPEED = 20.0
PERF = {"passenger_seat_acc_z_w": 0.1, "passenger_cushion_q": 0.005}


def aw(t, a, after):
    fs = 1.0 / (t[1] - t[0])
    return float(rms(weight_signal(a, fs, "Wk")[t >= after]))


def main(argv=None):
    ap = C.parser(__doc__, "out/control_active_seat")
    args = ap.parse_args(argv)
    out = C.output_dir(args)
    T = 3.0 if args.quick else 10.0
    summary = {}

    # 1. the pitfall and the plant
    seat = PassengerModel(actuators=("seat",))
    raw = seat.linearize()
    lam = np.linalg.eigvals(np.asarray(raw.A))
    n0 = int(np.sum(np.abs(lam) < 1e-8 * np.max(np.abs(lam))))
    print(f"raw linearization: {raw.nstates} states, {n0} eigenvalues at 0 "
          f"(not minimal: Gramians, balanced truncation and LQR would fail on it)")
    car = CoupledModel(vehicle.HalfCar(), seat, coupling="two-way")
    plant = control_plant(car, disturbances=["road_z_f", "road_z_r"], controls=["seat_force"],
                          outputs=["passenger_seat_acc_z", "passenger_cushion_q"],
                          speed=SPEED)
    print(f"control_plant: {plant.nstates} states, removed {dict(plant.removed)}, slowest "
          f"pole {np.max(plant.poles().real):.3g} rad/s")
    summary["raw"] = {"states": raw.nstates, "zero_eigenvalues": n0}
    summary["plant"] = {"states": plant.nstates, "removed": dict(plant.removed)}

    # 2. LQR on the weighted plant
    wp = plant.weighted(["passenger_seat_acc_z"])
    K = lqr(wp, performance=PERF, control_weight=10.0)
    cl = closed_loop(wp, K)
    h2_p = h2_norm(wp.sys, ["passenger_seat_acc_z_w"], list(wp.disturbances))
    h2_a = h2_norm(cl, ["passenger_seat_acc_z_w"])
    print(f"LQR: H2 norm road -> weighted seat acceleration {h2_a:.4g} (passive {h2_p:.4g})")
    summary["lqr"] = {"h2_passive": h2_p, "h2_active": h2_a,
                      "slowest_pole": float(np.max(np.linalg.eigvals(
                          np.asarray(cl.A)).real))}

    # 3. the exact nonlinear closed loop against the linear prediction
    road = vehicle.iso8608("A", length=SPEED * T + 50.0, seed=3)
    runs = {}
    for name, ctrl in (("passive", skyhook(wp, seat=0.0)), ("lqr", K)):
        runs[name] = simulate_closed_loop(ctrl, road, t_end=T, dt=0.002)
    res = runs["lqr"].response
    L = car.car.params.a + car.car.params.b
    w = np.vstack([road.elevation(SPEED * res.t), road.elevation(SPEED * res.t - L)])
    x0 = -np.linalg.solve(np.asarray(cl.A), np.asarray(cl.B) @ w[:, 0])
    lin = control.forced_response(cl, res.t, w, X0=x0)
    a_lin = lin.outputs[list(cl.output_labels).index("passenger_seat_acc_z")]
    after = 1.0
    a_nl = aw(res.t, res["passenger_seat_acc_z"], after)
    a_li = aw(res.t, a_lin, after)
    a_pa = aw(res.t, runs["passive"].response["passenger_seat_acc_z"], after)
    print(f"class A road, {T:g} s: a_w nonlinear {a_nl:.4f} m/s^2, linear {a_li:.4f} "
          f"({100 * (a_nl / a_li - 1):+.2f} %), passive {a_pa:.4f}; largest seat force "
          f"{runs['lqr'].force['passenger_seat_force']:.0f} N")
    if abs(a_nl / a_li - 1) > 0.05:
        raise SystemExit("the nonlinear closed loop disagrees with the linear prediction")
    summary["road_class_A"] = {"t_end": T, "aw_nonlinear": a_nl, "aw_linear": a_li,
                               "aw_passive": a_pa, "relative_difference": a_nl / a_li - 1,
                               "max_seat_force": runs["lqr"].force["passenger_seat_force"]}

    # 4. MPC with force and stroke limits over a bump
    F, S = 400.0, 0.0055
    Km = mpc(wp, performance=PERF, control_weight=10.0, solver="daqp",
             force_limits={"seat_force": F}, stroke_limits={"seat_force": S})
    free = type(Km)(Km.sys, Km.measurements, Km.controls, "dlqr", {}, Km.plant)
    bump = vehicle.CosineBump(start=5.0, length=1.0, height=0.03)
    bruns = {k.name: simulate_closed_loop(k, bump, t_end=1.5, dt=0.005) for k in (free, Km)}
    m = bruns["mpc"]
    fm, tm = m.command["passenger_seat_force"], m.travel["passenger_seat_force"]
    ff, tf = bruns["dlqr"].command["passenger_seat_force"], \
        bruns["dlqr"].travel["passenger_seat_force"]
    print(f"bump: MPC seat force {fm:.1f} N (limit {F:g}), travel {1e3 * tm:.2f} mm (limit "
          f"{1e3 * S:g}); unconstrained {ff:.0f} N, {1e3 * tf:.2f} mm; QP "
          f"{1e3 * Km.step.timing['total_s'] / Km.step.timing['calls']:.1f} ms per step")
    if fm > F * (1 + 1e-9) or tm > S or ff <= F or tf <= S:
        raise SystemExit("the MPC violated its limits, or the limits were not needed")
    summary["mpc_bump"] = {"force_limit": F, "stroke_limit": S, "max_force": fm,
                           "max_travel": tm, "unconstrained_force": ff,
                           "unconstrained_travel": tf, "order": Km.report["order"],
                           "qp_ms": 1e3 * Km.step.timing["total_s"] / Km.step.timing["calls"]}

    # 5. generated C
    ex = export_c(K, out / "c", name="lqr_seat")
    C.wrote(ex.source, ex.header, ex.harness)
    try:
        exe = compile_harness(ex)
    except CompilerUnavailableError as err:
        print(f"C harness not built: {err}")
        summary["c"] = {"compiled": False}
    else:
        k = K.sys
        rng = np.random.default_rng(1)
        xk, mk = rng.standard_normal(k.nstates), rng.standard_normal(k.ninputs)
        got = run_harness(exe, "lqr_seat", [xk, mk])
        ref = np.concatenate([np.asarray(k.A) @ xk + np.asarray(k.B) @ mk,
                              np.asarray(k.C) @ xk + np.asarray(k.D) @ mk])
        err = float(np.max(np.abs(got - ref) / np.maximum(np.abs(ref), 1e-300)))
        print(f"C controller: largest relative difference to python-control {err:.1e}")
        if err > 1e-12:
            raise SystemExit("the generated C differs from python-control")
        summary["c"] = {"compiled": True, "max_relative_error": err}

    path = out / "summary.json"
    path.write_text(json.dumps(summary, indent=2))
    C.wrote(path)

    fig, ax = plt.subplots(3, 1, figsize=(8, 9))
    for name, r in runs.items():
        ax[0].plot(r.response.t, r.response["passenger_seat_acc_z"], label=name)
    ax[0].plot(res.t, a_lin, "k:", label="LQR, linear prediction")
    ax[0].set_ylabel("seat acceleration (m/s$^2$)")
    ax[0].set_xlabel("time t (s), class A road at 20 m/s")
    ax[0].legend(loc="upper right")
    for name, r in bruns.items():
        ax[1].plot(r.response.t, r.response["passenger_seat_force"], label=name)
        q0 = r.response["passenger_cushion_q"][0]
        ax[2].plot(r.response.t, 1e3 * (r.response["passenger_cushion_q"] - q0), label=name)
    for sgn in (-1, 1):
        ax[1].axhline(sgn * F, color="k", ls="--", lw=0.8)
        ax[2].axhline(sgn * 1e3 * S, color="k", ls="--", lw=0.8)
    ax[1].set_ylabel("seat force command (N)")
    ax[1].legend(loc="upper right")
    ax[2].set_ylabel("seat travel (mm)")
    ax[2].set_xlabel("time t (s), 3 cm bump at 20 m/s")
    ax[2].legend(loc="upper right")
    fig.tight_layout()
    C.save_figure(fig, out / "closed_loop.png")


if __name__ == "__main__":
    main()
