"""ArduCopter's attitude, rate and altitude control on one drone, as numba functions the kernels call:
AC_AttitudeControl's Euler-angle input with its square-root input shaping and acceleration limits, the
quaternion attitude controller (thrust vector first, then heading), the rate PIDs (AC_PID: target, error
and derivative filters, P, I within IMAX frozen against motor limits, D, FF, D_FF, PDMX), AC_PosControl's
vertical position P (square root, speed limits), velocity PID and acceleration PID with MOT_THST_HOVER
and angle boost, and AP_MotorsMatrix's mix (yaw headroom, roll and pitch scaled to fit, throttle
adjusted) through the thrust curve (MOT_THST_EXPO, MOT_SPIN_MIN/MAX). On a mission (``model.reference``)
AC_PosControl's horizontal controller makes the roll and pitch targets (position P by the square root within
WPNAV_SPEED and WPNAV_ACCEL, the 2-D velocity PID with its filters and its integrator held against the
acceleration limit, the trajectory's velocity and acceleration fed forward, the acceleration limited by the
lean angle, then accel_to_lean_angles) and its vertical one takes the trajectory's climb rate and vertical
acceleration as feed-forward (docs/missions.md). ArduCopter's fast-loop order: the
rate PIDs and the motors act on the targets of the step before, then the attitude and altitude
controllers make the next ones (docs/flight_stacks.md names the sources, ArduPilot at 5ecd6a1c, and what
is not modelled).

The arithmetic is ArduPilot's in float64, in the model's FLU body and z-up world frames: every step is
covariant under the half turn about x that maps them onto ArduPilot's FRD and NED (the thrust axis is
body +z here, the mixer's factors are each rotor's torque per thrust in the same frame). Vertical
quantities are in ArduPilot's centimetres. Per candidate the kernels get the ``law`` vector (entries
named by :data:`LAW`, made by :func:`~dronetune_ros.controllers.ardupilot.parameters.law_vector`); per
drone the controller keeps its state in a ``mem`` row (entries named by :data:`MEM`).
"""
import math

from numba import njit

from ...model.jit import OPTS as _OPTS
from ...model import kernel
from ...model.reference import AX, MISSION, PSI, VX, X, Z
from ..rotations import body_rates, euler_quaternion, product as _product

_AXES = ('X', 'Y', 'Z')
_PID = ('P', 'I', 'D', 'FF', 'IMAX', 'ALPHA_T', 'ALPHA_E', 'ALPHA_D', 'PDMX', 'DFF')
#: The per-candidate law vector: angle P, acceleration limits (rad/s^2, 0 none) and rate limits (rad/s, 0
#: none) per axis, the input time constant, rate feed-forward and angle boost switches, the yaw slew limit
#: (rad/s); each axis's rate PID (P, I, D, FF, IMAX, the target, error and derivative filters' factors,
#: PDMX, D_FF); the gyro filter's biquad; the throttle mix; the vertical position P with its error limits
#: and acceleration limit (cm, cm/s^2); the vertical velocity PID (P, I, D, FF, IMAX, error and derivative
#: filter factors) and acceleration PID (P, I, D, IMAX, target, error, derivative filter factors); the
#: motors' throttle filter factor, thrust curve, spin range, hover throttle and yaw headroom; each rotor's
#: roll, pitch and yaw factor.
LAW = (*(f'ANG_P_{a}' for a in _AXES), *(f'ACCEL_MAX_{a}' for a in _AXES), *(f'RATE_MAX_{a}' for a in _AXES),
       'INPUT_TC', 'RATE_FF_ENAB', 'ANGLE_BOOST', 'SLEW_YAW',
       *(f'RAT_{a}_{k}' for a in _AXES for k in _PID),
       'GYRO_B0', 'GYRO_B1', 'GYRO_B2', 'GYRO_A1', 'GYRO_A2', 'THR_MIX',
       'POSZ_P', 'POSZ_ERR_MIN', 'POSZ_ERR_MAX', 'POSZ_ACCEL',
       'VELZ_P', 'VELZ_I', 'VELZ_D', 'VELZ_FF', 'VELZ_IMAX', 'VELZ_ALPHA_E', 'VELZ_ALPHA_D',
       'ACCZ_P', 'ACCZ_I', 'ACCZ_D', 'ACCZ_IMAX', 'ACCZ_ALPHA_T', 'ACCZ_ALPHA_E', 'ACCZ_ALPHA_D',
       'THR_ALPHA', 'THST_EXPO', 'SPIN_MIN', 'SPIN_MAX', 'THST_HOVER', 'YAW_HEADROOM',
       *(f'{f}_FACTOR_{r}' for f in ('ROLL', 'PITCH', 'YAW') for r in range(4)),
       'POSXY_P', 'POSXY_ERR_MAX', 'POSXY_ACCEL', 'VELXY_P', 'VELXY_I', 'VELXY_D', 'VELXY_FF', 'VELXY_IMAX',
       'VELXY_ALPHA_E', 'VELXY_ALPHA_D', 'LEAN_MAX', 'ANGLE_LIMIT_ALPHA')
(ANG_P, ACCEL_MAX, RATE_MAX, INPUT_TC, RATE_FF_ENAB, ANGLE_BOOST, SLEW_YAW, RAT, GYRO, THR_MIX, POSZ_P,
 POSZ_ERR_MIN, POSZ_ERR_MAX, POSZ_ACCEL, VELZ, ACCZ_P, ACCZ_I, ACCZ_D, ACCZ_IMAX, ACCZ_ALPHA_T, ACCZ_ALPHA_E,
 ACCZ_ALPHA_D, THR_ALPHA, THST_EXPO, SPIN_MIN, SPIN_MAX, THST_HOVER, YAW_HEADROOM, ROLL_FACTOR, PITCH_FACTOR,
 YAW_FACTOR) = (LAW.index(n) for n in (
    'ANG_P_X', 'ACCEL_MAX_X', 'RATE_MAX_X', 'INPUT_TC', 'RATE_FF_ENAB', 'ANGLE_BOOST', 'SLEW_YAW', 'RAT_X_P',
    'GYRO_B0', 'THR_MIX', 'POSZ_P', 'POSZ_ERR_MIN', 'POSZ_ERR_MAX', 'POSZ_ACCEL', 'VELZ_P', 'ACCZ_P', 'ACCZ_I',
    'ACCZ_D', 'ACCZ_IMAX', 'ACCZ_ALPHA_T', 'ACCZ_ALPHA_E', 'ACCZ_ALPHA_D', 'THR_ALPHA', 'THST_EXPO', 'SPIN_MIN',
    'SPIN_MAX', 'THST_HOVER', 'YAW_HEADROOM', 'ROLL_FACTOR_0', 'PITCH_FACTOR_0', 'YAW_FACTOR_0'))
