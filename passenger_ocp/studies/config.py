"""Studies described in TOML files (the back end of ``passenger-ocp study``).

The file format is documented in ``docs/cli.md`` (section *study*). The ``evaluate``
key names one of the package's evaluators (``"seat_hump"`` or
``"passenger_ocp.studies.evaluators:seat_hump"``), one registered under the
entry-point group ``passenger_ocp.evaluators``, or a ``module:function`` the caller
allowed (:func:`passenger_ocp.studies.allow_evaluator`, ``--allow-evaluator``); a file
never runs code it was not allowed to.
"""

from __future__ import annotations

import os
from collections.abc import Collection
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import ParameterError
from .runner import default_checkpoint_dir
from .spec import Study, _unknown, run_study

if TYPE_CHECKING:
    import xarray

__all__ = ["run_study_from_toml", "load_study_toml", "STUDY_KEYS", "RUN_KEYS"]

#: Keys of the study definition.
STUDY_KEYS = ("name", "description", "evaluate", "metrics", "seed", "grid", "sample", "fixed")

#: Keys of the run options.
RUN_KEYS = ("output", "checkpoint_dir", "workers", "scheduler", "parallel", "retries",
            "rerun_failed", "connect_timeout", "worker_timeout")


def load_study_toml(path: str | os.PathLike[str], *,
                    valid_parameters: Collection[str] | None = None
                    ) -> tuple[Study, dict[str, Any]]:
    """Read a study TOML file.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file.
    valid_parameters : collection of str, optional
        Valid parameter names (see :class:`Study`).

    Returns
    -------
    study : Study
    options : dict
        Keyword arguments of :func:`run_study` (paths resolved relative to the file;
        ``output`` defaults to ``<name>.nc`` and ``checkpoint_dir`` to
        :func:`default_checkpoint_dir` next to the file).

    Raises
    ------
    ParameterError
        Unknown keys (listing the valid ones), invalid definitions.
    """
    from .._cliutil import read_toml

    path = Path(path)
    data = read_toml(path, what="study file")
    valid = STUDY_KEYS + RUN_KEYS
    for key in data:
        if key not in valid:
            raise _unknown("key", key, valid, str(path))
    study = Study.from_dict({k: v for k, v in data.items() if k in STUDY_KEYS},
                            valid_parameters=valid_parameters)
    base = path.resolve().parent
    options = {}
    output = data.get("output", f"{study.name}.nc")
    if not isinstance(output, str):
        raise ParameterError(f"output must be a path string, got {output!r}")
    options["output"] = base / output
    ckpt = data.get("checkpoint_dir", True)
    if ckpt is False:
        options["checkpoint_dir"] = None
    elif ckpt is True:
        options["checkpoint_dir"] = default_checkpoint_dir(study, root=base)
    elif isinstance(ckpt, str):
        options["checkpoint_dir"] = base / ckpt
    else:
        raise ParameterError(f"checkpoint_dir must be a path string or false, got {ckpt!r}")
    if "workers" in data:
        options["n_workers"] = data["workers"]
    for key in ("scheduler", "parallel", "retries", "rerun_failed", "connect_timeout",
                "worker_timeout"):
        if key in data:
            options[key] = data[key]
    return study, options


def run_study_from_toml(path: str | os.PathLike[str], *,
                        valid_parameters: Collection[str] | None = None,
                        progress: bool | None = None) -> xarray.Dataset:
    """Run the study described by a TOML file and write its NetCDF output.

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file (format in the module docstring).
    valid_parameters : collection of str, optional
        Valid parameter names (see :class:`Study`).
    progress : bool, optional
        See :func:`run_study`.

    Returns
    -------
    xarray.Dataset
        The results (also written to the file's ``output``).
    """
    study, options = load_study_toml(path, valid_parameters=valid_parameters)
    return run_study(study, progress=progress, **options)
