"""The paper's own Table III gains run in our model: costs, responses and closed-loop poles per axis.

Beside them: the conventional gains and our own mean tuned gains (the same statistic as the paper's
table: the mean over the trials of each run's best gains), so each reading has a reference.
"""
from __future__ import annotations

import numpy as np

from ..stability import axis_poles, initial_response
from ..model import CONVENTIONAL_GAINS, GAIN_NAMES, OBJECTIVE_NAMES, STATE_NAMES, rollout
from . import paper
from .response import step_metrics
from .results import Results
from .table import Table

#: Axes in the order of the paper's figures, and the states they are measured on.
AXES = ('z', 'theta', 'phi', 'psi')


def gain_sets(res: Results) -> dict:
    """{name: gains [8]}: conventional, the paper's PSO and BBO means, our PSO and BBO means over the trials."""
    return {'conventional': np.asarray(CONVENTIONAL_GAINS, dtype=float),
            'paper_pso': np.asarray(paper.GAINS_PSO), 'paper_bbo': np.asarray(paper.GAINS_BBO),
            **{f'ours_{a}': res.best_gains(res.plan.trial_runs(a)).mean(axis=0) for a in ('pso', 'bbo')}}


def _deviation(res: Results, axis: str) -> float:
    """The axis' initial error: start minus reference (the step the paper's figures show)."""
    start = float(res.scenario.initial_state()[STATE_NAMES.index(axis)])
    return start - float(res.scenario.reference[OBJECTIVE_NAMES.index(axis)])


def paper_gains_table(res: Results) -> Table:
    """Per gain set and axis: gains, objective, cost, poles, damping, and the step response, simulated and
    linear, beside what the paper reads off its figures for its own gains."""
    sets = gain_sets(res)
    run = rollout(np.array(list(sets.values())), res.params, res.scenario, traces=True)
    time = run.traces.time
    rows = []
    for i, (name, gains) in enumerate(sets.items()):
        poles = axis_poles(gains, res.params, res.scenario)
        for axis in AXES:
            kp, kd = (gains[GAIN_NAMES.index(f'k{k}_{axis}')] for k in ('p', 'd'))
            lin = poles[axis]
            x = run.traces.states[i, :, STATE_NAMES.index(axis)]
            m = step_metrics(time, x, res.scenario.reference[OBJECTIVE_NAMES.index(axis)])
            linear = step_metrics(time, initial_response(lin, _deviation(res, axis), time))
            algorithm = name.split('_', 1)[1] if name.startswith('paper_') else None
            quoted = paper.RESPONSE.get((axis, algorithm), (None, None, None))
            slow, fast = lin.poles
            rows.append([name, axis, float(kp), float(kd), float(run.objectives[i, OBJECTIVE_NAMES.index(axis)]),
                         float(run.cost[i]), slow.real, abs(slow.imag), fast.real, lin.damping,
                         lin.natural_frequency, lin.time_constant, m.overshoot, m.rise_time, m.settling_time,
                         linear.overshoot, linear.rise_time, linear.settling_time,
                         *(float('nan') if q is None else q for q in quoted)])
    return Table('paper_gains', 'The paper\'s gains (and ours, and the conventional ones) in our model, per axis',
                 ['gains', 'axis', 'kp', 'kd', 'objective', 'cost', 'slow_pole', 'pole_imag', 'fast_pole',
                  'damping', 'natural_frequency', 'time_constant_s', 'overshoot', 'rise_time_s', 'settling_time_s',
                  'linear_overshoot', 'linear_rise_time_s', 'linear_settling_time_s', 'paper_overshoot',
                  'paper_rise_time_s', 'paper_settling_time_s'], rows,
                 {c: '.3g' for c in ('slow_pole', 'pole_imag', 'fast_pole', 'damping', 'natural_frequency',
                                     'time_constant_s')})


def paper_gains_response_table(res: Results) -> Table:
    """z, theta, phi, psi over time under every gain set (the figure beside the paper's Figs. 4-7)."""
    sets = gain_sets(res)
    traces = rollout(np.array(list(sets.values())), res.params, res.scenario, traces=True).traces
    columns, data = ['time_s'], []
    for i, name in enumerate(sets):
        for axis in AXES:
            columns.append(f'{name}_{axis}')
            data.append(traces.states[i, :, STATE_NAMES.index(axis)])
    rows = [[float(t), *(float(d[j]) for d in data)] for j, t in enumerate(traces.time)]
    return Table('paper_gains_response', 'Responses under the paper\'s, our and the conventional gains', columns, rows)


def bound_argument(res: Results, algorithm: str, axis: str, at: float) -> dict | None:
    """What the paper's *mean* gains imply for its 5-trial *mean* trajectory, when its mean kd sits on a bound.

    A mean on the upper bound means every trial had that kd. Then some trial had kp at most the mean kp,
    and (with every admissible kp overdamped, so no trial's error changes sign) that trial alone keeps
    the mean error above 1/trials of its own error at time ``at``. None when the argument does not apply.
    """
    gains = np.asarray(paper.GAINS_PSO if algorithm == 'pso' else paper.GAINS_BBO)
    jp, jd = GAIN_NAMES.index(f'kp_{axis}'), GAIN_NAMES.index(f'kd_{axis}')
    hi = paper.GAIN_MAX
    if gains[jd] != hi[jd] or hi[jd] ** 2 <= 4.0 * hi[jp]:   # kd not on its bound, or an underdamped kp possible
        return None
    lin = axis_poles(gains, res.params, res.scenario)[axis]
    x0 = _deviation(res, axis)
    error = abs(float(initial_response(lin, x0, np.array([at]))[0]))
    trials = paper.TRIALS
    return {'who': algorithm.upper(), 'axis': axis, 'kp': float(gains[jp]), 'kd': float(gains[jd]), 'slow_pole': float(lin.poles[0].real), 'at': at,
            'error': error, 'mean_error_at_least': error / trials, 'band': 0.02 * abs(x0), 'trials': trials}
