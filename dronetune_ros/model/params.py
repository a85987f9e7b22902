"""Physical parameters and the episode scenario, with validation and YAML loading.

The defaults are the paper's simulation table (m, g, l, I, A) and Luukkonen's rotor constants.
A parameter file is a ROS 2 parameter file whose ``/**: ros__parameters`` block holds the keys
shared by the simulator and controller nodes (or a plain mapping of those keys).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import yaml

from ..schema import NON_NEGATIVE, POSITIVE, Field, Range
from ..vehicles import load_vehicle

GAIN_NAMES = ('kp_phi', 'kd_phi', 'kp_theta', 'kd_theta', 'kp_psi', 'kd_psi', 'kp_z', 'kd_z')
KI_NAMES = ('ki_phi', 'ki_theta', 'ki_psi', 'ki_z')
OBJECTIVE_NAMES = ('phi', 'theta', 'psi', 'z')
STATE_NAMES = ('x', 'y', 'z', 'vx', 'vy', 'vz', 'phi', 'theta', 'psi', 'dphi', 'dtheta', 'dpsi')
COMMAND_NAMES = ('thrust', 'tau_phi', 'tau_theta', 'tau_psi')

#: The paper's conventional (Luukkonen) gains, in GAIN_NAMES order.
CONVENTIONAL_GAINS = np.array([6.0, 1.75, 6.0, 1.75, 6.0, 1.75, 1.5, 2.5])
#: The paper's search bounds, in GAIN_NAMES order.
GAIN_LOWER = np.zeros(8)
GAIN_UPPER = np.array([20.0, 10.0, 10.0, 10.0, 10.0, 10.0, 3.0, 3.0])

#: How the controller's torques act on the body (``QuadrotorParams.torque_input``).
TORQUE_INPUTS = ('euler', 'body')
#: The control laws that fly an episode (``Scenario.controller``): the paper's, PX4's cascade, ArduCopter's.
CONTROLLERS = ('luukkonen', 'px4', 'ardupilot', 'se3')
#: The controllers with an outer position loop, which fly missions (``missions/``).
POSITION_LOOPS = ('px4', 'ardupilot', 'se3')
#: ROS parameters every node takes without declaring them itself (rclpy's), so they may stand in a
#: ``/**`` block; with them, any ``qos_overrides.`` key (rclpy's QoS overrides).
ROS_STANDARD_KEYS = frozenset({'use_sim_time', 'start_type_description_service'})
#: Longest episode a scenario may ask for, and most control steps (a sane bound on a run's work).
MAX_DURATION = 3600.0
MAX_STEPS = 100_000_000
#: Most RK4 steps per control step (10 us steps at the paper's 10 ms).
MAX_SUBSTEPS = 1000


def _key(default, description: str, unit: str = '', range: Range | None = None, choices: tuple = ()):
    """A model key: a dataclass field whose metadata is its schema :class:`~dronetune_ros.schema.Field`
    (the range of each element, for a list), so that the key is declared once, here."""
    return field(default=default, metadata={'schema': Field(default, description, unit, range, choices)})


class RclLoader(yaml.SafeLoader):
    """YAML as rcl reads a parameter file: a plain scalar that C's strtod reads (``1e3``, ``1.0e3``)
    is a double, where YAML 1.1 would make it a string."""


RclLoader.add_implicit_resolver('tag:yaml.org,2002:float',
                                 re.compile(r'^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)[eE][-+]?[0-9]+$'),
                                 list('-+0123456789.'))


def _number(name: str, value, rng: Range | None = None) -> float:
    """``value`` as a finite float (booleans and strings are not numbers) in ``rng`` if given, else a ValueError
    naming it (the message is built only then: every vehicle built runs these checks)."""
    number = math.nan
    if not isinstance(value, (bool, np.bool_, str, bytes)):
        try:
            number = float(value)
        except (TypeError, ValueError):
            pass
    if not math.isfinite(number) or (rng is not None and not rng.contains(number)):
        condition = '' if rng is None else ' ' + rng.words()
        raise ValueError(f'{name} must be a finite number{condition}, got {number if math.isfinite(number) else value!r}')
    return number


def _ranged(name: str, value, rng: Range | None = None) -> float:
    """``value`` as a finite float in ``rng`` (default: the range of model key ``name``), else a ValueError."""
    return _number(name, value, MODEL_FIELDS[name.split('[')[0]].range if rng is None else rng)


def _finite(name: str, value) -> float:
    return _number(name, value)


def _vector(name: str, value, length: int, check=_finite) -> tuple:
    """A list of ``length`` numbers, each validated by ``check``, as a tuple of floats."""
    if isinstance(value, (str, bytes)) or not hasattr(value, '__len__') or len(value) != length:
        raise ValueError(f'{name} must be a list of {length} numbers, got {value!r}')
    return tuple(check(f'{name}[{i}]', v) for i, v in enumerate(value))


@dataclass(frozen=True)
class QuadrotorParams:
    """Rigid-body and actuator constants (SI units).

    ``torque_input`` says what the torques of a command are: ``euler`` (the paper's, after
    Luukkonen) applies them as the generalised forces on the Euler angles; ``body`` as torques about
    the body axes, the Newton-Euler rigid body that MuJoCo and RotorPy integrate. They differ once
    the drone is tilted (W(eta) != I): 15-23 % on F_phi and F_psi at the paper's -0.7 rad start.
    """

    mass: float = _key(0.468, 'drone mass m', 'kg', POSITIVE)
    gravity: float = _key(9.81, 'gravitational acceleration g', 'm/s^2', NON_NEGATIVE)
    arm_length: float = _key(0.225, 'rotor to centre of mass l', 'm', POSITIVE)
    inertia: tuple = _key((4.856e-3, 4.856e-3, 8.801e-3), 'Ixx Iyy Izz', 'kg m^2', POSITIVE)
    drag: tuple = _key((0.25, 0.25, 0.25), 'drag coefficients Ax Ay Az', 'kg/s', NON_NEGATIVE)
    rotor_model: bool = _key(False, 'map thrust and torques through rotor speeds with limits')
    thrust_coefficient: float = _key(2.980e-6, 'rotor thrust coefficient k', 'N s^2', POSITIVE)
    torque_coefficient: float = _key(1.140e-7, 'rotor drag torque coefficient b', 'N m s^2', POSITIVE)
    rotor_speed_min: float = _key(0.0, 'rotor speed lower limit', 'rad/s', NON_NEGATIVE)
    rotor_speed_max: float = _key(1000.0, 'rotor speed upper limit', 'rad/s', POSITIVE)
    torque_input: str = _key('euler', "what the torques act on: euler (generalised forces on the Euler angles, the "
                                      "paper's) or body", choices=TORQUE_INPUTS)
    vehicle: str = _key('paper', 'the vehicle the physical keys come from: a preset (dronetune vehicles) or a '
                                 'vehicle file; keys given beside it override its figures')
    rotors: tuple = _key((), "rotor layout x y spin per rotor (body frame FLU, m; spin +1 ccw, -1 cw seen from "
                             "above); empty: the paper's + layout of arm_length", 'm')

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, 'mass', _ranged('mass', self.mass))
        set_(self, 'gravity', _ranged('gravity', self.gravity))
        set_(self, 'arm_length', _ranged('arm_length', self.arm_length))
        set_(self, 'inertia', _vector('inertia', self.inertia, 3, _ranged))
        set_(self, 'drag', _vector('drag', self.drag, 3, _ranged))
        if not isinstance(self.rotor_model, (bool, np.bool_)):
            raise ValueError(f'rotor_model must be true or false, got {self.rotor_model!r}')
        set_(self, 'thrust_coefficient', _ranged('thrust_coefficient', self.thrust_coefficient))
        set_(self, 'torque_coefficient', _ranged('torque_coefficient', self.torque_coefficient))
        set_(self, 'rotor_speed_min', _ranged('rotor_speed_min', self.rotor_speed_min))
        set_(self, 'rotor_speed_max', _ranged('rotor_speed_max', self.rotor_speed_max))
        if self.rotor_speed_max <= self.rotor_speed_min:
            raise ValueError(f'rotor_speed_max ({self.rotor_speed_max}) must exceed '
                             f'rotor_speed_min ({self.rotor_speed_min})')
        if self.torque_input not in TORQUE_INPUTS:
            raise ValueError(f'torque_input must be one of {", ".join(TORQUE_INPUTS)}, got {self.torque_input!r}')
        if not isinstance(self.vehicle, str) or not self.vehicle:
            raise ValueError(f'vehicle must be a preset name or a vehicle file, got {self.vehicle!r}')
        rotors = () if self.rotors is None else self.rotors
        if len(rotors) not in (0, 12):
            raise ValueError(f'rotors must be empty or 12 numbers (x y spin of 4 rotors), got {self.rotors!r}')
        rotors = _vector('rotors', rotors, len(rotors))
        if any(s not in (-1.0, 1.0) for s in rotors[2::3]):
            raise ValueError(f'rotors: each spin must be +1 (ccw) or -1 (cw), got {list(rotors[2::3])}')
        set_(self, 'rotors', rotors)


@dataclass(frozen=True)
class Scenario:
    """One episode: start state, reference, timing, divergence limits, and the control law that flies it.

    ``reference`` is (phi_d, theta_d, psi_d, z_d); reference rates are zero. A drone whose tilt
    reaches ``max_tilt``, whose yaw error exceeds ``max_yaw_error``, whose distance from the
    reference point exceeds ``max_distance`` or whose state stops being finite has diverged.
    """

    dt: float = _key(0.01, 'control period (the command is held over each step)', 's', POSITIVE)
    duration: float = _key(10.0, 'episode length (a whole number of steps)', 's',
                           Range(0.0, MAX_DURATION, low_open=True))
    substeps: int = _key(1, 'RK4 steps per control step', range=Range(1, MAX_SUBSTEPS))
    initial_position: tuple = _key((0.0, 0.0, -1.0), 'start position x y z', 'm')
    initial_attitude: tuple = _key((-0.7, -0.7, -0.7), 'start attitude phi theta psi', 'rad')
    reference: tuple = _key((0.0, 0.0, 0.0, 0.0), 'reference phi_d theta_d psi_d z_d')
    weights: tuple = _key((1.0, 1.0, 1.0, 1.0), 'aggregated cost weights (phi theta psi z)', range=NON_NEGATIVE)
    # max_tilt stays below pi/2, the 1/cos singularity of the Euler angles.
    max_tilt: float = _key(1.4, 'divergence: |phi| or |theta| reaching this', 'rad',
                           Range(0.0, math.pi / 2, True, True))
    max_yaw_error: float = _key(2.0 * math.pi, 'divergence: yaw error beyond this', 'rad', POSITIVE)
    max_distance: float = _key(50.0, 'divergence: distance from the reference beyond this', 'm', POSITIVE)
    controller: str = _key('luukkonen', "the control law: luukkonen (the paper's PD/PID), px4 (PX4's attitude, rate "
                                        "and altitude cascade), ardupilot (ArduCopter's), docs/flight_stacks.md, or "
                                        "se3 (the geometric SE(3) tracking controller), docs/missions.md",
                           choices=CONTROLLERS)

    def __post_init__(self):
        set_ = object.__setattr__
        if self.controller not in CONTROLLERS:
            raise ValueError(f'controller must be one of {", ".join(CONTROLLERS)}, got {self.controller!r}')
        set_(self, 'dt', _ranged('dt', self.dt))
        set_(self, 'duration', _ranged('duration', self.duration))
        steps = self.duration / self.dt
        if steps > MAX_STEPS:
            raise ValueError(f'duration {self.duration} with dt {self.dt} is {steps:.3g} steps; at most {MAX_STEPS:,}')
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
            raise ValueError(f'duration {self.duration} is not a whole number of steps of dt {self.dt}')
        if not isinstance(self.substeps, (int, np.integer)) or isinstance(self.substeps, bool) or \
                not MODEL_FIELDS['substeps'].range.contains(self.substeps):
            raise ValueError(f"substeps must be an integer {MODEL_FIELDS['substeps'].range.words()}, "
                             f"got {self.substeps!r}")
        set_(self, 'substeps', int(self.substeps))
        set_(self, 'initial_position', _vector('initial_position', self.initial_position, 3))
        set_(self, 'initial_attitude', _vector('initial_attitude', self.initial_attitude, 3))
        set_(self, 'reference', _vector('reference', self.reference, 4))
        set_(self, 'weights', _vector('weights', self.weights, 4, _ranged))
        set_(self, 'max_tilt', _ranged('max_tilt', self.max_tilt))
        set_(self, 'max_yaw_error', _ranged('max_yaw_error', self.max_yaw_error))
        set_(self, 'max_distance', _ranged('max_distance', self.max_distance))
        # A drone that starts inside the divergence limits has every sampled error below the
        # penalty scale, which is what makes the divergence penalty worse than any stable drone.
        if abs(self.initial_attitude[0]) >= self.max_tilt or abs(self.initial_attitude[1]) >= self.max_tilt:
            raise ValueError(f'initial_attitude {self.initial_attitude} starts beyond max_tilt {self.max_tilt}')
        if abs(self.initial_attitude[2] - self.reference[2]) > self.max_yaw_error:
            raise ValueError(f'initial yaw {self.initial_attitude[2]} is farther than max_yaw_error '
                             f'{self.max_yaw_error} from the reference {self.reference[2]}')
        x, y, z = self.initial_position
        if math.hypot(x, y, z - self.reference[3]) > self.max_distance:
            raise ValueError(f'initial_position {self.initial_position} is farther than max_distance '
                             f'{self.max_distance} from the reference')

    @property
    def steps(self) -> int:
        """Number of control steps in one episode."""
        return int(round(self.duration / self.dt))

    def initial_state(self) -> np.ndarray:
        """The 12-element start state: position, zero velocity, attitude, zero rates."""
        s = np.zeros(12)
        s[0:3] = self.initial_position
        s[6:9] = self.initial_attitude
        return s


PHYSICAL_KEYS = tuple(f.name for f in fields(QuadrotorParams))
SCENARIO_KEYS = tuple(f.name for f in fields(Scenario))
#: Every key of the shared ``/**`` model block: its schema field (default, description, unit, range).
MODEL_FIELDS = {f.name: f.metadata['schema'] for f in fields(QuadrotorParams) + fields(Scenario)}


def is_ros_standard(key: str) -> bool:
    """Whether ``key`` is a parameter of ROS's own, not ours (:data:`ROS_STANDARD_KEYS`, QoS overrides)."""
    return key in ROS_STANDARD_KEYS or key.startswith('qos_overrides.')


