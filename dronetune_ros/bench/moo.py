"""``dronetune bench moo``: our algorithms beside pymoo's and the baselines, at equal budgets.

Problems: ZDT1-4, DTLZ1 (3 objectives), DTLZ2 (3 and 5 objectives) and the paper's drone problem.
Every run has ``--population`` points per generation and ``evaluations / population`` generations,
the same seeds for every algorithm and, on the drone, the conventional gains in its first
population. Our algorithms run with :func:`bench_options` (or, with ``--paper-defaults``, the
paper's settings); pymoo's with pymoo's defaults, through the registry's wrappers, plus pymoo's
loop-wise MOEA/D run by ``pymoo.optimize.minimize`` itself (the registry's MOEA/D is pymoo's
batch variant).

Figures per (problem, algorithm, budget), median and IQR over the seeds:
- test problems: hypervolume in pymoo's convention (objectives normalised by the true front's
  ideal and nadir points, reference 1.1 in each) and IGD+ to the true front in the same space;
- drone: hypervolume as the share of the box below the conventional gains' objective vector
  (``hv``) and below twice that vector (``hv_loose``), and the evaluations until the first point
  of aggregated cost (sum of the four errors) <= 0.21; random search also gets a long run
  (``--target-cap``, default 250,000 evaluations) so that its figure is a measurement, not a
  censored budget;
- the front of an aggregation run (random search, CMA-ES) is the non-dominated set of all its
  evaluations, however large (generous to it: our fronts hold at most ``--population`` points);
- the algorithm's own CPU time (setup, ask and tell, or pymoo's minimize less the evaluations)
  per 10,000 evaluations, and its ratio to NSGA-II's on the same problem and budget in the same
  run (the reference-direction cache is cleared before every run, so each pays for its own).
Plus ``aggregate_cost``: the best aggregated cost of the paper's aggregation runs on the drone
at the paper's 50 x 30 (median over seeds).

Runs go to ``--jobs`` worker processes (one BLAS thread each).
"""
from __future__ import annotations

import json
import os
import time

import numpy as np

#: problem key -> label
PROBLEMS = {'zdt1': 'ZDT1', 'zdt2': 'ZDT2', 'zdt3': 'ZDT3', 'zdt4': 'ZDT4', 'dtlz1': 'DTLZ1',
            'dtlz2': 'DTLZ2', 'dtlz2-5': 'DTLZ2 (5 obj)', 'drone': 'drone'}
OURS = ('nsbbo', 'vebbo', 'nspso', 'vepso')
PYMOO = ('nsga2', 'nsga3', 'moead', 'moead_loopwise', 'smsemoa')
#: Run on the drone only (they optimise the aggregated cost; a front of one point says nothing elsewhere).
DRONE_ONLY = ('aggregate_bbo', 'aggregate_pso', 'cmaes')
BASELINES = ('random_search',)
#: (algorithm, problem) pairs left out unless --algorithms names the algorithm: pymoo's exact
#: hypervolume contributions in 5 objectives cost ~3.5 s per generation (15 min per 25k run).
SLOW = {('smsemoa', 'dtlz2-5')}
TARGET = 0.21


def problem(key: str):
    """A fresh instance of the benchmark problem ``key``."""
    from ..optim import test_problems as tp
    if key == 'drone':
        from ..optim.drone import DroneTuningProblem
        return DroneTuningProblem()
    return {'zdt1': tp.ZDT1, 'zdt2': tp.ZDT2, 'zdt3': tp.ZDT3, 'zdt4': tp.ZDT4, 'dtlz1': tp.DTLZ1,
            'dtlz2': tp.DTLZ2, 'dtlz2-5': lambda: tp.DTLZ2(n_obj=5)}[key]()


def family(name: str) -> str:
    if name == 'moead_loopwise':
        return 'pymoo'
    from ..optim import ALGORITHMS
    return ALGORITHMS[name].family


