"""The aggregate-method tables (BBO and PSO on the weighted cost), each beside the paper's numbers."""
from __future__ import annotations

import numpy as np

from ..model import CONVENTIONAL_GAINS, GAIN_LOWER, GAIN_NAMES, GAIN_UPPER, STATE_NAMES, rollout
from . import paper
from .experiments import C1C2, EMIGRATIONS, INERTIAS, POPULATION_SIZES
from .response import step_metrics
from .results import Results
from .table import Table

ALGORITHMS = ('bbo', 'pso')
#: States of the trajectory table and the step-response metrics.
RESPONSE_STATES = ('z', 'theta', 'phi', 'psi')


def _cost_formats(columns, **extra) -> dict:
    """Markdown formats of a cost table: 4 decimals, standard deviations to 2 significant digits."""
    formats = {c: '.2g' if 'std' in c else '.4f' for c in columns}
    formats.update(extra)
    return formats


def _stats(values) -> tuple[float, float]:
    values = np.asarray(values, dtype=float)
    return float(values.mean()), float(values.std(ddof=1)) if values.size > 1 else 0.0


def gain_table(res: Results) -> Table:
    """The paper's PD tuning comparison: bounds, conventional and mean tuned gains over the trials."""
    tuned = {a: res.best_gains(res.plan.trial_runs(a)) for a in ALGORITHMS}
    rows = []
    for j, name in enumerate(GAIN_NAMES):
        rows.append([name, GAIN_LOWER[j], GAIN_UPPER[j], CONVENTIONAL_GAINS[j],
                     tuned['pso'][:, j].mean(), tuned['pso'][:, j].std(ddof=1), paper.GAINS_PSO[j],
                     tuned['bbo'][:, j].mean(), tuned['bbo'][:, j].std(ddof=1), paper.GAINS_BBO[j]])
    return Table('gains', f'PD tuning comparison (mean gains over {res.plan.trials} trials)',
                 ['gain', 'min', 'max', 'conventional', 'pso_mean', 'pso_std', 'paper_pso',
                  'bbo_mean', 'bbo_std', 'paper_bbo'], rows, {c: '.3f' for c in ('pso_std', 'bbo_std')})


def final_cost_table(res: Results) -> Table:
    """Final best cost of the trials beside the paper's, and the paper's own gains scored by our model."""
    paper_gains = np.array([paper.GAINS_BBO, paper.GAINS_PSO])
    scored = rollout(paper_gains, res.params, res.scenario).cost
    conventional = float(rollout(CONVENTIONAL_GAINS, res.params, res.scenario).cost[0])
    rows = [['conventional', conventional, 0.0, paper.CONVENTIONAL_COST, conventional]]
    for name, cost in zip(ALGORITHMS, scored):
        mean, std = _stats(res.best_costs(res.plan.trial_runs(name)))
        rows.append([name, mean, std, paper.FINAL_COST[name], float(cost)])
    columns = ['controller', 'mean', 'std', 'paper', 'paper_gains_in_our_model']
    return Table('final_cost', f'Final best cost, mean over {res.plan.trials} trials',
                 columns, rows, _cost_formats(columns))


def convergence_table(res: Results) -> Table:
    """Best cost so far per generation, mean and std over the trials (the convergence figure)."""
    columns, data = ['generation'], []
    for name in ALGORITHMS:
        generation, curves = res.curves(res.plan.trial_runs(name))
        columns += [f'{name}_mean', f'{name}_std']
        data += [curves.mean(axis=0), curves.std(axis=0, ddof=1)]
    rows = [[int(g), *(float(d[i]) for d in data)] for i, g in enumerate(generation)]
    return Table('convergence', 'Best cost per generation (mean, std over trials)', columns, rows)


def trajectory_table(res: Results) -> Table:
    """z, theta, phi, psi of the trials' best gains (mean, std) and log10 of the mean total thrust."""
    columns, data = ['time_s'], []
    time = None
    for name in ('bbo', 'pso', 'conventional'):
        gains = CONVENTIONAL_GAINS[None, :] if name == 'conventional' else res.best_gains(res.plan.trial_runs(name))
        traces = res.simulate(gains).traces
        time = traces.time
        for state in RESPONSE_STATES:
            x = traces.states[:, :, STATE_NAMES.index(state)]
            columns.append(f'{name}_{state}_mean')
            data.append(x.mean(axis=0))
            if name != 'conventional':
                columns.append(f'{name}_{state}_std')
                data.append(x.std(axis=0, ddof=1))
        thrust = traces.commands[:, :, 0].mean(axis=0)  # held over each step: repeat the last one
        columns.append(f'{name}_log10_thrust')
        data.append(np.log10(np.append(thrust, thrust[-1])))
    rows = [[float(t), *(float(d[i]) for d in data)] for i, t in enumerate(time)]
    return Table('trajectories', 'Mean and std of the states over trials; log10 of mean thrust (N)', columns, rows)


