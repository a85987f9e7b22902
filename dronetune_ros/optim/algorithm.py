"""Ask/tell algorithm bases: parameters, seeding, budget, history, checkpointable state.

A run is ``setup`` then, while ``has_next()``, ``X = ask()``, evaluate X, ``tell(F)``. Generation 0
is the initial population (seed vectors first, the rest uniform in the box); every generation
evaluates ``population_size`` points, so a run costs ``population_size * iterations`` evaluations.
All randomness comes from one ``numpy.random.Generator``, so the same seed and the same told
objectives give the same asks: a run's checkpoint is its evaluated points, replayed into a fresh
algorithm (``tuning.Tuning``). An algorithm holds no reference to the problem (only its bounds).
"""
from __future__ import annotations

import time
from abc import ABC, abstractmethod
import numpy as np

from ..metrics import hypervolume
from ..schema import Field, Range
from .problem import check_objectives
from .result import OptimizeResult


def roulette(weights: np.ndarray, rng: np.random.Generator, size=None):
    """Indices drawn with probability proportional to the non-negative ``weights``."""
    cum = np.cumsum(weights)
    return np.minimum(np.searchsorted(cum, rng.random(size) * cum[-1], side='right'), len(cum) - 1)


#: An algorithm's parameter is a field of the one schema.
Param = Field


class Algorithm(ABC):
    """Base of every optimiser; subclasses declare ``name``, ``PARAMS`` and the three hooks."""

    name = 'algorithm'
    #: "ours" (this project's), "pymoo" (wrapped from pymoo) or "baseline" (references to beat).
    family = 'ours'
    PARAMS = {
        'population_size': Param(50, 'points evaluated per generation (the paper: 50)', range=Range(2)),
        'iterations': Param(30, 'generations, the initial one included (the paper: 30)', range=Range(1)),
    }

    def __init__(self, **params):
        specs = self.parameter_specs()
        unknown = sorted(set(params) - set(specs))
        if unknown:
            raise ValueError(f'{self.name}: unknown parameter {unknown[0]!r}; known: {", ".join(specs)}')
        self.params = {key: spec.default for key, spec in specs.items()}
        self.params.update({key: specs[key].check(f'{self.name}: parameter {key!r}', value) for key, value in params.items()})
        self._check_params()
        self.generation = None

    @classmethod
    def parameter_specs(cls) -> dict:
        """All parameters, base classes' first."""
        specs = {}
        for klass in reversed(cls.__mro__):
            specs.update(getattr(klass, 'PARAMS', {}))
        return specs

    @classmethod
    def defaults(cls) -> dict:
        """Parameter name -> default value (ROS-typed: int, float, bool, str, list of float)."""
        return {key: (list(spec.default) if isinstance(spec.default, list) else spec.default)
                for key, spec in cls.parameter_specs().items()}

    def _check_params(self) -> None:
        """Cross-parameter checks (e.g. elites against the population); raise ValueError."""

    # -- run ---------------------------------------------------------------------------------------
    def setup(self, problem, seed=None, initial=None) -> 'Algorithm':
        """Start a run on ``problem``; ``seed`` is an int, a Generator or None; ``initial`` seed vectors."""
        if isinstance(seed, np.random.Generator):
            self.rng, self.seed = seed, None
        else:
            if seed is not None and (not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0):
                raise ValueError(f'seed must be an integer >= 0, a numpy Generator or None, got {seed!r}')
            self.seed = None if seed is None else int(seed)
            self.rng = np.random.default_rng(self.seed)
        self.n_var, self.n_obj = problem.n_var, problem.n_obj
        self.xl, self.xu = np.array(problem.xl, dtype=float), np.array(problem.xu, dtype=float)
        ref = getattr(problem, 'reference_point', None)
        self.reference_point = None if ref is None else np.asarray(ref, dtype=float)
        self.problem_name = getattr(problem, 'name', type(problem).__name__)
        self.initial = self._seed_vectors(initial)
        self.generation, self.n_evals, self.history = 0, 0, []
        self._pending, self._evaluated = None, []
        self._elapsed, self._mark = 0.0, time.perf_counter()
        self._setup()
        return self

    def _seed_vectors(self, initial) -> np.ndarray:
        if initial is None:
            return np.empty((0, self.n_var))
        X0 = np.atleast_2d(np.asarray(initial, dtype=float))
        if X0.ndim != 2 or X0.shape[1] != self.n_var:
            raise ValueError(f'initial vectors must have shape (m, {self.n_var}), got {np.shape(initial)}')
        if len(X0) > self.params['population_size']:
            raise ValueError(f'{len(X0)} initial vectors exceed population_size {self.params["population_size"]}')
        bad = ~np.isfinite(X0) | (X0 < self.xl) | (X0 > self.xu)
        if bad.any():
            row, col = map(int, np.argwhere(bad)[0])
            raise ValueError(f'initial vector {row}: variable {col} = {X0[row, col]!r} is outside '
                             f'[{self.xl[col]}, {self.xu[col]}]')
        return X0

    def has_next(self) -> bool:
        """True while generations remain in the budget."""
        self._require_setup()
        return self.generation < self.params['iterations']

    def ask(self) -> np.ndarray:
        """The next generation to evaluate [n, d]; asking again before ``tell`` returns the same."""
        if not self.has_next():
            raise RuntimeError(f'{self.name}: the budget of {self.params["iterations"]} generations is spent')
        if self._pending is None:
            X = self._initial_population() if self.generation == 0 else self._ask()
            self._pending = np.clip(X, self.xl, self.xu)
        return self._pending.copy()

    def tell(self, F) -> dict:
        """Objectives [n, k] of the points last asked for; returns this generation's history entry."""
        if self._pending is None:
            raise RuntimeError(f'{self.name}: tell() without a pending ask()')
        X = self._pending
        F = check_objectives(F, len(X), self.n_obj, self.name).copy()
        self._pending = None
        self._evaluated.append((X.copy(), F.copy()))  # the record is ours: algorithms may update theirs
        self._tell(X, F)
        self.generation += 1
        self.n_evals += len(X)
        now = time.perf_counter()
        self._elapsed += now - self._mark
        self._mark = now
        info = {'generation': self.generation - 1, 'evaluations': self.n_evals, **self._progress(),
                'elapsed': self._elapsed}
        self.history.append(info)
        return info

    def result(self) -> OptimizeResult:
        """The outcome so far (complete once ``has_next()`` is False)."""
        self._require_setup()
        X_all = np.concatenate([x for x, _ in self._evaluated]) if self._evaluated else np.empty((0, self.n_var))
        F_all = np.concatenate([f for _, f in self._evaluated]) if self._evaluated else np.empty((0, self.n_obj))
        x, f, cost = self._best()
        return OptimizeResult(x=x, f=f, cost=cost, history=list(self.history), n_evals=self.n_evals,
                              elapsed=self._elapsed, algorithm=self.name, seed=self.seed,
                              problem=self.problem_name, params=dict(self.params),
                              X_evaluated=X_all, F_evaluated=F_all)

    def _require_setup(self):
        if self.generation is None:
            raise RuntimeError(f'{self.name}: call setup(problem, seed, initial) first')

    def _initial_population(self) -> np.ndarray:
        n = self.params['population_size'] - len(self.initial)
        return np.vstack([self.initial, self.uniform(n)])

    def uniform(self, n: int) -> np.ndarray:
        """n points uniform in the box."""
        return self.xl + (self.xu - self.xl) * self.rng.random((n, self.n_var))

    # -- hooks -------------------------------------------------------------------------------------
    @abstractmethod
    def _setup(self) -> None:
        """Initialise the algorithm's state (bounds, rng and seed vectors are set)."""

    @abstractmethod
    def _ask(self) -> np.ndarray:
        """Candidates of generation >= 1 (clipped to the box by ``ask``)."""

    @abstractmethod
    def _tell(self, X: np.ndarray, F: np.ndarray) -> None:
        """Absorb the evaluated generation (``self.generation`` is still its index)."""

    @abstractmethod
    def _progress(self) -> dict:
        """This generation's figures for the history."""

    @abstractmethod
    def _best(self) -> tuple:
        """(x, f, cost) for the result."""