def bench_options(name: str, n_var: int, population: int) -> dict:
    """Our benchmark settings (docs/algorithms.md): the options of issue 12 on top of the paper's.

    BBO family: plus-selection (elites = population), polynomial mutation with probability
    1/n_var, fronts thinned by ``auto`` truncation (hypervolume up to 3 objectives, reference
    directions above), NSBBO's population survival too and DE/BBO's differential step (weight
    0.5) on a tenth of NSBBO's immigrating features. PSO family: SMPSO's archive,
    leaders, constricted velocity and polynomial turbulence, the same truncation. Every
    multi-objective algorithm: a front as large as the population and deletion that spares the
    members better than the reference point in every objective.
    """
    options = {}
    if name.endswith('bbo'):
        options.update(elites=population, mutation='polynomial', mutation_probability=1.0 / n_var)
    if name in ('vebbo', 'nsbbo'):
        options.update(archive_size=population, truncation='auto')
    if name == 'nsbbo':
        options.update(survival='auto', differential_probability=0.1, differential_weight=0.5)
    if name in ('vepso', 'nspso'):
        options.update(repository_size=population, repository='archive', velocity='smpso',
                       turbulence='polynomial', truncation='auto')
    if name in OURS:
        options['keep_improvements'] = True
    return options


def _initial(prob):
    return getattr(prob, 'conventional_gains', None)


def _registry_run(prob, name, population, iterations, seed, paper):
    from ..metrics import nondominated
    from ..optim import make_algorithm
    options = {} if paper or family(name) != 'ours' else bench_options(name, prob.n_var, population)
    start = time.process_time()
    algo = make_algorithm(name, population_size=population, iterations=iterations, **options)
    algo.setup(prob, seed=seed, initial=_initial(prob))
    own = time.process_time() - start
    while algo.has_next():
        start = time.process_time()
        X = algo.ask()
        own += time.process_time() - start
        F = prob.evaluate(X)
        start = time.process_time()
        algo.tell(F)
        own += time.process_time() - start
    result = algo.result()
    if result.is_front:
        return result.f, result.F_evaluated, own
    return result.F_evaluated[nondominated(result.F_evaluated)], result.F_evaluated, own


def _moead_loopwise(prob, population, iterations, seed):
    from pymoo.algorithms.moo.moead import MOEAD
    from pymoo.core.problem import Problem as PymooProblem
    from pymoo.optimize import minimize

    from ..optim.reference_directions import reference_directions
    evaluated, spent = [], [0.0]

    class Wrapped(PymooProblem):
        def __init__(self):
            super().__init__(n_var=prob.n_var, n_obj=prob.n_obj, xl=prob.xl, xu=prob.xu)

        def _evaluate(self, X, out, *args, **kwargs):
            start = time.process_time()
            out['F'] = prob.evaluate(X)
            spent[0] += time.process_time() - start
            evaluated.append(out['F'])

    rng = np.random.default_rng(seed)
    first = prob.xl + (prob.xu - prob.xl) * rng.random((population, prob.n_var))
    seeds = _initial(prob)
    if seeds is not None:
        first[:len(np.atleast_2d(seeds))] = seeds
    start = time.process_time()
    res = minimize(Wrapped(), MOEAD(reference_directions(prob.n_obj, population), sampling=first),
                   ('n_eval', population * iterations), seed=seed)
    own = time.process_time() - start - spent[0]
    return np.atleast_2d(res.F), np.vstack(evaluated), own


def _evaluations_to(F_evaluated: np.ndarray, target: float):
    """1-based count of evaluations until the first aggregated cost <= target, or None."""
    hit = np.flatnonzero(F_evaluated.sum(axis=1) <= target)
    return int(hit[0]) + 1 if hit.size else None


