"""PX4's parameters of the multicopter cascade, declared once (names, defaults, ranges and units as
PX4 v1.15.4 defines them, commit 99c40407ffd7ac184e2d7b4b293f36f10fe561ef; v1.16.0 has the same
defaults), and the kernel's ``law`` vector made from them for a vehicle and a control step.

Sources: src/modules/mc_att_control/mc_att_control_params.c (MC_ROLL_P ... MC_YAWRATE_MAX),
src/modules/mc_rate_control/mc_rate_control_params.c (MC_*RATE_P/I/D/FF/K, MC_*_INT_LIM),
src/modules/sensors/vehicle_angular_velocity/imu_gyro_parameters.c (IMU_GYRO_CUTOFF, IMU_DGYRO_CUTOFF),
src/modules/mc_pos_control/multicopter_position_control_*params.c (MPC_*); the allocation follows
src/lib/control_allocation (ControlAllocationPseudoInverse, ControlAllocationSequentialDesaturation).
"""
from __future__ import annotations

import math

import numpy as np

from ...paramfiles import qgc, ulog
from ...schema import Field, Range
from ..filters import biquad
from ..stack import ParameterTable
from ...vehicles import allocation
from . import law as px4

_R = Range


def _p(default, description, low=None, high=None, unit=''):
    return Field(default, description, unit, _R(low, high), read_only=False)


