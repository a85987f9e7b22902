"""``dronetune simulate``: one episode of the scenario with given (default: conventional) gains.

For Luukkonen's law the gains are eight comma-separated numbers or a gains file (a run's
``best_gains.yaml``, PD or PID with its integral gains and anti-windup limit); for ``--controller px4``
PX4's defaults, a QGroundControl ``.params`` file, a PX4 log's parameters or NAME=VALUE pairs over the defaults;
for ``--controller ardupilot`` ArduPilot's defaults, the X500 V2 frame tune (``frame``), a Mission Planner
``.parm`` file or NAME=VALUE pairs.
"""
from __future__ import annotations

import json
import threading

import numpy as np

from . import add_vehicle_argument
from ..controllers import family
from ..model import GAIN_NAMES, OBJECTIVE_NAMES, load_config, rollout
from ..model.params import CONTROLLERS, read_param_file, with_vehicle
from ..tuning.files import GainSet, read_gains


def parse_gains(text: str):
    """``kp_phi,kd_phi,...,kd_z`` -> list of 8 floats (validated again by the model)."""
    parts = [p.strip() for p in text.split(',')]
    if len(parts) != len(GAIN_NAMES):
        raise ValueError(f'--gains needs {len(GAIN_NAMES)} comma-separated values '
                         f'({",".join(GAIN_NAMES)}), got {len(parts)}: {text!r}')
    values = []
    for name, part in zip(GAIN_NAMES, parts):
        try:
            values.append(float(part))
        except ValueError:
            raise ValueError(f'--gains: {name} is not a number: {part!r}') from None
    return values


def run_interruptibly(function, *args, **kwargs):
    """``function(*args, **kwargs)`` in a worker thread, so that Ctrl-C stops the command at once even
    while a numba kernel (which holds no GIL and checks no signal) runs for a long time."""
    out = {}

    def work():
        try:
            out['value'] = function(*args, **kwargs)
        except BaseException as err:  # noqa: BLE001 - handed to the caller's thread
            out['error'] = err
    worker = threading.Thread(target=work, name='rollout', daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(0.1)
    if 'error' in out:
        raise out['error']
    return out['value']


def add_arguments(parser) -> None:
    parser.add_argument('--params-file', help='ROS parameter file with the /** quadrotor block '
                        '(default: config/quadrotor.yaml, the paper)')
    parser.add_argument('--gains', type=str, default=None,
                        help='comma-separated ' + ','.join(GAIN_NAMES) + ', or a gains file such as a run\'s '
                        'best_gains.yaml, or "default", the vehicle\'s default gains (default: conventional)')
    parser.add_argument('--controller', choices=CONTROLLERS, default=None,
                        help='the control law (default: the parameter file\'s controller key, else luukkonen): '
                             'luukkonen (the paper\'s PD/PID), px4 (PX4\'s cascade, whose --gains are default, a '
                             'QGroundControl .params file such as a run\'s best_gains.params, a PX4 flight log (.ulg) '
                             'whose parameters it flies, a px4 run\'s best_gains.yaml, or NAME=VALUE pairs over its '
                             'defaults) or ardupilot (ArduCopter\'s, whose --gains are default, frame (the X500 V2 '
                             'frame tune), a Mission Planner .parm file such as a run\'s best_gains.parm, a run\'s '
                             'best_gains.yaml, or NAME=VALUE pairs)')
    add_vehicle_argument(parser)
    parser.add_argument('--json', action='store_true', help='print one JSON object')


def _luukkonen(text) -> GainSet:
    """The gain set of --gains for Luukkonen's law."""
    if text is None:
        gains = GainSet.conventional()
    elif text == 'default':
        gains = GainSet.default()
    elif ',' in text:
        gains = GainSet('given', np.array(parse_gains(text)), np.zeros(4))
    else:
        gains = read_gains(text)
    return gains


def run(args) -> int:
    params, scenario = load_config(args.params_file)
    given = read_param_file(args.params_file).get('/**', {}) if args.params_file and args.vehicle else {}
    params = with_vehicle(params, args.vehicle, given)
    stack = family(args.controller or scenario.controller)
    if stack is not None:
        result = run_interruptibly(stack.rollout.rollout, stack.tuning.TUNING.gains(args.gains, params), params,
                                   scenario)
    else:
        gains = _luukkonen(args.gains)
        result = run_interruptibly(rollout, gains.gains, params, scenario, ki=gains.ki,
                                   integral_limit=gains.integral_limit, integral_gate=gains.integral_gate)
    objectives = {name: float(v) for name, v in zip(OBJECTIVE_NAMES, result.objectives[0])}
    cost, diverged = float(result.cost[0]), bool(result.diverged[0])
    if args.json:
        print(json.dumps({'objectives': objectives, 'cost': cost, 'diverged': diverged}))
    else:
        for name, value in objectives.items():
            print(f'F_{name:<6} {value:.6f}')
        print(f'cost     {cost:.6f}')
        print(f'diverged {"yes" if diverged else "no"}')
    return 0
