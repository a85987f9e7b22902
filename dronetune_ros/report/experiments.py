"""What the reproduction runs: every experiment as a set of optimiser runs, sized full or quick.

A :class:`Run` is one optimiser run (algorithm, settings, seed); experiments that need the same run
share it (the default BBO run with seed 0 serves the convergence figure, the repeatability table,
the population-size row 50, the linear-emigration column...). Seeds are deterministic: trial i
uses seed i. Random search (:data:`BASELINE`) runs at every budget an aggregated table uses, with the
same seeds, so each figure has the baseline any tuning must beat beside it.
"""
from __future__ import annotations

from dataclasses import dataclass

#: Aggregate (single-objective) algorithms by short name, and the multi-objective ones.
AGGREGATE = {'bbo': 'aggregate_bbo', 'pso': 'aggregate_pso'}
MOO = ('vebbo', 'nsbbo', 'vepso', 'nspso')
#: The baseline: uniform random search in the same box, at the same budget, seeded with the conventional gains.
BASELINE = 'random_search'
#: The paper's sensitivity grids.
POPULATION_SIZES = (10, 25, 50, 60, 80, 100)
EMIGRATIONS = ('linear', 'sinusoidal')
C1C2 = ((3.0, 2.0), (2.0, 3.0), (2.0, 2.0), (2.0, 1.0), (1.0, 2.0))
INERTIAS = (0.5, 0.2, -0.2, -0.7)


@dataclass(frozen=True)
class Run:
    """One optimiser run: registry name, settings as sorted (name, value) pairs, seed."""

    algorithm: str
    settings: tuple
    seed: int

    @property
    def params(self) -> dict:
        return dict(self.settings)

    @property
    def budget(self) -> int:
        """Evaluations: population x iterations."""
        return self.params['population_size'] * self.params['iterations']

    def label(self) -> str:
        return ' '.join([self.algorithm] + [f'{k}={v}' for k, v in self.settings] + [f'seed={self.seed}'])


@dataclass(frozen=True)
class Plan:
    """Sizes of the reproduction; :meth:`full` is the paper's, :meth:`quick` a smoke-sized copy."""

    population: int = 50
    iterations: int = 30
    trials: int = 5              # convergence figure, gain table, trajectories
    repeats: int = 10            # repeatability, sensitivity tables, multi-objective seeds
    population_repeats: int = 10  # runs per population size
    timing_population: int = 32
    timing_pairs: int = 200       # seeds of the timing run, each timed sequential and parallel (each mode > 10 s)

    @classmethod
    def full(cls) -> Plan:
        return cls()

    @classmethod
    def quick(cls) -> Plan:
        return cls(population=10, iterations=5, trials=3, repeats=3, population_repeats=2, timing_population=8,
                   timing_pairs=3)

    def run(self, algorithm: str, seed: int, **settings) -> Run:
        settings.setdefault('population_size', self.population)
        settings.setdefault('iterations', self.iterations)
        return Run(algorithm, tuple(sorted(settings.items())), int(seed))

    def aggregate(self, name: str, seed: int, **settings) -> Run:
        """BBO or PSO (``name`` 'bbo' / 'pso') with the paper's defaults unless overridden."""
        return self.run(AGGREGATE[name], seed, **settings)

    def trial_runs(self, name: str) -> list[Run]:
        return [self.aggregate(name, i) for i in range(self.trials)]

    def repeat_runs(self, name: str, **settings) -> list[Run]:
        return [self.aggregate(name, i, **settings) for i in range(self.repeats)]

    def population_runs(self, name: str, size: int) -> list[Run]:
        return [self.aggregate(name, i, population_size=size) for i in range(self.population_repeats)]

    def baseline_runs(self, population_size: int | None = None, seeds: int | None = None) -> list[Run]:
        """Random search with seeds 0..seeds-1 (default: ``repeats``) at population x iterations
        (default: the plan's population)."""
        size = population_size or self.population
        return [self.run(BASELINE, i, population_size=size) for i in range(self.repeats if seeds is None else seeds)]

    def baseline_population_runs(self, size: int) -> list[Run]:
        return self.baseline_runs(size, self.population_repeats)

    def emigration_runs(self, function: str) -> list[Run]:
        if function == 'linear':  # the default: the same runs as the repeatability table
            return self.repeat_runs('bbo')
        return self.repeat_runs('bbo', emigration=function)

    def c1c2_runs(self, c1: float, c2: float) -> list[Run]:
        if (c1, c2) == (2.0, 2.0):
            return self.repeat_runs('pso')
        return self.repeat_runs('pso', c1=c1, c2=c2)

    def inertia_runs(self, w: float) -> list[Run]:
        if w == 0.5:
            return self.repeat_runs('pso')
        return self.repeat_runs('pso', w=w)

    def moo_runs(self, algorithm: str) -> list[Run]:
        """Seeds 0..repeats-1; seed 0 is the paper-style single run."""
        return [self.run(algorithm, i) for i in range(self.repeats)]

    def timing_runs(self) -> list[Run]:
        """The paper's sequential-vs-parallel BBO (population 32, 30 iterations, linear emigration), one per pair."""
        return [self.aggregate('bbo', i, population_size=self.timing_population) for i in range(self.timing_pairs)]

    def runs(self) -> list[Run]:
        """Every distinct optimiser run, in a fixed order (the timing run is separate)."""
        wanted = []
        for name in AGGREGATE:
            wanted += self.trial_runs(name) + self.repeat_runs(name)
            for size in POPULATION_SIZES:
                wanted += self.population_runs(name, size)
        for function in EMIGRATIONS:
            wanted += self.emigration_runs(function)
        for c1, c2 in C1C2:
            wanted += self.c1c2_runs(c1, c2)
        for w in INERTIAS:
            wanted += self.inertia_runs(w)
        for algorithm in MOO:
            wanted += self.moo_runs(algorithm)
        wanted += self.baseline_runs() + self.baseline_runs(seeds=self.trials)
        for size in POPULATION_SIZES:
            wanted += self.baseline_population_runs(size)
        return list(dict.fromkeys(wanted))

    def episodes(self) -> int:
        """Episodes the plan simulates, timing runs (each sequential and parallel) included."""
        return sum(r.budget for r in self.runs()) + 2 * sum(r.budget for r in self.timing_runs())
