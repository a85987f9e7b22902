"""Every assumption of the reproduction, marked "paper" (the paper states it) or "ours", and the cost against T.

A value is "paper" only when the paper states it and ours equals it; "ours (paper: x)" when the paper
states another value; "ours" when the paper is silent. The comparison is computed, item by item,
against the numbers in :mod:`.paper`.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ..model import CONVENTIONAL_GAINS, GAIN_LOWER, GAIN_NAMES, GAIN_UPPER, OBJECTIVE_NAMES, rollout
from ..model.params import with_overrides
from ..optim import make_algorithm
from . import paper
from .experiments import BASELINE, MOO
from .results import Results
from .table import Table

#: Episode lengths of the cost-against-T curve (s).
DURATIONS = tuple(np.round(np.arange(1.0, 20.01, 0.5), 2))
#: Gain sets on the curve.
CURVE_GAINS = {'conventional': CONVENTIONAL_GAINS, 'paper_pso': paper.GAINS_PSO, 'paper_bbo': paper.GAINS_BBO}


def _same(ours, stated) -> bool:
    if isinstance(stated, str) or isinstance(ours, str):
        return ours == stated
    try:
        return bool(np.allclose(np.asarray(ours, dtype=float), np.asarray(stated, dtype=float)))
    except ValueError:   # shapes that do not broadcast
        return False


def source(ours, stated) -> str:
    """'paper', 'ours (paper: x)' or 'ours'."""
    if stated is None:
        return 'ours'
    return 'paper' if _same(ours, stated) else f'ours (paper: {_text(stated)})'


def _text(value) -> str:
    if isinstance(value, (tuple, list, np.ndarray)):
        return '(' + ', '.join(f'{v:g}' for v in value) + ')'
    if isinstance(value, float):
        return f'{value:g}'
    return str(value)


def representative_runs(res: Results) -> dict:
    """One run per algorithm of the plan, with the settings its main experiment uses."""
    plan = res.plan
    runs = {'aggregate_bbo': plan.repeat_runs('bbo')[0], 'aggregate_pso': plan.repeat_runs('pso')[0]}
    runs.update({a: plan.moo_runs(a)[0] for a in MOO})
    runs[BASELINE] = plan.baseline_runs()[0]
    return runs


def configuration_table(res: Results) -> Table:
    """Plant, control law, gains, objective, scenario, simulation, divergence, design and every algorithm parameter."""
    p, s, plan = res.params, res.scenario, res.plan
    rows = []

    def add(group, item, ours, stated=None, note=''):
        rows.append([group, item, _text(ours), source(ours, stated), note])

    for key, stated in paper.TABLE_II.items():
        add('plant (Table II)', key, getattr(p, key), stated)
    add('plant', 'rotor_model', str(p.rotor_model).lower(), None,
        'thrust and torques act directly; rotor speeds and their limits are not modelled (the paper models none)')
    add('plant', 'torque_input', p.torque_input, None,
        "euler: the torques are Luukkonen's generalised forces on the Euler angles (the paper follows Luukkonen); "
        'body: torques about the body axes, the Newton-Euler rigid body; 15-23 % apart on F_phi and F_psi at the '
        "paper's start (docs/plants.md)")
    add('control law', 'PD law', "Luukkonen's", None,
        'torque = I (kp e - kd rate) per angle; thrust = m (g + kp_z e_z - kd_z v_z) / (cos phi cos theta); '
        'the paper takes the conventional gains from Luukkonen but writes no law')
    add('control law', 'sampling', 'every dt, command held', None, 'zero-order hold between control steps')
    for j, name in enumerate(GAIN_NAMES):
        add('gains (Table III)', f'{name} bounds', (GAIN_LOWER[j], GAIN_UPPER[j]),
            (paper.GAIN_MIN[j], paper.GAIN_MAX[j]))
    add('gains (Table III)', 'conventional gains', tuple(CONVENTIONAL_GAINS), paper.GAINS_CONVENTIONAL,
        'GAIN_NAMES order; in every initial population, as the paper seeded its runs')
    add('objective', 'F_i', 'integral of |X_i - X_i,d| dt', 'integral of |X_i - X_i,d| dt', 'eq. 8')
    add('objective', 'weights', s.weights, paper.SCENARIO['weights'], 'w_i = 1')
    add('objective', 'normalisation', 'divided by T', None,
        'time-averaged errors; the conventional 0.3911 is only matched per unit time (see the cost against T)')
    add('objective', 'quadrature', 'trapezoid on the dt grid', None)
    for key in ('initial_position', 'initial_attitude', 'reference'):
        add('scenario', key, getattr(s, key), paper.SCENARIO[key])
    add('scenario', 'initial velocities and rates', 'zero', None)
    add('simulation', 'T (duration, s)', s.duration, None, 'the paper gives none; the 0.3911 match fixes it')
    add('simulation', 'dt (s)', s.dt, None, 'the paper ran Simulink with an unstated step')
    add('simulation', 'integrator', f'classical RK4, {s.substeps} substep(s) per dt', None)
    add('divergence', 'limits', f'|phi|, |theta| >= {s.max_tilt:g} rad, yaw error > {s.max_yaw_error:.3g} rad, '
        f'distance > {s.max_distance:g} m, non-finite state', None)
    add('divergence', 'penalty', 'L (2 - t_d / T) per objective', None,
        'L = the limits; worse than any stable drone, better the longer it survived')
    add('design', 'trials (figures, Table III)', plan.trials, paper.TRIALS)
    add('design', 'runs per setting (Tables IV-VIII)', plan.repeats, 10)
    add('design', 'runs per population size (Table V)', plan.population_repeats, None, 'the paper does not say')
    add('design', 'multi-objective runs', f'{plan.repeats} seeds (seed 0 as the paper\'s single run)', 1)
    add('design', 'baseline', f'{BASELINE} at every budget', None, 'not in the paper')
    timing = plan.timing_runs()[0].params
    add('design', 'timing run (population, iterations)', (timing['population_size'], timing['iterations']),
        (paper.TIMING_RUN['population_size'], paper.TIMING_RUN['iterations']),
        f'{plan.timing_pairs} seeds, each timed with 1 and with all numba threads')
    for name, run in representative_runs(res).items():
        params = make_algorithm(run.algorithm, **run.params).params
        stated = paper.ALGORITHM_SETTINGS.get(name, {})
        for key, value in params.items():
            add(f'algorithm {name}', key, value, stated.get(key))
        for key in sorted(set(stated) - set(params)):
            rows.append([f'algorithm {name}', key, 'not a parameter here', 'paper', f'the paper: {_text(stated[key])}'])
    return Table('configuration', 'Configuration: every assumption, stated by the paper or ours',
                 ['group', 'item', 'value', 'source', 'note'], rows)


def duration_table(res: Results) -> Table:
    """Cost and raw integrals against the episode length T for the conventional and the paper's gains."""
    columns = ['duration_s']
    for name in CURVE_GAINS:
        columns += [f'{name}_integral', f'{name}_cost']
    columns += [f'conventional_integral_{n}' for n in OBJECTIVE_NAMES]
    gains = np.array(list(CURVE_GAINS.values()), dtype=float)
    rows = []
    for T in DURATIONS:
        run = rollout(gains, res.params, with_overrides(res.scenario, duration=float(T)))
        row = [float(T)]
        for i in range(len(gains)):
            row += [float(run.cost[i] * T), float(run.cost[i])]
        rows.append(row + [float(v * T) for v in run.objectives[0]])
    return Table('cost_vs_duration', 'Cost (time-averaged) and raw integral (cost x T) against the episode length T',
                 columns, rows)


def matching_duration(table: Table, target: float = paper.CONVENTIONAL_COST) -> float:
    """The T at which the conventional cost equals ``target`` (linear interpolation of the curve), NaN if none."""
    T, cost = np.array(table.column('duration_s')), np.array(table.column('conventional_cost'))
    above = np.flatnonzero((cost[:-1] - target) * (cost[1:] - target) <= 0)
    if not above.size:
        return float('nan')
    i = int(above[-1])

    def gap(t):
        return np.interp(t, T[i:i + 2], cost[i:i + 2]) - target
    return float(brentq(gap, T[i], T[i + 1])) if gap(T[i]) != 0 else float(T[i])
