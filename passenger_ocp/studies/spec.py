"""Declarative definition of a parameter study: what to vary, what to record.

A :class:`Study` is either a full-factorial *grid* over named parameter values or a
*sample* (:class:`Sample`: Latin hypercube, uniform random, or an explicit list of
cases) over named parameters, plus *fixed* parameter values, the *metrics* to record
and a *seed*. It expands into :class:`Case` objects, each with

* the parameter values passed to ``evaluate(case, seed)``,
* a per-case seed derived from the study seed and the case index only (never from
  worker state), so serial and parallel runs give identical results, and
* a stable key (SHA-256 of the study fingerprint, the case index, its parameter
  values and its seed) under which its result is checkpointed.

Every definition is validated when it is constructed, before any work starts: unknown
parameter names (against an optional ``valid_parameters`` collection), empty grids,
duplicate names and invalid values raise :class:`~passenger_ocp.errors.ParameterError`
naming the offending value.

Seeding scheme (version :data:`SCHEME_VERSION`)
----------------------------------------------
With ``root = numpy.random.SeedSequence(study.seed)`` and
``sampling, per_case = root.spawn(2)``:

* sample points are drawn from ``numpy.random.default_rng(sampling)``;
* case ``i`` (0-based, in C order over the grid or in sample order) gets the seed
  ``per_case.spawn(n_cases)[i]`` reduced to a 63-bit integer (two 32-bit words of
  ``generate_state``), i.e. ``SeedSequence(study.seed, spawn_key=(1, i))``.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import hashlib
import importlib
import itertools
import json
import math
import numbers
import re
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ParameterError

if TYPE_CHECKING:
    import xarray

__all__ = [
    "Study",
    "run_study",
    "make_study",
    "Sample",
    "Case",
    "SAMPLE_METHODS",
    "RESERVED_NAMES",
    "SCHEME_VERSION",
    "case_seed",
    "callable_path",
    "resolve_callable",
    "allow_evaluator",
    "registered_evaluators",
    "evaluator_identity",
    "EVALUATOR_ENTRY_POINTS",
]

#: Version of the seeding and hashing scheme; part of every study fingerprint.
SCHEME_VERSION = 2

#: Sampling methods of :class:`Sample`.
SAMPLE_METHODS = ("lhs", "random", "cases")

#: Names used by the results Dataset; no parameter or metric may use them.
RESERVED_NAMES = frozenset({"case", "status", "error", "case_seed", "case_key", "attempts",
                            "duration_s", "worker"})

_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.\-]*")
_SEED_MASK = (1 << 63) - 1


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------

def _suggest(name, valid):
    close = difflib.get_close_matches(str(name), [str(v) for v in valid], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _unknown(kind, name, valid, where):
    valid = sorted(valid)
    return ParameterError(
        f"unknown {kind} {name!r} in {where}{_suggest(name, valid)}; valid {kind}s are: "
        f"{', '.join(valid) if valid else '(none)'}")


def _check_name(name, *, what):
    if not isinstance(name, str) or not name.isidentifier():
        raise ParameterError(f"{what} name {name!r} must be a string that is a valid Python "
                             "identifier (letters, digits, underscores)")
    if name in RESERVED_NAMES:
        raise ParameterError(f"{what} name {name!r} is reserved for the results; reserved "
                             f"names are: {', '.join(sorted(RESERVED_NAMES))}")
    return name


def _scalar(value, *, where):
    """A JSON-representable scalar: bool, int, finite float or str."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        v = float(value)
        if not math.isfinite(v):
            raise ParameterError(f"{where}: value {value!r} is not finite")
        return v
    if isinstance(value, str):
        return value
    raise ParameterError(f"{where}: value {value!r} of type {type(value).__name__} is not a "
                         "number, string or bool")


def _kind(value):
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, str):
        return "str"
    return "number"


def _pairs(obj, *, what):
    """``(name, value)`` pairs from a mapping or a sequence of pairs (keeps duplicates)."""
    if isinstance(obj, Mapping):
        return list(obj.items())
    if isinstance(obj, (str, bytes)) or not isinstance(obj, Iterable):
        raise ParameterError(f"{what} must be a mapping of name -> value(s) or a sequence of "
                             f"(name, value) pairs, got {obj!r}")
    pairs = []
    for item in obj:
        if not isinstance(item, (tuple, list)) or len(item) != 2:
            raise ParameterError(f"{what}: expected (name, value) pairs, got {item!r}")
        pairs.append((item[0], item[1]))
    return pairs


def _check_unique(names, *, what):
    seen, dup = set(), []
    for n in names:
        if n in seen and n not in dup:
            dup.append(n)
        seen.add(n)
    if dup:
        raise ParameterError(f"duplicate {what} name(s): {', '.join(map(repr, dup))}")


