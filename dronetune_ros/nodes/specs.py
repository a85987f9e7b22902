"""What each node accepts as parameters, without ROS: the nodes declare from these tables, and
``dronetune tune`` checks an experiment against them before it starts any node.

A value must have the ROS type of its default, as ``declare_parameter`` demands (``1`` is an
integer, not a double), and pass the node's own check; the messages are the nodes' own.
"""
from __future__ import annotations

import math
import re
from dataclasses import replace

from ..model import CONVENTIONAL_GAINS, GAIN_LOWER, GAIN_NAMES, GAIN_UPPER, KI_NAMES
from ..model.params import MODEL_FIELDS, PHYSICAL_KEYS, SCENARIO_KEYS, is_ros_standard, split_config
from ..schema import AT_LEAST_ONE, NON_NEGATIVE, POSITIVE, Field, Range
from ..tuning.files import ros_value
from ..scenarios import ScenarioSet
from ..tuning.settings import DEFAULT_INTEGRAL_GATE, DEFAULT_INTEGRAL_LIMIT, MARGIN_FLOORS


#: A node parameter is a field of the one schema.
Spec = Field
#: Most candidates of one lockstep batch (its messages carry 27 doubles a drone per step: 100,000 candidates
#: of a 1,000-scenario set would be 21.6 GB a step).
MAX_BATCH = 100_000


class ModelSpec(Spec):
    """A key of the shared model block: refused in the words the model's own check uses."""

    def refusal(self, name: str, value) -> str:
        kind = 'an integer' if isinstance(self.default, int) else 'a finite number'
        return f'{name} must be {kind} {self.range.words()}, got {value!r}'


_ORDER = 'GAIN_NAMES order: ' + ' '.join(GAIN_NAMES)
_PID_ORDER = _ORDER + ' then ' + ' '.join(KI_NAMES)
_GAIN_RULE = '1 value (all drones) or batch_size values (one per drone), each finite and >= 0'

#: Parameters under this prefix are the scenario set (a ``scenarios:`` mapping of the ``/**`` block).
SCENARIO_PREFIX = 'scenarios.'
#: The shared ``/**`` block every node declares (read-only).
MODEL = {name: ModelSpec(**{k: getattr(f, k) for k in ('default', 'description', 'unit', 'range', 'choices')})
         for name, f in MODEL_FIELDS.items()}

#: Parameters the simulator and the controller both have.
_LOCKSTEP_NODE = {
    'namespace_guard': Spec(3.0, 'seconds after start spent looking for an older node of this kind in the namespace '
                                 'before acting (DDS discovery takes up to 3 s here); 0 only in a namespace nobody '
                                 'can know yet, such as the random one ros_backend makes for itself',
                            constraints='a finite number >= 0', range=NON_NEGATIVE),
    'threads': Spec(1, 'numba threads a step may use (same numbers for any value); more pays only from several hundred '
                       'drones on an otherwise idle machine, and costs when other processes keep CPUs busy',
                    constraints='an integer >= 1', range=AT_LEAST_ONE),
}

#: The slowest pace of simulated time a simulator takes (below it a run only looks stalled).
MIN_REALTIME_FACTOR = 0.01

SIMULATOR = {
    'plant': Spec('model', "the physics behind the lockstep: model (the paper's), mujoco, rotorpy, or a plant a package "
                           'adds (entry points dronetune_ros.plants); its switches are parameters <plant>.<option>',
                  constraints='a plant name'),
    'batch_size': Spec(50, 'candidates per episode (each flies every scenario of the set)', range=Range(1, MAX_BATCH)),
    'command_timeout': Spec(1.0, 'seconds to wait for the command of a step before aborting the episode',
                            read_only=False, range=POSITIVE),
    'realtime_factor': Spec(0.0, 'simulated seconds per wall second; 0 runs as fast as possible; a change applies '
                                 'from the next step',
                            read_only=False, range=NON_NEGATIVE, constraints=f'0 or at least {MIN_REALTIME_FACTOR}'),
    'publish_clock': Spec(True, 'publish the simulated time on clock (/clock in the root namespace, <ns>/clock in one)'),
    'inspect_drone': Spec(0, 'drone published on simulator/odom', constraints='0 <= inspect_drone < batch_size',
                          range=NON_NEGATIVE),
    'objectives': Spec('iae', "metric kinds each episode's result carries: one kind (iae, itae, ise, overshoot, "
                              'settling_time, control_effort, rotor_saturation) or all (the optimiser sets it)',
                       read_only=False, constraints='a kind or all'),
    'visualization_rate': Spec(20.0, 'most poses/markers/state samples per wall second (published only while '
                                     'someone subscribes); 0 turns them off', read_only=False, range=NON_NEGATIVE),
    **_LOCKSTEP_NODE,
}

