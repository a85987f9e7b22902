"""The paper's conclusions, each put as evidence for the one verdict rule of :mod:`.verdict`.

A claim here is what the paper's text concludes (not our reading of its tables), with its threshold:
the size it states, else the common reading resolution. This module only gathers the per-seed values
and names the comparison; every verdict comes from :func:`.verdict.decide_all`, applied to all
claims at once (one Holm family). Aggregate-method claims rest on the ten repeat runs (seeds 0-9,
whose first five are the figures' trials); multi-objective ones on the ten seeds per algorithm.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import paper
from .aggregate import timing_comparable
from .experiments import C1C2, INERTIAS, MOO, POPULATION_SIZES
from .results import Results
from .table import Table
from .verdict import (COST_TOLERANCE, OVERSHOOT_RESOLUTION, TIME_RESOLUTION, VERDICTS, Evidence, above, all_of, decide_all,
                      lower, paired_faster, same, single_run, statistic_above, statistic_within)

#: Response quantities of the claims: (response_runs column, resolution, unit).
RESPONSE = {'overshoot': ('overshoot', OVERSHOOT_RESOLUTION, 'm|rad'),
            'rise time': ('rise_time_s', TIME_RESOLUTION, 's'),
            'settling time': ('settling_time_s', TIME_RESOLUTION, 's')}


@dataclass(frozen=True)
class Claim:
    """A conclusion of the paper: its topic, its words, a summary of our runs, and the decided evidence."""

    topic: str
    paper: str
    ours: str
    evidence: Evidence

    @property
    def verdict(self) -> str:
        return self.evidence.verdict


def _median(x):
    return np.median(x, axis=-1)


def _per_seed(table, column: str, **match) -> np.ndarray:
    """Values of ``column`` of the rows matching ``match``, in seed order."""
    rows = [dict(zip(table.columns, r)) for r in table.rows]
    return np.array([r[column] for r in rows if all(r[k] == v for k, v in match.items())], dtype=float)


def _first_half(res: Results, runs) -> np.ndarray:
    """Per run: the mean best cost over generations 1 .. iterations // 2 (lower = converges faster)."""
    generation, curves = res.curves(runs)
    half = (generation > 0) & (generation <= res.plan.iterations // 2)
    return curves[:, half].mean(axis=1) if half.any() else curves[:, -1]


def _timing_void(res: Results) -> str:
    comparable, why = timing_comparable(res)
    return '' if comparable else f'timing not comparable: {why}'


def _aggregate(res: Results, t: dict) -> list[tuple]:
    plan = res.plan
    conv = t['final_cost'].row(controller='conventional')['mean']
    cost = {a: res.best_costs(plan.repeat_runs(a)) for a in ('bbo', 'pso')}
    rs = res.best_costs(plan.baseline_runs())
    out = []

    def improvement(x):
        return 1.0 - _median(x) / conv

    out.append(('improvement', 'BBO and PSO are more than 30 % better than the conventional PD (0.2701, 0.2646 vs 0.3911)',
                f'median improvement BBO {improvement(cost["bbo"]):.1%}, PSO {improvement(cost["pso"]):.1%} on '
                f'{conv:.4f}; random search at the same budget {improvement(rs):.1%}',
                all_of('more than 30 % better than the conventional PD',
                       [above(f'{a.upper()} more than 30 % better', 1.0 - cost[a] / conv, 0.30, 'share',
                              ' improvement on the conventional cost') for a in ('bbo', 'pso')])))

    half = {a: _first_half(res, plan.repeat_runs(a)) for a in ('bbo', 'pso')}
    out.append(('convergence', 'BBO converges faster than PSO',
                f'mean best cost over the first half of the iterations, median BBO {np.median(half["bbo"]):.4f}, '
                f'PSO {np.median(half["pso"]):.4f}',
                lower('BBO converges faster than PSO', half['bbo'], half['pso'], unit='cost',
                      what=' (mean best cost over iterations 1..I/2)')))

    pooled = float(np.median(np.concatenate(list(cost.values()))))
    out.append(('final cost', 'the final means of BBO and PSO are almost the same (0.2701 vs 0.2646, 2 % apart)',
                f'median BBO {np.median(cost["bbo"]):.4f}, PSO {np.median(cost["pso"]):.4f} '
                f'({abs(np.median(cost["bbo"]) - np.median(cost["pso"])) / pooled:.1%} apart)',
                same('BBO and PSO end almost the same', [cost['bbo'], cost['pso']], COST_TOLERANCE, 'share', pooled)))

    out += _response(t['response_runs'])

    timing = res.timing
    seq, par = np.array(timing['sequential'].seconds), np.array(timing['parallel'].seconds)
    out.append(('run time', f'parallel BBO is faster than sequential ({paper.RUNTIME_S["sequential"]:.0f} vs '
                f'{paper.RUNTIME_S["parallel"]:.0f} s)',
                f'{seq.sum():.1f} s vs {par.sum():.1f} s over {len(seq)} paired runs on {timing["parallel"].threads} '
                f'threads (median ratio {np.median(seq / par):.2f})',
                paired_faster('parallel BBO is faster than sequential', seq, par, void=_timing_void(res))))

    repeat = {a: res.best_costs(plan.repeat_runs(a)) for a in ('bbo', 'pso')}

    def cv(x):
        return np.std(x, axis=-1, ddof=1) / np.mean(x, axis=-1)

    out.append(('repeatability', 'small variability over 10 trials (std 1.5 % of the mean for BBO, 0.3 % for PSO)',
                f'std {cv(repeat["bbo"]):.2%} (BBO), {cv(repeat["pso"]):.2%} (PSO) of the mean; random search '
                f'{cv(rs):.2%}',
                all_of('small variability', [statistic_within(f'{a.upper()} varies little', [repeat[a]], cv,
                                                              COST_TOLERANCE, 'share', ' std / mean')
                                             for a in ('bbo', 'pso')])))

    groups = {a: [res.best_costs(plan.population_runs(a, size)) for size in POPULATION_SIZES] for a in ('bbo', 'pso')}
    k = len(POPULATION_SIZES)
    scale = float(np.median(np.concatenate(groups['bbo'] + groups['pso'])))

    def range_gap(*xs):
        medians = np.stack([_median(x) for x in xs])
        return (np.ptp(medians[:k], axis=0) - np.ptp(medians[k:], axis=0)) / scale

    spans = {a: np.ptp([np.median(g) for g in groups[a]]) for a in groups}
    out.append(('population size', 'the population size affects BBO more than PSO (ranges 0.0348 vs 0.0049)',
                f'range of the median cost over the sizes: BBO {spans["bbo"]:.4f}, PSO {spans["pso"]:.4f}',
                statistic_above('population size affects BBO more than PSO', groups['bbo'] + groups['pso'], range_gap,
                                0.0, 'share', ' (BBO range - PSO range) / median cost')))

    lin, sin_ = res.best_costs(plan.emigration_runs('linear')), res.best_costs(plan.emigration_runs('sinusoidal'))
    pooled = float(np.median(np.concatenate([lin, sin_])))
    out.append(('emigration', 'linear emigration gives a better BBO cost than sinusoidal (0.2696 vs 0.3037)',
                f'median linear {np.median(lin):.4f}, sinusoidal {np.median(sin_):.4f}',
                lower('linear emigration is better than sinusoidal', lin, sin_, unit='share', scale=pooled)))

    for topic, groups_, quoted, what in (
            ('PSO c1, c2', [res.best_costs(plan.c1c2_runs(*c)) for c in C1C2], paper.C1C2, 'c1 and c2'),
            ('PSO w', [res.best_costs(plan.inertia_runs(w)) for w in INERTIAS], paper.INERTIA, 'w')):
        means = np.array([m for m, _ in quoted.values()])
        medians = np.array([np.median(g) for g in groups_])
        pooled = float(np.median(np.concatenate(groups_)))
        out.append((topic, f'PSO is insensitive to {what} (means span {np.ptp(means) / means.mean():.1%})',
                    f'medians span {np.ptp(medians) / pooled:.1%} of the cost',
                    same(f'PSO is insensitive to {what}', groups_, COST_TOLERANCE, 'share', pooled)))
    return out


def _response(runs) -> list[tuple]:
    """z (PSO better), theta (the same), phi (PSO better): per-seed step responses of the repeat runs."""
    def values(algorithm, state, quantity):
        return _per_seed(runs, RESPONSE[quantity][0], algorithm=algorithm, state=state)

    def summary(state, quantities):
        return '; '.join(f'{q} PSO {np.median(values("pso", state, q)):.3g} vs BBO '
                         f'{np.median(values("bbo", state, q)):.3g}' for q in quantities) + ' (medians)'

    def better(state, quantities):
        return [lower(f'PSO {state} {q} below BBO\'s', values('pso', state, q), values('bbo', state, q),
                      RESPONSE[q][1], RESPONSE[q][2]) for q in quantities]

    theta = ('overshoot', 'rise time', 'settling time')
    return [
        ('z response', 'PSO has less z overshoot (0.05 vs 0.1 m), a better rise time (about 1 s) and a better '
         'settling time (about 3 s) than BBO', summary('z', theta),
         all_of('PSO has the better z response', better('z', theta))),
        ('theta response', 'BBO and PSO give about the same theta response (0.05 rad overshoot, 0.5 s rise, '
         '1.5 s settling)', summary('theta', theta),
         all_of('BBO and PSO give the same theta response',
                [same(f'theta {q} the same', [values('pso', 'theta', q), values('bbo', 'theta', q)],
                      RESPONSE[q][1], RESPONSE[q][2]) for q in theta])),
        ('phi response', 'PSO has less phi overshoot (0.1 vs 0.2 rad) and settles faster (2 vs 4 s) than BBO',
         summary('phi', ('overshoot', 'settling time')),
         all_of('PSO has the better phi response', better('phi', ('overshoot', 'settling time')))),
    ]


def _moo(res: Results, t: dict) -> list[tuple]:
    runs, out = t['moo_runs'], []

    def per_seed(algorithm, metric):
        return _per_seed(runs, metric, algorithm=algorithm)

    dominated = {a: per_seed(a, 'total_dominated') for a in MOO}
    others = [a for a in MOO if a != 'nsbbo']
    margins = np.min([dominated[a] for a in others], axis=0) - dominated['nsbbo']
    out.append(('coverage (one run)', 'NSBBO\'s front is the least dominated by the others (7 % of its points)',
                f'seed 0: NSBBO {dominated["nsbbo"][0]:.0%} dominated, the least of the others '
                f'{min(dominated[a][0] for a in others):.0%}',
                single_run('NSBBO least dominated (seed 0)', margins[0], margins, 'share')))

    logs = {a: np.log10(per_seed(a, 'normalized_hv')) for a in MOO}
    margins = np.min([logs[a] for a in others], axis=0) - logs['nsbbo']
    out.append(('normalized HV (one run)', 'NSBBO has the smallest normalized hypervolume (0.0016)',
                f'seed 0: NSBBO {10 ** logs["nsbbo"][0]:.3g}, the smallest of the others '
                f'{min(10 ** logs[a][0] for a in others):.3g}',
                single_run('NSBBO smallest normalized HV (seed 0)', margins[0], margins, 'decades')))

    box = float(np.prod(res.conventional().objectives[0]))
    share = {a: per_seed(a, 'hypervolume') / box for a in MOO}
    parts = []
    for a in others:
        parts += [lower(f'NSBBO normalized HV below {a.upper()}\'s', logs['nsbbo'], logs[a], unit='decades'),
                  lower(f'NSBBO less dominated than {a.upper()}', dominated['nsbbo'], dominated[a], unit='share'),
                  lower(f'NSBBO hypervolume above {a.upper()}\'s', -share['nsbbo'], -share[a], unit='share of box')]
    out.append((f'over {res.plan.repeats} seeds', 'NSBBO generally performs better than the other methods',
                'medians: ' + '; '.join(f'{a.upper()} S {10 ** np.median(logs[a]):.2g}, dominated '
                                        f'{np.median(dominated[a]):.0%}, HV {np.median(share[a]):.2%} of the box'
                                        for a in MOO),
                all_of('NSBBO better than each other method on each metric', parts)))

    out.append(('against conventional', 'the multi-objective fronts improve on the conventional PD',
                'median share of the box below the conventional objectives that the front dominates: '
                + ', '.join(f'{a.upper()} {np.median(share[a]):.2%}' for a in MOO),
                all_of('every method\'s front improves on the conventional PD',
                       [above(f'{a.upper()} front dominates part of the box', share[a], 0.0, 'share of box',
                              ' (hypervolume below the conventional point)') for a in MOO])))
    return out


def claims(res: Results, t: dict) -> list[Claim]:
    """Every claim of the paper, decided by the one rule (one Holm family across the report)."""
    gathered = _aggregate(res, t) + _moo(res, t)
    decided = decide_all([e for *_, e in gathered])
    return [Claim(topic, said, ours, e) for (topic, said, ours, _), e in zip(gathered, decided)]


CLAIM_COLUMNS = ['claim', 'verdict', 'rule', 'statistic', 'p_holm', 'margin', 'seeds', 'spread', 'p', 'unit']


def part_counts(e: Evidence) -> str:
    """How the parts of a claim made of several statements were decided."""
    counts = [sum(p.verdict == v for p in e.parts) for v in VERDICTS]
    return f'{counts[0]} of {len(e.parts)} parts hold, {counts[1]} do not, {counts[2]} inconclusive'


def _row(e: Evidence) -> list:
    statistic = part_counts(e) if e.parts else e.statistic
    rule = f'{e.kind}: {e.rule}' + (f' [void: {e.void}]' if e.void else '')
    return [e.claim, e.verdict, rule, statistic, e.p_holm, e.margin, e.seeds, e.spread,
            float('nan') if e.p is None else e.p, e.unit]


def claims_table(decided: list[Claim]) -> Table:
    """One row per claim of the paper: the columns of the rule, then the paper's words and our summary."""
    rows = [_row(c.evidence) + [c.topic, c.paper, c.ours] for c in decided]
    return Table('claims', 'The paper\'s claims under the verdict rule', CLAIM_COLUMNS + ['topic', 'paper', 'ours'],
                 rows, {'p_holm': '.2g', 'p': '.2g', 'margin': '.3g', 'spread': '.2g'})


def parts_table(decided: list[Claim]) -> Table:
    """The parts of the claims made of several statements, each decided by the same rule."""
    rows = [_row(part) + [c.evidence.claim] for c in decided for part in c.evidence.parts]
    return Table('claim_parts', 'Parts of the claims made of several statements', CLAIM_COLUMNS + ['part_of'], rows,
                 {'p_holm': '.2g', 'p': '.2g', 'margin': '.3g', 'spread': '.2g'})
