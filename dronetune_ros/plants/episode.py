"""Closed-loop episodes on any plant, in process: the lockstep the simulator and controller nodes run."""
from __future__ import annotations

import numpy as np

from ..controllers import family
from ..model import BatchController, RolloutResult, ScenarioArrays
from .registry import make_plant


def fly(plant, controller: BatchController) -> RolloutResult:
    """One episode of ``plant`` under ``controller`` (commands from the measurements and setpoints)."""
    plant.reset()
    controller.reset()
    while not plant.done:
        plant.step(controller.compute(plant.measurements, plant.references))
    return plant.result()


def plant_rollout(name: str, gains, scenarios: ScenarioArrays, *, ki=None, integral_limit=None, integral_gate=None,
                  kinds=('iae',), options: dict | None = None) -> RolloutResult:
    """``model.rollout(gains, ..., scenarios=scenarios)`` on plant ``name``: C x S rows, candidate-major; with
    the scenarios' ``controller`` a flight stack's, ``gains`` are its whole gain vectors flown by its controller."""
    gains = np.atleast_2d(np.asarray(gains, dtype=float))
    stack = family(scenarios.scenario.controller)
    if stack is not None:
        controller = stack.rollout.BatchController(scenarios.params, scenarios.scenario, gains, repeat=len(scenarios))
    else:
        controller = BatchController(scenarios.params, scenarios.scenario, gains, ki, integral_limit=integral_limit,
                                     integral_gate=integral_gate, repeat=len(scenarios))
    plant = make_plant(name, None, None, len(gains), scenarios=scenarios, kinds=kinds, options=options)
    return fly(plant, controller)
