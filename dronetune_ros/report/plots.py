"""The report's figures, drawn from its tables (matplotlib, Agg backend), one PNG each."""
from __future__ import annotations

from itertools import combinations
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..metrics import nondominated  # noqa: E402
from ..model import OBJECTIVE_NAMES  # noqa: E402
from .experiments import BASELINE, MOO  # noqa: E402
from .table import Table  # noqa: E402

STYLE = {'bbo': ('BBO', 'tab:blue'), 'pso': ('PSO', 'tab:orange'), 'conventional': ('conventional PD', 'dimgray'),
         'knee': ('NSBBO knee point', 'tab:green'), 'vebbo': ('VEBBO', 'tab:purple'), 'nsbbo': ('NSBBO', 'tab:green'),
         'vepso': ('VEPSO', 'tab:red'), 'nspso': ('NSPSO', 'tab:brown'), 'random_search': ('random search', 'tab:gray')}
UNITS = {'z': 'z (m)', 'phi': r'$\phi$ (rad)', 'theta': r'$\theta$ (rad)', 'psi': r'$\psi$ (rad)'}
OBJECTIVE_LABELS = {n: rf'$F_{{\{n}}}$ (rad)' if n != 'z' else r'$F_z$ (m)' for n in OBJECTIVE_NAMES}

plt.rcParams.update({'font.size': 11, 'axes.titlesize': 12, 'legend.fontsize': 10, 'figure.dpi': 110,
                     'axes.grid': True, 'grid.alpha': 0.3})


def _save(fig, directory: Path, name: str) -> Path:
    path = Path(directory) / f'{name}.png'
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _band(ax, x, table: Table, prefix: str, key: str) -> None:
    label, color = STYLE[key]
    mean, std = np.array(table.column(f'{prefix}_mean')), np.array(table.column(f'{prefix}_std'))
    ax.plot(x, mean, color=color, label=f'{label} mean')
    ax.fill_between(x, mean - std, mean + std, color=color, alpha=0.25, label=f'{label} ± 1 std')


def convergence(directory: Path, curve: Table, final: Table, trials: int) -> Path:
    """Best cost against iteration, mean ± std over the trials (random search at the same budget too),
    with the paper's final values."""
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    generation = np.array(curve.column('generation'))
    for name in ('bbo', 'pso', 'random_search'):
        _band(ax, generation, curve, name, name)
        if name == 'random_search':
            continue
        ax.axhline(final.row(controller=name)['paper'], color=STYLE[name][1], ls=':', lw=1.5,
                   label=f'paper final {STYLE[name][0]} ({final.row(controller=name)["paper"]:.4f})')
    conv = final.row(controller='conventional')
    ax.axhline(conv['mean'], color='dimgray', ls='--', lw=1.2, label=f'conventional PD, ours ({conv["mean"]:.4f})')
    ax.axhline(conv['paper'], color='black', ls=':', lw=1.2, label=f'conventional PD, paper ({conv["paper"]:.4f})')
    ax.set(xlabel='iteration (0 = initial population)', ylabel='best cost: sum of mean |errors| (rad, m)',
           title=f'Best cost, mean ± std over {trials} trials')
    ax.legend(loc='center right', ncol=2, fontsize=9)
    return _save(fig, directory, 'convergence')


def trajectory(directory: Path, table: Table, state: str, trials: int) -> Path:
    """One state's trajectory, mean ± std over the trials of BBO and PSO, with the conventional PD."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    time = np.array(table.column('time_s'))
    for name in ('bbo', 'pso'):
        _band(ax, time, table, f'{name}_{state}', name)
    ax.plot(time, table.column(f'conventional_{state}_mean'), color='dimgray', ls='--', label='conventional PD')
    ax.axhline(0.0, color='black', lw=0.8, label='reference')
    ax.set(xlabel='time (s)', ylabel=UNITS[state], title=f'{UNITS[state].split(" ")[0]}: mean ± std over {trials} trials')
    ax.legend(loc='lower right')
    return _save(fig, directory, f'trajectory_{state}')


def thrust(directory: Path, table: Table, trials: int) -> Path:
    """log10 of the mean total thrust of the trials' best controllers."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    time = np.array(table.column('time_s'))
    for name in ('bbo', 'pso', 'conventional'):
        label, color = STYLE[name]
        ax.plot(time, table.column(f'{name}_log10_thrust'), color=color, ls='--' if name == 'conventional' else '-',
                label=label if name == 'conventional' else f'{label}, mean of {trials} trials')
    ax.set(xlabel='time (s)', ylabel=r'$\log_{10}$ of mean total thrust T (T in N)', title='Total thrust')
    ax.legend(loc='upper right')
    return _save(fig, directory, 'thrust')


