"""Comfort-optimal speed profile over a road with three round-top humps (issue #5).

The default :class:`~passenger_ocp.ocp.speed.SpeedProblem`: 120 m, three 3.7 m circular
humps 6 cm high at 25, 55 and 85 m, entry and exit at 12 m/s, speed in [4, 15] m/s,
acceleration in [-1.5, 1.0] m/s^2, |jerk| <= 2 m/s^3, travel time weighted 0.005 J/s.
IPOPT chooses the jerk on a space-domain collocation grid; the optimized profile is
re-simulated with the exact coupled model and compared with the constant-speed drive of
the same travel time, and with constant-speed drives at other speeds.

Run: ``python examples/ocp_speed_profile.py [output_dir]`` (about 2 minutes; writes
``profile.png`` into the output directory, default ``out/speed_profile``).
"""

import sys
from pathlib import Path

import numpy as np

from passenger_ocp.ocp import (IpoptOptions, SpaceCollocation, SpeedProblem, constant_speed_drive,
                               plan_speed)


def main(out="out/speed_profile"):
    problem = SpeedProblem()
    result = plan_speed(problem, SpaceCollocation(), IpoptOptions(print_level=0),
                        callback=lambda k, J: print(f"  IPOPT iteration {k:3d}: J = {J:.6g} J",
                                                    flush=True))
    print(result.summary())
    p = result.profile
    print("\n   s (m)   v (m/s)   a (m/s^2)")
    for s, v, a in zip(p["s_nodes"][::6], p["v_nodes"][::6], p["a_nodes"][::6]):
        print(f"{s:8.1f} {v:9.3f} {a:11.3f}")
    print("\nconstant-speed drives (verified, exact model):")
    for v in (8.0, 10.0, 12.0, 14.0):
        d = constant_speed_drive(problem, speed=v)
        print(f"  {v:5.1f} m/s: travel time {d.travel_time:6.3f} s, index {d.index:.5g} J, "
              f"objective {d.objective:.5g} J")
    opt = result.verification["optimal"]
    print(f"  optimized: travel time {opt.travel_time:6.3f} s, index {opt.index:.5g} J, "
          f"objective {opt.objective:.5g} J")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    ax[0].plot(p["s"], p["v"])
    ax[0].axhline(problem.length / opt.travel_time, color="k", ls="--", lw=0.8)
    ax[0].set_ylabel("v (m/s)")
    ax[1].plot(p["s"], p["a"])
    ax[1].set_ylabel("a (m/s^2)")
    ss = np.linspace(0, problem.length, 2000)
    ax[2].plot(ss, 100 * problem.road.elevation(ss))
    ax[2].set_ylabel("road (cm)")
    ax[2].set_xlabel("s (m)")
    fig.tight_layout()
    fig.savefig(out / "profile.png", dpi=110)
    print(f"wrote {out / 'profile.png'}")


if __name__ == "__main__":
    main(*sys.argv[1:])