CONTROLLER = {
    'batch_size': Spec(50, "candidates per state batch (the simulator's batch_size)", range=Range(1, MAX_BATCH)),
    'integral_limit': Spec([float('inf')] * 4, 'anti-windup: limit of each integral term ki * integral (phi, theta, psi '
                       'in rad/s^2, z in m/s^2); inf: none', read_only=False, constraints='4 numbers > 0'),
    'integral_gate': Spec([float('inf')] * 4, 'conditional integration: an axis integrates only while its rate is '
                      'below this (rad/s, m/s for z); inf: always', read_only=False, constraints='4 numbers > 0'),
    **{name: Spec([float(g)], f'PD gain {name}', read_only=False, constraints=_GAIN_RULE)
       for name, g in zip(GAIN_NAMES, CONVENTIONAL_GAINS)},
    **{name: Spec([0.0], f'integral gain {name} (0: PD)', read_only=False, constraints=_GAIN_RULE) for name in KI_NAMES},
    'gains_id': Spec(0.0, 'id of the gain set, echoed in every command (0: set by hand)', read_only=False,
                     constraints='a whole number >= 0', range=NON_NEGATIVE),
    **_LOCKSTEP_NODE,
}

#: The optimiser's own parameters besides the algorithm's and the model's.
OPTIMISER = {
    'algorithm': Spec('aggregate_bbo', 'optimiser (see docs/algorithms.md)'),
    'seed': Spec(1, "seed of the algorithm's random generator", constraints='an integer >= 0', range=NON_NEGATIVE),
    'runs': Spec(1, 'independent runs with seeds seed, seed + 1, ...: a campaign whose candidates share every '
                    'lockstep episode; each run gives what it gives alone', range=AT_LEAST_ONE),
    'lower_bounds': Spec(list(GAIN_LOWER), f'search box, lower ({_ORDER})'),
    'upper_bounds': Spec(list(GAIN_UPPER), f'search box, upper ({_ORDER})'),
    'initial_gains': Spec(list(CONVENTIONAL_GAINS), f'gain sets seeding the first population, 8 values each ({_ORDER})'),
    'initial_gains_file': Spec('', "a flight stack's tuning: a parameter file (.params, .parm, a PX4 log .ulg, a "
                                   "controller's .yaml) whose values of the tuned parameters seed the first population "
                                   'too (the gains on a vehicle now); empty: none'),
    'selection': Spec('knee', 'how the chosen gain set is picked from the front: knee, weighted'),
    'objective': Spec('iae', "each axis's objective over an episode: iae (the paper's), itae, ise, overshoot, "
                             'settling_time, control_effort, rotor_saturation'),
    'aggregate': Spec('mean', 'how an objective is aggregated over the scenario set: mean, worst, cvar'),
    'cvar_alpha': Spec(0.25, 'share of the worst scenarios cvar averages', range=Range(0.0, 1.0, low_open=True)),
    'tune_integral': Spec(False, 'tune the four integral gains too (12 variables; PID with anti-windup)'),
    'integral_limit': Spec(list(DEFAULT_INTEGRAL_LIMIT), 'anti-windup of a PID tuning: limit of each integral '
                                                        'term (rad/s^2, m/s^2 for z)', constraints='4 numbers > 0'),
    'integral_gate': Spec(list(DEFAULT_INTEGRAL_GATE), 'conditional integration of a PID tuning: an axis integrates '
                                                       'only while its rate is below this (rad/s, m/s for z)',
                          constraints='4 numbers > 0'),
    **MARGIN_FLOORS,
    'output_dir': Spec('results', 'results go to <output_dir>/<run_id>/'),
    'run_id': Spec('', 'run directory name (empty: <algorithm>_seed<seed>)'),
    'resume': Spec(False, "continue from the run directory's checkpoint (an error if there is none)"),
    'overwrite': Spec(False, 'replace a run already in the run directory (else starting there is an error)'),
    'backend': Spec('ros', 'ros: episodes on the simulator and controller nodes; inprocess: the model here',
                    constraints='one of ros, inprocess'),
    'episode_timeout': Spec(10.0, 'seconds without word from the simulator (its status on /diagnostics) before a '
                                  'running episode counts as failed', range=POSITIVE),
    'max_retries': Spec(3, 'retries of a failed episode (after 1, 2, 4, ... s) before the run stops',
                        range=NON_NEGATIVE),
    'startup_timeout': Spec(30.0, 'seconds to wait for the simulator and controller at start (and 0.02 s more a '
                                  'scenario of the set, which the simulator draws first), and for their '
                                  'answers before each episode; a start that must compile their kernels takes 30-60 s '
                                  'on 2 cores (the set-up compiles them: python -m dronetune_ros.model.warm after an '
                                  'install or a kernel edit, or raise this)', range=POSITIVE),
    'workers': Spec(1, 'simulator/controller pairs that run the episodes: 1, the pair in this namespace; K > 1, the '
                       'pairs in the namespaces w0 ... w<K-1> under it (on this machine or any of the DDS domain)',
                    range=AT_LEAST_ONE),
    'simulator_node': Spec('simulator', 'name of the simulator node (relative to the namespace, or absolute)'),
    'controller_node': Spec('controller', 'name of the controller node (relative to the namespace, or absolute)'),
    'record': Spec(False, "write each generation's best episode as a rosbag2 bag (MCAP) in the run directory"),
    'launcher': Spec('ros2 run', 'how the run was started, for the hints the node prints',
                     constraints='one of ros2 run, ros2 launch, dronetune tune'),
}
BACKENDS = ('ros', 'inprocess')
LAUNCHERS = ('ros2 run', 'ros2 launch', 'dronetune tune')
#: How to ask for ``resume`` or ``overwrite``, by how the run was started.
_ASK = {'ros2 run': ('the same ros2 run dronetune_ros optimiser command with ', '-p {key}:=true'),
        'ros2 launch': ('the same ros2 launch dronetune_ros tune.launch.py command with ', '{key}:=true'),
        'dronetune tune': ('the same dronetune tune command with ', '--{key}')}


