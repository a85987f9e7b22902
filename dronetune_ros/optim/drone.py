"""The tuning problem: 8 PD gains (or 12 with the integral gains), or a flight stack's parameters, in a box; 4 per-axis objectives.

By default the paper's: the IAE of one episode of the nominal scenario. With a scenario set each
candidate flies every scenario and each axis's objective is aggregated over them.
"""
from __future__ import annotations

from functools import partial

import numpy as np

from ..controllers import family
from ..model import CONVENTIONAL_GAINS, GAIN_LOWER, GAIN_NAMES, GAIN_UPPER, KI_NAMES, QuadrotorParams, Scenario
from ..scenarios import ScenarioSet
from ..scenarios.evaluate import Evaluation, SetEvaluation
from .problem import Problem

#: Search bounds of the integral gains (KI_NAMES order), beside the paper's PD bounds.
KI_LOWER = np.zeros(4)
KI_UPPER = np.array([5.0, 5.0, 5.0, 3.0])
#: The variables of a tuning with and without the integral gains.
PID_NAMES = GAIN_NAMES + KI_NAMES


def variable_names(tune_integral: bool) -> tuple:
    return PID_NAMES if tune_integral else GAIN_NAMES


def default_bounds(tune_integral: bool) -> tuple:
    """(lower, upper): the paper's PD bounds, followed by KI_LOWER/KI_UPPER with the integral gains."""
    if tune_integral:
        return np.concatenate([GAIN_LOWER, KI_LOWER]), np.concatenate([GAIN_UPPER, KI_UPPER])
    return GAIN_LOWER.copy(), GAIN_UPPER.copy()


def conventional(tune_integral: bool) -> np.ndarray:
    """The conventional gains, with zero integral gains for a PID tuning."""
    return np.concatenate([CONVENTIONAL_GAINS, np.zeros(4)]) if tune_integral else CONVENTIONAL_GAINS.copy()


class InProcessEvaluator:
    """Evaluator ``X[N, n_var] -> objectives[N, 4]`` that runs the model in this process.

    For Luukkonen's law each row of X is PD gains (GAIN_NAMES) optionally followed by the integral gains
    (KI_NAMES); for a flight-stack family (the scenarios' ``controller``: px4, ardupilot, se3) the values of its parameters
    ``tuned`` over the vehicle's defaults. Every candidate flies every scenario of ``scenarios``
    (default: the nominal scenario of ``params`` and ``scenario``) and ``evaluation``
    (:class:`~dronetune_ros.scenarios.evaluate.Evaluation`) makes its objectives. ``plant`` (with its
    ``plant_options``) flies the episodes: the model, or another plant in process.
    """

    def __init__(self, params: QuadrotorParams | None = None, scenario: Scenario | None = None, *,
                 scenarios: ScenarioSet | None = None, evaluation: Evaluation = Evaluation(), plant: str = 'model',
                 plant_options: dict | None = None, tuned: tuple = ()):
        self.scenario_set = scenarios if scenarios is not None else ScenarioSet.nominal(params, scenario)
        self.params, self.scenario = self.scenario_set.params, self.scenario_set.base
        self.evaluation = evaluation
        kinds = (evaluation.objective,)
        self.family = family(self.scenario.controller)
        if self.family is not None:
            from ..plants import plant_rollout
            self.episodes = self.family.tuning.TUNING.episodes(self.scenario_set, tuned, kinds, None if plant == 'model'
                                                               else partial(plant_rollout, plant, options=plant_options))
        elif plant == 'model':
            self.episodes = SetEvaluation(self.scenario_set, kinds=kinds)
        else:
            from ..plants import plant_rollout
            self.episodes = SetEvaluation(self.scenario_set, kinds=kinds,
                                          rollout=partial(plant_rollout, plant, options=plant_options))

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        e = self.evaluation
        if self.family is not None:
            return e.objectives(self.episodes.run(X))
        ki = X[:, 8:12] if X.shape[1] == 12 else None
        return e.objectives(self.episodes.run(X[:, :8], ki, e.integral_limit, e.integral_gate))


