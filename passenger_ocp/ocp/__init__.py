"""Optimal-control design of seat, suspension and speed profile around the passenger model.

Problem, objective, transcription and solver options are separate objects; :func:`solve`
transcribes, runs IPOPT (with constraint back-off rounds), re-simulates the initial and
the optimal design with the exact model and returns one :class:`DesignResult`::

    from passenger_ocp.ocp import (DesignProblem, PassengerPlant, PathConstraint,
                                   Collocation, IpoptOptions, solve, hump_scenario)

    problem = DesignProblem(
        plant=PassengerPlant(),
        variables={"k_seat": (20e3, 200e3), "b_seat": (200.0, 4000.0)},   # N/m, N s/m
        scenarios=[hump_scenario()],                                        # seat-base motion
        constraints=[PathConstraint("cushion_q", lower=0.0, upper=0.02)],  # m
    )                                                     # objective: the comfort index (J)
    result = solve(problem, Collocation(intervals=50, degree=3), IpoptOptions(max_iter=200))
    print(result.summary())
    t, q = result.sample("cushion_q")                     # verified (exact) re-simulation

Modules: :mod:`.problem` and :mod:`.scenarios` (what is designed, over which
manoeuvres), :mod:`.plants` (the dynamic systems), :mod:`.objectives` and :mod:`.metrics` (what
is minimized: the comfort index, quadratic forms, ISO 2631-1 a_w / VDV, SEAT, lumbar
load), :mod:`.transcription`, :mod:`.shooting`, :mod:`.collocation`,
:mod:`.frequency` (how it becomes an NLP; :mod:`.auto` chooses one), :mod:`.options`
(IPOPT), :mod:`.solve`, :mod:`.progress`, :mod:`.result`; many starts in :mod:`.multistart`, Pareto fronts in :mod:`.pareto`, population-robust designs in :mod:`.robust`; ready-made problems in
:mod:`.seat`, :mod:`.suspension`, :mod:`.combined`; speed profiles in :mod:`.speed` and
:mod:`.profile`; the command line in :mod:`.cli`. The framework, its
design decisions and their measurements: ``docs/ocp.md`` and ``docs/ocp_speed.md``.
"""

from .auto import choose_transcription
from .collocation import CollocationGrid
from .combined import (COMBINED_WEIGHTS, combined_problem, combined_scenarios, design_combined,
                       short_random_road_scenario)
from .frequency import FrequencyDomain, expected_values, random_road_scenario
from .metrics import (LUMBAR_SIGNALS, METRIC_UNITS, METRICS, LumbarLoad, SEATValue,
                      VibrationDoseValue, WeightedAcceleration, design_metrics,
                      lumbar_peak_constraints, metric_objective, weighting_filter)
from .multistart import (START_METHODS, LocalOptimum, MultiStartResult, StartRun,
                         multi_start, solve_many, start_points, with_initial)
from .pareto import (FRONT_METRICS, Metric, MetricTranscription, ParetoFront, ParetoPoint, metric,
                     metric_value, pareto_front)
from .robust import AGGREGATES, RobustResult, passenger_problems, robust_design
from .objectives import (ComfortObjective, Objective, ObjectiveExpression, ObjectiveValue,
                         QuadraticObjective, TravelTime, WeightedSum)
from .options import SUCCESS_STATUSES, IpoptOptions
from .plants import (AugmentedPlant, EquilibriumBlock, OdePlant, PassengerPlant, Plant,
                     SignalFilter, VehiclePassengerPlant)
from .problem import DesignProblem, DesignVariable, MetricConstraint, PathConstraint
from .progress import IterationEvent, Progress, ProgressPrinter, RoundEvent, RoundFinished
from .result import (ConstraintReport, ConstraintReports, DesignResult, DesignVerification,
                     ScenarioVerification)
from .scenarios import (DEFAULT_SEAT_SCENARIO, RoadSpectrum, Scenario, base_velocity_scenario,
                        hump_scenario, random_heave_scenario, road_scenario)
from .seat import SEAT_OPTIONAL, SEAT_VARIABLES, design_seat, seat_problem
from .shooting import SingleShooting
from .solve import evaluate_design, solve
from .speed import (ProfileVerification, SpaceCollocation, SpeedProblem, constant_speed_drive,
                    default_speed_road, plan_speed, simulate_profile)
from .suspension import SUSPENSION_VARIABLES, default_road_scenario, suspension_problem
from .transcription import (Collocation, MultipleShooting, TranscribedProblem, Transcription)

__all__ = [
    # solver options
    "IpoptOptions",
    "SUCCESS_STATUSES",
    # plants
    "Plant",
    "EquilibriumBlock",
    "PassengerPlant",
    "VehiclePassengerPlant",
    "OdePlant",
    "SignalFilter",
    "AugmentedPlant",
    # problem
    "DesignVariable",
    "Scenario",
    "RoadSpectrum",
    "PathConstraint",
    "MetricConstraint",
    "DesignProblem",
    # objectives
    "Objective",
    "ObjectiveExpression",
    "ObjectiveValue",
    "ComfortObjective",
    "QuadraticObjective",
    "TravelTime",
    "WeightedSum",
    # metrics (ISO 2631-1, SEAT, lumbar load)
    "WeightedAcceleration",
    "VibrationDoseValue",
    "SEATValue",
    "LumbarLoad",
    "LUMBAR_SIGNALS",
    "METRICS",
    "METRIC_UNITS",
    "metric_objective",
    "lumbar_peak_constraints",
    "design_metrics",
    "weighting_filter",
    # scenarios
    "base_velocity_scenario",
    "hump_scenario",
    "random_heave_scenario",
    "road_scenario",
    "random_road_scenario",
    "short_random_road_scenario",
    "DEFAULT_SEAT_SCENARIO",
    # ready-made problems
    "SEAT_VARIABLES",
    "SEAT_OPTIONAL",
    "seat_problem",
    "design_seat",
    "SUSPENSION_VARIABLES",
    "suspension_problem",
    "default_road_scenario",
    "COMBINED_WEIGHTS",
    "combined_scenarios",
    "combined_problem",
    "design_combined",
    # transcriptions
    "Transcription",
    "TranscribedProblem",
    "SingleShooting",
    "MultipleShooting",
    "Collocation",
    "CollocationGrid",
    "FrequencyDomain",
    "SpaceCollocation",
    "expected_values",
    "choose_transcription",
    # solve, progress, results
    "solve",
    "evaluate_design",
    "Progress",
    "ProgressPrinter",
    "IterationEvent",
    "RoundEvent",
    "RoundFinished",
    "DesignResult",
    "DesignVerification",
    "ScenarioVerification",
    "ConstraintReport",
    "ConstraintReports",
    # multi-start
    "multi_start",
    "MultiStartResult",
    "LocalOptimum",
    "StartRun",
    "start_points",
    "with_initial",
    "solve_many",
    "START_METHODS",
    # Pareto fronts
    "pareto_front",
    "ParetoFront",
    "ParetoPoint",
    "Metric",
    "FRONT_METRICS",
    "metric",
    "metric_value",
    "MetricTranscription",
    # population-robust design
    "robust_design",
    "RobustResult",
    "passenger_problems",
    "AGGREGATES",
    # speed profiles
    "SpeedProblem",
    "ProfileVerification",
    "plan_speed",
    "simulate_profile",
    "constant_speed_drive",
    "default_speed_road",
]
