"""Batched closed-loop episodes: a functional entry point and a stepwise simulator/controller pair.

Drones are candidates x scenarios: with S scenarios, drone ``c * S + j`` flies candidate c's gains
in scenario j. Without a scenario set there is one scenario, the paper's (or the given one).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from . import kernel, objectives
from .reference import NR, OBSERVATION
from .arrays import ScenarioArrays, reference_rows
from .params import GAIN_NAMES, KI_NAMES, QuadrotorParams, Scenario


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


def _four(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (4,) or np.isnan(arr).any() or (arr <= 0).any():
        raise ValueError(f'{name} must be 4 numbers > 0 (phi, theta, psi, z), got {value!r}')
    return arr


def windup_bounds(ki: np.ndarray, integral_limit=None, integral_gate=None) -> np.ndarray:
    """The kernel's anti-windup [N, 8]: integrator bounds integral_limit / ki (infinite where ki = 0 or
    without a limit), then the rate gates of conditional integration (infinite without)."""
    out = np.full((len(ki), 8), np.inf)
    if integral_limit is not None:
        limit = _four('integral_limit', integral_limit)
        with np.errstate(divide='ignore'):
            out[:, :4] = np.where(ki > 0, limit / np.where(ki > 0, ki, 1.0), np.inf)
    if integral_gate is not None:
        out[:, 4:] = _four('integral_gate', integral_gate)
    return out


@dataclass(frozen=True)
class Traces:
    """Time series of an episode; entries after a drone diverged are NaN."""

    time: np.ndarray            # [K + 1]
    states: np.ndarray          # [N, K + 1, 12]  the true states
    commands: np.ndarray        # [N, K, 4]  (T, tau_phi, tau_theta, tau_psi) from the controller
    rotor_speeds: np.ndarray | None  # [N, K, 4] in rad/s, when the rotor model is on


@dataclass(frozen=True)
class RolloutResult:
    """Objectives [N, 4] (IAE of phi, theta, psi, z), weighted cost [N], divergence flags and time.

    ``metrics`` [N, ROWS, 4] holds every objective kind (``objectives.KINDS`` order) and the two
    envelope rows (largest |error| of the episode and of its final window); ``saturation`` [N]
    is the share of steps in which a rotor was at a limit.
    """

    objectives: np.ndarray
    cost: np.ndarray
    diverged: np.ndarray
    divergence_time: np.ndarray  # seconds; NaN for drones that did not diverge
    traces: Traces | None = None
    metrics: np.ndarray | None = None
    saturation: np.ndarray | None = None

    def kind(self, name: str) -> np.ndarray:
        """The [N, 4] objectives of one kind (e.g. ``'itae'``)."""
        if name not in objectives.KINDS:
            raise ValueError(f'objective must be one of {", ".join(objectives.KINDS)}, got {name!r}')
        return self.metrics[:, objectives.KINDS.index(name)]


def wanted(kinds=('iae',)) -> np.ndarray:
    """The kernel's mask of metric rows to compute: ``kinds`` (names of ``objectives.ROW_NAMES``) or ``'all'``."""
    if isinstance(kinds, str) and kinds == 'all':
        return np.ones(objectives.ROWS, dtype=np.bool_)
    if isinstance(kinds, str):
        kinds = (kinds,)
    unknown = sorted(set(kinds) - set(objectives.ROW_NAMES))
    if unknown:
        raise ValueError(f'unknown objective {unknown[0]!r}; known: {", ".join(objectives.ROW_NAMES)}')
    want = np.array([name in kinds for name in objectives.ROW_NAMES])
    want[0] = want[1:].any()   # slot 0 (IAE, always computed) says whether any other kind is
    return want


