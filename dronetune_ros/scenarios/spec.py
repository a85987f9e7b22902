"""Scenario sets: the ``scenarios`` block of a parameter file, validated, and the scenarios it describes.

A set shares the model block's timing and divergence limits (``dt``, ``duration``, ``substeps``,
``max_*``) and describes each scenario by the keys of ``SCENARIO_KEYS``: a start state, a
reference profile, parameter uncertainty (factors on the nominal values, which only the plant
sees), wind, sensor noise, delays and motor lag; ``mixer`` says how the rotor limits are met for the
whole set. A key is a number (every scenario gets it) or
``[low, high]`` (each scenario draws it uniformly); keys of three components (``inertia``,
``initial_attitude``, ...) also take three numbers. Absent keys are off: the base scenario's start
and reference, exact parameters, still air, perfect sensors, no delay.

Scenarios are drawn from distributions (``n_scenarios`` of them) or listed under ``explicit``
(named entries whose keys override the top-level ones). Scenario j draws from generators seeded
with ``[seed, j, stream]``: the same set gives the same scenarios on every path and in any
chunking, and changing one key's range leaves every other draw as it was. The block is plain
ROS parameter data (numbers, strings, arrays, nested names), so a node can read it as
``scenarios.*`` parameters (see :func:`nest`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..model import (OBJECTIVE_NAMES, QuadrotorParams, Scenario, ScenarioArrays, load_config, read_param_file,
                     split_config)
from ..missions import MAX_WAYPOINTS, MISSIONS, Mission
from ..model.params import POSITION_LOOPS, default_params_file
from ..model.arrays import DEFAULT_BAND, DEFAULT_FINAL_WINDOW, pack_params, reference_rows
from ..schema import NON_NEGATIVE, POSITIVE, Field, Range
from . import signals

#: A set's largest size: scenarios, and scenarios x control steps (its arrays hold the reference rows, noise and
#: wind of every step, 26 doubles: 5e7 steps are 10 GB of this machine's 23), and the most gusts a scenario
#: draws.
MAX_SCENARIOS, MAX_SCENARIO_STEPS, MAX_GUSTS = 100_000, 50_000_000, 100

#: Profiles of the reference, by name: the attitude and altitude ones, then the missions (``missions/``), which a
#: set does not mix with them (their objectives' axes differ: along- and cross-track in m for phi and theta).
ATTITUDE_PROFILES = ('hover', 'altitude_step', 'yaw_step', 'roll_doublet', 'pitch_doublet')
PROFILES = ATTITUDE_PROFILES + MISSIONS
#: A mission set's success band when it names none (along-track, cross-track in m, psi in rad, z in m).
MISSION_BAND = (0.5, 0.5, 0.2, 0.5)
#: The objectives' axes on a mission.
MISSION_AXES = ('along', 'cross', 'psi', 'z')
#: Longest delay a scenario may have, in control steps.
MAX_DELAY = 100
_TWO_PI = (0.0, 2.0 * math.pi)

#: Per-scenario keys in drawing order, each a field of the one schema: a number, three numbers
#: (``length=3``) or an integer count (an int default), fixed or drawn from ``[low, high]``; a default
#: of None comes from the base scenario, a (low, high) default is drawn from that range.
SCENARIO_KEYS = {
    'initial_attitude': Field(None, 'start attitude phi theta psi', unit='rad', length=3),
    'initial_altitude': Field(None, 'start altitude error z(0) - z_d(0)', unit='m'),
    'initial_velocity': Field(0.0, 'start velocity x y z', unit='m/s', length=3),
    'initial_rate': Field(0.0, 'start Euler angle rates', unit='rad/s', length=3),
    'step_time': Field(1.0, "when a profile's step or doublet starts", unit='s', range=NON_NEGATIVE),
    'ramp_time': Field(0.0, "how long a profile's step ramps (0: a step)", unit='s', range=NON_NEGATIVE),
    'altitude_step': Field(1.0, 'size of the altitude_step profile', unit='m'),
    'yaw_step': Field(0.5, 'size of the yaw_step profile', unit='rad'),
    'doublet_amplitude': Field(0.2, 'amplitude of the roll and pitch doublets', unit='rad'),
    'doublet_width': Field(1.0, 'each half of a doublet', unit='s', range=POSITIVE),
    'mass': Field(1.0, 'factor on the nominal mass (the plant differs, the controller does not know)',
                  range=POSITIVE),
    'inertia': Field(1.0, 'factors on the nominal Ixx Iyy Izz', range=POSITIVE, length=3),
    'drag': Field(1.0, 'factors on the nominal drag Ax Ay Az', range=NON_NEGATIVE, length=3),
    'thrust_coefficient': Field(1.0, 'factor on the nominal rotor thrust coefficient', range=POSITIVE),
    'torque_coefficient': Field(1.0, 'factor on the nominal rotor drag torque coefficient', range=POSITIVE),
    'motor_time_constant': Field(0.0, 'first-order rotor lag (0: none; needs rotor_model)', unit='s',
                                 range=NON_NEGATIVE),
    'wind_speed': Field(0.0, 'mean horizontal wind', unit='m/s', range=NON_NEGATIVE),
    'wind_direction': Field(_TWO_PI, 'where the wind blows to (default: drawn in [0, 2 pi])', unit='rad'),
    'wind_vertical': Field(0.0, 'mean vertical wind, up', unit='m/s'),
    'turbulence': Field(0.0, 'W20 of the Dryden turbulence model', unit='m/s', range=NON_NEGATIVE),
    'turbulence_altitude': Field(10.0, 'altitude that sets the Dryden scale lengths', unit='m', range=POSITIVE),
    'gusts': Field(0, 'number of 1-cos gusts', range=Range(0, MAX_GUSTS)),
    'gust_amplitude': Field(1.0, "a gust's peak speed", unit='m/s'),
    'gust_duration': Field(1.0, "a gust's length", unit='s', range=POSITIVE),
    'gust_start': Field(None, 'when a gust starts (default: anywhere in the episode)', unit='s', range=NON_NEGATIVE),
    'gust_direction': Field(_TWO_PI, 'where a gust blows to (default: drawn in [0, 2 pi])', unit='rad'),
    'noise_attitude': Field(0.0, 'standard deviation of the attitude sensors', unit='rad', range=NON_NEGATIVE),
    'noise_rate': Field(0.0, 'standard deviation of the rate sensors', unit='rad/s', range=NON_NEGATIVE),
    'noise_altitude': Field(0.0, 'standard deviation of the altitude sensor', unit='m', range=NON_NEGATIVE),
    'noise_vertical_speed': Field(0.0, 'standard deviation of the vertical speed sensor', unit='m/s',
                                  range=NON_NEGATIVE),
    'bias_attitude': Field(0.0, 'attitude sensor bias, constant per scenario and channel', unit='rad', length=3),
    'bias_rate': Field(0.0, 'rate sensor bias', unit='rad/s', length=3),
    'bias_altitude': Field(0.0, 'altitude sensor bias', unit='m'),
    'bias_vertical_speed': Field(0.0, 'vertical speed sensor bias', unit='m/s'),
    'measurement_delay': Field(0, 'how old the measured state is', unit='control steps', range=NON_NEGATIVE),
    'actuation_delay': Field(0, 'how late a command reaches the rotors', unit='control steps', range=NON_NEGATIVE),
    # The missions' keys (docs/missions.md), drawn after every other so that they leave the others' draws as they were.
    'mission_speed': Field(2.0, "a mission's speed: a circle's, a lemniscate's mean, each leg's peak", unit='m/s',
                           range=POSITIVE),
    'mission_radius': Field(2.0, "a circle's radius, a lemniscate's half-length", unit='m', range=POSITIVE),
    'mission_direction': Field(_TWO_PI, "where a circle's centre lies, a lemniscate's long axis, the transit's "
                               'direction (default: drawn in [0, 2 pi])', unit='rad'),
    'mission_ramp': Field(2.0, 'how long a circle or lemniscate takes to reach its speed', unit='s',
                          range=NON_NEGATIVE),
    'position_step': Field(1.0, 'the position_step mission\'s move x y z', unit='m', length=3),
    'waypoints': Field(4, 'how many waypoints the waypoints mission draws after its start',
                       range=Range(1, MAX_WAYPOINTS)),
    'waypoint_spread': Field(3.0, 'how far a waypoint may lie from the previous one, on x and on y', unit='m',
                             range=NON_NEGATIVE),
    'waypoint_height': Field(0.5, 'how far a waypoint may lie from the previous one, up or down', unit='m',
                             range=NON_NEGATIVE),
    'transit_height': Field(2.0, 'the takeoff_land mission\'s climb, and its descent', unit='m', range=POSITIVE),
    'transit_distance': Field(5.0, 'the takeoff_land mission\'s horizontal leg', unit='m', range=POSITIVE),
    'vertical_speed': Field(1.0, 'the takeoff_land mission\'s peak speed of climb and descent', unit='m/s',
                            range=POSITIVE),
    'yaw_along': Field(0, "a mission's yaw: 0 holds the start yaw, 1 turns along the path", range=Range(0, 1)),
}
#: Keys drawn once per gust, from a stream of their own.
GUST_KEYS = ('gust_start', 'gust_duration', 'gust_amplitude', 'gust_direction')
SET_KEYS = ('seed', 'n_scenarios', 'profiles', 'explicit', 'success', 'mixer')
#: How the rotor limits are met: each command clipped, or torques kept first (see ``kernel.mix``).
MIXERS = ('clip', 'torque_priority')
SUCCESS_KEYS = ('envelope', 'band', 'final_window')
_STREAM_SPEC, _STREAM_GUSTS, _STREAM_NOISE, _STREAM_TURBULENCE, _STREAM_WAYPOINTS = range(5)


@dataclass(frozen=True)
class ScenarioSpec:
    """One scenario with every value drawn: what the arrays are built from."""

    label: str
    profile: str
    initial_state: tuple
    moves: tuple                # (axis, start, ramp, change) of the reference
    factors: dict               # mass, inertia, drag, thrust_coefficient, torque_coefficient
    motor_time_constant: float
    wind_speed: float
    wind_direction: float
    wind_vertical: float
    turbulence: float
    turbulence_altitude: float
    gusts: tuple                # (start, duration, amplitude, direction)
    noise: tuple                # sigma per noise channel
    bias: tuple                 # bias per noise channel
    measurement_delay: int
    actuation_delay: int
    mission: Mission | None = None   # a mission profile's trajectory (then ``moves`` is empty)


@dataclass(frozen=True)
class Success:
    """What a successful episode is: no divergence, |error| inside ``envelope`` all along and inside
    ``band`` over the final ``final_window`` seconds (band is also the settling band)."""

    envelope: tuple
    band: tuple = DEFAULT_BAND
    final_window: float = DEFAULT_FINAL_WINDOW


def _fail(key: str, message: str, value) -> ValueError:
    return ValueError(f'{key} {message}, got {value!r}')


def _shape(field: Field) -> str:
    """How a scenario key is written: 'vector' (three numbers), 'count' (an integer) or 'scalar'."""
    if field.length == 3:
        return 'vector'
    return 'count' if isinstance(field.default, int) and not isinstance(field.default, bool) else 'scalar'


def _number(key: str, value, allowed: Range | None, integer: bool = False) -> float:
    """``value`` as a float, a finite number in ``allowed`` (None: any), else a one-line error naming ``key``."""
    kind = 'an integer' if integer else 'a number'
    rule = allowed.words() if allowed is not None else ''
    if isinstance(value, (bool, np.bool_, str, bytes)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise _fail(key, f'must be {kind} ({rule or "finite"})', value)
    if integer and float(value) != int(value):
        raise _fail(key, f'must be {kind} ({rule or "finite"})', value)
    number = float(value)
    if not (math.isfinite(number) and (allowed is None or allowed.contains(number))):
        raise _fail(key, f'must be {kind} {rule}'.rstrip(), value)
    return number


def _parse_value(key: str, value, field: Field):
    """A key's value as ('fixed', values) or ('range', (low, high)); one-line errors naming the key."""
    shape = _shape(field)
    integer = shape == 'count'
    form = ('a number, three numbers or [low, high]' if shape == 'vector'
            else 'an integer or [low, high]' if integer else 'a number or [low, high]')
    if isinstance(value, (list, tuple)):
        if len(value) == 2:
            low, high = (_number(f'{key}[{i}]', v, field.range, integer) for i, v in enumerate(value))
            if low > high:
                raise _fail(key, f'must be {form} with low <= high', list(value))
            return 'range', (low, high)
        if shape == 'vector' and len(value) == 3:
            return 'fixed', tuple(_number(f'{key}[{i}]', v, field.range) for i, v in enumerate(value))
        raise _fail(key, f'must be {form}', list(value))
    number = _number(key, value, field.range, integer)
    return 'fixed', (number,) * (3 if shape == 'vector' else 1)


