"""A vehicle description: what a drone is (mass, inertia, rotors, thrust and drag torque constants,
motor time constants, rotor speed limits, body drag), read from a preset or a file through the schema.

A file is a YAML mapping of the keys of :data:`FIELDS` plus ``rotors``, a list of four
``{position: [x, y, z], spin: ccw|cw, axis: [0, 0, 1]}`` in the body frame FLU (x forward, y left, z
up), spin seen from above. Bad input is one line naming the key (ValueError), checked before anything
runs: a missing key, an unknown one, a value out of its range, an inertia that is not a rigid body's,
products of inertia (the model's body is principal-axis), rotors that are not four, that tilt, or that
cannot command every axis.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..schema import NON_NEGATIVE, POSITIVE, Field
from . import allocation

#: The presets shipped with the package (``presets/<name>.yaml``).
PRESET_DIR = Path(__file__).parent / 'presets'
#: The scalar and vector keys of a vehicle file; ``rotors`` is checked by :func:`_rotors`.
FIELDS = {
    'name': Field('', 'what the vehicle is called'),
    'mass': Field(0.0, 'mass', 'kg', POSITIVE),
    'inertia': Field([0.0, 0.0, 0.0], 'principal moments of inertia Ixx Iyy Izz', 'kg m^2', POSITIVE, length=3),
    'inertia_products': Field([0.0, 0.0, 0.0], 'products of inertia Ixy Ixz Iyz (must be 0: principal axes)',
                              'kg m^2', length=3),
    'drag': Field([0.0, 0.0, 0.0], 'linear body drag Ax Ay Az (force -A v)', 'kg/s', NON_NEGATIVE, length=3),
    'thrust_coefficient': Field(0.0, 'rotor thrust per squared speed, thrust = k w^2', 'N s^2', POSITIVE),
    'torque_coefficient': Field(0.0, 'rotor drag torque per squared speed, b w^2', 'N m s^2', POSITIVE),
    'rotor_speed_min': Field(0.0, 'lowest rotor speed', 'rad/s', NON_NEGATIVE),
    'rotor_speed_max': Field(0.0, 'highest rotor speed', 'rad/s', POSITIVE),
    'motor_time_constant_up': Field(0.0, 'first-order motor time constant when speeding up', 's', NON_NEGATIVE),
    'motor_time_constant_down': Field(0.0, 'first-order motor time constant when slowing down', 's', NON_NEGATIVE),
}
#: Keys a file may leave out, with their defaults.
OPTIONAL = {'name': None, 'inertia_products': [0.0, 0.0, 0.0], 'drag': [0.0, 0.0, 0.0],
            'rotor_speed_min': 0.0, 'motor_time_constant_up': 0.0, 'motor_time_constant_down': 0.0}
SPINS = {'ccw': 1.0, 'cw': -1.0}
#: The keys of each entry of ``rotors``.
ROTOR_FIELDS = {'position': Field([0.0], 'position of the rotor in the body frame (FLU)', 'm', length=3),
                'spin': Field('ccw', 'spin seen from above', choices=tuple(SPINS)),
                'axis': Field([0.0, 0.0, 1.0], 'thrust axis in the body frame (only [0, 0, 1])', length=3)}


@dataclass(frozen=True)
class Vehicle:
    """A checked vehicle description; :meth:`model_keys` is the model's view of it."""

    name: str
    mass: float
    inertia: tuple
    drag: tuple
    thrust_coefficient: float
    torque_coefficient: float
    rotor_speed_min: float
    rotor_speed_max: float
    motor_time_constant_up: float
    motor_time_constant_down: float
    rotors: tuple          # flat (x, y, spin) per rotor, FLU
    source: str            # the preset's name or the file's path

    @property
    def arm_length(self) -> float:
        """Mean distance of the rotors from the centre of mass in the xy plane, m."""
        r = np.asarray(self.rotors).reshape(-1, 3)
        return float(np.mean(np.hypot(r[:, 0], r[:, 1])))

    @property
    def is_plus(self) -> bool:
        """Whether the rotors are exactly the paper's ``+`` layout of some arm length (its mixer then runs)."""
        return self.rotors == allocation.plus_layout(self.rotors[0])

    def model_keys(self) -> dict:
        """The physical keys of the model's ``/**`` block (``QuadrotorParams``) this vehicle gives: a ``+``
        layout as the paper's (arm_length, no rotors: its mixer), any other as its rotors."""
        return {'vehicle': self.source, 'mass': self.mass, 'inertia': self.inertia, 'drag': self.drag,
                'thrust_coefficient': self.thrust_coefficient, 'torque_coefficient': self.torque_coefficient,
                'rotor_speed_min': self.rotor_speed_min, 'rotor_speed_max': self.rotor_speed_max,
                'arm_length': self.rotors[0] if self.is_plus else self.arm_length,
                'rotors': () if self.is_plus else self.rotors}

    def figures(self, gravity: float = 9.81) -> dict:
        """The key figures ``dronetune vehicles`` lists: hover rotor speed, thrust-to-weight and the rest."""
        A = allocation.matrix(self.rotors, self.thrust_coefficient, self.torque_coefficient)
        hover = allocation.mixer(A) @ np.array([self.mass * gravity, 0.0, 0.0, 0.0])
        return {'name': self.name, 'source': self.source, 'mass': self.mass, 'inertia': list(self.inertia),
                'arm_length': self.arm_length, 'layout': 'plus' if self.is_plus else 'geometric',
                'hover_rotor_speed': [float(math.sqrt(w)) for w in hover],
                'hover_share_of_max_speed': float(math.sqrt(hover.max()) / self.rotor_speed_max),
                'thrust_to_weight': float(4 * self.thrust_coefficient * self.rotor_speed_max ** 2
                                          / (self.mass * gravity)),
                'motor_time_constants': [self.motor_time_constant_up, self.motor_time_constant_down],
                'rotor_speed_limits': [self.rotor_speed_min, self.rotor_speed_max]}


