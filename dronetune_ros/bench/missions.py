"""``dronetune bench missions``: outer loops tuned on missions and judged on held-out missions beside the stack's
defaults (success, position RMS error and its ratio, per mission kind), and a mission episode's speed beside a
recovery episode's of the same family.

Per family (px4: ``config/px4_x500_missions.yaml``, held out on ``config/px4_x500_missions_holdout.yaml``, its
recoveries ``config/px4_x500.yaml``; ardupilot: the same names with ``ardupilot``): the tuning of its position,
velocity (and acceleration) loops in process, then the stack's defaults and the tuned file over the held-out
missions. A position RMS error is an episode's sqrt(ISE along + ISE cross + ISE z): the root mean square of its
3-D position error (a diverged episode's is its penalty's). Speed: the stack's defaults over the tuning set's
missions and over its recoveries, one core, taking turns (``bench.sim.best_times``): mission episodes per second
over recovery episodes per second, and per control step beside it (the episodes differ in length); the top-level
``episodes_per_s_ratio`` is the smallest of the families benched.

se3: tuned on ``config/se3_missions.yaml`` (the model), judged on ``config/se3_missions_holdout.yaml`` on the model
and on RotorPy with its aerodynamics on, four ways: RotorPy's own SE3Control and this family's law, each with
RotorPy's default gains and with the tuned ones; ``position_rms_ratio_default`` is the tuned gains in RotorPy's
SE3Control over RotorPy's defaults in it, on RotorPy. Speed: as above, against ``config/robust.yaml``'s recoveries
on the same drone and step (flown by the se3 law).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..scenarios.validation import per_mission, position_rms
from .sim import best_times

FAMILIES = ('px4', 'ardupilot', 'se3')


def add_arguments(parser) -> None:
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--families', default=','.join(FAMILIES), help='the families to bench, comma-separated '
                        '(default: px4,ardupilot,se3)')
    parser.add_argument('--out', default='results/bench_missions', help='where the tunings write their runs')
    parser.add_argument('--repeats', type=int, default=3, help='timings per speed figure; the best counts (default 3)')


def judged(result, scenario_set, c: int) -> dict:
    """Success, episodes and position RMS of candidate ``c``, overall and per mission kind
    (``scenarios.validation.per_mission``)."""
    rms = position_rms(result, c)
    return {'success_rate': float(result.success[c].mean()), 'episodes': int(len(rms)),
            'diverged': int(result.diverged[c].sum()), 'position_rms_mean': float(rms.mean()),
            'position_rms_p95': float(np.percentile(rms, 95)), 'per_kind': per_mission(result, scenario_set, c)}


def speed(name: str, missions, recoveries, repeats: int) -> dict:
    """One core: the family's defaults over the missions and over the recoveries, episodes and control steps per
    second."""
    import numba

    from ..controllers import family
    stack = family(name)
    sets = (missions, recoveries)
    evaluations = [stack.tuning.TUNING.evaluation(s, kinds=('iae',)) for s in sets]
    gains = [np.tile(stack.parameters.defaults(s.params), (4, 1)) for s in sets]
    flyers = [lambda g, e=e: e.run(g) for e in evaluations]
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        for fly, g in zip(flyers, gains):
            fly(g)                                     # compile or load the kernels, build the arrays, untimed
        seconds = best_times([tuple(gains)], repeats, flyers)
    finally:
        numba.set_num_threads(before)
    episodes = [4 * len(s) for s in sets]
    per_s = [n / t for n, t in zip(episodes, seconds)]
    steps = [p * s.base.steps for p, s in zip(per_s, sets)]
    return {'mission_episodes_per_s': per_s[0], 'recovery_episodes_per_s': per_s[1],
            'mission_steps_per_s': steps[0], 'recovery_steps_per_s': steps[1],
            'mission_episode_s': missions.base.duration, 'recovery_episode_s': recoveries.base.duration,
            'episodes_per_s_ratio': per_s[0] / per_s[1], 'steps_per_s_ratio': steps[0] / steps[1]}


def family_figures(name: str, experiment, holdout, recoveries, out: str, repeats: int) -> dict:
    """The figures of the family ``name`` (see the module's docstring)."""
    from ..controllers import family
    from ..scenarios import load_scenario_set
    from ..tuning.settings import TuningSettings
    from ..tuning.tuning import Tuning
    settings = TuningSettings.from_files([experiment], output_dir=str(Path(out) / name))
    held_out = load_scenario_set(holdout)
    if settings.controller != name or not settings.scenario_set.missions or not held_out.missions:
        raise ValueError(f'{experiment} and {holdout} must be mission sets flown by the {name} family')
    if held_out.params != settings.params or held_out.base.controller != name:
        raise ValueError(f'{holdout}: the held-out missions must fly the tuning set\'s vehicle and controller')
    stack = family(name)
    outcome = Tuning(settings, overwrite=True).run()
    params_file = outcome.run_dir / outcome.summary['gains_file']
    gains = np.stack([stack.parameters.defaults(held_out.params), stack.parameters.read(params_file, held_out.params)])
    result = stack.tuning.TUNING.evaluation(held_out).run(gains)
    default, tuned = judged(result, held_out, 0), judged(result, held_out, 1)
    values = dict(zip(stack.parameters.NAMES, gains[1]))
    out = {'experiment': str(experiment), 'holdout': str(holdout), **tuned,
           'position_rms_ratio_default': tuned['position_rms_mean'] / default['position_rms_mean'],
           'default': default, 'params_file': str(params_file),
           'tuned': {n: float(values[n]) for n in settings.tuned}, 'tuning_seconds': outcome.summary['seconds']['run'],
           'speed': speed(name, settings.scenario_set, _recoveries(recoveries, settings), repeats)}
    if name == 'se3':
        out['rotorpy'] = on_rotorpy(gains, held_out)
        mine = out['rotorpy']['rotorpy_control']
        out['position_rms_ratio_default'] = mine['tuned']['position_rms_mean'] / mine['default']['position_rms_mean']
    return out


def _recoveries(path, settings):
    """The recovery set of the speed ratio, flown by the family's controller on the tuning set's vehicle and step."""
    from dataclasses import replace

    from ..scenarios import ScenarioSet, load_scenario_set
    s = load_scenario_set(path)
    if s.base.controller == settings.controller:
        return s
    base = replace(s.base, controller=settings.controller, dt=settings.scenario.dt, duration=settings.scenario.duration)
    return ScenarioSet(s.block or None, settings.params, base, s.source)


def on_rotorpy(gains, held_out) -> dict:
    """The default and tuned se3 gains (rows of ``gains``) over ``held_out`` on RotorPy with aero on, flown by
    RotorPy's SE3Control and by the family's law."""
    from ..controllers.se3 import rotorpy as theirs
    from ..controllers.se3.rollout import BatchController
    from ..plants import make_plant
    from ..plants.episode import fly
    from ..scenarios.evaluate import SetResult
    arrays = held_out.arrays()
    out = {}
    for key, make in (('rotorpy_control', theirs.BatchController), ('family_law', BatchController)):
        control = make(arrays.params, arrays.scenario, gains, repeat=len(arrays))
        plant = make_plant('rotorpy', None, None, len(gains), scenarios=arrays, kinds='all', options={'aero': True})
        r = fly(plant, control)
        c, n = len(gains), len(arrays)
        result = SetResult.of(held_out, r.metrics.reshape(c, n, *r.metrics.shape[1:]), r.saturation.reshape(c, n),
                              r.diverged.reshape(c, n), r.divergence_time.reshape(c, n), True)
        out[key] = {'default': judged(result, held_out, 0), 'tuned': judged(result, held_out, 1)}
    return out


def measure(files: dict, out: str, repeats: int = 3) -> dict:
    """Every family's figures of ``files`` (name -> (tuning set, held-out set, recoveries)); null where not benched."""
    if repeats < 1:
        raise ValueError(f'--repeats must be >= 1, got {repeats}')
    result = {name: None for name in FAMILIES}
    for name, (experiment, holdout, recoveries) in files.items():
        result[name] = family_figures(name, experiment, holdout, recoveries, out, repeats)
    ratios = [result[n]['speed']['episodes_per_s_ratio'] for n in FAMILIES if result[n]]
    result['episodes_per_s_ratio'] = min(ratios) if ratios else None
    return result


def _print_table(r: dict) -> None:
    for name in FAMILIES:
        p = r[name]
        if p is None:
            continue
        s = p['speed']
        print(f"bench missions: {name} outer loops tuned on {p['experiment']} ({p['tuning_seconds']:.1f} s), judged on "
              f"{p['episodes']} missions of {p['holdout']}")
        print(f"{'gains':<10} {'success':>9} {'diverged':>9} {'pos RMS mean':>13} {'p95':>7}")
        for label, q in (('default', p['default']), ('tuned', p)):
            print(f"{label:<10} {100 * q['success_rate']:>8.1f} % {q['diverged']:>9} {q['position_rms_mean']:>11.3f} m "
                  f"{q['position_rms_p95']:>7.3f}")
        print(f"position RMS ratio tuned / default: {p['position_rms_ratio_default']:.3f}")
        print(f"{'kind':<15} {'n':>4} {'success default':>16} {'tuned':>7} {'RMS default':>12} {'tuned':>7}")
        for kind, q in p['per_kind'].items():
            d = p['default']['per_kind'][kind]
            print(f"{kind:<15} {q['episodes']:>4} {100 * d['success_rate']:>14.1f} % {100 * q['success_rate']:>5.1f} % "
                  f"{d['position_rms_mean']:>10.3f} m {q['position_rms_mean']:>7.3f}")
        print('tuned: ' + ', '.join(f'{k} {v:.4g}' for k, v in p['tuned'].items()) + f"  ({p['params_file']})")
        print(f"one core, {name} defaults: missions {s['mission_episodes_per_s']:.1f} episodes/s of "
              f"{s['mission_episode_s']:g} s, recoveries {s['recovery_episodes_per_s']:.1f} of "
              f"{s['recovery_episode_s']:g} s: ratio {s['episodes_per_s_ratio']:.2f} (per control step "
              f"{s['steps_per_s_ratio']:.2f})")
        if 'rotorpy' in p:
            print(f"on RotorPy, aero on ({p['episodes']} missions): {'controller':<22} {'gains':<9} {'success':>9} "
                  f"{'pos RMS mean':>13}")
            for key, label in (('rotorpy_control', "RotorPy's SE3Control"), ('family_law', 'the se3 law')):
                for gains in ('default', 'tuned'):
                    q = p['rotorpy'][key][gains]
                    print(f"{'':<36}{label:<22} {gains:<9} {100 * q['success_rate']:>8.1f} % "
                          f"{q['position_rms_mean']:>11.3f} m")


def run(args) -> int:
    from ..commands.tune import config_file
    names = [n.strip() for n in args.families.split(',') if n.strip()]
    if not names or any(n not in FAMILIES for n in names):
        raise ValueError(f'--families must name some of {", ".join(FAMILIES)}, got {args.families!r}')
    files = {n: (config_file(f'{n}_x500_missions.yaml'), config_file(f'{n}_x500_missions_holdout.yaml'),
                 config_file(f'{n}_x500.yaml')) for n in names if n != 'se3'}
    if 'se3' in names:
        files['se3'] = (config_file('se3_missions.yaml'), config_file('se3_missions_holdout.yaml'),
                        config_file('robust.yaml'))
    result = measure(files, args.out, args.repeats)
    if args.json:
        print(json.dumps(result))
    else:
        _print_table(result)
    return 0
