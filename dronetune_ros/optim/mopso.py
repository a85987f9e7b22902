"""What the multi-objective PSOs share: the repository, the motion's coefficients and the turbulence.

The paper's scheme (the defaults) is Coello et al. 2004's MOPSO: a grid repository
(:mod:`.repository`), the PSO step of :mod:`.pso` with damped inertia, and a mutation whose rate
mu gives a probability ``pm = (1 - t)^(1/mu)`` at run progress t in [0, 1) (1 in the first move,
falling to 0); a particle mutating redraws one random variable uniformly within ``pm`` times the
range around it (as in Yarpiz' MOPSO). It is applied to the moved position before evaluation, so
the budget stays one evaluation per particle.

On multimodal problems that scheme collapses: once one point dominates the rest the repository
holds that point alone, every particle follows it, and inertia and mutation have decayed to
nothing by mid-run. Nebro et al. 2009's SMPSO keeps diversity, and its three parts are options:
``repository: archive`` (a non-dominated archive thinned by ``truncation``, leaders by a binary
tournament on crowding distance), ``velocity: smpso`` (w = 0.1, c1, c2 uniform in [1.5, 2.5] per
particle and move, Clerc's constriction ``chi = 2 / (2 - phi - sqrt(phi^2 - 4 phi))`` for
``phi = c1 + c2 > 4``, velocities clamped to half the range) and ``turbulence: polynomial`` (every
sixth particle gets polynomial mutation, index 20, probability 1/n_var per variable, at any stage
of the run).
"""
from __future__ import annotations

import numpy as np

from ..schema import Range
from .algorithm import Param
from .archive import TRUNCATION, Archive, ArchiveOwner
from .bbo import polynomial_mutation
from .pso import PSOOperators
from .repository import GridRepository


class MOPSOOperators(ArchiveOwner, PSOOperators):
    """Repository, motion and mutation for VEPSO and NSPSO (a mixin of a ParetoAlgorithm)."""

    PARAMS = {
        'velocity_limit': Param(0.0, 'velocity clamp as a fraction of the range; 0 = none (Yarpiz MOPSO)', range=Range(0.0)),
        'bound_handling': Param('clip', 'what a particle leaving the box does', choices=('bounce', 'clip', 'absorb')),
        'repository': Param('grid', "the front: Coello's grid repository (the paper) or a non-dominated archive "
                                    'thinned by truncation, leaders by crowding tournament (SMPSO)',
                            choices=('grid', 'archive')),
        'truncation': TRUNCATION,
        'velocity': Param('paper', "the paper's coefficients (w, w_damping, c1, c2) or SMPSO's constricted ones",
                          choices=('paper', 'smpso')),
        'turbulence': Param('mopso', "MOPSO's decaying mutation (the paper) or SMPSO's polynomial mutation of "
                                     'every sixth particle', choices=('mopso', 'polynomial')),
        'repository_size': Param(20, 'capacity of the repository, the front (the paper: 20 points)', range=Range(1)),
        'grids': Param(7, 'grid cells per objective (the paper: G_s = 7)', range=Range(1)),
        'inflation': Param(0.1, 'grid inflation rate (the paper: alpha = 0.1)', range=Range(0.0)),
        'deletion_pressure': Param(2.0, 'repository deletion selection pressure (the paper: gamma = 2)', range=Range(0.0)),
        'mutation_rate': Param(0.1, 'MOPSO mutation rate (the paper: mu = 0.1); 0 = no mutation', range=Range(0.0)),
    }

    def _start_repository(self, leader_pressure: float = 0.0) -> None:
        p = self.params
        if p['repository'] == 'archive':
            self.archive = Archive(p['repository_size'], self.n_var, self.n_obj, self._protected(), p['truncation'])
        else:
            self.archive = GridRepository(p['repository_size'], self.n_var, self.n_obj, p['grids'], p['inflation'],
                                          leader_pressure, p['deletion_pressure'], self._protected())

    def _coefficients(self, n: int) -> tuple:
        if self.params['velocity'] == 'paper':
            return super()._coefficients(n)
        c1, c2 = 1.5 + self.rng.random((2, n, 1))
        phi = c1 + c2
        chi = np.where(phi > 4.0, 2.0 / np.abs(2.0 - phi - np.sqrt(np.maximum(phi * phi - 4.0 * phi, 0.0))), 1.0)
        return 0.1, c1, c2, chi, 0.5

    def _turbulence(self, X: np.ndarray) -> np.ndarray:
        """The mutation of moved positions [n, d] for the generation being asked."""
        if self.params['turbulence'] == 'polynomial':
            X = X.copy()
            every = slice(0, None, 6)
            hit = self.rng.random(X[every].shape) < 1.0 / self.n_var
            mutated = polynomial_mutation(X[every], self.xl, self.xu, 20.0, self.rng)
            X[every] = np.clip(np.where(hit, mutated, X[every]), self.xl, self.xu)
            return X
        mu = self.params['mutation_rate']
        if mu == 0:
            return X
        t = (self.generation - 1) / max(self.params['iterations'] - 2, 1)
        pm = (1.0 - t) ** (1.0 / mu)
        n = len(X)
        hit = np.flatnonzero(self.rng.random(n) < pm)
        j = self.rng.integers(self.n_var, size=len(hit))
        dx = pm * (self.xu[j] - self.xl[j])
        lo = np.maximum(X[hit, j] - dx, self.xl[j])
        hi = np.minimum(X[hit, j] + dx, self.xu[j])
        X = X.copy()
        X[hit, j] = lo + (hi - lo) * self.rng.random(len(hit))
        return X
