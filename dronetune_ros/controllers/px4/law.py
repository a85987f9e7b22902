"""PX4's multicopter cascade on one drone, as numba functions the kernels inline: the attitude
controller (quaternion error with the yaw weight, rate limits), the rate controller (P, I with PX4's
i-factor and anti-windup against allocator saturation, D on the filtered angular acceleration, FF),
the gyro and D-term low-pass filters, the altitude loop (MPC_Z_P, then the vertical velocity PID
with MPC_THR_HOVER) of the recoveries, and on a mission (``model.reference``) the position controller
(PositionControl: position P with the trajectory's velocity feed-forward, the velocity PID with its acceleration
feed-forward, tilt and thrust limits with the horizontal margin, tracking anti-windup, the attitude from the thrust
direction and the yaw). PX4's own arithmetic, in float64, frame for frame (docs/flight_stacks.md and
docs/missions.md name the PX4 sources followed and the differences measured against them).

Per candidate the kernels get the ``law`` vector (entries named by :data:`LAW`, made from PX4's
parameters by :func:`~dronetune_ros.controllers.px4.parameters.law_vector`); per drone the controller
keeps its state in a ``mem`` row (entries named by :data:`MEM`).
"""
import math

from numba import njit

from ...model.jit import INLINE as _INLINE, OPTS as _OPTS
from ...model import kernel
from ...model.reference import AX, MISSION, PSI, VX, X, Z
from ..rotations import body_rates, dcm_quaternion, euler_quaternion, product as _product

_AXES = ('X', 'Y', 'Z')
_MATRIX = tuple(f'{i}{j}' for i in range(4) for j in range(4))
#: The per-candidate law vector: attitude P (yaw's divided by the yaw weight, as PX4 sets it), yaw
#: weight, rate limits (rad/s), rate P, I, D (with MC_*_K applied), FF and integrator limits per axis,
#: the gyro filter's biquad coefficients and the D-term's and vertical acceleration's first-order
#: factors, the altitude loop, then the nominal vehicle's normalised allocation: MIX_ij (rotor i's
#: actuator per unit of roll, pitch, yaw torque and thrust) and EFFECT_ij (axis i's normalised control
#: per unit of actuator j), both in the model's FLU body frame.
LAW = (*(f'ATT_P_{a}' for a in _AXES), 'YAW_WEIGHT', *(f'RATE_MAX_{a}' for a in _AXES),
       *(f'RATE_{g}_{a}' for g in ('P', 'I', 'D', 'FF') for a in _AXES), *(f'INT_LIM_{a}' for a in _AXES),
       'GYRO_B0', 'GYRO_B1', 'GYRO_B2', 'GYRO_A1', 'GYRO_A2', 'DGYRO_ALPHA', 'VZ_DOT_ALPHA',
       'Z_P', 'VZ_P', 'VZ_I', 'VZ_D', 'THR_HOVER', 'THR_MIN', 'THR_MAX', 'VZ_MAX_UP', 'VZ_MAX_DN',
       *(f'MIX_{ij}' for ij in _MATRIX), *(f'EFFECT_{ij}' for ij in _MATRIX),
       'XY_P', 'VXY_P', 'VXY_I', 'VXY_D', 'VXY_MAX', 'TILT_MAX', 'THR_XY_MARG')
