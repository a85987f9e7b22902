"""Biogeography-based optimisation (Simon 2008; the paper's eq. 10) and its aggregation variant.

Islands sorted best first get emigration rates ``mu = (n + 1 - rank) / (n + 1)`` (linear, the paper)
or ``(1 - cos(pi * linear)) / 2`` (sinusoidal, Simon 2013) and immigration ``1 - mu``. Each feature
of island i immigrates with probability ``lambda_i`` from an island drawn with probability
proportional to mu (itself included, as in Simon's code), ``z = b x_i + (1 - b) x_j`` (``blend`` b = 0
is standard BBO, b > 0 blended BBO, Ma & Simon 2011). With ``differential_probability`` p > 0 an
immigrating feature also takes, with probability p, a differential step ``F (x_r1 - x_r2)`` between
two distinct islands drawn for each island (DE's mutation inside the migration, after Gong, Cai &
Ling's DE/BBO, 2010; ``differential_weight`` F): its scale is the population's own spread, so it
explores while the islands are spread and refines as they converge. Each feature then mutates with
``mutation_probability``: a uniform redraw in the box (Simon), a Gaussian step of
``mutation_scale`` times the range, clipped to the box, or Deb's polynomial mutation with index
``mutation_eta`` (the step's scale mixes: mostly about 1/eta of the range to the bounds, with a
heavy tail up to the bounds, so one setting both explores and refines). The previous generation's ``elites`` best
join the evaluated children and the best ``population_size`` survive.
"""
from __future__ import annotations

import numpy as np

from ..schema import Range
from .algorithm import Param, ScalarAlgorithm, roulette


def emigration_rates(n: int, curve: str) -> np.ndarray:
    """Emigration rate of the islands ranked 1..n (best first)."""
    linear = (n + 1 - np.arange(1, n + 1)) / (n + 1)
    return linear if curve == 'linear' else (1.0 - np.cos(np.pi * linear)) / 2.0


def polynomial_mutation(Z: np.ndarray, xl, xu, eta: float, rng: np.random.Generator) -> np.ndarray:
    """Deb & Goyal's bounded polynomial mutation of every entry of Z [n, d] (as in NSGA-II and pymoo)."""
    span = np.where(xu > xl, xu - xl, 1.0)
    low, high = (Z - xl) / span, (xu - Z) / span
    u = rng.random(Z.shape)
    power = 1.0 / (eta + 1.0)
    left = u < 0.5
    base = np.where(left, 2 * u + (1 - 2 * u) * (1 - low) ** (eta + 1),
                    2 * (1 - u) + 2 * (u - 0.5) * (1 - high) ** (eta + 1))
    step = np.where(left, base ** power - 1.0, 1.0 - base ** power)
    return Z + step * span


class BBOOperators:
    """Migration and mutation shared by the BBO family (a mixin of an Algorithm)."""

    PARAMS = {
        'elites': Param(2, 'best islands kept from one generation to the next (the paper: 2)', range=Range(0)),
        'emigration': Param('linear', 'emigration curve', choices=('linear', 'sinusoidal')),
        'blend': Param(0.0, 'migration blend b in z = b x_i + (1 - b) x_j; 0 is standard BBO', range=Range(0.0, 1.0)),
        'differential_probability': Param(0.0, 'probability that an immigrating feature also takes the step F (x_r1 '
                                                '- x_r2) between two random islands (0: plain migration, the paper)',
                                          range=Range(0.0, 1.0)),
        'differential_weight': Param(0.5, 'F of the differential step (DE\'s differential weight)', range=Range(0.0)),
        'mutation_probability': Param(0.01, 'per-feature mutation probability', range=Range(0.0, 1.0)),
        'mutation': Param('uniform', 'uniform redraw in the box, a Gaussian step, or polynomial mutation',
                          choices=('uniform', 'gaussian', 'polynomial')),
        'mutation_scale': Param(0.1, 'Gaussian step standard deviation as a fraction of the range',
                                range=Range(0.0, low_open=True)),
        'mutation_eta': Param(20.0, 'polynomial mutation distribution index (larger: smaller steps)', range=Range(0.0)),
    }

    def _check_params(self) -> None:
        super()._check_params()
        if self.params['elites'] > self.params['population_size']:
            raise ValueError(f'{self.name}: population_size {self.params["population_size"]} is too small '
                             f'for {self.params["elites"]} elites')

    def _migrate(self, X: np.ndarray, immigrate: np.ndarray, sources: np.ndarray) -> np.ndarray:
        """Children of X [n, d]: features where ``immigrate`` come from island ``sources`` [n, d],
        some of them moved by the differential step."""
        donors = np.take_along_axis(X, sources, axis=0)
        b = self.params['blend']
        Z = np.where(immigrate, b * X + (1.0 - b) * donors, X)
        p = self.params['differential_probability']
        if p > 0 and len(X) > 1:
            n = len(X)
            r1 = self.rng.integers(n, size=n)
            r2 = (r1 + 1 + self.rng.integers(n - 1, size=n)) % n          # another island than r1
            step = immigrate & (self.rng.random(X.shape) < p)
            Z = np.clip(Z + step * (self.params['differential_weight'] * (X[r1] - X[r2])), self.xl, self.xu)
        return Z

    def _mutate(self, Z: np.ndarray) -> np.ndarray:
        hit = self.rng.random(Z.shape) < self.params['mutation_probability']
        kind = self.params['mutation']
        if kind == 'uniform':
            new = self.uniform(len(Z))
        elif kind == 'gaussian':
            new = Z + self.params['mutation_scale'] * (self.xu - self.xl) * self.rng.standard_normal(Z.shape)
        else:
            new = polynomial_mutation(Z, self.xl, self.xu, self.params['mutation_eta'], self.rng)
        return np.clip(np.where(hit, new, Z), self.xl, self.xu)

    def _ranked_offspring(self, X: np.ndarray) -> np.ndarray:
        """Migration and mutation of a population sorted best first."""
        n = len(X)
        mu = emigration_rates(n, self.params['emigration'])
        immigrate = self.rng.random(X.shape) < (1.0 - mu)[:, None]
        sources = roulette(mu, self.rng, X.shape)
        return self._mutate(self._migrate(X, immigrate, sources))


class AggregateBBO(BBOOperators, ScalarAlgorithm):
    """BBO on the weighted sum of the objectives (the paper's aggregation method)."""

    name = 'aggregate_bbo'

    def _init_state(self) -> None:
        self.X = self.cost = None

    def _ask(self) -> np.ndarray:
        return self._ranked_offspring(self.X)

    def _absorb(self, X, F, cost) -> None:
        if self.X is not None:
            ne = self.params['elites']
            X, cost = np.vstack([X, self.X[:ne]]), np.concatenate([cost, self.cost[:ne]])
        order = np.argsort(cost, kind='stable')[:self.params['population_size']]
        self.X, self.cost = X[order], cost[order]