def _improving(fronts: Table, knee: Table) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(algorithm [M], objectives relative to the conventional ones [M, 4], conventional [4]) of the front points
    that beat the conventional gains in all four objectives."""
    conventional = np.array([knee.row(quantity=f'F_{n}')['conventional'] for n in OBJECTIVE_NAMES])
    F = np.array([fronts.column(n) for n in OBJECTIVE_NAMES], dtype=float).T
    keep = np.all(F < conventional, axis=1)
    return np.array(fronts.column('algorithm'))[keep], F[keep] / conventional, conventional


def front_parallel(directory: Path, fronts: Table, knee: Table) -> Path:
    """Parallel coordinates of the seed-0 front points that beat the conventional gains in every objective,
    one panel per algorithm, each objective relative to the conventional gains' (1 = no better)."""
    algorithms, R, _ = _improving(fronts, knee)
    names = list(dict.fromkeys(fronts.column('algorithm')))
    fig, axes = plt.subplots(1, len(names), figsize=(3.3 * len(names), 4.6), sharey=True)
    x = np.arange(len(OBJECTIVE_NAMES))
    knee_r = np.array([knee.row(quantity=f'F_{n}')['knee'] / knee.row(quantity=f'F_{n}')['conventional']
                       for n in OBJECTIVE_NAMES])
    total = {n: int(np.sum(np.array(fronts.column('algorithm')) == n)) for n in names}
    for ax, name in zip(np.atleast_1d(axes), names):
        label, color = STYLE[name]
        rows = R[algorithms == name]
        for r in rows:
            ax.plot(x, r, color=color, alpha=0.45, lw=1.0)
        if name == 'nsbbo':
            ax.plot(x, knee_r, color='black', lw=2.2, marker='*', ms=11, mfc='gold', label='knee point')
            ax.legend(loc='lower right', fontsize=9)
        if not len(rows):
            ax.text(0.5, 0.5, 'no point beats the\nconventional PD in all four', transform=ax.transAxes,
                    ha='center', va='center', color='dimgray')
        ax.axhline(1.0, color='dimgray', ls='--', lw=1.0)
        ax.set_xticks(x, [OBJECTIVE_LABELS[n].split(' ')[0] for n in OBJECTIVE_NAMES])
        ax.set(title=f'{label}: {len(rows)} of {total[name]} points', ylim=(0, 1.05))
    np.atleast_1d(axes)[0].set_ylabel('objective / conventional PD\'s (lower is better)')
    fig.suptitle('Front points (seed 0) better than the conventional PD in all four objectives')
    return _save(fig, directory, 'front_parallel')


def _conflict_pair(R: np.ndarray) -> tuple[int, int]:
    """The two objectives that conflict most over the points (most negative Spearman correlation)."""
    from scipy.stats import spearmanr

    best, pair = np.inf, (0, 1)
    for i, j in combinations(range(R.shape[1]), 2):
        rho = spearmanr(R[:, i], R[:, j]).statistic if len(R) > 2 else 0.0
        if np.isfinite(rho) and rho < best:
            best, pair = rho, (i, j)
    return pair


def front_projection(directory: Path, fronts: Table, knee: Table) -> Path:
    """The improving points projected on the two most conflicting objectives; each algorithm's 2-D
    non-dominated points joined as a staircase."""
    algorithms, R, conventional = _improving(fronts, knee)
    i, j = _conflict_pair(R) if len(R) else (0, 3)
    fig, ax = plt.subplots(figsize=(9.5, 5.5))
    for name in dict.fromkeys(fronts.column('algorithm')):
        label, color = STYLE[name]
        P = R[algorithms == name][:, [i, j]] * conventional[[i, j]]
        if not len(P):
            continue
        ax.scatter(P[:, 0], P[:, 1], s=12, color=color, alpha=0.35)
        front = P[nondominated(P)]
        front = front[np.argsort(front[:, 0])]
        ax.step(front[:, 0], front[:, 1], where='post', color=color, lw=1.8, label=f'{label} ({len(front)} in 2-D)')
    ax.scatter(*conventional[[i, j]], marker='X', s=150, color='black', label='conventional PD', zorder=5)
    ax.scatter(knee.row(quantity=f'F_{OBJECTIVE_NAMES[i]}')['knee'], knee.row(quantity=f'F_{OBJECTIVE_NAMES[j]}')['knee'],
               marker='*', s=200, color='gold', edgecolor='black', label='NSBBO knee point', zorder=5)
    ax.set(xlabel=OBJECTIVE_LABELS[OBJECTIVE_NAMES[i]], ylabel=OBJECTIVE_LABELS[OBJECTIVE_NAMES[j]],
           title='Improving front points (seed 0) on the two most conflicting objectives',
           xlim=(0, 1.05 * conventional[i]), ylim=(0, 1.05 * conventional[j]))
    ax.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize=9)
    return _save(fig, directory, 'front_projection')


