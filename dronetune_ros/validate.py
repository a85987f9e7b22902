"""``dronetune validate``: Monte-Carlo validation of gain sets on a (held-out) scenario set.

Per gain set: success rate (no divergence, errors inside the set's envelope and final band),
per-objective mean / p50 / p95 / worst, rotor saturation and per-axis stability margins; a table
(or with ``--json`` one object per gain set, a list under ``"results"`` for several), and with
``--out`` the JSON, the table and box plots.
"""
from __future__ import annotations

import json
from pathlib import Path

from .model.objectives import KINDS

#: Where the episodes run: in this process, or on a simulator node (owning the set and its
#: disturbances) and a controller node started for the validation.
BACKENDS = ('inprocess', 'ros')


def add_arguments(parser) -> None:
    parser.add_argument('--gains', action='append', required=True, metavar='FILE|conventional',
                        help='a controller gains file (a run\'s best_gains.yaml, PD or PID) or "conventional"; '
                             'repeat for several gain sets')
    parser.add_argument('--scenarios', required=True, metavar='FILE|nominal',
                        help='parameter file with a /** scenarios block (e.g. config/holdout.yaml), or "nominal" '
                             '(the paper\'s scenario)')
    parser.add_argument('--n', type=int, default=None, help='number of scenarios drawn (default: the set\'s)')
    parser.add_argument('--seed', type=int, default=None, help='seed of the draws (default: the set\'s)')
    parser.add_argument('--objective', choices=KINDS, default='iae', help='the cost\'s objective kind (default iae)')
    parser.add_argument('--backend', choices=BACKENDS, default='inprocess', help='where the episodes run')
    parser.add_argument('--out', default=None, help='directory for validation.json, validation.md and box plots')
    parser.add_argument('--json', action='store_true', help='print JSON instead of the table')


def gain_sets(specs) -> list:
    """``conventional`` or gains files, as GainSets (a bad file raises ValueError naming it)."""
    from .results import GainSet, read_gains
    return [GainSet.conventional() if spec == 'conventional' else read_gains(spec) for spec in specs]


def run(args) -> int:
    from .scenarios import load_scenario_set
    from .scenarios.validation import boxplots, table, validate
    scenario_set = load_scenario_set(args.scenarios, args.n, args.seed)   # a bad file stops here
    sets = gain_sets(args.gains)
    if args.backend == 'ros':
        from .nodes.ros_evaluator import ros_backend
        with ros_backend(scenario_set.params, scenario_set.base, batch_size=1, scenario_set=scenario_set,
                         objectives='all') as evaluation:
            summaries, results = validate(sets, scenario_set, args.objective, evaluation)
    else:
        summaries, results = validate(sets, scenario_set, args.objective)
    document = summaries[0] if len(summaries) == 1 else {'results': summaries}
    text = table(summaries, scenario_set)
    if args.out:
        from .results import RunFiles, atomic_write
        out = Path(args.out)
        files = RunFiles(out)
        files.write_json(out / 'validation.json', document)
        atomic_write(out / 'validation.md', text)
        cost, objectives = boxplots(summaries, results, args.objective)
        files.write_figure(out / 'cost.png', cost)
        files.write_figure(out / 'objectives.png', objectives)
    print(json.dumps(document) if args.json else text, end='\n' if args.json else '')
    return 0