def _mapping(key: str, value) -> dict:
    if not isinstance(value, dict):
        raise _fail(key, 'must be a mapping', value)
    return value


def nest(flat: dict) -> dict:
    """Dotted parameter names (``scenarios.success.band``, as a ROS node holds them) as nested mappings."""
    out: dict = {}
    for name, value in flat.items():
        node = out
        *parents, leaf = str(name).split('.')
        for part in parents:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ValueError(f'{name}: {part} is both a value and a group')
        node[leaf] = value
    return out


def flatten(nested: dict, prefix: str = '') -> dict:
    """Nested mappings as dotted parameter names: the inverse of :func:`nest`."""
    out = {}
    for key, value in nested.items():
        name = f'{prefix}.{key}' if prefix else str(key)
        if isinstance(value, dict):
            out.update(flatten(value, name))
        else:
            out[name] = value
    return out


class ScenarioSet:
    """A validated scenario set over a nominal model and base scenario.

    ``ScenarioSet.nominal(params, scenario)`` is the base scenario alone (the paper's by default);
    ``ScenarioSet(block, params, scenario)`` checks a ``scenarios`` block. ``arrays(start, stop)``
    builds the kernel inputs of scenarios [start, stop); ``spec(j)`` tells what scenario j is.
    """

    def __init__(self, block: dict | None, params: QuadrotorParams | None = None, scenario: Scenario | None = None,
                 source: str = 'scenarios'):
        self.params, self.base = params or QuadrotorParams(), scenario or Scenario()
        self.block = {} if block is None else dict(_mapping(source, block))
        self.source = source
        self._validate()

    @classmethod
    def nominal(cls, params: QuadrotorParams | None = None, scenario: Scenario | None = None) -> 'ScenarioSet':
        return cls(None, params, scenario, source='nominal')

    @property
    def is_nominal(self) -> bool:
        return not self.block

    @property
    def name(self) -> str:
        """Where the set comes from: a file, ``nominal``, or ``scenarios``."""
        return self.source.removesuffix(': scenarios')

    def __len__(self) -> int:
        return self.n

    def with_options(self, n: int | None = None, seed: int | None = None) -> 'ScenarioSet':
        """The same set with another number of scenarios (drawn sets) and/or seed."""
        block = dict(self.block)
        if n is not None:
            if 'explicit' in block:
                raise ValueError(f'{self.source}: a number of scenarios applies to drawn sets; this one lists '
                                 'explicit scenarios')
            block['n_scenarios'] = n
        if seed is not None:
            block['seed'] = seed
        return ScenarioSet(block, self.params, self.base, self.source)

    def describe(self) -> dict:
        """The set as plain data, for fingerprints and records (empty for the nominal set)."""
        return {} if self.is_nominal else {'scenarios': self.block}

    # -- validation ---------------------------------------------------------------------------------
    def _validate(self) -> None:
        src, block = self.source, self.block
        for key in block:
            if key not in SCENARIO_KEYS and key not in SET_KEYS:
                raise ValueError(f'{src}: unknown key {key!r} (known: {", ".join(SET_KEYS + tuple(SCENARIO_KEYS))})')
        self.seed = int(_number(f'{src}.seed', block.get('seed', 0), NON_NEGATIVE, integer=True))
        self._defaults = self._entry(block, src)
        if 'explicit' in block:
            if 'n_scenarios' in block or 'profiles' in block:
                raise ValueError(f'{src}: explicit scenarios take no n_scenarios or profiles (give each a profile)')
            entries = _mapping(f'{src}.explicit', block['explicit'])
            if not entries:
                raise ValueError(f'{src}.explicit must name at least one scenario')
            self._entries = []
            for name, entry in entries.items():
                where = f'{src}.explicit.{name}'
                values = _mapping(where, entry)
                for key in values:
                    if key not in SCENARIO_KEYS and key != 'profile':
                        raise ValueError(f'{where}: unknown key {key!r}')
                self._entries.append((str(name), self._profile(f'{where}.profile', values.get('profile', 'hover')),
                                      {**self._defaults, **self._entry(values, where)}))
            self.n = len(self._entries)
        else:
            self.n = 1 if self.is_nominal else int(_number(f'{src}.n_scenarios', block.get('n_scenarios', 1), POSITIVE,
                                                            integer=True))
            profiles = block.get('profiles', ['hover'])
            if isinstance(profiles, str) or not isinstance(profiles, (list, tuple)) or not profiles:
                raise _fail(f'{src}.profiles', f'must be a list of profile names ({", ".join(PROFILES)})', profiles)
            self._profiles = tuple(self._profile(f'{src}.profiles[{i}]', p) for i, p in enumerate(profiles))
        self._check_missions()
        if self.n > MAX_SCENARIOS or self.n * self.base.steps > MAX_SCENARIO_STEPS:
            raise ValueError(f'{src}: {self.n:,} scenarios of {self.base.steps:,} steps; a set holds at most '
                             f'{MAX_SCENARIOS:,} scenarios and {MAX_SCENARIO_STEPS:,} scenario steps (its arrays hold '
                             '120 bytes a step)')
        self.success = self._success(block.get('success', {}))
        self.mixer = block.get('mixer', 'clip')
        if self.mixer not in MIXERS:
            raise _fail(f'{src}.mixer', f'must be one of {", ".join(MIXERS)}', self.mixer)

    @property
    def profiles(self) -> tuple:
        """The profiles the set's scenarios fly (each once)."""
        if self.is_nominal:
            return ('hover',)
        names = [p for _, p, _ in self._entries] if hasattr(self, '_entries') else list(self._profiles)
        return tuple(dict.fromkeys(names))

    @property
    def missions(self) -> bool:
        """Whether the set's scenarios are missions (then all are)."""
        return self.profiles[0] in MISSIONS

    @property
    def axes(self) -> tuple:
        """The names of the objectives' four axes: (along, cross, psi, z) on missions (m, m, rad, m), else the
        model's (phi, theta, psi, z). A run's files keep the columns F_phi ... F_z in either case."""
        return MISSION_AXES if self.missions else OBJECTIVE_NAMES

    def _check_missions(self) -> None:
        """Missions neither mix with the attitude profiles nor fly without a position loop."""
        src, kinds = self.source, {p in MISSIONS for p in self.profiles}
        if len(kinds) > 1:
            raise ValueError(f'{src}: profiles mix missions ({", ".join(p for p in self.profiles if p in MISSIONS)}) '
                             f'with attitude profiles ({", ".join(p for p in self.profiles if p not in MISSIONS)}); '
                             'a set is one or the other (their objectives\' axes differ)')
        if self.missions and self.base.controller not in POSITION_LOOPS:
            raise ValueError(f'{src}: mission {self.profiles[0]} needs a controller with a position loop '
                             f'({", ".join(POSITION_LOOPS)}), got controller {self.base.controller}')

    def _profile(self, key: str, name) -> str:
        if name not in PROFILES:
            raise _fail(key, f'must be one of {", ".join(PROFILES)}', name)
        return name

    def _entry(self, values: dict, where: str) -> dict:
        """The per-scenario keys of one mapping, parsed and checked against the base scenario's limits."""
        base = self.base
        out = {}
        for key, field in SCENARIO_KEYS.items():
            if key in values:
                out[key] = _parse_value(f'{where}.{key}', values[key], field)
        for key in ('measurement_delay', 'actuation_delay'):
            if key in out and out[key][1][-1] > MAX_DELAY:
                raise _fail(f'{where}.{key}', f'must be at most {MAX_DELAY} steps', values[key])
        extremes = lambda key: out[key][1]  # noqa: E731 - the low/high or fixed values of a key
        if 'initial_attitude' in out:
            att = extremes('initial_attitude')
            tilts = att if out['initial_attitude'][0] == 'range' else att[:2]
            if max(abs(v) for v in tilts) >= base.max_tilt:
                raise _fail(f'{where}.initial_attitude', f'must keep |phi|, |theta| below max_tilt {base.max_tilt}',
                            values['initial_attitude'])
            yaws = att if out['initial_attitude'][0] == 'range' else att[2:]
            if max(abs(v - base.reference[2]) for v in yaws) > base.max_yaw_error:
                raise _fail(f'{where}.initial_attitude', f'must keep the yaw within max_yaw_error '
                            f'{base.max_yaw_error} of the reference', values['initial_attitude'])
        if 'initial_altitude' in out and max(map(abs, extremes('initial_altitude'))) > base.max_distance:
            raise _fail(f'{where}.initial_altitude', f'must be within max_distance {base.max_distance}',
                        values['initial_altitude'])
        if 'doublet_amplitude' in out:
            if max(abs(v) for v in extremes('doublet_amplitude')) + max(map(abs, base.reference[:2])) >= base.max_tilt:
                raise _fail(f'{where}.doublet_amplitude', f'must keep the setpoint below max_tilt {base.max_tilt}',
                            values['doublet_amplitude'])
        for key in ('step_time', 'gust_start'):
            if key in out and max(extremes(key)) > base.duration:
                raise _fail(f'{where}.{key}', f'must be within the episode (duration {base.duration} s)', values[key])
        return out

    def _success(self, values) -> Success:
        src, base = f'{self.source}.success', self.base
        values = _mapping(src, values)
        for key in values:
            if key not in SUCCESS_KEYS:
                raise ValueError(f'{src}: unknown key {key!r} (known: {", ".join(SUCCESS_KEYS)})')

        def four(key, default, axes='phi, theta, psi in rad, z in m'):
            value = values.get(key, default)
            if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)) or len(value) != 4:
                raise _fail(f'{src}.{key}', f'must be 4 numbers > 0 ({axes})', value)
            return tuple(_number(f'{src}.{key}[{i}]', v, POSITIVE) for i, v in enumerate(value))

        window = _number(f'{src}.final_window', values.get('final_window', min(DEFAULT_FINAL_WINDOW, base.duration)),
                         POSITIVE)
        if window > base.duration:
            raise _fail(f'{src}.final_window', f'must be within the episode (duration {base.duration} s)', window)
        if self.missions:
            where = 'along-track, cross-track in m, psi in rad, z in m'
            return Success(four('envelope', (base.max_distance, base.max_distance, base.max_yaw_error,
                                             base.max_distance), where), four('band', MISSION_BAND, where), window)
        return Success(four('envelope', (base.max_tilt, base.max_tilt, base.max_yaw_error, base.max_distance)),
                       four('band', DEFAULT_BAND), window)

    # -- drawing ------------------------------------------------------------------------------------
    def spec(self, j: int) -> ScenarioSpec:
        """Scenario ``j`` with every value drawn."""
        if not 0 <= j < self.n:
            raise IndexError(f'scenario {j} of a set of {self.n}')
        if self.is_nominal:
            label, profile, keys = 'nominal', 'hover', {}
        elif hasattr(self, '_entries'):
            label, profile, keys = self._entries[j]
        else:
            profile = self._profiles[j % len(self._profiles)]
            label, keys = f'{j}: {profile}', self._defaults
        rng = np.random.default_rng([self.seed, j, _STREAM_SPEC])
        v = {key: self._draw(rng, keys, key) for key in SCENARIO_KEYS if key not in GUST_KEYS}
        gust_rng = np.random.default_rng([self.seed, j, _STREAM_GUSTS])
        v['gusts'] = tuple(tuple(self._draw(gust_rng, keys, key) for key in GUST_KEYS) for _ in range(v['gusts']))
        if profile == 'waypoints':
            legs = np.random.default_rng([self.seed, j, _STREAM_WAYPOINTS]).uniform(-1.0, 1.0, (v['waypoints'], 3))
            legs *= (v['waypoint_spread'], v['waypoint_spread'], v['waypoint_height'])
            v['waypoint_points'] = tuple(map(tuple, self._mission_start() + np.cumsum(legs, axis=0)))
        return self._specify(label, profile, v)

    def _mission_start(self) -> np.ndarray:
        """Where a mission's reference starts: the base scenario's x, y and its altitude setpoint."""
        return np.array([*self.base.initial_position[:2], self.base.reference[3]], dtype=float)

    def _draw(self, rng, keys: dict, key: str):
        """One key's value for a scenario: a number (three for vectors). Draws the same amount either way."""
        field = SCENARIO_KEYS[key]
        shape, default = _shape(field), field.default
        form, values = keys[key] if key in keys else self._default(key, default, shape)
        width = 3 if shape == 'vector' else 1
        if shape == 'count':
            return int(rng.integers(int(values[0]), int(values[-1]) + 1))
        if form == 'range':
            draw = rng.uniform(values[0], values[1], width)
        else:
            rng.uniform(0.0, 1.0, width)  # keep the stream where a ranged key would leave it
            draw = values
        return tuple(float(x) for x in draw) if width == 3 else float(draw[0])

    def _default(self, key: str, default, shape: str):
        base = self.base
        if key == 'initial_attitude':
            return 'fixed', tuple(base.initial_attitude)
        if key == 'initial_altitude':
            return 'fixed', (base.initial_position[2] - base.reference[3],)
        if key == 'gust_start':
            return 'range', (0.0, base.duration)
        if isinstance(default, tuple):
            return 'range', default
        return 'fixed', (default,) * (3 if shape == 'vector' else 1)

    def _specify(self, label: str, profile: str, v: dict) -> ScenarioSpec:
        base = self.base
        start = np.zeros(12)
        start[0:2] = base.initial_position[0:2]
        start[2] = base.reference[3] + v['initial_altitude']
        start[3:6] = v['initial_velocity']
        start[6:9] = v['initial_attitude']
        start[9:12] = v['initial_rate']
        t, ramp = v['step_time'], v['ramp_time']
        amp, width = v['doublet_amplitude'], v['doublet_width']

        def doublet(axis):
            return (axis, t, ramp, amp), (axis, t + width, ramp, -2.0 * amp), (axis, t + 2.0 * width, ramp, amp)

        moves = {'hover': (), 'altitude_step': ((3, t, ramp, v['altitude_step']),),
                 'yaw_step': ((2, t, ramp, v['yaw_step']),), 'roll_doublet': doublet(0),
                 'pitch_doublet': doublet(1)}.get(profile, ())
        mission = None
        if profile in MISSIONS:
            moves = ()
            mission = Mission(profile, tuple(self._mission_start()), float(base.reference[2]), bool(v['yaw_along']),
                              v['mission_speed'], v['mission_radius'], v['mission_direction'], v['mission_ramp'], t,
                              ramp, v['position_step'], v.get('waypoint_points', ()), v['transit_height'],
                              v['transit_distance'], v['vertical_speed'])
        return ScenarioSpec(
            label, profile, tuple(start), moves,
            {k: v[k] for k in ('mass', 'inertia', 'drag', 'thrust_coefficient', 'torque_coefficient')},
            v['motor_time_constant'], v['wind_speed'], v['wind_direction'], v['wind_vertical'], v['turbulence'],
            v['turbulence_altitude'], v['gusts'],
            (v['noise_attitude'],) * 3 + (v['noise_rate'],) * 3 + (v['noise_altitude'], v['noise_vertical_speed']),
            (*v['bias_attitude'], *v['bias_rate'], v['bias_altitude'], v['bias_vertical_speed']),
            v['measurement_delay'], v['actuation_delay'], mission)

    # -- arrays -------------------------------------------------------------------------------------
    def true_params(self, spec: ScenarioSpec) -> QuadrotorParams:
        """The plant's parameters in a scenario: the nominal ones times the scenario's factors."""
        p, f = self.params, spec.factors
        return replace(p, mass=p.mass * f['mass'], inertia=tuple(np.multiply(p.inertia, f['inertia'])),
                       drag=tuple(np.multiply(p.drag, f['drag'])),
                       thrust_coefficient=p.thrust_coefficient * f['thrust_coefficient'],
                       torque_coefficient=p.torque_coefficient * f['torque_coefficient'])

    def arrays(self, start: int = 0, stop: int | None = None, **options) -> ScenarioArrays:
        """The kernel inputs of scenarios [start, stop) (default: all), their random signals drawn now."""
        stop = self.n if stop is None else min(stop, self.n)
        base, steps = self.base, self.base.steps
        if self.is_nominal:
            return ScenarioArrays.nominal(self.params, base, band=self.success.band,
                                          final_window=self.success.final_window, **options)
        times = np.arange(steps + 1) * base.dt
        specs = [self.spec(j) for j in range(start, stop)]
        plant, wind, noise = [], [], []
        for j, spec in zip(range(start, stop), specs):
            plant.append(pack_params(self.true_params(spec), self.params, spec.motor_time_constant,
                                     base.dt / base.substeps, self.mixer == 'torque_priority'))
            wind.append(signals.wind(np.random.default_rng([self.seed, j, _STREAM_TURBULENCE]), spec, steps, base.dt))
            noise.append(signals.sensor_noise(np.random.default_rng([self.seed, j, _STREAM_NOISE]), spec.noise,
                                              spec.bias, steps))
        return ScenarioArrays(
            self.params, base, np.array([s.initial_state for s in specs]),
            np.array([s.mission.rows(times) if s.mission else reference_rows(signals.reference(base.reference, s.moves,
                                                                                                times))
                      for s in specs]), np.array(plant),
            np.array(wind), np.array(noise), np.array([[s.measurement_delay, s.actuation_delay] for s in specs]),
            band=self.success.band, final_window=self.success.final_window, labels=tuple(s.label for s in specs),
            **options)


def load_scenario_set(source: str | Path, n: int | None = None, seed: int | None = None) -> ScenarioSet:
    """A set from ``'nominal'`` (the paper's scenario on config/quadrotor.yaml) or a parameter file.

    The file's ``/**`` block holds model keys (layered on config/quadrotor.yaml) and the
    ``scenarios`` block; ``n`` and ``seed`` override the set's.
    """
    if str(source) == 'nominal':
        if n not in (None, 1):
            raise ValueError(f'the nominal set is one scenario, got --n {n}')
        return ScenarioSet.nominal(*load_config())
    path = Path(source)
    model = read_param_file(path).get('/**', {})
    if 'scenarios' not in model:
        raise ValueError(f'{path}: no scenarios block under /** (write /**: ros__parameters: scenarios: ...)')
    block = model.pop('scenarios')
    defaults = read_param_file(default_params_file()).get('/**', {}) if default_params_file().exists() else {}
    params, scenario = split_config({**defaults, **model}, source=str(path))
    return ScenarioSet(block, params, scenario, source=f'{path}: scenarios').with_options(n, seed)
