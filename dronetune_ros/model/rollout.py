"""Batched closed-loop episodes: a functional entry point and a stepwise simulator for the nodes."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernel
from .params import GAIN_NAMES, KI_NAMES, QuadrotorParams, Scenario


def pack_params(params: QuadrotorParams) -> np.ndarray:
    """The kernel's flat parameter vector P."""
    return np.array([params.mass, params.gravity, *params.inertia, *params.drag, params.arm_length,
                     params.thrust_coefficient, params.torque_coefficient, params.rotor_speed_min,
                     params.rotor_speed_max, 1.0 if params.rotor_model else 0.0,
                     *(a / params.mass for a in params.drag), *(1.0 / i for i in params.inertia)])


def pack_limits(scenario: Scenario) -> np.ndarray:
    """The kernel's divergence limits (also the penalty scale L)."""
    return np.array([scenario.max_tilt, scenario.max_yaw_error, scenario.max_distance])


def as_gain_matrix(values, n: int | None, names=GAIN_NAMES, label='gains') -> np.ndarray:
    """Validate gains as a float array [N, len(names)]; a single vector is one drone."""
    width = len(names)
    try:
        arr = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{label} must be numbers, got {values!r}') from None
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != width or arr.shape[0] == 0:
        raise ValueError(f'{label} must have shape (N, {width}) or ({width},), got shape {np.shape(values)}')
    if n is not None and arr.shape[0] not in (1, n):
        raise ValueError(f'{label} must have 1 or {n} rows, got {arr.shape[0]}')
    bad = ~np.isfinite(arr) | (arr < 0)
    if bad.any():
        row, col = map(int, np.argwhere(bad)[0])
        raise ValueError(f'{label}: {names[col]} of drone {row} must be finite and >= 0, got {float(arr[row, col])!r}')
    if n is not None and arr.shape[0] == 1:
        arr = np.repeat(arr, n, axis=0)
    return np.ascontiguousarray(arr)


@dataclass(frozen=True)
class Traces:
    """Time series of an episode; entries after a drone diverged are NaN."""

    time: np.ndarray            # [K + 1]
    states: np.ndarray          # [N, K + 1, 12]
    commands: np.ndarray        # [N, K, 4]  (T, tau_phi, tau_theta, tau_psi) from the controller
    rotor_speeds: np.ndarray | None  # [N, K, 4] in rad/s, when the rotor model is on


@dataclass(frozen=True)
class RolloutResult:
    """Objectives [N, 4] (phi, theta, psi, z), weighted cost [N], divergence flags and time."""

    objectives: np.ndarray
    cost: np.ndarray
    diverged: np.ndarray
    divergence_time: np.ndarray  # seconds; NaN for drones that did not diverge
    traces: Traces | None = None


def rollout(gains, params: QuadrotorParams | None = None, scenario: Scenario | None = None,
            ki=None, traces: bool = False) -> RolloutResult:
    """Simulate one episode of the scenario for every row of ``gains`` [N, 8] (GAIN_NAMES order).

    ``ki`` [N, 4] or [4] are the integral gains (ki_phi, ki_theta, ki_psi, ki_z), zero by default.
    """
    params = params or QuadrotorParams()
    scenario = scenario or Scenario()
    g = as_gain_matrix(gains, None)
    n = g.shape[0]
    k_i = np.zeros((n, 4)) if ki is None else as_gain_matrix(ki, n, KI_NAMES, 'ki')
    steps = scenario.steps
    objectives = np.empty((n, 4))
    status = np.empty((n, 2))
    if traces:
        trace_s = np.empty((n, steps + 1, 12))
        trace_u = np.empty((n, steps, 4))
        trace_w = np.zeros((n, steps, 4))
    else:
        trace_s, trace_u, trace_w = np.empty((0, 1, 12)), np.empty((0, 1, 4)), np.empty((0, 1, 4))
    kernel.rollout_kernel(scenario.initial_state(), g, k_i, np.array(scenario.reference), pack_params(params),
                          pack_limits(scenario), scenario.dt, steps, scenario.substeps,
                          objectives, status, trace_s, trace_u, trace_w)
    tr = None
    if traces:
        tr = Traces(np.arange(steps + 1) * scenario.dt, trace_s, trace_u,
                    trace_w if params.rotor_model else None)
    return _result(objectives, status, scenario, tr)


def _result(objectives, status, scenario: Scenario, tr=None) -> RolloutResult:
    diverged = status[:, 0] == 0.0
    t_div = np.where(diverged, status[:, 1] * scenario.dt, np.nan)
    return RolloutResult(objectives, objectives @ np.array(scenario.weights), diverged, t_div, tr)


