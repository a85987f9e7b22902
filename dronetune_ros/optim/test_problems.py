"""Benchmark problems: the sphere, ZDT1-4 (Zitzler, Deb & Thiele 2000), DTLZ1-2 (Deb et al. 2002).

Each multi-objective problem knows its true front (``pareto_front``) and that front's ``ideal`` and
``nadir`` points, which is what pymoo's hypervolume convention normalises by.
"""
from __future__ import annotations

import numpy as np

from ..metrics import nondominated
from .problem import Problem


class Sphere(Problem):
    """sum x_i^2 over [-5.12, 5.12]^n; optimum 0 at the origin."""

    def __init__(self, n_var: int = 10):
        super().__init__(n_var, 1, -5.12, 5.12)

    def _evaluate(self, X):
        return np.sum(X * X, axis=1, keepdims=True)


class ZDT(Problem):
    """ZDT1/2/3 with n variables in [0, 1]; the front has g = 1. Reference point (1.1, 1.1)."""

    reference_point = np.array([1.1, 1.1])
    ideal, nadir = np.zeros(2), np.ones(2)

    def __init__(self, n_var: int = 30, xl=0.0, xu=1.0):
        super().__init__(n_var, 2, xl, xu)

    def _g(self, X):
        return 1.0 + 9.0 * X[:, 1:].sum(axis=1) / (self.n_var - 1)

    def _evaluate(self, X):
        f1 = X[:, 0]
        g = self._g(X)
        return np.column_stack([f1, g * self._h(f1 / g, f1)])

    def pareto_front(self, n: int = 1000) -> np.ndarray:
        f1 = np.linspace(0.0, 1.0, n)
        F = np.column_stack([f1, self._h(f1, f1)])
        return F[nondominated(F)]


class ZDT1(ZDT):
    @staticmethod
    def _h(r, f1):
        return 1.0 - np.sqrt(r)


class ZDT2(ZDT):
    @staticmethod
    def _h(r, f1):
        return 1.0 - r * r


class ZDT3(ZDT):
    # the disconnected front's extremes (from 10^6 points of f1 in [0, 1])
    ideal, nadir = np.array([0.0, -0.773369]), np.array([0.851833, 1.0])

    @staticmethod
    def _h(r, f1):
        return 1.0 - np.sqrt(r) - r * np.sin(10.0 * np.pi * f1)


class ZDT4(ZDT1):
    """ZDT1's front behind a Rastrigin g: 21^9 local fronts; x1 in [0, 1], the other 9 in [-5, 5]."""

    def __init__(self, n_var: int = 10):
        super().__init__(n_var, np.r_[0.0, np.full(n_var - 1, -5.0)], np.r_[1.0, np.full(n_var - 1, 5.0)])

    def _g(self, X):
        x = X[:, 1:]
        return 1.0 + 10.0 * (self.n_var - 1) + np.sum(x * x - 10.0 * np.cos(4.0 * np.pi * x), axis=1)


def das_dennis(n_obj: int, partitions: int) -> np.ndarray:
    """All points of the unit simplex whose coordinates are multiples of 1/partitions (Das & Dennis 1998)."""
    from pymoo.util.ref_dirs import get_reference_directions
    return get_reference_directions('das-dennis', n_obj, n_partitions=partitions)


class DTLZ(Problem):
    """DTLZ with k objectives and ``n_obj + k_distance - 1`` variables in [0, 1]; ideal point 0."""

    k_distance = 10

    def __init__(self, n_var: int | None = None, n_obj: int = 3):
        super().__init__(n_obj + self.k_distance - 1 if n_var is None else n_var, n_obj, 0.0, 1.0)
        self.reference_point = np.full(n_obj, 1.1)
        self.ideal = np.zeros(n_obj)

    def pareto_front(self) -> np.ndarray:
        """A Das-Dennis lattice of the front (~500 points), the reference for IGD+."""
        return self._on_front(das_dennis(self.n_obj, {2: 499, 3: 30, 4: 12}.get(self.n_obj, 8)))


class DTLZ1(DTLZ):
    """Linear front sum(f) = 1/2 behind a Rastrigin-like g (11^k - 1 local fronts); k = 5."""

    k_distance = 5

    def __init__(self, n_var: int | None = None, n_obj: int = 3):
        super().__init__(n_var, n_obj)
        self.nadir = np.full(n_obj, 0.5)

    def _evaluate(self, X):
        k = self.n_obj
        z = X[:, k - 1:] - 0.5
        g = 100.0 * (z.shape[1] + np.sum(z * z - np.cos(20.0 * np.pi * z), axis=1))
        ones = np.ones((len(X), 1))
        prod = np.cumprod(np.hstack([ones, X[:, :k - 1]]), axis=1)[:, ::-1]      # f_m: prod of the first k-m x
        rest = np.hstack([ones, 1.0 - X[:, k - 2::-1]])                          # times (1 - the next x)
        return 0.5 * (1.0 + g)[:, None] * prod * rest

    @staticmethod
    def _on_front(D):
        return 0.5 * D


class DTLZ2(DTLZ):
    """The front is the positive part of the unit sphere; k = 10 (12 variables for 3 objectives)."""

    def __init__(self, n_var: int | None = None, n_obj: int = 3):
        super().__init__(n_var, n_obj)
        self.nadir = np.ones(n_obj)

    def _evaluate(self, X):
        k = self.n_obj
        g = np.sum((X[:, k - 1:] - 0.5) ** 2, axis=1)
        angle = 0.5 * np.pi * X[:, :k - 1]
        ones = np.ones((len(X), 1))
        cos = np.cumprod(np.hstack([ones, np.cos(angle)]), axis=1)[:, ::-1]      # f_m: prod of the first k-m cos
        sin = np.hstack([ones, np.sin(angle[:, ::-1])])                         # times sin of the next angle
        return (1.0 + g)[:, None] * cos * sin

    @staticmethod
    def _on_front(D):
        return D / np.linalg.norm(D, axis=1, keepdims=True)
