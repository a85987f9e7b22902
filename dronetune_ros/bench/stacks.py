"""``dronetune bench stacks``: each flight stack's family tuned on its robust set and judged on its held-out
set beside the stack's defaults, with its loops' margins, and its episodes per second beside Luukkonen's.

Per family (px4: ``config/px4_x500.yaml`` and ``config/px4_x500_holdout.yaml``; ardupilot:
``config/ardupilot_x500.yaml`` and ``config/ardupilot_x500_holdout.yaml``): the tuning in process (its
stack's parameter file written to ``--out``), then the stack's defaults (for ardupilot also the X500 V2
frame tune) and the tuned file over the held-out set: success rate, mean cost and its ratio to the
baselines', the smallest phase and gain margin of the rate loops at the held-out set's worst delay and motor
lag. Speed: the stack's defaults and Luukkonen's conventional gains over the tuning set's scenarios, on the
same vehicle and step, on one core, taking turns (``bench.sim.best_times``). The ratio of Luukkonen's
episodes per second to the previous main's is ``bench sim``'s to measure: null here.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..controllers import FLIGHT_STACKS
from .sim import best_times

CANDIDATES = 20



def add_arguments(parser) -> None:
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--families', default=','.join(FLIGHT_STACKS), help='the families to bench, comma-separated '
                        '(default: px4,ardupilot)')
    for name in FLIGHT_STACKS:
        parser.add_argument(f'--{name}-params-file', default=None,
                            help=f'the {name} tuning set (default: config/{name}_x500.yaml)')
        parser.add_argument(f'--{name}-holdout', default=None,
                            help=f'its held-out set (default: config/{name}_x500_holdout.yaml)')
    parser.add_argument('--out', default='results/bench_stacks', help='where the tunings write their runs')
    parser.add_argument('--repeats', type=int, default=3, help='timings per speed figure; the best counts (default 3)')


def speed(settings, repeats: int) -> dict:
    """Episodes per second on one core of a flight-stack family (the stack's defaults) and of Luukkonen's law
    (the conventional gains) over the same scenarios, and the share of them that diverged (a diverged episode
    stops early)."""
    from dataclasses import replace

    import numba

    from ..model import CONVENTIONAL_GAINS
    from ..optim.drone import InProcessEvaluator
    from ..scenarios import ScenarioSet
    stack = InProcessEvaluator(scenarios=settings.scenario_set, evaluation=settings.evaluation, tuned=settings.tuned)
    same = ScenarioSet(settings.scenario_set.block, settings.params, replace(settings.scenario, controller='luukkonen'))
    luukkonen = InProcessEvaluator(scenarios=same, evaluation=settings.evaluation)
    batches = [(np.tile(settings.initial_gains, (CANDIDATES, 1)), np.tile(CONVENTIONAL_GAINS, (CANDIDATES, 1)))]
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        stack(batches[0][0]), luukkonen(batches[0][1])   # compile or load the kernels, untimed
        seconds = best_times(batches, repeats, [stack, luukkonen])
    finally:
        numba.set_num_threads(before)
    episodes = CANDIDATES * len(settings.scenario_set)
    diverged = (stack.episodes.run(batches[0][0]).diverged.mean(), luukkonen.episodes.run(batches[0][1]).diverged.mean())
    return {'episodes': episodes, 'episodes_per_s': episodes / seconds[0],
            'luukkonen_episodes_per_s': episodes / seconds[1], 'ratio': seconds[1] / seconds[0],
            'diverged_share': float(diverged[0]), 'luukkonen_diverged_share': float(diverged[1])}


def family_figures(name: str, experiment, holdout, out: str, repeats: int = 3) -> dict:
    """The figures of the family ``name`` (see the module's docstring)."""
    from ..commands.validate import gain_sets
    from ..controllers import family
    from ..scenarios import load_scenario_set
    from ..scenarios.validation import validate
    from ..tuning.settings import TuningSettings
    from ..tuning.tuning import Tuning
    settings = TuningSettings.from_files([experiment], output_dir=str(Path(out) / name))
    if settings.controller != name:
        raise ValueError(f'{experiment}: the {name} tuning set must fly the {name} family (controller: {name}), got '
                         f'{settings.controller}')
    held_out = load_scenario_set(holdout)
    if held_out.base.controller != name or held_out.params != settings.params:
        raise ValueError(f'{holdout}: the held-out set must fly the {name} family on the tuning set\'s vehicle')
    stack = family(name)
    outcome = Tuning(settings, overwrite=True).run()
    params_file = outcome.run_dir / outcome.summary['gains_file']
    baselines = list(stack.tuning.TUNING.baselines)
    *base, tuned = validate(gain_sets([*baselines, str(params_file)], held_out), held_out, settings.objective)[0]
    rates = [tuned['margins'][axis]['rate'] for axis in stack.margins.AXES]
    phase = [m['phase_margin_deg'] for m in rates if m['phase_margin_deg'] is not None]
    gain = [m['gain_margin_db'] for m in rates if m['gain_margin_db'] is not None]
    out = {'success_rate': tuned['success_rate'], 'episodes': tuned['episodes'], 'cost_mean': tuned['cost']['mean'],
           'cost_p50': tuned['cost']['p50'], 'diverged': tuned['diverged'],
           'min_phase_margin_deg': min(phase) if phase else None, 'min_gain_margin_db': min(gain) if gain else None,
           'margin_conditions': tuned['margins']['conditions'], 'params_file': str(params_file),
           'tuning_cost': outcome.cost, 'tuning_reference_cost': outcome.summary['reference_cost'],
           'tuning_seconds': outcome.summary['seconds']['run'], 'speed': speed(settings, repeats)}
    for label, b in zip(baselines, base):
        key = 'default' if label == 'default' else f'{label}_tune'
        out.update({f'{key}_success_rate': b['success_rate'], f'{key}_cost_mean': b['cost']['mean'],
                    f'{key}_cost_p50': b['cost']['p50'], f'cost_ratio_{key}': tuned['cost']['mean'] / b['cost']['mean']})
    return out


def measure(files: dict, out: str, repeats: int = 3) -> dict:
    """Every family's figures of ``files`` (name -> (tuning set, held-out set)); a family not benched is null."""
    if repeats < 1:
        raise ValueError(f'--repeats must be >= 1, got {repeats}')
    result = {name: None for name in FLIGHT_STACKS}
    for name, (experiment, holdout) in files.items():
        result[name] = {'experiment': str(experiment), 'holdout': str(holdout),
                        **family_figures(name, experiment, holdout, out, repeats)}
    result['episodes_per_s_ratio_px4'] = result['px4']['speed']['ratio'] if result['px4'] else None
    result['episodes_per_s_ratio_ardupilot'] = result['ardupilot']['speed']['ratio'] if result['ardupilot'] else None
    result['episodes_per_s_ratio_luukkonen'] = None   # to the previous main: bench sim's
    return result


def _print_table(r: dict) -> None:
    from ..controllers import family
    for name in FLIGHT_STACKS:
        p = r[name]
        if p is None:
            continue
        stack, s = family(name), p['speed']
        print(f"bench stacks: {name} tuned on {p['experiment']} ({p['tuning_seconds']:.1f} s, cost {p['tuning_cost']:.4g} "
              f"against {stack.REFERENCE}' {p['tuning_reference_cost']:.4g}), judged on {p['episodes']} scenarios of "
              f"{p['holdout']}")
        print(f"{'gains':<20} {'success':>9} {'mean cost':>10} {'median':>8}")
        for label, key in ((stack.REFERENCE, 'default'), ('frame tune', 'frame_tune')):
            if f'{key}_cost_mean' in p:
                print(f"{label:<20} {100 * p[f'{key}_success_rate']:>8.1f} % {p[f'{key}_cost_mean']:>10.4g} "
                      f"{p[f'{key}_cost_p50']:>8.4g}")
        ratios = ', '.join(f"{k[len('cost_ratio_'):]} {v:.3f}" for k, v in p.items() if k.startswith('cost_ratio_'))
        print(f"{'tuned':<20} {100 * p['success_rate']:>8.1f} % {p['cost_mean']:>10.4g} {p['cost_p50']:>8.4g}   "
              f"mean-cost ratio to {ratios}")
        c = p['margin_conditions']
        print(f"tuned rate loops: smallest phase margin {p['min_phase_margin_deg']:.1f} deg, gain margin "
              f"{p['min_gain_margin_db']:.2f} dB (delay {c['delay_steps']} steps, motor {c['motor_time_constant']:.4g} s)")
        print(f"one core, {s['episodes']} episodes a batch: {name} {s['episodes_per_s']:.0f} episodes/s "
              f"({100 * s['diverged_share']:.0f} % diverged), luukkonen {s['luukkonen_episodes_per_s']:.0f} "
              f"({100 * s['luukkonen_diverged_share']:.0f} % diverged), ratio {s['ratio']:.2f}")
        print(f"tuned parameters: {p['params_file']}")


def run(args) -> int:
    from ..commands.tune import config_file
    names = [n.strip() for n in args.families.split(',') if n.strip()]
    unknown = [n for n in names if n not in FLIGHT_STACKS]
    if unknown or not names:
        raise ValueError(f'--families must name some of {", ".join(FLIGHT_STACKS)}, got {args.families!r}')
    files = {name: (getattr(args, f'{name}_params_file') or config_file(f'{name}_x500.yaml'),
                    getattr(args, f'{name}_holdout') or config_file(f'{name}_x500_holdout.yaml')) for name in names}
    result = measure(files, args.out, args.repeats)
    if args.json:
        print(json.dumps(result))
    else:
        _print_table(result)
    return 0
