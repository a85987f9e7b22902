"""The multi-objective tables: coverage and normalized hypervolume as the paper did (one run each),
then over all seeds with median, IQR, exact hypervolume and pairwise rank-sum tests."""
from __future__ import annotations

from itertools import combinations, permutations

import numpy as np
from scipy.stats import mannwhitneyu

from ..metrics import coverage, coverage_matrix, hypervolume, nondominated, normalized_hypervolume
from ..model import CONVENTIONAL_GAINS, GAIN_NAMES, OBJECTIVE_NAMES, STATE_NAMES
from ..optim.selection import knee_point
from . import paper
from .experiments import BASELINE, MOO
from .results import Results
from .table import Table
from .verdict import holm

#: Per-seed metrics compared across algorithms: +1 larger is better, -1 smaller is better, 0 neither.
METRICS = {'normalized_hv': -1, 'hypervolume': +1, 'pareto_points': 0, 'total_dominated': -1}
#: States of the chosen solution's response figure.
KNEE_STATES = ('z', 'phi', 'theta', 'psi')


def reference_point(res: Results) -> np.ndarray:
    """The hypervolume reference: the conventional gains' objective vector."""
    return res.conventional().objectives[0]


def _fronts(res: Results, seed: int) -> dict:
    return {a: res.front(res.plan.moo_runs(a)[seed])[1] for a in MOO}


def baseline_front(res: Results, seed: int) -> np.ndarray:
    """The non-dominated points of all the evaluations of the random-search run with this seed."""
    F = np.asarray(res.runs[res.plan.baseline_runs()[seed]].F_evaluated, dtype=float)
    return F[nondominated(F)]




def _coverage_cells(fronts: dict) -> dict:
    """{(covering, covered): (points of covered dominated, size of covered)}, 'others' for the 'Tot.' row."""
    matrix = coverage_matrix(fronts)
    sizes = [len(F) for F in fronts.values()]
    cells = {(a, b): (int(matrix.counts[i, j]), sizes[j])
             for (i, a), (j, b) in permutations(enumerate(fronts), 2)}
    for j, b in enumerate(fronts):
        cells[('others', b)] = (int(round(matrix.total_pct[j] * sizes[j] / 100.0)), sizes[j])
    return cells


def coverage_table(res: Results) -> Table:
    """The paper's relative coverage matrix for seed 0, long format, with the 'Tot.' rows (covering 'others')."""
    rows = []
    for (covering, covered), (k, n) in _coverage_cells(_fronts(res, 0)).items():
        if covering == 'others':
            m, paper_share = paper.NORMALIZED_HV[covered][1], paper.TOTAL_DOMINATED[covered]
            pk = round(paper_share * m)
        else:
            pk, m = paper.COVERAGE[(covering, covered)]
            paper_share = pk / m
        rows.append([covering, covered, k, n, k / n, pk, m, paper_share])
    return Table('coverage', 'Relative coverage C(covering, covered), one run each (seed 0)',
                 ['covering', 'covered', 'dominated', 'covered_size', 'coverage', 'paper_dominated',
                  'paper_covered_size', 'paper_coverage'], rows, {'coverage': '.2f', 'paper_coverage': '.2f'})


def hypervolume_table(res: Results) -> Table:
    """Normalized hypervolume and front size for seed 0, with the exact hypervolume below the conventional gains."""
    ref = reference_point(res)
    rows = []
    for a, F in _fronts(res, 0).items():
        rows.append([a, float(normalized_hypervolume(F)), len(F), float(hypervolume(F, ref)), *paper.NORMALIZED_HV[a]])
    return Table('hypervolume', 'Normalized hypervolume (smaller is better) and Pareto points, one run each (seed 0)',
                 ['algorithm', 'normalized_hv', 'pareto_points', 'hypervolume', 'paper_normalized_hv',
                  'paper_pareto_points'], rows)


def moo_runs_table(res: Results) -> Table:
    """Every multi-objective run's metrics, seed by seed (the data behind the median/IQR table)."""
    ref = reference_point(res)
    rows = []
    for seed in range(res.plan.repeats):
        fronts = _fronts(res, seed)
        cells = _coverage_cells(fronts)
        for a, F in fronts.items():
            k, n = cells[('others', a)]
            rows.append([a, seed, float(normalized_hypervolume(F)), float(hypervolume(F, ref)), len(F), k / n])
        F = baseline_front(res, seed)
        rows.append([BASELINE, seed, float(normalized_hypervolume(F)), float(hypervolume(F, ref)), len(F),
                     coverage(np.vstack(list(fronts.values())), F)])
    return Table('moo_runs', 'Multi-objective metrics per seed (random search: the front of all its evaluations, '
                 'dominated share against the four algorithms)',
                 ['algorithm', 'seed', *METRICS], rows, {'hypervolume': '.3e'})


def _samples(runs: Table, algorithm: str, metric: str) -> np.ndarray:
    algs, values = runs.column('algorithm'), runs.column(metric)
    return np.array([v for a, v in zip(algs, values) if a == algorithm], dtype=float)