def hint(launcher: str, *keys: str) -> str:
    """A command that asks for one of ``keys`` (resume, overwrite) the way the run was started."""
    command, option = _ASK.get(launcher, _ASK['ros2 run'])
    return command + ' or '.join(option.format(key=key) for key in keys)


def optimiser_table(algorithm: str, tune_integral: bool = False, controller: str = 'luukkonen', tuned=None,
                    params=None) -> dict:
    """The optimiser's parameters when it runs ``algorithm``: the algorithm's own (its aggregation
    weights are the model's ``weights``), then the node's, whose search box and initial gains default
    to the 12 of a PID tuning with ``tune_integral``; with a family's ``controller`` (px4, ardupilot, se3)
    a ``tuned`` list of its parameters (default the family's TUNED) in its ranges, seeded by the vehicle
    ``params``'s defaults. ValueError for an unknown algorithm."""
    from ..controllers import family
    from ..optim import ALGORITHMS
    from ..optim.drone import conventional, default_bounds
    if algorithm not in ALGORITHMS:
        raise ValueError(f"parameter 'algorithm' must be one of {', '.join(ALGORITHMS)}, got {algorithm!r}")
    table = {'algorithm': Spec(OPTIMISER['algorithm'].default, OPTIMISER['algorithm'].description,
                               constraints='one of ' + ', '.join(ALGORITHMS))}
    table.update({name: param for name, param in ALGORITHMS[algorithm].parameter_specs().items() if name != 'weights'})
    table.update({name: spec for name, spec in OPTIMISER.items() if name != 'algorithm'})
    if tune_integral:
        defaults = dict(zip(('lower_bounds', 'upper_bounds'), default_bounds(True)),
                        initial_gains=conventional(True))
        table.update({name: replace(table[name], default=list(value), description=table[name].description.replace(
            _ORDER, _PID_ORDER).replace('8 values', '12 values')) for name, value in defaults.items()})
    stack = family(controller)
    if stack is not None:
        from ..model import QuadrotorParams
        tuning, name = stack.tuning.TUNING, stack.STACK
        tuned = tuple(tuned or tuning.default_tuned)
        table['tuned'] = Spec(list(tuning.default_tuned), f'the {name} parameters a {controller} tuning varies '
                              f'(docs/flight_stacks.md); the others stay at the vehicle\'s {name} defaults',
                              constraints=f'{controller} parameter names')
        order = 'tuned order'
        defaults = dict(zip(('lower_bounds', 'upper_bounds'), tuning.bounds(tuned)),
                        initial_gains=tuning.seeds(tuned, params or QuadrotorParams()))
        words = {'lower_bounds': f'search box, lower ({order}; default {name}\'s minima)',
                 'upper_bounds': f'search box, upper ({order}; default {name}\'s maxima)',
                 'initial_gains': f'gain sets seeding the first population, one value per tuned parameter each '
                                  f'({order}; default the vehicle\'s {name} defaults)'}
        table.update({name: replace(table[name], default=list(value), description=words[name])
                      for name, value in defaults.items()})
    return table


