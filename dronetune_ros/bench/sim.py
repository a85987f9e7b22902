"""``dronetune bench sim``: episodes per second of the batched model, beside the paper's run times.

The paper's Table "Run time for sequential and parallel BBO" times BBO with ps 32 and It 30, i.e.
960 episodes of the same scenario in MATLAB: 1505 s sequential, 930 s parallel. Here the same
960 episodes (30 sequential batches of 32 drones, random gains inside the paper's bounds) run
through :func:`rollout` on one numba thread and on all of them; batches of 50 (the paper's
population for the other experiments) are timed too. Peak memory of a 10,000-drone rollout is
measured in a fresh interpreter so that this process's own memory does not count.
"""
from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np

PAPER_SECONDS_960 = {'sequential': 1505.0, 'parallel': 930.0}
BATCH_SIZES = (32, 50)
RSS_DRONES = 10_000

_RSS_CHILD = '''
import resource, sys
import numpy as np
from dronetune_ros.model import GAIN_LOWER, GAIN_UPPER, rollout
n = int(sys.argv[1])
if n:
    rollout(np.random.default_rng(0).uniform(GAIN_LOWER, GAIN_UPPER, (n, 8)))
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
'''


def add_arguments(parser) -> None:
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--seed', type=int, default=0, help='seed of the random gains (default 0)')
    parser.add_argument('--batches', type=int, default=30, help='sequential batches per batch size (default 30)')
    parser.add_argument('--repeats', type=int, default=3, help='timings per configuration; the best counts (default 3)')


def _peak_rss_mb(drones: int) -> float:
    """Peak resident memory (MB) of a fresh interpreter that imports the model and rolls out ``drones``."""
    proc = subprocess.run([sys.executable, '-c', _RSS_CHILD, str(drones)], capture_output=True, text=True,
                          check=True, timeout=600)
    return float(proc.stdout.split()[-1])


def best_time(batches, repeats: int, evaluate=None) -> float:
    """Wall time of evaluating every batch (default: ``rollout``), each batch's best of ``repeats``."""
    if evaluate is None:
        from ..model import rollout as evaluate
    return best_times(batches, repeats, [evaluate])[0]


def best_times(batches, repeats: int, evaluators) -> list:
    """Per evaluator, the wall time of every batch, each batch's best of ``repeats``.

    The evaluators take turns on each batch and the best is per batch, not per pass, so that a
    burst of another process on the shared CPUs (or the other hyperthread) hits them alike and
    stays out of the figures. An evaluator gets a batch, or its item i when batches are tuples.
    """
    best = [[float('inf')] * len(batches) for _ in evaluators]
    for _ in range(repeats):
        for b, batch in enumerate(batches):
            for e, evaluate in enumerate(evaluators):
                start = time.perf_counter()
                evaluate(batch[e] if isinstance(batch, tuple) else batch)
                best[e][b] = min(best[e][b], time.perf_counter() - start)
    return [sum(times) for times in best]


