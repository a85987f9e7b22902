"""ArduCopter's parameters of the attitude, rate and altitude controllers and the motors, declared once
(names, defaults, ranges and units as ArduPilot's parameter tables declare them: ArduCopter 4.5/4.6), and
the kernel's ``law`` vector made from them for a vehicle and a control step.

Sources (ArduPilot, GPL-3, read for these facts only): libraries/AC_AttitudeControl/AC_AttitudeControl.cpp
and .h (ATC_ANG_*_P, ATC_ACCEL_*_MAX, ATC_RATE_*_MAX, ATC_INPUT_TC, ATC_RATE_FF_ENAB, ATC_ANGLE_BOOST,
ATC_SLEW_YAW), AC_AttitudeControl_Multi.cpp and .h (ATC_RAT_*: AC_PID's P, I, D, FF, IMAX, FLTT, FLTE, FLTD,
PDMX, D_FF; ATC_THR_MIX_MAX), AC_PosControl.cpp and .h (PSC_POSZ_P, PSC_VELZ_*, PSC_ACCZ_*, PSC_POSXY_P,
PSC_VELXY_*, PSC_ANGLE_MAX), AC_WPNav.cpp (WPNAV_SPEED, WPNAV_ACCEL), ArduCopter/Parameters.cpp (ANGLE_MAX),
libraries/AP_Motors/AP_MotorsMulticopter.cpp (MOT_*), libraries/AP_InertialSensor (INS_GYRO_FILTER),
ArduCopter/Parameters.cpp (PILOT_SPEED_UP, PILOT_SPEED_DN, PILOT_ACCEL_Z); docs/flight_stacks.md names the
commits.
"""
from __future__ import annotations

import math

import numpy as np

from ...paramfiles import parm
from ...schema import Field, Range
from ...vehicles import allocation
from ..filters import biquad
from ..stack import ParameterTable
from . import law as ap


def _p(default, description, low=None, high=None, unit=''):
    return Field(default, description, unit, Range(low, high), read_only=False)


def _rate_pid(axis: str, name: str, p, i, d, ranges: dict, flte) -> dict:
    """One axis's ATC_RAT_<axis>_* (AC_PID) with its defaults and ArduPilot's ranges."""
    r = ranges
    return {
        f'ATC_RAT_{axis}_P': _p(p, f'{name} rate P: motor output per rate error', *r['P'], 's/rad'),
        f'ATC_RAT_{axis}_I': _p(i, f'{name} rate I', *r['I'], '1/rad'),
        f'ATC_RAT_{axis}_D': _p(d, f'{name} rate D, on the filtered rate error', *r['D'], 's^2/rad'),
        f'ATC_RAT_{axis}_FF': _p(0.0, f'{name} rate feed-forward on the target', 0.0, 0.5, 's/rad'),
        f'ATC_RAT_{axis}_IMAX': _p(0.5, f'{name} rate integrator limit, motor output', 0.0, 1.0),
        f'ATC_RAT_{axis}_FLTT': _p(20.0, f'{name} rate target filter', *r['FLTT'], 'Hz'),
        f'ATC_RAT_{axis}_FLTE': _p(flte, f'{name} rate error filter, 0 for none', *r['FLTE'], 'Hz'),
        f'ATC_RAT_{axis}_FLTD': _p(20.0, f'{name} rate derivative filter', *r['FLTD'], 'Hz'),
        f'ATC_RAT_{axis}_PDMX': _p(0.0, f'{name} rate limit of P + D, 0 for none', 0.0, 1.0),
        f'ATC_RAT_{axis}_D_FF': _p(0.0, f'{name} rate derivative feed-forward on the target', 0.0, 0.02, 's^2/rad'),
    }


_RP = {'P': (0.01, 0.5), 'I': (0.01, 2.0), 'D': (0.0, 0.05), 'FLTT': (5.0, 100.0), 'FLTE': (0.0, 100.0),
       'FLTD': (5.0, 100.0)}