(ATT_P, YAW_WEIGHT, RATE_MAX, RATE_P, RATE_I, RATE_D, RATE_FF, INT_LIM, GYRO, DGYRO_ALPHA, VZ_DOT_ALPHA, Z_P, VZ_P,
 VZ_I, VZ_D, THR_HOVER, THR_MIN, THR_MAX, VZ_MAX_UP, VZ_MAX_DN, MIX, EFFECT, XY_P, VXY_P, VXY_I, VXY_D, VXY_MAX,
 TILT_MAX, THR_XY_MARG) = (
    LAW.index(name) for name in ('ATT_P_X', 'YAW_WEIGHT', 'RATE_MAX_X', 'RATE_P_X', 'RATE_I_X', 'RATE_D_X', 'RATE_FF_X',
                                 'INT_LIM_X', 'GYRO_B0', 'DGYRO_ALPHA', 'VZ_DOT_ALPHA', 'Z_P', 'VZ_P', 'VZ_I', 'VZ_D',
                                 'THR_HOVER', 'THR_MIN', 'THR_MAX', 'VZ_MAX_UP', 'VZ_MAX_DN', 'MIX_00', 'EFFECT_00',
                                 'XY_P', 'VXY_P', 'VXY_I', 'VXY_D', 'VXY_MAX', 'TILT_MAX', 'THR_XY_MARG'))
NL = len(LAW)
#: A drone's controller state: the rate integrators, the gyro filter's two delay elements per axis, the
#: previous filtered rate (the derivative's) and the filtered angular acceleration, the vertical
#: velocity integrator, previous vz and filtered vertical acceleration, the allocator's saturation at
#: the last step (+, - per axis), whether the filters have been started, and the horizontal velocity loop's
#: integrators, previous velocities and filtered accelerations (x, y; z shares the altitude loop's), and the
#: last attitude setpoint's Euler angles with its quaternion (a recovery's setpoint seldom changes: its
#: quaternion is kept, not made again each step).
MEM = ('INT_X', 'INT_Y', 'INT_Z', *(f'GYRO_{a}{k}' for a in _AXES for k in (1, 2)), 'RATE_PREV_X', 'RATE_PREV_Y',
       'RATE_PREV_Z', 'ACCEL_X', 'ACCEL_Y', 'ACCEL_Z', 'VZ_INT', 'VZ_PREV', 'VZ_DOT',
       *(f'SAT_POS_{a}' for a in _AXES), *(f'SAT_NEG_{a}' for a in _AXES), 'STARTED',
       'VX_INT', 'VY_INT', 'VX_PREV', 'VY_PREV', 'VX_DOT', 'VY_DOT', 'SP_PHI', 'SP_THETA', 'SP_PSI',
       'SP_QW', 'SP_QX', 'SP_QY', 'SP_QZ')
(M_INT, M_GYRO, M_RATE_PREV, M_ACCEL, M_VZ_INT, M_VZ_PREV, M_VZ_DOT, M_SAT_POS, M_SAT_NEG, M_STARTED, M_VXY_INT,
 M_VXY_PREV, M_VXY_DOT, M_SP, M_SP_Q) = (
    MEM.index(name) for name in ('INT_X', 'GYRO_X1', 'RATE_PREV_X', 'ACCEL_X', 'VZ_INT', 'VZ_PREV', 'VZ_DOT',
                                 'SAT_POS_X', 'SAT_NEG_X', 'STARTED', 'VX_INT', 'VX_PREV', 'VX_DOT', 'SP_PHI', 'SP_QW'))
NM = len(MEM)
#: PX4's i-factor: the integrator's gain falls to zero as the rate error reaches 400 deg/s.
I_FACTOR_RATE = math.radians(400.0)
GRAVITY_ONE_G = 9.80665  # PX4's CONSTANTS_ONE_G, which its altitude loop's hover-thrust scaling uses
FLT_EPSILON = 1.1920929e-07
#: PX4's sequential desaturation: actuators whose share of an axis is smaller are not moved for it, and
#: the yaw may use this share of the range above the top before thrust is lowered for it.
MIN_SHARE, YAW_MARGIN = 0.2, 0.15


@njit(**_OPTS)
def _inverse(q):
    n = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
    return (q[0] / n, -q[1] / n, -q[2] / n, -q[3] / n)


@njit(**_OPTS)
def _canonical(q):
    """``q`` or ``-q``, whichever has its first entry larger than float32's epsilon in size positive (PX4's)."""
    for i in range(4):
        if abs(q[i]) > FLT_EPSILON:
            if q[i] < 0.0:
                return (-q[0], -q[1], -q[2], -q[3])
            return q
    return q


