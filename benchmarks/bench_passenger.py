"""Benchmark of the passenger model (issue #2, section "Performance").

Prints, measured in this run:

* the cost of one ``dynamics`` evaluation and of its Jacobian: a call from Python, inside
  CasADi's virtual machine (SX) and as compiled C (``passenger_ocp.compiled``);
* the wall time of a 10 s simulation under a realistic input (the seat-base velocities of
  the half-car at 20 m/s on an ISO 8608 class C road) with ``simulate`` as it is by
  default and with ``compiled=True``, with the CVODES counters and where the time goes;
* the ratio against ``scipy.integrate.solve_ivp`` (BDF, the same rtol/atol) calling the
  same CasADi dynamics from Python with the same input (the same CasADi B-spline of the
  samples): with its CasADi Jacobian, without (finite differences, solve_ivp's default),
  and with the compiled dynamics and Jacobian (the fastest baseline), each after
  checking that both runs end in the same state (1e-6).

Wall times on a shared machine are noisy: the CPU (process) times of the same runs are
printed too, and ``uptime`` before and after.

Run: ``python benchmarks/bench_passenger.py [--forms exact,smooth] [--no-fd]``; results of
the last run are kept in ``benchmarks/results/bench_passenger.txt``.
"""

import argparse
import datetime
import subprocess
import time

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from passenger_ocp import PassengerModel

RTOL, ATOL = 1e-8, 1e-10


def realistic_input(t):
    """Seat-base velocities of a mid-size car (the ``vehicle`` half-car, default data)
    driving at 20 m/s over an ISO 8608 class C road (seed 1), in the passenger's
    conventions. The constant cruise velocity (-20 m/s) is part of the input."""
    import vehicle

    road = vehicle.roads.iso8608("C", length=400.0, seed=1)
    res = vehicle.simulate(road, speed=20.0, t=t)
    return np.column_stack([res["seat_vel_z"], -res["seat_vel_x"], -res["pitch_rate"]])


def uptime():
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "(uptime unavailable)"


def timed(fn, repeat=1):
    """Wall time, CPU time and result of the fastest (wall) of ``repeat`` calls."""
    best = None
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        run = (time.perf_counter() - w0, time.process_time() - c0, out)
        if best is None or run[0] < best[0]:
            best = run
    return best