(POSXY_P, POSXY_ERR_MAX, POSXY_ACCEL, VELXY_P, VELXY_I, VELXY_D, VELXY_FF, VELXY_IMAX, VELXY_ALPHA_E, VELXY_ALPHA_D,
 LEAN_MAX, ANGLE_LIMIT_ALPHA) = (LAW.index(n) for n in (
    'POSXY_P', 'POSXY_ERR_MAX', 'POSXY_ACCEL', 'VELXY_P', 'VELXY_I', 'VELXY_D', 'VELXY_FF', 'VELXY_IMAX',
    'VELXY_ALPHA_E', 'VELXY_ALPHA_D', 'LEAN_MAX', 'ANGLE_LIMIT_ALPHA'))
NPID = len(_PID)
(K_P, K_I, K_D, K_FF, K_IMAX, K_ALPHA_T, K_ALPHA_E, K_ALPHA_D, K_PDMX, K_DFF) = range(NPID)
NL = len(LAW)
_PID_STATE = ('TARGET', 'ERROR', 'DERIV', 'INT', 'TARGET_DERIV')
#: A drone's controller state: the attitude target (quaternion), its Euler-rate and body-rate targets, the
#: rate target the rate PIDs follow, the feed-forward scalar and thrust angle of the last attitude step;
#: each rate PID's filtered target, error, derivative, integrator and target derivative; the gyro filter's
#: delay elements; the motors' limit flags (roll, pitch, yaw, throttle lower, upper), throttle input, its
#: filtered value and the average-maximum throttle; the vertical velocity PID (error, derivative,
#: integrator) and acceleration PID (target, error, derivative, integrator), the last vertical speed,
#: whether the controller has started, and on missions the horizontal velocity PID (error, derivative,
#: integrator, each x and y), the last step's acceleration limit vector and the throttle's lean-angle limit.
MEM = ('ATT_W', 'ATT_X', 'ATT_Y', 'ATT_Z', *(f'EULER_RATE_{a}' for a in _AXES), *(f'ANG_VEL_{a}' for a in _AXES),
       *(f'RATE_TARGET_{a}' for a in _AXES), 'FF_SCALAR', 'THRUST_ANGLE',
       *(f'PID_{a}_{k}' for a in _AXES for k in _PID_STATE), *(f'GYRO_{a}{k}' for a in _AXES for k in (1, 2)),
       'LIMIT_ROLL', 'LIMIT_PITCH', 'LIMIT_YAW', 'LIMIT_LOWER', 'LIMIT_UPPER', 'THROTTLE_IN', 'THROTTLE_FILT',
       'THROTTLE_AVG_MAX', 'VELZ_ERROR', 'VELZ_DERIV', 'VELZ_INT', 'ACCZ_TARGET', 'ACCZ_ERROR', 'ACCZ_DERIV',
       'ACCZ_INT', 'VZ_PREV', 'STARTED', 'VELXY_ERROR_X', 'VELXY_ERROR_Y', 'VELXY_DERIV_X', 'VELXY_DERIV_Y',
       'VELXY_INT_X', 'VELXY_INT_Y', 'LIMIT_X', 'LIMIT_Y', 'ALTHOLD_LEAN')
(M_ATT, M_EULER_RATE, M_ANG_VEL, M_RATE_TARGET, M_FF_SCALAR, M_THRUST_ANGLE, M_PID, M_GYRO, M_LIMIT, M_THROTTLE_IN,
 M_THROTTLE_FILT, M_THROTTLE_AVG_MAX, M_VELZ, M_ACCZ, M_VZ_PREV, M_STARTED) = (MEM.index(n) for n in (
    'ATT_W', 'EULER_RATE_X', 'ANG_VEL_X', 'RATE_TARGET_X', 'FF_SCALAR', 'THRUST_ANGLE', 'PID_X_TARGET', 'GYRO_X1',
    'LIMIT_ROLL', 'THROTTLE_IN', 'THROTTLE_FILT', 'THROTTLE_AVG_MAX', 'VELZ_ERROR', 'ACCZ_TARGET', 'VZ_PREV',
    'STARTED'))
M_VELXY_ERROR, M_VELXY_DERIV, M_VELXY_INT, M_LIMIT_XY, M_ALTHOLD_LEAN = (MEM.index(n) for n in (
    'VELXY_ERROR_X', 'VELXY_DERIV_X', 'VELXY_INT_X', 'LIMIT_X', 'ALTHOLD_LEAN'))
NPS = len(_PID_STATE)
NM = len(MEM)
#: ArduPilot's float epsilon (is_zero, is_positive) and its attitude controller's constants
#: (AC_AttitudeControl.h): the stability controller's acceleration limits, the thrust error above which
#: the heading is corrected less, the largest heading error.
FLT_EPSILON = 1.1920929e-07
RP_ACCEL_MIN, RP_ACCEL_MAX = math.radians(40.0), math.radians(720.0)
Y_ACCEL_MIN, Y_ACCEL_MAX = math.radians(10.0), math.radians(120.0)
THRUST_ERROR_ANGLE, YAW_MAX_ERROR_ANGLE = math.radians(30.0), math.radians(45.0)
GRAVITY_CMSS = 980.665   # GRAVITY_MSS x 100
#: AC_AttitudeControl's lean-angle limit from the throttle: the throttle share of the maximum it leaves room
#: for (AC_ATTITUDE_CONTROL_ANGLE_LIMIT_THROTTLE_MAX) and the least limit (AC_ATTITUDE_CONTROL_ANGLE_LIMIT_MIN).
ANGLE_LIMIT_THROTTLE_MAX, ANGLE_LIMIT_MIN = 0.8, math.radians(10.0)