def _run(task) -> dict:
    """One run: its figures (a worker process's job)."""
    from ..metrics import hypervolume, igd_plus
    from ..optim.reference_directions import clear_cache
    key, name, population, iterations, seed, paper = task
    prob = problem(key)
    clear_cache()                        # each run pays for its reference directions, as in a fresh process
    if name == 'moead_loopwise':
        front, F_all, own = _moead_loopwise(prob, population, iterations, seed)
    else:
        front, F_all, own = _registry_run(prob, name, population, iterations, seed, paper)
    out = {'overhead': own * 1e4 / len(F_all)}
    if key == 'drone':
        ref = prob.reference_point
        out['hv'] = hypervolume(front / ref, 1.0)
        out['hv_loose'] = hypervolume(front / ref, 2.0) / 2.0 ** len(ref)
        out['to_target'] = _evaluations_to(F_all, TARGET)
        out['cost'] = float(F_all.sum(axis=1).min())
    else:
        span = prob.nadir - prob.ideal
        out['hv'] = hypervolume((front - prob.ideal) / span, 1.1)
        out['igd_plus'] = igd_plus((front - prob.ideal) / span, (prob.pareto_front() - prob.ideal) / span)
    return out


def _median_censored(values, cap: int):
    """Median of counts where None means "not within cap"; None if the median itself is censored."""
    counts = sorted(cap + 1 if v is None else v for v in values)
    med = float(np.median(counts))
    return None if med > cap else med


def add_arguments(parser) -> None:
    parser.add_argument('--json', action='store_true', help='print one JSON object instead of tables')
    parser.add_argument('--seeds', type=int, default=5, help='seeds per row (default 5)')
    parser.add_argument('--evaluations', default='10000,25000', help='budgets, comma-separated (default 10000,25000)')
    parser.add_argument('--problems', default=','.join(PROBLEMS),
                        help=f'comma-separated subset of {",".join(PROBLEMS)} (default all)')
    parser.add_argument('--algorithms', default=None,
                        help='comma-separated subset of the algorithms (default: all; names given here also run '
                             'the slow pairs, e.g. smsemoa on dtlz2-5)')
    parser.add_argument('--target-cap', type=int, default=250_000,
                        help='evaluations of the long random-search run on the drone (default 250000)')
    parser.add_argument('--population', type=int, default=100, help='points per generation (default 100)')
    parser.add_argument('--jobs', type=int, default=os.cpu_count() or 1, help='worker processes')
    parser.add_argument('--paper-defaults', action='store_true',
                        help="run our algorithms with the paper's settings instead of the benchmark options")


def _parse(args):
    try:
        budgets = [int(v) for v in str(args.evaluations).split(',')]
    except ValueError:
        raise ValueError(f'--evaluations must be comma-separated integers, got {args.evaluations!r}') from None
    if args.seeds < 1 or args.jobs < 1 or args.population < 4:
        raise ValueError('--seeds and --jobs must be >= 1 and --population >= 4')
    if args.target_cap < args.population or args.target_cap % args.population:
        raise ValueError(f'--target-cap {args.target_cap} must be a positive multiple of --population')
    bad = [b for b in budgets if b < 2 * args.population or b % args.population]
    if bad:
        raise ValueError(f'--evaluations {bad[0]} must be a multiple of --population {args.population}, '
                         'at least two generations')
    keys = [k.strip() for k in args.problems.split(',') if k.strip()]
    unknown = [k for k in keys if k not in PROBLEMS]
    if unknown or not keys:
        raise ValueError(f'--problems: unknown problem {(unknown or [args.problems])[0]!r}; known: {", ".join(PROBLEMS)}')
    every = OURS + PYMOO + BASELINES + DRONE_ONLY
    chosen = every if args.algorithms is None else tuple(a.strip() for a in args.algorithms.split(',') if a.strip())
    unknown = [a for a in chosen if a not in every]
    if unknown or not chosen:
        raise ValueError(f'--algorithms: unknown algorithm {(unknown or [args.algorithms])[0]!r}; '
                         f'known: {", ".join(every)}')
    return budgets, keys, chosen, args.algorithms is not None


def _plan(keys, chosen, explicit, budgets, population):
    cells = []
    for key in keys:
        for name in chosen:
            if (name in DRONE_ONLY and key != 'drone') or ((name, key) in SLOW and not explicit):
                continue
            cells += [(key, name, b) for b in budgets]
    return cells