@njit(**_OPTS)
def _dcm_z(q):
    """The body z axis in the world frame: the third column of q's rotation matrix."""
    a, b, c, d = q
    return (2.0 * (a * c + b * d), 2.0 * (c * d - a * b), a * a - b * b - c * c + d * d)


@njit(**_OPTS)
def _normalized(q):
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


@njit(**_OPTS)
def _shortest_arc(src, dst):
    """The quaternion turning vector ``src`` onto ``dst`` by the shortest arc (PX4's Quaternion(src, dst))."""
    cx, cy, cz = src[1] * dst[2] - src[2] * dst[1], src[2] * dst[0] - src[0] * dst[2], src[0] * dst[1] - src[1] * dst[0]
    dot = src[0] * dst[0] + src[1] * dst[1] + src[2] * dst[2]
    if math.sqrt(cx * cx + cy * cy + cz * cz) < 1e-5 and dot < 0.0:
        ax, ay, az = abs(src[0]), abs(src[1]), abs(src[2])
        if ax < ay:
            e = (1.0, 0.0, 0.0) if ax < az else (0.0, 0.0, 1.0)
        else:
            e = (0.0, 1.0, 0.0) if ay < az else (0.0, 0.0, 1.0)
        cx, cy, cz = src[1] * e[2] - src[2] * e[1], src[2] * e[0] - src[0] * e[2], src[0] * e[1] - src[1] * e[0]
        w = 0.0
    else:
        w = dot + math.sqrt((src[0] * src[0] + src[1] * src[1] + src[2] * src[2])
                            * (dst[0] * dst[0] + dst[1] * dst[1] + dst[2] * dst[2]))
    return _normalized((w, cx, cy, cz))


@njit(**_INLINE)
def attitude(q, qd, law, c):
    """PX4's AttitudeControl::update without a yaw-rate feed-forward: the body rate setpoint (3-tuple)
    that turns attitude ``q`` toward ``qd``, roll and pitch first, yaw weighted by YAW_WEIGHT."""
    e_z, e_z_d = _dcm_z(q), _dcm_z(qd)
    qd_red = _shortest_arc(e_z, e_z_d)
    if abs(qd_red[1]) > 1.0 - 1e-5 or abs(qd_red[2]) > 1.0 - 1e-5:
        qd_red = qd
    else:
        qd_red = _product(qd_red, q)
    q_mix = _canonical(_product(_inverse(qd_red), qd))
    w_mix, z_mix = min(max(q_mix[0], -1.0), 1.0), min(max(q_mix[3], -1.0), 1.0)
    yaw_w = law[c, YAW_WEIGHT]
    qd = _product(qd_red, (math.cos(yaw_w * math.acos(w_mix)), 0.0, 0.0, math.sin(yaw_w * math.asin(z_mix))))
    qe = _canonical(_product(_inverse(q), qd))
    out = (2.0 * qe[1] * law[c, ATT_P], 2.0 * qe[2] * law[c, ATT_P + 1], 2.0 * qe[3] * law[c, ATT_P + 2])
    return (min(max(out[0], -law[c, RATE_MAX]), law[c, RATE_MAX]),
            min(max(out[1], -law[c, RATE_MAX + 1]), law[c, RATE_MAX + 1]),
            min(max(out[2], -law[c, RATE_MAX + 2]), law[c, RATE_MAX + 2]))


@njit(**_INLINE)
def rate_torque(rate, rate_sp, accel, law, c, mem, i):
    """PX4's RateControl::update: the normalised torque of P on the rate error, the integrator, D on the
    angular acceleration and FF on the setpoint, per axis."""
    return (law[c, RATE_P] * (rate_sp[0] - rate[0]) + mem[i, M_INT] - law[c, RATE_D] * accel[0]
            + law[c, RATE_FF] * rate_sp[0],
            law[c, RATE_P + 1] * (rate_sp[1] - rate[1]) + mem[i, M_INT + 1] - law[c, RATE_D + 1] * accel[1]
            + law[c, RATE_FF + 1] * rate_sp[1],
            law[c, RATE_P + 2] * (rate_sp[2] - rate[2]) + mem[i, M_INT + 2] - law[c, RATE_D + 2] * accel[2]
            + law[c, RATE_FF + 2] * rate_sp[2])


