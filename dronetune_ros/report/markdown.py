"""REPORT.md: every table beside the paper's numbers, the figures, the explanations and the verdicts."""
from __future__ import annotations

from collections import Counter

from . import explain, paper
from .aggregate import timing_comparable
from .claims import part_counts
from .configuration import matching_duration
from .experiments import MOO, POPULATION_SIZES
from .paper_gains import bound_argument
from .results import Results
from .verdict import FAILS, HOLDS, INCONCLUSIVE, rule_text

PAPER = ('A. Shamshirgaran, H. Javidi, D. Simon, "Evolutionary Algorithms for Multi-Objective Optimization '
         'of Drone Controller Parameters"')


def _files(*names: str) -> str:
    return 'Files: ' + ', '.join(f'[`{n}`]({n})' for n in names)


def _figure(name: str, caption: str) -> str:
    return f'![{caption}]({name}.png)\n\n*{caption}* ([`{name}.png`]({name}.png))'


def _bullets(lines) -> str:
    return '\n'.join(f'- {line}' for line in lines)


def _backend(meta: dict) -> str:
    if meta['backend'] == 'inprocess':
        return 'inprocess: the batched model in this process'
    ls = meta['lockstep']
    pairs = ls.get('workers', 1)
    return (f'ros: {ls["episodes"]:,} lockstep episodes of {ls["batch_size"]} drones through the simulator and '
            f'controller nodes ({pairs} pair process{"es" if pairs > 1 else ""}, '
            f'{ls["lockstep_steps_per_s"]:,.0f} steps/s, {ls["failed_attempts"]} failed attempts); '
            'trajectories and the thread timing re-simulated in-process (the paths give identical numbers)')


def _setup(res: Results) -> str:
    m, p = res.meta, res.plan
    rows = [('command', f'`dronetune reproduce --backend {m["backend"]}' + (' --quick`' if m['plan'] == 'quick' else '`')),
            ('plan', f'{m["plan"]}: population {p.population}, {p.iterations} iterations (generation 0 = initial '
                     f'population), {p.trials} trials for the figures, {p.repeats} for the tables, '
                     f'{p.population_repeats} per population size'),
            ('seeds', f'trial i uses seed i (0..{max(p.trials, p.repeats, p.population_repeats) - 1}); the '
                      'conventional gains are in every initial population, as in the paper'),
            ('work', f'{m["runs"]} optimiser runs, {m["episodes"]:,} episodes (timing runs included)'),
            ('load average', m['load average']),
            ('wall time', f'experiments {m["experiments_seconds"]:.1f} s, timing runs {m["timing_seconds"]:.1f} s, '
                          f'tables and figures {m["report_seconds"]:.1f} s'),
            ('backend', _backend(m)),
            ('model', f'{res.scenario.duration:g} s episode, dt {res.scenario.dt:g} s, RK4 with {res.scenario.substeps} '
                      'substep(s), cost = sum of the four time-averaged absolute tracking errors')]
    rows += [(k, m[k]) for k in ('machine', 'numba threads', 'python', 'libraries', 'date (UTC)')]
    return '| | |\n|---|---|\n' + '\n'.join(f'| {k} | {v} |' for k, v in rows)


def headline(decided) -> str:
    """The count of the claims by verdict, as the rule gave them."""
    counts = Counter(c.verdict for c in decided)
    return (f'Of the paper\'s {len(decided)} claims, **{counts[HOLDS]} hold**, **{counts[FAILS]} do not hold** and '
            f'**{counts[INCONCLUSIVE]} are inconclusive** on our runs, under the one verdict rule below.')


def _number(x, spec: str) -> str:
    return '–' if x != x else format(x, spec)


def _claims(decided) -> str:
    lines = ['| topic | the paper says | on our runs | rule | margin ± spread | p (Holm) | seeds | verdict |',
             '|---|---|---|---|---|---|---|---|']
    for c in decided:
        e = c.evidence
        evidence = (f'{_number(e.margin, ".3g")} ± {_number(e.spread, ".2g")} {e.unit}' if not e.parts
                    else part_counts(e))
        kind = e.kind + (f' ({e.void})' if e.void else '')
        lines.append(f'| {c.topic} | {c.paper} | {c.ours} | {kind} | {evidence} | {_number(e.p_holm, ".2g")} | '
                     f'{e.seeds} | **{c.verdict}** |')
    parts = ['| part of | part | rule | margin ± spread | p (Holm) | verdict |', '|---|---|---|---|---|---|']
    for c in decided:
        for e in c.evidence.parts:
            parts.append(f'| {c.topic} | {e.claim} | {e.kind}: {e.rule} | {_number(e.margin, ".3g")} ± '
                         f'{_number(e.spread, ".2g")} {e.unit} | {_number(e.p_holm, ".2g")} | {e.verdict} |')
    return '\n\n'.join(['\n'.join(lines), 'The parts of the claims made of several statements:',
                         '\n'.join(parts), _files('claims.csv', 'claim_parts.csv')])