def response_table(trajectories: Table) -> Table:
    """Overshoot, rise and settling time of the mean trajectories beside what the paper reads off its figures."""
    time = np.array(trajectories.column('time_s'))
    rows = []
    for state in RESPONSE_STATES:
        for name in ('bbo', 'pso', 'conventional'):
            m = step_metrics(time, np.array(trajectories.column(f'{name}_{state}_mean')))
            quoted = paper.RESPONSE.get((state, name), (None, None, None))
            rows.append([state, name, m.overshoot, m.rise_time, m.settling_time,
                         *(float('nan') if q is None else q for q in quoted)])
    return Table('response', 'Step response of the mean trajectories (overshoot in m or rad, times in s)',
                 ['state', 'controller', 'overshoot', 'rise_time_s', 'settling_time_s', 'paper_overshoot',
                  'paper_rise_time_s', 'paper_settling_time_s'], rows,
                 {c: '.3f' for c in ('overshoot', 'rise_time_s', 'settling_time_s')})


def runtime_table(res: Results) -> Table:
    """Sequential (one numba thread) against parallel (all threads) BBO run time."""
    seq, par = res.timing['sequential'], res.timing['parallel']
    p = paper.RUNTIME_S
    rows = [['sequential', seq.threads, seq.seconds, p['sequential'], seq.load],
            ['parallel', par.threads, par.seconds, p['parallel'], par.load],
            ['ratio sequential/parallel', float('nan'), seq.seconds / par.seconds, p['sequential'] / p['parallel'],
             float('nan')]]
    run = res.plan.timing_run()
    return Table('runtime', f'Run time of BBO, population {run.params["population_size"]}, '
                 f'{run.params["iterations"]} iterations ({run.budget} episodes), best of {res.plan.timing_repeats}',
                 ['mode', 'threads', 'seconds', 'paper_seconds', 'load_average'], rows,
                 {'threads': '.0f', 'seconds': '.3g', 'load_average': '.1f'})


def repeatability_table(res: Results) -> Table:
    rows = []
    for name in ALGORITHMS:
        c = res.best_costs(res.plan.repeat_runs(name))
        rows.append([name, c.min(), c.max(), c.mean(), c.std(ddof=1), *paper.REPEATABILITY[name]])
    columns = ['algorithm', 'min', 'max', 'avg', 'std', 'paper_min', 'paper_max', 'paper_avg', 'paper_std']
    return Table('repeatability', f'Repeatability over {res.plan.repeats} trials',
                 columns, rows, _cost_formats(columns))


def population_table(res: Results) -> Table:
    rows = []
    for size in POPULATION_SIZES:
        bbo = _stats(res.best_costs(res.plan.population_runs('bbo', size)))
        pso = _stats(res.best_costs(res.plan.population_runs('pso', size)))
        rows.append([size, *bbo, paper.POPULATION[size][0], *pso, paper.POPULATION[size][1]])
    columns = ['population', 'bbo_mean', 'bbo_std', 'paper_bbo', 'pso_mean', 'pso_std', 'paper_pso']
    return Table('population', f'Cost against population size ({res.plan.iterations} iterations, '
                 f'mean over {res.plan.population_repeats} runs)',
                 columns, rows, _cost_formats(columns, population='.0f'))


def emigration_table(res: Results) -> Table:
    rows = [[f, *_stats(res.best_costs(res.plan.emigration_runs(f))), *paper.EMIGRATION[f]] for f in EMIGRATIONS]
    columns = ['emigration', 'mean', 'std', 'paper_mean', 'paper_std']
    return Table('emigration', f'BBO against the emigration function ({res.plan.repeats} runs)',
                 columns, rows, _cost_formats(columns))


def c1c2_table(res: Results) -> Table:
    rows = [[c1, c2, *_stats(res.best_costs(res.plan.c1c2_runs(c1, c2))), *paper.C1C2[(c1, c2)]] for c1, c2 in C1C2]
    columns = ['c1', 'c2', 'mean', 'std', 'paper_mean', 'paper_std']
    return Table('pso_c1c2', f'PSO against c1, c2 ({res.plan.repeats} runs)',
                 columns, rows, _cost_formats(columns, c1='.0f', c2='.0f'))


def inertia_table(res: Results) -> Table:
    rows = [[w, *_stats(res.best_costs(res.plan.inertia_runs(w))), *paper.INERTIA[w]] for w in INERTIAS]
    columns = ['w', 'mean', 'std', 'paper_mean', 'paper_std']
    return Table('pso_w', f'PSO against the inertia weight w ({res.plan.repeats} runs)',
                 columns, rows, _cost_formats(columns, w='.1f'))