# The yaw D to 0.05 (the roll and pitch D's): the X500 V2 frame tune's 0.0222 passes the 0.02 of its @Range.
_Y = {'P': (0.1, 2.5), 'I': (0.01, 1.0), 'D': (0.0, 0.05), 'FLTT': (1.0, 50.0), 'FLTE': (0.0, 20.0),
      'FLTD': (5.0, 50.0)}
#: ArduCopter's parameters the family flies, in the order of a gain vector.
PARAMETERS = {
    # Angle P within AutoTune's AUTOTUNE_SP_MIN..MAX (0.5..40): the X500 V2 frame tune's 26.4 passes the
    # 3..12 its @Range advises, which ArduPilot does not enforce.
    'ATC_ANG_RLL_P': _p(4.5, 'roll angle P: rate target per angle error', 0.5, 40.0, '1/s'),
    'ATC_ANG_PIT_P': _p(4.5, 'pitch angle P', 0.5, 40.0, '1/s'),
    'ATC_ANG_YAW_P': _p(4.5, 'yaw angle P', 0.5, 40.0, '1/s'),
    'ATC_ACCEL_R_MAX': _p(110000.0, 'roll acceleration limit, 0 for none', 0.0, 180000.0, 'cdeg/s^2'),
    'ATC_ACCEL_P_MAX': _p(110000.0, 'pitch acceleration limit, 0 for none', 0.0, 180000.0, 'cdeg/s^2'),
    'ATC_ACCEL_Y_MAX': _p(27000.0, 'yaw acceleration limit, 0 for none', 0.0, 72000.0, 'cdeg/s^2'),
    'ATC_RATE_R_MAX': _p(0.0, 'roll rate limit, 0 for none', 0.0, 1080.0, 'deg/s'),
    'ATC_RATE_P_MAX': _p(0.0, 'pitch rate limit, 0 for none', 0.0, 1080.0, 'deg/s'),
    'ATC_RATE_Y_MAX': _p(0.0, 'yaw rate limit, 0 for none', 0.0, 1080.0, 'deg/s'),
    'ATC_INPUT_TC': _p(0.15, 'attitude input time constant', 0.0, 1.0, 's'),
    'ATC_RATE_FF_ENAB': _p(1.0, 'body-frame rate feed-forward and input shaping (1) or none (0)', 0.0, 1.0),
    'ATC_ANGLE_BOOST': _p(1.0, 'throttle raised with the lean angle (1) or not (0)', 0.0, 1.0),
    'ATC_SLEW_YAW': _p(6000.0, 'yaw target slew limit', 500.0, 18000.0, 'cdeg/s'),
    **_rate_pid('RLL', 'roll', 0.135, 0.135, 0.0036, _RP, 0.0),
    **_rate_pid('PIT', 'pitch', 0.135, 0.135, 0.0036, _RP, 0.0),
    **_rate_pid('YAW', 'yaw', 0.18, 0.018, 0.0, _Y, 2.5),
    'ATC_THR_MIX_MAX': _p(0.5, 'throttle-vs-attitude priority in flight', 0.5, 0.9),
    'INS_GYRO_FILTER': _p(20.0, 'gyro low-pass (2nd-order) cutoff, 0 for none', 0.0, 256.0, 'Hz'),
    'PSC_POSZ_P': _p(1.0, 'altitude P: climb rate per altitude error', 1.0, 3.0, '1/s'),
    'PSC_VELZ_P': _p(5.0, 'climb rate P: acceleration per climb rate error', 1.0, 8.0, '1/s'),
    'PSC_VELZ_I': _p(0.0, 'climb rate I (0, the default, off; @Range 0.02..1)', 0.0, 1.0, '1/s^2'),
    'PSC_VELZ_D': _p(0.0, 'climb rate D', 0.0, 1.0),
    'PSC_VELZ_FF': _p(0.0, 'climb rate feed-forward', 0.0, 1.0),
    'PSC_VELZ_IMAX': _p(1000.0, 'climb rate integrator limit (its @Range says 1..8, below its own default)', 1.0,
                        1000.0, 'cm/s^2'),
    'PSC_VELZ_FLTE': _p(5.0, 'climb rate error filter, 0 for none', 0.0, 100.0, 'Hz'),
    'PSC_VELZ_FLTD': _p(5.0, 'climb rate derivative filter, 0 for none', 0.0, 100.0, 'Hz'),
    'PSC_ACCZ_P': _p(0.5, 'vertical acceleration P: throttle x 1000 per cm/s^2', 0.2, 1.5),
    'PSC_ACCZ_I': _p(1.0, 'vertical acceleration I', 0.0, 3.0),
    'PSC_ACCZ_D': _p(0.0, 'vertical acceleration D', 0.0, 0.4),
    'PSC_ACCZ_IMAX': _p(800.0, 'vertical acceleration integrator limit (at least the hover throttle)', 0.0, 1000.0,
                        'throttle x 1000'),
    'PSC_ACCZ_FLTT': _p(0.0, 'vertical acceleration target filter, 0 for none', 0.0, 100.0, 'Hz'),
    'PSC_ACCZ_FLTE': _p(20.0, 'vertical acceleration error filter, 0 for none', 0.0, 100.0, 'Hz'),
    'PSC_ACCZ_FLTD': _p(0.0, 'vertical acceleration derivative filter, 0 for none', 0.0, 100.0, 'Hz'),
    'PILOT_SPEED_UP': _p(250.0, 'largest climb rate', 50.0, 500.0, 'cm/s'),
    'PILOT_SPEED_DN': _p(0.0, 'largest descent rate, 0 for PILOT_SPEED_UP', 0.0, 500.0, 'cm/s'),
    'PILOT_ACCEL_Z': _p(250.0, 'vertical acceleration limit of the altitude P', 50.0, 500.0, 'cm/s^2'),
    'MOT_THST_EXPO': _p(0.65, 'thrust curve: thrust = (1 - e) x + e x^2 of the actuator x', -1.0, 1.0),
    'MOT_SPIN_MIN': _p(0.15, 'actuator at zero thrust, of the output range', 0.0, 0.3),
    'MOT_SPIN_MAX': _p(0.95, 'actuator at full thrust, of the output range', 0.9, 1.0),
    'MOT_THST_HOVER': _p(0.35, 'throttle that hovers', 0.2, 0.8),
    'MOT_YAW_HEADROOM': _p(200.0, 'yaw kept before roll and pitch are cut', 0.0, 500.0, 'PWM'),
    # The horizontal position controller of missions (AC_PosControl's _POSXY_, _VELXY_, _ANGLE_MAX; ArduCopter's
    # ANGLE_MAX; AC_WPNav's WPNAV_SPEED and WPNAV_ACCEL, which Auto and Guided set as its correction limits).
    'PSC_POSXY_P': _p(1.0, 'horizontal position P: speed per position error', 0.5, 2.0, '1/s'),
    'PSC_VELXY_P': _p(2.0, 'horizontal velocity P: acceleration per velocity error', 0.1, 6.0, '1/s'),
    'PSC_VELXY_I': _p(1.0, 'horizontal velocity I', 0.02, 1.0, '1/s^2'),
    'PSC_VELXY_D': _p(0.5, 'horizontal velocity D, on the filtered velocity error', 0.0, 1.0),
    'PSC_VELXY_IMAX': _p(1000.0, 'horizontal velocity integrator limit', 0.0, 4500.0, 'cm/s^2'),
    'PSC_VELXY_FLTE': _p(5.0, 'horizontal velocity error filter, 0 for none', 0.0, 100.0, 'Hz'),
    'PSC_VELXY_FLTD': _p(5.0, 'horizontal velocity derivative filter, 0 for none', 0.0, 100.0, 'Hz'),
    'PSC_VELXY_FF': _p(0.0, 'horizontal velocity feed-forward on the target', 0.0, 6.0),
    'PSC_ANGLE_MAX': _p(0.0, 'largest lean the position controller asks for, 0 for ANGLE_MAX', 0.0, 45.0, 'deg'),
    'ANGLE_MAX': _p(4500.0, 'largest lean angle', 1000.0, 8000.0, 'cdeg'),
    'WPNAV_SPEED': _p(1000.0, 'horizontal speed of a mission, the position P\'s correction limit', 20.0, 2000.0,
                      'cm/s'),
    'WPNAV_ACCEL': _p(250.0, 'horizontal acceleration of a mission, the position P\'s square-root limit', 50.0,
                      500.0, 'cm/s^2'),
}
TABLE = ParameterTable('ardupilot', PARAMETERS)
NAMES = TABLE.names
#: ArduPilot holds every parameter as a float32: a gain vector holds those values.
DEFAULTS = TABLE.defaults

