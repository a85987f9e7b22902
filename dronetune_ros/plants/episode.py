"""Closed-loop episodes on any plant, in process: the lockstep the simulator and controller nodes run."""
from __future__ import annotations

import numpy as np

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
    the scenarios' ``controller`` px4, ``gains`` are px4 gain vectors flown by PX4's cascade."""
    gains = np.atleast_2d(np.asarray(gains, dtype=float))
    if scenarios.scenario.controller == 'px4':   # gains: whole px4 gain vectors
        from ..controllers.px4.rollout import BatchController as Px4Controller
        controller = Px4Controller(scenarios.params, scenarios.scenario, gains, repeat=len(scenarios))
    else:
        controller = BatchController(scenarios.params, scenarios.scenario, gains, ki, integral_limit=integral_limit,
                                     integral_gate=integral_gate, repeat=len(scenarios))
    plant = make_plant(name, None, None, len(gains), scenarios=scenarios, kinds=kinds, options=options)
    return fly(plant, controller)
