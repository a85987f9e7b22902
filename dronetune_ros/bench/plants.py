"""``dronetune bench plants``: each plant's speed in drone-seconds per wall second, and gain sets re-scored
on RotorPy with its aerodynamics on.

Speed: the conventional gains fly the paper's 10 s episode (``config/plant_check.yaml``'s model:
body torques, no drag, so every plant flies the same thing) in closed loop with the controller, in
process, as the simulator node would step them: per plant and batch size, simulated drone-seconds
per wall second, best of ``--repeats``; the fused model rollout is the reference. RotorPy and
MuJoCo are not batched by us: RotorPy steps each drone through ``solve_ivp`` in Python, MuJoCo
steps all drones of a batch as free bodies of one model in C.

Validation (with ``--gains``): every gain set on the model and on RotorPy with its own physics on
(aerodynamics, motor lag, wind), on the paper's scenario, once with the commanded torques mapped
as the model reads them (``torque_input: euler``, W^-T) and once sent as body moments, as a flight
stack would (``body``); with ``--scenarios FILE --n N`` also over N scenarios of a set.
"""
from __future__ import annotations

import json
import os
import time
from dataclasses import replace

import numpy as np

BATCHES = {'model': (1, 50), 'mujoco': (1, 50), 'rotorpy': (1, 4)}
CHECK = 'plant_check.yaml'


def add_arguments(parser) -> None:
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--repeats', type=int, default=3, help='timings per figure; the best counts (default 3)')
    parser.add_argument('--gains', action='append', default=[], metavar='FILE|conventional',
                        help='gain sets to re-score on RotorPy with its aerodynamics on (repeatable)')
    parser.add_argument('--scenarios', default=None, metavar='FILE', help='also re-score them over this set')
    parser.add_argument('--n', type=int, default=20, help='scenarios of --scenarios (default 20)')


def _check_file():
    from ..model.params import default_params_file
    return default_params_file().parent / CHECK


def _check_model():
    from ..model import read_param_file, split_config
    from ..model.params import default_params_file
    block = {**read_param_file(default_params_file()).get('/**', {}), **read_param_file(_check_file())['/**']}
    return split_config(block, source=CHECK)


def speed(repeats: int = 3) -> dict:
    """Drone-seconds per wall second of every plant in closed loop, and of the fused model rollout."""
    import numba

    from ..model import CONVENTIONAL_GAINS, BatchController, rollout
    from ..plants import fly, make_plant
    from ..plants.registry import plant_options
    params, scenario = _check_model()
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    rows = []
    try:
        for name, sizes in BATCHES.items():
            for aero in ((False, True) if name == 'rotorpy' else (False,)):
                options = plant_options(_check_file(), name)
                if name == 'rotorpy' and aero:
                    options = {}   # RotorPy's own physics: aerodynamics, motor lag, wind
                for n in sizes:
                    gains = np.tile(CONVENTIONAL_GAINS, (n, 1))
                    plant = make_plant(name, params, scenario, n, options=options)
                    controller = BatchController(params, scenario, gains)
                    fly(plant, controller)   # compile the kernels, untimed
                    best = min(_timed(lambda: fly(plant, controller)) for _ in range(repeats))
                    rows.append({'plant': name, 'options': 'own physics on' if aero else 'plant_check',
                                 'drones': n, 'seconds': best, 'drone_seconds_per_s': n * scenario.duration / best})
        for n in (1, 50):
            gains = np.tile(CONVENTIONAL_GAINS, (n, 1))
            rollout(gains, params, scenario)
            best = min(_timed(lambda: rollout(gains, params, scenario)) for _ in range(repeats))
            rows.append({'plant': 'model (fused rollout)', 'options': 'plant_check', 'drones': n, 'seconds': best,
                         'drone_seconds_per_s': n * scenario.duration / best})
    finally:
        numba.set_num_threads(before)
    return {'episode_s': scenario.duration, 'dt_s': scenario.dt, 'repeats': repeats, 'threads': 1, 'rows': rows}


def _timed(work) -> float:
    start = time.perf_counter()
    work()
    return time.perf_counter() - start


def rescore(specs, scenarios: str | None = None, n: int = 20) -> list:
    """The gain sets on the model and on RotorPy with its aerodynamics on: one comparison per torque
    convention (on the paper's scenario) and, with ``scenarios``, per convention over n of its scenarios."""
    from ..model import load_config
    from ..plants.compare import compare
    from ..scenarios import ScenarioSet, load_scenario_set
    from ..commands.validate import gain_sets
    sets = gain_sets(specs)
    params, scenario = load_config()
    cases = [('paper scenario', ScenarioSet.nominal(params, scenario))]
    if scenarios:
        chosen = load_scenario_set(scenarios, n)
        cases.append((f'{chosen.name} ({len(chosen)} scenarios)', chosen))
    out = []
    for label, chosen in cases:
        for torque_input in ('euler', 'body'):
            moved = ScenarioSet(chosen.block or None, replace(chosen.params, torque_input=torque_input), chosen.base,
                                chosen.source)
            start = time.perf_counter()
            document = compare(sets, moved, 'rotorpy')
            out.append({'set': label, 'torque_input': torque_input, 'seconds': time.perf_counter() - start,
                        **document})
    return out


def run(args) -> int:
    from ..plants.compare import table
    if args.repeats < 1:
        raise ValueError(f'--repeats must be >= 1, got {args.repeats}')
    result = {'load_average': os.getloadavg(), 'speed': speed(args.repeats)}
    if args.gains:
        result['rotorpy_aero'] = rescore(args.gains, args.scenarios, args.n)
    if args.json:
        print(json.dumps(result))
        return 0
    s = result['speed']
    print(f"bench plants: the conventional gains, {s['episode_s']:g} s episodes at dt {s['dt_s']:g} s "
          f"(config/{CHECK}'s model), closed loop in process, one numba thread, best of {s['repeats']}, "
          f"load average {', '.join(f'{v:.2f}' for v in result['load_average'])}")
    print(f"{'plant':<22} {'options':<16} {'drones':>6} {'seconds':>9} {'drone-s per s':>14}")
    for r in s['rows']:
        print(f"{r['plant']:<22} {r['options']:<16} {r['drones']:>6} {r['seconds']:>9.3f} "
              f"{r['drone_seconds_per_s']:>14.1f}")
    for case in result.get('rotorpy_aero', []):
        print(f"\n### {case['set']}, torque_input: {case['torque_input']}, RotorPy with aerodynamics, motor lag and "
              f"wind ({case['seconds']:.0f} s)\n")
        print(table(case), end='')
    return 0
