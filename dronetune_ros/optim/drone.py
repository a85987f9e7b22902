"""The tuning problem: 8 PD gains (or 12 with the integral gains), or PX4 parameters, in a box; 4 per-axis objectives.

By default the paper's: the IAE of one episode of the nominal scenario. With a scenario set each
candidate flies every scenario and each axis's objective is aggregated over them.
"""
from __future__ import annotations

from functools import partial

import numpy as np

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
    (KI_NAMES); for the px4 family (the scenarios' ``controller``) the values of the PX4 parameters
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
        if self.scenario.controller == 'px4':
            from ..controllers.px4.tuning import Episodes
            from ..plants import plant_rollout
            self.episodes = Episodes(self.scenario_set, tuned, kinds, None if plant == 'model' else
                                     partial(plant_rollout, plant, options=plant_options))
        elif plant == 'model':
            self.episodes = SetEvaluation(self.scenario_set, kinds=kinds)
        else:
            from ..plants import plant_rollout
            self.episodes = SetEvaluation(self.scenario_set, kinds=kinds,
                                          rollout=partial(plant_rollout, plant, options=plant_options))

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        e = self.evaluation
        if self.scenario.controller == 'px4':
            return e.objectives(self.episodes.run(X))
        ki = X[:, 8:12] if X.shape[1] == 12 else None
        return e.objectives(self.episodes.run(X[:, :8], ki, e.integral_limit, e.integral_gate))


class DroneTuningProblem(Problem):
    """Minimise the four per-axis objectives (phi, theta, psi, z) over the gains.

    ``evaluator`` is any callable X[N, n_var] -> objectives[N, 4] (the ROS evaluator plugs in
    here); the default runs the model in process with ``options`` (``scenarios``, ``evaluation``,
    ``plant``, ``plant_options``, ``tuned``: see :class:`InProcessEvaluator`). For Luukkonen's law the
    variables are the 8 PD gains, with ``tune_integral`` also the 4 integral gains, in the paper's box (and
    KI_LOWER/KI_UPPER); for the px4 family the PX4 parameters ``tuned`` in PX4's ranges
    (:mod:`dronetune_ros.controllers.px4.tuning`). ``reference_point`` is the objective vector of the
    conventional gains (px4: the vehicle's PX4 defaults), so hypervolume measures how much of "better than
    hand-tuned" a front covers; it is computed in process on the plant the run flies (``plant``,
    ``plant_options``: a remote evaluator over that plant gives the same numbers and need not spend an
    episode on it).
    """

    def __init__(self, params: QuadrotorParams | None = None, scenario: Scenario | None = None,
                 evaluator=None, lower_bounds=None, upper_bounds=None, *, tune_integral: bool = False, **options):
        in_process = InProcessEvaluator(params, scenario, **options)
        lower, upper = family_bounds(in_process.scenario.controller, tune_integral, options.get('tuned', ()))
        super().__init__(len(lower), 4, lower if lower_bounds is None else lower_bounds,
                         upper if upper_bounds is None else upper_bounds, name='drone')
        self.evaluator = evaluator if evaluator is not None else in_process
        self.tune_integral = tune_integral
        self.conventional_gains = family_conventional(in_process.scenario.controller, tune_integral,
                                                      options.get('tuned', ()), in_process.params)
        self.reference_point = in_process(self.conventional_gains[None, :])[0]

    def _evaluate(self, X):
        return self.evaluator(X)


def family_bounds(controller: str, tune_integral: bool, tuned=()) -> tuple:
    """(lower, upper) of a tuning's variables: the paper's box for Luukkonen's law, PX4's ranges of ``tuned``."""
    if controller == 'px4':
        from ..controllers.px4.tuning import bounds
        return bounds(tuned)
    return default_bounds(tune_integral)


def family_conventional(controller: str, tune_integral: bool, tuned, params) -> np.ndarray:
    """The hand-tuned reference of a tuning's variables: the paper's conventional gains, or the vehicle
    ``params``'s PX4 defaults of ``tuned``."""
    if controller == 'px4':
        from ..controllers.px4.tuning import seeds
        return seeds(tuned, params)
    return conventional(tune_integral)