def _configuration(t: dict) -> str:
    duration = t['cost_vs_duration']
    matched = matching_duration(duration)
    shown = [r for r in duration.rows if r[0] in (2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0)]
    curve = duration.__class__(duration.name, duration.title, duration.columns[:7], [r[:7] for r in shown],
                               {c: '.4f' for c in duration.columns[1:7]})
    return '\n\n'.join([
        '## Configuration: every assumption, the paper\'s or ours',
        '`source` is computed item by item against the paper\'s numbers: "paper" where the paper states the value '
        'and ours equals it, "ours (paper: x)" where it states another, "ours" where it is silent.',
        t['configuration'].markdown(), _files('configuration.csv'),
        '### The cost against the episode length T',
        'The paper\'s cost is an integral of the errors; it states no T, and its conventional cost 0.3911 only '
        'matches ours per unit time. Raw integrals (cost x T) and costs:',
        curve.markdown(), _bullets(explain.duration(duration, matched)),
        _figure('cost_vs_duration', 'Cost and raw integral against T for the conventional and the paper\'s gains'),
        _files('cost_vs_duration.csv'),
    ])


def _paper_gains(res: Results, t: dict) -> str:
    table = t['paper_gains']
    arguments = [a for a in (bound_argument(res, who, 'theta', paper.RESPONSE[('theta', who)][2]) for who in ('pso', 'bbo'))
                 if a is not None]
    columns = ['gains', 'axis', 'kp', 'kd', 'objective', 'cost', 'slow_pole', 'pole_imag', 'fast_pole', 'damping',
               'overshoot', 'rise_time_s', 'settling_time_s', 'paper_overshoot', 'paper_rise_time_s',
               'paper_settling_time_s']
    return '\n\n'.join([
        '## The paper\'s own gains in our model',
        'Table III\'s mean gains (and, for reference, the conventional gains and our own mean tuned gains) run in '
        'our model. Poles are those of the closed loop linearised about hover (`dronetune_ros.analysis`): per '
        'axis s^2 + kd s + kp for the angles, s^2 + (kd + A_z/m) s + kp for z, sampled at dt; `slow_pole` is the '
        'dominant one. Responses are simulated (non-linear) from the paper\'s start, beside what its text reads off '
        'its figures.',
        table.markdown(columns),
        _bullets(explain.paper_gains(table, arguments)),
        _figure('paper_gains_response', 'The paper\'s Table III gains beside ours and the conventional PD'),
        _files('paper_gains.csv', 'paper_gains_response.csv'),
    ])


