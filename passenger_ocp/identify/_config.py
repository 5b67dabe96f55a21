"""Identification problems from TOML files, and the ``passenger-ocp identify`` command."""

from __future__ import annotations

import os
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..conditions import condition as _condition
from ..errors import InputShapeError, ParameterError
from ._data import ParameterGroup, load_curve_csv
from ._problem import IdentificationProblem

_PROBLEM_KEYS = {"passenger", "conditions", "curves", "parameters", "fit", "output"}
_CURVE_KEYS = {"name", "file", "quantity", "condition", "weight", "band", "location",
               "direction", "normalized", "force", "fit", "source"}
_FIT_KEYS = {"regularization", "confidence", "max_iter", "tol", "print_level", "hessian"}


def load_problem(path: str | os.PathLike[str]) -> tuple[IdentificationProblem, dict[str, Any]]:
    """Read an identification problem from a TOML file (``docs/fidelity.md``).

    Returns
    -------
    problem : IdentificationProblem
    options : dict
        ``{'solve': {...}, 'output': directory or None}``.

    Raises
    ------
    ParameterError, InputShapeError
        For unknown keys, missing files and every data error (naming the value).
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except OSError as err:
        raise InputShapeError(f"cannot read identification file {str(path)!r}: "
                              f"{err}") from None
    except tomllib.TOMLDecodeError as err:
        raise InputShapeError(f"{path} is not valid TOML: {err}") from None
    bad = sorted(set(data) - _PROBLEM_KEYS)
    if bad:
        raise ParameterError(f"{path}: unknown key(s) {bad}; valid: "
                             f"{', '.join(sorted(_PROBLEM_KEYS))}")
    here = path.parent
    passenger = data.get("passenger", "paper")
    if isinstance(passenger, str) and passenger.endswith(".toml"):
        passenger = str((here / passenger).resolve())
    conds = {}
    for i, cd in enumerate(data.get("conditions", [])):
        if not isinstance(cd, dict) or "name" not in cd:
            raise ParameterError(f"{path}: conditions[{i}] must be a table with a 'name'")
        c = _condition(cd)
        conds[c.name] = c
    curves = []
    for i, cd in enumerate(data.get("curves", [])):
        if not isinstance(cd, dict):
            raise InputShapeError(f"{path}: curves[{i}] must be a table")
        bad = sorted(set(cd) - _CURVE_KEYS)
        if bad:
            raise ParameterError(f"{path}: curves[{i}]: unknown key(s) {bad}; valid: "
                                 f"{', '.join(sorted(_CURVE_KEYS))}")
        if "file" not in cd:
            raise InputShapeError(f"{path}: curves[{i}] needs a 'file' (CSV)")
        meta = {k: v for k, v in cd.items() if k != "file"}
        cn = meta.get("condition", "iso5982")
        meta["condition"] = conds.get(cn, cn) if isinstance(cn, str) else _condition(cn)
        if "band" in meta:
            meta["band"] = tuple(meta["band"])
        from .._cliutil import regular_file

        curves.append(load_curve_csv(regular_file(here / cd["file"], what="curve file"),
                                     **meta))
    groups = []
    for i, gd in enumerate(data.get("parameters", [])):
        if isinstance(gd, str):
            groups.append(ParameterGroup(gd))
            continue
        if not isinstance(gd, dict) or "name" not in gd:
            raise ParameterError(f"{path}: parameters[{i}] must be a name or a table with "
                                 "a 'name'")
        try:
            groups.append(ParameterGroup(**gd))
        except TypeError as err:
            raise ParameterError(f"{path}: parameters[{i}]: {err}") from None
    fit = dict(data.get("fit", {}))
    bad = sorted(set(fit) - _FIT_KEYS)
    if bad:
        raise ParameterError(f"{path}: [fit]: unknown key(s) {bad}; valid: "
                             f"{', '.join(sorted(_FIT_KEYS))}")
    prob = IdentificationProblem(curves, groups, passenger=passenger,
                                 regularization=fit.pop("regularization", 0.0),
                                 confidence=float(fit.pop("confidence", 0.95)))
    out = data.get("output", {})
    outdir = out.get("dir") if isinstance(out, dict) else None
    return prob, {"solve": fit, "output": str(here / outdir) if outdir else None}


def identify_main(argv: Sequence[str] | None = None, prog: str = "passenger-ocp identify") -> int:
    """``passenger-ocp identify CONFIG.toml [-o DIR] [--passenger P]``; returns the exit
    code (0 fitted, 2 IPOPT failed, 3 bad input; errors are raised to the CLI's guard)."""
    from .._cliutil import ArgumentParser, prepare_output_dir, regular_file

    ap = ArgumentParser(
        prog=prog,
        description="Fit passenger parameters to measured frequency-response curves with "
                    "IPOPT (exact derivatives); writes report.json, fitted_parameters.toml "
                    "and one fit plot per curve. File format: docs/fidelity.md.")
    ap.add_argument("config", metavar="CONFIG.toml", help="identification problem file")
    ap.add_argument("-o", "--output", default=None, metavar="DIR",
                    help="output directory (default: the file's [output] dir, else "
                         "out/identify)")
    ap.add_argument("--passenger", default=None, metavar="P",
                    help="starting parameters: paper, calibrated or FILE.toml (default: "
                         "the file's 'passenger', else paper)")
    args = ap.parse_args(argv)
    prob, opts = load_problem(regular_file(args.config, what="identification file"))
    if args.passenger is not None:
        prob = IdentificationProblem(prob.curves, prob.groups, passenger=args.passenger,
                                     regularization=prob.regularization,
                                     confidence=prob.confidence)
    outdir = prepare_output_dir(Path(args.output or opts["output"] or "out/identify"))
    solve = dict(opts["solve"])
    res = prob.solve(**solve)
    print(res.summary())
    for f in res.write(outdir):
        print(f"wrote {f}")
    return 0
