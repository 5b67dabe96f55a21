"""Provenance of study results: package, solver and library versions, git revision.

Everything is found without importing the heavy packages (versions come from the
installed distributions' metadata; IPOPT's version from the shared library bundled with
casadi, via its C function ``GetIpoptVersion``), so collecting it costs milliseconds.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import importlib.metadata
import importlib.util
import os
import platform
import re
import socket
import subprocess
import sys
from pathlib import Path

__all__ = ["environment_metadata", "ipopt_version", "git_revision"]


def _dist_version(name):
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def ipopt_version() -> str:
    """Version of the IPOPT library shipped with casadi, e.g. ``'3.14.19'``.

    Calls ``GetIpoptVersion`` (IPOPT >= 3.14) of casadi's bundled ``libipopt`` through
    ctypes; falls back on the version in the library's file name.

    Returns
    -------
    str
        The version, or ``'unknown'`` / ``'casadi not installed'``.
    """
    spec = importlib.util.find_spec("casadi")
    if spec is None or not spec.submodule_search_locations:
        return "casadi not installed"
    directory = list(spec.submodule_search_locations)[0]
    libs = sorted(glob.glob(os.path.join(directory, "*ipopt*")))
    libs = [p for p in libs if re.search(r"(^|[/\\])(lib)?ipopt[^/\\]*\.(so|dylib|dll)", p)
            and "sipopt" not in os.path.basename(p)]
    for path in libs:
        try:
            lib = ctypes.CDLL(path)
            fn = lib.GetIpoptVersion
        except (OSError, AttributeError):
            continue
        major, minor, release = ctypes.c_int(), ctypes.c_int(), ctypes.c_int()
        fn(ctypes.byref(major), ctypes.byref(minor), ctypes.byref(release))
        return f"{major.value}.{minor.value}.{release.value}"
    for path in libs:
        match = re.search(r"ipopt[^/\\]*?\.(?:so\.)?(\d+\.\d+\.\d+)", os.path.basename(path))
        if match:
            return match.group(1)
    return "unknown"


def _git(args, cwd):
    try:
        out = subprocess.run(["git", "-C", str(cwd), *args], capture_output=True, text=True,
                             timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


def git_revision(path: str | os.PathLike[str] | None = None) -> tuple[str, str]:
    """``git rev-parse HEAD`` of the repository holding ``path`` (default: this package).

    Parameters
    ----------
    path : str or os.PathLike, optional

    Returns
    -------
    tuple of str
        ``(revision, dirty)``: the commit hash or ``'unknown'``, and ``'yes'``/``'no'``
        (tracked files modified) or ``'unknown'``.
    """
    path = Path(path) if path is not None else Path(__file__).resolve().parents[1]
    rev = _git(["rev-parse", "HEAD"], path)
    if not rev:
        return "unknown", "unknown"
    status = _git(["status", "--porcelain", "--untracked-files=no"], path)
    dirty = "unknown" if status is None else ("yes" if status else "no")
    return rev, dirty


@functools.lru_cache(maxsize=1)
def _static_metadata():
    from .. import __version__

    return {
        "passenger_ocp_version": __version__,
        "casadi_version": _dist_version("casadi"),
        "ipopt_version": ipopt_version(),
        "control_version": _dist_version("control"),
        "numpy_version": _dist_version("numpy"),
        "xarray_version": _dist_version("xarray"),
        "dask_version": _dist_version("dask"),
        "distributed_version": _dist_version("distributed"),
        "python_version": sys.version.split()[0],
        "platform": platform.platform(),
        "hostname": socket.gethostname(),
    }


def environment_metadata() -> dict[str, str]:
    """Versions and provenance recorded in every results Dataset (dict of str).

    Keys: ``passenger_ocp_version, casadi_version, ipopt_version, control_version,
    numpy_version, xarray_version, dask_version, distributed_version, python_version,
    platform, hostname, git_revision, git_dirty``. Versions are computed once per
    process, the git revision on every call.

    Returns
    -------
    dict
    """
    rev, dirty = git_revision()
    return {**_static_metadata(), "git_revision": rev, "git_dirty": dirty}