#: The community tune of the Holybro X500 V2 in ArduPilot's Tools/Frame_params/Holybro-X500v2-bdshot.param
#: (commit e7e725f958f31d9721272d9756ecf9c303d78a18, the last with ArduCopter 4.5/4.6 names): its gains and
#: motor figures this family flies (its harmonic notch, battery and ESC settings are not modelled).
#: MOT_THST_HOVER (0.2905434 there) is learned in flight (MOT_HOVER_LEARN 2), so a vehicle starts from its
#: own hover throttle as with the defaults.
FRAME_TUNE = {
    'ATC_ACCEL_P_MAX': 165167.5, 'ATC_ACCEL_R_MAX': 176726.4, 'ATC_ACCEL_Y_MAX': 35955.46,
    'ATC_ANG_PIT_P': 21.2236, 'ATC_ANG_RLL_P': 26.35878, 'ATC_ANG_YAW_P': 8.53887,
    'ATC_RAT_PIT_D': 0.005201788, 'ATC_RAT_PIT_FLTD': 21.0, 'ATC_RAT_PIT_FLTT': 21.0, 'ATC_RAT_PIT_I': 0.1466683,
    'ATC_RAT_PIT_P': 0.1466683, 'ATC_RAT_RLL_D': 0.004905871, 'ATC_RAT_RLL_FLTD': 21.0, 'ATC_RAT_RLL_FLTT': 21.0,
    'ATC_RAT_RLL_I': 0.1255951, 'ATC_RAT_RLL_P': 0.1255951, 'ATC_RAT_YAW_D': 0.02224096, 'ATC_RAT_YAW_FLTD': 10.0,
    'ATC_RAT_YAW_FLTE': 1.3176, 'ATC_RAT_YAW_FLTT': 21.0, 'ATC_RAT_YAW_I': 0.1204564, 'ATC_RAT_YAW_P': 1.204564,
    'MOT_SPIN_MIN': 0.09, 'PSC_ACCZ_I': 0.6, 'PSC_ACCZ_P': 0.3,
}
def check(values: dict, where: str = 'ardupilot') -> dict:
    """``values`` as floats, each an ArduCopter parameter of the family within ArduPilot's range; ValueError
    naming the first that is unknown or out of range."""
    return TABLE.check(values, where)