class BatchSimulator:
    """Stepwise plant for N drones, the simulator node's core: reset, then ``step`` with commands.

    Runs the same kernel functions as :func:`rollout`, so a controller computing commands with
    :class:`BatchController` reproduces ``rollout`` bitwise.
    """

    def __init__(self, params: QuadrotorParams, scenario: Scenario, n: int):
        if int(n) != n or n < 1:
            raise ValueError(f'batch size must be an integer >= 1, got {n!r}')
        self.params, self.scenario, self.n = params, scenario, int(n)
        self._P, self._lim = pack_params(params), pack_limits(scenario)
        self._ref = np.array(scenario.reference)
        self.reset()

    def reset(self) -> np.ndarray:
        """Put every drone at the scenario's start; returns states [N, 12]."""
        self.step_index = 0
        self.states = np.repeat(self.scenario.initial_state()[None, :], self.n, axis=0)
        self.rotor_speeds = np.zeros((self.n, 4))
        self._status = np.zeros((self.n, 2))
        self._status[:, 0] = 1.0
        self._acc = np.zeros((self.n, 4))
        self._e_prev = np.empty((self.n, 4))
        for i in range(self.n):
            kernel.tracking_error(self.states[i], self._ref, self._e_prev[i])
        return self.states

    @property
    def done(self) -> bool:
        return self.step_index >= self.scenario.steps

    @property
    def time(self) -> float:
        return self.step_index * self.scenario.dt

    @property
    def diverged(self) -> np.ndarray:
        """Drones that have diverged so far [N]."""
        return self._status[:, 0] == 0.0

    def running_cost(self) -> np.ndarray:
        """Each drone's weighted cost of the episode so far [N] (its time-averaged errors up to now;
        the divergence penalty once it has diverged), for displays: the final value is ``result().cost``."""
        objectives = np.empty((self.n, 4))
        kernel.batch_finish(self._acc, self._status, self._lim, self.scenario.dt, max(self.step_index, 1), objectives)
        return objectives @ np.array(self.scenario.weights)

    def step(self, commands: np.ndarray) -> np.ndarray:
        """Hold commands [N, 4] for one control step; returns the new states [N, 12]."""
        if self.done:
            raise RuntimeError('episode is over; call reset()')
        u = np.ascontiguousarray(commands, dtype=float)
        if u.shape != (self.n, 4):
            raise ValueError(f'commands must have shape ({self.n}, 4), got {u.shape}')
        kernel.batch_plant_step(self.states, u, self._P, self.scenario.dt, self.scenario.substeps,
                                self.step_index, self._ref, self._lim, self._e_prev, self._acc,
                                self._status, self.rotor_speeds)
        self.step_index += 1
        return self.states

    def result(self) -> RolloutResult:
        """Objectives of the finished episode."""
        if not self.done:
            raise RuntimeError(f'episode not finished: step {self.step_index} of {self.scenario.steps}')
        objectives = np.empty((self.n, 4))
        kernel.batch_finish(self._acc, self._status, self._lim, self.scenario.dt, self.scenario.steps, objectives)
        return _result(objectives, self._status.copy(), self.scenario)


class BatchController:
    """The batched PD/PID law, the controller node's core: commands [N, 4] from states [N, 12].

    A drone whose state is not finite (a NaN from a sensor or a garbled message) gets its previous
    command again and its integrator is left as it was: a non-finite input never enters the law's state.
    """

    def __init__(self, params: QuadrotorParams, scenario: Scenario, gains, ki=None):
        self._P = pack_params(params)
        self._ref = np.array(scenario.reference)
        self.dt = scenario.dt
        self.set_gains(gains, ki)

    def set_gains(self, gains, ki=None) -> None:
        """Replace the gains (validated, [N, 8] or [8]) and the integral gains; resets integrators."""
        g = as_gain_matrix(gains, None)
        self.gains = g
        self.ki = np.zeros((g.shape[0], 4)) if ki is None else as_gain_matrix(ki, g.shape[0], KI_NAMES, 'ki')
        self.reset()

    def reset(self) -> None:
        self.integ = np.zeros((self.gains.shape[0], 4))
        self.last = np.zeros((self.gains.shape[0], 4))

    def compute(self, states: np.ndarray) -> np.ndarray:
        s = np.ascontiguousarray(states, dtype=float)
        if s.shape != (self.gains.shape[0], 12):
            raise ValueError(f'states must have shape ({self.gains.shape[0]}, 12), got {s.shape}')
        finite = np.isfinite(s).all(axis=1)
        if finite.all():
            kernel.batch_control(s, self.gains, self.ki, self.integ, self._ref, self._P, self.dt, self.last)
            return self.last.copy()
        rows = np.flatnonzero(finite)
        integ, out = self.integ[rows], np.empty((len(rows), 4))
        kernel.batch_control(s[rows], self.gains[rows], self.ki[rows], integ, self._ref, self._P, self.dt, out)
        self.integ[rows], self.last[rows] = integ, out
        return self.last.copy()
