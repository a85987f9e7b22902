"""Plants integrated by a simulator of their own, drone by drone: all of ``BatchSimulator`` but the physics.

The scenarios (start states, references, true parameters, wind, sensor noise, delays) and
everything that does not depend on the physics run the core's kernel functions: the actuation
delay (``batch_delay``), the measurements (``batch_measure``: delay and noise), the objectives and
the divergence checks (``batch_score``, ``batch_finish``). So a drone flying the same states scores
the same on every plant, and a diverged drone stops being integrated as in the model. A subclass
integrates: ``_start()`` puts its simulator's drones at ``self.states``; ``_advance(live, acted,
wind)`` holds the commands ``acted`` [L, 4] that reach the live drones (indices ``live``) for one
control step in the air velocity ``wind`` [L, 3] and returns their new model states [L, 12];
it may set ``rotor_speeds``, ``cut`` [N, 4] and ``clipped`` [N] for the saturation objectives.
"""
from __future__ import annotations

import numpy as np

from ..model import BatchSimulator, kernel
from ..model.arrays import unpack_params
from .protocol import check_options


class ExternalPlant(BatchSimulator):
    """Base of the adapters; ``NAME`` and ``OPTIONS`` (name -> Option) are the subclass's."""

    NAME = 'external'
    OPTIONS: dict = {}

    def __init__(self, params, scenario, n, *, scenarios=None, kinds=('iae',), options=None):
        self.options = check_options(self.NAME, self.OPTIONS, options)
        self._built = False
        super().__init__(params, scenario, n, scenarios=scenarios, kinds=kinds)

    def true_params(self, j: int) -> dict:
        """Scenario j's true plant (``model.arrays.unpack_params``)."""
        return unpack_params(self.arrays.plant[j], self.scenario.dt / self.scenario.substeps)

    @property
    def scenario_of(self) -> np.ndarray:
        """The scenario index of every drone [N]."""
        return np.arange(self.n_drones) % self.per

    def reset(self) -> np.ndarray:
        super().reset()
        self.cut = np.zeros((self.n_drones, 4))
        self.clipped = np.zeros(self.n_drones, dtype=np.bool_)
        self._acted = np.zeros((self.n_drones, 4))
        if not self._built:
            self._build()
            self._built = True
        self._start()
        return self.measurements

    def step(self, commands: np.ndarray) -> np.ndarray:
        u = self._commands(commands)
        a, k = self.arrays, self.step_index
        kernel.batch_delay(u, k, self.per, a.controller, a.delays, self._queue, self._status, self._acted)
        live = np.flatnonzero(self._status[:, 0] != 0.0)
        new = self.states.copy()
        if len(live):
            new[live] = self._advance(live, self._acted[live], a.wind[live % self.per, k])
        kernel.batch_score(self.states, new, u, self.cut, self.clipped, k, self.per, a.references, a.delays, a.limits,
                           a.objective, self._want, self._history, self._acc, self._status)
        self.step_index += 1
        if not self.done:
            self._measure()
        return self.measurements

    def _build(self) -> None:
        """Build the simulator's drones once (the scenarios' true plants are known by now)."""

    def _start(self) -> None:
        raise NotImplementedError

    def _advance(self, live: np.ndarray, acted: np.ndarray, wind: np.ndarray) -> np.ndarray:
        raise NotImplementedError