def vector(values: dict | None = None, base: np.ndarray = DEFAULTS, where: str = 'ardupilot') -> np.ndarray:
    """The gain vector (NAMES order) ``base`` with ``values`` (checked, as float32) in their places."""
    return TABLE.vector(values, base, where)


def lowpass_alpha(cutoff: float, dt: float) -> float:
    """AP_Math's calc_lowpass_alpha_dt: dt / (dt + 1 / (2 pi cutoff)); 1 (a pass-through) for a cutoff of 0."""
    if dt < 0.0 or cutoff <= 0.0:
        return 1.0
    return dt / (dt + 1.0 / (2.0 * math.pi * cutoff))


def _rotors(params) -> np.ndarray:
    """The vehicle's rotors [n, 3]: x, y (FLU, m) and spin (+1 ccw) each."""
    return np.asarray(params.rotors or allocation.plus_layout(params.arm_length), dtype=float).reshape(-1, 3)


def factors(params) -> np.ndarray:
    """AP_MotorsMatrix's roll, pitch and yaw factors [3, rotors] of the vehicle's rotors: each rotor's body
    torque per unit of its thrust, normalised to at most 0.5 in size per axis (normalise_rpy_factors), in the
    model's FLU frame (ArduPilot's FRD factors times 1, -1, -1, as the inputs are)."""
    rotors = _rotors(params)
    A = allocation.matrix(rotors.ravel(), params.thrust_coefficient, params.torque_coefficient)
    out = A[1:4] / A[0]
    for axis in range(3):
        top = np.max(np.abs(out[axis]))
        if top > 0.0:
            out[axis] = 0.5 * out[axis] / top
    return out