def moo_seeds_table(runs: Table) -> Table:
    """Median, quartiles and IQR of each metric over the seeds."""
    rows = []
    for a in (*MOO, BASELINE):
        for metric in METRICS:
            q1, med, q3 = np.percentile(_samples(runs, a, metric), [25, 50, 75])
            rows.append([a, metric, med, q1, q3, q3 - q1])
    n = len(set(runs.column('seed')))
    return Table('moo_seeds', f'Multi-objective metrics over {n} seeds (median and IQR)',
                 ['algorithm', 'metric', 'median', 'q1', 'q3', 'iqr'], rows)


def coverage_seeds_table(res: Results) -> Table:
    """Each cell of the coverage matrix (and the 'Tot.' row) over the seeds: median and quartiles."""
    shares = {}
    for seed in range(res.plan.repeats):
        for cell, (k, n) in _coverage_cells(_fronts(res, seed)).items():
            shares.setdefault(cell, []).append(k / n)
    rows = [[a, b, *np.percentile(v, [50, 25, 75])] for (a, b), v in shares.items()]
    return Table('coverage_seeds', f'Relative coverage over {res.plan.repeats} seeds',
                 ['covering', 'covered', 'median', 'q1', 'q3'], rows, {c: '.2f' for c in ('median', 'q1', 'q3')})


def ranksum_table(runs: Table) -> Table:
    """Two-sided Mann-Whitney U test between each pair of algorithms (random search included) on each metric,
    Holm-corrected over the table; ``better_holm`` names the better one where p_holm < 0.05."""
    rows = []
    for metric, sense in METRICS.items():
        for a, b in combinations((*MOO, BASELINE), 2):
            x, y = _samples(runs, a, metric), _samples(runs, b, metric)
            test = mannwhitneyu(x, y, alternative='two-sided')
            p = 1.0 if np.isnan(test.pvalue) else float(test.pvalue)
            rows.append([metric, a, b, float(np.median(x)), float(np.median(y)), float(test.statistic), p])
    adjusted = holm([r[-1] for r in rows])
    for r, p_holm in zip(rows, adjusted):
        sense = METRICS[r[0]]
        gap = sense * (r[3] - r[4])
        r += [float(p_holm), '–' if sense == 0 else 'none' if p_holm >= 0.05 or gap == 0 else r[1] if gap > 0 else r[2]]
    return Table('moo_ranksum', 'Rank-sum (Mann-Whitney U, two-sided) tests between algorithms, Holm over the table',
                 ['metric', 'a', 'b', 'median_a', 'median_b', 'U', 'p_value', 'p_holm', 'better_holm'], rows,
                 {'U': '.1f', 'p_value': '.3g', 'p_holm': '.3g'})


def fronts_table(res: Results) -> Table:
    """Seed-0 fronts of every algorithm and of random search (gains and objectives), the data behind the front plots."""
    rows = []
    for a in MOO:
        X, F = res.front(res.plan.moo_runs(a)[0])
        rows += [[a, *x, *f] for x, f in zip(X, F)]
    result = res.runs[res.plan.baseline_runs()[0]]
    X, F = np.asarray(result.X_evaluated, dtype=float), np.asarray(result.F_evaluated, dtype=float)
    keep = nondominated(F)
    rows += [[BASELINE, *x, *f] for x, f in zip(X[keep], F[keep])]
    return Table('fronts', 'Pareto fronts, seed 0 (random search: the front of all its evaluations)',
                 ['algorithm', *GAIN_NAMES, *OBJECTIVE_NAMES], rows)


def knee_table(res: Results) -> Table:
    """The chosen solution, the knee point of the seed-0 NSBBO front, beside the conventional gains."""
    X, F = res.front(res.plan.moo_runs('nsbbo')[0])
    k = knee_point(F)
    ref = reference_point(res)
    weights = np.array(res.scenario.weights)
    rows = [[n, float(X[k, j]), float(CONVENTIONAL_GAINS[j])] for j, n in enumerate(GAIN_NAMES)]
    rows += [[f'F_{n}', float(F[k, j]), float(ref[j])] for j, n in enumerate(OBJECTIVE_NAMES)]
    rows.append(['cost', float(F[k] @ weights), float(ref @ weights)])
    return Table('knee', 'Chosen solution: knee point of the NSBBO front (seed 0)',
                 ['quantity', 'knee', 'conventional'], rows)


def knee_response_table(res: Results, knee: Table) -> Table:
    """z, phi, theta, psi of the knee-point controller and of the conventional one."""
    gains = np.array([[knee.row(quantity=n)[c] for n in GAIN_NAMES] for c in ('knee', 'conventional')])
    traces = res.simulate(gains).traces
    columns, data = ['time_s'], []
    for i, name in enumerate(('knee', 'conventional')):
        for state in KNEE_STATES:
            columns.append(f'{name}_{state}')
            data.append(traces.states[i, :, STATE_NAMES.index(state)])
    rows = [[float(t), *(float(d[j]) for d in data)] for j, t in enumerate(traces.time)]
    return Table('knee_response', 'Response of the knee-point and the conventional controllers', columns, rows)
