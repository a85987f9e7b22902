"""One-line explanations of the differences between our numbers and the paper's, computed from the tables.

Each function returns the lines for one table; every line names the numbers it rests on.
"""
from __future__ import annotations

import numpy as np

from ..model import GAIN_LOWER, GAIN_NAMES, GAIN_UPPER
from . import paper
from .experiments import BASELINE, MOO
from .verdict import OVERSHOOT_RESOLUTION, TIME_RESOLUTION

#: Relative differences below this are agreement.
AGREE = 0.02
#: The paper's gains "score differently" in our model beyond this relative gap.
MODEL_GAP = 0.10
#: A gain "sits on a bound" within this share of its range.
AT_BOUND = 0.02


def _pct(x: float) -> str:
    return f'{x:+.1%}'


def _models_differ(final) -> bool:
    return any(abs(final.row(controller=a)['paper_gains_in_our_model'] / final.row(controller=a)['paper'] - 1)
               > MODEL_GAP for a in ('bbo', 'pso'))


def _level(final) -> str:
    """Short reason for an offset of our cost levels from the paper's (detailed under Best cost)."""
    return 'the model gap, see Best cost' if _models_differ(final) else 'the search, see Best cost'


def on_bound(gains) -> list[str]:
    """Names of the gains within AT_BOUND of their range's ends."""
    span = GAIN_UPPER - GAIN_LOWER
    return [n for n, x, lo, s in zip(GAIN_NAMES, np.asarray(gains), GAIN_LOWER, span)
            if min(x - lo, lo + s - x) <= AT_BOUND * s]


def _order(costs: dict) -> str:
    return ' < '.join(k for k in sorted(costs, key=costs.get))


def final_cost(final, matched: float) -> list[str]:
    conv = final.row(controller='conventional')
    d = conv['mean'] / conv['paper'] - 1
    lines = [f'Conventional PD {conv["mean"]:.4f} vs {conv["paper"]:.4f} ({_pct(d)}): the cost is an integral divided '
             f'by T, and T = {matched:.2f} s is where the conventional cost equals {conv["paper"]} (cost against T); '
             'the match is what fixes T, not evidence that the plants agree.']
    for a in ('bbo', 'pso'):
        row = final.row(controller=a)
        d = row['mean'] / row['paper'] - 1
        s = row['paper_gains_in_our_model']
        if abs(d) <= AGREE:
            why = 'agrees.'
        elif abs(s / row['paper'] - 1) > MODEL_GAP:
            why = (f'our model scores the paper\'s own mean {a.upper()} gains at {s:.4f}, not {row["paper"]:.4f} '
                   f'({"worse" if s > conv["mean"] else "better"} than the conventional {conv["mean"]:.4f}): the paper\'s '
                   'tuned costs are not reproducible from its own gains here, so neither its tuned levels nor its '
                   'orderings are comparable with ours.')
        else:
            why = f'the paper\'s gains score {s:.4f} in our model too, so the gap is the search.'
        lines.append(f'{a.upper()} {row["mean"]:.4f} vs {row["paper"]:.4f} ({_pct(d)}): {why}')
    theirs = {'conventional': conv['paper'], 'PSO': final.row(controller='pso')['paper'],
              'BBO': final.row(controller='bbo')['paper']}
    scored = {'conventional': conv['mean'], 'PSO': final.row(controller='pso')['paper_gains_in_our_model'],
              'BBO': final.row(controller='bbo')['paper_gains_in_our_model']}
    if _order(theirs) != _order(scored):
        lines.append(f'Ordering: the paper reports {_order(theirs)}; its own gains in our model give {_order(scored)}.')
    rs = final.row(controller=BASELINE)
    tuned = [final.row(controller=a)['paper'] for a in ('pso', 'bbo')]
    side = 'below' if rs['mean'] < min(tuned) else 'above' if rs['mean'] > max(tuned) else 'between'
    lines.append(f'Random search with the same budget reaches {rs["mean"]:.4f} ± {rs["std"]:.2g}, '
                 f'{1 - rs["mean"] / conv["mean"]:.0%} below the conventional PD and {side} the paper\'s tuned costs '
                 f'({tuned[0]}, {tuned[1]}): beating the conventional gains says little about an algorithm.')
    return lines