def paper_gains_response(directory: Path, table: Table) -> Path:
    """z, theta, phi, psi under the paper's Table III gains beside ours and the conventional ones."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharex=True)
    time = np.array(table.column('time_s'))
    styles = {'paper_pso': ('paper\'s PSO gains', 'tab:orange', '-'), 'paper_bbo': ('paper\'s BBO gains', 'tab:blue', '-'),
              'ours_pso': ('our PSO gains', 'tab:orange', ':'), 'ours_bbo': ('our BBO gains', 'tab:blue', ':'),
              'conventional': ('conventional PD', 'dimgray', '--')}
    for ax, state in zip(axes.flat, ('z', 'theta', 'phi', 'psi')):
        for name, (label, color, ls) in styles.items():
            ax.plot(time, table.column(f'{name}_{state}'), color=color, ls=ls, lw=1.6, label=label)
        ax.axhline(0.0, color='black', lw=0.8)
        ax.set(ylabel=UNITS[state])
    for ax in axes[1]:
        ax.set_xlabel('time (s)')
    axes.flat[0].legend(loc='lower right', fontsize=9)
    fig.suptitle('The paper\'s own Table III gains in our model, beside our tuned gains (means over the trials)')
    return _save(fig, directory, 'paper_gains_response')


def cost_vs_duration(directory: Path, table: Table, matched: float, target: float) -> Path:
    """Cost (time-averaged) and raw integral against the episode length, with the paper's conventional cost."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.6))
    T = np.array(table.column('duration_s'))
    styles = {'conventional': ('conventional PD', 'dimgray'), 'paper_pso': ('paper\'s PSO gains', 'tab:orange'),
              'paper_bbo': ('paper\'s BBO gains', 'tab:blue')}
    for name, (label, color) in styles.items():
        left.plot(T, table.column(f'{name}_cost'), color=color, label=label)
        right.plot(T, table.column(f'{name}_integral'), color=color, label=label)
    left.axhline(target, color='black', ls=':', label=f'paper\'s conventional cost {target}')
    if np.isfinite(matched):
        left.axvline(matched, color='black', lw=0.8, ls='--', label=f'T = {matched:.2f} s matches it')
    left.set(xlabel='episode length T (s)', ylabel='cost = integral / T', title='Cost against T', ylim=(0, None))
    right.set(xlabel='episode length T (s)', ylabel=r'$\sum_i \int_0^T |X_i - X_{i,d}|\,dt$ (rad s, m s)',
              title='Raw integral against T')
    left.legend(fontsize=9)
    right.legend(fontsize=9, loc='lower right')
    return _save(fig, directory, 'cost_vs_duration')


def knee_response(directory: Path, table: Table) -> Path:
    """z, phi, theta, psi of the chosen (knee-point) controller beside the conventional one."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    time = np.array(table.column('time_s'))
    for ax, state in zip(axes.flat, ('z', 'phi', 'theta', 'psi')):
        for name in ('knee', 'conventional'):
            label, color = STYLE[name]
            ax.plot(time, table.column(f'{name}_{state}'), color=color, ls='--' if name == 'conventional' else '-',
                    label=label)
        ax.axhline(0.0, color='black', lw=0.8)
        ax.set(ylabel=UNITS[state])
    for ax in axes[1]:
        ax.set_xlabel('time (s)')
    axes.flat[0].legend(loc='lower right')
    fig.suptitle('Response of the chosen solution (NSBBO knee point) and of the conventional PD')
    return _save(fig, directory, 'knee_response')


def moo_seeds(directory: Path, runs: Table) -> Path:
    """Box plots over the seeds of the normalized and the exact hypervolume of each algorithm."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    algorithms = np.array(runs.column('algorithm'))
    specs = (('normalized_hv', 'normalized hypervolume S\n(smaller is better)', r'S (rad$^3\cdot$m)', 'log'),
             ('hypervolume', 'exact hypervolume below the conventional PD\n(larger is better)',
              r'hypervolume (rad$^3\cdot$m)', 'linear'))
    for ax, (metric, title, label, scale) in zip(axes, specs):
        values = np.array(runs.column(metric), dtype=float)
        names = (*MOO, BASELINE)
        ax.boxplot([values[algorithms == a] for a in names], tick_labels=[STYLE[a][0] for a in names])
        ax.set(xlabel='algorithm', ylabel=label, title=title, yscale=scale)
    n = len(set(runs.column('seed')))
    fig.suptitle(f'Multi-objective metrics over {n} seeds')
    return _save(fig, directory, 'moo_seeds')
