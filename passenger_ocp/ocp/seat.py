"""Seat design: hip cushion and backrest pads that minimize the internal-displacement index.

Design variables (default bounds in :data:`SEAT_VARIABLES`): hip-cushion stiffness and
damping (``k_seat`` N/m, ``b_seat`` N s/m) and the stiffness and damping of both backrest
pads (``k_backrest_lumbar``, ``b_backrest_lumbar``, ``k_backrest_thoracic``,
``b_backrest_thoracic``); optionally the seat (hip-cushion) mass ``m_seat`` (kg) and the
backrest recline ``beta`` (rad) (:data:`SEAT_OPTIONAL`).

Constraint: the cushion compression ``cushion_q`` (m; the static sag plus the dynamic
travel, i.e. how far the seat surface moves down from the unloaded cushion) stays below
``travel_limit`` at every time point -- a softer cushion isolates better but sags more --
and, with ``keep_contact``, above zero (the passenger does not lift off the cushion).

Default scenario: :func:`passenger_ocp.ocp.scenarios.hump_scenario` with
:data:`~passenger_ocp.ocp.scenarios.DEFAULT_SEAT_SCENARIO` -- the seat-base heave,
cruise and pitch velocities of the default half-car over a 3 cm, 0.5 m cosine bump at
36 km/h (one-way: the seat does not change the car's motion).

Notes
-----
With the model's equilibrium convention (backrest pads held at a 5 mm compression), a
pad's static lean force is ``k_pad * 5 mm``: the pad stiffness also sets how hard the
passenger leans on the backrest at rest.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from ..errors import ParameterError
from .plants import PassengerPlant
from .objectives import ComfortObjective
from .problem import DesignProblem, DesignVariable, PathConstraint
from .scenarios import DEFAULT_SEAT_SCENARIO, hump_scenario
from .solve import solve

if TYPE_CHECKING:
    from ..model import PassengerModel
    from .objectives import Objective
    from .options import IpoptOptions
    from .progress import Progress
    from .result import DesignResult
    from .scenarios import Scenario
    from .transcription import Transcription

__all__ = ["SEAT_VARIABLES", "SEAT_OPTIONAL", "seat_problem", "design_seat"]

#: Default design variables of the seat and their bounds ``(lower, upper)``.
SEAT_VARIABLES = {
    "k_seat": (20e3, 200e3),               # N/m (paper: 80e3)
    "b_seat": (200.0, 4000.0),             # N s/m (paper: 1350)
    "k_backrest_lumbar": (5e3, 80e3),      # N/m (project default 20e3)
    "b_backrest_lumbar": (50.0, 2000.0),   # N s/m (project default 300)
    "k_backrest_thoracic": (5e3, 80e3),
    "b_backrest_thoracic": (50.0, 2000.0),
}

#: Optional seat variables: seat (hip-cushion) mass (kg) and backrest recline (rad).
SEAT_OPTIONAL = {
    "m_seat": (6.0, 25.0),                 # kg (paper: 13.6)
    "beta": (0.0, 0.35),                   # rad, 0..20 deg (paper: 0 = upright)
}


def seat_problem(*, variables: Sequence[str] | Mapping[str, tuple[float, ...] | DesignVariable]
                 | None = None, include: Sequence[str] = (), travel_limit: float = 0.02,
                 keep_contact: bool = True,
                 scenarios: Scenario | Sequence[Scenario] | None = None,
                 objective: Objective | None = None, model: PassengerModel | None = None,
                 form: str = "nonlinear") -> DesignProblem:
    """The seat-design :class:`DesignProblem`.

    Parameters
    ----------
    variables : None, sequence of str or mapping, keyword-only
        ``None``: all of :data:`SEAT_VARIABLES`. A sequence of names takes the default
        bounds of those names (from :data:`SEAT_VARIABLES` or :data:`SEAT_OPTIONAL`). A
        mapping ``{name: (lower, upper[, initial])}`` is used as given.
    include : sequence of {'mass', 'recline'}
        Add ``m_seat`` and/or ``beta`` with their default bounds.
    travel_limit : float
        Largest cushion compression (m), static sag included (default 0.02).
    keep_contact : bool
        Also require ``cushion_q >= 0`` (default True).
    scenarios : Scenario or sequence, optional
        Default ``hump_scenario(**DEFAULT_SEAT_SCENARIO)``.
    objective : Objective, optional
        Default: the index over the seven spinal joints, stiffness weights.
    model : PassengerModel, optional
    form : {'nonlinear', 'linear'}
        Passenger form inside the optimization (verification is always nonlinear exact).

    Returns
    -------
    DesignProblem
    """
    if variables is None:
        var = dict(SEAT_VARIABLES)
    elif isinstance(variables, Mapping):
        var = dict(variables)
    else:
        var = {}
        for n in variables:
            if n in SEAT_VARIABLES:
                var[n] = SEAT_VARIABLES[n]
            elif n in SEAT_OPTIONAL:
                var[n] = SEAT_OPTIONAL[n]
            else:
                raise ParameterError(f"no default bounds for {n!r}; give a mapping "
                                     f"{{name: (lower, upper)}} or one of "
                                     f"{', '.join(list(SEAT_VARIABLES) + list(SEAT_OPTIONAL))}")
    for inc in include:
        key = {"mass": "m_seat", "recline": "beta"}.get(inc)
        if key is None:
            raise ParameterError(f"include must contain 'mass' and/or 'recline', got {inc!r}")
        var.setdefault(key, SEAT_OPTIONAL[key])
    if isinstance(travel_limit, bool) or not isinstance(travel_limit, (int, float)) \
            or not travel_limit > 0:
        raise ParameterError(f"travel_limit must be a positive length (m), got {travel_limit!r}")
    if not isinstance(keep_contact, bool):
        raise ParameterError(f"keep_contact must be True or False, got {keep_contact!r}")
    if scenarios is None:
        scenarios = [hump_scenario(**DEFAULT_SEAT_SCENARIO)]
    cons = [PathConstraint("cushion_q", lower=0.0 if keep_contact else None,
                           upper=float(travel_limit), name="seat_travel")]
    return DesignProblem(plant=PassengerPlant(model, form=form),
                         variables=[v if isinstance(v, DesignVariable) else
                                    DesignVariable(n, *v) for n, v in var.items()],
                         scenarios=scenarios,
                         objective=objective if objective is not None else ComfortObjective(),
                         constraints=cons)


def design_seat(*, transcription: Transcription | str | None = "auto",
                options: IpoptOptions | None = None,
                callback: Callable[[int, float], Any] | None = None,
                progress: Progress | None = None, **problem_kwargs: Any) -> DesignResult:
    """Build :func:`seat_problem` from ``problem_kwargs`` and :func:`solve` it
    (``transcription``, ``options``, ``callback`` and ``progress`` as in :func:`solve`;
    the default ``'auto'`` is :class:`~passenger_ocp.ocp.SingleShooting` for the default
    seat variables, :func:`~passenger_ocp.ocp.choose_transcription`).

    Returns
    -------
    DesignResult

    Example
    -------
    >>> r = design_seat(variables=["k_seat", "b_seat"], travel_limit=0.02)   # doctest: +SKIP
    """
    problem = seat_problem(**problem_kwargs)
    return solve(problem, transcription, options, callback=callback, progress=progress)