def vehicle_keys(mapping: dict) -> dict:
    """The physical keys of the mapping's ``vehicle`` (a preset or a vehicle file; none: {}), which the
    mapping's own physical keys override; ValueError naming a bad vehicle or vehicle file key."""
    if 'vehicle' not in mapping:
        return {}
    return load_vehicle(mapping['vehicle']).model_keys()


def with_vehicle(params: QuadrotorParams, vehicle: str | None, given=()) -> QuadrotorParams:
    """``params`` with the figures of ``vehicle`` (a preset or a vehicle file; None: ``params`` as they are),
    except the keys ``given`` explicitly by the parameter files, which win as they do beside a
    ``vehicle`` key: what ``--vehicle`` does."""
    if vehicle is None:
        return params
    return replace(params, **{k: v for k, v in vehicle_keys({'vehicle': vehicle}).items() if k == 'vehicle' or k not in given})


def split_config(mapping: dict, source: str = 'parameters',
                 figures: dict | None = None) -> tuple[QuadrotorParams, Scenario]:
    """Build (params, scenario) from a flat mapping of known keys; unknown keys are an error. A
    ``vehicle`` supplies the physical keys the mapping does not give (``figures``: its keys, where the
    caller has read the vehicle already)."""
    if not isinstance(mapping, dict):
        raise ValueError(f'{source}: expected a mapping of parameters, got {mapping!r}')
    try:
        vehicle = vehicle_keys(mapping) if figures is None else figures
    except ValueError as err:
        raise ValueError(f'{source}: {err}') from None
    physical, scenario = dict(vehicle), {}
    for key, value in mapping.items():
        if key in PHYSICAL_KEYS:
            physical[key] = value
        elif key in SCENARIO_KEYS:
            scenario[key] = value
        elif not is_ros_standard(key):
            raise ValueError(f'{source}: unknown parameter {key!r}')
    try:
        return QuadrotorParams(**physical), Scenario(**scenario)
    except ValueError as err:
        raise ValueError(f'{source}: {err}') from None