#: PX4's parameters that the family flies, in the order of a gain vector.
PARAMETERS = {
    'MC_ROLL_P': _p(6.5, 'roll attitude P: rate setpoint per attitude error', 0.0, 12.0, '1/s'),
    'MC_PITCH_P': _p(6.5, 'pitch attitude P', 0.0, 12.0, '1/s'),
    'MC_YAW_P': _p(2.8, 'yaw attitude P', 0.0, 5.0, '1/s'),
    'MC_YAW_WEIGHT': _p(0.4, 'weight of yaw against roll and pitch in the attitude error', 0.0, 1.0),
    'MC_ROLLRATE_MAX': _p(220.0, 'largest roll rate setpoint', 0.0, 1800.0, 'deg/s'),
    'MC_PITCHRATE_MAX': _p(220.0, 'largest pitch rate setpoint', 0.0, 1800.0, 'deg/s'),
    'MC_YAWRATE_MAX': _p(200.0, 'largest yaw rate setpoint', 0.0, 1800.0, 'deg/s'),
    'MC_ROLLRATE_P': _p(0.15, 'roll rate P: normalised torque per rate error', 0.01, 0.5, '1/(rad/s)'),
    'MC_ROLLRATE_I': _p(0.2, 'roll rate I', 0.0, None, '1/rad'),
    'MC_ROLLRATE_D': _p(0.003, 'roll rate D, on the angular acceleration', 0.0, 0.01, '1/(rad/s^2)'),
    'MC_ROLLRATE_FF': _p(0.0, 'roll rate feed-forward', 0.0, None, '1/(rad/s)'),
    'MC_ROLLRATE_K': _p(1.0, 'roll rate gain that scales P, I and D', 0.01, 5.0),
    'MC_RR_INT_LIM': _p(0.30, 'roll rate integrator limit, normalised torque', 0.0, None),
    'MC_PITCHRATE_P': _p(0.15, 'pitch rate P', 0.01, 0.6, '1/(rad/s)'),
    'MC_PITCHRATE_I': _p(0.2, 'pitch rate I', 0.0, None, '1/rad'),
    'MC_PITCHRATE_D': _p(0.003, 'pitch rate D, on the angular acceleration', 0.0, None, '1/(rad/s^2)'),
    'MC_PITCHRATE_FF': _p(0.0, 'pitch rate feed-forward', 0.0, None, '1/(rad/s)'),
    'MC_PITCHRATE_K': _p(1.0, 'pitch rate gain that scales P, I and D', 0.01, 5.0),
    'MC_PR_INT_LIM': _p(0.30, 'pitch rate integrator limit, normalised torque', 0.0, None),
    'MC_YAWRATE_P': _p(0.2, 'yaw rate P', 0.0, 0.6, '1/(rad/s)'),
    'MC_YAWRATE_I': _p(0.1, 'yaw rate I', 0.0, None, '1/rad'),
    'MC_YAWRATE_D': _p(0.0, 'yaw rate D, on the angular acceleration', 0.0, None, '1/(rad/s^2)'),
    'MC_YAWRATE_FF': _p(0.0, 'yaw rate feed-forward', 0.0, None, '1/(rad/s)'),
    'MC_YAWRATE_K': _p(1.0, 'yaw rate gain that scales P, I and D', 0.0, 5.0),
    'MC_YR_INT_LIM': _p(0.30, 'yaw rate integrator limit, normalised torque', 0.0, None),
    'IMU_GYRO_CUTOFF': _p(40.0, 'gyro low-pass (2nd-order Butterworth) cutoff, 0 for none', 0.0, 1000.0, 'Hz'),
    'IMU_DGYRO_CUTOFF': _p(30.0, 'D-term (angular acceleration) first-order low-pass cutoff, 0 for none', 0.0,
                           1000.0, 'Hz'),
    'MPC_Z_P': _p(1.0, 'altitude P: vertical velocity per altitude error', 0.1, 1.5, '1/s'),
    'MPC_Z_VEL_P_ACC': _p(4.0, 'vertical velocity P: acceleration per velocity error', 2.0, 15.0, '1/s'),
    'MPC_Z_VEL_I_ACC': _p(2.0, 'vertical velocity I', 0.2, 3.0, '1/s^2'),
    'MPC_Z_VEL_D_ACC': _p(0.0, 'vertical velocity D, on the measured vertical acceleration', 0.0, 2.0),
    'MPC_THR_HOVER': _p(0.5, 'normalised thrust that hovers', 0.1, 0.8),
    'MPC_THR_MIN': _p(0.12, 'least normalised collective thrust', 0.05, 0.5),
    'MPC_THR_MAX': _p(1.0, 'largest normalised collective thrust', 0.0, 1.0),
    'MPC_Z_VEL_MAX_UP': _p(3.0, 'largest climb rate', 0.5, 8.0, 'm/s'),
    'MPC_Z_VEL_MAX_DN': _p(1.5, 'largest descent rate', 0.5, 4.0, 'm/s'),
    'MPC_VELD_LP': _p(5.0, 'velocity derivative (the velocity loops\' D) low-pass cutoff', 0.0, 10.0, 'Hz'),
    # The position controller of missions (multicopter_position_control_gain_params.c, _limits_params.c).
    'MPC_XY_P': _p(0.95, 'horizontal position P: velocity per position error', 0.0, 2.0, '1/s'),
    'MPC_XY_VEL_P_ACC': _p(1.8, 'horizontal velocity P: acceleration per velocity error', 1.2, 5.0, '1/s'),
    'MPC_XY_VEL_I_ACC': _p(0.4, 'horizontal velocity I', 0.0, 60.0, '1/s^2'),
    'MPC_XY_VEL_D_ACC': _p(0.2, 'horizontal velocity D, on the measured acceleration', 0.1, 2.0),
    'MPC_XY_VEL_MAX': _p(12.0, 'largest horizontal velocity setpoint', 0.0, 20.0, 'm/s'),
    'MPC_TILTMAX_AIR': _p(45.0, 'largest tilt the position controller asks for', 20.0, 89.0, 'deg'),
    'MPC_THR_XY_MARG': _p(0.3, 'thrust kept for horizontal control when the vertical saturates', 0.0, 0.5),
}
TABLE = ParameterTable('px4', PARAMETERS)
NAMES = TABLE.names
#: PX4 holds every parameter as a float32: a gain vector holds those values.
DEFAULTS = TABLE.defaults


def check(values: dict, where: str = 'px4') -> dict:
    """``values`` (name -> number) as floats, each a PX4 parameter within PX4's range; ValueError naming
    the first that is unknown or out of range."""
    return TABLE.check(values, where)


def vector(values: dict | None = None, base: np.ndarray = DEFAULTS, where: str = 'px4') -> np.ndarray:
    """The gain vector (NAMES order) ``base`` (PX4's defaults) with ``values`` (checked, as the float32 PX4
    holds) in their places."""
    return TABLE.vector(values, base, where)


