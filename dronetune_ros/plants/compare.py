"""Gain sets re-scored on another plant beside the model: per gain set both summaries and their relative
difference, and over the gain sets the rank correlation (Spearman) of their costs and objectives."""
from __future__ import annotations

import math
from functools import partial

import numpy as np
from scipy.stats import spearmanr

from ..model import OBJECTIVE_NAMES
from ..scenarios.evaluate import SetEvaluation
from ..scenarios.validation import validate
from .episode import plant_rollout
from .protocol import check_options
from .registry import options_table

#: Keys of a validate summary that describe the gain set, not the run (kept once, at the top).
_SHARED = ('gains', 'margins')


def compare(gain_sets, scenario_set, plant: str, options: dict | None = None, objective: str = 'iae',
            evaluation=None) -> dict:
    """Every gain set on the model and on ``plant``: ``{"plant", "options", "results": [...],
    "rank_correlation": {...}}``; each result has validate's keys for the plant's run, ``"model"``
    (the model's run) and ``"difference"`` (plant / model - 1 of the mean cost and of each axis's mean
    objective). ``evaluation`` flies the plant's episodes (a ROS evaluator over a simulator node
    running ``plant``); default: the plant in process."""
    model, _ = validate(gain_sets, scenario_set, objective)
    evaluation = evaluation or SetEvaluation(scenario_set, rollout=partial(plant_rollout, plant, options=options))
    flown, _ = validate(gain_sets, scenario_set, objective, evaluation)
    rows = []
    for m, p in zip(model, flown):
        difference = {'cost': _relative(p['cost']['mean'], m['cost']['mean'])}
        difference.update({axis: _relative(p['objectives'][objective][axis]['mean'],
                                           m['objectives'][objective][axis]['mean']) for axis in OBJECTIVE_NAMES})
        rows.append({**p, 'plant': plant, 'model': {k: v for k, v in m.items() if k not in _SHARED},
                     'difference': difference})
    return {'plant': plant, 'options': check_options(plant, options_table(plant), options), 'objective': objective,
            'results': rows, 'rank_correlation': rank_correlation(rows, objective)}


def _relative(plant: float, model: float) -> float:
    return plant / model - 1.0 if model else math.nan


def rank_correlation(rows: list, objective: str = 'iae') -> dict:
    """Spearman's rho between the model's and the plant's mean cost (and each axis's mean objective) over
    the gain sets; None with fewer than three gain sets or where either side is constant."""
    def rho(model, plant):
        model, plant = np.asarray(model, dtype=float), np.asarray(plant, dtype=float)
        if len(model) < 3 or np.ptp(model) == 0.0 or np.ptp(plant) == 0.0:
            return None
        return float(spearmanr(model, plant).statistic)

    out = {'gain_sets': len(rows),
           'cost': rho([r['model']['cost']['mean'] for r in rows], [r['cost']['mean'] for r in rows])}
    for axis in OBJECTIVE_NAMES:
        out[axis] = rho([r['model']['objectives'][objective][axis]['mean'] for r in rows],
                        [r['objectives'][objective][axis]['mean'] for r in rows])
    return out


def table(document: dict) -> str:
    """Markdown: per gain set the model's and the plant's mean cost and objectives, then the rank correlation."""
    plant, kind, rows = document['plant'], document['objective'], document['results']
    lines = [f'{rows[0]["episodes"]} episode{"s" if rows[0]["episodes"] != 1 else ""} per gain set on the model and '
             f'on {plant}; mean {kind} per axis (model / {plant}) and the mean cost with {plant} / model - 1.', '',
             '| gains | cost model | cost ' + plant + ' | diff | ' + ' | '.join(f'F_{a}' for a in OBJECTIVE_NAMES)
             + ' | success model / ' + plant + ' |',
             '|---|---|---|---|' + '---|' * len(OBJECTIVE_NAMES) + '---|']
    for r in rows:
        m = r['model']
        cells = [f'{m["objectives"][kind][a]["mean"]:.4g} / {r["objectives"][kind][a]["mean"]:.4g} '
                 f'({_percent(r["difference"][a])})' for a in OBJECTIVE_NAMES]
        lines.append(f'| {r["gains"]} | {m["cost"]["mean"]:.5g} | {r["cost"]["mean"]:.5g} | '
                     f'{_percent(r["difference"]["cost"])} | ' + ' | '.join(cells)
                     + f' | {100 * m["success_rate"]:.0f} % / {100 * r["success_rate"]:.0f} % |')
    rc = document['rank_correlation']
    shown = ', '.join(f'{k} {"-" if rc[k] is None else f"{rc[k]:.3f}"}' for k in ('cost',) + OBJECTIVE_NAMES)
    lines += ['', f'Spearman rank correlation, model vs {plant}, over {rc["gain_sets"]} gain sets: {shown}'
              + (' (needs at least 3 gain sets)' if rc['gain_sets'] < 3 else '') + '.']
    return '\n'.join(lines) + '\n'


def _percent(x) -> str:
    return '-' if x is None or not math.isfinite(x) else f'{100 * x:+.3f} %'