@njit(**_OPTS)
def _clip(x, lo, hi):
    return min(max(x, lo), hi)


@njit(**_OPTS)
def _wrap_pi(a):
    """ArduPilot's wrap_PI: ``a`` unchanged within [-pi, pi], else wrap_2PI(a + pi) - pi."""
    if -math.pi <= a <= math.pi:
        return a
    r = a + math.pi
    return r - 2.0 * math.pi * math.floor(r / (2.0 * math.pi)) - math.pi


@njit(**_OPTS)
def sqrt_controller(error, p, second_ord_lim, dt):
    """AP_Math's sqrt_controller: P on ``error`` within the distance where the second derivative would pass
    ``second_ord_lim``, a square root beyond it, never more than the error in one step."""
    if second_ord_lim <= FLT_EPSILON:
        correction = error * p
    elif abs(p) < FLT_EPSILON:
        correction = math.copysign(math.sqrt(2.0 * second_ord_lim * abs(error)), error) if error != 0.0 else 0.0
    else:
        linear = second_ord_lim / (p * p)
        if error > linear:
            correction = math.sqrt(2.0 * second_ord_lim * (error - 0.5 * linear))
        elif error < -linear:
            correction = -math.sqrt(2.0 * second_ord_lim * (-error - 0.5 * linear))
        else:
            correction = error * p
    if dt >= FLT_EPSILON:
        return _clip(correction, -abs(error) / dt, abs(error) / dt)
    return correction


@njit(**_OPTS)
def inv_sqrt_controller(output, p, d_max):
    """AP_Math's inv_sqrt_controller: the error at which the square-root controller outputs ``output``."""
    positive_d, zero_p = d_max >= FLT_EPSILON, abs(p) < FLT_EPSILON
    if positive_d and zero_p:
        return output * output / (2.0 * d_max)
    if not positive_d and not zero_p:
        return output / p
    if not positive_d and zero_p:
        return 0.0
    if abs(output) < d_max / p:
        return output / p
    stopping = 0.5 * d_max / (p * p) + output * output / (2.0 * d_max)
    return stopping if output >= FLT_EPSILON else -stopping


@njit(**_OPTS)
def _inverse(q):
    """ArduPilot's Quaternion::inverse (the conjugate of a unit quaternion)."""
    return (q[0], -q[1], -q[2], -q[3])


@njit(**_OPTS)
def _rotate(q, v):
    """``q * v``: the vector ``v`` rotated by the unit quaternion ``q`` (ArduPilot's rotation matrix of q times v)."""
    w, x, y, z = q
    return ((1.0 - 2.0 * (y * y + z * z)) * v[0] + 2.0 * (x * y - w * z) * v[1] + 2.0 * (x * z + w * y) * v[2],
            2.0 * (x * y + w * z) * v[0] + (1.0 - 2.0 * (x * x + z * z)) * v[1] + 2.0 * (y * z - w * x) * v[2],
            2.0 * (x * z - w * y) * v[0] + 2.0 * (y * z + w * x) * v[1] + (1.0 - 2.0 * (x * x + y * y)) * v[2])


@njit(**_OPTS)
def _from_axis_angle(v):
    """Quaternion::from_axis_angle of a rotation vector ``v`` (angle |v| about v)."""
    theta = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if theta < FLT_EPSILON:
        return (1.0, 0.0, 0.0, 0.0)
    s = math.sin(0.5 * theta) / theta
    return (math.cos(0.5 * theta), v[0] * s, v[1] * s, v[2] * s)


@njit(**_OPTS)
def _to_axis_angle(q):
    """Quaternion::to_axis_angle: the rotation vector of ``q``, its angle wrapped to (-pi, pi]."""
    length = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if length < FLT_EPSILON:
        return (q[1], q[2], q[3])
    angle = _wrap_pi(2.0 * math.atan2(length, q[0])) / length
    return (q[1] * angle, q[2] * angle, q[3] * angle)


@njit(**_OPTS)
def _normalized(q):
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n < FLT_EPSILON:
        return q
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