def rollout(gains, params: QuadrotorParams | None = None, scenario: Scenario | None = None, ki=None,
            traces: bool = False, *, scenarios: ScenarioArrays | None = None, integral_limit=None,
            integral_gate=None, kinds=('iae',)) -> RolloutResult:
    """Simulate one episode for every row of ``gains`` [C, 8] (GAIN_NAMES order) in every scenario.

    ``ki`` [C, 4] or [4] are the integral gains (ki_phi, ki_theta, ki_psi, ki_z), zero by default;
    ``integral_limit`` (4 values) clamps each integral term and ``integral_gate`` (4 rates: rad/s for
    the angles, m/s for z) stops an axis's integrator while its rate is larger (anti-windup); none
    by default.
    ``scenarios`` (from a ``ScenarioSet``) replaces ``params`` and ``scenario`` by S scenarios:
    the result has C * S rows, candidate-major. ``kinds`` are the objective kinds computed besides
    IAE (``'all'``: every kind and the envelope rows); the others come out NaN in ``metrics``.
    A batch with no disturbance, windup, other kind or traces flies ``kernel.plain_rollout_kernel`` (the same
    numbers, faster).
    """
    arr = episode_arrays(params, scenario, scenarios)
    g = as_gain_matrix(gains, None)
    k_i = np.zeros((len(g), 4)) if ki is None else as_gain_matrix(ki, len(g), KI_NAMES, 'ki')
    windup = windup_bounds(k_i, integral_limit, integral_gate)
    base = arr.scenario
    acc, status, metrics, trace_s, trace_u, trace_w = buffers(len(g) * len(arr), base.steps, traces)
    want = wanted(kinds)
    plain = arr.plain and not traces and not want[0] and np.isinf(windup).all()
    fused = kernel.plain_rollout_kernel if plain else kernel.rollout_kernel
    fused(len(arr), arr.initial_states, g, k_i, windup, arr.controller, arr.plant, arr.references, arr.wind, arr.noise,
          arr.delays, arr.limits, arr.objective, want, base.dt, base.steps, base.substeps, acc, status, metrics,
          trace_s, trace_u, trace_w)
    tr = traces_of(arr, trace_s, trace_u, trace_w) if traces else None
    return _result(metrics, status, base, tr)


def episode_arrays(params: QuadrotorParams | None, scenario: Scenario | None,
                   scenarios: ScenarioArrays | None) -> ScenarioArrays:
    """The scenarios a rollout flies: ``scenarios``, or the one of ``params`` and ``scenario`` (the paper's
    by default); not both."""
    if scenarios is None:
        return _nominal(params or _paper()[0], scenario or _paper()[1])
    if params is not None or scenario is not None:
        raise ValueError('give either params and scenario or scenarios, not both')
    return scenarios


@functools.cache
def _paper() -> tuple:
    return QuadrotorParams(), Scenario()


@functools.lru_cache(maxsize=32)
def _nominal(params: QuadrotorParams, scenario: Scenario) -> ScenarioArrays:
    """The one scenario of ``params`` and ``scenario``, built once (no kernel writes its arrays): building it
    took 200 us, 3 % of a batch of 32 paper episodes on one core."""
    return ScenarioArrays.nominal(params, scenario)


def buffers(n: int, steps: int, traces: bool) -> tuple:
    """A fused kernel's outputs for n drones: objective sums, status, metrics and the three traces
    (empty unless ``traces``)."""
    acc, status, metrics = np.empty((n, objectives.ACC_ROWS, 4)), np.empty((n, 2)), np.empty((n, objectives.ROWS + 1, 4))
    if traces:
        return acc, status, metrics, np.empty((n, steps + 1, 12)), np.empty((n, steps, 4)), np.zeros((n, steps, 4))
    return acc, status, metrics, np.empty((0, 1, 12)), np.empty((0, 1, 4)), np.empty((0, 1, 4))


def traces_of(arr: ScenarioArrays, trace_s, trace_u, trace_w) -> Traces:
    """The traces a fused kernel filled (rotor speeds only with the rotor model)."""
    base = arr.scenario
    return Traces(np.arange(base.steps + 1) * base.dt, trace_s, trace_u, trace_w if arr.params.rotor_model else None)


def _result(metrics, status, scenario: Scenario, tr=None) -> RolloutResult:
    diverged = status[:, 0] == 0.0
    t_div = np.where(diverged, status[:, 1] * scenario.dt, np.nan)
    iae = np.ascontiguousarray(metrics[:, 0])
    return RolloutResult(iae, iae @ np.array(scenario.weights), diverged, t_div, tr,
                         np.ascontiguousarray(metrics[:, :objectives.ROWS]), metrics[:, objectives.ROWS, 0].copy())


#: Drones per numba thread below which a node's step stays on one thread (in the paper's batch of 50
#: a second thread saves nothing).
DRONES_PER_THREAD = 200


