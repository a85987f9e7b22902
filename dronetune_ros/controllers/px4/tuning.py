"""What a tuning of the px4 family varies: a choice of PX4's parameters (``tuned``), their search box from
PX4's own ranges, the vehicle's defaults as the seed and reference, and the episodes of candidates that
set those parameters over the vehicle's defaults."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...scenarios.evaluate import SetEvaluation
from .parameters import GAIN_FILES, NAMES, PARAMETERS, defaults, read
from .rollout import rollout

#: Tuned by default: each axis's rate-loop P, I, D (yaw: P, I; PX4's default yaw D is 0), the attitude P of
#: each axis and the altitude loop's P, velocity P and I, the gains PX4's tuning guide has a user tune.
TUNED = ('MC_ROLLRATE_P', 'MC_ROLLRATE_I', 'MC_ROLLRATE_D', 'MC_PITCHRATE_P', 'MC_PITCHRATE_I', 'MC_PITCHRATE_D',
         'MC_YAWRATE_P', 'MC_YAWRATE_I', 'MC_ROLL_P', 'MC_PITCH_P', 'MC_YAW_P', 'MPC_Z_P', 'MPC_Z_VEL_P_ACC',
         'MPC_Z_VEL_I_ACC')
#: Upper ends of the search where PX4 gives its parameter no maximum (ours: five times PX4's default for an
#: I gain, the roll D's maximum 0.01 for the pitch and yaw D, a torque of 1 for a feed-forward).
SEARCH_MAX = {'MC_ROLLRATE_I': 1.0, 'MC_PITCHRATE_I': 1.0, 'MC_YAWRATE_I': 0.5, 'MC_PITCHRATE_D': 0.01,
              'MC_YAWRATE_D': 0.01, 'MC_ROLLRATE_FF': 1.0, 'MC_PITCHRATE_FF': 1.0, 'MC_YAWRATE_FF': 1.0}


def check_tuned(names) -> tuple:
    """``names`` as a tuple of distinct px4 parameters that have a search box; ValueError naming the first
    that is not."""
    names = tuple(names)
    if not names:
        raise ValueError('tuned must name at least one px4 parameter')
    for name in names:
        if name not in PARAMETERS:
            raise ValueError(f'tuned: {name!r} is not a parameter of the px4 family (known: {", ".join(NAMES)})')
        if PARAMETERS[name].range.high is None and name not in SEARCH_MAX:
            raise ValueError(f'tuned: {name!r} has no upper bound in PX4 to search to')
        if names.count(name) > 1:
            raise ValueError(f'tuned: {name!r} is given twice')
    return names


def bounds(names) -> tuple:
    """(lower, upper) of the tuned parameters ``names``: PX4's ranges, SEARCH_MAX where PX4 has no maximum."""
    ranges = [PARAMETERS[n].range for n in check_tuned(names)]
    lower = np.array([r.low if r.low is not None else 0.0 for r in ranges])
    upper = np.array([SEARCH_MAX[n] if r.high is None else r.high for n, r in zip(names, ranges)])
    return lower, upper


def seeds(names, params) -> np.ndarray:
    """The vehicle ``params``'s PX4 defaults of the tuned parameters ``names``."""
    return defaults(params)[[NAMES.index(n) for n in check_tuned(names)]]


class Episodes:
    """Candidates X[N, len(tuned)] flown over ``scenario_set`` (on the model, or by ``rollout``): each row's
    values (as the float32 PX4 stores) in the places of ``tuned`` over the vehicle's defaults, so a ``.params``
    file of a row flies its numbers."""

    def __init__(self, scenario_set, tuned, kinds=None, rollout=None):
        self.base = defaults(scenario_set.params)
        self.columns = [NAMES.index(n) for n in check_tuned(tuned)]
        self.evaluation = evaluation(scenario_set, kinds, rollout)

    def full(self, X) -> np.ndarray:
        """The whole gain vectors [N, len(NAMES)] of candidates X."""
        return _full(X, self.columns, self.base)

    def run(self, X):
        return self.evaluation.run(self.full(X))


def full(X, tuned, params) -> np.ndarray:
    """The whole gain vectors [N, len(NAMES)] of candidates X [N, len(tuned)] on the vehicle ``params``: each
    row's values (as the float32 PX4 stores) in the places of ``tuned``, the vehicle's defaults elsewhere."""
    return _full(X, [NAMES.index(n) for n in check_tuned(tuned)], defaults(params))


def _full(X, columns, base) -> np.ndarray:
    X = np.atleast_2d(np.asarray(X, dtype=float))
    out = np.repeat(base[None, :], len(X), axis=0)
    out[:, columns] = X.astype(np.float32)
    return out


def evaluation(scenario_set, kinds=None, rollout=None) -> SetEvaluation:
    """What flies px4 gain vectors over ``scenario_set`` in process (``SetEvaluation.run`` of whole vectors):
    the model's fused episodes, or ``rollout`` (``plants.plant_rollout`` of a plant)."""
    return SetEvaluation(scenario_set, kinds, rollout=rollout or _rollout)


def _rollout(gains, ki=None, integral_limit=None, integral_gate=None, *, scenarios, kinds):
    """px4 episodes in SetEvaluation's call (PX4's integrators have their own limits among the gains)."""
    return rollout(gains, scenarios=scenarios, kinds=kinds)


@dataclass(frozen=True)
class GainSet:
    """A px4 gain set to validate: its ``label`` and whole gain vector ``gains`` (NAMES order); PX4's integrators
    and their limits are among the gains (no Luukkonen ``ki`` or anti-windup)."""

    label: str
    gains: np.ndarray
    ki = integral_limit = integral_gate = None

    @classmethod
    def of(cls, spec: str, params) -> 'GainSet':
        """``default`` (the vehicle ``params``'s PX4 defaults), or a QGroundControl ``.params`` file, the
        parameters of a PX4 flight log (``.ulg``) or a px4 controller parameter file (``.yaml``) over them."""
        if spec == 'default':
            return cls('default', defaults(params))
        if not str(spec).endswith(GAIN_FILES):
            raise ValueError(f'--gains {spec}: a px4 gain set is "default", a QGroundControl .params file, a PX4 '
                             'log (.ulg) or a px4 controller parameter file (.yaml)')
        return cls(str(spec), read(spec, params))

    def fly(self, scenarios, traces: bool = False):
        """Its episodes in ``scenarios`` (ScenarioArrays), with their trajectories if ``traces``."""
        return rollout(self.gains, scenarios=scenarios, traces=traces)