def measure(seed: int = 0, batches: int = 30, repeats: int = 3) -> dict:
    """Timings on one thread and on all threads, per batch size, plus the peak RSS figures."""
    import numba

    from ..model import GAIN_LOWER, GAIN_UPPER, Scenario, rollout
    if batches < 1 or repeats < 1:
        raise ValueError(f'--batches and --repeats must be >= 1, got {batches} and {repeats}')
    scenario = Scenario()  # the paper's, which rollout() uses by default
    rng = np.random.default_rng(seed)
    gains = {n: rng.uniform(GAIN_LOWER, GAIN_UPPER, (batches, n, 8)) for n in BATCH_SIZES}
    all_threads = numba.config.NUMBA_NUM_THREADS
    before = numba.get_num_threads()
    seconds = {}
    try:
        for threads in (1, all_threads):
            numba.set_num_threads(threads)
            rollout(gains[BATCH_SIZES[0]][0])  # JIT (or cache load) and thread start-up, untimed
            for n in BATCH_SIZES:
                seconds[n, threads] = best_time(gains[n], repeats)
    finally:
        numba.set_num_threads(before)
    diverged = np.mean([rollout(g).diverged.mean() for n in BATCH_SIZES for g in gains[n]])

    episodes = {n: n * batches for n in BATCH_SIZES}
    per_size = {str(n): {'episodes': episodes[n],
                         'seconds_1core': seconds[n, 1],
                         'seconds_all_cores': seconds[n, all_threads],
                         'episodes_per_s_1core': episodes[n] / seconds[n, 1],
                         'episodes_per_s_all_cores': episodes[n] / seconds[n, all_threads]}
                for n in BATCH_SIZES}
    total = sum(episodes.values())
    rate_1 = total / sum(seconds[n, 1] for n in BATCH_SIZES)
    rate_all = total / sum(seconds[n, all_threads] for n in BATCH_SIZES)
    # 960 episodes = the paper's 30 iterations of a population of 32, scaled from our 32-drone batches.
    t960_1 = seconds[32, 1] * 960 / episodes[32]
    t960_all = seconds[32, all_threads] * 960 / episodes[32]
    return {
        'scenario': {'duration_s': scenario.duration, 'dt_s': scenario.dt, 'integrator': 'RK4',
                     'substeps': scenario.substeps},
        'seed': seed, 'batches': batches, 'repeats': repeats, 'threads_all_cores': all_threads,
        'diverged_fraction': float(diverged),
        'batch_sizes': per_size,
        'episodes_per_s_1core': rate_1,
        'episodes_per_s_all_cores': rate_all,
        'parallel_speedup': rate_all / rate_1,
        'seconds_960_episodes': t960_all,
        'seconds_960_episodes_1core': t960_1,
        'paper_seconds_960_episodes': PAPER_SECONDS_960,
        'paper_sequential_over_1core': PAPER_SECONDS_960['sequential'] / t960_1,
        'paper_parallel_over_all_cores': PAPER_SECONDS_960['parallel'] / t960_all,
        'peak_rss_mb_10000_drones': _peak_rss_mb(RSS_DRONES),
        'peak_rss_mb_import_only': _peak_rss_mb(0),
    }


def _print_table(r: dict) -> None:
    sizes = r['batch_sizes']
    print(f"bench sim: paper scenario (10 s, dt 0.01 s, RK4), {r['batches']} sequential batches of random gains "
          f"in the paper's bounds (seed {r['seed']}, {100 * r['diverged_fraction']:.0f} % diverge), "
          f"best of {r['repeats']}")
    print(f"{'batch':>6} {'threads':>8} {'seconds':>9} {'episodes/s':>11}")
    for n, row in sizes.items():
        for label, threads in (('1core', 1), ('all_cores', r['threads_all_cores'])):
            print(f"{n:>6} {threads:>8} {row['seconds_' + label]:>9.3f} {row['episodes_per_s_' + label]:>11.0f}")
    print(f"all batches: {r['episodes_per_s_1core']:.0f} episodes/s on 1 core, {r['episodes_per_s_all_cores']:.0f} "
          f"on {r['threads_all_cores']} ({r['parallel_speedup']:.2f}x)")
    paper = r['paper_seconds_960_episodes']
    print(f"\n{'960 episodes (30 x 32)':<24} {'ours (s)':>9} {'paper (s)':>10} {'paper / ours':>13}")
    print(f"{'sequential (1 core)':<24} {r['seconds_960_episodes_1core']:>9.3f} {paper['sequential']:>10.0f} "
          f"{r['paper_sequential_over_1core']:>12.0f}x")
    print(f"{'parallel (all cores)':<24} {r['seconds_960_episodes']:>9.3f} {paper['parallel']:>10.0f} "
          f"{r['paper_parallel_over_all_cores']:>12.0f}x")
    print(f"\npeak RSS of a fresh process rolling out {RSS_DRONES} drones without traces: "
          f"{r['peak_rss_mb_10000_drones']:.0f} MB (importing alone: {r['peak_rss_mb_import_only']:.0f} MB)")


def run(args) -> int:
    result = measure(args.seed, args.batches, args.repeats)
    if args.json:
        print(json.dumps(result))
    else:
        _print_table(result)
    return 0
