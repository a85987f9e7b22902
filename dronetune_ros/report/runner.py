"""Executes a plan's runs on a problem, and times the sequential-vs-parallel run."""
from __future__ import annotations

import os
import time

import numba
import numpy as np

from ..model import CONVENTIONAL_GAINS
from ..optim import make_algorithm, minimize
from ..optim.minimize import minimize_together
from .experiments import Run
from .results import Timing


def _seeded(run: Run, problem):
    """The run's algorithm, set up with its seed and the conventional gains in the initial population
    (as the paper did)."""
    return make_algorithm(run.algorithm, **run.params).setup(problem, seed=run.seed,
                                                             initial=np.asarray(CONVENTIONAL_GAINS)[None, :])


def optimise(run: Run, problem):
    """One run to the end of its budget, alone."""
    return minimize(problem, make_algorithm(run.algorithm, **run.params), seed=run.seed,
                    initial=np.asarray(CONVENTIONAL_GAINS)[None, :])


def execute(runs: list[Run], problem, progress=None) -> dict:
    """{run: OptimizeResult} for every run, all advancing together (each generation of every run in one
    evaluation: over ROS, one lockstep episode per batch for all of them), each as it would alone;
    ``progress(i, n, run, seconds)`` as each run ends (seconds since the start)."""
    start, ended = time.perf_counter(), []

    def done(i: int) -> None:
        ended.append(i)
        if progress:
            progress(len(ended), len(runs), runs[i], time.perf_counter() - start)
    results = minimize_together(problem, [_seeded(run, problem) for run in runs], done)
    return dict(zip(runs, results))


def cpu_seconds() -> tuple[float, float]:
    """(busy CPU seconds of the whole machine since boot, CPU seconds of this process): NaN, own where unknown."""
    own = os.times()
    own = own.user + own.system
    try:
        with open('/proc/stat') as fh:
            ticks = [int(v) for v in fh.readline().split()[1:9]]
    except (OSError, ValueError):
        return float('nan'), own
    user, nice, system, _idle, _iowait, irq, softirq, steal = ticks
    return (user + nice + system + irq + softirq + steal) / os.sysconf('SC_CLK_TCK'), own


def time_threads(runs: list[Run], problem) -> dict:
    """Wall time of every run with one numba thread ('sequential') and with all ('parallel').

    The two modes alternate run by run (and which goes first alternates too), so a change of load
    during the measurement falls on both alike. Each mode's :class:`Timing` records the CPU the rest
    of the machine used while that mode ran, in cores.
    """
    threads = numba.config.NUMBA_NUM_THREADS
    modes = (('sequential', 1), ('parallel', threads))
    seconds = {mode: [] for mode, _ in modes}
    others = {mode: [0.0, 0.0] for mode, _ in modes}   # CPU seconds of other processes, wall seconds
    try:
        for i, run in enumerate(runs):
            for mode, n in (modes if i % 2 == 0 else modes[::-1]):
                numba.set_num_threads(n)
                busy, own = cpu_seconds()
                start = time.perf_counter()
                optimise(run, problem)
                wall = time.perf_counter() - start
                busy_after, own_after = cpu_seconds()
                seconds[mode].append(wall)
                others[mode][0] += max(0.0, (busy_after - busy) - (own_after - own))
                others[mode][1] += wall
    finally:
        numba.set_num_threads(threads)
    return {mode: Timing(n, tuple(seconds[mode]), others[mode][0] / others[mode][1] if others[mode][1] else 0.0)
            for mode, n in modes}