def law_vector(gains: np.ndarray, params, dt: float) -> np.ndarray:
    """The kernel's law [C, NL] of gain vectors ``gains`` [C, len(NAMES)] on the nominal vehicle ``params``
    at control step ``dt``."""
    g = np.atleast_2d(np.asarray(gains, dtype=float))
    if len(_rotors(params)) != 4:
        raise ValueError(f'controller ardupilot flies quadrotors (4 rotors), got {len(_rotors(params))}')
    f = factors(params)
    out = np.empty((len(g), ap.NL))
    for c, row in enumerate(g):
        v = dict(zip(NAMES, row))
        rate_y = math.radians(v['ATC_RATE_Y_MAX'])
        slew = math.radians(v['ATC_SLEW_YAW'] / 100.0)
        down = v['PILOT_SPEED_DN'] if v['PILOT_SPEED_DN'] > 0.0 else v['PILOT_SPEED_UP']
        accel_z, pos_p = v['PILOT_ACCEL_Z'], v['PSC_POSZ_P']
        values = {
            **{f'ANG_P_{a}': v[f'ATC_ANG_{n}_P'] for a, n in zip('XYZ', ('RLL', 'PIT', 'YAW'))},
            **{f'ACCEL_MAX_{a}': math.radians(v[f'ATC_ACCEL_{n}_MAX'] / 100.0) for a, n in zip('XYZ', 'RPY')},
            **{f'RATE_MAX_{a}': math.radians(v[f'ATC_RATE_{n}_MAX']) for a, n in zip('XYZ', 'RPY')},
            'INPUT_TC': v['ATC_INPUT_TC'], 'RATE_FF_ENAB': float(v['ATC_RATE_FF_ENAB'] >= 0.5),
            'ANGLE_BOOST': float(v['ATC_ANGLE_BOOST'] >= 0.5), 'SLEW_YAW': min(rate_y, slew) if rate_y > 0.0 else slew,
            'THR_MIX': v['ATC_THR_MIX_MAX'],
            **dict(zip(('GYRO_B0', 'GYRO_B1', 'GYRO_B2', 'GYRO_A1', 'GYRO_A2'), biquad(v['INS_GYRO_FILTER'], 1.0 / dt))),
            'POSZ_P': pos_p, 'POSZ_ACCEL': accel_z,
            'POSZ_ERR_MIN': _error_limit(-down, pos_p, accel_z), 'POSZ_ERR_MAX': _error_limit(v['PILOT_SPEED_UP'],
                                                                                             pos_p, accel_z),
            **{f'VELZ_{k}': v[f'PSC_VELZ_{k}'] for k in ('P', 'I', 'D', 'FF', 'IMAX')},
            'VELZ_ALPHA_E': lowpass_alpha(v['PSC_VELZ_FLTE'], dt), 'VELZ_ALPHA_D': lowpass_alpha(v['PSC_VELZ_FLTD'], dt),
            **{f'ACCZ_{k}': v[f'PSC_ACCZ_{k}'] for k in ('P', 'I', 'D', 'IMAX')},
            **{f'ACCZ_ALPHA_{k}': lowpass_alpha(v[f'PSC_ACCZ_FLT{k}'], dt) for k in 'TED'},
            'THR_ALPHA': lowpass_alpha(THROTTLE_CUTOFF, dt), 'THST_EXPO': v['MOT_THST_EXPO'],
            'SPIN_MIN': v['MOT_SPIN_MIN'], 'SPIN_MAX': v['MOT_SPIN_MAX'], 'THST_HOVER': v['MOT_THST_HOVER'],
            'YAW_HEADROOM': 0.001 * v['MOT_YAW_HEADROOM'],
            'POSXY_P': v['PSC_POSXY_P'], 'POSXY_ACCEL': v['WPNAV_ACCEL'],
            'POSXY_ERR_MAX': _error_limit(v['WPNAV_SPEED'], v['PSC_POSXY_P'], v['WPNAV_ACCEL']),
            **{f'VELXY_{k}': v[f'PSC_VELXY_{k}'] for k in ('P', 'I', 'D', 'FF', 'IMAX')},
            'VELXY_ALPHA_E': lowpass_alpha(v['PSC_VELXY_FLTE'], dt),
            'VELXY_ALPHA_D': lowpass_alpha(v['PSC_VELXY_FLTD'], dt),
            'LEAN_MAX': math.radians(v['PSC_ANGLE_MAX'] if v['PSC_ANGLE_MAX'] > 0.0 else v['ANGLE_MAX'] / 100.0),
            'ANGLE_LIMIT_ALPHA': dt / (dt + ANGLE_LIMIT_TC),
            **{f'{name}_FACTOR_{r}': f[axis, r] for axis, name in enumerate(('ROLL', 'PITCH', 'YAW')) for r in range(4)}}
        for a, n in zip('XYZ', ('RLL', 'PIT', 'YAW')):
            values.update({f'RAT_{a}_{k}': v[f'ATC_RAT_{n}_{k}'] for k in ('P', 'I', 'D', 'FF', 'IMAX', 'PDMX')})
            values[f'RAT_{a}_DFF'] = v[f'ATC_RAT_{n}_D_FF']
            values.update({f'RAT_{a}_ALPHA_{k}': lowpass_alpha(v[f'ATC_RAT_{n}_FLT{k}'], dt) for k in 'TED'})
        out[c] = [values[name] for name in ap.LAW]
    return out


