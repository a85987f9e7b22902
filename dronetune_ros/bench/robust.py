"""``dronetune bench robust``: robust evaluation speed beside the one-scenario figure, and the robust tuning.

Episodes per second on one core of the evaluation a tuning runs (candidates x scenarios in one
batch, only the tuned objective computed), for the paper's one scenario and for the 32 scenarios
of ``config/robust.yaml`` (wind, noise, delay, rotor limits and lag, uncertain plants, PID), with
the same candidates: random gains in the box (some diverge early, as in a tuning's first
generations) and the conventional gains (none diverge). Then the whole robust tuning of
``config/robust.yaml`` (50 x 30 candidates x 32 scenarios = 48,000 episodes) in process on one
core (best of ``--repeats`` runs), its results written to ``--out``. The evaluations are timed on the fast path
(``model/lanes.py``) too.
"""
from __future__ import annotations

import json
import time

import numpy as np

from .sim import best_times

CANDIDATES = 50


def add_arguments(parser) -> None:
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--seed', type=int, default=0, help='seed of the random gains (default 0)')
    parser.add_argument('--batches', type=int, default=10, help='batches of 50 candidates per figure (default 10)')
    parser.add_argument('--repeats', type=int, default=3, help='timings per figure; the best counts (default 3)')
    parser.add_argument('--params-file', default=None, help='the robust experiment (default: config/robust.yaml)')
    parser.add_argument('--out', default='results', help='where the robust tuning writes its run (default: results)')


def _rates(evaluators, batches, repeats: int) -> list:
    """Episodes/s and simulated steps/s of InProcessEvaluators over the same batches, measured in turns.

    A diverged episode stops early, so episodes/s depends on how many diverge; steps/s does not.
    """
    inputs = [tuple(X[:, :8] if e.scenario_set.is_nominal else X for e in evaluators) for X in batches]
    out = []
    for e, seconds in enumerate(best_times(inputs, repeats, evaluators)):
        ev = evaluators[e]
        runs = [ev.episodes.run(x[e][:, :8], x[e][:, 8:] if x[e].shape[1] == 12 else None,
                                ev.evaluation.integral_limit, ev.evaluation.integral_gate) for x in inputs]
        scenario = ev.scenario_set.base
        episodes = sum(r.diverged.size for r in runs)
        steps = sum(float(np.where(r.diverged, r.divergence_time / scenario.dt, scenario.steps).sum()) for r in runs)
        out.append({'episodes': episodes, 'seconds': seconds, 'episodes_per_s': episodes / seconds,
                    'steps_per_s': steps / seconds, 'diverged_share': float(np.mean([r.diverged.mean() for r in runs]))})
    return out


def _lanes(paper, robust, batches, repeats: int, one: dict, many: dict) -> dict:
    """The same evaluations on the fast path (``model/lanes.py``), in turns: episodes/s of each, the robust set's
    over the one scenario's, each over the reference path's figure above."""
    from ..model import lanes
    from ..scenarios.evaluate import SetEvaluation
    fast = [SetEvaluation(e.scenario_set, kinds=('iae',), rollout=lanes.rollout) for e in (paper, robust)]
    limit, gate = robust.evaluation.integral_limit, robust.evaluation.integral_gate

    def flown_one(X):
        return fast[0].run(X[:, :8])

    def flown_many(X):
        return fast[1].run(X[:, :8], X[:, 8:] if X.shape[1] == 12 else None, limit, gate)
    flown_one(batches[0]), flown_many(batches[0])   # compile or load, untimed
    t_one, t_many = best_times(batches, repeats, [flown_one, flown_many])
    rate_one, rate_many = one['episodes'] / t_one, many['episodes'] / t_many
    return {'one_scenario_episodes_per_s': rate_one, 'many_scenarios_episodes_per_s': rate_many,
            'ratio': rate_many / rate_one, 'one_scenario_over_reference': rate_one / one['episodes_per_s'],
            'many_scenarios_over_reference': rate_many / many['episodes_per_s']}


