"""Optimisers: interface, validation, determinism, checkpoint replay, and quality floors on real runs."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dronetune_ros.metrics import hypervolume, nondominated
from dronetune_ros.optim import (ALGORITHMS, PARETO_ALGORITHMS, Problem, algorithm_parameters, make_algorithm,
                                 minimize)
from dronetune_ros.optim.archive import Archive
from dronetune_ros.optim.bbo import emigration_rates, polynomial_mutation
from dronetune_ros.optim.reference_directions import reference_directions, spread_directions
from dronetune_ros.optim.repository import GridRepository
from dronetune_ros.optim.survival import truncate
from dronetune_ros.optim.test_problems import DTLZ2, ZDT1, Sphere
from floors import FLOORS
from patience import patience

SMALL = dict(population_size=12, iterations=6)


def _problem_for(name):
    return Sphere(4) if name.startswith('aggregate') else ZDT1(5)


def _same(a, b):
    return (np.array_equal(a.x, b.x) and np.array_equal(a.f, b.f) and np.array_equal(a.X_evaluated, b.X_evaluated)
            and [{k: v for k, v in h.items() if k != 'elapsed'} for h in a.history]
            == [{k: v for k, v in h.items() if k != 'elapsed'} for h in b.history])


def test_registry_names_and_ros_typed_defaults():
    assert set(ALGORITHMS) == {'aggregate_bbo', 'aggregate_pso', 'vebbo', 'nsbbo', 'vepso', 'nspso', 'random_search',
                               'nsga2', 'nsga3', 'moead', 'smsemoa', 'cmaes'}
    assert {ALGORITHMS[n].family for n in ('nsga2', 'nsga3', 'moead', 'smsemoa')} == {'pymoo'}
    assert {ALGORITHMS[n].family for n in ('random_search', 'cmaes')} == {'baseline'}
    assert set(PARETO_ALGORITHMS) == {'vebbo', 'nsbbo', 'vepso', 'nspso', 'nsga2', 'nsga3', 'moead', 'smsemoa'}
    for name in ALGORITHMS:
        params = algorithm_parameters(name)
        assert params['population_size'] == 50 and params['iterations'] == 30
        for value in params.values():
            assert type(value) in (int, float, bool, str, list)
            if isinstance(value, list):
                assert all(type(v) is float for v in value)
    bbo, pso, nspso = algorithm_parameters('aggregate_bbo'), algorithm_parameters('aggregate_pso'), \
        algorithm_parameters('nspso')
    assert (bbo['elites'], bbo['emigration']) == (2, 'linear')
    assert (pso['w'], pso['w_damping'], pso['c1'], pso['c2']) == (0.5, 0.99, 2.0, 2.0)
    assert (nspso['grids'], nspso['inflation'], nspso['leader_pressure'], nspso['deletion_pressure'],
            nspso['mutation_rate']) == (7, 0.1, 2.0, 2.0, 0.1)


class NaNAt(Problem):
    def __init__(self, xl=0.0, xu=1.0):
        super().__init__(2, 2, xl, xu)

    def _evaluate(self, X):
        F = np.column_stack([X[:, 0], 1 - X[:, 0]])
        F[3, 1] = np.nan
        return F


@pytest.mark.parametrize('call, word', [
    (lambda: make_algorithm('nsga7'), 'nsga7'),
    (lambda: make_algorithm('nsbbo', colour=3), 'colour'),
    (lambda: make_algorithm('nsbbo', population_size=2, elites=3), '3 elites'),
    (lambda: make_algorithm('nsbbo', population_size=1), 'population_size'),
    (lambda: make_algorithm('aggregate_bbo', population_size=3, elites=4), 'too small'),
    (lambda: make_algorithm('aggregate_pso', w_damping=1.5), 'w_damping'),
    (lambda: make_algorithm('vebbo', emigration='cubic'), 'emigration'),
    (lambda: make_algorithm('nsbbo', differential_probability=1.5), 'differential_probability'),
    (lambda: make_algorithm('nspso', iterations=2.5), 'iterations'),
    (lambda: make_algorithm('aggregate_pso', weights=[]), 'weights'),
    (lambda: NaNAt(xl=[0, 5], xu=[1, 4]), r'xl\[1\] = 5.0 is above'),
    (lambda: minimize(ZDT1(5), make_algorithm('vepso', population_size=1, iterations=2)), 'population_size'),
    (lambda: minimize(ZDT1(5), 'nsbbo', initial=[[2.0, 0, 0, 0, 0]]), 'outside'),
    (lambda: minimize(ZDT1(5), make_algorithm('aggregate_bbo', weights=[1.0, 2.0, 3.0])), 'weights'),
])
def test_bad_input_raises_value_error_naming_it(call, word):
    with pytest.raises(ValueError, match=word):
        call()


def test_nan_from_evaluate_names_the_row():
    with pytest.raises(ValueError, match='row 3'):
        minimize(NaNAt(), 'nsbbo')
    algo = make_algorithm('nspso', **SMALL).setup(ZDT1(5), seed=0)
    F = np.ones((12, 2))
    F[5, 0] = np.nan
    algo.ask()
    with pytest.raises(ValueError, match='row 5'):
        algo.tell(F)


@pytest.mark.parametrize('name', sorted(ALGORITHMS))
def test_same_seed_same_result_other_seed_other_result(name):
    problem = _problem_for(name)
    a, b, c = (minimize(problem, make_algorithm(name, **SMALL), seed=s) for s in (7, 7, 8))
    assert _same(a, b)
    assert not np.array_equal(a.X_evaluated, c.X_evaluated)


@pytest.mark.parametrize('name', sorted(ALGORITHMS))
def test_replaying_recorded_generations_continues_exactly(name):
    """The checkpoint contract: a fresh algorithm told the recorded objectives asks the recorded points."""
    problem = _problem_for(name)
    whole = minimize(problem, make_algorithm(name, **SMALL), seed=3)
    sizes = np.diff([0] + [h['evaluations'] for h in whole.history])
    algo = make_algorithm(name, **SMALL).setup(problem, seed=3)
    start = 0
    for size in sizes[:3]:
        asked = algo.ask()
        assert np.array_equal(asked, whole.X_evaluated[start:start + size])
        algo.tell(whole.F_evaluated[start:start + size])
        start += size
    while algo.has_next():
        algo.tell(problem.evaluate(algo.ask()))
    assert _same(algo.result(), whole)


@pytest.mark.parametrize('name', ['nsbbo', 'vebbo', 'nspso', 'vepso'])
@pytest.mark.parametrize('n_obj', [3, 4])
def test_replay_with_the_benchmark_options_continues_exactly(name, n_obj):
    """The options of issue 12 (differential steps, hypervolume and niching truncation) replay too."""
    from dronetune_ros.bench.moo import bench_options
    problem = DTLZ2(n_var=6, n_obj=n_obj)
    options = dict(population_size=12, iterations=6, **bench_options(name, problem.n_var, 12))
    whole = minimize(problem, make_algorithm(name, **options), seed=4)
    algo = make_algorithm(name, **options).setup(problem, seed=4)
    for start in range(0, whole.n_evals, 12):
        assert np.array_equal(algo.ask(), whole.X_evaluated[start:start + 12])
        algo.tell(whole.F_evaluated[start:start + 12])
    assert _same(algo.result(), whole)


@pytest.mark.parametrize('name', sorted(ALGORITHMS))
def test_recorded_evaluations_are_what_was_evaluated(name):
    # VEPSO once updated its personal-best objectives in place, in the array also kept as the record
    problem = _problem_for(name)
    result = minimize(problem, make_algorithm(name, **SMALL), seed=5)
    assert np.array_equal(result.F_evaluated, problem.evaluate(result.X_evaluated))


@pytest.mark.parametrize('name', sorted(ALGORITHMS))
def test_budget_history_and_seed_vectors(name):
    problem = _problem_for(name)
    seeds = np.full((2, problem.n_var), 0.25)
    seen = []
    result = minimize(problem, make_algorithm(name, **SMALL), seed=1, initial=seeds, callback=seen.append)
    assert result.n_evals == 72 and len(result.history) == 6 and seen == result.history
    assert np.array_equal(result.X_evaluated[:2], seeds)
    assert np.all((result.X_evaluated >= problem.xl) & (result.X_evaluated <= problem.xu))
    # the record of every evaluation is what was evaluated (VEPSO once updated its generation-0 F in place)
    assert np.array_equal(result.F_evaluated, problem.evaluate(result.X_evaluated))
    assert [h['evaluations'] for h in result.history] == [12 * (g + 1) for g in range(6)]
    assert result.algorithm == name and result.seed == 1
    if name in PARETO_ALGORITHMS:
        assert result.cost is None and nondominated(result.f).all()
        assert {'front_size', 'hypervolume'} <= set(result.history[-1])
        # the archive holds the non-dominated evaluations, up to its capacity
        assert len(result.f) <= 20 and np.isin(result.f, result.F_evaluated).all()
    else:
        best = result.F_evaluated.sum(axis=1).min()
        assert result.cost == best == result.history[-1]['best_cost']


def test_ask_is_idempotent_and_tell_needs_ask():
    algo = make_algorithm('nsbbo', **SMALL).setup(ZDT1(5), seed=0)
    assert np.array_equal(algo.ask(), algo.ask())
    algo.tell(np.ones((12, 2)))
    with pytest.raises(RuntimeError):
        algo.tell(np.ones((12, 2)))


def test_weights_steer_aggregation():
    result = minimize(ZDT1(5), make_algorithm('aggregate_pso', weights=[1.0, 0.0], population_size=20,
                                              iterations=20), seed=0)
    assert result.f[0] < 1e-6


def test_emigration_rates_are_the_papers():
    assert np.allclose(emigration_rates(50, 'linear'), (51 - np.arange(1, 51)) / 51)
    sin = emigration_rates(50, 'sinusoidal')
    assert np.all(np.diff(sin) < 0) and 0.99 < sin[0] < 1 and 0 < sin[-1] < 0.01


def test_blend_one_and_no_mutation_copies_the_parents():
    algo = make_algorithm('aggregate_bbo', blend=1.0, mutation_probability=0.0, **SMALL).setup(Sphere(3), seed=0)
    algo.tell(Sphere(3).evaluate(algo.ask()))
    assert np.array_equal(np.sort(algo.ask(), axis=0), np.sort(algo.X, axis=0))


def test_test_problems_fronts():
    zdt, dtlz = ZDT1(), DTLZ2()
    X = np.random.default_rng(0).random((50, 12))
    X[:, 2:] = 0.5                                   # DTLZ2's g = 0: points on the unit sphere
    assert np.allclose(np.linalg.norm(dtlz.evaluate(X), axis=1), 1.0)
    x = np.zeros((5, 30))
    x[:, 0] = np.linspace(0, 1, 5)                   # ZDT's g = 1: points on the front
    assert np.allclose(zdt.evaluate(x)[:, 1], 1 - np.sqrt(x[:, 0]))
    assert hypervolume(zdt.pareto_front(), 1.1) == pytest.approx(0.1 * 1.1 + 0.1 + 2 / 3, abs=1e-3)


@pytest.mark.parametrize('mode', ['bounce', 'clip', 'absorb'])
def test_pso_bound_handling_keeps_the_box(mode):
    result = minimize(Sphere(3), make_algorithm('aggregate_pso', bound_handling=mode, velocity_limit=0.0, w=1.2,
                                                **SMALL), seed=2)
    assert np.all(np.abs(result.X_evaluated) <= 5.12)


def test_archive_and_repository_capacity_and_protection():
    rng = np.random.default_rng(0)
    f1 = rng.random(300)
    F = np.column_stack([f1, 1 - f1])
    X = F.copy()
    plain, kept = Archive(10, 2, 2), Archive(10, 2, 2, protect=np.array([0.55, 0.55]))
    for a in (plain, kept):
        a.update(X, F)
        assert len(a.F) == 10 and nondominated(a.F).all()
    assert {0.0, 1.0} <= set(np.round([plain.F[:, 0].min(), plain.F[:, 0].max()], 2))   # extremes kept
    assert np.all(kept.F < 0.55)                                                     # only improvements left
    repo = GridRepository(10, 2, 2, protect=np.array([0.55, 0.55]))
    repo.update(X, F, rng)
    assert len(repo.F) == 10 and np.all(repo.F < 0.55)
    leaders = repo.leaders(50, rng)
    assert all((leader == repo.X).all(axis=1).any() for leader in leaders)


def test_vepso_needs_a_swarm_per_objective_and_splits_round_robin():
    algo = make_algorithm('vepso', population_size=7, iterations=3).setup(DTLZ2(), seed=0)
    assert algo.swarm.tolist() == [0, 1, 2, 0, 1, 2, 0]


# -- issue 12: the options beyond the paper, and the wrapped algorithms ----------------------------
def test_polynomial_mutation_keeps_the_box_and_mixes_scales():
    rng = np.random.default_rng(0)
    Z = np.full((20000, 1), 0.9)
    out = polynomial_mutation(Z, np.zeros(1), np.ones(1), 20.0, rng)
    steps = np.abs(out - Z)
    assert np.all((out >= 0) & (out <= 1))
    assert np.median(steps) < 0.05 < 0.25 < steps.max()      # mostly small, with a heavy tail


def test_truncations_keep_what_they_promise():
    f1 = np.linspace(0, 1, 11)
    F = np.column_stack([f1, 1 - f1])
    F = np.vstack([F, [0.5, 0.5001]])                         # a near-duplicate adds no hypervolume
    kept = truncate(F, 11, 'hypervolume')
    assert 11 not in kept or 5 not in kept
    assert {0, 10} <= set(truncate(F, 5, 'crowding'))         # crowding keeps the extremes
    G = DTLZ2(n_obj=3).pareto_front()
    kept = truncate(G, 15, 'reference_directions')
    assert len(kept) == 15 == len(np.unique(kept))
    spread = np.min(np.linalg.norm(G[kept][:, None] - G[kept][None], axis=2) + 9 * np.eye(15))
    assert spread > 0.2                                       # one point per direction of the 15-lattice
    assert np.array_equal(truncate(G, 15, 'auto'), truncate(G, 15, 'hypervolume'))
    H = DTLZ2(n_obj=5).pareto_front()
    assert np.array_equal(truncate(H, 30, 'auto'), truncate(H, 30, 'reference_directions'))


def test_spread_directions_exactly_n_on_the_simplex_and_better_spread_than_a_lattice():
    U = spread_directions(5, 100)
    assert U.shape == (100, 5) and np.allclose(U.sum(axis=1), 1) and np.all(U >= 0)
    assert (U.max(axis=1) > 1 - 1e-9).sum() == 5                                # the corners stay
    assert np.array_equal(spread_directions(3, 15), reference_directions(3, 15))  # a lattice of n: itself

    def on_sphere(D):
        return hypervolume(D / np.linalg.norm(D, axis=1, keepdims=True), 1.1)
    assert on_sphere(U) >= 1.265 > 1.24 > on_sphere(reference_directions(5, 100, 'at_most'))
    with pytest.raises(ValueError, match='n_obj'):
        spread_directions(1, 10)


def test_reference_directions_exact_or_lattice():
    assert reference_directions(2, 7).shape == (7, 2)
    assert reference_directions(3, 91).shape == (91, 3)                      # the 12-division lattice
    assert len(reference_directions(3, 100, 'at_least')) == 105
    assert len(reference_directions(3, 100, 'at_most')) == 91
    R = reference_directions(3, 20)                                          # no lattice has 20: energy
    assert R.shape == (20, 3) and np.allclose(R.sum(axis=1), 1) and np.all(R >= 0)
    with pytest.raises(ValueError, match='size'):
        reference_directions(3, 10, 'roughly')


# -- quality floors: medians over seeds, under this CPU's dispatch and without AVX-512 (test/floors.py) --------
@pytest.mark.parametrize('case', FLOORS, ids=lambda case: case.name)
def test_quality_floor_over_seeds(case):
    values = case.values()
    assert case.holds(np.median(values)), (case.floor, case.ceiling, values)


@pytest.mark.skipif(not np._core._multiarray_umath.__cpu_features__.get('AVX512F'),
                    reason='this CPU has no AVX-512: its dispatch is the baseline one, which the floors above ran')
def test_quality_floors_hold_without_avx512_too():
    """The same floors with numpy's AVX-512 kernels off and numba's generic CPU: the dispatch a CPU of
    this kind without AVX-512 runs, where seeded runs differ in the last bits and then in their path."""
    env = dict(os.environ, NPY_DISABLE_CPU_FEATURES='X86_V4 AVX512_ICL', NUMBA_CPU_NAME='generic')
    run = subprocess.run([sys.executable, str(Path(__file__).parent / 'floors.py')], capture_output=True, text=True,
                         env=env, timeout=patience(300))
    assert run.returncode == 0, run.stderr
    rows = [json.loads(line) for line in run.stdout.splitlines()]
    assert len(rows) == len(FLOORS) and not [r for r in rows if not r['holds']], [r for r in rows if not r['holds']]