def controller_table(controller: str = 'luukkonen', params=None) -> dict:
    """The controller node's parameters when it flies ``controller``: Luukkonen's gains and anti-windup
    (CONTROLLER), or a flight stack's parameters by their names (PX4's, ArduPilot's), each 1 value (all
    drones) or one per candidate, defaulting to the vehicle ``params``'s defaults."""
    from ..controllers import family
    stack = family(controller)
    if stack is None:
        return CONTROLLER
    from ..model import QuadrotorParams
    table = {k: v for k, v in CONTROLLER.items() if k not in (*GAIN_NAMES, *KI_NAMES, *WINDUP_NAMES)}
    values = stack.parameters.defaults(params or QuadrotorParams(rotor_model=True, torque_input='body'))
    for name, value in zip(stack.parameters.NAMES, values):
        f = stack.parameters.PARAMETERS[name]
        table[name] = Spec([float(value)], f'{stack.STACK} {name}: {f.description}' + (f' ({f.unit})' if f.unit else ''),
                           read_only=False, constraints=f'1 value (all drones) or batch_size values, each {f.range.words()}')
    return table


def stack_gain_error(controller: str, name: str, values, n: int) -> str | None:
    """Why ``values`` cannot be the flight-stack parameter ``name`` (of the family ``controller``) of a batch of
    ``n`` drones, or None if they can."""
    from ..controllers import family
    values = list(values)
    if len(values) not in (1, n):
        return f'{name} has {len(values)} values; expected 1 (all drones) or {n} (one per drone)'
    for i, v in enumerate(values):
        try:
            family(controller).parameters.PARAMETERS[name].check(f'{name}[{i}]', v)
        except ValueError as err:
            return str(err)
    return None


def check_optimiser(values: dict) -> None:
    """The optimiser's own checks beyond types (the run's settings are checked by TuningSettings)."""
    if values.get('backend', 'ros') not in BACKENDS:
        raise ValueError(f"parameter 'backend' must be one of {', '.join(BACKENDS)}, got {values['backend']!r}")
    if values.get('launcher', 'ros2 run') not in LAUNCHERS:
        raise ValueError(f"parameter 'launcher' must be one of {', '.join(LAUNCHERS)}, got {values['launcher']!r}")

#: A list of strings' kind (``tuple``, so that it differs from a list of doubles').
STRINGS = tuple
TYPE_NAMES = {float: 'a double (write 1.0, not 1)', int: 'an integer', bool: 'true or false',
              str: 'a string', list: 'a list of doubles (write 1.0, not 1)', STRINGS: 'a list of strings'}


def kind(value) -> type:
    """The type rcl gives ``value``: ``list`` for doubles, ``STRINGS`` for strings, else the value's."""
    value = ros_value(value)
    if isinstance(value, list):
        return STRINGS if value and all(isinstance(v, str) for v in value) else list
    return type(value)


def type_error(name: str, default, value) -> str | None:
    """Why ``value`` cannot be given to a parameter declared with ``default`` (as rcl types it), or None."""
    want = kind(default)
    ok = (isinstance(value, list) and all(isinstance(v, float) for v in value) if want is list
          else isinstance(value, list) and bool(value) and all(isinstance(v, str) for v in value) if want is STRINGS
          else type(value) is want)
    return None if ok else f'parameter {name!r} must be {TYPE_NAMES[want]}, got {value!r}'


def gain_error(name: str, values, n: int) -> str | None:
    """Why ``values`` cannot be the gain ``name`` of a batch of ``n`` drones, or None if they can."""
    values = list(values)
    if len(values) not in (1, n):
        return f'{name} has {len(values)} values; expected 1 (all drones) or {n} (one per drone)'
    for i, v in enumerate(values):
        if not math.isfinite(v) or v < 0:
            return f'{name}[{i}] = {v!r}: gains must be finite and >= 0'
    return None