def run(args) -> int:
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context
    budgets, keys, chosen, explicit = _parse(args)
    seeds = list(range(1, args.seeds + 1))
    pop, paper = args.population, bool(args.paper_defaults)
    cells = _plan(keys, chosen, explicit, budgets, pop)
    tasks = [(key, name, pop, b // pop, s, paper) for key, name, b in cells for s in seeds]
    extra = []
    if 'drone' in keys:
        extra += [('drone', 'random_search', pop, args.target_cap // pop, s, paper) for s in seeds]
        extra += [('drone', name, 50, 30, s, True) for name in ('aggregate_bbo', 'aggregate_pso') for s in seeds]
    for var in ('OMP_NUM_THREADS', 'OPENBLAS_NUM_THREADS', 'MKL_NUM_THREADS', 'NUMBA_NUM_THREADS'):
        os.environ[var] = '1'
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=get_context('spawn')) as pool:
        order = sorted(range(len(tasks + extra)), key=lambda i: -(tasks + extra)[i][3])   # long runs first
        done = dict(zip(order, pool.map(_run, [(tasks + extra)[i] for i in order], chunksize=1)))
    elapsed = time.perf_counter() - start
    values = [done[i] for i in range(len(tasks))]
    tail = [done[len(tasks) + i] for i in range(len(extra))]
    report = _report(cells, values, len(seeds), budgets, tail, seeds, args.target_cap)
    report.update(seconds=round(elapsed, 1), seeds=len(seeds), population=pop, jobs=args.jobs,
                  settings='paper defaults' if paper else 'benchmark options')
    if args.json:
        print(json.dumps(report))
    else:
        _print(report)
    return 0


def _report(cells, values, n_seeds, budgets, tail, seeds, cap) -> dict:
    rows = []
    for i, (key, name, budget) in enumerate(cells):
        runs = values[i * n_seeds:(i + 1) * n_seeds]
        hv = np.array([r['hv'] for r in runs])
        q1, med, q3 = np.percentile(hv, [25, 50, 75])
        row = {'problem': PROBLEMS[key], 'key': key, 'algorithm': name, 'family': family(name),
               'evaluations': budget, 'hv_median': float(med), 'hv_iqr': float(q3 - q1),
               'igd_plus_median': float(np.median([r['igd_plus'] for r in runs])) if key != 'drone' else None,
               'overhead_s_per_10k': float(np.median([r['overhead'] for r in runs]))}
        if key == 'drone':
            loose = np.percentile([r['hv_loose'] for r in runs], [25, 50, 75])
            row.update(hv_loose_median=float(loose[1]), hv_loose_iqr=float(loose[2] - loose[0]),
                       cost_median=float(np.median([r['cost'] for r in runs])),
                       evaluations_to_target=_median_censored([r['to_target'] for r in runs], budget),
                       target_reached=sum(r['to_target'] is not None for r in runs))
        rows.append(row)
    nsga2 = {(r['key'], r['evaluations']): r['overhead_s_per_10k'] for r in rows if r['algorithm'] == 'nsga2'}
    for r in rows:
        base = nsga2.get((r['key'], r['evaluations']))
        r['overhead_ratio'] = r['overhead_s_per_10k'] / base if base else None
    n_rs = len(seeds)
    long_rs = [t['to_target'] for t in tail[:n_rs]]
    aggregate = {name: float(np.median([t['cost'] for t in tail[n_rs * (j + 1):n_rs * (j + 2)]]))
                 for j, name in enumerate(('aggregate_bbo', 'aggregate_pso'))} if tail else {}
    target = {'cost': TARGET, 'random_search_long_run': {
        'cap': cap, 'evaluations_median': _median_censored(long_rs, cap),
        'per_seed': long_rs}} if tail else None
    return {'rows': rows, 'aggregate_cost': aggregate, 'target': target, 'goals': _goals(rows, budgets, target)}


def _goals(rows, budgets, target) -> dict:
    """Issue 12's goals at the largest budget: per problem, best of ours vs best of pymoo."""
    budget = max(budgets)
    goals = {}
    for key in dict.fromkeys(r['key'] for r in rows):
        here = [r for r in rows if r['key'] == key and r['evaluations'] == budget]
        ours = [r for r in here if r['family'] == 'ours']
        pymoo = [r for r in here if r['family'] == 'pymoo']
        if not ours or not pymoo:
            continue
        best, rival = max(ours, key=lambda r: r['hv_median']), max(pymoo, key=lambda r: r['hv_median'])
        goal = {'best_ours': best['algorithm'], 'hv': best['hv_median'], 'best_pymoo': rival['algorithm'],
                'pymoo_hv': rival['hv_median'], 'overhead_ratio': best['overhead_ratio'],
                'met': bool(best['hv_median'] >= rival['hv_median'] and (best['overhead_ratio'] or 0) <= 1.0)}
        if key == 'drone' and target:
            reached = [r for r in here if r['family'] == 'ours' and r['evaluations_to_target'] is not None]
            fastest = min(reached, key=lambda r: r['evaluations_to_target']) if reached else None
            rs = target['random_search_long_run']['evaluations_median']
            goal['target'] = {'fastest_ours': fastest and fastest['algorithm'],
                              'evaluations': fastest and fastest['evaluations_to_target'],
                              'random_search': rs,
                              'met': bool(fastest and (rs is None or 3 * fastest['evaluations_to_target'] <= rs))}
        goals[key] = goal
    return goals


def _print(report) -> None:
    print(f'{report["seeds"]} seeds, population {report["population"]}, ours with {report["settings"]}, '
          f'{report["jobs"]} workers, {report["seconds"]:.0f} s')
    print('hv: pymoo convention (test problems), share of the box below the conventional gains (drone); '
          'overhead: own CPU s per 10k evaluations (ratio to NSGA-II)')
    head = f'{"problem":<15}{"algorithm":<16}{"family":<9}{"evals":>7}{"hv med":>11}{"hv IQR":>9}{"IGD+":>9}' \
           f'{"s/10k":>8}{"ratio":>7}'
    for key in dict.fromkeys(r['key'] for r in report['rows']):
        print('\n' + head + ('   hv loose   cost  evals to 0.21' if key == 'drone' else ''))
        for r in (r for r in report['rows'] if r['key'] == key):
            igd = '' if r['igd_plus_median'] is None else f'{r["igd_plus_median"]:.4g}'
            ratio = '' if r['overhead_ratio'] is None else f'{r["overhead_ratio"]:.2f}'
            line = (f'{r["problem"]:<15}{r["algorithm"]:<16}{r["family"]:<9}{r["evaluations"]:>7}'
                    f'{r["hv_median"]:>11.5g}{r["hv_iqr"]:>9.2g}{igd:>9}{r["overhead_s_per_10k"]:>8.3f}{ratio:>7}')
            if key == 'drone':
                to = r['evaluations_to_target']
                to = f'>{r["evaluations"]}' if to is None else f'{to:.0f}'
                line += f'{r["hv_loose_median"]:>11.4g}{r["cost_median"]:>7.4f}  {to} ({r["target_reached"]} reached)'
            print(line)
    if report['target']:
        rs = report['target']['random_search_long_run']
        med = rs['evaluations_median']
        print(f'\nrandom search to cost {report["target"]["cost"]} on the drone (cap {rs["cap"]}): median '
              f'{">" + str(rs["cap"]) if med is None else f"{med:.0f}"}; per seed {rs["per_seed"]}')
    for name, cost in report['aggregate_cost'].items():
        print(f'{name} best aggregated cost on the drone at 50 x 30 (paper settings): {cost:.4f} (median)')
    print('\ngoals at the largest budget:')
    for key, g in report['goals'].items():
        print(f'  {PROBLEMS[key]:<15} ours {g["best_ours"]} {g["hv"]:.5g} vs pymoo {g["best_pymoo"]} '
              f'{g["pymoo_hv"]:.5g}, overhead ratio {g["overhead_ratio"]:.2f}: {"met" if g["met"] else "NOT met"}')
        if 'target' in g:
            t = g['target']
            print(f'  {"":<15} cost 0.21: ours {t["fastest_ours"]} {t["evaluations"]} evaluations vs random search '
                  f'{t["random_search"]}: {"met" if t["met"] else "NOT met"}')
