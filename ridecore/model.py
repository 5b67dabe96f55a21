"""The one model protocol: what the passenger, the half-car and the coupled model share.

A :class:`DynamicModel` is a CasADi system ``xdot = f(x, u, p)``, ``y = h(x, u, p)`` with
named states, inputs, outputs and parameters. Subclasses set, in their constructor:

``name``
    A short label.
``state_names``, ``input_names``, ``output_names``, ``p_names``
    Tuples of str (instance attributes: an extended model has more of them).
``units``
    ``{name: unit}`` for states, inputs, outputs and parameters.
``p``
    The numeric nominal parameter vector (numpy).
``dynamics``, ``outputs``
    ``casadi.Function`` ``(x, u, p) -> (xdot)`` and ``(x, u, p) -> (y)``, exact form.
``dynamics_smooth``, ``outputs_smooth``
    The forms for gradient-based solvers (the exact ones where nothing is smoothed).

and implement :meth:`equilibrium` and :meth:`simulate` (returning
:class:`ridecore.response.TimeResponse`). The base class provides the rest: sizes, name
look-ups, parameter-vector validation, numeric evaluation, exact Jacobians, python-control
operating points and linearizations.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .errors import InputShapeError, ParameterError, SignalError
from .response import TimeResponse

if TYPE_CHECKING:
    import control

__all__ = ["DynamicModel", "EquilibriumPoint", "NamedSizes", "finite_number"]


class EquilibriumPoint:
    """A steady operating point of a model: state, input, outputs and residual.

    Parameters
    ----------
    x : array_like, shape (nx,)
        State at the point.
    u : array_like, shape (nu,)
        Input at the point.
    residual : float
        ``max |xdot|`` there (the model's mixed units).
    outputs : mapping
        Every output by name.
    iterations : int, optional
        Iterations the solver used.
    state_names : sequence of str, optional
        Names of ``x`` (for :meth:`state`).
    """

    def __init__(self, x: ArrayLike, u: ArrayLike, residual: float,
                 outputs: Mapping[str, float], iterations: int = 0,
                 state_names: Sequence[str] = ()) -> None:
        self.x = np.asarray(x, dtype=float).ravel()
        self.u = np.asarray(u, dtype=float).ravel()
        self.residual = float(residual)
        self.outputs = dict(outputs)
        self.iterations = int(iterations)
        self._state_names = tuple(state_names)

    def state(self, name: str) -> float:
        """Value of state ``name`` at the point.

        Raises
        ------
        SignalError
            Unknown state name (the message lists the valid ones).
        """
        try:
            return float(self.x[self._state_names.index(name)])
        except ValueError:
            raise SignalError(f"unknown state {name!r}; valid states: "
                              f"{', '.join(self._state_names)}") from None

    def __repr__(self):
        return (f"{type(self).__name__}(residual={self.residual:.2e}, "
                f"iterations={self.iterations})")


def _index(names, name, kind, aliases=None):
    if aliases and name in aliases:
        name = aliases[name]
    try:
        return names.index(name)
    except (ValueError, TypeError):
        raise SignalError(f"unknown {kind} {name!r}; valid {kind}s: {', '.join(names)}") from None


class NamedSizes:
    """``nx``, ``nu`` and ``np`` from the name tuples ``state_names``, ``input_names`` and
    ``p_names`` (shared by the models and the optimal-control plants)."""

    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    p_names: tuple[str, ...]

    @property
    def nx(self) -> int:
        """Number of states."""
        return len(self.state_names)

    @property
    def nu(self) -> int:
        """Number of inputs."""
        return len(self.input_names)

    @property
    def np(self) -> int:
        """Number of parameters."""
        return len(self.p_names)


class DynamicModel(NamedSizes):
    """Base class of the CasADi models (see the module docstring for the protocol)."""

    name = "model"
    state_names: tuple = ()
    input_names: tuple = ()
    output_names: tuple = ()
    p_names: tuple = ()
    #: ``{unprefixed name: full name}`` accepted by the signal look-ups (coupled models).
    aliases: dict = {}
    #: The same for parameter names.
    p_aliases: dict = {}
    # set by the subclasses' constructors (see the module docstring)
    p: np.ndarray
    dynamics: ca.Function
    outputs: ca.Function
    dynamics_smooth: ca.Function
    outputs_smooth: ca.Function

    # ---- sizes and names ------------------------------------------------------------
    @property
    def ny(self) -> int:
        """Number of outputs."""
        return len(self.output_names)

    def state_index(self, name: str) -> int:
        """Index of state ``name`` in ``x`` (SignalError lists the valid names)."""
        return _index(self.state_names, name, "state", self.aliases)

    def input_index(self, name: str) -> int:
        """Index of input ``name`` in ``u`` (SignalError lists the valid names)."""
        return _index(self.input_names, name, "input", self.aliases)

    def output_index(self, name: str) -> int:
        """Index of output ``name`` in ``y`` (SignalError lists the valid names)."""
        return _index(self.output_names, name, "output", self.aliases)

    def parameter_index(self, name: str) -> int:
        """Index of parameter ``name`` in ``p`` (ParameterError lists the valid names)."""
        if name in self.p_aliases:
            name = self.p_aliases[name]
        try:
            return self.p_names.index(name)
        except (ValueError, TypeError):
            raise ParameterError(f"unknown parameter {name!r}; valid parameters: "
                                 f"{', '.join(self.p_names)}") from None

    # ---- vectors ------------------------------------------------------------------------
    def validate_p(self, p: ArrayLike | None = None) -> np.ndarray:
        """The parameter vector as a finite float array of length :attr:`np`.

        Parameters
        ----------
        p : array_like, optional
            Default :attr:`p`.

        Raises
        ------
        InputShapeError
            Wrong length or non-numeric entries.
        ParameterError
            A non-finite entry (named).
        """
        if p is None:
            return np.asarray(self.p, dtype=float)
        try:
            arr = np.asarray(p, dtype=float).ravel()
        except (TypeError, ValueError):
            raise InputShapeError(f"p must be a numeric vector of {self.np} parameters "
                                  f"({self.name}), got {p!r}") from None
        if arr.shape != (self.np,):
            raise InputShapeError(f"p must have {self.np} entries ({self.name}: "
                                  f"{', '.join(self.p_names[:4])}, ...), got shape "
                                  f"{np.shape(p)}")
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            i = int(bad[0])
            raise ParameterError(f"parameter {self.p_names[i]!r} must be finite, got "
                                 f"{arr[i]!r}")
        return arr

    def _vector(self, v, n, what, default=None):
        if v is None:
            if default is None:
                return np.zeros(n)
            return np.asarray(default, dtype=float).ravel()
        try:
            arr = np.asarray(v, dtype=float)
        except (TypeError, ValueError):
            raise InputShapeError(f"{what} must be a numeric vector of length {n}, got "
                                  f"{v!r}") from None
        if arr.size != n or arr.ndim > 2 or (arr.ndim == 2 and 1 not in arr.shape):
            raise InputShapeError(f"{what} must be a vector of length {n}, got shape "
                                  f"{arr.shape}")
        arr = arr.ravel()
        if not np.all(np.isfinite(arr)):
            raise InputShapeError(f"{what} must be finite")
        return arr

    def _point(self, x, u, p):
        return (self._vector(x, self.nx, "x"), self._vector(u, self.nu, "u"),
                self.validate_p(p))

    # ---- numeric evaluation -----------------------------------------------------------
    def evaluate(self, x: ArrayLike, u: ArrayLike | None = None, p: ArrayLike | None = None,
                 *, smooth: bool = False) -> np.ndarray:
        """Numeric ``xdot`` at ``x``, ``u`` (default 0) and ``p`` (default :attr:`p`)."""
        f = self.dynamics_smooth if smooth else self.dynamics
        return np.asarray(f(*self._point(x, u, p))).ravel()

    def evaluate_outputs(self, x: ArrayLike, u: ArrayLike | None = None,
                         p: ArrayLike | None = None, *, smooth: bool = False
                         ) -> dict[str, float]:
        """Every output at one point as ``{name: value}``."""
        g = self.outputs_smooth if smooth else self.outputs
        y = np.asarray(g(*self._point(x, u, p))).ravel()
        return dict(zip(self.output_names, map(float, y)))

    def jacobian_function(self, *, smooth: bool = False) -> ca.Function:
        """``casadi.Function (x, u, p) -> (A, B, C, D)``: the exact Jacobians of ``xdot``
        and ``y`` with respect to ``x`` and ``u`` (cached)."""
        cache = self.__dict__.setdefault("_jacobian_cache", {})
        if smooth not in cache:
            x = ca.SX.sym("x", self.nx)
            u = ca.SX.sym("u", self.nu)
            p = ca.SX.sym("p", self.np)
            f = (self.dynamics_smooth if smooth else self.dynamics)(x, u, p)
            y = (self.outputs_smooth if smooth else self.outputs)(x, u, p)
            cache[smooth] = ca.Function(
                f"{self.name}_jacobians", [x, u, p],
                [ca.jacobian(f, x), ca.jacobian(f, u), ca.jacobian(y, x), ca.jacobian(y, u)],
                ["x", "u", "p"], ["A", "B", "C", "D"])
        return cache[smooth]

    def jacobians(self, x: ArrayLike, u: ArrayLike | None = None, p: ArrayLike | None = None,
                  *, smooth: bool = False
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Dense numeric ``(A, B, C, D)`` at ``x``, ``u`` (default 0), ``p``."""
        A, B, C, D = (np.asarray(M) for M in
                      self.jacobian_function(smooth=smooth)(*self._point(x, u, p)))
        return A, B, C, D

    # ---- linear analysis ---------------------------------------------------------------
    def _operating_state(self, eq, p):
        if eq is None:
            return np.asarray(self.equilibrium(p=p).x, dtype=float)
        x = getattr(eq, "x", eq)
        return self._vector(x, self.nx, "the operating point's state")

    def operating_point(self, eq: Any = None, u: ArrayLike | None = None,
                        p: ArrayLike | None = None) -> control.OperatingPoint:
        """The operating point ``(x, u, y)`` as a ``control.OperatingPoint``.

        Parameters
        ----------
        eq : equilibrium object or array_like, optional
            Operating state (default :meth:`equilibrium`).
        u : array_like, optional
            Input there (default 0).
        p : array_like, optional
            Parameters (default :attr:`p`).
        """
        import control

        pv = self.validate_p(p)
        x = self._operating_state(eq, pv)
        u0 = self._vector(u, self.nu, "u")
        y = np.asarray(self.outputs(x, u0, pv)).ravel()
        return control.OperatingPoint(x, u0, y)

    def _select(self, names, all_names, kind):
        if names is None:
            return list(range(len(all_names)))
        if isinstance(names, str):
            names = [names]
        idx = [_index(tuple(all_names), n, kind, self.aliases) for n in names]
        if not idx or len(set(idx)) != len(idx):
            raise SignalError(f"{kind}s must be a non-empty sequence without repeats, got "
                              f"{list(names)}")
        return idx

    def linearize(self, eq: Any = None, *, u: ArrayLike | None = None,
                  p: ArrayLike | None = None, inputs: str | Sequence[str] | None = None,
                  outputs: str | Sequence[str] | None = None,
                  smooth: bool = False) -> control.StateSpace:
        """The linearization at an operating point, as a named ``control.StateSpace``.

        The linear model maps deviations of the inputs from ``u`` to deviations of the
        outputs from their operating-point values (python-control's convention; the
        operating point itself is :meth:`operating_point`).

        Parameters
        ----------
        eq : equilibrium object or array_like, optional
            Operating state (default :meth:`equilibrium`).
        u : array_like, optional, keyword-only
            Input at the operating point (default 0).
        p : array_like, optional, keyword-only
            Parameters (default :attr:`p`).
        inputs, outputs : str or sequence of str, optional, keyword-only
            Signals to keep (default all).
        smooth : bool, optional, keyword-only
            Differentiate the smooth form.

        Returns
        -------
        control.StateSpace

        Raises
        ------
        SignalError
            Unknown input or output names.
        """
        import control

        p = self.validate_p(p)
        x = self._operating_state(eq, p)
        u = self._vector(u, self.nu, "u")
        iu = self._select(inputs, self.input_names, "input")
        iy = self._select(outputs, self.output_names, "output")
        A, B, C, D = self.jacobians(x, u, p, smooth=smooth)
        return control.ss(A, B[:, iu], C[iy], D[np.ix_(iy, iu)],
                          states=list(self.state_names),
                          inputs=[self.input_names[i] for i in iu],
                          outputs=[self.output_names[i] for i in iy],
                          name=f"{self.name}_linear")

    # ---- to be provided by subclasses --------------------------------------------------
    def equilibrium(self, p: ArrayLike | None = None,
                    **options: Any) -> EquilibriumPoint:  # pragma: no cover - interface
        """The model's static equilibrium (an :class:`EquilibriumPoint`)."""
        raise NotImplementedError

    def simulate(self, *args: Any, **kwargs: Any) -> TimeResponse:  # pragma: no cover
        """A simulation (a :class:`ridecore.response.TimeResponse`)."""
        raise NotImplementedError

    def _response_units(self):
        return {n: self.units.get(n, "") for n in
                self.state_names + self.input_names + self.output_names}


def finite_number(name: str, value: object, *, positive: bool = False,
                  nonneg: bool = False) -> float:
    """``value`` as a finite float (bools rejected); ParameterError names ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    if positive and not v > 0:
        raise ParameterError(f"{name} must be > 0, got {value!r}")
    if nonneg and v < 0:
        raise ParameterError(f"{name} must be >= 0, got {value!r}")
    return v