def _dumps(obj):
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _sha256(obj):
    return hashlib.sha256(_dumps(obj).encode()).hexdigest()


def case_seed(study_seed: int, index: int) -> int:
    """Seed of case ``index`` of a study with seed ``study_seed`` (63-bit int).

    Equal to ``SeedSequence(study_seed).spawn(2)[1].spawn(n)[index]`` reduced to an
    integer; it depends on nothing else (not on workers, order of completion or time).

    Parameters
    ----------
    study_seed : int
        Non-negative study seed.
    index : int
        0-based case index.

    Returns
    -------
    int
        A seed in ``[0, 2**63)`` accepted by ``numpy.random.default_rng`` and
        ``random.seed``.
    """
    words = np.random.SeedSequence(study_seed, spawn_key=(1, int(index))).generate_state(
        2, np.uint32)
    return ((int(words[0]) << 32) | int(words[1])) & _SEED_MASK


#: Entry-point group through which installed packages offer evaluate functions
#: (``name = "module:function"``); they are allowed like the package's own.
EVALUATOR_ENTRY_POINTS = "passenger_ocp.evaluators"

_ALLOWED: set[str] = set()  # 'module:qualname' allowed in this process (allow_evaluator)


def allow_evaluator(*paths: str) -> None:
    """Allow ``'module:function'`` evaluate paths in study definitions of this process.

    A study file or dictionary names its evaluate function as a string; only the
    package's own evaluators (:data:`passenger_ocp.studies.evaluators.EVALUATORS`, by
    name or path), evaluators registered under the entry-point group
    :data:`EVALUATOR_ENTRY_POINTS` and paths allowed here are imported -- a
    configuration never runs code it was not explicitly allowed to
    (``passenger-ocp study --allow-evaluator module:function``). Passing the function
    object itself to :class:`Study` needs no allowance.

    Parameters
    ----------
    *paths : str
        ``'module:function'`` paths.
    """
    for path in paths:
        _split_path(path)
        _ALLOWED.add(path)


def _split_path(path):
    if not isinstance(path, str) or path.count(":") != 1:
        raise ParameterError(f"evaluate must be given as 'module:function' or the name of a "
                             f"registered evaluator, got {path!r}")
    module_name, qualname = path.split(":")
    if not module_name or not qualname:
        raise ParameterError(f"evaluate must be given as 'module:function', got {path!r}")
    return module_name, qualname


def registered_evaluators() -> dict[str, str]:
    """``{name: 'module:function'}`` of the evaluators a study file may name without an
    allowance: the package's own and the entry-point group's."""
    from . import evaluators

    out = {name: f"{fn.__module__}:{fn.__qualname__}"
           for name, fn in evaluators.EVALUATORS.items()}
    try:
        import importlib.metadata as md

        for ep in md.entry_points(group=EVALUATOR_ENTRY_POINTS):
            out.setdefault(ep.name, ep.value.replace(" ", ""))
    except Exception:  # noqa: BLE001 - broken distribution metadata: no extra evaluators
        pass
    return out


def _import_without_cwd(module_name):
    """Import a module without searching the current directory unless the user put it
    on PYTHONPATH explicitly."""
    import os
    import sys

    explicit = {os.path.abspath(p) for p in os.environ.get("PYTHONPATH", "").split(os.pathsep)
                if p}
    cwd = os.path.abspath(os.getcwd())
    saved = list(sys.path)
    sys.path[:] = [p for p in sys.path
                   if not ((p in ("", ".") or os.path.abspath(p) == cwd)
                           and os.path.abspath(p or ".") not in explicit)]
    try:
        return importlib.import_module(module_name)
    finally:
        sys.path[:] = saved


def resolve_callable(path: str) -> Callable[..., Any]:
    """The evaluate function named by ``path`` (a registered name or ``'module:function'``).

    Only registered evaluators (:func:`registered_evaluators`) and paths allowed by
    :func:`allow_evaluator` are imported; the current directory is not searched unless
    it is on ``PYTHONPATH``.

    Parameters
    ----------
    path : str
        A registered name (``'seat_hump'``) or ``module:qualified_name``.

    Returns
    -------
    callable

    Raises
    ------
    ParameterError
        If the path is malformed or not allowed, the module cannot be imported or the
        attribute is not a callable.
    """
    registry = registered_evaluators()
    if isinstance(path, str) and path in registry:
        path = registry[path]
    module_name, qualname = _split_path(path)
    if path not in _ALLOWED and path not in registry.values():
        raise ParameterError(
            f"evaluate {path!r} is not an allowed evaluator: a study configuration only runs "
            f"the package's evaluators ({', '.join(sorted(registry))}) or functions allowed "
            f"explicitly (passenger-ocp study --allow-evaluator {path}, or "
            "passenger_ocp.studies.allow_evaluator)")
    try:
        obj = _import_without_cwd(module_name)
    except ImportError as exc:
        raise ParameterError(f"evaluate {path!r}: cannot import module {module_name!r}: "
                             f"{exc}") from exc
    for part in qualname.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            public = sorted(n for n in dir(obj) if not n.startswith("_"))
            raise ParameterError(f"evaluate {path!r}: {part!r} not found{_suggest(part, public)}"
                                 f"; available names are: {', '.join(public)}") from None
    if not callable(obj):
        raise ParameterError(f"evaluate {path!r} is not callable (got {type(obj).__name__})")
    return obj