#: AC_PosControl's throttle filter cutoff (POSCONTROL_THROTTLE_CUTOFF_FREQ_HZ), Hz.
THROTTLE_CUTOFF = 2.0
#: AC_AttitudeControl's time constant of the throttle's lean-angle limit (ATC_ANG_LIM_TC's default), s.
ANGLE_LIMIT_TC = 1.0


def _error_limit(speed: float, p: float, accel: float) -> float:
    """AC_P_1D::set_limits: the position error at which the square-root controller reaches ``speed``."""
    if p <= 0.0 or speed == 0.0:
        return 0.0
    if abs(speed) < accel / p:
        return speed / p
    stopping = 0.5 * accel / (p * p) + speed * speed / (2.0 * accel)
    return math.copysign(stopping, speed)


def hover_throttle(params, values: dict | None = None) -> float:
    """The throttle that hovers the vehicle ``params`` through the motors' thrust curve and spin range of the
    gain vector ``values`` (default: ArduPilot's): what MOT_HOVER_LEARN converges MOT_THST_HOVER to."""
    v = dict(zip(NAMES, DEFAULTS)) if values is None else values
    rotors = _rotors(params)
    w = math.sqrt(params.mass * params.gravity / (params.thrust_coefficient * len(rotors)))
    actuator = (w - params.rotor_speed_min) / (params.rotor_speed_max - params.rotor_speed_min)
    x = min(max((actuator - v['MOT_SPIN_MIN']) / (v['MOT_SPIN_MAX'] - v['MOT_SPIN_MIN']), 0.0), 1.0)
    e = v['MOT_THST_EXPO']
    return (1.0 - e) * x + e * x * x


#: The motors' thrust curve and output range: the hover throttle is learned through them.
MOTOR_CURVE = ('MOT_THST_EXPO', 'MOT_SPIN_MIN', 'MOT_SPIN_MAX')


