"""``dronetune reproduce``: rerun the paper's experiments, write REPORT.md with every table (CSV) and figure (PNG)."""
from __future__ import annotations

import os
import sys
import time

from ..backend import BACKENDS

#: Most candidates in one lockstep episode of a ROS reproduction (5,000 drones per message are known to work).
MAX_BATCH = 5000


def add_arguments(parser) -> None:
    parser.add_argument('--out', default='reproduction', help='output directory (default: ./reproduction)')
    parser.add_argument('--backend', choices=BACKENDS, default='inprocess',
                        help='run the episodes in this process (default) or through the simulator/controller nodes')
    parser.add_argument('--quick', action='store_true',
                        help='a smoke-sized plan (fewer trials, smaller budgets): the same files in well under a minute')
    parser.add_argument('--params-file', help='ROS parameter file with the /** quadrotor block (default: the paper)')
    parser.add_argument('--workers', type=int, default=None,
                        help='with --backend ros: simulator/controller pairs, one per CPU (default: one for each CPU '
                             'this process may use, as the in-process run uses them all)')


def _progress(i: int, n: int, run, seconds: float) -> None:
    print(f'[{i}/{n}] {run.label()}: {seconds:.2f} s', file=sys.stderr, flush=True)


def run(args) -> int:
    from ..backend import open_evaluator
    from ..model import load_config
    from ..optim.drone import DroneTuningProblem
    from ..report.build import build
    from ..report.experiments import Plan
    from ..report.provenance import describe
    from ..report.results import Results
    from ..report.runner import execute, time_threads

    plan = Plan.quick() if args.quick else Plan.full()
    workers = len(os.sched_getaffinity(0)) if args.workers is None else args.workers
    if workers < 1:
        raise ValueError(f'--workers must be at least 1, got {workers}')
    params, scenario = load_config(args.params_file)
    load_at_start = os.getloadavg()
    start = time.perf_counter()
    # The runs advance together: a generation of all of them is one evaluation, over ROS lockstep
    # episodes of up to MAX_BATCH candidates in all, split over the pairs.
    together = sum(r.params['population_size'] for r in plan.runs())
    with open_evaluator(args.backend, params, scenario, batch_size=-(-min(together, MAX_BATCH) // workers),
                        workers=workers) as evaluator:
        runs = execute(plan.runs(), DroneTuningProblem(params, scenario, evaluator=evaluator), _progress)
        lockstep = evaluator.stats() if evaluator is not None else None
    experiments = time.perf_counter() - start
    # Thread counts only act on the in-process model, so the timing experiment always runs there.
    load_before_timing = os.getloadavg()
    timing = time_threads(plan.timing_runs(), DroneTuningProblem(params, scenario))
    meta = {'backend': args.backend, 'plan': 'quick' if args.quick else 'full', 'runs': len(runs),
            'episodes': plan.episodes(), 'experiments_seconds': experiments,
            'load average': f'{", ".join(f"{x:.2f}" for x in load_at_start)} at the start, '
                            f'{", ".join(f"{x:.2f}" for x in load_before_timing)} before the timing runs (1, 5, 15 min)',
            'timing_seconds': time.perf_counter() - start - experiments, 'lockstep': lockstep, **describe()}
    res = Results(plan, runs, timing, params, scenario, meta)
    report = build(res, args.out)
    print(f'{report} ({len(runs)} runs, {plan.episodes()} episodes, {time.perf_counter() - start:.1f} s)')
    return 0
