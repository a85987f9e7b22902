"""Why an episode of a validation failed: the divergence limit the drone crossed and when, or the
axis that left the success envelope or band, with the scenario's drawn values, so that a user can
tell a bad gain set from an infeasible scenario or a plant fault."""
from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np

from ..model.objectives import FINAL_ERROR, MAX_ERROR
from ..model.reference import PSI, X, Y, Z
from .evaluate import SetResult

_ANGLES = ('phi', 'theta')


def crossed(state, reference, limits) -> str:
    """The divergence limit ``state`` (12 values) is beyond, as the kernel judges it (``limits``:
    max_tilt, max_yaw_error, max_distance); ``reference`` is a reference row (``model.reference``)."""
    if not np.all(np.isfinite(state)):
        return 'the state stopped being finite (the integration failed)'
    tilt = max(range(2), key=lambda a: abs(state[6 + a]))
    if abs(state[6 + tilt]) >= limits[0]:
        return f'tilt: |{_ANGLES[tilt]}| = {abs(state[6 + tilt]):.3g} rad reached max_tilt {limits[0]:.3g}'
    if abs(state[8] - reference[PSI]) > limits[1]:
        return f'yaw error {abs(state[8] - reference[PSI]):.3g} rad beyond max_yaw_error {limits[1]:.3g}'
    distance = math.hypot(state[0] - reference[X], state[1] - reference[Y], state[2] - reference[Z])
    if distance > limits[2]:
        return f'distance {distance:.3g} m from the reference beyond max_distance {limits[2]:.3g}'
    return 'no limit crossed in the episode flown again (it differs from the one validated)'


def failures(result: SetResult, c: int, gain_set, retrace: bool = True) -> list:
    """Every scenario candidate ``c`` (the gain set ``gain_set``) failed in: its label, index and drawn
    values, when it diverged and why. ``retrace`` flies a diverged episode again on the model with its
    trajectory to name the limit (right when the validation flew the model; a plant's episode is not
    the model's, so there only the time is known)."""
    scenario_set, ok = result.scenario_set, result.scenario_set.success
    out = []
    for j in np.flatnonzero(~result.success[c]):
        spec = scenario_set.spec(int(j))
        entry = {'scenario': spec.label, 'index': int(j)}
        metrics = result.metrics[c, j]
        if result.diverged[c, j]:
            t = float(result.divergence_time[c, j])
            entry['diverged_at'] = t
            entry['why'] = f'diverged at {t:.3g} s'
            if retrace:
                arrays = scenario_set.arrays(int(j), int(j) + 1)
                states = gain_set.fly(arrays, traces=True).traces.states[0]
                k = int(round(t / arrays.scenario.dt))
                entry['why'] += ': ' + crossed(states[k], arrays.references[0, k], arrays.limits)
        else:
            beyond = [f'|{a} error| {metrics[MAX_ERROR, i]:.3g} left the envelope {ok.envelope[i]:.3g}'
                      for i, a in enumerate(scenario_set.axes) if metrics[MAX_ERROR, i] > ok.envelope[i]]
            beyond += [f'|{a} error| {metrics[FINAL_ERROR, i]:.3g} over the last {ok.final_window:g} s '
                       f'beyond the band {ok.band[i]:.3g}'
                       for i, a in enumerate(scenario_set.axes) if metrics[FINAL_ERROR, i] > ok.band[i]]
            entry['why'] = '; '.join(beyond) or 'not judged (the envelope rows were not computed)'
        entry['drawn'] = plain(asdict(spec))
        out.append(entry)
    return out


def plain(value):
    """JSON-safe: tuples as lists, numpy scalars as Python numbers, non-finite floats as None."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value