@njit(**_INLINE)
def rate_integrate(rate, rate_sp, law, c, mem, i, dt):
    """PX4's RateControl::updateIntegral: the error stops pushing into an axis's saturation, the i-factor
    fades the gain with the error's size, the integrator stays within its limit (and is kept if not finite)."""
    for a in range(3):
        error = rate_sp[a] - rate[a]
        if mem[i, M_SAT_POS + a] != 0.0:
            error = min(error, 0.0)
        if mem[i, M_SAT_NEG + a] != 0.0:
            error = max(error, 0.0)
        f = error / I_FACTOR_RATE
        f = max(0.0, 1.0 - f * f)
        value = mem[i, M_INT + a] + f * law[c, RATE_I + a] * error * dt
        if math.isfinite(value):
            mem[i, M_INT + a] = min(max(value, -law[c, INT_LIM + a]), law[c, INT_LIM + a])


@njit(**_INLINE)
def low_pass(x, law, c, mem, i, slot):
    """One sample through PX4's LowPassFilter2p (a direct-form-II biquad) of the gyro's coefficients,
    with delay elements ``mem[i, slot:slot+2]``."""
    d0 = x - mem[i, slot] * law[c, GYRO + 3] - mem[i, slot + 1] * law[c, GYRO + 4]
    y = d0 * law[c, GYRO] + mem[i, slot] * law[c, GYRO + 1] + mem[i, slot + 1] * law[c, GYRO + 2]
    mem[i, slot + 1] = mem[i, slot]
    mem[i, slot] = d0
    return y


@njit(**_INLINE)
def _low_pass_reset(x, law, c, mem, i, slot):
    """PX4's LowPassFilter2p::reset to ``x``: the delay elements of the filter settled there, then one sample."""
    d = x / (law[c, GYRO] + law[c, GYRO + 1] + law[c, GYRO + 2])
    if math.isfinite(d):
        mem[i, slot] = d
        mem[i, slot + 1] = d
    return low_pass(x, law, c, mem, i, slot)


@njit(**_INLINE)
def _thrust(m, ref, law, c, mem, i, dt):
    """PX4's altitude loop on the up axis: MPC_Z_P to a vertical velocity (within its limits), the
    velocity PID (D on the measured acceleration, filtered) to an acceleration, hover-thrust scaling to a
    normalised thrust within MPC_THR_MIN/MAX, the integrator kept within 1 g and frozen while the thrust
    is at a limit the error pushes into."""
    integral = min(abs(mem[i, M_VZ_INT]), GRAVITY_ONE_G) * (1.0 if mem[i, M_VZ_INT] >= 0.0 else -1.0)
    vz_sp = min(max(law[c, Z_P] * (ref[3] - m[2]), -law[c, VZ_MAX_DN]), law[c, VZ_MAX_UP])
    error = vz_sp - m[5]
    mem[i, M_VZ_DOT] += law[c, VZ_DOT_ALPHA] * ((m[5] - mem[i, M_VZ_PREV]) / dt - mem[i, M_VZ_DOT])
    mem[i, M_VZ_PREV] = m[5]
    acc = law[c, VZ_P] * error + integral - law[c, VZ_D] * mem[i, M_VZ_DOT]
    hover = law[c, THR_HOVER]
    thrust = min(max(hover + acc * (hover / GRAVITY_ONE_G), law[c, THR_MIN]), law[c, THR_MAX])
    if (thrust <= law[c, THR_MIN] and error <= 0.0) or (thrust >= law[c, THR_MAX] and error >= 0.0):
        error = 0.0
    mem[i, M_VZ_INT] = integral + error * law[c, VZ_I] * dt
    return thrust


