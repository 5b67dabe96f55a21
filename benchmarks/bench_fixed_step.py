"""Fast-mode candidate for issue #2: fixed-step 3-stage Radau IIA (order 5, L-stable),
one compiled C function per step (``radau_fixed_step.py``), against the adaptive CVODES
path (``PassengerModel.simulate``, default and ``compiled=True``) on the benchmark's 10 s
ISO class C drive (exact one-sided elements), measured in the same run: CPU and wall time,
operations per step, end-state and worst difference to the CVODES reference.

Run: ``python benchmarks/bench_fixed_step.py``; the first run compiles the step function
(about 1-2 min, cached on disk). Results: ``benchmarks/results/bench_fixed_step.txt``.
"""

import datetime
import time

import casadi as ca
import numpy as np

from bench_passenger import realistic_input, timed, uptime
from passenger_ocp import PassengerModel
from passenger_ocp.compiled import compiled
from radau_fixed_step import RADAU_C, radau_step_function


def main():
    print(f"# bench_fixed_step  {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC")
    print(f"# uptime before: {uptime()}")
    m = PassengerModel()
    t = np.linspace(0.0, 10.0, 2001)
    u = realistic_input(t)
    runs = {}
    for comp in (False, True):
        m.simulate(t, u, compiled=comp)
        runs[comp] = timed(lambda: m.simulate(t, u, compiled=comp), 3)
        w, c, r = runs[comp]
        print(f"CVODES BDF (adaptive, rtol 1e-8, atol 1e-10), compiled={comp}: wall {w:.3f} s, "
              f"CPU {c:.3f} s, {r.stats['nsteps']} steps ({c / r.stats['nsteps'] * 1e6:.1f} us "
              f"CPU/step)")
    ref = runs[True][2]
    step = radau_step_function(m.dynamics, m.nx, 3, m.np, newton_iterations=3)
    tic = time.perf_counter()
    stepc = compiled(step, jacobian=False)
    print(f"Radau IIA step: {step.n_instructions()} operations (3 simplified Newton "
          f"iterations, Jacobian + 2 sparse LU per step); compiled library ready in "
          f"{time.perf_counter() - tic:.1f} s")
    spl = ca.interpolant("u_of_t", "bspline", [t], u.ravel())
    dt = t[1] - t[0]
    for sub in (1, 2, 4):
        h = dt / sub
        n = (t.size - 1) * sub
        tn = t[0] + np.arange(n) * h
        times = (tn[:, None] + np.r_[0.0, RADAU_C][None, :] * h).ravel()
        U = np.asarray(spl.map(times.size)(times)).reshape(3, -1)
        chunk = 100 * sub
        F = stepc.mapaccum(chunk)

        def run():
            x, X, worst = ref.x[0].copy(), [ref.x[0]], 0.0
            for k in range(n // chunk):
                o = F(x, U[:, 4 * k * chunk: 4 * (k + 1) * chunk], m.p, h)
                xs = np.asarray(o[0])
                x = xs[:, -1]
                X.extend(xs[:, sub - 1::sub].T)
                worst = max(worst, float(np.max(np.asarray(o[1]))))
            return np.array(X), worst

        w, c, (X, worst) = timed(run, 2)
        d_end = np.max(np.abs(X[-1] - ref.x[-1]))
        print(f"Radau IIA h = {h * 1e3:.3f} ms ({n} steps): wall {w:.3f} s, CPU {c:.3f} s "
              f"({c / n * 1e6:.1f} us CPU/step); vs CVODES compiled: CPU ratio "
              f"{runs[True][1] / c:.2f}x, end state differs by {d_end:.1e} "
              f"({'OK' if d_end < 1e-6 else 'NOT within'} 1e-6), worst over the grid "
              f"{np.max(np.abs(X - ref.x)):.1e}; last Newton correction up to {worst:.1e} x "
              f"(atol + rtol |x|)" if np.all(np.isfinite(X)) else
              f"Radau IIA h = {h * 1e3:.3f} ms: diverged")
    print(f"# uptime after: {uptime()}")


if __name__ == "__main__":
    main()
