"""Compile the kernels into numba's cache once, as the nodes and the in-process commands call them.

A node compiles (or loads) its kernels before it offers its services; compiling takes 30-60 s on 2
cores, longer than the optimiser's ``startup_timeout`` waits for a first start. The set-up script runs
this after an install (``python -m dronetune_ros.model.warm``); with the cache warm a node starts in
about a second. Numba keys its cache on the kernel's source, so an edited kernel compiles again here.
``--controllers luukkonen,px4`` compiles only those families' kernels (default: every one), each family in a
process of its own, as many at once as there are CPUs (``--jobs``).
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import numpy as np


def warm(controllers=None) -> float:
    """Fly one short episode of each family of ``controllers`` (default: all): the paper's drone through the
    stepwise pair (as the simulator and the controller nodes do) and the fused rollout (as the in-process
    path does) for ``luukkonen``, the x500 for each flight-stack family; the seconds it took."""
    from ..controllers import FAMILIES
    from .params import CONTROLLERS
    chosen = CONTROLLERS if controllers is None else controllers
    start = time.perf_counter()
    if 'luukkonen' in chosen:
        _warm_luukkonen()
    for name in FAMILIES:
        if name in chosen:
            _warm_family(name)
    return time.perf_counter() - start


def _warm_luukkonen():
    """The paper's law: the stepwise pair and the fused rollout, with every objective kind and traces, and the
    lanes (the fast path, ``lanes.py``: freshly compiled in a process it ran at half the speed it runs at loaded
    from the cache, measured, so it is compiled here rather than in a bench), on a plain episode and on one with
    every feature."""
    from ..plants import make_plant
    from ..scenarios import ScenarioSet
    from . import CONVENTIONAL_GAINS, BatchController, QuadrotorParams, Scenario, lanes, rollout
    from .reference import OBSERVATION
    params, scenario = QuadrotorParams(), Scenario(duration=0.05)
    arrays = ScenarioSet.nominal(params, scenario).arrays()
    for kinds in (('iae',), 'all'):
        sim = make_plant('model', params, scenario, 1, scenarios=arrays, kinds=kinds)
        law = BatchController(params, scenario, CONVENTIONAL_GAINS[None, :], repeat=1)
        observed, commands = np.zeros((1, OBSERVATION)), np.zeros((1, 4))
        sim.reset()
        while not sim.done:
            sim.observe(observed)
            law.command(observed, commands)
            sim.step(commands)
        sim.result()
    for kinds in (('iae',), 'all'):
        rollout(CONVENTIONAL_GAINS, params, scenario, kinds=kinds)
    rollout(CONVENTIONAL_GAINS, params, scenario, traces=True)
    lanes.rollout(CONVENTIONAL_GAINS, params, scenario)
    featured = ScenarioSet({'n_scenarios': 2, 'wind_speed': [1.0, 2.0], 'noise_attitude': 0.01, 'measurement_delay': 1,
                            'actuation_delay': 1, 'motor_time_constant': [0.0125, 0.025], 'mixer': 'torque_priority'},
                           replace(params, rotor_model=True), scenario)
    for block in (featured, ScenarioSet({'n_scenarios': 2, 'measurement_delay': 1}, params, scenario)):
        lanes.rollout(CONVENTIONAL_GAINS, scenarios=block.arrays(), ki=np.zeros(4))


def _warm_family(name):
    """A flight-stack family on the x500: its fused rollout (objectives, traces) and its stepwise controller."""
    from ..controllers import family
    from . import QuadrotorParams, Scenario
    from .params import with_vehicle
    x500 = replace(with_vehicle(QuadrotorParams(), 'x500'), rotor_model=True, torque_input='body')
    scenario = Scenario(duration=0.05)
    stack = family(name)
    defaults = stack.parameters.defaults(x500)
    for kinds, traces in ((('iae',), False), ('all', False), (('iae',), True)):
        stack.rollout.rollout(defaults, x500, replace(scenario, controller=name), traces=traces, kinds=kinds)
    stack.rollout.BatchController(x500, scenario, defaults).compute(np.zeros((1, 12)))   # the stepwise controller


def _in_parallel(chosen, jobs) -> int:
    """Compile each family in a process of its own, ``jobs`` at a time (numba compiles on one core): the
    flight-stack families first, as they take longest; the exit status (1 with the failed family's errors)."""
    order = [c for c in chosen if c != 'luukkonen'] + [c for c in chosen if c == 'luukkonen']

    def one(name):
        return name, subprocess.run([sys.executable, '-m', __spec__.name, '--controllers', name, '--jobs', '1'],
                                    capture_output=True, text=True)
    with ThreadPoolExecutor(jobs) as pool:
        done = list(pool.map(one, order))
    failed = [(name, run) for name, run in done if run.returncode != 0]
    for name, run in failed:
        print(f'warm: error: compiling {name} failed (exit {run.returncode}):\n{run.stderr}', file=sys.stderr)
    return 1 if failed else 0


def main(argv=None) -> int:
    import argparse

    from .params import CONTROLLERS
    parser = argparse.ArgumentParser(prog='python -m dronetune_ros.model.warm', description=__doc__.splitlines()[0])
    parser.add_argument('--controllers', default=','.join(CONTROLLERS),
                        help=f'comma-separated controller families to compile (default: {",".join(CONTROLLERS)})')
    parser.add_argument('--jobs', type=int, default=len(os.sched_getaffinity(0)),
                        help='families compiled at once, each in a process of its own (default: the CPUs this '
                             'process may use)')
    args = parser.parse_args(argv)
    chosen = [c.strip() for c in args.controllers.split(',') if c.strip()]
    bad = [c for c in chosen if c not in CONTROLLERS]
    if bad or not chosen:
        print(f'warm: error: --controllers {args.controllers!r}: each must be one of {", ".join(CONTROLLERS)}',
              file=sys.stderr)
        return 2
    if args.jobs < 1:
        print(f'warm: error: --jobs {args.jobs}: must be an integer >= 1', file=sys.stderr)
        return 2
    start = time.perf_counter()
    if args.jobs > 1 and len(chosen) > 1:
        status = _in_parallel(chosen, min(args.jobs, len(chosen)))
        if status:
            return status
    else:
        warm(chosen)
    print(f'dronetune: kernels compiled or loaded in {time.perf_counter() - start:.1f} s ({", ".join(chosen)})',
          file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