@functools.lru_cache(maxsize=64)
def _file_sha256(filename, mtime_ns, size):
    with open(filename, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def _tree_sha256(directory):
    h = hashlib.sha256()
    import os

    for root, dirs, files in os.walk(directory):
        dirs[:] = sorted(d for d in dirs if not d.startswith((".", "__pycache__")))
        for f in sorted(files):
            if f.endswith(".py"):
                full = os.path.join(root, f)
                st = os.stat(full)
                h.update(os.path.relpath(full, directory).encode())
                h.update(_file_sha256(full, st.st_mtime_ns, st.st_size).encode())
    return h.hexdigest()


def evaluator_identity(fn: Callable[..., Any]) -> dict[str, str]:
    """What identifies the code of an evaluate function in checkpoint keys.

    Returns
    -------
    dict
        ``path`` (``'module:qualname'``), ``source_sha256`` (SHA-256 of the source of
        the function's module file; for the package's own evaluators, of every Python
        source file of ``passenger_ocp`` and ``vehicle``, so that any change of the model
        invalidates the checkpoints) and ``package_version``.
    """
    import inspect
    import os

    from .. import __version__

    path = callable_path(fn)
    module = inspect.getmodule(fn)
    filename = getattr(module, "__file__", None)
    if fn.__module__.split(".")[0] in ("passenger_ocp", "vehicle"):
        pkg = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        import vehicle

        digest = hashlib.sha256((_tree_sha256(pkg) + _tree_sha256(
            os.path.dirname(os.path.abspath(vehicle.__file__)))).encode()).hexdigest()
    elif filename and os.path.isfile(filename):
        st = os.stat(filename)
        digest = _file_sha256(os.path.abspath(filename), st.st_mtime_ns, st.st_size)
    else:
        try:
            digest = hashlib.sha256(inspect.getsource(fn).encode()).hexdigest()
        except (OSError, TypeError):
            digest = "unknown"
    return {"path": path, "source_sha256": digest, "package_version": __version__}


def callable_path(fn: Callable[..., Any]) -> str:
    """The ``'module:qualname'`` of a module-level callable, checked to import back.

    Parameters
    ----------
    fn : callable

    Returns
    -------
    str

    Raises
    ------
    ParameterError
        For lambdas, closures, ``functools.partial`` objects and anything else that
        cannot be imported back by name (and so cannot identify a study or be sent to
        workers by reference). Functions of ``__main__`` are accepted (Dask pickles
        them by value).
    """
    module = getattr(fn, "__module__", None)
    qualname = getattr(fn, "__qualname__", None)
    if not callable(fn) or not module or not qualname or "<" in qualname:
        raise ParameterError(
            f"evaluate must be a module-level function importable by name (picklable), got "
            f"{fn!r}; lambdas, closures and partial objects are not accepted")
    path = f"{module}:{qualname}"
    if module != "__main__":
        import sys

        resolved = sys.modules.get(module)
        for part in qualname.split("."):
            resolved = getattr(resolved, part, None)
        if resolved is not fn:
            raise ParameterError(f"evaluate {fn!r}: {path!r} imports a different object; "
                                 "define the function at module level")
    return path


# --------------------------------------------------------------------------------------
# Sample
# --------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, kw_only=True)
class Sample:
    """A sampled design: Latin hypercube or random points over ranges, or explicit cases.

    Prefer the constructors :meth:`latin_hypercube`, :meth:`random` and
    :meth:`from_cases`. Points are drawn from the study seed (see the module docstring).

    Parameters
    ----------
    method : {'lhs', 'random', 'cases'}
        Latin hypercube (one point in each of ``n`` equal strata of every parameter),
        independent uniform draws, or an explicit list of cases.
    n : int
        Number of points (``'lhs'``/``'random'``); for ``'cases'`` it is set to the
        number of cases.
    ranges : mapping or sequence of (name, (low, high))
        Ranges of the sampled parameters, in order (the order fixes which random stream
        a parameter gets). ``low < high``, both finite.
    log : sequence of str
        Parameters sampled uniformly in ``log`` (need ``low > 0``).
    cases : sequence of mapping
        Explicit cases (``'cases'`` only); every case must set the same parameters.
    """

    method: str
    n: int = 0
    ranges: tuple[tuple[str, float, float], ...] = ()
    log: tuple[str, ...] = ()
    cases: tuple[tuple[tuple[str, Any], ...], ...] = ()

    def __post_init__(self):
        if self.method not in SAMPLE_METHODS:
            raise ParameterError(f"unknown sample method {self.method!r}; valid methods are: "
                                 f"{', '.join(SAMPLE_METHODS)}")
        if self.method == "cases":
            self._init_cases()
        else:
            self._init_ranges()

    def _init_cases(self):
        if self.ranges or self.log:
            raise ParameterError("a sample of method 'cases' takes no ranges or log")
        if isinstance(self.cases, (Mapping, str, bytes)) or not isinstance(self.cases, Iterable):
            raise ParameterError(f"cases must be a sequence of mappings, got {self.cases!r}")
        cases = []
        names = None
        for i, case in enumerate(self.cases):
            pairs = _pairs(case, what=f"sample case {i}")
            for name, _ in pairs:
                _check_name(name, what="parameter")
            _check_unique([n for n, _ in pairs], what=f"parameter (sample case {i})")
            pairs = tuple((n, _scalar(v, where=f"sample case {i}, parameter {n!r}"))
                          for n, v in pairs)
            keys = [n for n, _ in pairs]
            if names is None:
                names = keys
            elif set(keys) != set(names):
                missing = sorted(set(names) - set(keys))
                extra = sorted(set(keys) - set(names))
                raise ParameterError(
                    f"sample case {i} sets different parameters than case 0 (missing "
                    f"{missing}, extra {extra}); every case must set: {', '.join(names)}")
            cases.append(tuple((n, dict(pairs)[n]) for n in names))
        if not cases:
            raise ParameterError("a sample of method 'cases' needs at least one case")
        if not names:
            raise ParameterError("sample cases must set at least one parameter")
        if self.n not in (0, len(cases)):
            raise ParameterError(f"n={self.n!r} does not match the {len(cases)} explicit cases")
        object.__setattr__(self, "cases", tuple(cases))
        object.__setattr__(self, "n", len(cases))

    def _init_ranges(self):
        if self.cases:
            raise ParameterError(f"a sample of method {self.method!r} takes no explicit cases")
        if isinstance(self.n, bool) or not isinstance(self.n, numbers.Integral) or self.n < 1:
            raise ParameterError(f"sample size n must be a positive integer, got {self.n!r}")
        ranges = []
        for item in (self.ranges.items() if isinstance(self.ranges, Mapping) else self.ranges):
            if not isinstance(item, (tuple, list)) or len(item) not in (2, 3):
                raise ParameterError(f"sample ranges: expected (name, (low, high)) entries, "
                                     f"got {item!r}")
            if len(item) == 2:
                name, bounds = item
            else:
                name, bounds = item[0], item[1:]
            _check_name(name, what="parameter")
            if isinstance(bounds, (str, bytes)) or not isinstance(bounds, Iterable):
                raise ParameterError(f"range of {name!r} must be (low, high), got {bounds!r}")
            bounds = list(bounds)
            if len(bounds) != 2:
                raise ParameterError(f"range of {name!r} must be (low, high), got {bounds!r}")
            lo, hi = (_scalar(b, where=f"range of {name!r}") for b in bounds)
            if isinstance(lo, (str, bool)) or isinstance(hi, (str, bool)):
                raise ParameterError(f"range of {name!r} must be numeric, got {bounds!r}")
            if not lo < hi:
                raise ParameterError(f"range of {name!r} must have low < high, got {bounds!r}")
            ranges.append((name, float(lo), float(hi)))
        if not ranges:
            raise ParameterError(f"a sample of method {self.method!r} needs at least one range")
        names = [r[0] for r in ranges]
        _check_unique(names, what="parameter")
        if isinstance(self.log, str):
            raise ParameterError(f"log must be a sequence of parameter names, got the string "
                                 f"{self.log!r}")
        log = tuple(self.log)
        for name in log:
            if name not in names:
                raise _unknown("parameter", name, names, "sample log")
            lo = dict((r[0], r[1]) for r in ranges)[name]
            if lo <= 0:
                raise ParameterError(f"log-sampled parameter {name!r} needs low > 0, got {lo!r}")
        _check_unique(log, what="log parameter")
        object.__setattr__(self, "ranges", tuple(ranges))
        object.__setattr__(self, "log", log)
        object.__setattr__(self, "n", int(self.n))

    # ---- constructors ---------------------------------------------------------------
    @classmethod
    def latin_hypercube(cls,
                        ranges: (Mapping[str, Sequence[float]]
                                 | Sequence[tuple[str, Sequence[float]]]),
                        *, n: int, log: Iterable[str] = ()) -> Sample:
        """Latin hypercube sample of ``n`` points.

        Parameters
        ----------
        ranges : mapping or sequence of (name, (low, high))
            Parameter ranges, in order.
        n : int
            Number of points.
        log : sequence of str, optional
            Parameters sampled uniformly in log.

        Returns
        -------
        Sample
        """
        return cls(method="lhs", n=n, ranges=ranges, log=tuple(log))

    @classmethod
    def random(cls, ranges: Mapping[str, Sequence[float]] | Sequence[tuple[str, Sequence[float]]],
               *, n: int, log: Iterable[str] = ()) -> Sample:
        """Independent uniform sample of ``n`` points (see :meth:`latin_hypercube`).

        Returns
        -------
        Sample
        """
        return cls(method="random", n=n, ranges=ranges, log=tuple(log))

    @classmethod
    def from_cases(cls, cases: Iterable[Mapping[str, Any]]) -> Sample:
        """An explicit list of cases, each a mapping ``{parameter: value}``.

        Returns
        -------
        Sample
        """
        return cls(method="cases", cases=tuple(cases))

    # ---- queries --------------------------------------------------------------------
    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the sampled parameters, in order (tuple of str)."""
        if self.method == "cases":
            return tuple(n for n, _ in self.cases[0])
        return tuple(r[0] for r in self.ranges)

    def points(self, rng: np.random.Generator) -> list[tuple[tuple[str, Any], ...]]:
        """The sample points as tuples of ``(name, value)`` pairs.

        Parameters
        ----------
        rng : numpy.random.Generator
            Generator of the sampling stream (unused for explicit cases).

        Returns
        -------
        list of tuple
        """
        if self.method == "cases":
            return list(self.cases)
        n, d = self.n, len(self.ranges)
        if self.method == "lhs":
            u = np.empty((n, d))
            for j in range(d):
                u[:, j] = (rng.permutation(n) + rng.random(n)) / n
        else:
            u = rng.random((n, d))
        cols = []
        for j, (name, lo, hi) in enumerate(self.ranges):
            if name in self.log:
                col = np.exp(math.log(lo) + u[:, j] * (math.log(hi) - math.log(lo)))
            else:
                col = lo + u[:, j] * (hi - lo)
            cols.append(np.clip(col, lo, hi))
        names = self.parameter_names
        return [tuple(zip(names, map(float, row))) for row in zip(*cols)]

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict (inverse of :meth:`from_dict`)."""
        if self.method == "cases":
            return {"method": "cases", "cases": [dict(c) for c in self.cases]}
        out = {"method": self.method, "n": self.n,
               "ranges": {name: [lo, hi] for name, lo, hi in self.ranges}}
        if self.log:
            out["log"] = list(self.log)
        return out

    def _canonical(self):
        if self.method == "cases":
            return {"method": "cases", "cases": [[list(p) for p in c] for c in self.cases]}
        return {"method": self.method, "n": self.n, "ranges": [list(r) for r in self.ranges],
                "log": sorted(self.log)}

    @classmethod
    def from_dict(cls, data: Sample | Mapping[str, Any]) -> Sample:
        """Build from ``{'method': ..., 'n': ..., 'ranges': {...}, 'log': [...]}`` or
        ``{'method': 'cases', 'cases': [...]}``; unknown keys raise ParameterError.

        Returns
        -------
        Sample
        """
        if isinstance(data, Sample):
            return data
        if not isinstance(data, Mapping):
            raise ParameterError(f"sample must be a Sample or a mapping, got {data!r}")
        valid = ("method", "n", "ranges", "log", "cases")
        for key in data:
            if key not in valid:
                raise _unknown("sample key", key, valid, "sample definition")
        if "method" not in data:
            raise ParameterError(f"sample definition needs a 'method' ({', '.join(SAMPLE_METHODS)})")
        kw = dict(data)
        if "cases" in kw:
            kw["cases"] = tuple(kw["cases"])
        if "log" in kw:
            if isinstance(kw["log"], str):
                raise ParameterError(f"sample log must be a list of names, got {kw['log']!r}")
            kw["log"] = tuple(kw["log"])
        return cls(**kw)


# --------------------------------------------------------------------------------------
# Case
# --------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True, kw_only=True)
class Case:
    """One case of a study.

    Parameters
    ----------
    index : int
        0-based position (C order over the grid, or sample order).
    params : tuple of (str, value)
        Values of the varied parameters, in design order.
    fixed : tuple of (str, value)
        The study's fixed parameter values.
    seed : int
        Per-case seed (see :func:`case_seed`).
    key : str
        Checkpoint key: hex SHA-256 prefix of study fingerprint, index, params and seed.
    """

    index: int
    params: tuple[tuple[str, Any], ...]
    fixed: tuple[tuple[str, Any], ...]
    seed: int
    key: str

    @property
    def parameters(self) -> dict[str, Any]:
        """The varied parameter values as a new dict."""
        return dict(self.params)

    @property
    def arguments(self) -> dict[str, Any]:
        """The dict passed to ``evaluate``: fixed values updated with the varied ones."""
        return {**dict(self.fixed), **dict(self.params)}


# --------------------------------------------------------------------------------------
# Study
# --------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Study:
    """A parameter study: a grid or a sample over named parameters and the metrics to record.

    Parameters
    ----------
    name : str
        Name (letters, digits, ``_ . -``; used for checkpoint directories and task keys).
    evaluate : callable or str
        ``evaluate(case: dict, seed: int) -> Mapping[str, float | numpy.ndarray]``, a
        module-level (picklable by reference) function, or its ``'module:function'`` path.
        It receives the fixed values updated with the case's values and the per-case
        seed, and must return every metric (extra keys are ignored).
    metrics : sequence of str
        Names of the metrics to record (data variables of the results).
    grid : mapping or sequence of (name, values), optional
        Full-factorial grid: ``{'k_seat': [...], 'speed': [...]}``; dims of the results
        follow this order. Exactly one of ``grid`` and ``sample``.
    sample : Sample or mapping, optional
        A sampled design (:class:`Sample` or its :meth:`Sample.to_dict` form).
    fixed : mapping, optional
        Parameter values common to every case (numbers, strings or bools).
    seed : int, optional
        Non-negative study seed (sample points and per-case seeds derive from it).
    description : str, optional
        Free text stored with the results.
    valid_parameters : collection of str, optional
        If given (e.g. by the model), every grid, sample and fixed name must be in it.
        Not part of the study's identity.

    Raises
    ------
    ParameterError
        On any invalid definition (unknown, duplicate or reserved names, empty grid or
        value list, non-finite values, bad seed, bad evaluate).
    TypeError
        On unknown keyword arguments.

    Notes
    -----
    The *fingerprint* hashes everything that determines results (evaluate path, the
    evaluator's source hash and the package version (:func:`evaluator_identity`),
    design, fixed values, metric names, seed, scheme version), not the name or
    description; every case key derives from it, so checkpoints written by other code
    are never reused.
    """

    name: str
    evaluate: Callable[[dict, int], Mapping[str, Any]] | str
    _: dataclasses.KW_ONLY
    metrics: tuple[str, ...]
    grid: tuple[tuple[str, tuple[Any, ...]], ...] | None = None
    sample: Sample | None = None
    fixed: tuple[tuple[str, Any], ...] = ()
    seed: int = 0
    description: str = ""
    valid_parameters: tuple[str, ...] | None = dataclasses.field(
        default=None, compare=False, repr=False)

    def __post_init__(self):
        setattr_ = functools.partial(object.__setattr__, self)
        if not isinstance(self.name, str) or not _NAME_RE.fullmatch(self.name):
            raise ParameterError(f"study name {self.name!r} must be a non-empty string of "
                                 "letters, digits, '_', '.' and '-' (starting with a letter or "
                                 "digit)")
        if not isinstance(self.description, str):
            raise ParameterError(f"description must be a string, got {self.description!r}")
        # evaluate
        fn = resolve_callable(self.evaluate) if isinstance(self.evaluate, str) else self.evaluate
        callable_path(fn)
        setattr_("evaluate", fn)
        # metrics
        if isinstance(self.metrics, str):
            raise ParameterError(f"metrics must be a sequence of names, got the string "
                                 f"{self.metrics!r}; use ({self.metrics!r},)")
        metrics = tuple(self.metrics)
        if not metrics:
            raise ParameterError("a study needs at least one metric")
        for m in metrics:
            _check_name(m, what="metric")
        _check_unique(metrics, what="metric")
        setattr_("metrics", metrics)
        # design
        if (self.grid is None) == (self.sample is None):
            raise ParameterError("a study needs exactly one of grid= and sample=")
        if self.grid is not None:
            setattr_("grid", self._normalize_grid(self.grid))
            design = [n for n, _ in self.grid]
        else:
            setattr_("sample", Sample.from_dict(self.sample))
            design = list(self.sample.parameter_names)
        # fixed
        fixed = _pairs(self.fixed, what="fixed")
        for n, _ in fixed:
            _check_name(n, what="parameter")
        _check_unique([n for n, _ in fixed], what="fixed parameter")
        fixed = tuple(sorted((n, _scalar(v, where=f"fixed parameter {n!r}")) for n, v in fixed))
        setattr_("fixed", fixed)
        both = sorted(set(design) & {n for n, _ in fixed})
        if both:
            raise ParameterError(f"parameter(s) {both} are both varied and fixed; give each "
                                 "parameter once")
        clash = sorted(set(metrics) & (set(design) | {n for n, _ in fixed}))
        if clash:
            raise ParameterError(f"name(s) {clash} are used both as parameter and metric")
        # valid parameters
        if self.valid_parameters is not None:
            if isinstance(self.valid_parameters, str):
                raise ParameterError("valid_parameters must be a collection of names, got the "
                                     f"string {self.valid_parameters!r}")
            valid = tuple(sorted(set(map(str, self.valid_parameters))))
            setattr_("valid_parameters", valid)
            where = "grid" if self.grid is not None else "sample"
            for n in design:
                if n not in valid:
                    raise _unknown("parameter", n, valid, where)
            for n, _ in fixed:
                if n not in valid:
                    raise _unknown("parameter", n, valid, "fixed")
        # seed
        if (isinstance(self.seed, bool) or not isinstance(self.seed, numbers.Integral)
                or self.seed < 0):
            raise ParameterError(f"seed must be a non-negative integer, got {self.seed!r}")
        setattr_("seed", int(self.seed))

    @staticmethod
    def _normalize_grid(grid):
        pairs = _pairs(grid, what="grid")
        if not pairs:
            raise ParameterError("empty grid: give at least one parameter with values")
        for n, _ in pairs:
            _check_name(n, what="parameter")
        _check_unique([n for n, _ in pairs], what="grid parameter")
        out = []
        for name, values in pairs:
            if isinstance(values, np.ndarray):
                if values.ndim != 1:
                    raise ParameterError(f"grid values of {name!r} must be 1-D, got shape "
                                         f"{values.shape}")
                values = values.tolist()
            if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
                raise ParameterError(f"grid values of {name!r} must be a sequence of values, "
                                     f"got {values!r}")
            vals = tuple(_scalar(v, where=f"grid parameter {name!r}") for v in values)
            if not vals:
                raise ParameterError(f"empty grid: parameter {name!r} has no values")
            kinds = {_kind(v) for v in vals}
            if len(kinds) > 1:
                raise ParameterError(f"grid values of {name!r} mix {' and '.join(sorted(kinds))}: "
                                     f"{list(vals)}")
            dup = [v for i, v in enumerate(vals) if v in vals[:i]]
            if dup:
                raise ParameterError(f"grid parameter {name!r} has duplicate value(s) {dup}")
            out.append((name, vals))
        return tuple(out)

    # ---- derived -----------------------------------------------------------------------
    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the varied parameters in design order (tuple of str)."""
        if self.grid is not None:
            return tuple(n for n, _ in self.grid)
        return self.sample.parameter_names

    @property
    def dims(self) -> tuple[str, ...]:
        """Dimensions of the results: the grid parameters, or ``('case',)``."""
        return self.parameter_names if self.grid is not None else ("case",)

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the results over :attr:`dims` (tuple of int)."""
        if self.grid is not None:
            return tuple(len(v) for _, v in self.grid)
        return (self.sample.n,)

    @property
    def n_cases(self) -> int:
        """Number of cases (int)."""
        return math.prod(self.shape)

    @property
    def evaluate_path(self) -> str:
        """``'module:function'`` of :attr:`evaluate`."""
        return callable_path(self.evaluate)

    @functools.cached_property
    def fingerprint(self) -> str:
        """Hex SHA-256 of everything that determines the results (see class Notes)."""
        design = ({"grid": [[n, list(v)] for n, v in self.grid]} if self.grid is not None
                  else {"sample": self.sample._canonical()})
        return _sha256({"scheme": SCHEME_VERSION, "evaluate": self.evaluate_path,
                        "evaluator": self.evaluator_identity,
                        "design": design, "fixed": [list(p) for p in self.fixed],
                        "metrics": sorted(self.metrics), "seed": self.seed})

    @functools.cached_property
    def evaluator_identity(self) -> dict[str, str]:
        """:func:`evaluator_identity` of :attr:`evaluate` (part of the fingerprint)."""
        return evaluator_identity(self.evaluate)

    @functools.cached_property
    def _cases(self):
        if self.grid is not None:
            names = self.parameter_names
            points = [tuple(zip(names, combo))
                      for combo in itertools.product(*(v for _, v in self.grid))]
        else:
            sampling = np.random.SeedSequence(self.seed, spawn_key=(0,))
            points = self.sample.points(np.random.default_rng(sampling))
        fp = self.fingerprint
        out = []
        for i, p in enumerate(points):
            seed = case_seed(self.seed, i)
            key = _sha256({"study": fp, "index": i, "params": [list(x) for x in p],
                           "seed": seed})[:32]
            out.append(Case(index=i, params=p, fixed=self.fixed, seed=seed, key=key))
        return tuple(out)

    def cases(self) -> tuple[Case, ...]:
        """All cases in index order.

        Returns
        -------
        tuple of Case
        """
        return self._cases

    # ---- serialisation ---------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly definition (inverse of :meth:`from_dict`; no valid_parameters)."""
        out = {"scheme": SCHEME_VERSION, "name": self.name, "description": self.description,
               "evaluate": self.evaluate_path, "metrics": list(self.metrics), "seed": self.seed}
        if self.grid is not None:
            out["grid"] = {n: list(v) for n, v in self.grid}
        else:
            out["sample"] = self.sample.to_dict()
        out["fixed"] = dict(self.fixed)
        return out

    def to_json(self) -> str:
        """The definition as a JSON string (see :meth:`to_dict`)."""
        return json.dumps(self.to_dict(), allow_nan=False)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *,
                  valid_parameters: Collection[str] | None = None) -> Study:
        """Build a study from :meth:`to_dict` output (or a TOML table of the same keys).

        Parameters
        ----------
        data : mapping
            Keys ``name, evaluate, metrics`` and ``grid`` or ``sample``; optional
            ``fixed, seed, description, scheme``. Unknown keys raise ParameterError.
        valid_parameters : collection of str, optional
            See :class:`Study`.

        Returns
        -------
        Study
        """
        if not isinstance(data, Mapping):
            raise ParameterError(f"a study definition must be a mapping, got {data!r}")
        valid = ("scheme", "name", "description", "evaluate", "metrics", "grid", "sample",
                 "fixed", "seed")
        for key in data:
            if key not in valid:
                raise _unknown("study key", key, valid, "study definition")
        for key in ("name", "evaluate", "metrics"):
            if key not in data:
                raise ParameterError(f"study definition misses {key!r}")
        scheme = data.get("scheme", SCHEME_VERSION)
        if scheme != SCHEME_VERSION:
            raise ParameterError(f"study definition has scheme {scheme!r}; this version of "
                                 f"passenger_ocp reads scheme {SCHEME_VERSION}")
        kw = {k: v for k, v in data.items() if k not in ("scheme", "name", "evaluate")}
        if "metrics" in kw and not isinstance(kw["metrics"], str):
            kw["metrics"] = tuple(kw["metrics"])
        return cls(data["name"], data["evaluate"], valid_parameters=valid_parameters, **kw)

    @classmethod
    def from_json(cls, text: str, *, valid_parameters: Collection[str] | None = None) -> Study:
        """Inverse of :meth:`to_json` (e.g. from a results file's ``study_definition``).

        Returns
        -------
        Study
        """
        return cls.from_dict(json.loads(text), valid_parameters=valid_parameters)

    @property
    def scheme(self) -> int:
        """The seeding scheme version (:data:`SCHEME_VERSION`)."""
        return SCHEME_VERSION

    # ---- running ----------------------------------------------------------------------
    def run(self, **options: Any) -> xarray.Dataset:
        """Run every case not yet checkpointed and return all results; the keyword options
        are those of :func:`passenger_ocp.studies.runner.execute` (checkpoints, Dask,
        timeouts, retries, output file).

        Returns
        -------
        xarray.Dataset
        """
        from .runner import execute

        return execute(self, **options)


