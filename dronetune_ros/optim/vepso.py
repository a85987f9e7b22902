"""Vector evaluated PSO (Parsopoulos & Vrahatis 2002): one swarm per objective.

Particle i belongs to swarm ``i mod k`` (so seed vectors spread over the swarms); swarm s judges
personal bests by objective s alone (a tie in it goes to the point that dominates, and the
swarm's best among tied points is the one with the smallest objective sum: without this, a swarm
whose objective stalls on a bound, like ZDT's f1 = x1 = 0, keeps an arbitrary best), and its particles are guided by the best personal best of the
neighbouring swarm ``s + 1 mod k`` (the ring of the original for k > 2). Moved positions get the
MOPSO mutation; every evaluated particle is offered to the grid repository, whose front is the
result.
"""
from __future__ import annotations

import numpy as np

from .algorithm import ParetoAlgorithm
from .mopso import MOPSOOperators


class VEPSO(MOPSOOperators, ParetoAlgorithm):
    name = 'vepso'

    def _setup(self) -> None:
        if self.params['population_size'] < self.n_obj:
            raise ValueError(f'{self.name}: population_size {self.params["population_size"]} is too small for '
                             f'one swarm per objective ({self.n_obj})')
        self._start_repository()
        self.swarm = np.arange(self.params['population_size']) % self.n_obj
        self.X = self.P = self.P_F = None

    def _own(self, F: np.ndarray) -> np.ndarray:
        return F[np.arange(len(F)), self.swarm]

    def _ask(self) -> np.ndarray:
        own, total = self._own(self.P_F), self.P_F.sum(axis=1)
        order = np.lexsort((total, own))                     # by own objective, ties by the sum of all
        best_of = np.array([order[self.swarm[order] == s][0] for s in range(self.n_obj)])
        guide = self.P[best_of[(self.swarm + 1) % self.n_obj]]
        return self._turbulence(self._move(self.P, guide))

    def _tell(self, X, F) -> None:
        if self.P is None:
            self._start_swarm(X)
            self.P, self.P_F = X.copy(), F.copy()
        else:
            self._settle(X)
            new, old = self._own(F), self._own(self.P_F)
            dominates = np.all(F <= self.P_F, axis=1) & np.any(F < self.P_F, axis=1)
            better = (new < old) | ((new == old) & dominates)
            self.P[better], self.P_F[better] = X[better], F[better]
        self.archive.update(X, F, self.rng)