@njit(**_OPTS)
def _constrain_xy(v0, v1, most):
    """PX4's ControlMath::constrainXY: v0 + v1 within the length ``most``, v0 (the position loop's share)
    kept first, then as much of v1 (the feed-forward) as fits."""
    sx, sy = v0[0] + v1[0], v0[1] + v1[1]
    if math.sqrt(sx * sx + sy * sy) <= most:
        return sx, sy
    n0 = math.sqrt(v0[0] * v0[0] + v0[1] * v0[1])
    n1 = math.sqrt(v1[0] * v1[0] + v1[1] * v1[1])
    if n0 >= most or math.sqrt((v1[0] - v0[0]) ** 2 + (v1[1] - v0[1]) ** 2) < 0.001:
        return v0[0] / n0 * most, v0[1] / n0 * most
    if n0 < 0.001:
        return v1[0] / n1 * most, v1[1] / n1 * most
    u1 = (v1[0] / n1, v1[1] / n1)
    m = u1[0] * v0[0] + u1[1] * v0[1]
    c = v0[0] * v0[0] + v0[1] * v0[1] - most * most
    s = -m + math.sqrt(m * m - c)
    return v0[0] + u1[0] * s, v0[1] + u1[1] * s


@njit(**_OPTS)
def _limit_tilt(d, most):
    """PX4's ControlMath::limitTilt about the world's up axis: the unit vector ``d`` turned down to at most the
    angle ``most`` from it."""
    angle = min(math.acos(min(max(d[2], -1.0), 1.0)), most)
    rx, ry = d[0], d[1]
    if rx * rx + ry * ry < FLT_EPSILON:
        rx = 1.0
    n = math.sqrt(rx * rx + ry * ry)
    s = math.sin(angle)
    return (s * rx / n, s * ry / n, math.cos(angle))


@njit(**_OPTS)
def _attitude_of_thrust(thrust, yaw):
    """PX4's ControlMath::bodyzToAttitude in ENU/FLU: the attitude whose body z axis is along ``thrust`` and whose
    x axis heads ``yaw``, as a quaternion."""
    n = math.sqrt(thrust[0] * thrust[0] + thrust[1] * thrust[1] + thrust[2] * thrust[2])
    z = (thrust[0] / n, thrust[1] / n, thrust[2] / n) if n * n >= FLT_EPSILON else (0.0, 0.0, 1.0)
    yc = (-math.sin(yaw), math.cos(yaw), 0.0)
    x = (yc[1] * z[2] - yc[2] * z[1], yc[2] * z[0] - yc[0] * z[2], yc[0] * z[1] - yc[1] * z[0])
    if z[2] < 0.0:
        x = (-x[0], -x[1], -x[2])
    if abs(z[2]) < 0.000001:
        x = (0.0, 0.0, 1.0)
    nx = math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
    x = (x[0] / nx, x[1] / nx, x[2] / nx)
    y = (z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0])
    return dcm_quaternion(x, y, z)


@njit(**_INLINE)
def _velocity_derivative(m, law, c, mem, i, dt):
    """The filtered time derivative of the measured velocity (x, y, z), PX4's vel_dot (MPC_VELD_LP)."""
    for a in range(3):
        prev, dot = (M_VXY_PREV + a, M_VXY_DOT + a) if a < 2 else (M_VZ_PREV, M_VZ_DOT)
        mem[i, dot] += law[c, VZ_DOT_ALPHA] * ((m[3 + a] - mem[i, prev]) / dt - mem[i, dot])
        mem[i, prev] = m[3 + a]
    return (mem[i, M_VXY_DOT], mem[i, M_VXY_DOT + 1], mem[i, M_VZ_DOT])


