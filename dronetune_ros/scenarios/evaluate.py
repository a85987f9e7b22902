"""Gain sets over a scenario set, in process: per-scenario objectives, aggregation, success, statistics.

Candidates x scenarios fly in one batch (in chunks of scenarios, so that a 1,000-scenario
validation does not hold every signal at once). A tuning aggregates each axis's objective over
the scenarios by ``mean``, ``worst`` or ``cvar`` (the mean of the worst ``alpha`` share, at least
one scenario); a diverged scenario enters with the divergence penalty.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model import rollout
from ..model.objectives import FINAL_ERROR, KINDS, MAX_ERROR
from .spec import ScenarioSet

AGGREGATES = ('mean', 'worst', 'cvar')
#: Scenarios per batch when a set is large.
CHUNK = 250


def check_aggregate(how: str, alpha: float) -> None:
    """Raise ValueError naming a bad aggregate or CVaR alpha."""
    if how not in AGGREGATES:
        raise ValueError(f'aggregate must be one of {", ".join(AGGREGATES)}, got {how!r}')
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not 0.0 < alpha <= 1.0:
        raise ValueError(f'cvar_alpha must be a number in (0, 1], got {alpha!r}')


def aggregate(values, how: str = 'mean', alpha: float = 0.25) -> np.ndarray:
    """[C, S, 4] per-scenario objectives -> [C, 4]: their mean, worst, or CVaR_alpha (the worst share's mean)."""
    check_aggregate(how, alpha)
    values = np.asarray(values, dtype=float)
    if values.shape[1] == 1:
        return values[:, 0].copy()
    if how == 'mean':
        return values.mean(axis=1)
    if how == 'worst':
        return values.max(axis=1)
    tail = max(1, math.ceil(alpha * values.shape[1] - 1e-9))
    return np.sort(values, axis=1)[:, -tail:].mean(axis=1)


def _windup_vector(name: str, value, unit: str) -> tuple:
    arr = np.asarray(value, dtype=float) if not isinstance(value, str) else None
    if arr is None or arr.shape != (4,) or not (np.isfinite(arr) & (arr > 0)).all():
        raise ValueError(f'{name} must be 4 finite numbers > 0 ({unit}), got {value!r}')
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class Evaluation:
    """How a candidate's episodes become its four objectives, validated once for every evaluator (in
    process and over ROS): each axis's ``objective`` kind, aggregated over the scenarios by
    ``aggregate`` (``cvar`` with ``cvar_alpha``); the law's anti-windup ``integral_limit`` and
    ``integral_gate`` (4 values each, phi theta psi z; None: none, as in a PD tuning)."""

    objective: str = 'iae'
    aggregate: str = 'mean'
    cvar_alpha: float = 0.25
    integral_limit: tuple | None = None
    integral_gate: tuple | None = None

    def __post_init__(self):
        if self.objective not in KINDS:
            raise ValueError(f'objective must be one of {", ".join(KINDS)}, got {self.objective!r}')
        check_aggregate(self.aggregate, self.cvar_alpha)
        object.__setattr__(self, 'cvar_alpha', float(self.cvar_alpha))
        if self.integral_limit is not None:
            object.__setattr__(self, 'integral_limit', _windup_vector('integral_limit', self.integral_limit,
                                                                      'phi, theta, psi, z'))
        if self.integral_gate is not None:
            object.__setattr__(self, 'integral_gate', _windup_vector('integral_gate', self.integral_gate,
                                                                     'rad/s for phi, theta, psi, m/s for z'))

    def objectives(self, result: 'SetResult') -> np.ndarray:
        """[C, 4]: each candidate's aggregated objectives from its per-scenario ``result``."""
        return aggregate(result.objectives(self.objective), self.aggregate, self.cvar_alpha)


def statistics(values) -> dict:
    """mean, p50, p95 and worst (largest) of a sample."""
    values = np.asarray(values, dtype=float)
    p50, p95 = np.percentile(values, [50, 95])
    return {'mean': float(values.mean()), 'p50': float(p50), 'p95': float(p95), 'worst': float(values.max())}


@dataclass(frozen=True)
class SetResult:
    """Per candidate c and scenario j: ``metrics`` [C, S, ROWS, 4] (every kind and the envelope
    rows), ``saturation`` [C, S], ``diverged`` [C, S], ``divergence_time`` [C, S] (s; NaN if
    not diverged) and ``success`` [C, S]."""

    scenario_set: ScenarioSet
    metrics: np.ndarray
    saturation: np.ndarray
    diverged: np.ndarray
    divergence_time: np.ndarray
    success: np.ndarray

    @classmethod
    def of(cls, scenario_set: ScenarioSet, metrics, saturation, diverged, divergence_time,
           judged: bool) -> 'SetResult':
        """The result of these arrays [C, S, ...], with success judged by the set's envelope and band when
        ``judged`` (the envelope rows were computed), else no success anywhere."""
        success = np.zeros_like(diverged)
        if judged:
            ok = scenario_set.success
            success = (~diverged & (metrics[:, :, MAX_ERROR] <= ok.envelope).all(axis=2)
                       & (metrics[:, :, FINAL_ERROR] <= ok.band).all(axis=2))
        return cls(scenario_set, metrics, saturation, diverged, divergence_time, success)

    def objectives(self, kind: str = 'iae') -> np.ndarray:
        """[C, S, 4] of one objective kind."""
        if kind not in KINDS:
            raise ValueError(f'objective must be one of {", ".join(KINDS)}, got {kind!r}')
        return self.metrics[:, :, KINDS.index(kind)]

    def cost(self, kind: str = 'iae') -> np.ndarray:
        """[C, S]: the objectives weighted by the scenario's cost weights."""
        return self.objectives(kind) @ np.array(self.scenario_set.base.weights)

    def summary(self, c: int, kind: str = 'iae') -> dict:
        """Statistics of candidate c over the scenarios: episodes, success rate, cost, every objective."""
        return {
            'episodes': int(self.metrics.shape[1]),
            'success_rate': float(self.success[c].mean()),
            'diverged': int(self.diverged[c].sum()),
            'objective': kind,
            'cost': statistics(self.cost(kind)[c]),
            'objectives': {k: {axis: statistics(self.objectives(k)[c, :, a])
                               for a, axis in enumerate(self.scenario_set.axes)}
                           for k in KINDS},
            'saturation': statistics(self.saturation[c]),
        }


class SetEvaluation:
    """Runs gain sets over ``scenario_set``; the scenarios' arrays are built once, on first use.

    ``kinds`` limits the objectives computed (None: all, and the success envelope with them).
    ``rollout`` flies the episodes (``model.rollout``'s signature with ``scenarios=``): the model by
    default, or another plant (``plants.plant_rollout`` with its name).
    """

    def __init__(self, scenario_set: ScenarioSet, kinds=None, chunk: int = CHUNK, rollout=rollout):
        self.scenario_set, self.chunk, self._rollout = scenario_set, int(chunk), rollout
        self.kinds = None if kinds is None else tuple(kinds)
        self._arrays = None

    def arrays(self) -> list:
        if self._arrays is None:
            n = len(self.scenario_set)
            self._arrays = [self.scenario_set.arrays(a, a + self.chunk) for a in range(0, n, self.chunk)]
        return self._arrays

    def run(self, gains, ki=None, integral_limit=None, integral_gate=None) -> SetResult:
        """Every candidate (a row of ``gains`` [C, 8], ``ki`` [C, 4]) in every scenario, with the anti-windup."""
        gains = np.atleast_2d(np.asarray(gains, dtype=float))
        c = len(gains)
        parts = []
        for arrays in self.arrays():
            r = self._rollout(gains, ki=ki, integral_limit=integral_limit, integral_gate=integral_gate,
                              scenarios=arrays, kinds='all' if self.kinds is None else self.kinds)
            s = len(arrays)
            parts.append((r.metrics.reshape(c, s, *r.metrics.shape[1:]), r.saturation.reshape(c, s),
                          r.diverged.reshape(c, s), r.divergence_time.reshape(c, s)))
        metrics, saturation, diverged, divergence_time = (np.concatenate(p, axis=1) for p in zip(*parts))
        return SetResult.of(self.scenario_set, metrics, saturation, diverged, divergence_time, self.kinds is None)