@njit(**_OPTS)
def to_euler(q):
    """Quaternion::to_euler: ZYX (321) Euler angles (roll, pitch, yaw) of ``q``."""
    w, x, y, z = q
    sin_pitch = 2.0 * (w * y - z * x)
    return (math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
            math.asin(_clip(sin_pitch, -1.0, 1.0)),
            math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


@njit(**_OPTS)
def euler_rate_to_ang_vel(euler, rate):
    """AC_AttitudeControl::euler_rate_to_ang_vel: body angular velocity of 321 Euler angle rates."""
    st, ct = math.sin(euler[1]), math.cos(euler[1])
    sp, cp = math.sin(euler[0]), math.cos(euler[0])
    return (rate[0] - st * rate[2], cp * rate[1] + sp * ct * rate[2], -sp * rate[1] + ct * cp * rate[2])


@njit(**_OPTS)
def ang_vel_to_euler_rate(euler, w, fallback):
    """AC_AttitudeControl::ang_vel_to_euler_rate; ``fallback`` (left unchanged) where the pitch is +-90 deg."""
    st, ct = math.sin(euler[1]), math.cos(euler[1])
    sp, cp = math.sin(euler[0]), math.cos(euler[0])
    if abs(ct) < FLT_EPSILON:
        return fallback
    return (w[0] + sp * (st / ct) * w[1] + cp * (st / ct) * w[2], cp * w[1] - sp * w[2], (sp / ct) * w[1] + (cp / ct) * w[2])


@njit(**_OPTS)
def ang_vel_limit(w, roll_max, pitch_max, yaw_max):
    """AC_AttitudeControl::ang_vel_limit: roll and pitch within their ellipse (or each its limit), yaw
    within its limit; a limit of 0 is none."""
    x, y, z = w
    if abs(roll_max) < FLT_EPSILON or abs(pitch_max) < FLT_EPSILON:
        if abs(roll_max) >= FLT_EPSILON:
            x = _clip(x, -roll_max, roll_max)
        if abs(pitch_max) >= FLT_EPSILON:
            y = _clip(y, -pitch_max, pitch_max)
    else:
        a, b = x / roll_max, y / pitch_max
        length = math.sqrt(a * a + b * b)
        if length > 1.0:
            x, y = a * roll_max / length, b * pitch_max / length
    if abs(yaw_max) >= FLT_EPSILON:
        z = _clip(z, -yaw_max, yaw_max)
    return (x, y, z)


@njit(**_OPTS)
def euler_accel_limit(euler, accel):
    """AC_AttitudeControl::euler_accel_limit: the body acceleration limits on the Euler axes."""
    if not (accel[0] >= FLT_EPSILON and accel[1] >= FLT_EPSILON and accel[2] >= FLT_EPSILON):
        return accel
    sin_phi, cos_phi = _clip(abs(math.sin(euler[0])), 0.1, 1.0), _clip(abs(math.cos(euler[0])), 0.1, 1.0)
    sin_theta, cos_theta = _clip(abs(math.sin(euler[1])), 0.1, 1.0), _clip(abs(math.cos(euler[1])), 0.1, 1.0)
    return (accel[0], min(accel[1] / cos_phi, accel[2] / sin_phi),
            min(min(accel[0] / sin_theta, accel[1] / (sin_phi * cos_theta)), accel[2] / (cos_phi * cos_theta)))


@njit(**_OPTS)
def input_shaping_angle(error, input_tc, accel_max, target_ang_vel, dt):
    """AC_AttitudeControl::input_shaping_angle without a desired rate: the square-root approach to the angle
    with the input time constant, the change of rate within the acceleration limit over a step."""
    desired = sqrt_controller(error, 1.0 / max(input_tc, 0.01), accel_max, dt)
    if accel_max >= FLT_EPSILON:
        delta = accel_max * dt
        return _clip(desired, target_ang_vel - delta, target_ang_vel + delta)
    return desired


@njit(**_OPTS)
def thrust_heading_errors(target, body, law, c):
    """AC_AttitudeControl::thrust_heading_rotation_angles: the rotation vector that turns the thrust axis
    onto the target's (x, y) and then the heading (z), the heading error limited by what the yaw rate loop
    can take (the target moved to match); returns (error, thrust angle, thrust error angle, target)."""
    up = (0.0, 0.0, 1.0)   # the thrust axis, body +z in FLU (ArduPilot's [0, 0, -1] in FRD)
    t_vec, b_vec = _rotate(target, up), _rotate(body, up)
    thrust_angle = math.acos(_clip(b_vec[2], -1.0, 1.0))
    cross = (b_vec[1] * t_vec[2] - b_vec[2] * t_vec[1], b_vec[2] * t_vec[0] - b_vec[0] * t_vec[2],
             b_vec[0] * t_vec[1] - b_vec[1] * t_vec[0])
    thrust_error = math.acos(_clip(b_vec[0] * t_vec[0] + b_vec[1] * t_vec[1] + b_vec[2] * t_vec[2], -1.0, 1.0))
    length = math.sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2])
    if length < FLT_EPSILON or abs(thrust_error) < FLT_EPSILON:
        axis = up
    else:
        axis = (cross[0] / length, cross[1] / length, cross[2] / length)
    axis = _rotate(_inverse(body), axis)
    correction = _from_axis_angle((axis[0] * thrust_error, axis[1] * thrust_error, axis[2] * thrust_error))
    rot = _to_axis_angle(correction)
    heading = _to_axis_angle(_product(_product(_inverse(correction), _inverse(body)), target))
    ex, ey, ez = rot[0], rot[1], heading[2]
    yaw_p, yaw_rate_p = law[c, ANG_P + 2], law[c, RAT + 2 * NPID + K_P]
    if abs(yaw_rate_p) >= FLT_EPSILON:
        heading_accel = _clip(0.5 * law[c, ACCEL_MAX + 2], Y_ACCEL_MIN, Y_ACCEL_MAX)
        limit = min(inv_sqrt_controller(1.0 / yaw_rate_p, yaw_p, heading_accel), YAW_MAX_ERROR_ANGLE)
        if abs(yaw_p) >= FLT_EPSILON and abs(ez) > limit:
            ez = _clip(_wrap_pi(ez), -limit, limit)
            target = _product(_product(body, correction), _from_axis_angle((0.0, 0.0, ez)))
    return (ex, ey, ez), thrust_angle, thrust_error, target


@njit(**_OPTS)
def _att_error_rates(error, law, c, dt):
    """AC_AttitudeControl::update_ang_vel_target_from_att_error: the square-root angle controllers."""
    rp_x = _clip(0.5 * law[c, ACCEL_MAX], RP_ACCEL_MIN, RP_ACCEL_MAX)
    rp_y = _clip(0.5 * law[c, ACCEL_MAX + 1], RP_ACCEL_MIN, RP_ACCEL_MAX)
    y_z = _clip(0.5 * law[c, ACCEL_MAX + 2], Y_ACCEL_MIN, Y_ACCEL_MAX)
    return (sqrt_controller(error[0], law[c, ANG_P], rp_x, dt) if law[c, ACCEL_MAX] >= FLT_EPSILON
            else law[c, ANG_P] * error[0],
            sqrt_controller(error[1], law[c, ANG_P + 1], rp_y, dt) if law[c, ACCEL_MAX + 1] >= FLT_EPSILON
            else law[c, ANG_P + 1] * error[1],
            sqrt_controller(error[2], law[c, ANG_P + 2], y_z, dt) if law[c, ACCEL_MAX + 2] >= FLT_EPSILON
            else law[c, ANG_P + 2] * error[2])


