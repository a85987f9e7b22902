"""The aggregate-method tables (BBO and PSO on the weighted cost), each beside the paper's numbers and
beside random search at the same budget (the ``random_search`` rows and ``rs_*`` columns)."""
from __future__ import annotations

import os

import numpy as np

from ..model import CONVENTIONAL_GAINS, GAIN_LOWER, GAIN_NAMES, GAIN_UPPER, STATE_NAMES, rollout
from . import paper
from .experiments import BASELINE, C1C2, EMIGRATIONS, INERTIAS, POPULATION_SIZES
from .response import step_metrics
from .results import Results
from .table import Table

ALGORITHMS = ('bbo', 'pso')
#: Timing is comparable when each mode ran this long, with the rest of the machine using at most this share of it.
MIN_TIMED_SECONDS, QUIET_SHARE = 10.0, 0.1
#: States of the trajectory table and the step-response metrics.
RESPONSE_STATES = ('z', 'theta', 'phi', 'psi')


def _cost_formats(columns, **extra) -> dict:
    """Markdown formats of a cost table: 4 decimals, standard deviations to 2 significant digits."""
    formats = {c: '.2g' if 'std' in c else '.4f' for c in columns}
    formats.update(extra)
    return formats


nan = float('nan')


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
    rows.append([BASELINE, *_stats(res.best_costs(res.plan.baseline_runs(seeds=res.plan.trials))), nan, nan])
    columns = ['controller', 'mean', 'std', 'paper', 'paper_gains_in_our_model']
    return Table('final_cost', f'Final best cost, mean over {res.plan.trials} trials',
                 columns, rows, _cost_formats(columns))


def convergence_table(res: Results) -> Table:
    """Best cost so far per generation, mean and std over the trials (the convergence figure), random search too."""
    columns, data = ['generation'], []
    for name in (*ALGORITHMS, BASELINE):
        runs = res.plan.baseline_runs(seeds=res.plan.trials) if name == BASELINE else res.plan.trial_runs(name)
        generation, curves = res.curves(runs)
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


def timing_comparable(res: Results) -> tuple[bool, str]:
    """Whether the speed-up may stand beside the paper's, and why (not)."""
    seq, par = res.timing['sequential'], res.timing['parallel']
    cores = os.cpu_count() or 1
    short = min(seq.total, par.total)
    busy = max(seq.others_cores, par.others_cores)
    if busy != busy:
        return False, 'the platform does not tell how busy the rest of the machine was'
    if short < MIN_TIMED_SECONDS:
        return False, f'a mode ran {short:.2g} s in all, under the {MIN_TIMED_SECONDS:g} s that a speed-up needs'
    if busy > QUIET_SHARE * cores:
        return False, (f'other processes used {busy:.2f} of {cores} cores while it ran (more than '
                       f'{QUIET_SHARE:.0%} of the machine)')
    return True, (f'each mode ran {short:.0f} s or more in all, other processes used at most {busy:.2f} of '
                  f'{cores} cores meanwhile')


def runtime_table(res: Results) -> Table:
    """Sequential (one numba thread) against parallel (all threads) BBO: totals over the timing runs."""
    seq, par = res.timing['sequential'], res.timing['parallel']
    p = paper.RUNTIME_S
    n = len(seq.seconds)
    rows = [['sequential', seq.threads, n, seq.total, float(np.median(seq.seconds)), p['sequential'], seq.others_cores],
            ['parallel', par.threads, n, par.total, float(np.median(par.seconds)), p['parallel'], par.others_cores],
            ['ratio sequential/parallel', nan, n, seq.total / par.total,
             float(np.median(np.array(seq.seconds) / np.array(par.seconds))), p['sequential'] / p['parallel'], nan]]
    run = res.plan.timing_runs()[0]
    comparable, why = timing_comparable(res)
    return Table('runtime', f'Run time of BBO, population {run.params["population_size"]}, '
                 f'{run.params["iterations"]} iterations ({run.budget} episodes), {n} seeds timed in each mode '
                 f'({"comparable" if comparable else "not comparable"}: {why})',
                 ['mode', 'threads', 'runs', 'total_seconds', 'median_run_seconds', 'paper_seconds', 'others_cores'],
                 rows, {'threads': '.0f', 'runs': '.0f', 'total_seconds': '.3g', 'median_run_seconds': '.3g', 'others_cores': '.2f'})


def repeatability_table(res: Results) -> Table:
    rows = []
    for name in (*ALGORITHMS, BASELINE):
        c = res.best_costs(res.plan.baseline_runs() if name == BASELINE else res.plan.repeat_runs(name))
        rows.append([name, c.min(), c.max(), c.mean(), c.std(ddof=1), *paper.REPEATABILITY.get(name, (nan,) * 4)])
    columns = ['algorithm', 'min', 'max', 'avg', 'std', 'paper_min', 'paper_max', 'paper_avg', 'paper_std']
    return Table('repeatability', f'Repeatability over {res.plan.repeats} trials',
                 columns, rows, _cost_formats(columns))


def population_table(res: Results) -> Table:
    rows = []
    for size in POPULATION_SIZES:
        bbo = _stats(res.best_costs(res.plan.population_runs('bbo', size)))
        pso = _stats(res.best_costs(res.plan.population_runs('pso', size)))
        rs = _stats(res.best_costs(res.plan.baseline_population_runs(size)))
        rows.append([size, *bbo, paper.POPULATION[size][0], *pso, paper.POPULATION[size][1], *rs])
    columns = ['population', 'bbo_mean', 'bbo_std', 'paper_bbo', 'pso_mean', 'pso_std', 'paper_pso', 'rs_mean', 'rs_std']
    return Table('population', f'Cost against population size ({res.plan.iterations} iterations, '
                 f'mean over {res.plan.population_repeats} runs)',
                 columns, rows, _cost_formats(columns, population='.0f'))


