"""``dronetune bench sim``: episodes per second of the batched model, beside the paper's run times.

The paper's Table "Run time for sequential and parallel BBO" times BBO with ps 32 and It 30, i.e.
960 episodes of the same scenario in MATLAB: 1505 s sequential, 930 s parallel. Here the same
960 episodes (30 sequential batches of 32 drones, random gains inside the paper's bounds) run
through :func:`rollout` on one numba thread and on all of them; batches of 50 (the paper's
population for the other experiments) are timed too. Peak memory of a 10,000-drone rollout is
measured in a fresh interpreter so that this process's own memory does not count.

Beside today's kernel, on the same batches and taking turns with it on one core, runs round 1's (issue 28's
yardstick, :data:`ROUND1`): its model package, taken from this checkout's git history into a cache directory
and imported as ``round1_model``; the ratio of the two is printed with the check that both give the same
objectives. The fast path (``model/lanes.py``, the drones in SIMD lanes) takes the same turns; its ratios to
both and the largest relative difference of its objectives from today's are printed beside them.
"""
from __future__ import annotations

import importlib.util
import io
import json
import os
import shutil
import subprocess
import sys
import tarfile
import time
from pathlib import Path

import numpy as np

from . import flops

PAPER_SECONDS_960 = {'sequential': 1505.0, 'parallel': 930.0}
BATCH_SIZES = (32, 50)
RSS_DRONES = 10_000
#: Round 1's last commit: the plain path's speed is judged against its kernel (issue 28).
ROUND1 = 'c681693'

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
    parser.add_argument('--no-round1', dest='round1', action='store_false',
                        help=f'leave out the timing of round 1\'s kernel ({ROUND1}, compiled once into a cache, about 15 s)')