@njit(**_OPTS)
def attitude(m, ref, gyro, law, c, mem, i, dt):
    """AC_AttitudeControl::input_euler_angle_roll_pitch_yaw (yaw slewed) and attitude_controller_run_quat: the
    target's rates shaped toward ``ref`` (phi, theta, psi), the rate target (``mem``) from the error to the
    measured attitude plus the target's rate, then the target turned by its rate over the step."""
    a = M_ATT
    target = (mem[i, a], mem[i, a + 1], mem[i, a + 2], mem[i, a + 3])
    euler = to_euler(target)
    rate_max = (law[c, RATE_MAX], law[c, RATE_MAX + 1], law[c, RATE_MAX + 2])
    er = (mem[i, M_EULER_RATE], mem[i, M_EULER_RATE + 1], mem[i, M_EULER_RATE + 2])
    feedforward = law[c, RATE_FF_ENAB] != 0.0
    if feedforward:
        accel = euler_accel_limit(euler, (law[c, ACCEL_MAX], law[c, ACCEL_MAX + 1], law[c, ACCEL_MAX + 2]))
        tc = law[c, INPUT_TC]
        slew = law[c, SLEW_YAW]
        er = (input_shaping_angle(_wrap_pi(ref[0] - euler[0]), tc, accel[0], er[0], dt),
              input_shaping_angle(_wrap_pi(ref[1] - euler[1]), tc, accel[1], er[1], dt),
              _clip(input_shaping_angle(_wrap_pi(ref[2] - euler[2]), tc, accel[2], er[2], dt), -slew, slew))
        w_t = ang_vel_limit(euler_rate_to_ang_vel(euler, er), rate_max[0], rate_max[1], rate_max[2])
        er = ang_vel_to_euler_rate(euler, w_t, er)
    else:
        slew = law[c, SLEW_YAW] * dt
        target = euler_quaternion(ref[0], ref[1], _wrap_pi(_clip(_wrap_pi(ref[2] - euler[2]), -slew, slew) + euler[2]))
        er, w_t = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    body = euler_quaternion(m[6], m[7], m[8])
    error, thrust_angle, thrust_error, target = thrust_heading_errors(target, body, law, c)
    w_b = ang_vel_limit(_att_error_rates(error, law, c, dt), rate_max[0], rate_max[1], rate_max[2])
    ff = _rotate(_product(_inverse(body), target), w_t)
    scalar = 1.0
    if thrust_error > 2.0 * THRUST_ERROR_ANGLE:
        w_b = (w_b[0], w_b[1], gyro[2])
    elif thrust_error > THRUST_ERROR_ANGLE:
        scalar = 1.0 - (thrust_error - THRUST_ERROR_ANGLE) / THRUST_ERROR_ANGLE
        z = w_b[2] + ff[2]
        w_b = (w_b[0] + ff[0] * scalar, w_b[1] + ff[1] * scalar, gyro[2] * (1.0 - scalar) + z * scalar)
    else:
        w_b = (w_b[0] + ff[0], w_b[1] + ff[1], w_b[2] + ff[2])
    if feedforward:
        target = _product(target, _from_axis_angle((w_t[0] * dt, w_t[1] * dt, w_t[2] * dt)))
    target = _normalized(target)
    for k in range(4):
        mem[i, a + k] = target[k]
    for k in range(3):
        mem[i, M_EULER_RATE + k] = er[k]
        mem[i, M_ANG_VEL + k] = w_t[k]
        mem[i, M_RATE_TARGET + k] = w_b[k]
    mem[i, M_FF_SCALAR] = scalar
    mem[i, M_THRUST_ANGLE] = thrust_angle


@njit(**_OPTS)
def rate_pid(axis, target, measurement, limit, first, law, c, mem, i, dt):
    """AC_PID::update_all (SMAX 0, no notch, PD scale 1): the filtered target and error, the filtered
    derivative of the error, the integrator (only shrinking while ``limit``), P + I + D within PDMX; returns
    (P + I + D, FF + D_FF)."""
    g, s = RAT + axis * NPID, M_PID + axis * NPS
    if not (math.isfinite(target) and math.isfinite(measurement)):
        return 0.0, 0.0
    if first:
        mem[i, s] = target
        mem[i, s + 1] = target - measurement
        mem[i, s + 2] = 0.0
        mem[i, s + 4] = 0.0
    else:
        last_target, last_error = mem[i, s], mem[i, s + 1]
        mem[i, s] += law[c, g + K_ALPHA_T] * (target - mem[i, s])
        mem[i, s + 1] += law[c, g + K_ALPHA_E] * ((mem[i, s] - measurement) - mem[i, s + 1])
        if dt >= FLT_EPSILON:
            mem[i, s + 2] += law[c, g + K_ALPHA_D] * ((mem[i, s + 1] - last_error) / dt - mem[i, s + 2])
            mem[i, s + 4] = (mem[i, s] - last_target) / dt
    error, integrator = mem[i, s + 1], mem[i, s + 3]
    if abs(law[c, g + K_I]) >= FLT_EPSILON and dt >= FLT_EPSILON:
        if not limit or (integrator >= FLT_EPSILON and error <= -FLT_EPSILON) or \
                (integrator <= -FLT_EPSILON and error >= FLT_EPSILON):
            imax = law[c, g + K_IMAX]
            mem[i, s + 3] = _clip(integrator + error * law[c, g + K_I] * dt, -imax, imax)
    else:
        mem[i, s + 3] = 0.0
    p, d = error * law[c, g + K_P], mem[i, s + 2] * law[c, g + K_D]
    pdmax = law[c, g + K_PDMX]
    if pdmax >= FLT_EPSILON and abs(p + d) > pdmax:
        scale = pdmax / abs(p + d)
        p, d = p * scale, d * scale
    return p + d + mem[i, s + 3], mem[i, s] * law[c, g + K_FF] + mem[i, s + 4] * law[c, g + K_DFF]


@njit(**_OPTS)
def _biquad(x, law, c, mem, i, slot, first):
    """One sample of the gyro's LowPassFilter2p (direct form II), started settled at ``x``."""
    b0, b1, b2, a1, a2 = law[c, GYRO], law[c, GYRO + 1], law[c, GYRO + 2], law[c, GYRO + 3], law[c, GYRO + 4]
    if first:
        d = x / (b0 + b1 + b2)
        if math.isfinite(d):
            mem[i, slot] = d
            mem[i, slot + 1] = d
    d0 = x - mem[i, slot] * a1 - mem[i, slot + 1] * a2
    y = d0 * b0 + mem[i, slot] * b1 + mem[i, slot + 1] * b2
    mem[i, slot + 1] = mem[i, slot]
    mem[i, slot] = d0
    return y


