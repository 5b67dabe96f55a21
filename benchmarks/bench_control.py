"""Benchmark of the controllers in the loop and of the MPC step.

Run:  nice -n 10 python benchmarks/bench_control.py [--seconds 60] [--mpc-seconds 4]
      [--output benchmarks/results/bench_control.txt]

Measured in one run, on the two-way half-car + passenger with front, rear and seat
actuators, ISO 8608 class C road at 20 m/s (seed 1):

* baseline: the passive coupled model's own ``simulate`` (one CVODES run), and the same
  loop machinery with a zero controller;
* LQR (``rho = 100``) in the loop, in CasADi's virtual machine and with generated C code
  (``simulate_closed_loop(..., compiled=True)``: the closed-loop right-hand side and its
  Jacobian compiled; the compile time is printed separately, it is paid once per machine);
  real-time factor = simulated seconds / integration wall time;
* MPC (2 s horizon at 20 ms, 100 stages; force and stroke limits): the sampled closed loop
  (daqp on the condensed QP, full and with 10 move blocks) with its real-time factor and
  the time per MPC step, split into the QP solver's own time (CasADi's ``t_wall_solver``)
  and the rest of the call (argument conversion, CasADi function call); then every conic
  plugin solving the same QPs (the first 60 states recorded in the full run), and daqp and
  hpipm over shorter horizons (the scaling in ``N``).

The machine load (``os.getloadavg``) before and after is printed: the machine is shared,
run it niced and once, and compare ratios measured in the same run.
"""

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import control

import vehicle
from passenger_ocp import PassengerModel
from passenger_ocp.comfort.iso2631 import rms, weight_signal
from passenger_ocp.control import (
    Controller,
    control_plant,
    lqr,
    mpc,
    simulate_closed_loop,
)
from passenger_ocp.coupling import CoupledModel

OUTS = ["passenger_seat_acc_z", "body_acc_z", "body_acc_pitch", "wheel_acc_f", "wheel_acc_r",
        "susp_travel_f", "susp_travel_r", "passenger_cushion_q", "tyre_load_dyn_f",
        "tyre_load_dyn_r"]
PERF = {"passenger_seat_acc_z_w": 0.2, "susp_travel_f": 0.02, "susp_travel_r": 0.02,
        "passenger_cushion_q": 0.005, "tyre_load_dyn_f": 500.0, "tyre_load_dyn_r": 500.0}
LIMITS = {"front_force": 1500.0, "rear_force": 1500.0, "seat_force": 400.0}
BLOCKS = [1, 1, 1, 1, 2, 2, 4, 8, 16, 64]        # stages per block of constant input


def load():
    return "load average %.2f, %.2f, %.2f (2 cores)" % os.getloadavg()


def aw(res, after=2.0):
    fs = 1.0 / (res.t[1] - res.t[0])
    after = min(after, 0.5 * res.t[-1])
    return rms(weight_signal(res["passenger_seat_acc_z"], fs, "Wk")[res.t >= after])


