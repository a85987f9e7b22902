"""Non-dominated sorting PSO (Li 2003) with leaders from the MOPSO grid repository.

The swarm keeps N positions with velocities and a memory of N points (the personal guides). Each
generation every particle moves towards its guide and a leader drawn from the repository with
``leader_pressure`` (the paper's beta; Li draws from the least crowded first-front points, the grid
is the paper's way of doing the same), gets the MOPSO mutation and is evaluated. Li's step follows:
the N memories and the N new positions are pooled, sorted into non-dominated fronts, and N
survive by front and crowding distance (one of Li's two parameter-free niching methods).
Particle i's new guide is its own new position if that survived, else its old memory if that
survived, else one of the surviving memories freed by the former case.
"""
from __future__ import annotations

import numpy as np

from ..schema import Range
from .algorithm import Param, ParetoAlgorithm
from .mopso import MOPSOOperators
from .survival import select


class NSPSO(MOPSOOperators, ParetoAlgorithm):
    name = 'nspso'
    PARAMS = {'leader_pressure': Param(2.0, 'repository leader selection pressure (the paper: beta = 2)', range=Range(0.0))}

    def _setup(self) -> None:
        self._start_repository(self.params['leader_pressure'])
        self.X = self.P = self.P_F = None

    def _ask(self) -> np.ndarray:
        leaders = self.archive.leaders(len(self.X), self.rng)
        return self._turbulence(self._move(self.P, leaders))

    def _tell(self, X, F) -> None:
        self.archive.update(X, F, self.rng)
        if self.P is None:
            self._start_swarm(X)
            self.P, self.P_F = X.copy(), F
            return
        self._settle(X)
        n = len(X)
        survived = np.zeros(2 * n, dtype=bool)
        survived[select(np.vstack([self.P_F, F]), n)] = True
        old, new = survived[:n], survived[n:]
        guide = np.where(new, n + np.arange(n), np.where(old, np.arange(n), -1))
        freed = np.flatnonzero(old & new)
        guide[guide < 0] = freed
        pool_X, pool_F = np.vstack([self.P, X]), np.vstack([self.P_F, F])
        self.P, self.P_F = pool_X[guide], pool_F[guide]