def presets() -> list:
    """The names of the shipped presets."""
    return sorted(p.stem for p in PRESET_DIR.glob('*.yaml'))


def _rotors(where: str, value) -> tuple:
    if not isinstance(value, list) or len(value) != 4:
        raise ValueError(f'{where}.rotors must be a list of 4 rotors (a quadrotor), got '
                         f'{len(value) if isinstance(value, list) else repr(value)}')
    flat = []
    for i, rotor in enumerate(value):
        at = f'{where}.rotors[{i}]'
        if not isinstance(rotor, dict):
            raise ValueError(f'{at} must be a mapping with position, spin (and axis), got {rotor!r}')
        unknown = sorted(set(rotor) - set(ROTOR_FIELDS))
        if unknown:
            raise ValueError(f'{at}: unknown key {unknown[0]!r} (known: position, spin, axis)')
        if 'position' not in rotor or 'spin' not in rotor:
            raise ValueError(f'{at}: {"position" if "position" not in rotor else "spin"} is missing')
        x, y, _ = ROTOR_FIELDS['position'].check(f'{at}.position', rotor['position'])
        spin = ROTOR_FIELDS['spin'].check(f'{at}.spin', rotor['spin'])
        axis = ROTOR_FIELDS['axis'].check(f'{at}.axis', rotor.get('axis', ROTOR_FIELDS['axis'].default))
        if not np.allclose(np.asarray(axis) / np.linalg.norm(axis), [0.0, 0.0, 1.0], atol=1e-9):
            raise ValueError(f'{at}.axis must be [0, 0, 1]: the model has thrust along body z only, got {axis}')
        flat += [x, y, SPINS[spin]]
    return tuple(flat)


def parse(data, source: str) -> Vehicle:
    """A Vehicle from the mapping of a vehicle file; ValueError naming the offending key."""
    if not isinstance(data, dict):
        raise ValueError(f'{source}: a vehicle file is a mapping of keys, got {type(data).__name__}')
    unknown = sorted(set(data) - set(FIELDS) - {'rotors'})
    if unknown:
        raise ValueError(f'{source}: unknown key {unknown[0]!r} (known: {", ".join([*FIELDS, "rotors"])})')
    values = {}
    for key, field in FIELDS.items():
        if key not in data:
            if key not in OPTIONAL:
                raise ValueError(f'{source}: {key} is missing ({field.described})')
            values[key] = OPTIONAL[key]
            continue
        values[key] = field.check(f'{source}: {key}', data[key])
    if 'rotors' not in data:
        raise ValueError(f'{source}: rotors is missing (4 of {{position: [x, y, z], spin: ccw|cw}})')
    rotors = _rotors(source, data['rotors'])
    ixx, iyy, izz = values['inertia']
    if ixx + iyy < izz or iyy + izz < ixx or izz + ixx < iyy:
        raise ValueError(f'{source}: inertia {list(values["inertia"])} is not a rigid body\'s (each moment must be '
                         'at most the sum of the other two)')
    if any(values['inertia_products']):
        raise ValueError(f'{source}: inertia_products must be 0 (give the inertia about the principal axes: the '
                         f'model\'s body is diagonal), got {list(values["inertia_products"])}')
    if values['rotor_speed_max'] <= values['rotor_speed_min']:
        raise ValueError(f'{source}: rotor_speed_max ({values["rotor_speed_max"]}) must exceed rotor_speed_min '
                         f'({values["rotor_speed_min"]})')
    A = allocation.matrix(rotors, values['thrust_coefficient'], values['torque_coefficient'])
    try:
        collective = allocation.mixer(A)[:, 0]
    except ValueError as err:
        raise ValueError(f'{source}: {err}') from None
    if (collective <= 0).any():
        raise ValueError(f'{source}: rotors: rotor {int(np.argmin(collective))} would have to slow down for more '
                         'thrust (its collective share is not positive): not a layout the mixer can fly')
    name = values.pop('name') or Path(source).stem
    values.pop('inertia_products')
    return Vehicle(name=name, rotors=rotors, source=source,
                   **{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


def load_vehicle(name_or_path: str) -> Vehicle:
    """A preset by name (``paper``, ``crazyflie``, ``x500``) or a vehicle file by path."""
    if not isinstance(name_or_path, str) or not name_or_path:
        raise ValueError(f'vehicle must be a preset ({", ".join(presets())}) or a vehicle file, got {name_or_path!r}')
    preset = PRESET_DIR / f'{name_or_path}.yaml'
    path = preset if '/' not in name_or_path and preset.exists() else Path(name_or_path)
    if not path.is_file():
        raise ValueError(f'vehicle {name_or_path!r} is neither a preset ({", ".join(presets())}) nor a file')
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
        raise ValueError(f'{name_or_path}: not a readable YAML vehicle file: {" ".join(str(err).split())[:200]}') \
            from None
    return parse(data, name_or_path)