@njit(**_OPTS)
def thrust_to_actuator(thrust, law, c):
    """AP_Motors_Thrust_Linearization::thrust_to_actuator without battery or density compensation: the
    thrust curve (MOT_THST_EXPO) inverted, then the spin range."""
    thrust = _clip(thrust, 0.0, 1.0)
    expo = _clip(law[c, THST_EXPO], -1.0, 1.0)
    if abs(expo) < FLT_EPSILON:
        ratio = thrust
    else:
        ratio = ((expo - 1.0) + math.sqrt(max((1.0 - expo) * (1.0 - expo) + 4.0 * expo * thrust, 0.0))) / (2.0 * expo)
        ratio = _clip(ratio, 0.0, 1.0)
    return law[c, SPIN_MIN] + (law[c, SPIN_MAX] - law[c, SPIN_MIN]) * ratio


@njit(**_OPTS)
def motors(roll, pitch, yaw, law, c, mem, i):
    """AP_MotorsMatrix::output_armed_stabilizing of the filtered throttle (thrust boost off, compensation
    gain 1): the thrust of each rotor (0..1) and the limit flags in ``mem``."""
    lim = M_LIMIT
    for k in range(5):
        mem[i, lim + k] = 0.0
    throttle = mem[i, M_THROTTLE_FILT]
    if throttle <= 0.0:
        throttle = 0.0
        mem[i, lim + 3] = 1.0
    if throttle >= 1.0:
        throttle = 1.0
        mem[i, lim + 4] = 1.0
    avg_max = _clip(mem[i, M_THROTTLE_AVG_MAX], throttle, 1.0)
    best = min(0.5, avg_max)
    rf, pf, yf = ROLL_FACTOR, PITCH_FACTOR, YAW_FACTOR
    out = (roll * law[c, rf] + pitch * law[c, pf], roll * law[c, rf + 1] + pitch * law[c, pf + 1],
           roll * law[c, rf + 2] + pitch * law[c, pf + 2], roll * law[c, rf + 3] + pitch * law[c, pf + 3])
    yaw_allowed = 1.0
    for r in range(4):
        factor = law[c, yf + r]
        if abs(factor) >= FLT_EPSILON:
            rp = best + out[r]
            room = 1.0 - rp if yaw * factor >= FLT_EPSILON else rp
            yaw_allowed = min(yaw_allowed, max(room, 0.0) / abs(factor))
    yaw_allowed = max(yaw_allowed, law[c, YAW_HEADROOM])
    if abs(yaw) > yaw_allowed:
        yaw = _clip(yaw, -yaw_allowed, yaw_allowed)
        mem[i, lim + 2] = 1.0
    out = (out[0] + yaw * law[c, yf], out[1] + yaw * law[c, yf + 1], out[2] + yaw * law[c, yf + 2],
           out[3] + yaw * law[c, yf + 3])
    low, high = min(1.0, out[0], out[1], out[2], out[3]), max(-1.0, out[0], out[1], out[2], out[3])
    scale = 1.0
    if high - low > 1.0:
        scale = 1.0 / (high - low)
    if avg_max + low < 0.0:
        scale = min(scale, -avg_max / low)
    high, low = high * scale, low * scale
    best = -low
    adjust = throttle - best
    if scale < 1.0:
        mem[i, lim] = mem[i, lim + 1] = mem[i, lim + 2] = 1.0
        if adjust > 0.0:
            mem[i, lim + 4] = 1.0
        adjust = 0.0
    elif adjust < 0.0:
        adjust = 0.0
    elif adjust > 1.0 - (best + high):
        adjust = 1.0 - (best + high)
        mem[i, lim + 4] = 1.0
    base = best + adjust
    return (base + scale * out[0], base + scale * out[1], base + scale * out[2], base + scale * out[3])


@njit(**_OPTS)
def _velz_pid(target, measurement, first, law, c, mem, i, dt):
    """AC_PID_Basic::update_all of the vertical velocity (cm/s): the filtered error and derivative, the
    integrator frozen while it pushes into a throttle limit; P + I + D + FF."""
    v = VELZ
    if first:
        mem[i, M_VELZ] = target - measurement
        mem[i, M_VELZ + 1] = 0.0
    else:
        last = mem[i, M_VELZ]
        mem[i, M_VELZ] += law[c, v + 5] * ((target - measurement) - mem[i, M_VELZ])
        if dt >= FLT_EPSILON:
            mem[i, M_VELZ + 1] += law[c, v + 6] * ((mem[i, M_VELZ] - last) / dt - mem[i, M_VELZ + 1])
    error = mem[i, M_VELZ]
    if abs(law[c, v + 1]) >= FLT_EPSILON:
        if not ((mem[i, M_LIMIT + 3] != 0.0 and error <= -FLT_EPSILON)
                or (mem[i, M_LIMIT + 4] != 0.0 and error >= FLT_EPSILON)):
            mem[i, M_VELZ + 2] = _clip(mem[i, M_VELZ + 2] + error * law[c, v + 1] * dt, -law[c, v + 4], law[c, v + 4])
    else:
        mem[i, M_VELZ + 2] = 0.0
    return error * law[c, v] + mem[i, M_VELZ + 2] + mem[i, M_VELZ + 1] * law[c, v + 2] + target * law[c, v + 3]


@njit(**_OPTS)
def _accz_pid(target, measurement, first, law, c, mem, i, dt):
    """AC_PID::update_all of the vertical acceleration (cm/s^2, no FF): P + I + D in throttle x 1000, the
    integrator limit at least the hover throttle's, frozen against either throttle limit."""
    s = M_ACCZ
    if first:
        mem[i, s] = target
        mem[i, s + 1] = target - measurement
        mem[i, s + 2] = 0.0
    else:
        last = mem[i, s + 1]
        mem[i, s] += law[c, ACCZ_ALPHA_T] * (target - mem[i, s])
        mem[i, s + 1] += law[c, ACCZ_ALPHA_E] * ((mem[i, s] - measurement) - mem[i, s + 1])
        if dt >= FLT_EPSILON:
            mem[i, s + 2] += law[c, ACCZ_ALPHA_D] * ((mem[i, s + 1] - last) / dt - mem[i, s + 2])
    error, integrator = mem[i, s + 1], mem[i, s + 3]
    imax = max(law[c, ACCZ_IMAX], 1000.0 * law[c, THST_HOVER])
    limit = mem[i, M_LIMIT + 3] != 0.0 or mem[i, M_LIMIT + 4] != 0.0
    if abs(law[c, ACCZ_I]) >= FLT_EPSILON and dt >= FLT_EPSILON:
        if not limit or (integrator >= FLT_EPSILON and error <= -FLT_EPSILON) or \
                (integrator <= -FLT_EPSILON and error >= FLT_EPSILON):
            mem[i, s + 3] = _clip(integrator + error * law[c, ACCZ_I] * dt, -imax, imax)
    else:
        mem[i, s + 3] = 0.0
    return error * law[c, ACCZ_P] + mem[i, s + 2] * law[c, ACCZ_D] + mem[i, s + 3]