def _baseline_row(res: Results, settings: int) -> list:
    """A sensitivity table's random-search row: the label, blank settings, mean, std, no paper value."""
    return [BASELINE, *[nan] * (settings - 1), *_stats(res.best_costs(res.plan.baseline_runs())), nan, nan]


def emigration_table(res: Results) -> Table:
    rows = [[f, *_stats(res.best_costs(res.plan.emigration_runs(f))), *paper.EMIGRATION[f]] for f in EMIGRATIONS]
    rows.append(_baseline_row(res, 1))
    columns = ['emigration', 'mean', 'std', 'paper_mean', 'paper_std']
    return Table('emigration', f'BBO against the emigration function ({res.plan.repeats} runs)',
                 columns, rows, _cost_formats(columns))


def c1c2_table(res: Results) -> Table:
    rows = [[c1, c2, *_stats(res.best_costs(res.plan.c1c2_runs(c1, c2))), *paper.C1C2[(c1, c2)]] for c1, c2 in C1C2]
    rows.append(_baseline_row(res, 2))
    columns = ['c1', 'c2', 'mean', 'std', 'paper_mean', 'paper_std']
    return Table('pso_c1c2', f'PSO against c1, c2 ({res.plan.repeats} runs)',
                 columns, rows, _cost_formats(columns, c1='.0f', c2='.0f'))


def inertia_table(res: Results) -> Table:
    rows = [[w, *_stats(res.best_costs(res.plan.inertia_runs(w))), *paper.INERTIA[w]] for w in INERTIAS]
    rows.append(_baseline_row(res, 1))
    columns = ['w', 'mean', 'std', 'paper_mean', 'paper_std']
    return Table('pso_w', f'PSO against the inertia weight w ({res.plan.repeats} runs)',
                 columns, rows, _cost_formats(columns, w='.1f'))



def response_runs_table(res: Results) -> Table:
    """Step response of every repeat run's best gains, per state: the per-seed data of the response claims.

    A response that never settles within the episode is given the episode's length as its settling time.
    """
    rows = []
    for name in (*ALGORITHMS, BASELINE):
        runs = res.plan.baseline_runs() if name == BASELINE else res.plan.repeat_runs(name)
        traces = res.simulate(res.best_gains(runs)).traces
        for i, run in enumerate(runs):
            for state in RESPONSE_STATES:
                m = step_metrics(traces.time, traces.states[i, :, STATE_NAMES.index(state)])
                settling = res.scenario.duration if np.isnan(m.settling_time) else m.settling_time
                rows.append([name, run.seed, state, m.overshoot, m.rise_time, settling])
    return Table('response_runs', 'Step response of each repeat run\'s best gains',
                 ['algorithm', 'seed', 'state', 'overshoot', 'rise_time_s', 'settling_time_s'], rows)


def baselines_table(res: Results, moo_runs: Table) -> Table:
    """Random search at the budget of every aggregated table, beside what the tuned runs reach there."""
    plan, rows = res.plan, []

    def add(experiment, setting, runs, values, compared):
        v = np.asarray(values, dtype=float)
        rows.append([experiment, setting, runs[0].budget, len(v), float(np.median(v)), float(v.mean()),
                     float(v.std(ddof=1)) if v.size > 1 else 0.0, float(v.min()), float(v.max()), compared])

    def tuned(runs_by_name):
        return '; '.join(f'{a} {np.mean(res.best_costs(r)):.4f}' for a, r in runs_by_name.items())

    trials = plan.baseline_runs(seeds=plan.trials)
    add('final_cost', f'{plan.trials} trials', trials, res.best_costs(trials),
        tuned({a: plan.trial_runs(a) for a in ALGORITHMS}))
    default = plan.baseline_runs()
    add('repeatability', f'{plan.repeats} trials', default, res.best_costs(default),
        tuned({a: plan.repeat_runs(a) for a in ALGORITHMS}))
    for size in POPULATION_SIZES:
        runs = plan.baseline_population_runs(size)
        add('population', f'population {size}', runs, res.best_costs(runs),
            tuned({a: plan.population_runs(a, size) for a in ALGORITHMS}))
    spans = {'bbo over the emigration functions': [plan.emigration_runs(f) for f in EMIGRATIONS],
             'pso over c1, c2': [plan.c1c2_runs(*c) for c in C1C2], 'pso over w': [plan.inertia_runs(w) for w in INERTIAS]}
    add('emigration, pso_c1c2, pso_w', 'default budget', default, res.best_costs(default),
        '; '.join(f'{k} {min(m):.4f}-{max(m):.4f}' for k, m in
                  ((k, [np.mean(res.best_costs(r)) for r in v]) for k, v in spans.items())))
    algorithms = np.array(moo_runs.column('algorithm'))
    for metric in ('normalized_hv', 'hypervolume', 'pareto_points'):
        values = np.array(moo_runs.column(metric), dtype=float)
        others = '; '.join(f'{a} median {np.median(values[algorithms == a]):.3g}'
                           for a in dict.fromkeys(algorithms) if a != BASELINE)
        add('moo_runs', f'front of all evaluations: {metric}', default, values[algorithms == BASELINE], others)
    return Table('baselines', 'Random search at the same budget as each aggregated table (seeds 0..n-1)',
                 ['experiment', 'setting', 'budget', 'seeds', 'median', 'mean', 'std', 'min', 'max', 'tuned'], rows)
