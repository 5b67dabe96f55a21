"""The automatic choice of a transcription: ``solve(problem, "auto")``.

:func:`choose_transcription` picks, for a :class:`~passenger_ocp.ocp.problem.DesignProblem`,
the transcription measured to be the fastest at the same verified optimum on problems
of its kind (the measurements behind the rule: ``docs/ocp.md``, "Choosing a
transcription"):

1. scenarios with an averaging window (stationary random roads): :class:`FrequencyDomain`,
   the only transcription that averages over a window;
2. few design variables (at most :data:`AUTO_MAX_DESIGN_VARIABLES`) on horizons of at
   most :data:`AUTO_MAX_HORIZON` per scenario: :class:`SingleShooting` -- its cost is one
   integration with one sensitivity direction per variable per iteration, and its path
   constraints hold on the grid the verification checks;
3. otherwise :class:`Collocation`, whose cost per iteration does not grow with the number
   of design variables.
"""

from __future__ import annotations

from ..errors import ParameterError
from .frequency import FrequencyDomain
from .problem import DesignProblem
from .shooting import SingleShooting
from .transcription import Collocation, Transcription

__all__ = ["choose_transcription", "AUTO_MAX_DESIGN_VARIABLES", "AUTO_MAX_HORIZON"]

#: Most design variables for which ``'auto'`` chooses :class:`SingleShooting`.
AUTO_MAX_DESIGN_VARIABLES = 8

#: Longest scenario horizon (s) for which ``'auto'`` chooses :class:`SingleShooting`.
AUTO_MAX_HORIZON = 10.0


def choose_transcription(problem: DesignProblem) -> Transcription:
    """The transcription ``solve(problem, "auto")`` uses (see the module docstring).

    Parameters
    ----------
    problem : DesignProblem

    Returns
    -------
    Transcription
        ``FrequencyDomain()``, ``SingleShooting()`` or ``Collocation()`` with their
        default options.

    Raises
    ------
    ParameterError
        ``problem`` is not a :class:`DesignProblem` (a speed profile takes
        :class:`~passenger_ocp.ocp.speed.SpaceCollocation`, which
        :func:`~passenger_ocp.ocp.speed.plan_speed` supplies).

    Example
    -------
    >>> choose_transcription(seat_problem())                           # doctest: +SKIP
    SingleShooting(...)
    """
    if not isinstance(problem, DesignProblem):
        raise ParameterError(f"transcription='auto' chooses among the design transcriptions "
                             f"of a DesignProblem, got {type(problem).__name__} (a speed "
                             "profile takes SpaceCollocation, which plan_speed supplies)")
    if any(sc.window is not None for sc in problem.scenarios):
        return FrequencyDomain()
    if len(problem.variables) <= AUTO_MAX_DESIGN_VARIABLES and \
            max(sc.duration for sc in problem.scenarios) <= AUTO_MAX_HORIZON:
        return SingleShooting()
    return Collocation()
