"""What the runs produced, and the per-run quantities the tables and figures are built from."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model import CONVENTIONAL_GAINS, QuadrotorParams, Scenario, rollout
from .experiments import Plan, Run


@dataclass(frozen=True)
class Timing:
    """Wall times of the timing runs with a number of numba threads, and the CPU (in cores) that the
    rest of the machine used meanwhile (NaN where the platform does not tell)."""

    threads: int
    seconds: tuple
    others_cores: float

    @property
    def total(self) -> float:
        return float(sum(self.seconds))


@dataclass
class Results:
    """Every optimiser result by :class:`Run`, the timing runs, the model set-up and run metadata."""

    plan: Plan
    runs: dict
    timing: dict                      # 'sequential' / 'parallel' -> Timing
    params: QuadrotorParams
    scenario: Scenario
    meta: dict = field(default_factory=dict)

    def best_costs(self, runs: list[Run]) -> np.ndarray:
        """Final best aggregated cost of each run."""
        return np.array([self.runs[r].history[-1]['best_cost'] for r in runs])

    def curves(self, runs: list[Run]) -> tuple[np.ndarray, np.ndarray]:
        """(generation [G], best cost so far [R, G]) of runs with the same budget."""
        generation = np.array([h['generation'] for h in self.runs[runs[0]].history])
        return generation, np.array([[h['best_cost'] for h in self.runs[r].history] for r in runs])

    def best_gains(self, runs: list[Run]) -> np.ndarray:
        """Best gains [R, 8] of single-objective runs."""
        return np.array([np.asarray(self.runs[r].x, dtype=float).reshape(-1, 8)[0] for r in runs])

    def front(self, run: Run) -> tuple[np.ndarray, np.ndarray]:
        """(gains [M, 8], objectives [M, 4]) of a multi-objective run's archive."""
        result = self.runs[run]
        return np.asarray(result.x, dtype=float).reshape(-1, 8), np.asarray(result.f, dtype=float).reshape(-1, 4)

    def simulate(self, gains: np.ndarray):
        """Rollout with traces of gains [R, 8] on the reproduction's model (in-process)."""
        return rollout(gains, self.params, self.scenario, traces=True)

    def conventional(self):
        return self.simulate(CONVENTIONAL_GAINS[None, :])
