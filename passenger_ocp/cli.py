"""The ``passenger-ocp`` command line (also ``python -m passenger_ocp``).

Commands, options, configuration formats and the exit-code table are documented in
``docs/cli.md``. Every command returns one of :data:`EXIT_CODES`: 0 ok, 1 a result is
invalid (constraint violated in the verification, validity verdict failed, study cases
failed), 2 a computation failed (solver, equilibrium, scheduler), 3 bad input, 130
interrupted. No user mistake ends in a traceback; ``--debug`` shows it.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ._cliutil import (EXIT_BAD_INPUT, EXIT_CODES, EXIT_FAILED, EXIT_INTERRUPTED,
                       EXIT_INVALID, EXIT_OK, ArgumentParser, UsageError, guarded,
                       prepare_output_dir, regular_file)

__all__ = ["main", "build_parser", "EXIT_CODES", "EXIT_OK", "EXIT_INVALID", "EXIT_FAILED",
           "EXIT_BAD_INPUT", "EXIT_INTERRUPTED", "MAIN_JOB_OUTPUT", "SUBCOMMANDS"]

#: Output directory of the default job (``passenger-ocp`` / ``passenger-ocp run``).
MAIN_JOB_OUTPUT = "out"


def _version():
    from . import __version__

    return __version__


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


def _equilibrium_parser(prog="passenger-ocp equilibrium"):
    p = ArgumentParser(prog=prog,
                       description="Static equilibrium under gravity, then a heave impulse; "
                                   "writes equilibrium.json and heave_impulse_axial.png.")
    p.add_argument("-o", "--output", default="out", metavar="DIR", help="output directory")
    p.add_argument("--passenger", default=None, metavar="P",
                   help="passenger parameters: paper, calibrated or FILE.toml (default: "
                        "paper; docs/fidelity.md)")
    p.add_argument("--params", default=None, metavar="FILE.toml",
                   help="passenger parameter TOML file (same as --passenger FILE.toml)")
    p.add_argument("--area", type=float, default=1e-4,
                   help="impulse area = base displacement, m")
    p.add_argument("--duration", type=float, default=0.01, help="pulse length, s")
    p.add_argument("--t-end", dest="t_end", type=float, default=2.0,
                   help="simulated time, s")
    return p


def cmd_equilibrium(args):
    """Static equilibrium under gravity, then a heave impulse (``passenger-ocp equilibrium``).

    Writes ``equilibrium.json`` and ``heave_impulse_axial.png`` into ``args.output``;
    returns the exit code (1 when the impulse run is not valid, e.g. the trunk folds).
    """
    from .errors import ParameterError

    for name in ("area", "duration", "t_end"):
        v = getattr(args, name)
        if not (v > 0.0 and v < float("inf")):
            raise ParameterError(f"--{name.replace('_', '-')} must be a positive number, "
                                 f"got {v!r}")
    if args.params and args.passenger:
        raise ParameterError("give --passenger or --params, not both")
    if args.params:
        from .parameters import load_parameters

        params = load_parameters(regular_file(args.params, what="parameter file"))
    elif args.passenger:
        from .parameters import resolve_passenger

        params = resolve_passenger(args.passenger)
    else:
        params = None
    out = prepare_output_dir(Path(args.output))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .model import PassengerModel
    from .plotting import plot_joint_deviation
    from .scenarios import heave_impulse

    model = PassengerModel(params)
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
    from .plotting.style import DPI

    fig.savefig(png, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    rep["impulse_axial_peaks"] = peaks
    verdict = getattr(res, "verdict", None)
    if verdict is not None:
        rep["verdict"] = verdict.to_dict()
    (out / "equilibrium.json").write_text(json.dumps(rep, indent=2))
    print(f"wrote {png} and {out / 'equilibrium.json'}")
    if verdict is not None and not verdict.valid:
        for r in verdict.reasons:
            print(f"INVALID: {r}", file=sys.stderr)
        return EXIT_INVALID
    return EXIT_OK


def _equilibrium(argv, prog="passenger-ocp equilibrium"):
    return cmd_equilibrium(_equilibrium_parser(prog).parse_args(argv))


def main_job(argv=(), *, prog="passenger-ocp run"):
    """The default job: :func:`passenger_ocp.ocp.cli.design_seat_main` with its output in
    :data:`MAIN_JOB_OUTPUT` (``argv`` = further design-seat flags, which override it)."""
    from .ocp.cli import design_seat_main
    return design_seat_main(["--output", MAIN_JOB_OUTPUT, *argv], prog=prog)


def _study(argv, prog="passenger-ocp study"):
    from .studies.cli import study_main
    return study_main(argv, prog=prog)


def _design_seat(argv, prog="passenger-ocp design-seat"):
    from .ocp.cli import design_seat_main
    return design_seat_main(argv, prog=prog)


def _design_suspension(argv, prog="passenger-ocp design-suspension"):
    from .ocp.cli import design_suspension_main
    return design_suspension_main(argv, prog=prog)


def _identify(argv, prog="passenger-ocp identify"):
    from .identify import identify_main
    return identify_main(argv, prog=prog)


def _animate(argv, prog="passenger-ocp animate"):
    from .plotting._cli import animate_main
    return animate_main(argv, prog=prog)


def _pareto(argv, prog="passenger-ocp pareto"):
    from .ocp.cli import pareto_main
    return pareto_main(argv, prog=prog)


def _plan_speed(argv, prog="passenger-ocp plan-speed"):
    from .ocp.cli import plan_speed_main
    return plan_speed_main(argv, prog=prog)


#: Subcommands that own their argument parsing: name -> (function(argv) -> int, help).
SUBCOMMANDS = {
    "run": (main_job, "seat design on the default scenario (the default job; takes "
                      "design-seat's flags)"),
    "equilibrium": (_equilibrium, "static equilibrium + heave impulse report"),
    "study": (_study, "run a parameter study from a TOML file"),
    "design-seat": (_design_seat, "optimise seat cushion/backrest parameters with IPOPT"),
    "design-suspension": (_design_suspension, "optimise suspension springs/dampers with IPOPT"),
    "pareto": (_pareto, "Pareto front of two design metrics from a TOML file ([pareto])"),
    "plan-speed": (_plan_speed, "plan a comfort-optimal speed profile over a road with IPOPT"),
    "identify": (_identify, "fit passenger parameters to measured frequency responses"),
    "animate": (_animate, "animate saved responses or a design's initial vs optimized run"),
}


def build_parser():
    """The top-level parser (for ``--help``, ``--version`` and unknown commands)."""
    codes = "; ".join(f"{k} {v}" for k, v in EXIT_CODES.items())
    parser = ArgumentParser(
        prog="passenger-ocp", description=__doc__.splitlines()[0],
        epilog=f"Without a command: the seat design on the default scenario, output in "
               f"{MAIN_JOB_OUTPUT}/ (flags: passenger-ocp run --help). Exit codes: {codes}. "
               "Documentation: docs/cli.md.")
    parser.add_argument("--version", action="version", version=f"passenger-ocp {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_fn, helptext) in SUBCOMMANDS.items():
        sub.add_parser(name, help=helptext, add_help=False)
    return parser


def _dispatch(argv):
    if argv and argv[0] in SUBCOMMANDS:
        fn = SUBCOMMANDS[argv[0]][0]
        return fn(argv[1:], prog=f"passenger-ocp {argv[0]}")
    if argv and argv[0] in ("-h", "--help", "--version"):
        build_parser().parse_args(argv[:1])       # prints; exits 0 (SystemExit)
        return EXIT_OK
    if argv and not argv[0].startswith("-"):
        raise UsageError(f"passenger-ocp: unknown command {argv[0]!r}; commands: "
                         f"{', '.join(SUBCOMMANDS)}", usage=build_parser().format_usage())
    return main_job(argv, prog="passenger-ocp")


def main(argv=None):
    """Entry point of ``passenger-ocp``; returns the exit code (:data:`EXIT_CODES`)."""
    return guarded(_dispatch, list(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":
    sys.exit(main())