def worker_namespaces(workers: int) -> list:
    """The namespaces of ``workers`` simulator/controller pairs, relative to the optimiser's."""
    return [''] if workers <= 1 else [f'w{i}' for i in range(workers)]


#: The controller's anti-windup parameters (4 values each, part of its gain set).
WINDUP_NAMES = ('integral_limit', 'integral_gate')


def windup_error(name: str, values) -> str | None:
    """Why ``values`` cannot be the anti-windup ``name`` (4 numbers > 0, inf for none), or None."""
    values = list(values)
    if len(values) != 4 or not all(v > 0 for v in values):  # NaN fails v > 0
        return f'{name} = {values!r}: must be 4 numbers > 0 (phi, theta, psi, z; inf for none)'
    return None


def check_simulator(values: dict) -> None:
    """The simulator's own checks of its parameters (ValueError naming the first bad one)."""
    from ..model.objectives import KINDS
    factor = values.get('realtime_factor', 0.0)
    if 0 < factor < MIN_REALTIME_FACTOR:
        raise ValueError(f"parameter 'realtime_factor' must be 0 (as fast as possible) or at least "
                         f'{MIN_REALTIME_FACTOR} (a 10 s episode in {10 / MIN_REALTIME_FACTOR / 60:.0f} min), got {factor!r}')
    if values.get('objectives', 'iae') not in (*KINDS, 'all'):
        raise ValueError(f"parameter 'objectives' must be one of {', '.join(KINDS)}, all; got {values['objectives']!r}")
    n, drone = values.get('batch_size', 50), values.get('inspect_drone', 0)
    if not 0 <= drone < n:
        raise ValueError(f"parameter 'inspect_drone' must be in [0, {n}), got {drone}")


def check_controller(values: dict) -> None:
    """The controller's own checks of its parameters (ValueError naming the first bad one)."""
    n = values.get('batch_size', 50)
    from ..controllers import family
    controller = values.get('controller', 'luukkonen')
    stack = family(controller)
    if stack is not None:
        for name in stack.parameters.NAMES:
            reason = stack_gain_error(controller, name, values[name], n) if name in values else None
            if reason:
                raise ValueError(f'parameter {name!r}: {reason}')
        return
    for name in (*GAIN_NAMES, *KI_NAMES):
        reason = gain_error(name, values.get(name, CONTROLLER[name].default), n)
        if reason:
            raise ValueError(f'parameter {name!r}: {reason}')
    for name in WINDUP_NAMES:
        reason = windup_error(name, values.get(name, CONTROLLER[name].default))
        if reason:
            raise ValueError(f'parameter {name!r}: {reason}')


def check_plant(values: dict) -> None:
    """Refuse a simulator block's unknown plant or bad plant option, nested (``rotorpy: {aero: false}``)
    or dotted (``rotorpy.aero: false``), naming it (ValueError)."""
    from ..plants import check_options, options_table
    from ..plants.registry import block_options
    plant = values.get('plant', SIMULATOR['plant'].default)
    if not isinstance(plant, str):
        raise ValueError(f"simulator: parameter 'plant' must be a string, got {plant!r}")
    check_options(plant, options_table(plant), block_options(values, plant))


def check_block(node: str, values: dict, own: dict, check=None) -> None:
    """Refuse what the node would refuse at start: unknown keys, wrong types, bad model or own values."""
    known = {**MODEL, **own}
    groups = ()
    if 'plant' in own:
        from ..plants import names
        check_plant(values)
        groups = names()
    for key, value in values.items():
        if is_ros_standard(key) or key == 'scenarios':
            continue
        if key.split('.', 1)[0] in groups:   # plant options: the running plant's are checked, others' unused
            continue
        if key not in known:
            raise ValueError(f'unknown parameter {key!r} for node {node} (known: {", ".join(sorted(known))})')
        reason = type_error(key, known[key].default, value)
        if reason:
            raise ValueError(f'{node}: {reason}')
        spec = known[key]
        if (key in own and spec.range is not None and isinstance(value, (int, float))   # as rcl refuses a number
                and not spec.range.contains(value)):
            raise ValueError(spec.refusal(key, value))
    params, scenario = split_config({k: v for k, v in values.items() if k in PHYSICAL_KEYS or k in SCENARIO_KEYS},
                                    source=f'{node} parameters')
    ScenarioSet(values.get('scenarios'), params, scenario, source=f'{node} parameters: scenarios')
    if check is not None:
        check(values)