def duration(table, matched: float) -> list[str]:
    """The raw integral saturates, so the cost is 1/T of it and any target cost picks its own T."""
    T = np.array(table.column('duration_s'))
    integral = np.array(table.column('conventional_integral'))
    late = T >= 8.0
    return [f'The conventional gains\' raw integral is {integral[late].min():.3f}-{integral[late].max():.3f} for every '
            f'T of 8 s or more (the errors have died out), so the cost is about {integral[late].mean():.2f} / T: '
            + ', '.join(f'{t:g} s: {integral[T == t][0] / t:.3f}' for t in (8.0, 10.0, 12.0) if t in T) + '.',
            f'The paper gives no T; its conventional cost {paper.CONVENTIONAL_COST} is met at T = {matched:.2f} s, '
            'which is why we run 10 s episodes. The match is a consequence of that choice.']


def gains(table, final) -> list[str]:
    span = GAIN_UPPER - GAIN_LOWER
    lines = []
    for a in ('pso', 'bbo'):
        ours, theirs = np.array(table.column(f'{a}_mean')), np.array(table.column(f'paper_{a}'))
        far = [f'{n} {o:.2f} vs {p:.2f}' for n, o, p, s in zip(GAIN_NAMES, ours, theirs, span) if abs(o - p) > 0.2 * s]
        lines.append(f'{a.upper()}: on a bound ours {", ".join(on_bound(ours)) or "none"}, the paper\'s '
                     f'{", ".join(on_bound(theirs)) or "none"}; gaps over 20 % of the range: {"; ".join(far) or "none"}'
                     + (f' — {_level(final)}.' if far else '.'))
    return lines


def response(table) -> list[str]:
    checked, off = 0, []
    for row in table.rows:
        r = dict(zip(table.columns, row))
        unit = 'm' if r['state'] == 'z' else 'rad'
        for key, tol, u in (('overshoot', OVERSHOOT_RESOLUTION, unit), ('rise_time_s', TIME_RESOLUTION, 's'),
                            ('settling_time_s', TIME_RESOLUTION, 's')):
            quoted = r[f'paper_{key}']
            if quoted != quoted:  # NaN: the paper gives none
                continue
            checked += 1
            if not abs(r[key] - quoted) <= tol:
                off.append(f'{r["state"]} {r["controller"].upper()} {key.replace("_s", "")} {r[key]:.2f} vs {quoted} {u}')
    return [f'{checked - len(off)} of {checked} values the paper reads off its figures agree within its resolution '
            f'({OVERSHOOT_RESOLUTION} m or rad, {TIME_RESOLUTION} s)'
            + (f'; off: {"; ".join(off)} — the responses follow the tuned gains, which differ (gain table).'
               if off else '.')]


def runtime(table, comparable: bool, why: str) -> list[str]:
    seq, par = table.row(mode='sequential'), table.row(mode='parallel')
    ratio = table.row(mode='ratio sequential/parallel')
    lines = [f'{"Comparable" if comparable else "Not comparable"}: {why}.',
             f'Absolute seconds are never comparable: a compiled, batched RK4 model ({seq["median_run_seconds"]:.2g} s '
             f'per run) against the paper\'s Simulink simulation of one individual at a time '
             f'({seq["paper_seconds"]:.0f} s).']
    if comparable:
        lines.append(f'Speed-up {ratio["total_seconds"]:.2f}x on {par["threads"]:.0f} threads '
                     f'({ratio["total_seconds"] / par["threads"]:.0%} efficiency) vs {ratio["paper_seconds"]:.2f}x on '
                     f'4 physical cores ({ratio["paper_seconds"] / 4:.0%}): numba splits each generation\'s batch of '
                     'episodes over the threads; the optimiser\'s own work between batches stays sequential.')
    else:
        lines.append(f'Measured all the same: {ratio["total_seconds"]:.2f}x on {par["threads"]:.0f} threads over '
                     f'{seq["runs"]:.0f} paired runs.')
    return lines