@njit(**_INLINE)
def _position(m, ref, law, c, mem, i, dt):
    """PX4's PositionControl::update on the mission reference ``ref`` (world ENU here, NED in PX4): position P
    plus the velocity feed-forward (horizontal speed within MPC_XY_VEL_MAX, the position loop's share first;
    vertical within the climb and descent limits), the velocity PID plus the acceleration feed-forward, the
    thrust direction from the horizontal acceleration and gravity (MPC_ACC_DECOUPLE 1, PX4's default) within
    MPC_TILTMAX_AIR, the collective thrust from hover-thrust scaling, vertical priority keeping MPC_THR_XY_MARG
    for the horizontal, the integrators (vertical frozen at the thrust limits, horizontal by tracking
    anti-windup). Returns (the attitude setpoint quaternion, the normalised collective thrust)."""
    g, hover = GRAVITY_ONE_G, law[c, THR_HOVER]
    dot = _velocity_derivative(m, law, c, mem, i, dt)
    v_pos = (law[c, XY_P] * (ref[X] - m[0]), law[c, XY_P] * (ref[X + 1] - m[1]))
    v_sp = _constrain_xy(v_pos, (ref[VX], ref[VX + 1]), law[c, VXY_MAX])
    vz_sp = min(max(law[c, Z_P] * (ref[Z] - m[2]) + ref[VX + 2], -law[c, VZ_MAX_DN]), law[c, VZ_MAX_UP])
    integral_z = min(max(mem[i, M_VZ_INT], -g), g)
    e = (v_sp[0] - m[3], v_sp[1] - m[4], vz_sp - m[5])
    acc = (law[c, VXY_P] * e[0] + mem[i, M_VXY_INT] - law[c, VXY_D] * dot[0] + ref[AX],
           law[c, VXY_P] * e[1] + mem[i, M_VXY_INT + 1] - law[c, VXY_D] * dot[1] + ref[AX + 1],
           law[c, VZ_P] * e[2] + integral_z - law[c, VZ_D] * dot[2] + ref[AX + 2])
    n = math.sqrt(acc[0] * acc[0] + acc[1] * acc[1] + g * g)
    up = _limit_tilt((acc[0] / n, acc[1] / n, g / n), law[c, TILT_MAX])
    collective = max((acc[2] * (hover / g) + hover) / up[2], law[c, THR_MIN])
    thr = (up[0] * collective, up[1] * collective, up[2] * collective)
    ez = e[2]
    if (thr[2] <= law[c, THR_MIN] and ez <= 0.0) or (thr[2] >= law[c, THR_MAX] and ez >= 0.0):
        ez = 0.0
    top = law[c, THR_MAX]
    xy = math.sqrt(thr[0] * thr[0] + thr[1] * thr[1])
    margin = min(xy, law[c, THR_XY_MARG])
    tz = min(thr[2], math.sqrt(top * top - margin * margin))
    room = top * top - tz * tz
    most_xy = math.sqrt(room) if room > 0.0 else 0.0
    tx, ty = thr[0], thr[1]
    if xy > most_xy:
        tx, ty = tx / xy * most_xy, ty / xy * most_xy
    made = (tx * (g / hover), ty * (g / hover))
    limited = made if acc[0] * acc[0] + acc[1] * acc[1] > made[0] * made[0] + made[1] * made[1] else (acc[0], acc[1])
    arw = 2.0 / law[c, VXY_P]
    ex, ey = e[0] - arw * (acc[0] - limited[0]), e[1] - arw * (acc[1] - limited[1])
    for a, err, gain in ((0, ex, law[c, VXY_I]), (1, ey, law[c, VXY_I])):
        if math.isfinite(err):
            mem[i, M_VXY_INT + a] += err * gain * dt
    if math.isfinite(ez):
        mem[i, M_VZ_INT] = integral_z + ez * law[c, VZ_I] * dt
    return _attitude_of_thrust((tx, ty, tz), ref[PSI]), math.sqrt(tx * tx + ty * ty + tz * tz)


