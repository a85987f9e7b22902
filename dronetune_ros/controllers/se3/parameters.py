"""The SE(3) controller's gains, declared once (RotorPy's SE3Control defaults: kp_pos 6.5 6.5 15, kd_pos 4 4 9,
kp_att 310 and kd_att 57 where the vehicle's parameters name none; rotorpy/controllers/quadrotor_control.py), the
kernel's ``law`` vector made from them for a vehicle, and the gain files a run writes and reads."""
from __future__ import annotations

import numpy as np

from ...schema import Field, Range
from ..stack import ParameterTable
from . import law as se3


def _p(default, description, high, unit):
    return Field(default, description, unit, Range(0.0, high), read_only=False)


#: The gains the family flies, in the order of a gain vector.
PARAMETERS = {
    'kp_pos_x': _p(6.5, 'position P on x: acceleration per position error', 50.0, '1/s^2'),
    'kp_pos_y': _p(6.5, 'position P on y', 50.0, '1/s^2'),
    'kp_pos_z': _p(15.0, 'position P on z', 50.0, '1/s^2'),
    'kd_pos_x': _p(4.0, 'velocity gain on x: acceleration per velocity error', 30.0, '1/s'),
    'kd_pos_y': _p(4.0, 'velocity gain on y', 30.0, '1/s'),
    'kd_pos_z': _p(9.0, 'velocity gain on z', 30.0, '1/s'),
    'kp_att': _p(310.0, 'attitude P: angular acceleration per unit of the attitude error', 3000.0, '1/s^2'),
    'kd_att': _p(57.0, 'angular velocity gain: angular acceleration per rate error', 300.0, '1/s'),
}
TABLE = ParameterTable('se3', PARAMETERS)
NAMES = TABLE.names
DEFAULTS = TABLE.defaults


def defaults(params) -> np.ndarray:
    """RotorPy's SE3Control gains (the same on every vehicle: SE3Control's own, where its parameters name none)."""
    return DEFAULTS.copy()


def vector(values: dict | None = None, base: np.ndarray = DEFAULTS, where: str = 'se3') -> np.ndarray:
    return TABLE.vector(values, base, where)


def law_vector(gains: np.ndarray, params, dt: float) -> np.ndarray:
    """The kernel's law [C, NL] of gain vectors [C, len(NAMES)] on the nominal vehicle ``params``: the gains, the
    nominal mass, inertia and gravity."""
    g = np.atleast_2d(np.asarray(gains, dtype=float))
    out = np.empty((len(g), se3.NL))
    for c, row in enumerate(g):
        v = dict(zip(NAMES, row))
        values = {**{f'KP_{a}': v[f'kp_pos_{a.lower()}'] for a in 'XYZ'},
                  **{f'KD_{a}': v[f'kd_pos_{a.lower()}'] for a in 'XYZ'}, 'KP_ATT': v['kp_att'],
                  'KD_ATT': v['kd_att'], 'MASS': params.mass, 'GRAVITY': params.gravity,
                  **dict(zip(('IXX', 'IYY', 'IZZ'), params.inertia))}
        out[c] = [values[name] for name in se3.LAW]
    return out


#: The files ``read`` takes a gain set from: a controller node's parameter file or a run's best_gains_se3.yaml.
GAIN_FILES = ('.yaml', '.yml')


def text(values: dict, comments=()) -> str:
    """A run's gain file: RotorPy's SE3Control attributes (kp_pos, kd_pos as arrays; kp_att, kd_att) as YAML."""
    v = {**dict(zip(NAMES, DEFAULTS)), **values}
    head = ''.join(f'# {line}\n' for line in comments)
    return (head + f"kp_pos: [{v['kp_pos_x']:.9g}, {v['kp_pos_y']:.9g}, {v['kp_pos_z']:.9g}]\n"
            f"kd_pos: [{v['kd_pos_x']:.9g}, {v['kd_pos_y']:.9g}, {v['kd_pos_z']:.9g}]\n"
            f"kp_att: {v['kp_att']:.9g}\nkd_att: {v['kd_att']:.9g}\n")


def read(path, params) -> np.ndarray:
    """The gain vector of a run's ``best_gains_se3.yaml`` (kp_pos, kd_pos, kp_att, kd_att) or of an se3 controller
    node's parameter file; ValueError naming a value that is missing, malformed or out of range."""
    import yaml
    try:
        data = yaml.safe_load(open(path, encoding='utf-8'))
    except (OSError, yaml.YAMLError) as err:
        raise ValueError(f'{path}: not a readable YAML file ({type(err).__name__})') from None
    if isinstance(data, dict) and 'kp_pos' in data:
        values = {}
        for key in ('kp_pos', 'kd_pos'):
            arr = data.get(key)
            if not (isinstance(arr, list) and len(arr) == 3):
                raise ValueError(f'{path}: {key} must be 3 numbers, got {arr!r}')
            values.update({f'{key}_{a}': x for a, x in zip('xyz', arr)})
        for key in ('kp_att', 'kd_att'):
            if key not in data:
                raise ValueError(f'{path}: {key} is missing')
            values[key] = data[key]
        return vector(values, defaults(params), str(path))
    return vector(TABLE.node_values(path), defaults(params), str(path))


def parse(text_: str, params) -> np.ndarray:
    """``NAME=VALUE,NAME=VALUE`` over RotorPy's gains."""
    return TABLE.parse(text_, defaults(params))
