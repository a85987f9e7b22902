"""``dronetune bench NAME``: the benchmarks, each printing its figures and ratios side by side."""
from __future__ import annotations

import importlib

#: (name, module, help); each module has ``add_arguments(parser)`` and ``run(args) -> int``.
BENCHMARKS = (
    ('sim', 'dronetune_ros.bench.sim', 'episodes per second of the batched model'),
    ('moo', 'dronetune_ros.bench.moo', "our algorithms beside pymoo's and the baselines at equal budgets"),
    ('ros', 'dronetune_ros.bench.ros', 'the paper run through three ROS processes vs in-process'),
    ('robust', 'dronetune_ros.bench.robust', 'robust evaluation speed vs one scenario, and the robust tuning'),
    ('plants', 'dronetune_ros.bench.plants', "each plant's drone-seconds per second; gain sets on RotorPy with aero on"),
    ('stacks', 'dronetune_ros.bench.stacks', "flight stacks' families tuned and held out beside their defaults, margins, "
                                             'speed'),
    ('missions', 'dronetune_ros.bench.missions', 'outer loops tuned on missions and held out beside the defaults, '
                                                 'mission speed'),
)


def add_arguments(parser) -> None:
    sub = parser.add_subparsers(dest='bench', required=True)
    for name, module, help_ in BENCHMARKS:
        bench = sub.add_parser(name, help=help_, description=help_)
        bench.set_defaults(_bench=module)
        importlib.import_module(module).add_arguments(bench)


def run(args) -> int:
    return importlib.import_module(args._bench).run(args)