@njit(**_INLINE)
def _column(law, c, axis):
    """Column ``axis`` (roll, pitch, yaw, thrust) of the normalised mix: each rotor's actuator per unit."""
    at = MIX + axis
    return (law[c, at], law[c, at + 4], law[c, at + 8], law[c, at + 12])


@njit(**_OPTS)
def _gain(d, u, top):
    """PX4's computeDesaturationGain: the step along ``d`` that brings ``u`` within [0, top] (actuators
    with a share below MIN_SHARE left out), the smallest and the largest needed added."""
    k_min, k_max = 0.0, 0.0
    for r in range(4):
        if abs(d[r]) < MIN_SHARE:
            continue
        if u[r] < 0.0:
            k = -u[r] / d[r]
            k_min, k_max = min(k_min, k), max(k_max, k)
        if u[r] > top:
            k = (top - u[r]) / d[r]
            k_min, k_max = min(k_min, k), max(k_max, k)
    return k_min + k_max


@njit(**_OPTS)
def _desaturate(u, d, top, increase_only):
    """PX4's desaturateActuators: ``u`` moved along ``d`` by the gain, then by half the gain left (none when
    ``u`` is within range: the step and the half step are 0, as most steps are)."""
    k = _gain(d, u, top)
    if k == 0.0 or (increase_only and k < 0.0):
        return u
    u = (u[0] + k * d[0], u[1] + k * d[1], u[2] + k * d[2], u[3] + k * d[3])
    k = 0.5 * _gain(d, u, top)
    return (u[0] + k * d[0], u[1] + k * d[1], u[2] + k * d[2], u[3] + k * d[3])


@njit(**_INLINE)
def allocate(torque, thrust, law, c):
    """PX4's sequential desaturation without airmode: roll, pitch and thrust mixed, thrust lowered (never
    raised) then roll and pitch cut to fit; yaw added with a margin above the top, cut to fit, thrust
    lowered for it; each actuator within [0, 1]."""
    roll, pitch, yaw, lift = _column(law, c, 0), _column(law, c, 1), _column(law, c, 2), _column(law, c, 3)
    down = (-lift[0], -lift[1], -lift[2], -lift[3])   # PX4's thrust column (FRD z): its gain lowers thrust
    u = (roll[0] * torque[0] + pitch[0] * torque[1] + lift[0] * thrust,
         roll[1] * torque[0] + pitch[1] * torque[1] + lift[1] * thrust,
         roll[2] * torque[0] + pitch[2] * torque[1] + lift[2] * thrust,
         roll[3] * torque[0] + pitch[3] * torque[1] + lift[3] * thrust)
    u = _desaturate(u, down, 1.0, True)
    u = _desaturate(u, roll, 1.0, False)
    u = _desaturate(u, pitch, 1.0, False)
    u = (u[0] + yaw[0] * torque[2], u[1] + yaw[1] * torque[2], u[2] + yaw[2] * torque[2], u[3] + yaw[3] * torque[2])
    u = _desaturate(u, yaw, 1.0 + YAW_MARGIN, False)
    u = _desaturate(u, down, 1.0, True)
    return (min(max(u[0], 0.0), 1.0), min(max(u[1], 0.0), 1.0), min(max(u[2], 0.0), 1.0), min(max(u[3], 0.0), 1.0))


@njit(**_INLINE)
def _saturation(torque, u, law, c, mem, i):
    """The allocator's status for the next step's integrator: where the torque was not achieved, each
    axis whose unallocated part is positive or negative."""
    at = EFFECT
    short = (torque[0] - (law[c, at] * u[0] + law[c, at + 1] * u[1] + law[c, at + 2] * u[2] + law[c, at + 3] * u[3]),
             torque[1] - (law[c, at + 4] * u[0] + law[c, at + 5] * u[1] + law[c, at + 6] * u[2] + law[c, at + 7] * u[3]),
             torque[2] - (law[c, at + 8] * u[0] + law[c, at + 9] * u[1] + law[c, at + 10] * u[2] + law[c, at + 11] * u[3]))
    missed = short[0] * short[0] + short[1] * short[1] + short[2] * short[2] >= 1e-6
    for a in range(3):
        mem[i, M_SAT_POS + a] = 1.0 if missed and short[a] > FLT_EPSILON else 0.0
        mem[i, M_SAT_NEG + a] = 1.0 if missed and short[a] < -FLT_EPSILON else 0.0