@njit(**_OPTS)
def altitude(m, ref, first, law, c, mem, i, dt):
    """AC_PosControl::update_z_controller on the setpoint ``ref[3]`` (no kinematic shaping of the target; on
    a mission the trajectory's climb rate and vertical acceleration added as its feed-forward), then
    AC_AttitudeControl_Multi::set_throttle_out with angle boost: the motors' throttle input and average maximum
    and the lean-angle limit the throttle leaves (``mem``). The vertical acceleration is the measured vertical
    speed differenced."""
    z, vz = 100.0 * m[2], 100.0 * m[5]
    error = _clip(100.0 * ref[3] - z, law[c, POSZ_ERR_MIN], law[c, POSZ_ERR_MAX])
    vel_target = sqrt_controller(error, law[c, POSZ_P], law[c, POSZ_ACCEL], 0.0)   # AC_P_1D: no step clamp
    mission = ref[MISSION] != 0.0
    if mission:
        vel_target += 100.0 * ref[VX + 2]
    accel_target = _velz_pid(vel_target, vz, first, law, c, mem, i, dt)
    if mission:
        accel_target += 100.0 * ref[AX + 2]
    accel = 0.0 if first else (vz - mem[i, M_VZ_PREV]) / dt
    mem[i, M_VZ_PREV] = vz
    hover = law[c, THST_HOVER]
    throttle = _accz_pid(accel_target, accel, first, law, c, mem, i, dt) * 0.001 + hover
    boosted = throttle
    if law[c, ANGLE_BOOST] != 0.0:
        inverted = _clip(10.0 * math.cos(m[7]) * math.cos(m[6]), 0.0, 1.0)
        boosted = throttle * inverted / _clip(math.cos(mem[i, M_THRUST_ANGLE]), 0.1, 1.0)
    lean = math.acos(_clip(throttle / ANGLE_LIMIT_THROTTLE_MAX, 0.0, 1.0))   # the thrust maximum is 1
    mem[i, M_ALTHOLD_LEAN] += law[c, ANGLE_LIMIT_ALPHA] * (lean - mem[i, M_ALTHOLD_LEAN])
    mix = law[c, THR_MIX]
    avg_in = _clip(max(throttle, boosted), 0.0, 1.0)
    mem[i, M_THROTTLE_IN] = boosted
    mem[i, M_THROTTLE_AVG_MAX] = _clip(max(avg_in, avg_in * max(0.0, 1.0 - mix) + hover * mix), 0.0, 1.0)


@njit(**_OPTS)
def _velxy_pid(target, measurement, first, law, c, mem, i, dt):
    """AC_PID_2D::update_all of the horizontal velocity (cm/s): the filtered error and derivative, the
    integrator not lengthened along the last step's acceleration limit vector, within IMAX; P + I + D + FF."""
    e, d, n = M_VELXY_ERROR, M_VELXY_DERIV, M_VELXY_INT
    if first:
        for a in range(2):
            mem[i, e + a] = target[a] - measurement[a]
            mem[i, d + a] = 0.0
    else:
        for a in range(2):
            last = mem[i, e + a]
            mem[i, e + a] += law[c, VELXY_ALPHA_E] * ((target[a] - measurement[a]) - mem[i, e + a])
            if dt >= FLT_EPSILON:
                mem[i, d + a] += law[c, VELXY_ALPHA_D] * ((mem[i, e + a] - last) / dt - mem[i, d + a])
    ex, ey = mem[i, e], mem[i, e + 1]
    dx, dy = ex * law[c, VELXY_I] * dt, ey * law[c, VELXY_I] * dt
    ix, iy = mem[i, n], mem[i, n + 1]
    before = math.sqrt(ix * ix + iy * iy)
    ix, iy = ix + dx, iy + dy
    if dx * mem[i, M_LIMIT_XY] + dy * mem[i, M_LIMIT_XY + 1] >= FLT_EPSILON:   # along the limit: no longer
        ix, iy = _limit_length(ix, iy, before)
    ix, iy = _limit_length(ix, iy, law[c, VELXY_IMAX])
    mem[i, n], mem[i, n + 1] = ix, iy
    return (ex * law[c, VELXY_P] + ix + mem[i, d] * law[c, VELXY_D] + target[0] * law[c, VELXY_FF],
            ey * law[c, VELXY_P] + iy + mem[i, d + 1] * law[c, VELXY_D] + target[1] * law[c, VELXY_FF])


@njit(**_OPTS)
def _limit_length(x, y, most):
    """Vector2::limit_length: (x, y) shortened to ``most`` if longer (a limit <= 0 is none)."""
    n = math.sqrt(x * x + y * y)
    if most > 0.0 and n > most and n > 0.0:
        return x * most / n, y * most / n
    return x, y


@njit(**_OPTS)
def _limit_accel(vel, accel, most):
    """AP_Math's limit_accel_xy: ``accel`` within ``most``, the part across ``vel`` kept first; (accel, whether
    it was limited)."""
    if not most >= FLT_EPSILON or accel[0] * accel[0] + accel[1] * accel[1] <= most * most:
        return accel, False
    n = math.sqrt(vel[0] * vel[0] + vel[1] * vel[1])
    if n == 0.0:
        return _limit_length(accel[0], accel[1], most), True
    ux, uy = vel[0] / n, vel[1] / n
    along = ux * accel[0] + uy * accel[1]
    cx, cy = accel[0] - ux * along, accel[1] - uy * along
    cross = math.sqrt(cx * cx + cy * cy)
    if cross > most:
        cx, cy, along = cx * most / cross, cy * most / cross, 0.0
    else:
        room = math.sqrt(max(most * most - cross * cross, 0.0))
        along = _clip(along, -room, room)
    return (cx + ux * along, cy + uy * along), True


