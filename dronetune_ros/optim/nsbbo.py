"""Non-dominated sorting BBO (Simon 2013, after NSGA): BBO whose island ranking is Pareto-based.

Each generation the population is ordered by non-dominated front and, within a front, by crowding
distance (larger first); that order sets the migration rates of :mod:`.bbo`. The evaluated children
and the previous generation's ``elites`` best are pooled and the best ``population_size`` survive by
front rank, the last front thinned by ``survival`` (crowding distance by default, or any of the
archive's truncations; ``elites = population_size`` is NSGA-II's plus-selection). Every child is
offered to the archive, whose front is the result.
"""
from __future__ import annotations

import numpy as np

from .algorithm import Param, ParetoAlgorithm
from .mobbo import MOBBOOperators
from .survival import TRUNCATIONS, pareto_order, select


class NSBBO(MOBBOOperators, ParetoAlgorithm):
    name = 'nsbbo'
    PARAMS = {'survival': Param('crowding', "how the population's last front is thinned (choices as the archive's "
                                            'truncation; crowding: NSGA-II, Simon 2013)', choices=TRUNCATIONS)}

    def _ask(self) -> np.ndarray:
        return self._ranked_offspring(self.X)

    def _tell(self, X, F) -> None:
        self.archive.update(X, F)
        if self.X is not None:
            ne = self.params['elites']
            X, F = np.vstack([X, self.X[:ne]]), np.vstack([F, self.F[:ne]])
        keep = select(F, self.params['population_size'], self.params['survival'])
        X, F = X[keep], F[keep]
        order = pareto_order(F)
        self.X, self.F = X[order], F[order]
