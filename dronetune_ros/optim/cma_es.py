"""CMA-ES (Hansen & Ostermeier 2001) on the weighted sum of the objectives, via the ``cmaes`` package.

The search runs in the box scaled to the unit cube (``cmaes`` keeps samples inside by resampling,
then clipping). Generation 0 is the initial population like every algorithm's; the distribution
then starts at its best point with step ``sigma`` (Hansen's advice: about a quarter of the domain)
and ``population_size`` samples per generation. When ``cmaes`` reports convergence
(``should_stop``) the search restarts from the best point so far with the initial step, so the
budget is always spent. ``cmaes`` draws from its own ``RandomState``, seeded from our generator,
so a run replays bit for bit from its checkpoint like every algorithm's.
"""
from __future__ import annotations

import numpy as np

from ..schema import Range
from .algorithm import Param, ScalarAlgorithm


class CMAES(ScalarAlgorithm):
    name = 'cmaes'
    family = 'baseline'
    PARAMS = {'sigma': Param(0.25, 'initial step size as a fraction of each variable\'s range', range=Range(0.0, low_open=True))}

    def _init_state(self) -> None:
        self._span = np.where(self.xu > self.xl, self.xu - self.xl, 1.0)
        self._cma = None

    def _start(self) -> None:
        from cmaes import CMA
        d = self.n_var
        self._cma = CMA(mean=(self.best_x - self.xl) / self._span, sigma=self.params['sigma'],
                        bounds=np.tile([0.0, 1.0], (d, 1)), seed=int(self.rng.integers(2 ** 31)),
                        population_size=self.params['population_size'])

    def _ask(self) -> np.ndarray:
        if self._cma is None or self._cma.should_stop():
            self._start()
        self._Z = np.array([self._cma.ask() for _ in range(self.params['population_size'])])
        return self.xl + self._span * self._Z

    def _absorb(self, X, F, cost) -> None:
        if self.generation > 0:
            self._cma.tell(list(zip(self._Z, cost)))