def _coverage_matrix(cov) -> str:
    """The paper's layout: row covers column, 'k/n (paper k/n)'."""
    head = '| covering \\ covered | ' + ' | '.join(a.upper() for a in MOO) + ' |'
    lines = [head, '|---|' + '---|' * len(MOO)]
    for covering in (*MOO, 'others'):
        cells = []
        for covered in MOO:
            if covering == covered:
                cells.append('–')
                continue
            r = cov.row(covering=covering, covered=covered)
            if covering == 'others':
                cells.append(f'{r["coverage"]:.0%} (paper {r["paper_coverage"]:.0%})')
            else:
                cells.append(f'{r["dominated"]}/{r["covered_size"]} (paper {r["paper_dominated"]}/'
                             f'{r["paper_covered_size"]})')
        label = 'Tot. % of Dom. Pts.' if covering == 'others' else covering.upper()
        lines.append(f'| {label} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def _aggregate(res: Results, t: dict) -> str:
    final = t['final_cost']
    trials, repeats = res.plan.trials, res.plan.repeats
    final_gains = {a: res.best_gains(res.plan.repeat_runs(a)) for a in ('bbo', 'pso')}
    return '\n\n'.join([
        '## 1. Aggregate method (BBO and PSO on the weighted cost)',
        '### Best cost', t['final_cost'].markdown(),
        '`paper_gains_in_our_model` is the cost our model gives the paper\'s own mean gains.',
        _bullets(explain.final_cost(final, matching_duration(t['cost_vs_duration']))),
        _figure('convergence', f'Best cost, mean ± std (shaded) over {trials} trials: BBO, PSO and random search '
                               'at the same budget'),
        _files('final_cost.csv', 'convergence.csv'),
        f'### PD tuning comparison (mean over {trials} trials)', t['gains'].markdown(), _bullets(explain.gains(t['gains'], final)),
        _files('gains.csv'),
        '### Trajectories and thrust',
        _figure('trajectory_z', f'z, mean ± std over {trials} trials'),
        _figure('trajectory_theta', f'theta, mean ± std over {trials} trials'),
        _figure('trajectory_phi', f'phi, mean ± std over {trials} trials'),
        _figure('thrust', f'log10 of the mean total thrust of the {trials} trials'),
        'Step response of the mean trajectories (overshoot beyond the reference; rise 10-90 %; settling into '
        '2 % of the initial error) beside the values the paper reads off its figures:',
        t['response'].markdown(), _bullets(explain.response(t['response'])),
        f'The response claims are decided on each of the {repeats} repeat runs\' own response (`response_runs.csv`).',
        _files('trajectories.csv', 'response.csv', 'response_runs.csv'),
        '### Sequential vs parallel run time', t['runtime'].markdown(),
        _bullets(explain.runtime(t['runtime'], *timing_comparable(res))),
        _files('runtime.csv'),
        f'### Repeatability over {repeats} trials', t['repeatability'].markdown(),
        _bullets(explain.repeatability(t['repeatability'], final_gains, final)), _files('repeatability.csv'),
        f'### Sensitivity to population size ({", ".join(map(str, POPULATION_SIZES))})', t['population'].markdown(),
        _bullets(explain.sensitivity(t['population'], {'BBO': ('bbo_mean', 'paper_bbo'),
                                                       'PSO': ('pso_mean', 'paper_pso')}, 1, final)),
        _files('population.csv'),
        '### Sensitivity of BBO to the emigration function', t['emigration'].markdown(),
        _bullets(explain.sensitivity(t['emigration'], {'BBO': ('mean', 'paper_mean')}, 1, final)), _files('emigration.csv'),
        '### Sensitivity of PSO to c1 and c2', t['pso_c1c2'].markdown(),
        _bullets(explain.sensitivity(t['pso_c1c2'], {'PSO': ('mean', 'paper_mean')}, 2, final)), _files('pso_c1c2.csv'),
        '### Sensitivity of PSO to the inertia weight w', t['pso_w'].markdown(),
        _bullets(explain.sensitivity(t['pso_w'], {'PSO': ('mean', 'paper_mean')}, 1, final)), _files('pso_w.csv'),
    ])


def _moo(res: Results, t: dict) -> str:
    seeds = res.plan.repeats
    return '\n\n'.join([
        '## 2. Multi-objective algorithms (VEBBO, NSBBO, VEPSO, NSPSO)',
        '### As the paper did: one run each (seed 0)',
        'Relative coverage: the entry in row A, column B is the number of B\'s points weakly dominated by A\'s front. '
        'The last row is the share of each front dominated by at least one of the other three.',
        _coverage_matrix(t['coverage']), _bullets(explain.coverage(t['coverage'], t['coverage_seeds'])),
        t['hypervolume'].markdown(),
        '`normalized_hv` is the paper\'s S (mean product of the objectives, smaller is better); `hypervolume` the '
        'exact volume dominated below the conventional gains\' objective vector (larger is better).',
        _bullets(explain.hypervolume(t['hypervolume'], t['moo_seeds'], t['final_cost'])), _files('coverage.csv', 'hypervolume.csv'),
        f'### Over {seeds} seeds: median and IQR, exact hypervolume, rank-sum tests (not in the paper)',
        t['moo_seeds'].markdown(),
        _figure('moo_seeds', f'Normalized and exact hypervolume over {seeds} seeds'),
        'Coverage over the seeds (median, quartiles; covering `others` is the "Tot." row):',
        t['coverage_seeds'].markdown(),
        'Two-sided Mann-Whitney U tests, Holm-corrected over this table (`better_holm`: the better algorithm when '
        'p_holm < 0.05; `–` where the metric has no better direction):',
        t['moo_ranksum'].markdown(), _files('moo_runs.csv', 'moo_seeds.csv', 'coverage_seeds.csv', 'moo_ranksum.csv'),
        '### Pareto fronts and the chosen solution',
        _figure('front_parallel', 'Seed-0 front points better than the conventional PD in all four objectives, '
                                  'relative to its objectives'),
        _figure('front_projection', 'The same points on the two most conflicting objectives'),
        'The chosen solution is the knee point of the seed-0 NSBBO front:', t['knee'].markdown(),
        _figure('knee_response', 'Response of the knee-point controller beside the conventional PD'),
        _files('fronts.csv', 'knee.csv', 'knee_response.csv'),
    ])


def _baselines(t: dict) -> str:
    return '\n\n'.join(['## Baseline: random search at the same budget',
                         'Uniform random search in the same box, with the conventional gains in its first '
                         'generation, at the budget of every aggregated table (its rows and `rs_*` columns there):',
                         t['baselines'].markdown(), _bullets(explain.baselines(t['baselines'])),
                         _files('baselines.csv')])


def render(res: Results, t: dict, figures: dict, decided) -> str:
    """The whole REPORT.md."""
    return '\n\n'.join([
        f'# Reproduction of {PAPER}',
        'Every number of the paper stands beside ours (`paper_*` columns); every table is also a CSV and every '
        f'figure a PNG in this directory ({len(t)} CSV, {len(figures)} PNG).',
        headline(decided),
        '## The verdict rule', rule_text(),
        '## Which of the paper\'s conclusions hold on our runs', _claims(decided),
        '## Set-up', _setup(res), _configuration(t), _paper_gains(res, t),
        _aggregate(res, t), _moo(res, t), _baselines(t),
    ]) + '\n'