def repeatability(table, final_gains: dict, final) -> list[str]:
    """``final_gains``: {algorithm: best gains [R, 8] of the repeat runs}."""
    lines = []
    for a in ('bbo', 'pso'):
        r = table.row(algorithm=a)
        d = r['avg'] / r['paper_avg'] - 1
        bounds = [len(on_bound(g)) for g in final_gains[a]]
        lines.append(f'{a.upper()} average {r["avg"]:.4f} vs {r["paper_avg"]:.4f} ({_pct(d)}'
                     + ('' if abs(d) <= AGREE else f', {_level(final)}') + '); '
                     f'std {r["std"]:.2g} vs {r["paper_std"]:.2g} ({r["std"] / r["paper_std"]:.2g}x): our runs end '
                     f'with {min(bounds)}-{max(bounds)} of 8 gains on a bound, spread {r["max"] - r["min"]:.2g} '
                     f'(paper {r["paper_max"] - r["paper_min"]:.2g})'
                     + (' — the optimum sits on the box\'s edge and every run finds it.' if min(bounds) >= 4
                        and r['std'] < r['paper_std'] else '.'))
    return lines


def sensitivity(table, columns: dict, settings: int, final) -> list[str]:
    """Level offset, and the spread across the settings (the first ``settings`` columns name a row), per column;
    the random-search row is context, not a setting."""
    lines = []
    settings_rows = [r for r in table.rows if r[0] != BASELINE]
    for label, (ours_col, paper_col) in columns.items():
        i, j = table.columns.index(ours_col), table.columns.index(paper_col)
        ours = np.array([r[i] for r in settings_rows], dtype=float)
        theirs = np.array([r[j] for r in settings_rows], dtype=float)
        offset = float(np.mean(ours / theirs - 1))

        def name(values):
            return '/'.join(f'{v:g}' if isinstance(v, float) else str(v) for v in settings_rows[int(values)][:settings])

        lines.append(f'{label}: ours {_pct(offset)} on average'
                     + ('' if abs(offset) <= AGREE else f' ({_level(final)})')
                     + f'; across the settings ours span {np.ptp(ours) / ours.mean():.1%} (best {name(np.argmin(ours))},'
                     f' worst {name(np.argmax(ours))}), the paper\'s {np.ptp(theirs) / theirs.mean():.1%} '
                     f'(best {name(np.argmin(theirs))}, worst {name(np.argmax(theirs))}).')
    return lines


def coverage(cov, seeds) -> list[str]:
    sizes = {a: cov.row(covering='others', covered=a)['covered_size'] for a in MOO}
    one = {a: cov.row(covering='others', covered=a)['coverage'] for a in MOO}
    med = {a: seeds.row(covering='others', covered=a)['median'] for a in MOO}
    order = ' < '.join(a.upper() for a in sorted(one, key=one.get))
    order_med = ' < '.join(a.upper() for a in sorted(med, key=med.get))
    paper_order = ' < '.join(a.upper() for a in sorted(MOO, key=paper.TOTAL_DOMINATED.get))
    return [f'Front sizes {", ".join(f"{a.upper()} {n}" for a, n in sizes.items())} vs the paper\'s '
            f'{", ".join(f"{a.upper()} {paper.NORMALIZED_HV[a][1]}" for a in MOO)}.',
            f'Least dominated first: ours {order} (seed 0), {order_med} (median over the seeds); the paper\'s '
            f'{paper_order}'
            + (' — ours is stable across seeds, so the difference is not one unlucky run: our implementations of the '
               'four algorithms rank differently from the paper\'s (unpublished) MATLAB ones.'
               if order == order_med else ' — a single run does not settle the ranking.')]