@njit(**_INLINE)
def _setpoint(ref, mem, i, started):
    """The quaternion of the reference's Euler angles, made again only when they changed since the last step."""
    if not started or ref[0] != mem[i, M_SP] or ref[1] != mem[i, M_SP + 1] or ref[2] != mem[i, M_SP + 2]:
        q = euler_quaternion(ref[0], ref[1], ref[2])
        for k in range(3):
            mem[i, M_SP + k] = ref[k]
        for k in range(4):
            mem[i, M_SP_Q + k] = q[k]
        return q
    return (mem[i, M_SP_Q], mem[i, M_SP_Q + 1], mem[i, M_SP_Q + 2], mem[i, M_SP_Q + 3])


@njit(**_INLINE)
def control(m, ref, law, c, mem, i, Pc, dt):
    """One step of the cascade on measurement ``m`` (the model's 12 states) and reference row ``ref``: the
    attitude and altitude setpoints, or on a mission the position controller's: the actuators PX4 allocates,
    as rotor speeds across the nominal vehicle's range,
    and the command (T in N, body torques in N m) those speeds make on it, for the plant's mixer."""
    raw = body_rates(m)
    started = mem[i, M_STARTED] != 0.0
    if not started:
        rate = (_low_pass_reset(raw[0], law, c, mem, i, M_GYRO), _low_pass_reset(raw[1], law, c, mem, i, M_GYRO + 2),
                _low_pass_reset(raw[2], law, c, mem, i, M_GYRO + 4))
        for a in range(3):
            mem[i, M_RATE_PREV + a] = rate[a]
        mem[i, M_VZ_PREV] = m[5]
        mem[i, M_VXY_PREV], mem[i, M_VXY_PREV + 1] = m[3], m[4]
        mem[i, M_STARTED] = 1.0
    else:
        rate = (low_pass(raw[0], law, c, mem, i, M_GYRO), low_pass(raw[1], law, c, mem, i, M_GYRO + 2),
                low_pass(raw[2], law, c, mem, i, M_GYRO + 4))
    for a in range(3):
        mem[i, M_ACCEL + a] += law[c, DGYRO_ALPHA] * ((rate[a] - mem[i, M_RATE_PREV + a]) / dt - mem[i, M_ACCEL + a])
        mem[i, M_RATE_PREV + a] = rate[a]
    accel = (mem[i, M_ACCEL], mem[i, M_ACCEL + 1], mem[i, M_ACCEL + 2])
    if ref[MISSION] != 0.0:
        qd, thrust = _position(m, ref, law, c, mem, i, dt)
    else:
        qd, thrust = _setpoint(ref, mem, i, started), _thrust(m, ref, law, c, mem, i, dt)
    rate_sp = attitude(euler_quaternion(m[6], m[7], m[8]), qd, law, c)
    torque = rate_torque(rate, rate_sp, accel, law, c, mem, i)
    rate_integrate(rate, rate_sp, law, c, mem, i, dt)
    u = allocate(torque, thrust, law, c)
    _saturation(torque, u, law, c, mem, i)
    lo, span = Pc[kernel.W_MIN], Pc[kernel.W_MAX] - Pc[kernel.W_MIN]
    w = (lo + u[0] * span, lo + u[1] * span, lo + u[2] * span, lo + u[3] * span)
    return kernel.true_forces((w[0] * w[0], w[1] * w[1], w[2] * w[2], w[3] * w[3]), Pc)
