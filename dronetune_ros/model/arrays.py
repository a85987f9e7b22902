"""The kernel's packed inputs: parameter vectors and the per-scenario arrays of a batch of episodes."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import kernel, reference
from ..vehicles import allocation
from .kernel import NOISE_CHANNELS, NP
from .params import QuadrotorParams, Scenario

#: Settling band (phi, theta, psi in rad, z in m) and final window (s) when nothing else is said.
DEFAULT_BAND = (0.02, 0.02, 0.02, 0.05)
DEFAULT_FINAL_WINDOW = 1.0


def reference_rows(setpoints) -> np.ndarray:
    """Reference rows [..., NR] of attitude and altitude setpoints [..., 4] (phi_d, theta_d, psi_d, z_d): no
    mission, the tangent (1, 0). Any other width is returned as it is (rows already, or the caller's error)."""
    setpoints = np.asarray(setpoints, dtype=float)
    if setpoints.shape[-1:] != (4,):
        return setpoints
    out = np.zeros(setpoints.shape[:-1] + (reference.NR,))
    out[..., :4] = setpoints
    out[..., reference.TX] = 1.0
    return out


def pack_params(params: QuadrotorParams, mixer: QuadrotorParams | None = None, motor_time_constant: float = 0.0,
                substep: float = 1.0, torque_priority: bool = False) -> np.ndarray:
    """The kernel's parameter vector P of ``params``.

    ``mixer`` (default: ``params``) supplies the mixer's k, b, l: a real mixer is built from the
    nominal constants, whatever the true ones are. A motor time constant > 0 turns on the
    first-order rotor lag, its decay precomputed for a substep of ``substep`` seconds.
    ``torque_priority`` desaturates the rotor commands keeping the torques (else each is clipped).
    """
    mixer = mixer or params
    lag = motor_time_constant > 0.0
    values = {'MASS': params.mass, 'GRAVITY': params.gravity, **dict(zip(('IXX', 'IYY', 'IZZ'), params.inertia)),
              **dict(zip(('DRAG_X', 'DRAG_Y', 'DRAG_Z'), params.drag)), 'ARM': params.arm_length,
              'THRUST_K': params.thrust_coefficient, 'TORQUE_K': params.torque_coefficient,
              'W_MIN': params.rotor_speed_min, 'W_MAX': params.rotor_speed_max,
              'ROTOR_ON': 1.0 if params.rotor_model else 0.0,
              **{f'{axis}_M': a / params.mass for axis, a in zip(('DRAG_X', 'DRAG_Y', 'DRAG_Z'), params.drag)},
              **{f'INV_{axis}': 1.0 / i for axis, i in zip(('IXX', 'IYY', 'IZZ'), params.inertia)},
              'MIXER_K': mixer.thrust_coefficient, 'MIXER_B': mixer.torque_coefficient, 'MIXER_L': mixer.arm_length,
              'MOTOR_LAG': 1.0 if lag else 0.0,
              'MOTOR_DECAY': math.exp(-substep / motor_time_constant) if lag else 0.0,
              'MOTOR_DECAY_HALF': math.exp(-0.5 * substep / motor_time_constant) if lag else 0.0,
              'TORQUE_PRIORITY': 1.0 if torque_priority else 0.0,
              'TORQUE_BODY': 1.0 if params.torque_input == 'body' else 0.0,
              **_allocation(params, mixer)}
    return np.array([values[name] for name in kernel.PARAMS])


def _allocation(params: QuadrotorParams, mixer: QuadrotorParams) -> dict:
    """GEOMETRIC and the true, nominal and mixer matrices, for a layout other than the paper's ``+`` (zeros
    otherwise: the ``+`` path needs none)."""
    names = [f'{m}_{i}{j}' for m in ('ALLOC', 'NOMINAL', 'MIX') for i in range(4) for j in range(4)]
    if not params.rotors and not mixer.rotors:
        return dict.fromkeys(['GEOMETRIC', *names], 0.0)
    true = allocation.matrix(params.rotors or allocation.plus_layout(params.arm_length), params.thrust_coefficient,
                             params.torque_coefficient)
    nominal = allocation.matrix(mixer.rotors or allocation.plus_layout(mixer.arm_length), mixer.thrust_coefficient,
                                mixer.torque_coefficient)
    return {'GEOMETRIC': 1.0, **dict(zip(names, np.concatenate([true.ravel(), nominal.ravel(),
                                                                  allocation.mixer(nominal).ravel()])))}


def unpack_params(P: np.ndarray, substep: float) -> dict:
    """The physical values of a packed vector (a scenario's true plant, for a simulator of its own):
    mass, gravity, inertia, drag, arm_length, thrust/torque_coefficient, rotor_speed_min/max,
    rotor_model, motor_time_constant (0: no lag; ``substep`` is the one it was packed for),
    torque_priority, torque_input and rotors (empty: the ``+`` layout)."""
    v = dict(zip(kernel.PARAMS, (float(x) for x in P)))
    decay = v['MOTOR_DECAY']
    return {'mass': v['MASS'], 'gravity': v['GRAVITY'], 'inertia': (v['IXX'], v['IYY'], v['IZZ']),
            'drag': (v['DRAG_X'], v['DRAG_Y'], v['DRAG_Z']), 'arm_length': v['ARM'],
            'thrust_coefficient': v['THRUST_K'], 'torque_coefficient': v['TORQUE_K'],
            'rotor_speed_min': v['W_MIN'], 'rotor_speed_max': v['W_MAX'], 'rotor_model': bool(v['ROTOR_ON']),
            'motor_time_constant': -substep / math.log(decay) if v['MOTOR_LAG'] and decay > 0.0 else 0.0,
            'torque_priority': bool(v['TORQUE_PRIORITY']),
            'torque_input': 'body' if v['TORQUE_BODY'] else 'euler',
            'rotors': _rotors(v) if v['GEOMETRIC'] else ()}


def _rotors(v: dict) -> tuple:
    """The flat rotor layout (x y spin per rotor) of a packed true allocation matrix."""
    k, b = v['THRUST_K'], v['TORQUE_K']
    return tuple(x for i in range(4) for x in (-v[f'ALLOC_2{i}'] / k, v[f'ALLOC_1{i}'] / k, -v[f'ALLOC_3{i}'] / b))


def pack_limits(scenario: Scenario) -> np.ndarray:
    """The kernel's divergence limits (also the penalty scale L)."""
    return np.array([scenario.max_tilt, scenario.max_yaw_error, scenario.max_distance])


def pack_objective(params: QuadrotorParams, scenario: Scenario, band=DEFAULT_BAND,
                   final_window: float = DEFAULT_FINAL_WINDOW) -> np.ndarray:
    """The objectives' constants: settling band, 1 / authority per axis, hover thrust, first final sample.

    Authority (nominal): l k w_max^2 for roll and pitch, 2 b w_max^2 for yaw, the hover thrust m g for z.
    """
    w2 = params.rotor_speed_max ** 2
    roll = params.arm_length * params.thrust_coefficient * w2
    hover = params.mass * params.gravity
    first = scenario.steps - int(round(final_window / scenario.dt))
    return np.array([*band, 1.0 / roll, 1.0 / roll, 1.0 / (2.0 * params.torque_coefficient * w2), 1.0 / hover,
                     hover, float(first)])


@dataclass(frozen=True, eq=False)
class ScenarioArrays:
    """Everything the kernel needs for S scenarios sharing timing and limits (one row each).

    ``params`` and ``scenario`` are the nominal model and the base scenario (timing, limits, cost
    weights); the controller sees only ``params``. Per scenario: start state, reference row per step
    boundary [S, K + 1, NR] (``reference.py``; setpoints [S, K + 1, 4] are taken as rows without a mission),
    the plant's true parameters [S, NP], wind per step [S, K, 3], sensor
    noise per step [S, K, 8] (NOISE_CHANNELS order), and measurement and actuation delays in
    steps [S, 2]. Built by :meth:`nominal` for one scenario, or by a ``scenarios.ScenarioSet``.
    """

    params: QuadrotorParams
    scenario: Scenario
    initial_states: np.ndarray
    references: np.ndarray
    plant: np.ndarray
    wind: np.ndarray
    noise: np.ndarray
    delays: np.ndarray
    band: tuple = DEFAULT_BAND
    final_window: float = DEFAULT_FINAL_WINDOW
    labels: tuple = ()
    controller: np.ndarray = field(init=False)
    limits: np.ndarray = field(init=False)
    objective: np.ndarray = field(init=False)

    def __post_init__(self):
        set_ = object.__setattr__
        n, steps = len(self.initial_states), self.scenario.steps
        if np.shape(self.references)[-1:] == (4,):   # attitude and altitude setpoints alone
            set_(self, 'references', reference_rows(self.references))
        shapes = {'initial_states': (n, 12), 'references': (n, steps + 1, reference.NR), 'plant': (n, NP),
                  'wind': (n, steps, 3), 'noise': (n, steps, len(NOISE_CHANNELS)), 'delays': (n, 2)}
        for name, shape in shapes.items():
            value = getattr(self, name)
            if value.shape != shape:
                raise ValueError(f'ScenarioArrays.{name} must have shape {shape}, got {value.shape}')
            dtype = np.int64 if name == 'delays' else np.float64
            set_(self, name, np.ascontiguousarray(value, dtype=dtype))
        if n < 1:
            raise ValueError('ScenarioArrays needs at least one scenario')
        if (self.delays < 0).any():
            raise ValueError('delays must be >= 0 steps')
        if not self.labels:
            set_(self, 'labels', tuple(f'scenario {j}' for j in range(n)))
        set_(self, 'controller', pack_params(self.params))
        set_(self, 'limits', pack_limits(self.scenario))
        set_(self, 'objective', pack_objective(self.params, self.scenario, self.band, self.final_window))

    @classmethod
    def nominal(cls, params: QuadrotorParams, scenario: Scenario, **options) -> 'ScenarioArrays':
        """The one ideal scenario: exact model, constant reference, no wind, noise or delay."""
        steps = scenario.steps
        return cls(params, scenario, scenario.initial_state()[None, :],
                   np.tile(reference_rows(scenario.reference), (1, steps + 1, 1)), pack_params(params)[None, :],
                   np.zeros((1, steps, 3)), np.zeros((1, steps, len(NOISE_CHANNELS))), np.zeros((1, 2), np.int64),
                   labels=('nominal',), **options)

    def __len__(self) -> int:
        return len(self.initial_states)

    @property
    def plain(self) -> bool:
        """Whether no scenario has a disturbance: wind, sensors' noise or bias, a delay, the rotor model, or a
        mission (such a batch may fly ``kernel.plain_rollout_kernel``)."""
        return not (self.wind.any() or self.noise.any() or self.delays.any()
                    or self.plant[:, kernel.ROTOR_ON].any() or self.references[..., reference.MISSION].any())

    @property
    def max_delays(self) -> tuple:
        """(measurement, actuation): the longest delays in steps."""
        return int(self.delays[:, 0].max()), int(self.delays[:, 1].max())
