"""The optimisers' quality floors: each is a median over SEEDS, so that no floor rests on one run.

Seeded runs are not bitwise the same on every CPU of a kind: numpy dispatches exp, log and power
to AVX-512 kernels where the CPU has them, and a last-bit difference grows into another run. Each
floor sits below the lowest median measured with and without AVX-512 (``scripts/floors.sh`` prints
both, docs/algorithms.md "Quality floors" records them), and ``test_optim.py`` checks every floor
under both dispatches in one suite run.

``python test/floors.py [--seeds N] [NAME...]`` prints (over seeds 1-N) each case's values per seed, its median and its bound as
JSON lines.
"""
from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from dronetune_ros.metrics import hypervolume, igd_plus  # noqa: E402
from dronetune_ros.optim import make_algorithm, minimize  # noqa: E402
from dronetune_ros.optim.test_problems import DTLZ1, DTLZ2, ZDT1, ZDT3, ZDT4, Sphere  # noqa: E402

#: Seeds of every floor's median.
SEEDS = (1, 2, 3, 4, 5)
#: The documented options that lift the BBO family beyond the paper's operators (docs/algorithms.md).
BBO_OPTIONS = dict(elites=100, mutation='gaussian', mutation_scale=0.1, mutation_probability=1 / 30,
                   archive_size=100)
#: Plus-selection over 100 (issue 12).
PLUS = dict(population_size=100, elites=100, archive_size=100, mutation_probability=0.1)


def pymoo_hv(problem, F) -> float:
    """Hypervolume in pymoo's convention: normalised by the true front's ideal and nadir, reference 1.1."""
    return hypervolume((np.atleast_2d(F) - problem.ideal) / (problem.nadir - problem.ideal), 1.1)


@dataclass(frozen=True)
class Floor:
    """The median of ``measure(seed)`` over SEEDS is at least ``floor`` or at most ``ceiling``."""

    name: str
    measure: Callable[[int], float]
    floor: float | None = None
    ceiling: float | None = None

    def values(self, seeds=SEEDS) -> list:
        return [float(self.measure(seed)) for seed in seeds]

    def holds(self, median: float) -> bool:
        return ((self.floor is None or median >= self.floor)
                and (self.ceiling is None or median <= self.ceiling))


def _run(problem, name, seed, **options):
    return minimize(problem, make_algorithm(name, **options), seed=seed)


def _zdt1_hv(name, options):
    return lambda seed: hypervolume(_run(ZDT1(), name, seed, population_size=100, iterations=100, **options).f,
                                    ZDT1().reference_point)


def _niching(problem, iterations, survival, truncation):
    return lambda seed: pymoo_hv(problem, _run(problem, 'nsbbo', seed, iterations=iterations, mutation='polynomial',
                                               survival=survival, truncation=truncation, **PLUS).f)


def _bench(problem, step: bool):
    """NSBBO with bench_options (on ZDT4 without the step they are the copy-migration case above)."""
    from dronetune_ros.bench.moo import bench_options
    options = bench_options('nsbbo', problem.n_var, 100)
    if not step:
        options = dict(options, differential_probability=0.0)
    return lambda seed: pymoo_hv(problem, _run(problem, 'nsbbo', seed, population_size=100, iterations=150,
                                               **options).f)


def _dtlz1_g(p):
    """DTLZ1's median g over the front (sum f = (1 + g) / 2)."""
    def measure(seed):
        f = _run(DTLZ1(), 'nsbbo', seed, iterations=150, mutation='polynomial', survival='auto', truncation='auto',
                 differential_probability=p, **PLUS).f
        return np.median(2 * f.sum(axis=1) - 1)
    return measure


def _smpso(paper: bool, what: str):
    """ZDT4's IGD+ or front size with the paper's grid repository or SMPSO's archive and motion."""
    extra = {} if paper else dict(repository='archive', velocity='smpso', turbulence='polynomial')

    def measure(seed):
        f = _run(ZDT4(), 'nspso', seed, population_size=100, iterations=100, repository_size=100, **extra).f
        return igd_plus(f, ZDT4().pareto_front()) if what == 'igd' else len(f)
    return measure


def _mutation(kind: str):
    """ZDT4 at 25,000 evaluations: polynomial steps refine where one fixed Gaussian step cannot (at
    10,000 the two overlapped over 15 seeds: medians 0.68 and 0.65)."""
    return lambda seed: pymoo_hv(ZDT4(), _run(ZDT4(), 'nsbbo', seed, iterations=250, mutation=kind, **PLUS).f)