def chain_cost(F, x0, nu, p, n, jac=False):
    """Per-call cost (s, CPU) of ``F`` inside compiled code: ``n`` chained calls in one
    CasADi function (a map over numpy arrays would mostly measure input conversion)."""
    xm = ca.MX.sym("x", x0.size)
    y = xm
    for _ in range(n):
        r = F(y, ca.DM.zeros(nu), ca.DM(p))
        y = xm + 1e-9 * (ca.sum2(r) if jac else r)
    c = ca.Function("chain", [xm], [y])
    if F.is_a("SXFunction"):
        c = c.expand()
    c(x0)
    _, cpu, _ = timed(lambda: c(x0), 5)
    return cpu / n


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--forms", default="exact,smooth")
    ap.add_argument("--no-fd", action="store_true", help="skip the finite-difference baseline")
    args = ap.parse_args(argv)
    print(f"# bench_passenger  {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC")
    print(f"# casadi {ca.__version__}; uptime before: {uptime()}")
    m = PassengerModel()
    eq = m.equilibrium()
    u0 = np.zeros(3)
    xs, us, ps = m._sym

    # ---- evaluation cost ---------------------------------------------------------------
    n = 20000
    tic = time.perf_counter()
    for _ in range(n):
        m.dynamics(eq.x, u0, m.p)
    t_py = (time.perf_counter() - tic) / n
    jsx = ca.Function("jac_sx", [xs, us, ps], [ca.jacobian(m.dynamics(xs, us, ps), xs)])
    tic = time.perf_counter()
    fc = m._compiled_dynamics(False)
    t_first = time.perf_counter() - tic
    xm, um, pm = ca.MX.sym("x", m.nx), ca.MX.sym("u", 3), ca.MX.sym("p", m.np)
    jc = ca.Function("jac_c", [xm, um, pm], [ca.jacobian(fc(xm, um, pm), xm)])
    print(f"dynamics evaluation: {t_py * 1e6:7.2f} us per call from Python; inside compiled "
          f"code {chain_cost(m.dynamics, eq.x, 3, m.p, 200) * 1e6:6.3f} us (CasADi SX "
          f"virtual machine), {chain_cost(fc, eq.x, 3, m.p, 200) * 1e6:6.3f} us (C, "
          f"passenger_ocp.compiled; library ready in {t_first:.1f} s)")
    print(f"dynamics Jacobian (83x83, {jsx.sparsity_out(0).nnz()} nonzeros): "
          f"{chain_cost(jsx, eq.x, 3, m.p, 50, jac=True) * 1e6:6.2f} us (SX virtual machine), "
          f"{chain_cost(jc, eq.x, 3, m.p, 50, jac=True) * 1e6:6.2f} us (C)")

    # ---- 10 s simulation ---------------------------------------------------------------
    t = np.linspace(0.0, 10.0, 2001)
    u = realistic_input(t)
    spl = ca.interpolant("u_of_t", "bspline", [t], u.ravel())
    for form in args.forms.split(","):
        smooth = form == "smooth"
        label = f"[{form:6s}]"
        runs = {}
        for compiled in (False, True):
            m.simulate(t, u, rtol=RTOL, atol=ATOL, smooth=smooth, compiled=compiled)  # warm-up
            w, c, res = timed(lambda: m.simulate(t, u, rtol=RTOL, atol=ATOL, smooth=smooth,
                                                 compiled=compiled), 3)
            st = res.stats
            name = "compiled=True " if compiled else "default       "
            runs[name.strip()] = (w, c, res)
            other = res.wall_time - st["t_wall_daeF"] - st["t_wall_jacF"]
            print(f"{label} 10 s simulation, {name}: wall {w:6.3f} s, CPU {c:6.3f} s "
                  f"({10.0 / w:5.1f}x real time); CVODES: {st['nsteps']} steps, "
                  f"{st['nfevals']} f, {st['nlinsetups']} Jacobians + factorizations, "
                  f"{st['netfails']} error-test failures; integrator {res.wall_time:.3f} s = "
                  f"f {st['t_wall_daeF']:.3f} + Jacobian {st['t_wall_jacF']:.3f} + linear "
                  f"algebra/CVODES {other:.3f} ({res.wall_time / st['nsteps'] * 1e6:.1f} us/step)"
                  f"; outputs, setup {w - res.wall_time:.3f} s")
        d = np.max(np.abs(runs["compiled=True"][2].x - runs["default"][2].x))
        print(f"{label} compiled vs default: max state difference over the run {d:.1e}")
        x0 = runs["default"][2].x[0]
        xend = {k: v[2].x[-1] for k, v in runs.items()}
        f = m.dynamics_smooth if smooth else m.dynamics
        jf = ca.Function("dyn_jac", [xs, us, ps], [ca.jacobian(f(xs, us, ps), xs)])
        fcc = m._compiled_dynamics(smooth)
        jcc = ca.Function("dyn_jac_c", [xm, um, pm], [ca.jacobian(fcc(xm, um, pm), xm)])

        def mk(fun_, jac_):
            return (lambda ti, x: np.asarray(fun_(x, spl(ti), m.p)).ravel(),
                    None if jac_ is None else (lambda ti, x: np.asarray(jac_(x, spl(ti), m.p))))

        baselines = [("CasADi f + CasADi Jacobian", mk(f, jf)),
                     ("compiled f + compiled Jacobian", mk(fcc, jcc))]
        if not args.no_fd:
            baselines.append(("CasADi f, finite-difference Jacobian (default)", mk(f, None)))
        for name, (fun, jac) in baselines:
            kw = {} if jac is None else {"jac": jac}
            wb, cb, sol = timed(lambda: solve_ivp(fun, (t[0], t[-1]), x0, method="BDF",
                                                  rtol=RTOL, atol=ATOL, t_eval=[t[-1]], **kw))
            print(f"{label} solve_ivp BDF, {name}: wall {wb:6.3f} s, CPU {cb:6.3f} s "
                  f"(status {sol.status}, {sol.nfev} f, {sol.njev} Jacobians, {sol.nlu} LU)")
            for k, (w, c, _) in runs.items():
                diff = np.max(np.abs(sol.y[:, -1] - xend[k]))
                ok = diff < 1e-6
                print(f"{label}   vs simulate {k:13s}: end states differ by {diff:.1e} "
                      f"({'OK' if ok else 'MISMATCH'} at 1e-6); speed-up "
                      f"{wb / w:5.1f}x wall, {cb / c:5.1f}x CPU (target >= 50x)"
                      + ("" if ok else "  [ratio not valid]"))
    print(f"# uptime after: {uptime()}")


if __name__ == "__main__":
    main()