@njit(**_OPTS)
def horizontal(m, ref, first, law, c, mem, i, dt):
    """AC_PosControl::update_xy_controller on a mission reference (cm in ArduPilot, ENU here): the roll and
    pitch targets (rad) of the position P (AC_P_2D: the error within its limit, the square root within the
    acceleration limit) plus the trajectory's velocity, the velocity PID plus its acceleration, limited by the
    lean angle (the smaller of ANGLE_MAX or PSC_ANGLE_MAX and the throttle's), through accel_to_lean_angles
    about the measured heading."""
    ex, ey = _limit_length(100.0 * (ref[X] - m[0]), 100.0 * (ref[X + 1] - m[1]), law[c, POSXY_ERR_MAX])
    n = math.sqrt(ex * ex + ey * ey)
    scale = sqrt_controller(n, law[c, POSXY_P], law[c, POSXY_ACCEL], dt) / n if n > 0.0 else 0.0
    vel_desired = (100.0 * ref[VX], 100.0 * ref[VX + 1])
    target = (ex * scale + vel_desired[0], ey * scale + vel_desired[1])
    out = _velxy_pid(target, (100.0 * m[3], 100.0 * m[4]), first, law, c, mem, i, dt)
    accel = (out[0] + 100.0 * ref[AX], out[1] + 100.0 * ref[AX + 1])
    lean = min(max(mem[i, M_ALTHOLD_LEAN], ANGLE_LIMIT_MIN), law[c, LEAN_MAX])
    limited, was = _limit_accel(vel_desired, accel, GRAVITY_CMSS * math.tan(lean))
    mem[i, M_LIMIT_XY], mem[i, M_LIMIT_XY + 1] = (accel[0], accel[1]) if was else (0.0, 0.0)
    cy, sy = math.cos(m[8]), math.sin(m[8])
    forward = limited[0] * cy + limited[1] * sy
    right = limited[0] * sy - limited[1] * cy
    pitch = math.atan(forward / GRAVITY_CMSS)
    return math.atan(right * math.cos(pitch) / GRAVITY_CMSS), pitch


@njit(**_OPTS)
def _start(m, gyro, law, c, mem, i):
    """Mode entry in flight (relax_attitude_controllers, init_z_controller): the attitude target at the
    measured attitude, its rate at the gyro's, the throttle at hover."""
    q = euler_quaternion(m[6], m[7], m[8])
    for k in range(4):
        mem[i, M_ATT + k] = q[k]
    euler = to_euler(q)
    er = ang_vel_to_euler_rate(euler, gyro, (0.0, 0.0, 0.0))
    for k in range(3):
        mem[i, M_ANG_VEL + k] = gyro[k]
        mem[i, M_RATE_TARGET + k] = gyro[k]
        mem[i, M_EULER_RATE + k] = er[k]
    mem[i, M_FF_SCALAR] = 1.0
    hover = law[c, THST_HOVER]
    mem[i, M_THROTTLE_IN] = mem[i, M_THROTTLE_FILT] = mem[i, M_THROTTLE_AVG_MAX] = hover
    mem[i, M_ALTHOLD_LEAN] = math.acos(_clip(hover / ANGLE_LIMIT_THROTTLE_MAX, 0.0, 1.0))   # in flight: settled
    mem[i, M_STARTED] = 1.0


@njit(**_OPTS)
def control(m, ref, law, c, mem, i, Pc, dt):
    """One fast-loop step on measurement ``m`` (the model's 12 states) and reference row ``ref`` (the attitude
    and altitude setpoints, or a mission's trajectory): the rate PIDs on the last rate target, the motors on the
    last throttle, then the position (on a mission), attitude and altitude controllers for the next step; returns the command (T in N, body torques in N m)
    the rotor speeds of the actuators make on the nominal vehicle ``Pc``, for the plant's mixer."""
    raw = body_rates(m)
    first = mem[i, M_STARTED] == 0.0
    gyro = (_biquad(raw[0], law, c, mem, i, M_GYRO, first), _biquad(raw[1], law, c, mem, i, M_GYRO + 2, first),
            _biquad(raw[2], law, c, mem, i, M_GYRO + 4, first))
    if first:
        _start(m, gyro, law, c, mem, i)
    roll, roll_ff = rate_pid(0, mem[i, M_RATE_TARGET], gyro[0], mem[i, M_LIMIT] != 0.0, first, law, c, mem, i, dt)
    pitch, pitch_ff = rate_pid(1, mem[i, M_RATE_TARGET + 1], gyro[1], mem[i, M_LIMIT + 1] != 0.0, first, law, c, mem,
                               i, dt)
    yaw, yaw_ff = rate_pid(2, mem[i, M_RATE_TARGET + 2], gyro[2], mem[i, M_LIMIT + 2] != 0.0, first, law, c, mem, i,
                           dt)
    mem[i, M_THROTTLE_FILT] += law[c, THR_ALPHA] * (mem[i, M_THROTTLE_IN] - mem[i, M_THROTTLE_FILT])
    mem[i, M_THROTTLE_FILT] = _clip(mem[i, M_THROTTLE_FILT], 0.0, 1.0)
    thrust = motors(roll + roll_ff, pitch + pitch_ff, yaw + yaw_ff * mem[i, M_FF_SCALAR], law, c, mem, i)
    if ref[MISSION] != 0.0:
        roll_t, pitch_t = horizontal(m, ref, first, law, c, mem, i, dt)
        attitude(m, (roll_t, pitch_t, ref[PSI], ref[Z]), gyro, law, c, mem, i, dt)
    else:
        attitude(m, ref, gyro, law, c, mem, i, dt)
    altitude(m, ref, first, law, c, mem, i, dt)
    lo, span = Pc[kernel.W_MIN], Pc[kernel.W_MAX] - Pc[kernel.W_MIN]
    w = (lo + thrust_to_actuator(thrust[0], law, c) * span, lo + thrust_to_actuator(thrust[1], law, c) * span,
         lo + thrust_to_actuator(thrust[2], law, c) * span, lo + thrust_to_actuator(thrust[3], law, c) * span)
    return kernel.true_forces((w[0] * w[0], w[1] * w[1], w[2] * w[2], w[3] * w[3]), Pc)