def measure(experiment, out: str, seed: int = 0, batches: int = 10, repeats: int = 3) -> dict:
    """The figures, with numba on one thread (restored afterwards)."""
    import numba

    from ..optim.drone import InProcessEvaluator, conventional
    from ..tuning.settings import TuningSettings
    from ..tuning.tuning import Tuning
    if batches < 1 or repeats < 1:
        raise ValueError(f'--batches and --repeats must be >= 1, got {batches} and {repeats}')
    settings = TuningSettings.from_files([experiment], output_dir=out)
    nominal = TuningSettings.from_files([])
    robust = InProcessEvaluator(scenarios=settings.scenario_set, evaluation=settings.evaluation)
    paper = InProcessEvaluator(nominal.params, nominal.scenario)
    per = len(settings.scenario_set)
    rng = np.random.default_rng(seed)
    lower, upper = np.array(settings.lower_bounds), np.array(settings.upper_bounds)
    random = [rng.uniform(lower, upper, (CANDIDATES, len(lower))) for _ in range(batches)]
    steady = [np.tile(conventional(settings.tune_integral), (CANDIDATES, 1))] * batches
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        robust(random[0]), paper(random[0][:, :8])   # compile or load the kernels, untimed
        figures = {}
        for name, X in (('random', random), ('conventional', steady)):
            one, many = _rates([paper, robust], X, repeats)
            figures[name] = {'one_scenario': one, f'{per}_scenarios': many,
                             'ratio': many['episodes_per_s'] / one['episodes_per_s'],
                             'steps_ratio': many['steps_per_s'] / one['steps_per_s']}
            figures[name]['lanes'] = _lanes(paper, robust, X, repeats, one, many)
        runs = []
        for _ in range(repeats):   # the whole tuning, best of the repeats (each run is the same)
            start = time.perf_counter()
            tuning = Tuning(settings, overwrite=True)   # each repeat is the same run, written again
            outcome = tuning.run()
            runs.append((tuning.seconds['run'], tuning.seconds['evaluation'], time.perf_counter() - start))
        run_s, evaluation_s, wall = min(runs)
    finally:
        numba.set_num_threads(before)
    generations, evaluations = settings.budget
    return {
        'experiment': str(experiment), 'scenarios': per, 'candidates_per_batch': CANDIDATES, 'seed': seed,
        'batches': batches, 'repeats': repeats, 'evaluation': figures,
        'tuning': {'generations': generations, 'candidates': evaluations, 'episodes': evaluations * per,
                   'seconds_run_loop': run_s, 'seconds_evaluating': evaluation_s, 'seconds_wall': wall,
                   'seconds_run_loop_all': [r[0] for r in runs], 'episodes_per_s': evaluations * per / evaluation_s,
                   'run_dir': str(outcome.run_dir), 'cost': outcome.cost,
                   'reference_cost': outcome.summary['reference_cost']},
    }


def _print_table(r: dict) -> None:
    per = r['scenarios']
    print(f"bench robust: {r['experiment']}, {r['candidates_per_batch']} candidates per batch, {r['batches']} batches, "
          f"best of {r['repeats']}, one core")
    print(f"{'candidates':<14} {'1 scenario':>22} {f'{per} scenarios':>22} {'ratio':>7} {'steps ratio':>12}")
    print(f"{'':<14} {'ep/s (diverged)':>22} {'ep/s (diverged)':>22}")
    for name, row in r['evaluation'].items():
        one, many = row['one_scenario'], row[f'{per}_scenarios']
        print(f"{name:<14} {one['episodes_per_s']:>14.0f} ({100 * one['diverged_share']:>3.0f} %) "
              f"{many['episodes_per_s']:>14.0f} ({100 * many['diverged_share']:>3.0f} %) {row['ratio']:>7.2f} "
              f"{row['steps_ratio']:>12.2f}")
    for name, row in r['evaluation'].items():
        f = row['lanes']
        print(f"{name} on the lanes (model/lanes.py): {f['one_scenario_episodes_per_s']:.0f} and "
              f"{f['many_scenarios_episodes_per_s']:.0f} episodes/s, ratio {f['ratio']:.2f}; "
              f"{f['one_scenario_over_reference']:.2f}x and {f['many_scenarios_over_reference']:.2f}x the reference path's")
    t = r['tuning']
    print(f"\nrobust tuning: {t['generations']} generations x {t['candidates'] // t['generations']} candidates x {per} "
          f"scenarios = {t['episodes']} episodes in {t['seconds_run_loop']:.2f} s ({t['seconds_evaluating']:.2f} s "
          f"evaluating, {t['episodes_per_s']:.0f} episodes/s; {t['seconds_wall']:.2f} s with set-up and results; "
          f"all runs {', '.join(f'{v:.2f}' for v in t['seconds_run_loop_all'])} s)")
    print(f"chosen cost {t['cost']:.4g} (conventional {t['reference_cost']:.4g}); results in {t['run_dir']}")


def run(args) -> int:
    from ..commands.tune import config_file
    result = measure(args.params_file or config_file('robust.yaml'), args.out, args.seed, args.batches, args.repeats)
    if args.json:
        print(json.dumps(result))
    else:
        _print_table(result)
    return 0