def alpha(cutoff: float, dt: float) -> float:
    """PX4's AlphaFilter factor dt / (tau + dt), tau = 1 / (2 pi cutoff); 1 (a pass-through) where the
    cutoff is 0 or not below half the sample rate."""
    if not 0.0 < cutoff < 0.5 / dt:
        return 1.0
    return dt / (1.0 / (2.0 * math.pi * cutoff) + dt)


def _rotors(params) -> np.ndarray:
    """The vehicle's rotors [n, 3]: x, y (FLU, m) and spin (+1 ccw) each."""
    return np.asarray(params.rotors or allocation.plus_layout(params.arm_length), dtype=float).reshape(-1, 3)


def normalised_allocation(params) -> tuple:
    """PX4's normalised mix and effectiveness of the vehicle ``params``'s rotors, in the model's FLU frame:
    (MIX [4 rotors, roll pitch yaw thrust], EFFECT [roll pitch yaw thrust, 4 rotors])."""
    rotors = _rotors(params)
    km = params.torque_coefficient / params.thrust_coefficient
    px, py = rotors[:, 0], -rotors[:, 1]         # FRD positions (CA_ROTORn_PX, PY)
    B = np.array([-py, px, km * rotors[:, 2], -np.ones(len(rotors))])   # CT 1: the normalised mix does not depend on it
    M = np.linalg.pinv(B)
    scale = np.ones(4)
    rp = []
    for axis in (0, 1):
        used = np.abs(M[:, axis]) > 1e-3
        rp.append(math.sqrt(np.sum(M[:, axis] ** 2) / (used.sum() / 2.0)) if used.any() else 1.0)
    scale[0] = scale[1] = max(rp)
    scale[2] = np.max(M[:, 2])
    thrust = np.abs(M[:, 3])[np.abs(M[:, 3]) > 1.1920929e-07]
    scale[3] = thrust.mean() if thrust.size else 1.0
    M_n = M / scale
    M_n[np.abs(M_n) < 1e-3] = 0.0
    flu = np.array([1.0, -1.0, -1.0, -1.0])      # (roll, pitch, yaw, thrust) FLU = these signs x FRD
    return M_n * flu, (scale[:, None] * B) * flu[:, None]


def law_vector(gains: np.ndarray, params, dt: float) -> np.ndarray:
    """The kernel's law [C, NL] of gain vectors ``gains`` [C, len(NAMES)] on the nominal vehicle ``params``
    at control step ``dt``."""
    g = np.atleast_2d(np.asarray(gains, dtype=float))
    mix, effect = normalised_allocation(params)
    out = np.empty((len(g), px4.NL))
    for c, row in enumerate(g):
        v = dict(zip(NAMES, row))
        yaw_w = min(max(v['MC_YAW_WEIGHT'], 0.0), 1.0)
        values = {
            'ATT_P_X': v['MC_ROLL_P'], 'ATT_P_Y': v['MC_PITCH_P'],
            'ATT_P_Z': v['MC_YAW_P'] / yaw_w if yaw_w > 1e-4 else v['MC_YAW_P'], 'YAW_WEIGHT': yaw_w,
            **{f'RATE_MAX_{a}': math.radians(v[f'MC_{axis}RATE_MAX']) for a, axis in zip('XYZ', ('ROLL', 'PITCH', 'YAW'))},
            **{f'RATE_{k}_{a}': v[f'MC_{axis}RATE_{k}'] * v[f'MC_{axis}RATE_K'] for k in 'PID'
               for a, axis in zip('XYZ', ('ROLL', 'PITCH', 'YAW'))},
            **{f'RATE_FF_{a}': v[f'MC_{axis}RATE_FF'] for a, axis in zip('XYZ', ('ROLL', 'PITCH', 'YAW'))},
            **{f'INT_LIM_{a}': v[f'MC_{axis}_INT_LIM'] for a, axis in zip('XYZ', ('RR', 'PR', 'YR'))},
            **dict(zip(('GYRO_B0', 'GYRO_B1', 'GYRO_B2', 'GYRO_A1', 'GYRO_A2'), biquad(v['IMU_GYRO_CUTOFF'], 1.0 / dt))),
            'DGYRO_ALPHA': alpha(v['IMU_DGYRO_CUTOFF'], dt), 'VZ_DOT_ALPHA': alpha(v['MPC_VELD_LP'], dt),
            'Z_P': v['MPC_Z_P'], 'VZ_P': v['MPC_Z_VEL_P_ACC'], 'VZ_I': v['MPC_Z_VEL_I_ACC'], 'VZ_D': v['MPC_Z_VEL_D_ACC'],
            'THR_HOVER': v['MPC_THR_HOVER'], 'THR_MIN': v['MPC_THR_MIN'], 'THR_MAX': v['MPC_THR_MAX'],
            'VZ_MAX_UP': v['MPC_Z_VEL_MAX_UP'], 'VZ_MAX_DN': v['MPC_Z_VEL_MAX_DN'],
            'XY_P': v['MPC_XY_P'], 'VXY_P': v['MPC_XY_VEL_P_ACC'], 'VXY_I': v['MPC_XY_VEL_I_ACC'],
            'VXY_D': v['MPC_XY_VEL_D_ACC'], 'VXY_MAX': v['MPC_XY_VEL_MAX'], 'TILT_MAX': math.radians(v['MPC_TILTMAX_AIR']),
            'THR_XY_MARG': v['MPC_THR_XY_MARG'],
            **{f'MIX_{i}{j}': mix[i, j] for i in range(4) for j in range(4)},
            **{f'EFFECT_{i}{j}': effect[i, j] for i in range(4) for j in range(4)}}
        out[c] = [values[name] for name in px4.LAW]
    return out


