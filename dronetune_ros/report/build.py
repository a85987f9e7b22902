"""Results -> every table as CSV, every figure as PNG, and REPORT.md, in one directory."""
from __future__ import annotations

import time
from pathlib import Path

from . import aggregate, configuration, moo, paper, paper_gains, plots
from .claims import claims, claims_table, parts_table
from .markdown import render
from .results import Results


def make_tables(res: Results) -> dict:
    """Every table but the claims', by name, in report order."""
    trajectories = aggregate.trajectory_table(res)
    runs = moo.moo_runs_table(res)
    knee = moo.knee_table(res)
    built = [configuration.configuration_table(res), configuration.duration_table(res),
             paper_gains.paper_gains_table(res), paper_gains.paper_gains_response_table(res),
             aggregate.gain_table(res), aggregate.final_cost_table(res), aggregate.convergence_table(res), trajectories,
             aggregate.response_table(trajectories), aggregate.response_runs_table(res), aggregate.runtime_table(res),
             aggregate.repeatability_table(res), aggregate.population_table(res), aggregate.emigration_table(res),
             aggregate.c1c2_table(res), aggregate.inertia_table(res), moo.coverage_table(res),
             moo.hypervolume_table(res), runs, moo.moo_seeds_table(runs), moo.coverage_seeds_table(res),
             moo.ranksum_table(runs), moo.fronts_table(res), knee, moo.knee_response_table(res, knee),
             aggregate.baselines_table(res, runs)]
    return {table.name: table for table in built}


def make_figures(out: Path, t: dict, trials: int) -> dict:
    """Every figure, by name: the PNG's path."""
    duration = t['cost_vs_duration']
    figures = {'cost_vs_duration': plots.cost_vs_duration(out, duration, configuration.matching_duration(duration),
                                                          paper.CONVENTIONAL_COST),
               'paper_gains_response': plots.paper_gains_response(out, t['paper_gains_response']),
               'convergence': plots.convergence(out, t['convergence'], t['final_cost'], trials)}
    for state in ('z', 'theta', 'phi'):
        figures[f'trajectory_{state}'] = plots.trajectory(out, t['trajectories'], state, trials)
    figures['thrust'] = plots.thrust(out, t['trajectories'], trials)
    figures['front_parallel'] = plots.front_parallel(out, t['fronts'], t['knee'])
    figures['front_projection'] = plots.front_projection(out, t['fronts'], t['knee'])
    figures['knee_response'] = plots.knee_response(out, t['knee_response'])
    figures['moo_seeds'] = plots.moo_seeds(out, t['moo_runs'])
    return figures


def build(res: Results, out: Path) -> Path:
    """Write the CSVs, PNGs and REPORT.md to ``out``; returns REPORT.md's path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    t = make_tables(res)
    decided = claims(res, t)      # decided on the other tables, all claims at once
    t['claims'], t['claim_parts'] = claims_table(decided), parts_table(decided)
    for table in t.values():
        table.write_csv(out)
    figures = make_figures(out, t, res.plan.trials)
    res.meta['report_seconds'] = time.perf_counter() - start
    path = out / 'REPORT.md'
    path.write_text(render(res, t, figures, decided))
    return path
