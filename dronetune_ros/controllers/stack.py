"""What every flight-stack family shares: its parameter table (names, defaults and ranges as the stack
declares them, each value the float32 the vehicle holds), gain vectors over a vehicle's defaults, and a
tuning's search over a choice of those parameters (bounds, seeds, episodes, gain sets to validate)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..paramfiles import qgc
from ..scenarios.evaluate import SetEvaluation


class ParameterTable:
    """A family's parameters ``fields`` (name -> schema Field), in the order of its gain vectors."""

    def __init__(self, family: str, fields: dict):
        self.family, self.fields = family, dict(fields)
        self.names = tuple(fields)
        #: The stack's defaults, each as the float32 it holds.
        self.defaults = np.array([qgc.float32(f.default) for f in fields.values()])

    def check(self, values: dict, where: str) -> dict:
        """``values`` (name -> number) as floats, each a parameter of the family within the stack's range;
        ValueError naming the first that is unknown or out of range."""
        out = {}
        for name, value in values.items():
            if name not in self.fields:
                raise ValueError(f'{where}: {name!r} is not a parameter of the {self.family} family (known: '
                                 f'{", ".join(self.names)})')
            out[name] = self.fields[name].check(f'{where}: {name}', value)
        return out

    def vector(self, values: dict | None, base: np.ndarray, where: str) -> np.ndarray:
        """The gain vector ``base`` with ``values`` (checked, as float32) in their places."""
        out = np.array(base, dtype=float)
        for name, value in self.check(values or {}, where).items():
            out[self.names.index(name)] = qgc.float32(value)
        return out

    def parse(self, text: str, base: np.ndarray) -> np.ndarray:
        """``NAME=VALUE,NAME=VALUE`` (``--gains``) over the gain vector ``base``."""
        values = {}
        for part in text.split(','):
            name, sep, value = part.partition('=')
            if not sep:
                raise ValueError(f'--gains: {self.family} gains are NAME=VALUE pairs (or default, or a parameter '
                                 f'file), got {part!r}')
            try:
                values[name.strip()] = float(value)
            except ValueError:
                raise ValueError(f'--gains: {name.strip()} is not a number: {value!r}') from None
        return self.vector(values, base, '--gains')

    def node_values(self, path) -> dict:
        """The parameters of a controller node's parameter file (a run's ``best_gains.yaml``): its
        ``controller`` block, each a number or a one-value list (``batch_size`` and ``gains_id`` aside)."""
        from ..model.params import read_param_file
        blocks = read_param_file(path)
        names = [n for n in blocks if n.rsplit('/', 1)[-1] == 'controller']
        if not names:
            raise ValueError(f'{path}: no controller block (expected /**/controller: ros__parameters: '
                             f'{self.names[0]}: ...)')
        out = {}
        for name, value in blocks[names[-1]].items():
            if name in ('batch_size', 'gains_id'):
                continue
            value = value[0] if isinstance(value, list) and len(value) == 1 else value
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f'{path}: {name} must be a number (or a one-value list), got {value!r}')
            out[name] = value
        return out


@dataclass(frozen=True)
class GainSet:
    """A family's gain set to validate: its ``label``, whole gain vector ``gains`` and the ``rollout`` that
    flies it; the stack's integrators and their limits are among the gains (no Luukkonen ``ki`` or
    anti-windup)."""

    label: str
    gains: np.ndarray
    rollout: object
    ki = integral_limit = integral_gate = None

    def fly(self, scenarios, traces: bool = False):
        """Its episodes in ``scenarios`` (ScenarioArrays), with their trajectories if ``traces``."""
        return self.rollout(self.gains, scenarios=scenarios, traces=traces)