class DroneTuningProblem(Problem):
    """Minimise the four per-axis objectives (phi, theta, psi, z) over the gains.

    ``evaluator`` is any callable X[N, n_var] -> objectives[N, 4] (the ROS evaluator plugs in
    here); the default runs the model in process with ``options`` (``scenarios``, ``evaluation``,
    ``plant``, ``plant_options``, ``tuned``: see :class:`InProcessEvaluator`). For Luukkonen's law the
    variables are the 8 PD gains, with ``tune_integral`` also the 4 integral gains, in the paper's box (and
    KI_LOWER/KI_UPPER); for a flight-stack family its parameters ``tuned`` in the stack's ranges
    (:mod:`dronetune_ros.controllers.stack`). ``reference_point`` is the objective vector of the
    conventional gains (a flight stack: the vehicle's defaults), so hypervolume measures how much of "better than
    hand-tuned" a front covers; it is computed in process on the plant the run flies (``plant``,
    ``plant_options``: a remote evaluator over that plant gives the same numbers and need not spend an
    episode on it). ``margin_floors`` (phase margin deg, gain margin dB; 0 none) penalise a flight stack's
    candidate whose loops fall below them (:class:`MarginFloors`) at ``margin_conditions`` (delay steps,
    motor time constant; default the set's worst).
    """

    def __init__(self, params: QuadrotorParams | None = None, scenario: Scenario | None = None,
                 evaluator=None, lower_bounds=None, upper_bounds=None, *, tune_integral: bool = False,
                 margin_floors: tuple = (0.0, 0.0), margin_conditions: dict | None = None, **options):
        in_process = InProcessEvaluator(params, scenario, **options)
        lower, upper = family_bounds(in_process.scenario.controller, tune_integral, options.get('tuned', ()))
        super().__init__(len(lower), 4, lower if lower_bounds is None else lower_bounds,
                         upper if upper_bounds is None else upper_bounds, name='drone')
        self.evaluator = evaluator if evaluator is not None else in_process
        self.tune_integral = tune_integral
        self.conventional_gains = family_conventional(in_process.scenario.controller, tune_integral,
                                                      options.get('tuned', ()), in_process.params)
        self.reference_point = in_process(self.conventional_gains[None, :])[0]
        self.floors = MarginFloors.of(margin_floors, in_process, options.get('tuned', ()), self.reference_point,
                                      margin_conditions)

    def _evaluate(self, X):
        F = self.evaluator(X)
        return F if self.floors is None else self.floors.penalised(X, F)


class MarginFloors:
    """A flight stack's tuning's floors on its loops' margins: each candidate's shortfall below them (on the
    frequency grid, at ``conditions``, default the tuning set's worst delay and motor lag; ``margins.shortfall``)
    adds PENALTY x shortfall x the reference's objectives to its objectives, so a candidate whose loops fall
    short is worse by as much as it falls short, the same in process and through the nodes."""

    PENALTY = 10.0

    def __init__(self, floors: tuple, stack, scenario_set, tuned, reference, conditions: dict | None = None):
        from ..stability import loop_conditions
        self.floors, self.stack, self.scenario_set, self.tuned = tuple(floors), stack, scenario_set, tuple(tuned)
        self.conditions = conditions or loop_conditions(scenario_set)
        self.scale = self.PENALTY * np.abs(np.asarray(reference, dtype=float))

    @classmethod
    def of(cls, floors, evaluator: InProcessEvaluator, tuned, reference,
           conditions: dict | None = None) -> 'MarginFloors | None':
        """The floors of a tuning (None without any), at ``conditions`` (default the set's worst)."""
        if not any(floors):
            return None
        if evaluator.family is None:
            raise ValueError("margin floors are a controller family's tuning's (controller px4, ardupilot or se3)")
        return cls(floors, evaluator.family, evaluator.scenario_set, tuned, reference, conditions)

    def shortfall(self, X) -> np.ndarray:
        """Each candidate's shortfall below the floors (0: every loop clears them)."""
        gains = self.stack.tuning.TUNING.full(X, self.tuned, self.scenario_set.params)
        return np.array([self.stack.margins.shortfall(g, self.scenario_set, self.conditions, *self.floors)
                         for g in gains])

    def penalised(self, X, F) -> np.ndarray:
        return np.asarray(F, dtype=float) + self.shortfall(np.atleast_2d(X))[:, None] * self.scale


def family_bounds(controller: str, tune_integral: bool, tuned=()) -> tuple:
    """(lower, upper) of a tuning's variables: the paper's box for Luukkonen's law, a flight stack's ranges of
    ``tuned``."""
    stack = family(controller)
    return stack.tuning.TUNING.bounds(tuned) if stack is not None else default_bounds(tune_integral)


def family_conventional(controller: str, tune_integral: bool, tuned, params) -> np.ndarray:
    """The hand-tuned reference of a tuning's variables: the paper's conventional gains, or the vehicle
    ``params``'s flight-stack defaults of ``tuned``."""
    stack = family(controller)
    return stack.tuning.TUNING.seeds(tuned, params) if stack is not None else conventional(tune_integral)
