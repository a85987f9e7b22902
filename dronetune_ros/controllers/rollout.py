"""Batched episodes of a flight-stack family in process (candidates x scenarios, as
:func:`dronetune_ros.model.rollout`) and its stepwise controller of a batch (as
:class:`dronetune_ros.model.BatchController`, for any plant): the same calls for every family, each with its
own law vector, controller state and numba kernels."""
from __future__ import annotations

import numpy as np

from ..model.arrays import ScenarioArrays, reference_rows
from ..model.reference import OBSERVATION
from ..model.params import QuadrotorParams, Scenario
from ..model.rollout import RolloutResult, _result, buffers, episode_arrays, traces_of, wanted


class StackRollout:
    """A family's kernels (``kernel.rollout_kernel``, ``kernel.batch_control``), its gain vectors' names
    ``names``, ``law_vector(gains, params, dt)`` and the size ``nm`` of a drone's controller state."""

    def __init__(self, name: str, names: tuple, law_vector, nm: int, kernel):
        self.name, self.names, self.law_vector, self.nm, self.kernel = name, names, law_vector, nm, kernel

    def flyable(self, params: QuadrotorParams) -> None:
        """ValueError unless the vehicle has what a flight stack drives: rotors with limits and body torques."""
        if not params.rotor_model:
            raise ValueError(f'controller {self.name} needs rotor_model: true (it allocates to the rotors within '
                             'their limits)')
        if params.torque_input != 'body':
            raise ValueError(f"controller {self.name} needs torque_input: body (its torques act on the body axes), "
                             f"got {params.torque_input!r}")

    def gain_matrix(self, gains) -> np.ndarray:
        """Gain vectors [C, len(names)], finite."""
        g = np.atleast_2d(np.asarray(gains, dtype=float))
        if g.ndim != 2 or g.shape[1] != len(self.names) or not np.all(np.isfinite(g)):
            raise ValueError(f'{self.name} gains must be finite, of shape (C, {len(self.names)}), got shape '
                             f'{np.shape(gains)}')
        return g

    def rollout(self, gains, params: QuadrotorParams | None = None, scenario: Scenario | None = None,
                traces: bool = False, *, scenarios: ScenarioArrays | None = None, kinds=('iae',)) -> RolloutResult:
        """One episode for each gain vector [C, len(names)] in each scenario; rows candidate-major."""
        arr = episode_arrays(params, scenario, scenarios)
        base = arr.scenario
        self.flyable(arr.params)
        g = self.gain_matrix(gains)
        n = len(g) * len(arr)
        acc, status, metrics, trace_s, trace_u, trace_w = buffers(n, base.steps, traces)
        self.kernel.rollout_kernel(len(arr), arr.initial_states, self.law_vector(g, arr.params, base.dt),
                                   np.zeros((n, self.nm)), arr.controller, arr.plant, arr.references, arr.wind,
                                   arr.noise, arr.delays, arr.limits, arr.objective, wanted(kinds), base.dt, base.steps,
                                   base.substeps, acc, status, metrics, trace_s, trace_u, trace_w)
        return _result(metrics, status, base, traces_of(arr, trace_s, trace_u, trace_w) if traces else None)


class BatchController:
    """A family's controller for a batch, stepwise: commands [N, 4] from observations [N, OBSERVATION], as the
    Luukkonen law's ``model.BatchController`` gives them (the same calls), ``repeat`` drones (a set's
    scenarios) per gain vector [C, len(names)]; it knows the nominal vehicle only."""

    family: StackRollout   # set by each family's subclass

    def __init__(self, params: QuadrotorParams, scenario: Scenario, gains, repeat: int = 1):
        self.family.flyable(params)
        if int(repeat) != repeat or repeat < 1:
            raise ValueError(f'repeat must be an integer >= 1, got {repeat!r}')
        self._P = ScenarioArrays.nominal(params, scenario).controller
        self._ref = np.array(scenario.reference)
        self.params, self.dt, self.repeat = params, scenario.dt, int(repeat)
        self.set_gains(gains)

    def set_gains(self, gains) -> None:
        """Replace the gain vectors (checked); resets the controller's state."""
        self.gains = self.family.gain_matrix(gains)
        self._law = self.family.law_vector(self.gains, self.params, self.dt)
        self.reset()

    @property
    def n_drones(self) -> int:
        return self.gains.shape[0] * self.repeat

    def reset(self) -> None:
        self.mem = np.zeros((self.n_drones, self.family.nm))
        self.last = np.zeros((self.n_drones, 4))

    def command(self, observed: np.ndarray, out: np.ndarray) -> None:
        """Commands into ``out`` [N, 4] from observations [N, OBSERVATION] (measured state, then reference row)."""
        n = self.n_drones
        if observed.shape != (n, OBSERVATION) or out.shape != (n, 4):
            raise ValueError(f'observations must have shape ({n}, {OBSERVATION}) and commands ({n}, 4), got '
                             f'{observed.shape} and {out.shape}')
        self.family.kernel.batch_control(observed, self.repeat, self._law, self.mem, self._P, self.dt, out)

    def compute(self, measurements: np.ndarray, references: np.ndarray | None = None) -> np.ndarray:
        """Commands [N, 4] for measurements [N, 12] and reference rows [N, NR] or setpoints [N, 4] (default: the
        scenario's reference)."""
        n = self.n_drones
        r = reference_rows(np.tile(self._ref, (n, 1)) if references is None else references)
        self.command(np.hstack([np.asarray(measurements, dtype=float), r]), self.last)
        return self.last.copy()
