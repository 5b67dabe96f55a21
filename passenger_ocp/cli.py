"""The ``passenger-ocp`` command line.

``passenger-ocp`` (or ``passenger-ocp run``) runs the main job on defaults: the seat
design of issue #5 (what ``passenger-ocp design-seat`` does without arguments -- hip
cushion and backrest pads optimized with IPOPT for the internal-displacement index on the
default scenario, the half-car over a 3 cm bump at 36 km/h, with a 20 mm seat-travel
limit; IPOPT progress, ``summary.json`` and before/after plots in ``out/``). It takes
``design-seat``'s flags (``passenger-ocp run --help``).
``passenger-ocp equilibrium`` is the former default job: settle the passenger under
gravity, report the equilibrium, run a heave impulse and save its plot.
``passenger-ocp study FILE.toml`` runs a parameter study (see ``docs/studies.md``);
``design-seat`` / ``design-suspension`` are the design problems (``passenger_ocp.ocp``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

__all__ = ["main"]


def _equilibrium_report(model, eq):
    p = model.params
    W = p.total_mass * p.g
    return {
        "residual_max_abs_xdot": eq.residual,
        "floor_load_N": eq.floor_load,
        "weight_seat_plus_body_N": W,
        "contacts_N": eq.contacts,
        "muscles_N": eq.muscles,
        "active": eq.active,
        "method": getattr(eq, "method", "preload"),
    }


def cmd_equilibrium(args):
    """Static equilibrium under gravity, then a heave impulse (``passenger-ocp equilibrium``).

    Writes ``equilibrium.json`` and ``heave_impulse_axial.png`` into ``args.out``.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .model import PassengerModel
    from .parameters import load_parameters
    from .plotting import plot_joint_deviation
    from .scenarios import heave_impulse

    params = load_parameters(args.params) if args.params else None
    model = PassengerModel(params)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print("passenger_ocp: static equilibrium under gravity ...", flush=True)
    eq = model.equilibrium()
    print(eq.summary())
    rep = _equilibrium_report(model, eq)
    print(f"weight of seat mass + body: {rep['weight_seat_plus_body_N']:.4f} N")
    print(f"heave impulse ({args.area * 1e3:g} mm base displacement in "
          f"{args.duration * 1e3:g} ms), {args.t_end:g} s ...", flush=True)
    res, area = heave_impulse(model, area=args.area, duration=args.duration, t_end=args.t_end)
    print(f"simulated in {res.wall_time:.2f} s (CVODES)")
    peaks = {}
    for j in ("L5S1", "L4L5", "L3L4", "L2L3", "L1L2", "TL1", "neck"):
        d = res.deviation(f"{j}_axial") / area
        k = int(abs(d).argmax())
        peaks[j] = {"peak_per_unit": float(d[k]), "time_s": float(res.t[k])}
        print(f"  {j:5s} axial peak {d[k]:+.4f} m/m at t = {res.t[k]:.3f} s")
    ax = plot_joint_deviation(res, direction="axial", scale=area,
                              title="Axial deviation after a unit heave impulse (cf. Fig. 15)")
    fig = ax.figure
    png = out / "heave_impulse_axial.png"
    fig.savefig(png, dpi=120, bbox_inches="tight")
    plt.close(fig)
    rep["impulse_axial_peaks"] = peaks
    (out / "equilibrium.json").write_text(json.dumps(rep, indent=2))
    print(f"wrote {png} and {out / 'equilibrium.json'}")
    return 0


#: Output directory of the default job (``passenger-ocp`` / ``passenger-ocp run``).
MAIN_JOB_OUTPUT = "out"


def build_parser():
    """The top-level parser (for ``--help`` and unknown commands)."""
    parser = argparse.ArgumentParser(
        prog="passenger-ocp", description=__doc__.splitlines()[0],
        epilog="Without a command (or with 'run'): the seat design on the default scenario, "
               f"output in {MAIN_JOB_OUTPUT}/ (flags: passenger-ocp run --help).")
    sub = parser.add_subparsers(dest="command")
    sub.add_parser("run", help="seat design on the default scenario (the default job; "
                               "takes design-seat's flags)", add_help=False)
    for name, (_fn, helptext) in SUBCOMMANDS.items():
        sub.add_parser(name, help=helptext, add_help=False)
    return parser


def _equilibrium_parser():
    p = argparse.ArgumentParser(prog="passenger-ocp equilibrium",
                                description="Static equilibrium under gravity, then a heave "
                                            "impulse; writes equilibrium.json and "
                                            "heave_impulse_axial.png.")
    p.add_argument("--out", default="out", help="output directory (default: out)")
    p.add_argument("--params", default=None, help="parameter TOML file")
    p.add_argument("--area", type=float, default=1e-4,
                   help="impulse area = base displacement, m (default 1e-4)")
    p.add_argument("--duration", type=float, default=0.01, help="pulse length, s")
    p.add_argument("--t-end", dest="t_end", type=float, default=2.0, help="duration, s")
    return p


def _equilibrium(argv):
    return cmd_equilibrium(_equilibrium_parser().parse_args(argv))


def main_job(argv=()):
    """The default job: :func:`passenger_ocp.ocp.cli.design_seat_main` with its output in
    :data:`MAIN_JOB_OUTPUT` (``argv`` = further design-seat flags, which override it)."""
    from .ocp.cli import design_seat_main
    return design_seat_main(["--output", MAIN_JOB_OUTPUT, *argv])


def _study(argv):
    from .studies.cli import study_main
    return study_main(argv)


def _design_seat(argv):
    from .ocp.cli import design_seat_main
    return design_seat_main(argv)


def _design_suspension(argv):
    from .ocp.cli import design_suspension_main
    return design_suspension_main(argv)


def _plan_speed(argv):
    from .ocp.cli import plan_speed_main
    return plan_speed_main(argv)


#: Subcommands that own their argument parsing: name -> (function(argv) -> int, help).
SUBCOMMANDS = {
    "equilibrium": (_equilibrium, "static equilibrium + heave impulse report (the former "
                                  "default job)"),
    "study": (_study, "run a parameter study from a TOML file"),
    "design-seat": (_design_seat, "optimise seat cushion/backrest parameters with IPOPT"),
    "design-suspension": (_design_suspension, "optimise suspension springs/dampers with IPOPT"),
    "plan-speed": (_plan_speed, "plan a comfort-optimal speed profile over a road with IPOPT"),
}


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in SUBCOMMANDS:
        return SUBCOMMANDS[argv[0]][0](argv[1:])
    if argv and argv[0] in ("-h", "--help"):
        build_parser().print_help()
        return 0
    if argv and argv[0] == "run":
        return main_job(argv[1:])
    if argv and not argv[0].startswith("-"):
        build_parser().error(f"unknown command {argv[0]!r}")
    return main_job(argv)


if __name__ == "__main__":
    sys.exit(main())