class ScalarAlgorithm(Algorithm):
    """Aggregation: minimise the weighted sum ``F @ weights`` of the objectives."""

    PARAMS = {'weights': Param([1.0], 'objective weights; one value applies to every objective')}

    def _setup(self) -> None:
        w = np.asarray(self.params['weights'], dtype=float)
        if w.size not in (1, self.n_obj):
            raise ValueError(f'{self.name}: weights must have 1 or {self.n_obj} values, got {w.size}')
        self.weights = np.broadcast_to(w, (self.n_obj,)).copy()
        self.best_x = self.best_f = None
        self.best_cost = np.inf
        self._mean_cost = np.nan
        self._init_state()

    def _tell(self, X, F) -> None:
        cost = F @ self.weights
        self._mean_cost = float(cost.mean())
        i = int(np.argmin(cost))
        if cost[i] < self.best_cost:
            self.best_x, self.best_f, self.best_cost = X[i].copy(), F[i].copy(), float(cost[i])
        self._absorb(X, F, cost)

    def _progress(self) -> dict:
        return {'best_cost': self.best_cost, 'mean_cost': self._mean_cost}

    def _best(self) -> tuple:
        return self.best_x, self.best_f, self.best_cost

    @abstractmethod
    def _init_state(self) -> None:
        """Algorithm state before generation 0."""

    @abstractmethod
    def _absorb(self, X, F, cost) -> None:
        """Update the state with the evaluated generation and its costs."""


class ParetoAlgorithm(Algorithm):
    """Multi-objective: ``self.archive`` (anything with X and F) holds the front that is the result."""

    def _progress(self) -> dict:
        info = {'front_size': len(self.archive.F)}
        if self.reference_point is not None:
            info['hypervolume'] = hypervolume(self.archive.F, self.reference_point)
        return info

    def _best(self) -> tuple:
        return self.archive.X.copy(), self.archive.F.copy(), None