def hypervolume(hv, seeds, final) -> list[str]:
    """The normalized hypervolume's scale, and whether it ranks like the exact hypervolume."""
    geo = [hv.row(algorithm=a)['normalized_hv'] ** 0.25 for a in MOO]
    geo_paper = [hv.row(algorithm=a)['paper_normalized_hv'] ** 0.25 for a in MOO]
    per_objective = final.row(controller='pso')['paper'] / 4
    lines = [f'The paper\'s S implies a typical objective (S^(1/4)) of {min(geo_paper):.3f}-{max(geo_paper):.3f}, '
             f'ours {min(geo):.3f}-{max(geo):.3f}, while its aggregate costs imply about {per_objective:.3f} per '
             'objective' + (': its multi-objective runs used another objective scale, so compare rankings, not values.'
                            if min(geo_paper) > 2 * per_objective else '.')]
    med = {m: {a: seeds.row(algorithm=a, metric=m)['median'] for a in MOO} for m in ('normalized_hv', 'hypervolume')}
    by_s = min(med['normalized_hv'], key=med['normalized_hv'].get)
    by_hv = max(med['hypervolume'], key=med['hypervolume'].get)
    lines.append(f'Median over the seeds, S ranks {by_s.upper()} best and the exact hypervolume {by_hv.upper()}'
                 + (': S, a mean of products, rewards points that drive one objective towards zero, not dominance.'
                    if by_s != by_hv else ': both metrics agree.'))
    return lines


def paper_gains(table, arguments: list) -> list[str]:
    """Where the paper's Table III and its figures cannot both hold under Luukkonen's law, from the poles
    and the simulated responses of its own gains; ``arguments`` are :func:`paper_gains.bound_argument` results."""
    lines = []
    for row in table.rows:
        r = dict(zip(table.columns, row))
        if not r['gains'].startswith('paper_'):
            continue
        who, axis = r['gains'][6:].upper(), r['axis']
        unit = 'm' if axis == 'z' else 'rad'
        poles = (f'{r["slow_pole"]:.3g} ± {r["pole_imag"]:.2g}j' if r['pole_imag'] > 1e-9
                 else f'{r["slow_pole"]:.3g} and {r["fast_pole"]:.3g}')
        off = []
        for key, tol, u in (('overshoot', OVERSHOOT_RESOLUTION, unit), ('rise_time_s', TIME_RESOLUTION, 's'),
                            ('settling_time_s', TIME_RESOLUTION, 's')):
            quoted, simulated = r[f'paper_{key}'], r[key]
            if quoted != quoted:
                continue
            if not abs(simulated - quoted) <= tol:   # NaN (never settles) counts as a disagreement
                shown = 'never within the episode' if simulated != simulated else f'{simulated:.2f} {u}'
                off.append(f'{key.replace("_s", "").replace("_", " ")} {shown} (linear: '
                           f'{_linear(r, key, u)}) vs the figure\'s {quoted} {u}')
        if off:
            lines.append(f'{who} {axis}: kp {r["kp"]:.3g}, kd {r["kd"]:.3g} put the poles at {poles} 1/s '
                         f'(damping {r["damping"]:.2f}, time constant {r["time_constant_s"]:.2g} s); simulated: '
                         + '; '.join(off) + '.')
    for a in arguments:
        lines.append(f'Even allowing for Table III being a mean over {a["trials"]} trials: {a["who"]}\'s mean '
                     f'kd_{a["axis"]} = {a["kd"]:g} is the upper bound, so every trial had it; then some trial had '
                     f'kp_{a["axis"]} <= {a["kp"]:g}, whose slow pole is at {a["slow_pole"]:.3g} 1/s or slower, and with '
                     f'kd = {a["kd"]:g} every admissible kp is overdamped, so no trial\'s error changes sign: that trial '
                     f'alone keeps the {a["trials"]}-trial mean {a["axis"]} error at {a["at"]:g} s above '
                     f'{a["mean_error_at_least"]:.3f} rad (linearised), against a 2 % band of {a["band"]:.3f} rad.')
    if lines:
        lines.append('So under Luukkonen\'s law the paper\'s gain table and its response figures cannot both be right: '
                     'the figures were not produced by these gains with this law (another law, gain scaling or '
                     'model, or other gains). The paper\'s tuned costs and responses are therefore not a target '
                     'this model can reproduce; we compare our runs with the paper\'s claims, not with its levels.')
    return lines


def _linear(r: dict, key: str, unit: str) -> str:
    value = r[f'linear_{key}']
    return 'never' if value != value else f'{value:.2f} {unit if key == "overshoot" else "s"}'


def baselines(table) -> list[str]:
    row = table.row(experiment='repeatability')
    return [f'Random search at the budget of the paper\'s runs ({row["budget"]:,} episodes) reaches '
            f'{row["median"]:.4f} (median of {row["seeds"]:.0f} seeds); tuned: {row["tuned"]}.']
