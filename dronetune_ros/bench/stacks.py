"""``dronetune bench stacks``: each flight stack's family tuned on its robust set and judged on its held-out
set beside the stack's defaults, with its loops' margins, and its episodes per second beside Luukkonen's.

For px4: the tuning of ``config/px4_x500.yaml`` in process (its ``best_gains.params`` written to
``--out``), then PX4's defaults and the tuned file over ``config/px4_x500_holdout.yaml``: success rate,
mean cost and its ratio to the defaults', the smallest phase and gain margin of the rate loops at the
held-out set's worst delay and motor lag. Speed: PX4's defaults and Luukkonen's conventional gains over the
tuning set's scenarios (neither diverges there on config/px4_x500.yaml), on the same vehicle and step, on one core, taking turns
(``bench.sim.best_times``). ArduPilot's family is not
built yet: its entry is null.
"""
from __future__ import annotations

import json

import numpy as np

from .sim import best_times

CANDIDATES = 20


def add_arguments(parser) -> None:
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--params-file', default=None, help='the px4 tuning set (default: config/px4_x500.yaml)')
    parser.add_argument('--holdout', default=None, help='its held-out set (default: config/px4_x500_holdout.yaml)')
    parser.add_argument('--out', default='results/bench_stacks', help='where the tuning writes its run')
    parser.add_argument('--repeats', type=int, default=3, help='timings per speed figure; the best counts (default 3)')


def speed(settings, repeats: int) -> dict:
    """Episodes per second on one core of the px4 family (PX4's defaults) and of Luukkonen's law (the
    conventional gains) over the same scenarios, and the share of them that diverged (a diverged episode
    stops early)."""
    from dataclasses import replace

    import numba

    from ..model import CONVENTIONAL_GAINS
    from ..optim.drone import InProcessEvaluator
    from ..scenarios import ScenarioSet
    px4 = InProcessEvaluator(scenarios=settings.scenario_set, evaluation=settings.evaluation, tuned=settings.tuned)
    same = ScenarioSet(settings.scenario_set.block, settings.params, replace(settings.scenario, controller='luukkonen'))
    luukkonen = InProcessEvaluator(scenarios=same, evaluation=settings.evaluation)
    batches = [(np.tile(settings.initial_gains, (CANDIDATES, 1)), np.tile(CONVENTIONAL_GAINS, (CANDIDATES, 1)))]
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        px4(batches[0][0]), luukkonen(batches[0][1])   # compile or load the kernels, untimed
        seconds = best_times(batches, repeats, [px4, luukkonen])
    finally:
        numba.set_num_threads(before)
    episodes = CANDIDATES * len(settings.scenario_set)
    diverged = (px4.episodes.run(batches[0][0]).diverged.mean(), luukkonen.episodes.run(batches[0][1]).diverged.mean())
    return {'episodes': episodes, 'px4_episodes_per_s': episodes / seconds[0],
            'luukkonen_episodes_per_s': episodes / seconds[1], 'ratio': seconds[1] / seconds[0],
            'px4_diverged_share': float(diverged[0]), 'luukkonen_diverged_share': float(diverged[1])}


def measure(experiment, holdout, out: str, repeats: int = 3) -> dict:
    """The px4 figures (see the module's docstring)."""
    from ..commands.validate import gain_sets
    from ..controllers.px4.margins import AXES
    from ..scenarios import load_scenario_set
    from ..scenarios.validation import validate
    from ..tuning.settings import TuningSettings
    from ..tuning.tuning import Tuning
    if repeats < 1:
        raise ValueError(f'--repeats must be >= 1, got {repeats}')
    settings = TuningSettings.from_files([experiment], output_dir=out)
    if settings.controller != 'px4':
        raise ValueError(f'{experiment}: bench stacks tunes the px4 family (controller: px4), got {settings.controller}')
    held_out = load_scenario_set(holdout)
    if held_out.base.controller != 'px4' or held_out.params != settings.params:
        raise ValueError(f'{holdout}: the held-out set must fly the px4 family on the tuning set\'s vehicle')
    outcome = Tuning(settings, overwrite=True).run()
    params_file = outcome.run_dir / outcome.summary['gains_file']
    (default, tuned), _ = validate(gain_sets(['default', str(params_file)], held_out), held_out, settings.objective)
    rates = [tuned['margins'][axis]['rate'] for axis in AXES]
    phase = [m['phase_margin_deg'] for m in rates if m['phase_margin_deg'] is not None]
    gain = [m['gain_margin_db'] for m in rates if m['gain_margin_db'] is not None]
    fast = speed(settings, repeats)
    px4 = {'success_rate': tuned['success_rate'], 'episodes': tuned['episodes'], 'cost_mean': tuned['cost']['mean'],
           'default_success_rate': default['success_rate'], 'default_cost_mean': default['cost']['mean'],
           'cost_ratio_default': tuned['cost']['mean'] / default['cost']['mean'],
           'min_phase_margin_deg': min(phase) if phase else None, 'min_gain_margin_db': min(gain) if gain else None,
           'margin_conditions': tuned['margins']['conditions'], 'params_file': str(params_file),
           'tuning_cost': outcome.cost, 'tuning_reference_cost': outcome.summary['reference_cost'],
           'tuning_seconds': outcome.summary['seconds']['run'], 'speed': fast}
    return {'experiment': str(experiment), 'holdout': str(holdout), 'px4': px4, 'ardupilot': None,
            'episodes_per_s_ratio_px4': fast['ratio']}


def _print_table(r: dict) -> None:
    p, s = r['px4'], r['px4']['speed']
    print(f"bench stacks: px4 tuned on {r['experiment']} ({p['tuning_seconds']:.1f} s, cost {p['tuning_cost']:.4g} "
          f"against PX4's defaults' {p['tuning_reference_cost']:.4g}), judged on {p['episodes']} scenarios of "
          f"{r['holdout']}")
    print(f"{'gains':<14} {'success':>9} {'mean cost':>10}")
    print(f"{'PX4 defaults':<14} {100 * p['default_success_rate']:>8.1f} % {p['default_cost_mean']:>10.4g}")
    print(f"{'tuned':<14} {100 * p['success_rate']:>8.1f} % {p['cost_mean']:>10.4g}   ratio {p['cost_ratio_default']:.3f}")
    c = p['margin_conditions']
    print(f"tuned rate loops: smallest phase margin {p['min_phase_margin_deg']:.1f} deg, gain margin "
          f"{p['min_gain_margin_db']:.2f} dB (delay {c['delay_steps']} steps, motor {c['motor_time_constant']:.4g} s)")
    print(f"one core, {s['episodes']} episodes a batch: px4 {s['px4_episodes_per_s']:.0f} episodes/s "
          f"({100 * s['px4_diverged_share']:.0f} % diverged), luukkonen {s['luukkonen_episodes_per_s']:.0f} "
          f"({100 * s['luukkonen_diverged_share']:.0f} % diverged), ratio {s['ratio']:.2f}")
    print(f"tuned parameters: {p['params_file']}; ardupilot: not built yet")


def run(args) -> int:
    from ..commands.tune import config_file
    result = measure(args.params_file or config_file('px4_x500.yaml'), args.holdout or config_file('px4_x500_holdout.yaml'),
                     args.out, args.repeats)
    if args.json:
        print(json.dumps(result))
    else:
        _print_table(result)
    return 0
