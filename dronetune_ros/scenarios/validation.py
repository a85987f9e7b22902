"""Monte-Carlo validation of gain sets over a (held-out) scenario set: figures, a table, box plots."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..controllers import family
from ..model import OBJECTIVE_NAMES
from ..model.objectives import MAX_ERROR
from ..stability import gain_set_margins, loop_conditions
from .evaluate import SetEvaluation
from .failures import failures, plain
from .spec import ScenarioSet


#: Failed scenarios the table lists per gain set.
FAILURES_SHOWN = 10


def validate(gain_sets, scenario_set: ScenarioSet, objective: str = 'iae', evaluation=None) -> tuple:
    """Every gain set (``tuning.files.GainSet``) in every scenario: (one summary per gain set, the SetResults).

    ``evaluation`` runs the episodes (anything with ``SetEvaluation.run``'s signature and every metric:
    the ROS evaluator with ``objectives='all'`` plugs in here); default: in process.

    A summary is ``{"gains": label, "episodes", "success_rate", "diverged", "objective", "cost":
    {mean, p50, p95, worst}, "objectives": {kind: {axis: {...}}}, "saturation": {...}, "margins":
    {axis: {...}}, "failures": [...]}``, a failure per scenario failed (``failures.failures``); on a mission set
    also ``"missions": {kind: {...}}`` (:func:`per_mission`).
    """
    # the limit a diverged drone crossed is found by flying it again on the model: right only if the
    # episodes flew the model (in process, or a ROS evaluator over a model simulator)
    retrace = evaluation is None or getattr(evaluation, 'plant', None) == 'model'
    stack = family(scenario_set.base.controller)   # a flight stack's gain sets (controllers.stack.GainSet)
    if stack is not None:
        evaluation = stack.tuning.TUNING.evaluation(scenario_set) if evaluation is None else evaluation
    else:
        evaluation = SetEvaluation(scenario_set) if evaluation is None else evaluation
    conditions = loop_conditions(scenario_set)
    summaries, results = [], []
    for g in gain_sets:
        result = evaluation.run(g.gains, g.ki, g.integral_limit, g.integral_gate)
        try:
            margins = (stack.margins.loop_margins(g.gains, scenario_set, conditions) if stack is not None else
                       gain_set_margins(g.gains, g.ki, scenario_set, conditions))
        except ValueError as err:
            raise ValueError(f'{g.label}: {err}') from None
        summary = {'gains': g.label, **result.summary(0, objective), 'margins': margins,
                   'failures': failures(result, 0, g, retrace)}
        if scenario_set.missions:
            summary['missions'] = per_mission(result, scenario_set)
        summaries.append(plain(summary))
        results.append(result)
    return summaries, results


def position_rms(result, c: int = 0) -> np.ndarray:
    """Per mission of candidate ``c``: the RMS of the 3-D position error (m), sqrt(ISE along + cross + z) (a
    diverged mission's is its penalty's)."""
    ise = result.objectives('ise')[c]
    return np.sqrt(ise[:, 0] + ise[:, 1] + ise[:, 3])


def per_mission(result, scenario_set: ScenarioSet, c: int = 0) -> dict:
    """Per mission kind of a mission set: episodes, success rate, diverged, position RMS error (mean, p95), and the
    worst along-track, cross-track, yaw and altitude error (m, rad)."""
    rms = position_rms(result, c)
    kinds = np.array([scenario_set.spec(j).profile for j in range(len(scenario_set))])
    out = {}
    for kind in dict.fromkeys(kinds.tolist()):
        here = kinds == kind
        worst = result.metrics[c, here, MAX_ERROR].max(axis=0)
        out[kind] = {'episodes': int(here.sum()), 'success_rate': float(result.success[c, here].mean()),
                     'diverged': int(result.diverged[c, here].sum()), 'position_rms_mean': float(rms[here].mean()),
                     'position_rms_p95': float(np.percentile(rms[here], 95)),
                     'worst_error': dict(zip(scenario_set.axes, map(float, worst)))}
    return out


def table(summaries: list, scenario_set: ScenarioSet) -> str:
    """A Markdown table of the summaries: success, cost statistics, saturation, phase margins."""
    kind, delay = summaries[0]['objective'], summaries[0]['margins']['conditions']['delay_steps']
    columns = _margin_columns(scenario_set)
    lines = [f'{summaries[0]["episodes"]} episodes of {scenario_set.name} per gain set; cost = weighted '
             f'{kind} ({" + ".join(scenario_set.axes)}); phase margin (deg) per {"loop" if len(columns) > 4 else "axis"} at a '
             f'delay of {delay} step{"" if delay == 1 else "s"}.', '',
             '| gains | success | diverged | cost mean | p50 | p95 | worst | saturation | '
             + ' | '.join(label for label, _ in columns) + ' |', '|---' * (8 + len(columns)) + '|']
    for s in summaries:
        c = s['cost']
        pm = ['-' if m is None else f'{m:.1f}' for m in (where(s['margins'])['phase_margin_deg'] for _, where in columns)]
        lines.append(f'| {s["gains"]} | {100 * s["success_rate"]:.1f} % | {s["diverged"]} | {c["mean"]:.4g} | '
                     f'{c["p50"]:.4g} | {c["p95"]:.4g} | {c["worst"]:.4g} | {100 * s["saturation"]["mean"]:.1f} % | '
                     + ' | '.join(pm) + ' |')
    if scenario_set.missions:
        lines += ['', 'Per mission kind: success, diverged, position RMS error mean and p95 (m), worst along-, '
                  'cross-track, yaw and altitude error (m, rad).', '',
                  '| gains | mission | episodes | success | diverged | RMS mean | RMS p95 | worst along | cross | '
                  'yaw | z |', '|---' * 11 + '|']
        for s in summaries:
            for kind, m in s['missions'].items():
                w = m['worst_error']
                lines.append(f'| {s["gains"]} | {kind} | {m["episodes"]} | {100 * m["success_rate"]:.1f} % | '
                             f'{m["diverged"]} | {m["position_rms_mean"]:.3g} | {m["position_rms_p95"]:.3g} | '
                             f'{w["along"]:.3g} | {w["cross"]:.3g} | {w["psi"]:.3g} | {w["z"]:.3g} |')
    for s in summaries:
        if s.get('failures'):
            shown = s['failures'][:FAILURES_SHOWN]
            lines += ['', f'Failed scenarios of {s["gains"]} ({len(s["failures"])}'
                      + (f', the first {len(shown)}' if len(shown) < len(s['failures']) else '') + '; every one, '
                      'with its drawn values, in the JSON):']
            lines += [f'- {f["scenario"]}: {f["why"]}' for f in shown]
    return '\n'.join(lines) + '\n'


def _margin_columns(scenario_set: ScenarioSet) -> list:
    """(label, where in a summary's margins) of the table's phase margins: each axis of Luukkonen's law, or each
    rate and attitude loop of a flight-stack family."""
    stack = family(scenario_set.base.controller)
    if stack is not None:
        axes = stack.margins.AXES
        return [(f'{"PM " + loop + " " if axis == axes[0] else ""}{axis}', lambda m, a=axis, lp=loop: m[a][lp])
                for loop in stack.margins.LOOPS for axis in axes]
    return [(f'{"PM " if a == 0 else ""}{axis}', lambda m, axis=axis: m[axis]) for a, axis in enumerate(OBJECTIVE_NAMES)]


def boxplots(summaries: list, results: list, kind: str = 'iae'):
    """Two matplotlib figures: the cost per scenario, and each axis's objective, one box per gain set."""
    from matplotlib.figure import Figure
    labels = [s['gains'] for s in summaries]
    cost = Figure(figsize=(1.6 + 1.4 * len(labels), 4))
    ax = cost.subplots()
    ax.boxplot([r.cost(kind)[0] for r in results], showfliers=True)
    ax.set_xticks(range(1, len(labels) + 1), [_short(label) for label in labels], fontsize=8, rotation=10)
    ax.set(ylabel=f'cost ({kind}, weighted sum)', yscale='log',
           title=f'{results[0].metrics.shape[1]} scenarios per gain set')
    ax.grid(alpha=0.3)
    cost.tight_layout()
    axes = Figure(figsize=(10, 6))
    names = results[0].scenario_set.axes
    for a, (name, ax) in enumerate(zip(names, axes.subplots(2, 2).ravel())):
        ax.boxplot([r.objectives(kind)[0, :, a] for r in results])
        ax.set_xticks(range(1, len(labels) + 1), [_short(label) for label in labels], fontsize=7, rotation=10)
        ax.set(title=f'F_{name} ({"rad" if name in ("phi", "theta", "psi") else "m"})', yscale='log')
        ax.grid(alpha=0.3)
    axes.tight_layout()
    return cost, axes


def _short(label: str) -> str:
    """A gain set's label on a plot: a run's directory for its best_gains.yaml, else the file's stem."""
    path = Path(label)
    return path.parent.name if path.name == 'best_gains.yaml' and path.parent.name else path.stem

