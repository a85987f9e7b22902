"""What determines a tuning run (:class:`TuningSettings`), validated once: the algorithm and its
options, the seed, the search box and the seeding gain sets, the model, scenarios and objective,
the plant, and where the run's files go."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..controllers import family
from ..model import QuadrotorParams, Scenario, read_param_file, split_config
from ..model.params import default_params_file
from ..optim import algorithm_parameters, make_algorithm
from ..optim.drone import family_bounds, family_conventional, variable_names
from ..optim.selection import METHODS
from ..scenarios import ScenarioSet
from ..scenarios.evaluate import Evaluation
from ..schema import Field, Range
from .files import model_block, ros_value

#: A flight stack's tuning's floors on its loops' margins (the optimiser's parameters of the same names).
MARGIN_FLOORS = {
    'min_phase_margin': Field(0.0, "a flight stack's tuning: the floor of every loop's phase margin at the tuning "
                                   "set's worst delay and motor lag; a candidate below it is penalised (0: no floor)",
                              'deg', Range(0.0, 90.0)),
    'min_gain_margin': Field(0.0, "a flight stack's tuning: the floor of every loop's gain margin, as "
                                  'min_phase_margin (0: no floor)', 'dB', Range(0.0, 40.0)),
    'margin_delay_steps': Field(-1, 'the delay at which the margin floors apply, in control steps (-1: the tuning '
                                    "set's worst; more: robust to a latency the set does not draw)", 'steps',
                                Range(-1, 1000)),
    'margin_motor_time_constant': Field(-1.0, 'the motor time constant at which the margin floors apply (-1: the '
                                              "tuning set's slowest; another: a motor the set does not draw)",
                                        's', Range(-1.0, 1.0)),
}
#: Most episodes of one generation (population x scenarios): its results are held at once, and at this
#: machine's ~1,000 episodes a second a million is a quarter of an hour a generation.
MAX_GENERATION_EPISODES = 1_000_000
#: Optimiser parameters that are not the algorithm's (the algorithm's come from ``algorithm_parameters``).
RUN_KEYS = ('algorithm', 'seed', 'lower_bounds', 'upper_bounds', 'initial_gains', 'selection', 'output_dir', 'run_id',
            'objective', 'aggregate', 'cvar_alpha', 'tune_integral', 'integral_limit', 'integral_gate', 'tuned',
            'min_phase_margin', 'min_gain_margin', 'margin_delay_steps', 'margin_motor_time_constant',
            'initial_gains_file')
#: Anti-windup of a PID tuning. The limit of each integral term (phi, theta, psi in rad/s^2, z in
#: m/s^2): 4 m/s^2 covers the hover thrust of a drone 40 % heavier than the controller believes.
DEFAULT_INTEGRAL_LIMIT = (1.0, 1.0, 1.0, 4.0)
#: Conditional integration: an axis integrates only while its rate (rad/s, m/s) is at most this,
#: near a steady state, so a large transient (the paper's recovery) does not wind it up.
DEFAULT_INTEGRAL_GATE = (0.5, 0.5, 0.5, 0.2)


def _gain_vector(name: str, value, names: tuple) -> tuple:
    arr = np.asarray(value, dtype=float) if not isinstance(value, str) else None
    if arr is None or arr.shape != (len(names),) or not np.all(np.isfinite(arr)):
        raise ValueError(f'{name} must be {len(names)} finite numbers ({", ".join(names)}), got {value!r}')
    return tuple(float(v) for v in arr)


@dataclass(frozen=True)
class TuningSettings:
    """What determines a run: algorithm and its options, seed, search box, seeds, model, scenarios,
    objective; and where it goes.

    ``options`` are the algorithm's parameters (``population_size`` and ``iterations`` among them);
    aggregation algorithms take their ``weights`` from the scenario. The variables are the 8 PD
    gains, or with ``tune_integral`` also the 4 integral gains (clamped by ``integral_limit``, the
    anti-windup); with the scenario's ``controller`` px4, ardupilot or se3, the family's parameters ``tuned``
    (default the family's ``tuning.TUNED``). ``initial_gains`` holds one or more gain sets (one value per
    variable each) seeding the first population; bounds and seeds default to the paper's box and the
    conventional gains (and KI bounds, zero integral gains), for a flight stack to its ranges and the
    vehicle's defaults. ``scenarios`` is the ``scenarios`` block of the
    model (empty: the one scenario of ``scenario``); each axis's ``objective`` is aggregated over
    it by ``aggregate`` (``cvar`` with ``cvar_alpha``). ``run_id`` defaults to
    ``<algorithm>_seed<seed>``, so that a stopped run resumes under the same name, behind the ROS
    ``namespace`` of the optimiser (``/w0`` gives ``w0_<algorithm>_seed<seed>``), so that tunings
    side by side never share a directory. ``plant`` and ``plant_options`` name the physics the episodes
    fly (the simulator's: the model by default); the conventional gains' reference is flown on it too.
    """

    algorithm: str = 'aggregate_bbo'
    options: dict = field(default_factory=dict)
    seed: int = 1
    lower_bounds: tuple = ()
    upper_bounds: tuple = ()
    initial_gains: tuple | None = None
    selection: str = 'knee'
    output_dir: str = 'results'
    run_id: str = ''
    params: QuadrotorParams = QuadrotorParams()
    scenario: Scenario = Scenario()
    objective: str = 'iae'
    aggregate: str = 'mean'
    cvar_alpha: float = 0.25
    tune_integral: bool = False
    integral_limit: tuple = DEFAULT_INTEGRAL_LIMIT
    integral_gate: tuple = DEFAULT_INTEGRAL_GATE
    scenarios: dict = field(default_factory=dict)
    namespace: str = '/'
    plant: str = 'model'
    plant_options: dict = field(default_factory=dict)
    tuned: tuple = ()
    min_phase_margin: float = 0.0
    min_gain_margin: float = 0.0
    margin_delay_steps: int = -1
    margin_motor_time_constant: float = -1.0
    initial_gains_file: str = ''
    scenario_set: ScenarioSet = field(init=False, repr=False, compare=False)
    file_seed: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        set_ = object.__setattr__
        if 'weights' in self.options:
            raise ValueError("the algorithm's weights are the scenario's weights (the shared /** block)")
        # validates name and options
        population = make_algorithm(self.algorithm, **self.algorithm_options()).params['population_size']
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f'seed must be an integer >= 0, got {self.seed!r}')
        if not isinstance(self.tune_integral, (bool, np.bool_)):
            raise ValueError(f'tune_integral must be true or false, got {self.tune_integral!r}')
        self._check_tuned()
        self._check_floors()
        names = self.variables
        lower, upper = family_bounds(self.controller, self.tune_integral, self.tuned)
        lower = _gain_vector('lower_bounds', self.lower_bounds if len(self.lower_bounds) else lower, names)
        upper = _gain_vector('upper_bounds', self.upper_bounds if len(self.upper_bounds) else upper, names)
        for name, lo, hi in zip(names, lower, upper):
            if not 0.0 <= lo <= hi:
                raise ValueError(f'bounds of {name} must satisfy 0 <= lower <= upper, got [{lo}, {hi}]')
        set_(self, 'lower_bounds', lower)
        set_(self, 'upper_bounds', upper)
        seeds = (family_conventional(self.controller, self.tune_integral, self.tuned, self.params)
                 if self.initial_gains is None else self.initial_gains)
        initial = np.asarray(seeds, dtype=float).ravel()
        if initial.size % len(names) or not np.all(np.isfinite(initial)):
            raise ValueError(f'initial_gains must be finite gain sets of {len(names)} values each, '
                             f'got {len(initial)} values')
        set_(self, 'initial_gains', tuple(float(v) for v in initial))
        set_(self, 'file_seed', self._file_seed(names, lower, upper))
        evaluation = Evaluation(self.objective, self.aggregate, self.cvar_alpha, self.integral_limit,
                                self.integral_gate)   # validates them
        for key in ('cvar_alpha', 'integral_limit', 'integral_gate'):
            set_(self, key, getattr(evaluation, key))
        set_(self, 'scenario_set', ScenarioSet(self.scenarios, self.params, self.scenario))
        sets = len(self.seeds) // len(names)
        if sets > population:
            raise ValueError(f'initial_gains: {sets} gain sets (with initial_gains_file\'s) exceed population_size '
                             f'{population}')
        if population * len(self.scenario_set) > MAX_GENERATION_EPISODES:
            raise ValueError(f'population_size {population:,} x {len(self.scenario_set):,} scenarios is '
                             f'{population * len(self.scenario_set):,} episodes a generation; at most '
                             f'{MAX_GENERATION_EPISODES:,} (a generation\'s results are held at once)')
        if self.selection not in METHODS:
            raise ValueError(f'selection must be one of {", ".join(METHODS)}, got {self.selection!r}')
        if not isinstance(self.output_dir, str) or not self.output_dir:
            raise ValueError(f'output_dir must be a directory name, got {self.output_dir!r}')
        prefix = self.namespace.strip('/').replace('/', '_')
        run_id = self.run_id or f'{prefix + "_" if prefix else ""}{self.algorithm}_seed{self.seed}'
        if Path(run_id).name != run_id or run_id in ('.', '..'):
            raise ValueError(f'run_id must be a plain directory name, got {run_id!r}')
        set_(self, 'run_id', run_id)

    def _check_tuned(self) -> None:
        """``tuned`` names a flight stack's parameters (default: the family's TUNED); Luukkonen's variables are
        fixed."""
        if self.family is None:
            if self.tuned:
                raise ValueError(f'tuned names a controller family\'s parameters (controller px4, ardupilot or se3); controller '
                                 f'{self.controller} tunes {", ".join(self.variables)} (tune_integral adds the '
                                 'integral gains)')
            return
        tuning = self.family.tuning.TUNING
        object.__setattr__(self, 'tuned', tuning.check_tuned(self.tuned or tuning.default_tuned))
        if self.tune_integral:
            first = next(n for n in tuning.default_tuned if '_I' in n)
            raise ValueError(f'tune_integral is the luukkonen law\'s; a tuning of the {self.controller} family names '
                             f'its integral gains in tuned ({first}, ...)')

    @property
    def controller(self) -> str:
        """The control law tuned (the scenario's ``controller``)."""
        return self.scenario.controller

    def _check_floors(self) -> None:
        """The margin floors: numbers within their ranges, and a flight stack's (its loops' margins)."""
        for key, spec in MARGIN_FLOORS.items():
            value = spec.check(key, getattr(self, key))
            object.__setattr__(self, key, value)
            if key.startswith('min_') and value and self.family is None:
                raise ValueError(f'{key} floors the loops of a controller family\'s tuning (controller px4, ardupilot or se3); '
                                 f'controller {self.controller} has none')

    def _file_seed(self, names, lower, upper) -> tuple:
        """The tuned parameters' values in ``initial_gains_file`` (a flight stack's parameter file, or a PX4 log):
        one more gain set seeding the first population, within the search box."""
        path = self.initial_gains_file
        if not isinstance(path, str):
            raise ValueError(f'initial_gains_file must be a path, got {path!r}')
        if not path:
            return ()
        if self.family is None:
            raise ValueError(f'initial_gains_file is a flight stack\'s parameter file; controller {self.controller} '
                             'takes its seeds in initial_gains')
        if not Path(path).is_file():
            raise ValueError(f'initial_gains_file: no such file: {path}')
        tuning = self.family.tuning.TUNING
        seed = tuning.gains(path, self.params)[tuning.columns(names)]
        for name, value, lo, hi in zip(names, seed, lower, upper):
            if not lo <= value <= hi:
                raise ValueError(f'initial_gains_file {path}: {name} = {value:g} is outside the search box '
                                 f'[{lo:g}, {hi:g}]')
        return tuple(float(v) for v in seed)

    @property
    def seeds(self) -> tuple:
        """Every gain set seeding the first population: ``initial_gains``, then ``initial_gains_file``'s."""
        return self.initial_gains + self.file_seed

    @property
    def margin_floors(self) -> tuple:
        """(phase margin deg, gain margin dB) every loop of a candidate must clear, 0 for none."""
        return self.min_phase_margin, self.min_gain_margin

    @property
    def margin_conditions(self) -> dict | None:
        """Where the floors apply: the tuning set's worst delay and motor lag, or ``margin_delay_steps`` and
        ``margin_motor_time_constant`` where given (None: the set's own, ``stability.loop_conditions``)."""
        asked = {key: value for key, value in (('delay_steps', self.margin_delay_steps),
                                               ('motor_time_constant', self.margin_motor_time_constant)) if value >= 0}
        if not asked:
            return None
        from ..stability import loop_conditions
        return {**loop_conditions(self.scenario_set), **asked}

    @property
    def family(self):
        """The flight-stack family tuned (``controllers.px4``, ...), None for Luukkonen's law."""
        return family(self.controller)

    @property
    def reference_name(self) -> str:
        """What the hand-tuned reference of the run is called: the paper's conventional gains, or the stack's
        defaults."""
        return self.family.REFERENCE if self.family is not None else 'conventional'

    @classmethod
    def from_parameters(cls, values: dict, params: QuadrotorParams, scenario: Scenario,
                        scenarios: dict | None = None, namespace: str = '/') -> 'TuningSettings':
        """Settings from the optimiser's flat parameters (run keys plus the algorithm's; others ignored)."""
        algorithm = values.get('algorithm', cls.algorithm)
        names = algorithm_parameters(algorithm)  # raises for an unknown algorithm
        options = {k: values[k] for k in names if k in values and k != 'weights'}
        run = {k: (tuple(values[k]) if isinstance(values[k], list) else values[k]) for k in RUN_KEYS if k in values}
        return cls(**run, options=options, params=params, scenario=scenario, scenarios=scenarios or {},
                   namespace=namespace)

    @classmethod
    def campaign(cls, values: dict, params: QuadrotorParams, scenario: Scenario, scenarios: dict | None = None,
                 namespace: str = '/') -> list:
        """The settings of every run of a campaign: ``values['runs']`` (default 1) seeds from its ``seed``,
        each run named after its seed (so a ``run_id``, which names one run, is refused with more)."""
        count = values.get('runs', 1)
        if count > 1 and values.get('run_id'):
            raise ValueError(f"parameter 'run_id' ({values['run_id']!r}) names one run; with runs = {count} "
                             'leave it empty (each run is named after its seed)')
        first = cls.from_parameters(values, params, scenario, scenarios, namespace)
        return [first] + [cls.from_parameters({**values, 'seed': first.seed + i}, params, scenario, scenarios,
                                              namespace) for i in range(1, count)]

    @classmethod
    def from_files(cls, files, output_dir: str | None = None) -> 'TuningSettings':
        """Settings from parameter files (later files win): the ``/**`` model block with its
        ``scenarios`` block, layered on config/quadrotor.yaml, and the ``optimiser`` block."""
        model, optimiser = {}, {}
        for path in [default_params_file(), *files]:
            for node, values in read_param_file(path).items():
                if node == '/**':
                    model.update(values)
                elif node.rsplit('/', 1)[-1] == 'optimiser':
                    optimiser.update(values)
        scenarios = model.pop('scenarios', {})
        params, scenario = split_config(model, source=' + '.join(map(str, files)))
        if output_dir is not None:
            optimiser['output_dir'] = str(output_dir)
        return cls.from_parameters(optimiser, params, scenario, scenarios)

    @property
    def evaluation(self) -> Evaluation:
        """How the episodes become objectives; the anti-windup only in a PID tuning."""
        windup = (self.integral_limit, self.integral_gate) if self.tune_integral else (None, None)
        return Evaluation(self.objective, self.aggregate, self.cvar_alpha, *windup)

    @property
    def variables(self) -> tuple:
        """Names of the tuned gains: GAIN_NAMES, then KI_NAMES with ``tune_integral``; a flight stack: ``tuned``."""
        return self.tuned if self.family is not None else variable_names(self.tune_integral)

    def algorithm_options(self) -> dict:
        options = dict(self.options)
        if 'weights' in algorithm_parameters(self.algorithm):
            options['weights'] = list(self.scenario.weights)
        return options

    @property
    def run_dir(self) -> Path:
        return Path(self.output_dir) / self.run_id

    @property
    def budget(self) -> tuple:
        """(generations, evaluations)."""
        algo = make_algorithm(self.algorithm, **self.algorithm_options())
        return algo.params['iterations'], algo.params['iterations'] * algo.params['population_size']

    def parameters(self) -> dict:
        """The optimiser's effective parameters, ROS-typed (defaults of the algorithm filled in)."""
        options = make_algorithm(self.algorithm, **self.algorithm_options()).params
        out = {'algorithm': self.algorithm, **{k: ros_value(v) for k, v in options.items() if k != 'weights'}}
        for key in RUN_KEYS[1:]:
            if key != 'tuned' or self.family is not None:
                out[key] = ros_value(getattr(self, key))
        return out

    def fingerprint(self) -> dict:
        """Everything the numbers of a run depend on (what a checkpoint must agree with)."""
        keep = ('algorithm', 'seed', 'lower_bounds', 'upper_bounds', 'initial_gains', 'objective', 'aggregate',
                'cvar_alpha', 'tune_integral', 'integral_limit', 'integral_gate', 'tuned')
        out = {k: v for k, v in self.parameters().items() if k not in RUN_KEYS or k in keep}
        if any(self.margin_floors):   # so that a run without floors keeps the fingerprint it always had
            out.update(min_phase_margin=self.min_phase_margin, min_gain_margin=self.min_gain_margin,
                       margin_delay_steps=self.margin_delay_steps)
            if self.margin_motor_time_constant >= 0:   # given: runs before the key keep their fingerprints
                out['margin_motor_time_constant'] = self.margin_motor_time_constant
        if self.file_seed:
            out['initial_gains_file_seed'] = list(self.file_seed)
        out.update(model_block(self.params, self.scenario))
        out.update(self.scenario_set.describe())
        if self.plant != 'model':   # so that a run on the model keeps the fingerprint it always had
            out.update({'plant': self.plant, **{f'{self.plant}.{k}': ros_value(v) for k, v in
                                                sorted(self.plant_options.items())}})
        return out


__all__ = ['DEFAULT_INTEGRAL_GATE', 'DEFAULT_INTEGRAL_LIMIT', 'MARGIN_FLOORS', 'RUN_KEYS', 'TuningSettings']
