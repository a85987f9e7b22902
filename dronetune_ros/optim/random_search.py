"""Random search: every generation is drawn uniformly in the box (the seed vectors join generation 0).

The baseline any tuning algorithm must beat at the same budget; its best point is the lowest
weighted cost seen, and a front can be taken from its evaluations like from any aggregation run.
"""
from __future__ import annotations

from .algorithm import ScalarAlgorithm


class RandomSearch(ScalarAlgorithm):
    name = 'random_search'
    family = 'baseline'

    def _init_state(self) -> None:
        pass

    def _ask(self):
        return self.uniform(self.params['population_size'])

    def _absorb(self, X, F, cost) -> None:
        pass
