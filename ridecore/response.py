"""The one time-series result type: sampled states, inputs and outputs, by name and unit.

Every simulator of :mod:`vehicle` and :mod:`passenger_ocp` returns a :class:`TimeResponse`
(the passenger alone, the half-car alone, the coupled car and passenger, an OCP's
verifying re-simulation, a speed-profile drive). Arrays are time-major: ``x`` has one row
per sample time.
"""

from __future__ import annotations

import json
import math
import os
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .errors import InputShapeError, ParameterError, SignalError

if TYPE_CHECKING:
    import control
    import pandas
    import xarray
    from matplotlib.axes import Axes

__all__ = ["TimeResponse", "SavedVerdict"]

#: ``format`` entry of a saved response (:meth:`TimeResponse.save`) and its version.
FILE_FORMAT = "ridecore.TimeResponse"
FILE_VERSION = 1

_TIME_NAMES = ("t", "time")
_KINDS = ("y", "x", "u")          # lookup order: outputs, then states, then inputs


class TimeResponse:
    """Sampled states, inputs and outputs of a simulation, each reachable by name.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s), strictly increasing.
    x, u, y : array_like, shapes (N, nx), (N, nu), (N, ny)
        States, inputs and outputs at ``t`` (``u`` and ``y`` may have zero columns).
    state_names, input_names, output_names : sequence of str, keyword-only
        Names of the columns of ``x``, ``u`` and ``y``.
    units : mapping, optional, keyword-only
        ``{signal name: unit}`` (SI unit strings such as ``'m/s^2'``).
    aliases : mapping, optional, keyword-only
        ``{short name: full name}``: further names accepted by ``res[...]`` (e.g. the
        unprefixed names of a coupled model's signals where they are unique).
    stats : mapping, optional, keyword-only
        Integrator statistics and settings (steps, tolerances used, ...).
    verdict : object, optional, keyword-only
        The validity verdict of the run (see :mod:`passenger_ocp.validity`), or None.
    wall_time : float, optional, keyword-only
        Wall time of the integration (s).
    name : str, optional, keyword-only
        What was simulated (e.g. ``'passenger'``).
    p : array_like, optional, keyword-only
        The parameter vector the run used.
    warnings : sequence of str, optional, keyword-only
        Model-validity or integrator warnings raised during the run.

    Raises
    ------
    InputShapeError
        Arrays whose shapes do not match the names or the time vector.
    SignalError
        A signal name used twice within one kind.

    Examples
    --------
    >>> import numpy as np
    >>> r = TimeResponse([0.0, 1.0], np.zeros((2, 1)), np.zeros((2, 0)), np.ones((2, 1)),
    ...                  state_names=["q"], input_names=[], output_names=["force"],
    ...                  units={"q": "m", "force": "N"})
    >>> r["force"].tolist(), r.units["force"]
    ([1.0, 1.0], 'N')
    """

    def __init__(self, t: ArrayLike, x: ArrayLike, u: ArrayLike, y: ArrayLike, *,
                 state_names: Sequence[str], input_names: Sequence[str],
                 output_names: Sequence[str], units: Mapping[str, str] | None = None,
                 aliases: Mapping[str, str] | None = None,
                 stats: Mapping[str, Any] | None = None, verdict: Any = None,
                 wall_time: float | None = None, name: str = "", p: ArrayLike | None = None,
                 warnings: Sequence[str] = ()) -> None:
        self.t = np.asarray(t, dtype=float).ravel()
        n = self.t.size
        arrays = {}
        for kind, arr, names in (("x", x, state_names), ("u", u, input_names),
                                 ("y", y, output_names)):
            names = tuple(str(s) for s in names)
            a = np.asarray(arr, dtype=float)
            if a.size == 0:
                a = a.reshape(n, len(names))
            if a.ndim != 2 or a.shape != (n, len(names)):
                raise InputShapeError(f"{kind} must have shape ({n}, {len(names)}) for "
                                      f"{len(names)} names and {n} samples, got {a.shape}")
            if len(set(names)) != len(names):
                dup = sorted({s for s in names if names.count(s) > 1})
                raise SignalError(f"signal names used twice: {', '.join(dup)}")
            arrays[kind] = (a, names)
        (self.x, self.state_names), (self.u, self.input_names), (self.y, self.output_names) = (
            arrays["x"], arrays["u"], arrays["y"])
        self.units = {"t": "s", **dict(units or {})}
        self.stats = dict(stats or {})
        self.verdict = verdict
        self.wall_time = wall_time
        self.name = str(name)
        self.p = None if p is None else np.asarray(p, dtype=float).ravel()
        self.warnings = [str(w) for w in warnings]
        self._where: dict[str, tuple[str, int]] = {}
        for kind in _KINDS:
            for i, s in enumerate(getattr(self, {"x": "state_names", "u": "input_names",
                                                 "y": "output_names"}[kind])):
                self._where.setdefault(s, (kind, i))
        self.aliases = {str(k): str(v) for k, v in (aliases or {}).items()
                        if v in self._where and k not in self._where}

    # ---- access by name ---------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """Every signal name (outputs, then states, then inputs; names in several kinds
        once)."""
        return tuple(self._where)

    def resolve(self, name: str) -> str:
        """The full signal name of ``name`` (a signal name or an alias).

        Raises
        ------
        SignalError
            Unknown name; the message lists the valid names.
        """
        if name in self._where:
            return name
        if name in self.aliases:
            return self.aliases[name]
        raise SignalError(f"unknown signal {name!r}; valid signals: {', '.join(self._where)}")

    def __contains__(self, name):
        return name in _TIME_NAMES or name in self._where or name in self.aliases

    def __getitem__(self, name):
        if name in _TIME_NAMES:
            return self.t
        if not isinstance(name, str):
            raise SignalError(f"signal names are strings, got {name!r}")
        kind, i = self._where[self.resolve(name)]
        return getattr(self, kind)[:, i]

    def unit(self, name: str) -> str:
        """Unit of signal ``name`` (``''`` when unknown)."""
        if name in _TIME_NAMES:
            return "s"
        return self.units.get(self.resolve(name), "")

    def deviation(self, name: str, reference: float | None = None) -> np.ndarray:
        """Signal ``name`` minus its value at ``t[0]`` (or minus ``reference``)."""
        s = self[name]
        return s - (s[0] if reference is None else reference)

    def select(self, prefix: str) -> TimeResponse:
        """The signals named ``<prefix>_<name>`` as a response of their own, named
        ``<name>`` (e.g. ``coupled.select('passenger')``); same times, stats, verdict.

        Raises
        ------
        SignalError
            No signal carries the prefix.
        """
        pre = f"{prefix}_"
        parts = {}
        for kind, names in (("x", self.state_names), ("u", self.input_names),
                            ("y", self.output_names)):
            idx = [i for i, s in enumerate(names) if s.startswith(pre)]
            parts[kind] = (getattr(self, kind)[:, idx], tuple(names[i][len(pre):] for i in idx))
        if not any(parts[k][1] for k in parts):
            raise SignalError(f"no signal is named {pre}...; valid signals: "
                              f"{', '.join(self._where)}")
        units = {k[len(pre):]: v for k, v in self.units.items() if k.startswith(pre)}
        return TimeResponse(self.t, parts["x"][0], parts["u"][0], parts["y"][0],
                            state_names=parts["x"][1], input_names=parts["u"][1],
                            output_names=parts["y"][1], units=units, stats=self.stats,
                            verdict=self.verdict, wall_time=self.wall_time, name=prefix,
                            warnings=self.warnings)

    def window(self, t0: float, t1: float) -> TimeResponse:
        """The samples with ``t0 <= t <= t1`` as a new response.

        Raises
        ------
        InputShapeError
            Fewer than two samples in the window.
        """
        sel = (self.t >= t0) & (self.t <= t1)
        if np.count_nonzero(sel) < 2:
            raise InputShapeError(f"window [{t0:g}, {t1:g}] s holds fewer than 2 samples of "
                                  f"[{self.t[0]:g}, {self.t[-1]:g}] s")
        return TimeResponse(self.t[sel], self.x[sel], self.u[sel], self.y[sel],
                            state_names=self.state_names, input_names=self.input_names,
                            output_names=self.output_names, units=self.units,
                            aliases=self.aliases, stats=self.stats, verdict=self.verdict,
                            wall_time=self.wall_time, name=self.name, p=self.p,
                            warnings=self.warnings)

    # ---- export -------------------------------------------------------------------------
    def _names(self, names):
        if names is None:
            return self.names
        if isinstance(names, str):
            names = [names]
        return tuple(self.resolve(n) for n in names)

    def to_dict(self, names: str | Sequence[str] | None = None) -> dict[str, np.ndarray]:
        """``{'t': t, name: values}`` of the named signals (default all)."""
        out = {"t": self.t}
        out.update({n: self[n] for n in self._names(names)})
        return out

    def to_pandas(self, names: str | Sequence[str] | None = None) -> pandas.DataFrame:
        """A ``pandas.DataFrame`` indexed by time ``t`` (s), one column per signal; the
        units are in ``df.attrs['units']``."""
        import pandas as pd

        names = self._names(names)
        df = pd.DataFrame({n: self[n] for n in names}, index=pd.Index(self.t, name="t"))
        df.attrs["units"] = {n: self.units.get(n, "") for n in names}
        return df

    def to_xarray(self, names: str | Sequence[str] | None = None) -> xarray.Dataset:
        """An ``xarray.Dataset`` over the time coordinate ``t``, one variable per signal
        with a ``units`` attribute."""
        import xarray as xr

        names = self._names(names)
        ds = xr.Dataset({n: ("t", self[n], {"units": self.units.get(n, "")}) for n in names},
                        coords={"t": ("t", self.t, {"units": "s"})})
        ds.attrs["name"] = self.name
        return ds

    def to_control(self, names: str | Sequence[str] | None = None
                   ) -> control.TimeResponseData:
        """The named signals as a ``control.TimeResponseData`` (outputs only)."""
        import control

        names = self._names(names)
        return control.TimeResponseData(self.t, np.vstack([self[n] for n in names]),
                                        output_labels=list(names), sysname=self.name or None)

    def plot(self, names: str | Sequence[str], *, ax: Axes | None = None,
             deviation: bool = False, label_prefix: str = "") -> Axes:
        """Plot signals against time, one line each, axes labelled with units.

        Parameters
        ----------
        names : str or sequence of str
            Signals to plot (on one axes; their units should agree).
        ax : matplotlib.axes.Axes, optional
            Where to draw (default a new figure).
        deviation : bool, optional
            Plot each signal minus its initial value.
        label_prefix : str, optional
            Prepended to every legend label (e.g. ``'optimized '``).

        Returns
        -------
        matplotlib.axes.Axes
        """
        import matplotlib.pyplot as plt

        names = self._names(names)
        if ax is None:
            _, ax = plt.subplots()
        for n in names:
            ax.plot(self.t, self.deviation(n) if deviation else self[n],
                    label=f"{label_prefix}{n}")
        units = sorted({self.units.get(n, "") for n in names})
        quantity = names[0] if len(names) == 1 else "value"
        if deviation:
            quantity = f"change of {quantity}"
        ax.set_xlabel("time t (s)")
        ax.set_ylabel(f"{quantity} ({', '.join(u for u in units if u) or '-'})")
        if len(names) > 1 or label_prefix:
            ax.legend()
        return ax

    # ---- files --------------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the response to ``path`` (a ``.npz`` file, suffix added if missing).

        The file holds the arrays ``t``, ``x``, ``u``, ``y`` (and ``p`` when set) and one
        JSON text ``meta`` with the names, units, aliases, stats, name, wall time,
        warnings and the verdict (its ``to_dict()``), so that :meth:`load` needs NumPy
        only and never unpickles. Entries of ``stats`` that JSON cannot hold are written
        as text.

        Returns
        -------
        pathlib.Path
            The file written.

        Raises
        ------
        OSError
            The file cannot be written.

        Examples
        --------
        >>> import numpy as np, tempfile, os
        >>> r = TimeResponse([0.0, 1.0], np.zeros((2, 1)), np.zeros((2, 0)), np.ones((2, 1)),
        ...                  state_names=["q"], input_names=[], output_names=["force"],
        ...                  units={"force": "N"})
        >>> f = r.save(os.path.join(tempfile.mkdtemp(), "run"))
        >>> TimeResponse.load(f).unit("force")
        'N'
        """
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_name(path.name + ".npz")
        verdict = self.verdict
        if verdict is not None and hasattr(verdict, "to_dict"):
            verdict = verdict.to_dict()
        elif verdict is not None and not isinstance(verdict, dict):
            verdict = {"text": str(verdict)}
        meta = {"format": FILE_FORMAT, "version": FILE_VERSION,
                "state_names": list(self.state_names), "input_names": list(self.input_names),
                "output_names": list(self.output_names), "units": self.units,
                "aliases": self.aliases, "stats": self.stats, "name": self.name,
                "wall_time": self.wall_time, "warnings": self.warnings, "verdict": verdict}
        arrays: dict[str, Any] = {"t": self.t, "x": self.x, "u": self.u, "y": self.y,
                                  "meta": np.array(json.dumps(_jsonable(meta)))}
        if self.p is not None:
            arrays["p"] = self.p
        with open(path, "wb") as fh:
            np.savez_compressed(fh, **arrays)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> TimeResponse:
        """Read a response written by :meth:`save`.

        A saved verdict comes back as a :class:`SavedVerdict` (its fields as attributes).

        Raises
        ------
        ParameterError
            ``path`` is missing, not a regular file, or not a saved response (the message
            names the file and what is wrong, never its content).
        """
        path = Path(path)
        if not path.is_file():
            raise ParameterError(f"response file {str(path)!r} not found or not a regular "
                                 "file")
        try:
            with np.load(path, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise ParameterError(f"{str(path)!r} is not a saved response (.npz written by "
                                 f"TimeResponse.save): {type(exc).__name__}") from None
        missing = [k for k in ("t", "x", "u", "y", "meta") if k not in data]
        if missing:
            raise ParameterError(f"{str(path)!r} is not a saved response: no "
                                 f"{', '.join(missing)}")
        try:
            meta = json.loads(str(data["meta"]))
        except ValueError:
            raise ParameterError(f"{str(path)!r}: its 'meta' entry is not JSON") from None
        if not isinstance(meta, dict) or meta.get("format") != FILE_FORMAT:
            raise ParameterError(f"{str(path)!r} is not a saved {FILE_FORMAT}")
        if not isinstance(meta.get("version"), int) or meta["version"] > FILE_VERSION:
            raise ParameterError(f"{str(path)!r} has format version {meta.get('version')!r}; "
                                 f"this version reads up to {FILE_VERSION}")
        verdict = meta.get("verdict")
        return cls(data["t"], data["x"], data["u"], data["y"],
                   state_names=meta.get("state_names", []),
                   input_names=meta.get("input_names", []),
                   output_names=meta.get("output_names", []), units=meta.get("units"),
                   aliases=meta.get("aliases"), stats=meta.get("stats"),
                   verdict=None if verdict is None else SavedVerdict(verdict),
                   wall_time=meta.get("wall_time"), name=meta.get("name", ""),
                   p=data.get("p"), warnings=meta.get("warnings", ()))

    def __repr__(self):
        return (f"TimeResponse({self.name + ', ' if self.name else ''}N={self.t.size}, "
                f"t=[{self.t[0]:g}, {self.t[-1]:g}] s, {len(self.state_names)} states, "
                f"{len(self.input_names)} inputs, {len(self.output_names)} outputs)")


class SavedVerdict:
    """The verdict of a response read back by :meth:`TimeResponse.load`: the saved
    ``to_dict()`` entries as read-only attributes (``valid``, ``reasons`` ... as saved).

    Parameters
    ----------
    fields : mapping
        The saved dictionary.
    """

    def __init__(self, fields: Mapping[str, Any]) -> None:
        object.__setattr__(self, "_fields", dict(fields))

    def __getattr__(self, name):
        try:
            return self._fields[name]
        except KeyError:
            raise AttributeError(f"the saved verdict has no field {name!r}; fields: "
                                 f"{', '.join(self._fields)}") from None

    def __setattr__(self, name, value):
        raise AttributeError("a saved verdict is read-only")

    def to_dict(self) -> dict[str, Any]:
        """The saved fields."""
        return dict(self._fields)

    def __repr__(self):
        return f"SavedVerdict({self._fields!r})"


def _jsonable(obj):
    """``obj`` with numpy scalars/arrays as Python numbers/lists, non-finite floats as
    None and anything else JSON cannot hold as text."""
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)