def matches(pattern: str, fqn: str) -> bool:
    """Whether a parameter file's node key matches a fully qualified node name, as rcl matches it:
    ``/**`` any number of namespace levels, ``*`` one, a key without a leading ``/`` is absolute."""
    if not pattern.startswith('/'):
        pattern = '/' + pattern
    regex = ''
    for part in re.split(r'(/\*\*|\*)', pattern):
        regex += {'/**': r'(/[^/]+)*', '*': r'[^/]+'}.get(part, re.escape(part))
    return re.fullmatch(regex, fqn) is not None


_SUMMARIES = {
    'simulator': 'the batch of quadrotors, stepped in lockstep with the controller',
    'controller': "the batched PD/PID law between the simulator's states and its commands",
    'optimiser': 'a tuning: the algorithm, episodes through the simulator and controller, the results',
    'pair': 'the simulator and the controller in one process, stepping on one thread',
}


def help_text(node: str) -> str:
    """What ``<node> --help`` prints: how to run it and every parameter it takes."""
    from ..optim import ALGORITHMS
    tables = {'simulator': SIMULATOR, 'controller': CONTROLLER, 'optimiser': OPTIMISER}
    own = {name: tables[name] for name in ('simulator', 'controller')} if node == 'pair' else {node: tables[node]}

    def rows(table):
        return [f'  {name:<20} {ros_value(spec.default)!r:<26} {spec.described}'
                + (f' [{spec.rule}]' if spec.rule else '') + ('' if spec.read_only else ' (writable)')
                for name, spec in table.items()]
    lines = [f'{node}: {_SUMMARIES[node]} (dronetune_ros).', '',
             f'usage: ros2 run dronetune_ros {node} --ros-args --params-file '
             '$(ros2 pkg prefix --share dronetune_ros)/config/quadrotor.yaml [--params-file FILE] [-p NAME:=VALUE] '
             '[-r __ns:=/NS]']
    for name, table in own.items():
        lines += ['', f'parameters of the {name}' + (f' (its block: /**/{name})' if node == 'pair' else '') + ':',
                  *rows(table)]
    if node == 'optimiser':
        lines += ['', 'plus the parameters of the chosen algorithm (one of ' + ', '.join(ALGORITHMS)
                  + '; see docs/algorithms.md)']
    lines += ['', 'the model, shared by every node (read-only, usually under /** in quadrotor.yaml):', *rows(MODEL),
              '', '-p NAME:=VALUE wins over every parameter file.']
    return '\n'.join(lines)


def markdown(table: dict) -> str:
    """A table of parameters as the docs show it: name, default, unit, rule (range), writable, description."""
    def default(value):
        if value is None:
            return 'from the base scenario'
        value = ros_value(value)
        if isinstance(value, list) and len(value) > 4:
            return f'{len(value)} values'
        text = str(value).lower() if isinstance(value, bool) else repr(value) if value == '' else str(value)
        return f'`{text}`'
    rows = ['| parameter | default | unit | rule | writable | description |', '|---|---|---|---|---|---|']
    rows += [f'| `{name}` | {default(spec.default)} | {spec.unit} | {spec.rule} | {"" if spec.read_only else "yes"} | '
             f'{spec.description} |' for name, spec in table.items()]
    return '\n'.join(rows)


def doc_tables() -> dict:
    """The tables the docs show between ``<!-- parameters NAME -->`` and ``<!-- end parameters -->``:
    the nodes' (docs/ros.md), the scenario keys (docs/robust.md) and each plant's options (docs/plants.md)."""
    from ..plants import names, options_table
    from ..scenarios import SCENARIO_KEYS as SCENARIO_FIELDS
    return {'model': MODEL, 'simulator': SIMULATOR, 'controller': CONTROLLER, 'optimiser': OPTIMISER,
            'scenarios': SCENARIO_FIELDS, **{f'plant {name}': options_table(name) for name in names()
                                             if options_table(name)}}


#: The docs files holding generated tables.
DOC_FILES = ('ros.md', 'robust.md', 'plants.md')


def render_docs(text: str) -> str:
    """``text`` with every generated parameter table rewritten from the schema (the only source)."""
    tables = doc_tables()

    def table(match):
        return f'{match.group(1)}\n{markdown(tables[match.group(2)])}\n{match.group(3)}'
    return re.sub(r'(<!-- parameters ([\w ]+): generated from the schema by scripts/docs_tables.py -->)\n.*?\n?'
                  r'(<!-- end parameters -->)', table, text, flags=re.S)