FLOORS = [
    Floor('zdt1_nsbbo_hv', _zdt1_hv('nsbbo', BBO_OPTIONS), floor=0.80),
    Floor('zdt1_nspso_hv', _zdt1_hv('nspso', dict(repository_size=100)), floor=0.80),
    Floor('zdt1_vebbo_hv', _zdt1_hv('vebbo', BBO_OPTIONS), floor=0.60),
    Floor('zdt1_vepso_hv', _zdt1_hv('vepso', dict(repository_size=100)), floor=0.60),
    Floor('zdt1_nspso_paper_repository_hv', _zdt1_hv('nspso', {}), floor=0.80),
    Floor('zdt1_nspso_paper_repository_size', lambda seed: len(_run(ZDT1(), 'nspso', seed, population_size=100,
                                                                    iterations=100).f), floor=20, ceiling=20),
    Floor('zdt1_nsga2_hv', _zdt1_hv('nsga2', {}), floor=0.80),
    Floor('zdt3_nsbbo_hv', lambda seed: hypervolume(_run(ZDT3(), 'nsbbo', seed, population_size=100, iterations=100,
                                                         **BBO_OPTIONS).f, 1.1), floor=1.25),
    Floor('sphere_aggregate_bbo_gaussian_cost', lambda seed: _run(
        Sphere(10), 'aggregate_bbo', seed, population_size=50, iterations=200, mutation='gaussian',
        mutation_probability=0.1, mutation_scale=0.02).cost, ceiling=1e-3),
    Floor('sphere_aggregate_pso_cost', lambda seed: _run(Sphere(10), 'aggregate_pso', seed, population_size=50,
                                                         iterations=200).cost, ceiling=1e-3),
    Floor('sphere_papers_plain_bbo_cost', lambda seed: _run(Sphere(10), 'aggregate_bbo', seed, population_size=50,
                                                            iterations=200).cost, floor=1e-3),
    Floor('sphere4_sinusoidal_bbo_cost', lambda seed: _run(
        Sphere(4), 'aggregate_bbo', seed, emigration='sinusoidal', mutation='gaussian', mutation_probability=0.2,
        mutation_scale=0.02).cost, ceiling=0.05),
    Floor('zdt4_polynomial_hv', _mutation('polynomial'), floor=0.86),
    Floor('zdt4_gaussian_hv', _mutation('gaussian'), ceiling=0.855),
    Floor('dtlz2_5obj_reference_directions_hv', _niching(DTLZ2(n_obj=5), 60, 'reference_directions', 'auto'),
          floor=1.15),
    Floor('dtlz2_5obj_crowding_hv', _niching(DTLZ2(n_obj=5), 60, 'crowding', 'crowding'), ceiling=0.5),
    Floor('dtlz1_reference_directions_hv', _niching(DTLZ1(), 250, 'reference_directions', 'auto'), floor=1.10),
    Floor('dtlz1_crowding_hv', _niching(DTLZ1(), 250, 'crowding', 'crowding'), ceiling=1.09),
    Floor('zdt4_differential_step_hv', lambda seed: pymoo_hv(ZDT4(), _run(
        ZDT4(), 'nsbbo', seed, iterations=150, mutation='polynomial', survival='auto', truncation='auto',
        differential_probability=0.3, **PLUS).f), floor=0.855),
    Floor('zdt4_copy_migration_hv', lambda seed: pymoo_hv(ZDT4(), _run(
        ZDT4(), 'nsbbo', seed, iterations=150, mutation='polynomial', survival='auto', truncation='auto',
        differential_probability=0.0, **PLUS).f), ceiling=0.85),
    Floor('dtlz1_differential_step_g', _dtlz1_g(0.3), ceiling=1e-3),
    Floor('dtlz1_copy_migration_g', _dtlz1_g(0.0), floor=2e-3),
    Floor('zdt4_bench_options_hv', _bench(ZDT4(), True), floor=0.855),
    Floor('dtlz1_bench_options_hv', _bench(DTLZ1(), True), floor=1.115),
    Floor('dtlz1_bench_options_without_step_hv', _bench(DTLZ1(), False), ceiling=1.112),
    Floor('zdt4_smpso_igd', _smpso(False, 'igd'), ceiling=5.0),
    Floor('zdt4_paper_repository_igd', _smpso(True, 'igd'), floor=10.0),
    Floor('zdt4_smpso_front_size', _smpso(False, 'size'), floor=50),
    Floor('zdt4_paper_repository_front_size', _smpso(True, 'size'), ceiling=10),
    Floor('sphere_cmaes_cost', lambda seed: _run(Sphere(10), 'cmaes', seed, population_size=20, iterations=100).cost,
          ceiling=1e-5),
    Floor('sphere_random_search_cost', lambda seed: _run(Sphere(10), 'random_search', seed, population_size=20,
                                                         iterations=100).cost, floor=1.0),
]
BY_NAME = {f.name: f for f in FLOORS}


def main(args) -> None:
    seeds = SEEDS
    if args[:1] == ['--seeds']:
        seeds, args = tuple(range(1, int(args[1]) + 1)), args[2:]
    for case in (BY_NAME[n] for n in args) if args else FLOORS:
        values = case.values(seeds)
        median = float(np.median(values))
        print(json.dumps({'name': case.name, 'values': values, 'median': median, 'floor': case.floor,
                          'ceiling': case.ceiling, 'holds': case.holds(median)}), flush=True)


if __name__ == '__main__':
    main(sys.argv[1:])
