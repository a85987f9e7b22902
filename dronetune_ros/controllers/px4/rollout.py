"""Batched episodes of the px4 family in process: candidates x scenarios, as :func:`dronetune_ros.model.rollout`."""
from __future__ import annotations

import numpy as np

from ...model.arrays import ScenarioArrays
from ...model.params import QuadrotorParams, Scenario
from ...model.rollout import RolloutResult, _result, buffers, episode_arrays, traces_of, wanted
from . import kernel, law
from .parameters import NAMES, law_vector


def flyable(params: QuadrotorParams) -> None:
    """ValueError unless the vehicle has what PX4's cascade drives: rotors with limits and body torques."""
    if not params.rotor_model:
        raise ValueError('controller px4 needs rotor_model: true (PX4 allocates to the rotors within their limits)')
    if params.torque_input != 'body':
        raise ValueError(f"controller px4 needs torque_input: body (its torques act on the body axes), got "
                         f"{params.torque_input!r}")


def gain_matrix(gains) -> np.ndarray:
    """Gain vectors [C, len(NAMES)] (PX4's parameters in NAMES order), finite."""
    g = np.atleast_2d(np.asarray(gains, dtype=float))
    if g.ndim != 2 or g.shape[1] != len(NAMES) or not np.all(np.isfinite(g)):
        raise ValueError(f'px4 gains must be finite, of shape (C, {len(NAMES)}), got shape {np.shape(gains)}')
    return g


def rollout(gains, params: QuadrotorParams | None = None, scenario: Scenario | None = None, traces: bool = False, *,
            scenarios: ScenarioArrays | None = None, kinds=('iae',)) -> RolloutResult:
    """One episode for each gain vector [C, len(NAMES)] in each scenario; rows candidate-major."""
    arr = episode_arrays(params, scenario, scenarios)
    base = arr.scenario
    flyable(arr.params)
    g = gain_matrix(gains)
    n = len(g) * len(arr)
    acc, status, metrics, trace_s, trace_u, trace_w = buffers(n, base.steps, traces)
    kernel.rollout_kernel(len(arr), arr.initial_states, law_vector(g, arr.params, base.dt), np.zeros((n, law.NM)),
                          arr.controller, arr.plant, arr.references, arr.wind, arr.noise, arr.delays, arr.limits,
                          arr.objective, wanted(kinds), base.dt, base.steps, base.substeps, acc, status, metrics, trace_s,
                          trace_u, trace_w)
    return _result(metrics, status, base, traces_of(arr, trace_s, trace_u, trace_w) if traces else None)