class StackTuning:
    """What a tuning of a family varies: a choice of its parameters (``tuned``, default ``default_tuned``),
    their search box from the stack's ranges (``search_max``: upper ends where the stack gives no maximum, or
    a narrower one), the
    vehicle's defaults (``defaults(params)``) as seed and reference, and candidates flown by ``rollout``
    over a scenario set; ``read(path, params)`` reads gain files with the suffixes ``files`` (``files_help``
    says what they are)."""

    def __init__(self, table: ParameterTable, defaults, rollout, default_tuned: tuple, search_max: dict, read,
                 files: tuple, files_help: str, baselines: dict | None = None, fixed: dict | None = None):
        self.table, self.defaults, self.rollout, self.read = table, defaults, rollout, read
        self.default_tuned, self.search_max, self.files, self.files_help = default_tuned, search_max, files, files_help
        #: Named gain sets on a vehicle besides ``default`` (name -> function of the vehicle).
        self.baselines = {'default': defaults, **(baselines or {})}
        #: Parameters a tuning may not vary (name -> why).
        self.fixed = dict(fixed or {})

    def check_tuned(self, names) -> tuple:
        """``names`` as a tuple of distinct parameters that have a search box; ValueError naming the first
        that is not."""
        names, family = tuple(names), self.table.family
        if not names:
            raise ValueError(f'tuned must name at least one {family} parameter')
        for name in names:
            if name not in self.table.fields:
                raise ValueError(f'tuned: {name!r} is not a parameter of the {family} family (known: '
                                 f'{", ".join(self.table.names)})')
            if name in self.fixed:
                raise ValueError(f'tuned: {name} is not tuned: {self.fixed[name]}')
            if self.table.fields[name].range.high is None and name not in self.search_max:
                raise ValueError(f'tuned: {name!r} has no upper bound to search to')
            if names.count(name) > 1:
                raise ValueError(f'tuned: {name!r} is given twice')
        return names

    def bounds(self, names) -> tuple:
        """(lower, upper) of the tuned parameters ``names``: the stack's ranges, their upper ends ``search_max``
        where it names them."""
        ranges = [self.table.fields[n].range for n in self.check_tuned(names)]
        lower = np.array([r.low if r.low is not None else 0.0 for r in ranges])
        upper = np.array([self.search_max.get(n, r.high) for n, r in zip(names, ranges)])
        return lower, upper

    def columns(self, names) -> list:
        return [self.table.names.index(n) for n in self.check_tuned(names)]

    def seeds(self, names, params) -> np.ndarray:
        """The vehicle ``params``'s defaults of the tuned parameters ``names``."""
        return self.defaults(params)[self.columns(names)]

    def full(self, X, tuned, params) -> np.ndarray:
        """The whole gain vectors [N, len(names)] of candidates X [N, len(tuned)] on the vehicle ``params``:
        each row's values (as the float32 the stack stores) in the places of ``tuned``, the defaults elsewhere."""
        return _full(X, self.columns(tuned), self.defaults(params))

    def evaluation(self, scenario_set, kinds=None, rollout=None) -> SetEvaluation:
        """What flies whole gain vectors over ``scenario_set`` in process: the model's fused episodes, or
        ``rollout`` (``plants.plant_rollout`` of a plant)."""
        fly = self.rollout

        def model(gains, ki=None, integral_limit=None, integral_gate=None, *, scenarios, kinds):
            return fly(gains, scenarios=scenarios, kinds=kinds)   # the stack's integrators are among the gains

        return SetEvaluation(scenario_set, kinds, rollout=rollout or model)

    def episodes(self, scenario_set, tuned, kinds=None, rollout=None) -> 'Episodes':
        return Episodes(self, scenario_set, tuned, kinds, rollout)

    def gains(self, spec: str | None, params) -> np.ndarray:
        """The gain vector of ``--gains``: a baseline's name (None: ``default``, the vehicle ``params``'s
        defaults), NAME=VALUE pairs over the defaults, or a gain file over them."""
        spec = 'default' if spec is None else spec
        if spec in self.baselines:
            return self.baselines[spec](params)
        if '=' in spec:
            return self.table.parse(spec, self.defaults(params))
        if not str(spec).endswith(self.files):
            raise ValueError(f'--gains {spec}: a gain set of the {self.table.family} family is '
                             f'{" or ".join(repr(n) for n in self.baselines)}, NAME=VALUE pairs, or {self.files_help}')
        return self.read(spec, params)

    def gain_set(self, spec: str, params) -> GainSet:
        """The gain set of ``--gains`` (:meth:`gains`) to validate, labelled by ``spec``."""
        return GainSet(str(spec), self.gains(spec, params), self.rollout)


class Episodes:
    """Candidates X[N, len(tuned)] flown over ``scenario_set`` (on the model, or by ``rollout``): each row's
    values (as float32) in the places of ``tuned`` over the vehicle's defaults, so a parameter file of a row
    flies its numbers."""

    def __init__(self, tuning: StackTuning, scenario_set, tuned, kinds=None, rollout=None):
        self.base = tuning.defaults(scenario_set.params)
        self.columns = tuning.columns(tuned)
        self.evaluation = tuning.evaluation(scenario_set, kinds, rollout)

    def full(self, X) -> np.ndarray:
        """The whole gain vectors of candidates X."""
        return _full(X, self.columns, self.base)

    def run(self, X):
        return self.evaluation.run(self.full(X))


def _full(X, columns, base) -> np.ndarray:
    X = np.atleast_2d(np.asarray(X, dtype=float))
    out = np.repeat(base[None, :], len(X), axis=0)
    out[:, columns] = X.astype(np.float32)
    return out
