"""``dronetune validate``: Monte-Carlo validation of gain sets on a (held-out) scenario set.

Per gain set: success rate (no divergence, errors inside the set's envelope and final band),
per-objective mean / p50 / p95 / worst, rotor saturation and per-axis stability margins; a table
(or with ``--json`` one object per gain set, a list under ``"results"`` for several), and with
``--out`` the JSON, the table and box plots. With ``--plant P`` every gain set flies on the model
and on plant P (``docs/plants.md``): the table puts their objectives side by side with the rank
correlation over the gain sets, and the JSON has validate's keys for P's run plus ``"model"`` and
``"difference"`` per gain set.
"""
from __future__ import annotations

import json
from pathlib import Path

from . import add_vehicle_argument
from ..backend import BACKENDS, open_evaluator
from ..model.objectives import KINDS

#: Where the episodes run: in this process, or on a simulator node (owning the set and its
#: disturbances) and a controller node started for the validation.


def add_arguments(parser) -> None:
    from ..plants import names
    parser.add_argument('--gains', action='append', required=True, metavar='FILE|conventional|default',
                        help='a controller gains file (a run\'s best_gains.yaml, PD or PID), a run\'s front.csv (every '
                             'row), "conventional" (the paper drone\'s) or "default" (the vehicle\'s default gains); for '
                             'controller px4 "default", NAME=VALUE pairs, a QGroundControl .params file (a run\'s '
                             'best_gains.params) or a PX4 log (.ulg); for controller ardupilot "default", "frame" (the '
                             'X500 V2 frame tune), NAME=VALUE pairs or a Mission Planner .parm file (a run\'s '
                             'best_gains.parm); repeat for several gain sets')
    parser.add_argument('--scenarios', default=None, metavar='FILE|nominal',
                        help='parameter file with a /** scenarios block (e.g. config/holdout.yaml), or "nominal" '
                             '(the base scenario alone); default: the --params-file\'s set, else nominal')
    parser.add_argument('--params-file', default=None, metavar='FILE',
                        help='parameter file of the model (/**, layered on config/quadrotor.yaml), an optional '
                             'scenarios block, and the plants\' options (/**/simulator: <plant>: {...})')
    parser.add_argument('--plant', choices=names(), default=None,
                        help='also fly every gain set on this plant and compare it with the model')
    parser.add_argument('--n', type=int, default=None, help='number of scenarios drawn (default: the set\'s)')
    parser.add_argument('--seed', type=int, default=None, help='seed of the draws (default: the set\'s)')
    parser.add_argument('--objective', choices=KINDS, default='iae', help='the cost\'s objective kind (default iae)')
    add_vehicle_argument(parser)
    parser.add_argument('--backend', choices=BACKENDS, default='inprocess', help='where the episodes run')
    parser.add_argument('--out', default=None, help='directory for validation.json, validation.md and box plots')
    parser.add_argument('--json', action='store_true', help='print JSON instead of the table')


def gain_sets(specs, scenario_set=None) -> list:
    """``conventional``, gains files or a run's CSV of gain sets, as GainSets (a bad file raises ValueError naming it);
    for a flight stack's ``scenario_set``, its baselines (``default``; ardupilot: ``frame``), NAME=VALUE pairs or its
    parameter files over the vehicle's defaults."""
    from ..controllers import family
    from ..tuning.files import GainSet, read_gain_rows, read_gains
    stack = family(scenario_set.base.controller) if scenario_set is not None else None
    if stack is not None:
        return [stack.tuning.TUNING.gain_set(spec, scenario_set.params) for spec in specs]
    out = []
    for spec in specs:
        if spec == 'conventional':
            out.append(GainSet.conventional())
        elif spec == 'default':
            out.append(GainSet.default())
        elif str(spec).endswith('.csv'):
            out += read_gain_rows(spec)
        else:
            out.append(read_gains(spec))
    return out


def scenario_set(args):
    """The set the gain sets fly: ``--scenarios``, or the ``--params-file``'s (its scenarios block, else its base
    scenario alone), or the paper's scenario."""
    from ..scenarios import ScenarioSet, load_scenario_set
    if args.params_file is None:
        return load_scenario_set(args.scenarios or 'nominal', args.n, args.seed)
    if args.scenarios not in (None, 'nominal'):
        raise ValueError(f'--scenarios {args.scenarios} and --params-file {args.params_file} both give the model: '
                         'put the scenarios block in the --params-file')
    from ..model import read_param_file, split_config
    from ..model.params import default_params_file
    model = read_param_file(args.params_file).get('/**', {})
    if 'scenarios' in model and args.scenarios is None:
        return load_scenario_set(args.params_file, args.n, args.seed)
    model.pop('scenarios', None)
    defaults = read_param_file(default_params_file()).get('/**', {}) if default_params_file().exists() else {}
    if args.n not in (None, 1):
        raise ValueError(f'the nominal set is one scenario, got --n {args.n}')
    return ScenarioSet.nominal(*split_config({**defaults, **model}, source=args.params_file))


def run(args) -> int:
    from ..scenarios.validation import boxplots, table, validate
    chosen = scenario_set(args)   # a bad file stops here
    if args.vehicle is not None:
        from ..model.params import read_param_file, with_vehicle
        from ..scenarios import ScenarioSet
        given = {k for f in (args.params_file, args.scenarios) if f not in (None, 'nominal')
                 for k in read_param_file(f).get('/**', {})}
        chosen = ScenarioSet(chosen.block, with_vehicle(chosen.params, args.vehicle, given), chosen.base,
                             source=chosen.source)
    sets = gain_sets(args.gains, chosen)
    if args.plant is not None:
        from ..plants import compare as comparison
        from ..plants.registry import plant_options
        options = plant_options(args.params_file, args.plant) if args.params_file else {}
        comparison.check_options(args.plant, comparison.options_table(args.plant), options)   # before any episode
        with open_evaluator(args.backend, chosen.params, chosen.base, batch_size=1, scenario_set=chosen,
                            simulator={'plant': args.plant, args.plant: options}, objectives='all') as evaluation:
            full = comparison.compare(sets, chosen, args.plant, options, args.objective, evaluation)
        text, figures = comparison.table(full), None
        document = full if len(sets) > 1 else {**full['results'][0], **{k: v for k, v in full.items() if k != 'results'}}
    else:
        with open_evaluator(args.backend, chosen.params, chosen.base, batch_size=1, scenario_set=chosen,
                            objectives='all') as evaluation:
            summaries, results = validate(sets, chosen, args.objective, evaluation)
        document = summaries[0] if len(summaries) == 1 else {'results': summaries}
        text, figures = table(summaries, chosen), (summaries, results)
    if args.out:
        from ..tuning.files import RunFiles, atomic_write
        out = Path(args.out)
        files = RunFiles(out)
        files.write_json(out / 'validation.json', document)
        atomic_write(out / 'validation.md', text)
        if figures:
            cost, objectives = boxplots(*figures, args.objective)
            files.write_figure(out / 'cost.png', cost)
            files.write_figure(out / 'objectives.png', objectives)
    print(json.dumps(document) if args.json else text, end='\n' if args.json else '')
    return 0