def _steps(res):
    st = getattr(res, "stats", None) or {}
    return st.get("nsteps", "?")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated time (s)")
    ap.add_argument("--mpc-seconds", type=float, default=4.0,
                    help="simulated time of the MPC closed loop (s)")
    ap.add_argument("--output", default=str(ROOT / "benchmarks" / "results" /
                                            "bench_control.txt"))
    args = ap.parse_args(argv)
    lines = []

    def out(s=""):
        print(s, flush=True)
        lines.append(s)

    import casadi as ca

    out(f"# bench_control  {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}  casadi "
        f"{ca.__version__}  python-control {control.__version__}")
    out(f"# {load()} before")
    v, T = 20.0, float(args.seconds)
    road = vehicle.iso8608("C", length=v * T + 60.0, seed=1)
    car = vehicle.HalfCar(actuators=("front", "rear"))
    coupled = CoupledModel(car, PassengerModel(actuators=("seat",)), coupling="two-way")
    plant = control_plant(coupled, disturbances=["road_z_f", "road_z_r"],
                          controls=["front_force", "rear_force", "seat_force"], outputs=OUTS,
                          speed=v)
    wp = plant.weighted(["passenger_seat_acc_z"])
    K = lqr(wp, performance=PERF, control_weight=100.0)
    zero = Controller(control.ss([], [], [], np.zeros((3, 1)), inputs=["z_0"],
                                 outputs=list(plant.controls)), ("z_0",), plant.controls,
                      "zero", {}, plant)

    out(f"\n## {T:g} s of class C road at {v:g} m/s (dt = 5 ms output grid)")
    out(f"{'run':44s} {'wall (s)':>9s} {'RTF':>7s} {'vs passive':>10s} {'a_w (m/s^2)':>12s} "
        f"{'CVODES steps':>12s}")
    road_model = CoupledModel(vehicle.HalfCar(car.params, road=road,
                                              actuators=car.actuators.limits),
                              coupled.passenger, coupling="two-way")
    tic = time.perf_counter()
    res = road_model.simulate(speed=v, t_end=T, dt=0.005)
    wall_p = getattr(res, "wall_time", None) or (time.perf_counter() - tic)
    rows = [("passive, CoupledModel.simulate", wall_p, aw(res), _steps(res))]
    run = simulate_closed_loop(zero, road, t_end=T, dt=0.005)
    rows.append(("passive, simulate_closed_loop (zero gain)", run.response.wall_time,
                 aw(run.response), _steps(run.response)))
    run = simulate_closed_loop(K, road, t_end=T, dt=0.005)
    rows.append(("LQR, CasADi virtual machine", run.response.wall_time, aw(run.response),
                 _steps(run.response)))
    tic = time.perf_counter()
    run_c = simulate_closed_loop(K, road, t_end=T, dt=0.005, compiled=True)
    first = time.perf_counter() - tic
    rows.append(("LQR, generated C (compiled=True)", run_c.response.wall_time,
                 aw(run_c.response), _steps(run_c.response)))
    for name, wall, a, nst in rows:
        out(f"{name:44s} {wall:9.2f} {T / wall:7.2f} {wall / wall_p:10.2f} {a:12.4f} "
            f"{nst:>12}")
    out(f"compiled run total {first:.1f} s (compile of the right-hand side + Jacobian, "
        f"cached on disk, plus the run); VM / compiled integration "
        f"{rows[2][1] / rows[3][1]:.2f}x; a_w VM vs compiled differ by "
        f"{abs(rows[2][2] / rows[3][2] - 1):.1e}")

    out(f"\n## MPC: 2 s horizon, Ts = 20 ms (100 stages), limits {LIMITS} N, default "
        f"strokes (seat 20 mm, suspensions 80 mm)")
    Tm = float(args.mpc_seconds)
    states = []
    Km = mpc(wp, performance=PERF, control_weight=100.0, solver="daqp",
             force_limits=LIMITS)
    law = Km.step
    out(f"reduced order {Km.report['order']} of {Km.report['full_order']} "
        f"(bound {Km.report['error_bound']:.3g}, hsv_1 {Km.report['hsv'][0]:.3g})")
    orig = law.solve

    def recording(xr):
        states.append(np.array(xr))
        return orig(xr)

    law.solve = recording
    runs = [("daqp, condensed, 100 stages", Km)]
    Kb = mpc(wp, performance=PERF, control_weight=100.0, solver="daqp",
             force_limits=LIMITS, move_blocks=BLOCKS)
    runs.append((f"daqp, condensed, {len(BLOCKS)} move blocks", Kb))
    for name, k in runs:
        run_m = simulate_closed_loop(k, road, t_end=Tm, dt=0.005)
        st = run_m.response.stats
        n = st["samples"]
        tm = k.step.timing
        out(f"MPC closed loop {Tm:g} s, {name}: wall {run_m.response.wall_time:.2f} s, RTF "
            f"{Tm / run_m.response.wall_time:.3f}; per step {st['controller_s'] / n * 1e3:.2f}"
            f" ms (QP call {tm['total_s'] / tm['calls'] * 1e3:.2f} ms, solver "
            f"{tm['solver_s'] / tm['calls'] * 1e3:.2f} ms); largest commands "
            + ", ".join(f"{c.split('_', 1)[1]} {f:.0f} N" for c, f in run_m.command.items())
            + f"; a_w {aw(run_m.response, after=min(1.0, Tm / 2)):.4f}")
        if k is Km:
            law.solve = orig
    out(f"\n{'solver (formulation)':26s} {'call ms':>8s} {'median':>8s} {'solver ms':>9s} "
        f"{'overhead ms':>11s} {'max |du0| vs daqp (N)':>23s}")
    ref = None
    for solver, form, blocks in (("daqp", "condensed", None), ("hpipm", "sparse", None),
                                 ("qpoases", "condensed", None),
                                 ("proxqp", "condensed", None), ("osqp", "condensed", None),
                                 ("daqp", "condensed", BLOCKS),
                                 ("qpoases", "condensed", BLOCKS)):
        label = f"{solver} ({form}{', blocked' if blocks else ''})"
        if not ca.has_conic(solver):
            out(f"{solver:26s} not available")
            continue
        try:
            k2 = mpc(wp, performance=PERF, control_weight=100.0, solver=solver,
                     formulation=form, force_limits=LIMITS, move_blocks=blocks)
        except Exception as err:          # report and continue: a benchmark table
            out(f"{label:26s} failed to build: {err}")
            continue
        times, us, fails = [], [], 0
        budget = time.perf_counter() + 15.0           # seconds per solver
        for xr in states[:60]:
            if time.perf_counter() > budget:
                break
            tic = time.perf_counter()
            try:
                u, _ = k2.step.solve(xr)
            except Exception:             # counted and reported
                fails += 1
                u = np.full((1, 3), np.nan)
            times.append(time.perf_counter() - tic)
            us.append(u[0])
        us = np.array(us)
        if ref is None:
            ref = us
        tm = k2.step.timing
        call = tm["total_s"] / tm["calls"] * 1e3
        sol = tm["solver_s"] / tm["calls"] * 1e3
        out(f"{label:26s} {call:8.2f} "
            f"{statistics.median(times) * 1e3:8.2f} {sol:9.2f} {call - sol:11.2f} "
            f"{np.nanmax(np.abs(us - ref[:len(us)])) if fails < len(us) else np.nan:23.3g}"
            + (f"  ({fails} of {len(us)} QPs failed)" if fails else "")
            + (f"  (15 s budget: {len(us)} QPs)" if len(us) < min(60, len(states)) else ""))
    out("\ndaqp (condensed) and hpipm (sparse) against the horizon (same states, "
        "Ts = 20 ms):")
    for solver, hz in (("daqp", 0.5), ("daqp", 1.0), ("daqp", 2.0), ("hpipm", 0.5),
                       ("hpipm", 1.0), ("hpipm", 2.0)):
        k3 = mpc(wp, performance=PERF, control_weight=100.0, solver=solver,
                 force_limits=LIMITS, horizon=hz)
        fails = 0
        for xr in states[:50]:
            try:
                k3.step.solve(xr)
            except Exception:             # counted and reported
                fails += 1
        tm = k3.step.timing
        out(f"  {solver:6s} N = {k3.step.horizon:4d}: call {tm['total_s'] / tm['calls'] * 1e3:7.2f} ms, "
            f"solver {tm['solver_s'] / tm['calls'] * 1e3:7.2f} ms"
            + (f", {fails} of 50 QPs failed" if fails else ""))
    out(f"\n# {load()} after")
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text("\n".join(lines) + "\n")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