def _hover(params, base: np.ndarray) -> np.ndarray:
    rng = PARAMETERS['MOT_THST_HOVER'].range
    hover = min(max(hover_throttle(params, dict(zip(NAMES, base))), rng.low), rng.high)
    return vector({'MOT_THST_HOVER': hover}, base)


def defaults(params) -> np.ndarray:
    """ArduPilot's default gain vector on the vehicle ``params``, MOT_THST_HOVER at the vehicle's hover
    throttle (within ArduPilot's range) as MOT_HOVER_LEARN would learn it."""
    return _hover(params, DEFAULTS)


def frame_tune(params) -> np.ndarray:
    """The Holybro X500 V2 frame tune (:data:`FRAME_TUNE`) over ArduPilot's defaults, its hover throttle
    learned on the vehicle ``params``."""
    return _hover(params, vector(FRAME_TUNE, DEFAULTS, 'FRAME_TUNE'))


#: The files ``read`` takes a gain set from, by suffix.
GAIN_FILES = ('.parm', '.param', '.yaml', '.yml')
#: The parameter groups the family flies: a name in them it does not know is refused (a typo), while the
#: rest of a vehicle's file (ArduPilot saves every parameter) is left out.
GROUPS = ('ATC_ANG_', 'ATC_RAT_', 'ATC_ACCEL_', 'ATC_RATE_', 'PSC_POSZ_', 'PSC_VELZ_', 'PSC_ACCZ_', 'PSC_POSXY_',
          'PSC_VELXY_')
#: ArduPilot's parameters in those groups that the family does not model: accepted at 0, their "off".
OFF = frozenset({*(f'ATC_RAT_{a}_{k}' for a in ('RLL', 'PIT', 'YAW') for k in ('SMAX', 'NTF', 'NEF')),
                 *(f'PSC_ACCZ_{k}' for k in ('FF', 'PDMX', 'D_FF', 'SMAX', 'NTF', 'NEF'))})


def file_values(values: dict, where: str) -> dict:
    """The family's parameters among a vehicle's ``values`` (a ``.parm`` file's); ValueError naming one in the
    family's groups it does not know, or one it does not model that is not 0 (off)."""
    out = {}
    for name, value in values.items():
        if name in PARAMETERS:
            out[name] = value
        elif name in OFF:
            if value != 0.0:
                raise ValueError(f'{where}: {name} = {value:g} is not modelled by the ardupilot family; it must be 0 '
                                 '(off) here')
        elif name.startswith(GROUPS):
            group = next(g for g in GROUPS if name.startswith(g))
            raise ValueError(f'{where}: {name!r} is not a parameter of the ardupilot family (its {group}* are '
                             f'{", ".join(n for n in NAMES if n.startswith(group))})')
    return out


def read(path, params) -> np.ndarray:
    """The gain vector of a Mission Planner / MAVProxy ``.parm`` (``.param``) file or of an ardupilot controller
    node's parameter file (``.yaml``, a run's ``best_gains.yaml``): ArduPilot's defaults on ``params`` with the
    file's values of the family's parameters in their places (:func:`file_values`: a whole vehicle's file holds
    many more, which are left out), the hover throttle learned through the file's motor curve where it sets one
    and no MOT_THST_HOVER; ValueError naming a value out of ArduPilot's range, a parameter of the
    family's groups it does not know, or a malformed line."""
    values = (TABLE.node_values(path) if str(path).endswith(('.yaml', '.yml'))
              else file_values(parm.read(path), str(path)))
    if 'MOT_THST_HOVER' not in values and any(name in values for name in MOTOR_CURVE):   # learned through them
        return _hover(params, vector(values, DEFAULTS, str(path)))
    return vector(values, defaults(params), str(path))


def parse(text: str, params) -> np.ndarray:
    """``NAME=VALUE,NAME=VALUE``: ArduPilot's defaults on ``params`` with those values."""
    return TABLE.parse(text, defaults(params))
