"""Particle swarm optimisation (the paper's eqs. 4-5 and 11) and its aggregation variant.

``v <- w v + c1 r1 (p - x) + c2 r2 (g - x)``, ``x <- x + v`` with r1, r2 uniform per component,
velocities clamped to ``velocity_limit`` times the range (0: no clamp), then the position is
clipped to the box and the velocity component that left it is kept (``clip``, Yarpiz' MOPSO),
reversed (``bounce``, Yarpiz' PSO) or zeroed (``absorb``, as pagmo's NSPSO). ``w`` is multiplied by ``w_damping`` after every generation. Velocities
start at zero.
"""
from __future__ import annotations

import numpy as np

from ..schema import Range
from .algorithm import Param, ScalarAlgorithm


class PSOOperators:
    """Swarm motion shared by the PSO family (a mixin of an Algorithm)."""

    PARAMS = {
        'w': Param(0.5, 'inertia weight (the paper: 0.5)'),
        'w_damping': Param(0.99, 'inertia damping ratio per generation (the paper: 0.99)', range=Range(0.0, 1.0)),
        'c1': Param(2.0, 'personal learning coefficient (the paper: 2)', range=Range(0.0)),
        'c2': Param(2.0, 'global learning coefficient (the paper: 2)', range=Range(0.0)),
        'velocity_limit': Param(0.1, 'velocity clamp as a fraction of the range; 0 = none', range=Range(0.0)),
        'bound_handling': Param('bounce', 'what a particle leaving the box does',
                                choices=('bounce', 'clip', 'absorb')),
    }

    def _start_swarm(self, X: np.ndarray) -> None:
        self.X, self.V = X, np.zeros_like(X)
        self.w = self.params['w']

    def _coefficients(self, n: int) -> tuple:
        """(w, c1, c2, constriction, velocity limit as a fraction of the range) of this move."""
        p = self.params
        return self.w, p['c1'], p['c2'], 1.0, p['velocity_limit']

    def _move(self, best: np.ndarray, guide: np.ndarray) -> np.ndarray:
        """New positions from personal bests [n, d] and guides [n, d] (velocities updated in place)."""
        p = self.params
        w, c1, c2, chi, limit = self._coefficients(len(self.X))
        r1, r2 = self.rng.random((2, *self.X.shape))
        V = chi * (w * self.V + c1 * r1 * (best - self.X) + c2 * r2 * (guide - self.X))
        if limit > 0:
            vmax = limit * (self.xu - self.xl)
            V = np.clip(V, -vmax, vmax)
        X = self.X + V
        out = (X < self.xl) | (X > self.xu)
        if p['bound_handling'] != 'clip':
            V = np.where(out, 0.0 if p['bound_handling'] == 'absorb' else -V, V)
        self.V = V
        return np.clip(X, self.xl, self.xu)

    def _settle(self, X: np.ndarray) -> None:
        """Make the evaluated positions current; damp the inertia after each move."""
        if self.generation > 0:
            self.w *= self.params['w_damping']
        self.X = X


class AggregatePSO(PSOOperators, ScalarAlgorithm):
    """Global-best PSO on the weighted sum of the objectives (the paper's aggregation method)."""

    name = 'aggregate_pso'

    def _init_state(self) -> None:
        self.X = self.P = self.P_cost = None

    def _ask(self) -> np.ndarray:
        return self._move(self.P, self.P[np.argmin(self.P_cost)])

    def _absorb(self, X, F, cost) -> None:
        if self.P is None:
            self._start_swarm(X)
            self.P, self.P_cost = X.copy(), cost
            return
        self._settle(X)
        better = cost < self.P_cost
        self.P[better], self.P_cost[better] = X[better], cost[better]