def round1_model():
    """Round 1's model package (:data:`ROUND1`'s ``dronetune_ros/model``, which imports nothing else of the
    project) as the module ``round1_model``, or the reason it cannot be had (no git, or a clone without that
    history). It is extracted once into ``$XDG_CACHE_HOME/dronetune_ros/`` where numba keeps its compiled kernel."""
    if 'round1_model' in sys.modules:
        return sys.modules['round1_model'], ''
    checkout = Path(__file__).resolve().parents[2]
    cache = Path(os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache') / 'dronetune_ros' / ROUND1
    package = cache / 'round1_model'
    if not (package / '__init__.py').is_file():
        try:
            archive = subprocess.run(['git', '-C', str(checkout), 'archive', ROUND1, 'dronetune_ros/model'],
                                     capture_output=True, check=True, timeout=60).stdout
        except (OSError, subprocess.SubprocessError) as err:
            return None, f'round 1 ({ROUND1}) is not in {checkout}\'s git history ({type(err).__name__})'
        staging = cache / f'.staging-{os.getpid()}'
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(staging, filter='data')
        try:
            (staging / 'dronetune_ros' / 'model').rename(package)  # whole, or not at all
        except OSError:
            if not (package / '__init__.py').is_file():  # not another bench's copy landing first
                raise
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    spec = importlib.util.spec_from_file_location('round1_model', package / '__init__.py',
                                                  submodule_search_locations=[str(package)])
    module = importlib.util.module_from_spec(spec)
    sys.modules['round1_model'] = module
    spec.loader.exec_module(module)
    return module, ''


def _peak_rss_mb(drones: int) -> float:
    """Peak resident memory (MB) of a fresh interpreter that imports the model and rolls out ``drones``."""
    proc = subprocess.run([sys.executable, '-c', _RSS_CHILD, str(drones)], capture_output=True, text=True,
                          check=True, timeout=600)
    return float(proc.stdout.split()[-1])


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


def measure(seed: int = 0, batches: int = 30, repeats: int = 3, round1: bool = True) -> dict:
    """Timings on one thread and on all threads, per batch size, plus the peak RSS figures; with ``round1``, round
    1's kernel on one thread beside today's (:func:`round1_model`)."""
    import numba

    from ..model import GAIN_LOWER, GAIN_UPPER, Scenario, lanes, rollout
    if batches < 1 or repeats < 1:
        raise ValueError(f'--batches and --repeats must be >= 1, got {batches} and {repeats}')
    scenario = Scenario()  # the paper's, which rollout() uses by default
    rng = np.random.default_rng(seed)
    gains = {n: rng.uniform(GAIN_LOWER, GAIN_UPPER, (batches, n, 8)) for n in BATCH_SIZES}
    all_threads = numba.config.NUMBA_NUM_THREADS
    before = numba.get_num_threads()
    seconds = {}
    old, missing = round1_model() if round1 else (None, 'left out (--no-round1)')
    try:
        for threads in (1, all_threads):
            numba.set_num_threads(threads)
            turns = [rollout, lanes.rollout] + ([old.rollout] if old is not None else [])
            for warm in turns:
                warm(gains[BATCH_SIZES[0]][0])  # JIT (or cache load) and thread start-up, untimed
            for n in BATCH_SIZES:
                if threads == 1:
                    seconds[n, 1], seconds[n, 'lanes'], *rest = best_times(gains[n], repeats, turns)
                    if rest:
                        seconds[n, 'round1'] = rest[0]
                else:
                    seconds[n, threads], seconds[n, 'lanes_all'] = best_times(gains[n], repeats, turns[:2])
    finally:
        numba.set_num_threads(before)
    results = [rollout(g) for n in BATCH_SIZES for g in gains[n]]
    diverged = np.mean([r.diverged.mean() for r in results])
    # Control steps an episode flew on average (a diverged one stops): the rate of steps is the rate of episodes times it.
    flown = np.mean(np.concatenate([np.where(r.diverged, np.round(r.divergence_time / scenario.dt), scenario.steps)
                                    for r in results]))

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
    versus = {'commit': ROUND1, 'missing': missing}
    if old is not None:
        rate_old = total / sum(seconds[n, 'round1'] for n in BATCH_SIZES)
        # results begins with the first batch size's rollouts, in the order of its batches
        same = all(np.array_equal(r.objectives, old.rollout(g).objectives)
                   for r, g in zip(results, gains[BATCH_SIZES[0]]))
        versus.update(episodes_per_s_1core=rate_old, ratio_1core=rate_1 / rate_old, same_objectives=same)
    ops, peak = flops.per_step(), flops.peak_flops()
    reached = rate_1 * flown * ops['flop_equivalent']
    rate_lanes = total / sum(seconds[n, 'lanes'] for n in BATCH_SIZES)
    fast = [lanes.rollout(g) for n in BATCH_SIZES for g in gains[n]]
    fast_lanes = {
        'episodes_per_s_1core': rate_lanes,
        'episodes_per_s_all_cores': total / sum(seconds[n, 'lanes_all'] for n in BATCH_SIZES),
        'ratio_1core': rate_lanes / rate_1,
        'ratio_1core_round1': rate_lanes / versus['episodes_per_s_1core'] if old is not None else None,
        'max_relative_difference': max(float(np.max(np.abs(f.objectives - r.objectives) / np.abs(r.objectives)))
                                       for f, r in zip(fast, results)),
        'same_divergences': all(np.array_equal(f.divergence_time, r.divergence_time, equal_nan=True)
                                for f, r in zip(fast, results)),
        # today's counted work of a step (libm's sin and cos at their flop-equivalent) at the lanes' rate
        'fraction_of_peak_1core': rate_lanes * flown * ops['flop_equivalent'] / peak['flops_per_s'],
    }
    return {
        'scenario': {'duration_s': scenario.duration, 'dt_s': scenario.dt, 'integrator': 'RK4',
                     'substeps': scenario.substeps},
        'seed': seed, 'batches': batches, 'repeats': repeats, 'threads_all_cores': all_threads,
        'diverged_fraction': float(diverged), 'steps_per_episode': float(flown),
        'batch_sizes': per_size,
        'episodes_per_s_1core': rate_1,
        'episodes_per_s_all_cores': rate_all,
        'parallel_speedup': rate_all / rate_1,
        'round1': versus,
        'lanes': fast_lanes,
        'flops_per_step': ops,
        'flops_per_s_1core': reached,
        'peak_flops_per_s_1core': peak,
        'fraction_of_peak_1core': reached / peak['flops_per_s'],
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
    v = r['round1']
    if 'ratio_1core' in v:
        print(f"round 1 ({v['commit']}), taking turns on 1 core: {v['episodes_per_s_1core']:.0f} episodes/s; today's "
              f"over round 1's: {v['ratio_1core']:.2f}x (the same objectives: {'yes' if v['same_objectives'] else 'NO'})")
    else:
        print(f"round 1 ({v['commit']}): {v['missing']}")
    f = r['lanes']
    versus_round1 = f", {f['ratio_1core_round1']:.2f}x round 1's" if f['ratio_1core_round1'] else ''
    print(f"the lanes (SIMD, model/lanes.py), in the same turns: {f['episodes_per_s_1core']:.0f} episodes/s on 1 core "
          f"({f['ratio_1core']:.2f}x today's{versus_round1}; {f['episodes_per_s_all_cores']:.0f} on "
          f"{r['threads_all_cores']}), {100 * f['fraction_of_peak_1core']:.1f} % of the peak; objectives within "
          f"{f['max_relative_difference']:.1e} relative of today's, the same divergences: "
          f"{'yes' if f['same_divergences'] else 'NO'}")
    ops, peak = r['flops_per_step'], r['peak_flops_per_s_1core']
    print(f"per control step: {ops['arithmetic']:.0f} flops and {ops['elementary']:.0f} sin/cos/sqrt calls (counted on the "
          f"kernel's source), {ops['flop_equivalent']:.0f} flop-equivalent at {ops['elementary_flops']} each; on 1 core "
          f"{r['flops_per_s_1core'] / 1e9:.2f} GFlop/s, {100 * r['fraction_of_peak_1core']:.1f} % of its peak "
          f"({peak['ghz']:.2f} GHz x {peak['flops_per_cycle']} = {peak['flops_per_s'] / 1e9:.1f} GFlop/s)")
    paper = r['paper_seconds_960_episodes']
    print(f"\n{'960 episodes (30 x 32)':<24} {'ours (s)':>9} {'paper (s)':>10} {'paper / ours':>13}")
    print(f"{'sequential (1 core)':<24} {r['seconds_960_episodes_1core']:>9.3f} {paper['sequential']:>10.0f} "
          f"{r['paper_sequential_over_1core']:>12.0f}x")
    print(f"{'parallel (all cores)':<24} {r['seconds_960_episodes']:>9.3f} {paper['parallel']:>10.0f} "
          f"{r['paper_parallel_over_all_cores']:>12.0f}x")
    print(f"\npeak RSS of a fresh process rolling out {RSS_DRONES} drones without traces: "
          f"{r['peak_rss_mb_10000_drones']:.0f} MB (importing alone: {r['peak_rss_mb_import_only']:.0f} MB)")


def run(args) -> int:
    result = measure(args.seed, args.batches, args.repeats, args.round1)
    if args.json:
        print(json.dumps(result))
    else:
        _print_table(result)
    return 0