#: The largest parameter file read (a thousand-scenario set with every key explicit is some 2 MB) and the
#: deepest nesting of its flow collections and blocks (a set's file nests 6 deep): beyond them a file is
#: refused before it is parsed, so a hostile one costs neither memory nor a RecursionError.
MAX_FILE_BYTES = 16 * 2 ** 20
MAX_DEPTH = 64


def _nesting(text: str) -> int:
    """An upper bound of a YAML text's nesting: its deepest run of open brackets, or of indentation levels
    (each at least one space), whichever is deeper."""
    deepest = depth = 0
    for char in text:
        if char in '[{':
            depth += 1
            deepest = max(deepest, depth)
        elif char in ']}':
            depth = max(depth - 1, 0)
    indent = max((len(line) - len(line.lstrip(' ')) for line in text.splitlines() if line.strip()), default=0)
    return max(deepest, indent // 2 if indent else 0)


def read_param_file(path: str | Path, strict: bool = False) -> dict:
    """Parse a ROS 2 parameter file into ``{node_name: {param: value}}``, typed as rcl types it.

    A plain mapping without ``ros__parameters`` is read as the ``/**`` block, unless ``strict``
    (a file for the nodes, which rcl would refuse).
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ValueError(f'{path}: {size:,} bytes; a parameter file is at most {MAX_FILE_BYTES:,}')
        text = path.read_text()
        depth = _nesting(text)
        if depth > MAX_DEPTH:
            raise ValueError(f'{path}: nested {depth} deep; a parameter file nests at most {MAX_DEPTH} deep')
        data = yaml.load(text, Loader=RclLoader)
    except OSError as err:
        raise ValueError(f'cannot read parameter file {str(path)!r}: {err.strerror}') from None
    except UnicodeDecodeError as err:
        raise ValueError(f'{path}: not a text file (byte {err.start} is not UTF-8)') from None
    except yaml.YAMLError as err:
        mark = getattr(err, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark is not None else ''
        what = ' '.join(str(getattr(err, 'problem', None) or err).split())  # one line for the CLI
        raise ValueError(f'{path}: malformed YAML{where}: {what}') from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError(f'{path}: expected a mapping at the top level, got {type(data).__name__}')
    if not any(isinstance(v, dict) and 'ros__parameters' in v for v in data.values()):
        if strict:
            raise ValueError(f'{path}: not a ROS 2 parameter file: no block holds ros__parameters '
                             '(write "/**:\\n  ros__parameters:\\n    key: value")')
        return {'/**': data}
    blocks = {}
    for node, body in data.items():
        if not isinstance(body, dict) or set(body) != {'ros__parameters'}:
            raise ValueError(f'{path}: block {node!r} must hold exactly one key, ros__parameters')
        params = body['ros__parameters'] or {}
        if not isinstance(params, dict):
            raise ValueError(f'{path}: {node}.ros__parameters must be a mapping')
        blocks[str(node)] = params
    return blocks


def default_params_file() -> Path:
    """``config/quadrotor.yaml``: from the source tree, else from the installed share directory."""
    here = Path(__file__).resolve().parents[2] / 'config' / 'quadrotor.yaml'
    if here.exists():
        return here
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('dronetune_ros')) / 'config' / 'quadrotor.yaml'
    except Exception:  # noqa: BLE001 - no ament index: fall back to the built-in defaults
        return here


def load_config(path: str | Path | None = None) -> tuple[QuadrotorParams, Scenario]:
    """Read the shared ``/**`` block of a parameter file (default: the paper's table): its vehicle and base
    scenario (a ``scenarios`` block, a set drawn around that base, is left to ``ScenarioSet``)."""
    path = default_params_file() if path is None else Path(path)
    if not path.exists() and path == default_params_file():
        return QuadrotorParams(), Scenario()
    model = read_param_file(path).get('/**', {})
    return split_config({k: v for k, v in model.items() if k != 'scenarios'}, source=str(path))


def with_overrides(scenario: Scenario, **changes) -> Scenario:
    """A validated copy of ``scenario`` with some fields changed."""
    return replace(scenario, **changes)


__all__ = [
    'CONTROLLERS', 'GAIN_NAMES', 'KI_NAMES', 'OBJECTIVE_NAMES', 'STATE_NAMES', 'COMMAND_NAMES', 'TORQUE_INPUTS',
    'CONVENTIONAL_GAINS', 'GAIN_LOWER', 'GAIN_UPPER', 'QuadrotorParams', 'Scenario',
    'MODEL_FIELDS', 'PHYSICAL_KEYS', 'SCENARIO_KEYS', 'split_config', 'vehicle_keys', 'with_vehicle', 'read_param_file', 'default_params_file',
    'load_config', 'with_overrides',
]