def run_study(study: Study, **options: Any) -> xarray.Dataset:
    """Run ``study`` (a :class:`Study`): :meth:`Study.run`.

    Raises
    ------
    ParameterError
        ``study`` is not a :class:`Study`.
    """
    if not isinstance(study, Study):
        raise ParameterError(f"expected a Study, got {type(study).__name__}")
    return study.run(**options)


def make_study(name: str, evaluate: str | Callable[[dict, int], Mapping[str, Any]], *,
               metrics: Sequence[str] | None = None, **options: Any) -> Study:
    """A :class:`Study` of one of the package's evaluators
    (:data:`passenger_ocp.studies.evaluators.EVALUATORS`).

    Parameters
    ----------
    name : str
        Study name.
    evaluate : str or callable
        An evaluator of :data:`~passenger_ocp.studies.evaluators.EVALUATORS` (by name or
        the function).
    metrics : sequence of str, optional, keyword-only
        Default: every metric (:data:`~passenger_ocp.studies.evaluators.METRICS`).
    **options
        ``grid``, ``sample``, ``fixed``, ``seed``, ``description`` of :class:`Study`.

    Returns
    -------
    Study
        With ``valid_parameters`` set: unknown parameter names raise
        :class:`~passenger_ocp.errors.ParameterError` here, before any work.
    """
    from . import evaluators

    metrics = evaluators.METRICS if metrics is None else metrics
    fn = evaluators.EVALUATORS.get(evaluate) if isinstance(evaluate, str) else evaluate
    if fn is None or fn not in evaluators.EVALUATORS.values():
        raise ParameterError(f"evaluate must be one of {', '.join(evaluators.EVALUATORS)} (or "
                             f"the function), got {evaluate!r}")
    bad = sorted(set(metrics) - set(evaluators.METRICS))
    if bad:
        raise ParameterError(f"unknown metric(s) {bad}; valid metrics are: "
                             f"{', '.join(evaluators.METRICS)}")
    return Study(name, fn, metrics=tuple(metrics), valid_parameters=fn.valid_parameters,
                 **options)