def hover_thrust(params) -> float:
    """The normalised thrust that hovers the vehicle ``params`` (rotor speeds spread over its range): the
    value PX4's hover-thrust estimator converges to, which its defaults' MPC_THR_HOVER only seeds."""
    per_rotor = params.mass * params.gravity / (params.thrust_coefficient * len(_rotors(params)))
    return (math.sqrt(per_rotor) - params.rotor_speed_min) / (params.rotor_speed_max - params.rotor_speed_min)


def defaults(params) -> np.ndarray:
    """PX4's default gain vector on the vehicle ``params``, MPC_THR_HOVER at the vehicle's hover thrust
    (within PX4's range) as its hover-thrust estimator would find it."""
    rng = PARAMETERS['MPC_THR_HOVER'].range
    return vector({'MPC_THR_HOVER': min(max(hover_thrust(params), rng.low), rng.high)})


#: The files ``read`` takes a gain set from, by suffix.
GAIN_FILES = ('.params', '.ulg', '.yaml', '.yml')


def read(path, params) -> np.ndarray:
    """The gain vector of a QGroundControl ``.params`` file, of the parameters a PX4 flight log (``.ulg``)
    began with, or of a px4 controller node's parameter file (``.yaml``, a run's ``best_gains.yaml``): PX4's defaults on ``params`` with the file's values in their places; ValueError naming a
    parameter of a ``.params`` file the family does not know, or a value out of PX4's range."""
    if str(path).endswith('.ulg'):
        return vector(from_log(ulog.read(path)), defaults(params), str(path))
    if str(path).endswith(('.yaml', '.yml')):
        return vector(node_values(path), defaults(params), str(path))
    return vector(qgc.read(path), defaults(params), str(path))


def node_values(path) -> dict:
    """The PX4 parameters of a px4 controller node's parameter file (a run's ``best_gains.yaml``)."""
    return TABLE.node_values(path)


def from_log(values: dict) -> dict:
    """The family's parameters among a vehicle's whole set (a log holds every PX4 parameter); MPC_THR_HOVER only
    with the hover-thrust estimator off (MPC_USE_HTE 0): on, PX4 flies the estimate, which ``defaults`` stands
    for with the vehicle's hover thrust."""
    out = {name: value for name, value in values.items() if name in PARAMETERS}
    if values.get('MPC_USE_HTE', 1.0) != 0.0:
        out.pop('MPC_THR_HOVER', None)
    return out


def parse(text: str, params) -> np.ndarray:
    """``NAME=VALUE,NAME=VALUE``: PX4's defaults on ``params`` with those values."""
    return TABLE.parse(text, defaults(params))