def ranges(n: int, threads: int) -> int:
    """Ranges a step of ``n`` drones is split into: one per DRONES_PER_THREAD drones, at most ``threads``."""
    return max(1, min(threads, n // DRONES_PER_THREAD))


class BatchSimulator:
    """Stepwise plant for n candidates x S scenarios, the simulator node's core.

    ``reset()``, then ``step(commands)`` until ``done``, then ``result()``. The simulator owns
    the scenarios and their disturbances: ``measurements`` [N, 12] is what the controller may
    see (the state of the measurement delay ago plus sensor noise), ``references`` [N, NR] the
    reference rows of the current step (``reference.py``); ``states`` are the true states. Runs the same kernel
    functions as :func:`rollout`, so a :class:`BatchController` fed with ``measurements`` and
    ``references`` reproduces ``rollout`` bitwise (``kinds`` as there).

    ``threads`` (default 1): a step's drones are split into up to that many ranges, one per
    DRONES_PER_THREAD drones, for the calling thread's numba threads (``numba.set_num_threads``,
    which the nodes set from their ``threads`` parameter); the numbers are the same for any value.
    """
    threads = 1

    def __init__(self, params: QuadrotorParams, scenario: Scenario, n: int, *, scenarios: ScenarioArrays | None = None,
                 kinds=('iae',)):
        if int(n) != n or n < 1:
            raise ValueError(f'batch size must be an integer >= 1, got {n!r}')
        self.arrays = scenarios if scenarios is not None else ScenarioArrays.nominal(params, scenario)
        self._want = wanted(kinds)
        self.params, self.scenario = self.arrays.params, self.arrays.scenario
        self.per = len(self.arrays)
        self.n, self.n_drones = int(n), int(n) * self.per
        n_drones, (dm, da) = self.n_drones, self.arrays.max_delays
        self.states = np.empty((n_drones, 12))
        self.measurements = np.empty((n_drones, 12))
        self.rotor_speeds = np.zeros((n_drones, 4))
        self._history = np.zeros((n_drones, dm + 1, 12))
        self._queue = np.zeros((n_drones, da + 1, 4))
        self._acc = np.empty((n_drones, objectives.ACC_ROWS, 4))
        self._status = np.empty((n_drones, 2))
        self.reset()

    def reset(self) -> np.ndarray:
        """Put every drone at its scenario's start; returns the measurements [N, 12]."""
        a = self.arrays
        self.step_index = 0
        kernel.batch_start(self.states, a.initial_states, self.per, a.controller, a.plant, a.references, a.objective,
                           self._history, self.rotor_speeds, self._acc, self._status)
        self._measure()
        return self.measurements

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
        metrics = np.empty((self.n_drones, objectives.ROWS + 1, 4))
        kernel.batch_finish(self._acc, self._status, self.arrays.limits, self.scenario.dt, max(self.step_index, 1),
                            self._want, metrics)
        return metrics[:, 0] @ np.array(self.scenario.weights)

    @property
    def references(self) -> np.ndarray:
        """Reference rows [N, NR] of the current step (``reference.py``)."""
        return np.tile(self.arrays.references[:, min(self.step_index, self.scenario.steps)], (self.n, 1))

    def observe(self, out: np.ndarray) -> None:
        """What the controllers get, into ``out`` [N, OBSERVATION] without a copy: ``measurements``, then
        ``references``."""
        kernel.batch_observe(self.measurements, self.arrays.references[:, min(self.step_index, self.scenario.steps)],
                             self.per, out)

    def step(self, commands: np.ndarray) -> np.ndarray:
        """Hold commands [N, 4] for one control step; returns the next measurements [N, 12].

        Commands to diverged drones are ignored; after the last step the measurements stay.
        """
        u = self._commands(commands)
        a, s = self.arrays, self.scenario
        args = (self.states, u, self.step_index, self.per, a.controller, a.plant, a.references, a.wind, a.delays,
                a.limits, a.objective, self._want, s.dt, s.substeps, self._history, self._queue, self.rotor_speeds,
                self._acc, self._status)
        kernel.batch_plant_step(*args, ranges(self.n_drones, self.threads))
        self.step_index += 1
        if not self.done:
            self._measure()
        return self.measurements

    def _commands(self, commands) -> np.ndarray:
        """The commands of a step as a contiguous [N, 4] float array, refused after the episode or misshapen."""
        if self.done:
            raise RuntimeError('episode is over; call reset()')
        u = np.ascontiguousarray(commands, dtype=float)
        if u.shape != (self.n_drones, 4):
            raise ValueError(f'commands must have shape ({self.n_drones}, 4), got {u.shape}')
        return u

    def _measure(self) -> None:
        a = self.arrays
        args = (self.states, self._history, a.initial_states, self.step_index, self.per, a.delays, a.noise,
                self.measurements)
        kernel.batch_measure(*args, ranges(self.n_drones, self.threads))

    def result(self) -> RolloutResult:
        """Objectives of the finished episode, one row per drone."""
        if not self.done:
            raise RuntimeError(f'episode not finished: step {self.step_index} of {self.scenario.steps}')
        metrics = np.empty((self.n_drones, objectives.ROWS + 1, 4))
        kernel.batch_finish(self._acc, self._status, self.arrays.limits, self.scenario.dt, self.scenario.steps,
                            self._want, metrics)
        return _result(metrics, self._status.copy(), self.scenario)


class BatchController:
    """The batched PD/PID law, the controller node's core: commands [N, 4] from measurements [N, 12].

    Uses the NOMINAL parameters only (a real controller does not know the true mass). Gains are
    per candidate; ``repeat`` drones (the scenarios of a set) fly each candidate's gains. A drone
    whose measurement or reference is not finite (a NaN from a sensor or a garbled message) keeps
    its last command (zero before the first) and its integrators, so a bad input never enters the
    controller's state. ``threads`` as for :class:`BatchSimulator`.
    """
    threads = 1

    def __init__(self, params: QuadrotorParams, scenario: Scenario, gains, ki=None, *, integral_limit=None,
                 integral_gate=None, repeat: int = 1):
        if int(repeat) != repeat or repeat < 1:
            raise ValueError(f'repeat must be an integer >= 1, got {repeat!r}')
        self._P = ScenarioArrays.nominal(params, scenario).controller
        self._ref = np.array(scenario.reference)
        self.dt, self.repeat = scenario.dt, int(repeat)
        self.set_gains(gains, ki, integral_limit, integral_gate)

    def set_gains(self, gains, ki=None, integral_limit=None, integral_gate=None) -> None:
        """Replace the gains (validated, [C, 8] or [8]), integral gains and anti-windup; resets integrators."""
        g = as_gain_matrix(gains, None)
        self.gains = g
        self.ki = np.zeros((len(g), 4)) if ki is None else as_gain_matrix(ki, len(g), KI_NAMES, 'ki')
        self._windup = windup_bounds(self.ki, integral_limit, integral_gate)
        self.reset()

    @property
    def n_drones(self) -> int:
        return self.gains.shape[0] * self.repeat

    def reset(self) -> None:
        self.integ = np.zeros((self.n_drones, 4))
        self.last = np.zeros((self.n_drones, 4))

    def command(self, observed: np.ndarray, out: np.ndarray) -> None:
        """The controller node's step: commands into ``out`` [N, 4] from observations [N, OBSERVATION] (measured
        state, then setpoints) without a copy; a drone whose observation is not finite keeps its row of
        ``out`` and its integrator."""
        n = self.n_drones
        if observed.shape != (n, OBSERVATION) or out.shape != (n, 4):
            raise ValueError(f'observations must have shape ({n}, {OBSERVATION}) and commands ({n}, 4), got '
                             f'{observed.shape} and {out.shape}')
        args = (observed, self.repeat, self.gains, self.ki, self._windup, self.integ, self._P, self.dt, out)
        kernel.batch_control(*args, ranges(n, self.threads))

    def compute(self, measurements: np.ndarray, references: np.ndarray | None = None) -> np.ndarray:
        """Commands [N, 4] for measurements [N, 12] and reference rows [N, NR] or setpoints [N, 4] (default: the
        scenario's reference)."""
        n = self.n_drones
        s = np.asarray(measurements, dtype=float)
        if s.shape != (n, 12):
            raise ValueError(f'states must have shape ({n}, 12), got {s.shape}')
        r = reference_rows(np.tile(self._ref, (n, 1)) if references is None else references)
        if r.shape != (n, NR):
            raise ValueError(f'references must have shape ({n}, {NR}) or ({n}, 4), got {np.shape(references)}')
        self.command(np.hstack([s, r]), self.last)
        return self.last.copy()
