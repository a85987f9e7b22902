"""Numba kernels: the Euler-Lagrange quadrotor in wind, the Luukkonen PD/PID law, the rotors, RK4.

Every function works on one drone; the fused rollout and the stepwise batch functions used by
the ROS nodes call the same ones, so both paths perform the same floating-point operations and
give bitwise-equal results. The cores take and return tuples so that the fused loop keeps a
drone's state in registers, free of the array reference counting numba emits around inlined
array arguments. A disturbance that is off (zero wind, zero noise, no delay, no motor lag,
factors of 1) leaves every operation of the ideal model exactly as it was. Packed arrays
(built in ``arrays.py``):

``P``     the vehicle and its actuators, entries named by :data:`PARAMS`
``ref``   a reference row (``reference.py``: phi_d, theta_d, psi_d, z_d, then a mission's trajectory), per
          step in a scenario's reference array
``wind``  air velocity (x, y, z) in m/s, held over a control step
``noise`` what the sensors add to phi, theta, psi, dphi, dtheta, dpsi, z, vz at a step
``lim``   max_tilt, max_yaw_error, max_distance
"""
import math

import numpy as np
from numba import njit, prange

from . import objectives
from .jit import INLINE as _INLINE, OPTS as _OPTS
from .reference import NR, OBSERVATION


#: The packed parameter vector ``P``, in order: the plant's true values (or the controller's nominal
#: ones). Each name is also the index of its entry (``P[MASS]``), a constant numba compiles in.
#: DRAG_*_M are drag / mass, INV_I** 1 / inertia; MIXER_* the mixer's nominal k, b, l; MOTOR_LAG on/off
#: with the motor's decay over one substep and over half of one; TORQUE_PRIORITY the desaturation;
#: TORQUE_BODY tau as body torques (``torque_input: body``). GEOMETRIC (a rotor layout other than the
#: paper's ``+``) selects the allocation from geometry: the 4 x 4 matrices, row-major, of the true
#: wrench (T, tau_phi, tau_theta, tau_psi) per squared rotor speed (ALLOC), of the nominal one
#: (NOMINAL) and its inverse (MIX); with GEOMETRIC 0 they are unused and the ``+`` path runs as it
#: always did.
_MATRIX = tuple(f'{i}{j}' for i in range(4) for j in range(4))
PARAMS = ('MASS', 'GRAVITY', 'IXX', 'IYY', 'IZZ', 'DRAG_X', 'DRAG_Y', 'DRAG_Z', 'ARM', 'THRUST_K', 'TORQUE_K',
          'W_MIN', 'W_MAX', 'ROTOR_ON', 'DRAG_X_M', 'DRAG_Y_M', 'DRAG_Z_M', 'INV_IXX', 'INV_IYY', 'INV_IZZ',
          'MIXER_K', 'MIXER_B', 'MIXER_L', 'MOTOR_LAG', 'MOTOR_DECAY', 'MOTOR_DECAY_HALF', 'TORQUE_PRIORITY',
          'TORQUE_BODY', 'GEOMETRIC', *(f'ALLOC_{ij}' for ij in _MATRIX), *(f'NOMINAL_{ij}' for ij in _MATRIX),
          *(f'MIX_{ij}' for ij in _MATRIX))
(MASS, GRAVITY, IXX, IYY, IZZ, DRAG_X, DRAG_Y, DRAG_Z, ARM, THRUST_K, TORQUE_K, W_MIN, W_MAX, ROTOR_ON,
 DRAG_X_M, DRAG_Y_M, DRAG_Z_M, INV_IXX, INV_IYY, INV_IZZ, MIXER_K, MIXER_B, MIXER_L, MOTOR_LAG, MOTOR_DECAY,
 MOTOR_DECAY_HALF, TORQUE_PRIORITY, TORQUE_BODY, GEOMETRIC) = range(29)
#: Where each 4 x 4 matrix starts in P.
ALLOC, NOMINAL, MIX = (PARAMS.index(f'{name}_00') for name in ('ALLOC', 'NOMINAL', 'MIX'))
NP = len(PARAMS)
#: Noise channels, in the order of a noise row.
NOISE_CHANNELS = ('phi', 'theta', 'psi', 'dphi', 'dtheta', 'dpsi', 'z', 'vz')
#: A rotor command is cut on an axis when the limits change it by more than this share of the axis's authority.
CUT_TOLERANCE = 1e-9


@njit(**_INLINE)
def derivatives(s, u, P, wind):
    """Time derivative (a 12-tuple) of the state ``s`` under command ``u`` = (T, tau_phi, tau_theta, tau_psi).

    Drag acts on the velocity relative to the air, ``wind`` (x, y, z). Angular part:
    J(eta) eta_dd = tau - C(eta, eta_d) eta_d with Luukkonen's (2011) J = W^T I W and Coriolis
    matrix C, whose product C eta_d is multiplied out here (checked against
    J_dot eta_d - 1/2 d/deta (eta_d^T J eta_d) in the tests). With ``torque_input: euler`` (the
    paper's, Luukkonen's) tau is that generalised force itself; with ``body`` tau is a torque on the
    body axes, whose generalised force is W^T tau (virtual work: tau . omega = (W^T tau) . eta_d), so
    the same equation is the Newton-Euler rigid body I omega_d + omega x I omega = tau.
    """
    return motion(s, u, P, wind, math.sin(s[6]), math.cos(s[6]), math.sin(s[7]), math.cos(s[7]), math.sin(s[8]),
                  math.cos(s[8]))


@njit(**_INLINE)
def motion(s, u, P, wind, sp, cp, st, ct, ss, cs):
    """:func:`derivatives` given the sines and cosines of the three angles (``lanes.py`` brings its own)."""
    ixx, iyy, izz = P[IXX], P[IYY], P[IZZ]
    dphi, dth, dpsi = s[9], s[10], s[11]
    t_m = u[0] / P[MASS]
    # C eta_d from eq. 12 with the products collected: M = (Iyy - Izz) sin(phi) cos(phi),
    # K = (Iyy - Izz) (cos^2(phi) - sin^2(phi)), Q = Iyy sin^2(phi) + Izz cos^2(phi) - Ixx.
    dyz = iyy - izz
    mm = dyz * sp * cp
    kk = dyz * (cp * cp - sp * sp)
    qq = iyy * sp * sp + izz * cp * cp - ixx
    ct_dpsi = ct * dpsi
    st_dpsi = st * dpsi
    c1 = mm * (dth * dth - ct_dpsi * ct_dpsi) - (kk + ixx) * dth * ct_dpsi
    c2 = -2.0 * mm * dphi * dth + (kk + ixx) * dphi * ct_dpsi + qq * ct_dpsi * st_dpsi
    c3 = (mm * (2.0 * dphi * ct * ct_dpsi - dth * dth * st) + (kk - ixx) * dphi * dth * ct
          - 2.0 * qq * dth * ct * st_dpsi)
    if P[TORQUE_BODY] != 0.0:
        r1 = u[1] - c1
        r2 = cp * u[2] - sp * u[3] - c2
        r3 = sp * ct * u[2] + cp * ct * u[3] - st * u[1] - c3
    else:
        r1 = u[1] - c1
        r2 = u[2] - c2
        r3 = u[3] - c3
    # eta_dd = J^-1 r with J^-1 = W^-1 I^-1 W^-T (one division, by cos theta), where
    # W^-1 = [[1, s_phi t_theta, c_phi t_theta], [0, c_phi, -s_phi], [0, s_phi / c_theta, c_phi / c_theta]].
    sec = 1.0 / ct
    v = (st * r1 + r3) * sec
    z1 = r1 * P[INV_IXX]
    z2 = (cp * r2 + sp * v) * P[INV_IYY]
    z3 = (cp * v - sp * r2) * P[INV_IZZ]
    w = (sp * z2 + cp * z3) * sec
    return (s[3], s[4], s[5],
            t_m * (cs * st * cp + ss * sp) - P[DRAG_X_M] * (s[3] - wind[0]),
            t_m * (ss * st * cp - cs * sp) - P[DRAG_Y_M] * (s[4] - wind[1]),
            t_m * (ct * cp) - P[GRAVITY] - P[DRAG_Z_M] * (s[5] - wind[2]),
            dphi, dth, dpsi,
            z1 + st * w,
            cp * z2 - sp * z3,
            w)


@njit(**_INLINE)
def control(m, gains, ki, windup, integ, ref, P, dt):
    """Luukkonen's PD law with an integral term on the measured state ``m``: (command, integrator).

    Anti-windup (``windup``: 4 bounds, then 4 rate gates): each integrator is clamped to
    +-bound (= integral_limit / ki), so the integral term never exceeds its limit, and runs only
    while the axis's measured rate (dphi, dtheta, dpsi, vz) is within its gate, i.e. near a
    steady state (conditional integration). Infinite bounds and gates leave the plain PID.
    """
    return law(m, gains, ki, windup, integ, ref, P, dt, math.cos(m[6]), math.cos(m[7]), True)


@njit(**_INLINE)
def law(m, gains, ki, windup, integ, ref, P, dt, cphi, ctheta, clamped):
    """:func:`control` given the cosines of the measured roll and pitch; without ``clamped`` (the plain path's,
    whose windup is infinite) the integrators run free, the same numbers for finite measurements."""
    e_phi = ref[0] - m[6]
    e_th = ref[1] - m[7]
    e_psi = ref[2] - m[8]
    e_z = ref[3] - m[2]
    if clamped:
        i_phi = min(max(integ[0] + (e_phi * dt if abs(m[9]) <= windup[4] else 0.0), -windup[0]), windup[0])
        i_th = min(max(integ[1] + (e_th * dt if abs(m[10]) <= windup[5] else 0.0), -windup[1]), windup[1])
        i_psi = min(max(integ[2] + (e_psi * dt if abs(m[11]) <= windup[6] else 0.0), -windup[2]), windup[2])
        i_z = min(max(integ[3] + (e_z * dt if abs(m[5]) <= windup[7] else 0.0), -windup[3]), windup[3])
    else:
        i_phi, i_th, i_psi, i_z = integ[0] + e_phi * dt, integ[1] + e_th * dt, integ[2] + e_psi * dt, integ[3] + e_z * dt
    u = ((P[GRAVITY] + gains[7] * (-m[5]) + gains[6] * e_z + ki[3] * i_z) * P[MASS] / (cphi * ctheta),
         (gains[1] * (-m[9]) + gains[0] * e_phi + ki[0] * i_phi) * P[IXX],
         (gains[3] * (-m[10]) + gains[2] * e_th + ki[1] * i_th) * P[IYY],
         (gains[5] * (-m[11]) + gains[4] * e_psi + ki[2] * i_psi) * P[IZZ])
    return u, (i_phi, i_th, i_psi, i_z)


@njit(**_INLINE)
def measure(x, n):
    """What the controller sees of the state ``x``: angles, rates, z and vz plus the noise row ``n``."""
    return (x[0], x[1], x[2] + n[6], x[3], x[4], x[5] + n[7],
            x[6] + n[0], x[7] + n[1], x[8] + n[2], x[9] + n[3], x[10] + n[4], x[11] + n[5])


@njit(**_INLINE)
def mix(u, P):
    """Thrust/torques -> squared rotor-speed commands by the nominal mixer, within the limits.

    Each command is clipped on its own, or with torque priority first desaturated as flight
    stacks do (PX4's mixer): the collective moves to fit the torques' spread inside the limits,
    and only torques that need more than the whole range are scaled down. Returns (the four
    commands, whether the limits changed the command).
    """
    if P[GEOMETRIC] != 0.0:
        return _mix_geometric(u, P)
    k, b, l = P[MIXER_K], P[MIXER_B], P[MIXER_L]
    w2_min, w2_max = P[W_MIN] * P[W_MIN], P[W_MAX] * P[W_MAX]
    base, tp, tt, ty = u[0] / (4.0 * k), u[1] / (2.0 * k * l), u[2] / (2.0 * k * l), u[3] / (4.0 * b)
    if P[TORQUE_PRIORITY] != 0.0:
        d1, d2, d3, d4 = -tt - ty, -tp + ty, tt - ty, tp + ty
        lo, hi = min(min(d1, d2), min(d3, d4)), max(max(d1, d2), max(d3, d4))
        room = w2_max - w2_min
        scaled = hi - lo > room
        # times 1.0 when not scaled (x * 1.0 is x): no branch, for the lanes (lanes.py)
        f = room / (hi - lo) if scaled else 1.0
        d1, d2, d3, d4, lo, hi = d1 * f, d2 * f, d3 * f, d4 * f, lo * f, hi * f
        fitted = min(max(base, w2_min - lo), w2_max - hi)
        return ((min(max(fitted + d1, w2_min), w2_max), min(max(fitted + d2, w2_min), w2_max),
                 min(max(fitted + d3, w2_min), w2_max), min(max(fitted + d4, w2_min), w2_max)),
                scaled | (fitted != base))
    r1, r2, r3, r4 = base - tt - ty, base - tp + ty, base + tt - ty, base + tp + ty
    w1 = min(max(r1, w2_min), w2_max)
    w2 = min(max(r2, w2_min), w2_max)
    w3 = min(max(r3, w2_min), w2_max)
    w4 = min(max(r4, w2_min), w2_max)
    return (w1, w2, w3, w4), ((w1 != r1) | (w2 != r2) | (w3 != r3) | (w4 != r4))


@njit(**_INLINE)
def _times(P, at, v):
    """The 4 x 4 matrix of P starting at ``at`` times the 4-vector ``v``."""
    return (P[at] * v[0] + P[at + 1] * v[1] + P[at + 2] * v[2] + P[at + 3] * v[3],
            P[at + 4] * v[0] + P[at + 5] * v[1] + P[at + 6] * v[2] + P[at + 7] * v[3],
            P[at + 8] * v[0] + P[at + 9] * v[1] + P[at + 10] * v[2] + P[at + 11] * v[3],
            P[at + 12] * v[0] + P[at + 13] * v[1] + P[at + 14] * v[2] + P[at + 15] * v[3])


@njit(**_INLINE)
def _mix_geometric(u, P):
    """:func:`mix` for any layout: w2 = MIX u, the collective share c_i T plus the torques' d_i.

    Clipped per rotor, or with torque priority: the thrust t moves along c so that every c_i t + d_i
    fits the limits; where no t does, the torques' part is scaled by the largest f <= 1 for which one
    does (pairwise: f (e_j - e_i) <= w2_max / c_j - w2_min / c_i with e = d / c), as for ``+``.
    """
    w2_min, w2_max = P[W_MIN] * P[W_MIN], P[W_MAX] * P[W_MAX]
    c = (P[MIX], P[MIX + 4], P[MIX + 8], P[MIX + 12])
    d = _times(P, MIX, (0.0, u[1], u[2], u[3]))
    if P[TORQUE_PRIORITY] != 0.0:
        f = 1.0
        for i in range(4):
            for j in range(4):
                de = d[j] / c[j] - d[i] / c[i]
                f = min(f, (w2_max / c[j] - w2_min / c[i]) / de) if de > 0.0 else f
        f = max(f, 0.0)
        d = (d[0] * f, d[1] * f, d[2] * f, d[3] * f)
        lo, hi = -math.inf, math.inf
        for i in range(4):
            lo = max(lo, (w2_min - d[i]) / c[i])
            hi = min(hi, (w2_max - d[i]) / c[i])
        t = min(max(u[0], lo), hi)
        return ((min(max(c[0] * t + d[0], w2_min), w2_max), min(max(c[1] * t + d[1], w2_min), w2_max),
                 min(max(c[2] * t + d[2], w2_min), w2_max), min(max(c[3] * t + d[3], w2_min), w2_max)),
                (f < 1.0) | (t != u[0]))
    r = (c[0] * u[0] + d[0], c[1] * u[0] + d[1], c[2] * u[0] + d[2], c[3] * u[0] + d[3])
    w = (min(max(r[0], w2_min), w2_max), min(max(r[1], w2_min), w2_max), min(max(r[2], w2_min), w2_max),
         min(max(r[3], w2_min), w2_max))
    return w, ((w[0] != r[0]) | (w[1] != r[1]) | (w[2] != r[2]) | (w[3] != r[3]))


@njit(**_INLINE)
def true_forces(w2, P):
    """The plant's thrust and torques of squared rotor speeds ``w2``: its allocation (or the ``+`` one)."""
    if P[GEOMETRIC] != 0.0:
        return _times(P, ALLOC, w2)
    return forces(w2, P[THRUST_K], P[TORQUE_K], P[ARM])


@njit(**_INLINE)
def forces(w2, k, b, l):
    """Thrust and torques (T, tau_phi, tau_theta, tau_psi) of squared rotor speeds ``w2``."""
    return (k * (w2[0] + w2[1] + w2[2] + w2[3]), l * k * (w2[3] - w2[1]), l * k * (w2[2] - w2[0]),
            b * (-w2[0] + w2[1] - w2[2] + w2[3]))


@njit(**_INLINE)
def _squares(w):
    return (w[0] * w[0], w[1] * w[1], w[2] * w[2], w[3] * w[3])


@njit(**_INLINE)
def _roots(w2):
    return (math.sqrt(w2[0]), math.sqrt(w2[1]), math.sqrt(w2[2]), math.sqrt(w2[3]))


@njit(**_INLINE)
def _toward(target, w, decay):
    """Rotor speeds after a first-order lag of the given decay factor toward ``target``."""
    return (target[0] + (w[0] - target[0]) * decay, target[1] + (w[1] - target[1]) * decay,
            target[2] + (w[2] - target[2]) * decay, target[3] + (w[3] - target[3]) * decay)


@njit(**_INLINE)
def _authority(P, r):
    """An axis's authority in the nominal allocation: the sum of the |entries| of its row r."""
    at = NOMINAL + 4 * r
    return abs(P[at]) + abs(P[at + 1]) + abs(P[at + 2]) + abs(P[at + 3])


@njit(**_INLINE)
def _cut(u, w2, P):
    """Per axis (phi, theta, psi, z), 1.0 where the clipped rotor commands no longer give ``u``."""
    w2_max = P[W_MAX] * P[W_MAX]
    tol = CUT_TOLERANCE * w2_max
    if P[GEOMETRIC] != 0.0:
        f = _times(P, NOMINAL, w2)
        return (1.0 if abs(f[1] - u[1]) > tol * _authority(P, 1) else 0.0,
                1.0 if abs(f[2] - u[2]) > tol * _authority(P, 2) else 0.0,
                1.0 if abs(f[3] - u[3]) > tol * _authority(P, 3) else 0.0,
                1.0 if abs(f[0] - u[0]) > tol * _authority(P, 0) else 0.0)
    k, b, l = P[MIXER_K], P[MIXER_B], P[MIXER_L]
    f = forces(w2, k, b, l)
    return (1.0 if abs(f[1] - u[1]) > tol * l * k else 0.0, 1.0 if abs(f[2] - u[2]) > tol * l * k else 0.0,
            1.0 if abs(f[3] - u[3]) > tol * 2.0 * b else 0.0, 1.0 if abs(f[0] - u[0]) > tol * 4.0 * k else 0.0)


@njit(**_INLINE)
def hover_speeds(Pc, P):
    """Rotor speeds that the nominal hover command asks for (zeros without the rotor model)."""
    if P[ROTOR_ON] == 0.0:
        return (0.0, 0.0, 0.0, 0.0)
    w2, _ = mix((Pc[MASS] * Pc[GRAVITY], 0.0, 0.0, 0.0), P)
    return _roots(w2)


@njit(**_INLINE)
def _axpy(s, a, k):
    """The RK4 stage state s + a * k, as a 12-tuple."""
    return (s[0] + a * k[0], s[1] + a * k[1], s[2] + a * k[2], s[3] + a * k[3],
            s[4] + a * k[4], s[5] + a * k[5], s[6] + a * k[6], s[7] + a * k[7],
            s[8] + a * k[8], s[9] + a * k[9], s[10] + a * k[10], s[11] + a * k[11])


@njit(**_INLINE)
def rk4(s, u0, u_half, u1, P, wind, h):
    """One classical RK4 step of length h; the command is u0 at the start, u_half midway, u1 at the end.

    The three later stages run in a loop (one copy of the derivatives to compile for them); the sum
    k1 + 2 k2 + 2 k3 + k4 is accumulated in that order, so the result is the written-out formula's
    (:func:`rk4_held`)."""
    k = derivatives(s, u0, P, wind)
    acc = k
    for stage in range(3):
        a, w, u = (0.5 * h, 2.0, u_half) if stage < 2 else (h, 1.0, u1)
        k = derivatives(_axpy(s, a, k), u, P, wind)
        acc = _axpy(acc, w, k)
    return _axpy(s, h / 6.0, acc)


@njit(**_INLINE)
def rk4_held(s, u, P, h):
    """:func:`rk4` under a command held over the step in still air, its stages written out: the plain kernel's
    (faster there, where the loop is faster in the flight-stack families' kernels: docs/architecture.md)."""
    calm = (0.0, 0.0, 0.0)
    k1 = derivatives(s, u, P, calm)
    k2 = derivatives(_axpy(s, 0.5 * h, k1), u, P, calm)
    k3 = derivatives(_axpy(s, 0.5 * h, k2), u, P, calm)
    k4 = derivatives(_axpy(s, h, k3), u, P, calm)
    return _axpy(s, h / 6.0, _axpy(_axpy(_axpy(k1, 2.0, k2), 2.0, k3), 1.0, k4))


@njit(**_INLINE)
def plant_step(s, u, P, wind, dt, substeps, w):
    """Hold u for dt in the wind: (new state, rotor speeds, cut per axis, any rotor clipped).

    With the rotor model, the nominal mixer turns u into rotor-speed commands clipped to the
    limits and the true k, b, l turn speeds into forces; with a motor time constant the speeds
    ``w`` follow their commands as a first-order lag, solved exactly over each substep and
    sampled at the RK4 stages. Without the rotor model u acts as it is. One RK4 call site for
    every case: each copy of the integrator is compiled anew.
    """
    h = dt / substeps
    zero = (0.0, 0.0, 0.0, 0.0)
    rotors = P[ROTOR_ON] != 0.0
    lag = rotors and P[MOTOR_LAG] != 0.0
    applied, target, cut, clipped = u, zero, zero, False
    if rotors:
        w2, clipped = mix(u, P)
        cut = _cut(u, w2, P) if clipped else zero
        target = _roots(w2)
        if not lag:
            applied = true_forces(w2, P)
    start, half, end = applied, applied, applied
    for _ in range(substeps):
        if lag:
            w_half = _toward(target, w, P[MOTOR_DECAY_HALF])
            w_end = _toward(target, w, P[MOTOR_DECAY])
            start, half, end = true_forces(_squares(w), P), true_forces(_squares(w_half), P), true_forces(
                _squares(w_end), P)
            w = w_end
        s = rk4(s, start, half, end, P, wind, h)
    return s, (w if lag else target), cut, clipped


# Rows of 2-D arrays read as tuples by direct indexing: a view (``a[k]``) inside the step loop
# would cost a reference-count increment and decrement per step.

@njit(**_INLINE)
def _row3(a, k):
    return (a[k, 0], a[k, 1], a[k, 2])


@njit(**_INLINE)
def _row4(a, k):
    return (a[k, 0], a[k, 1], a[k, 2], a[k, 3])


@njit(**_INLINE)
def _row8(a, k):
    return (a[k, 0], a[k, 1], a[k, 2], a[k, 3], a[k, 4], a[k, 5], a[k, 6], a[k, 7])


@njit(**_INLINE)
def _ref(a, k):
    """Row k of a reference array [K + 1, NR] as a tuple (entries a step's code never reads cost nothing)."""
    return (a[k, 0], a[k, 1], a[k, 2], a[k, 3], a[k, 4], a[k, 5], a[k, 6], a[k, 7], a[k, 8], a[k, 9], a[k, 10],
            a[k, 11], a[k, 12], a[k, 13], a[k, 14])


@njit(**_INLINE)
def _row12(a, k):
    return (a[k, 0], a[k, 1], a[k, 2], a[k, 3], a[k, 4], a[k, 5], a[k, 6], a[k, 7], a[k, 8], a[k, 9], a[k, 10],
            a[k, 11])


@njit(**_INLINE)
def _ring12(a, i, slot):
    return (a[i, slot, 0], a[i, slot, 1], a[i, slot, 2], a[i, slot, 3], a[i, slot, 4], a[i, slot, 5], a[i, slot, 6],
            a[i, slot, 7], a[i, slot, 8], a[i, slot, 9], a[i, slot, 10], a[i, slot, 11])


# The delays, one implementation for the fused and the stepwise paths: a drone's ring ``history[i]``
# [dm + 1, 12] holds the true state of time t in slot t mod (dm + 1), and ``queue`` [da + 1, 4] its
# commands likewise (:func:`_delayed`).
@njit(**_INLINE)
def _seen(now, history, i, step, dm, start):
    """The true state drone i's sensors see at ``step``: ``now``, the one ``dm`` steps old, or ``start``
    while there is none that old."""
    if dm == 0:
        return now
    return _ring12(history, i, (step - dm) % (dm + 1)) if step >= dm else start


@njit(**_INLINE)
def _remember(history, i, step, dm, s):
    """Keep the state after ``step`` (of time step + 1) in drone i's ring, when it has a measurement delay."""
    if dm > 0:
        slot = (step + 1) % (dm + 1)
        for q in range(12):
            history[i, slot, q] = s[q]


# The steps of a fused episode around a controller (rings, fly, ended, trace), for the other controller
# families (controllers/). Luukkonen's full episode spells them out: through them it ran 4 % slower
# (docs/architecture.md, "The plain kernel").
@njit(**_INLINE)
def rings(i, j, x0, dm, da, trace_s):
    """Drone i's delay rings for a fused episode in scenario j, kept as the nodes' steps keep theirs
    (_seen, _remember, _delayed), and whether it is traced (its first state then in ``trace_s``)."""
    history = np.empty((1, dm + 1, 12))
    history[0, 0] = x0[j]
    queue = np.empty((da + 1, 4))
    traced = trace_s.shape[0] > 0
    if traced:
        trace_s[i, 0] = x0[j]
    return history, queue, traced


@njit(**_INLINE)
def fly(i, k, u, s, w, Pc, P, R, W, lim, obj, want, dt, substeps, queue, history, da, dm, a, prev, iae, traced,
        trace_s, trace_u, trace_w):
    """Drone i's step k of a fused episode after its controller commanded ``u``: the actuation delay, the
    plant, the objectives, the measurement delay's ring and the traces; (state, rotor speeds, alive,
    objective sums)."""
    act = _delayed(u, queue, k, da, Pc)
    s, w, cut, clipped = plant_step(s, act, P, _row3(W, k), dt, substeps, w)
    alive, prev, iae = objectives.accumulate(s, _ref(R, k + 1), _ref(R, k), lim, k + 1, u, cut, clipped, obj, want,
                                             a, prev, iae)
    _remember(history, 0, k, dm, s)
    if traced:
        trace(i, k, alive, s, u, w, trace_s, trace_u, trace_w)
    return s, w, alive, prev, iae


@njit(**_INLINE)
def ended(a, prev, iae, alive, k, st):
    """A fused episode's end: keep its objective sums, and its status ``st`` (alive, or the step it diverged at)."""
    objectives.keep(a, prev, iae)
    st[0] = 1.0 if alive else 0.0
    st[1] = 0.0 if alive else k


@njit(**_INLINE)
def trace(i, k, alive, s, u, w, trace_s, trace_u, trace_w):
    """Keep drone i's command, rotor speeds and state after step k; NaN after it diverged."""
    for q in range(4):
        trace_u[i, k, q] = u[q]
        trace_w[i, k, q] = w[q]
    for q in range(12):
        trace_s[i, k + 1, q] = s[q]
    if not alive:
        trace_s[i, k + 2:] = np.nan
        trace_u[i, k + 1:] = np.nan
        trace_w[i, k + 1:] = np.nan


def _episode(plain):
    """Drone i's fused episode, compiled with ``plain`` a constant: it drops what a plain batch has not (sensors'
    noise and delay, actuation delay, the rotor model, wind, windup, a mission, objective kinds besides the IAE,
    traces), and LLVM the branches and loads of them; the same numbers as without it."""
    @njit(**_OPTS)
    def episode(i, per, x0, gains, ki, windup, Pc, plant, ref, wind, noise, delays, lim, obj, want, dt, steps,
                substeps, acc, status, trace_s, trace_u, trace_w):
        c, j = i // per, i % per
        s = _row12(x0, j)
        P, R, W, N = plant[j], ref[j], wind[j], noise[j]
        dm, da = delays[j, 0], delays[j, 1]
        g_i, ki_i, wu_i = _row8(gains, c), _row4(ki, c), _row8(windup, c)
        a = acc[i]
        prev, iae = objectives.start(s, _ref(R, 0), obj, a), (0.0, 0.0, 0.0, 0.0)
        integ = (0.0, 0.0, 0.0, 0.0)
        w = hover_speeds(Pc, P)
        history = np.empty((1, dm + 1, 12))
        history[0, 0] = x0[j]
        queue = np.empty((da + 1, 4))
        traced = not plain and trace_s.shape[0] > 0
        if traced:
            trace_s[i, 0] = x0[j]
        start = _row12(x0, j)
        alive, k = True, 0
        while alive and k < steps:
            ref_k = _ref(R, k)
            if plain:
                u, integ = law(s, g_i, ki_i, wu_i, integ, ref_k, Pc, dt, math.cos(s[6]), math.cos(s[7]), False)
                for _ in range(substeps):
                    s = rk4_held(s, u, P, dt / substeps)
                alive, prev, iae = objectives.iae_step(s, _ref(R, k + 1), lim, prev, iae)
            else:
                seen = _seen(s, history, 0, k, dm, start)
                u, integ = control(measure(seen, _row8(N, k)), g_i, ki_i, wu_i, integ, ref_k, Pc, dt)
                act = _delayed(u, queue, k, da, Pc)
                s, w, cut, clipped = plant_step(s, act, P, _row3(W, k), dt, substeps, w)
                alive, prev, iae = objectives.accumulate(s, _ref(R, k + 1), ref_k, lim, k + 1, u, cut, clipped, obj,
                                                         want, a, prev, iae)
                _remember(history, 0, k, dm, s)
                if traced:
                    for q in range(4):
                        trace_u[i, k, q] = u[q]
                        trace_w[i, k, q] = w[q]
                    for q in range(12):
                        trace_s[i, k + 1, q] = s[q]
                    if not alive:
                        trace_s[i, k + 2:] = np.nan
                        trace_u[i, k + 1:] = np.nan
                        trace_w[i, k + 1:] = np.nan
            k += 1
        ended(a, prev, iae, alive, k, status[i])
    return episode


_full_episode, _plain_episode = _episode(False), _episode(True)


def _fused(plain):
    """The fused rollout kernel, compiled with ``plain`` as a constant (LLVM drops the branches it decides)."""
    @njit(parallel=True, **_OPTS)
    def fused(per, x0, gains, ki, windup, Pc, plant, ref, wind, noise, delays, lim, obj, want, dt, steps, substeps,
              acc, status, metrics, trace_s, trace_u, trace_w):
        for i in prange(acc.shape[0]):
            # np.int64: the parfor lowers i as uint64 where typing saw int64, and the episode was compiled
            # twice (19 s and 45 s of a first run's 70 s; 25 s with one compilation)
            if plain:
                _plain_episode(np.int64(i), per, x0, gains, ki, windup, Pc, plant, ref, wind, noise, delays, lim, obj,
                               want, dt, steps, substeps, acc, status, trace_s, trace_u, trace_w)
            else:
                _full_episode(np.int64(i), per, x0, gains, ki, windup, Pc, plant, ref, wind, noise, delays, lim, obj,
                              want, dt, steps, substeps, acc, status, trace_s, trace_u, trace_w)
            objectives.finish(acc[i], status[i], lim, dt, steps, want, metrics[i])
    return fused


#: Fused closed-loop episodes, in parallel over drones; drone i flies candidate i // per in scenario i % per.
#: ``plain_rollout_kernel`` is the same for a batch with no disturbance (``ScenarioArrays.plain``), infinite
#: windup, the IAE alone and no traces: the off features' branches and loads are gone from its loop.
rollout_kernel, plain_rollout_kernel = _fused(False), _fused(True)


# The nodes' steps (batch_measure, batch_control, batch_plant_step) split the drones into k contiguous
# ranges run in parallel (k from ``rollout.ranges``: at most the node's ``threads``). A range's serial
# loop keeps its helpers inlined (a prange over drones calling them defeats numba's array analysis;
# calling get_num_threads inside would stop the kernel being cached), and drones never share a
# value, so the numbers do not depend on k. Even with k = 1 this form is faster than the same range
# called without a parallel region, and a parallel region wakes as many threads as the calling
# thread's numba threads whatever k, so the nodes set theirs (figures: docs/ros.md, "Speed").
@njit(**_OPTS)
def _measure_range(lo, hi, states, history, x0, step, per, delays, noise, measured):
    for i in range(lo, hi):
        j = i % per
        seen = _seen(_row12(states, i), history, i, step, delays[j, 0], _row12(x0, j))
        m = measure(seen, _row8(noise[j], step))
        for q in range(12):
            measured[i, q] = m[q]


@njit(parallel=True, **_OPTS)
def batch_measure(states, history, x0, step, per, delays, noise, measured, k):
    """The measurements [N, 12] of control step ``step`` of live drones (the state of dm steps ago plus noise)."""
    n = states.shape[0]
    for t in prange(k):
        _measure_range(n * t // k, n * (t + 1) // k, states, history, x0, step, per, delays, noise, measured)


@njit(**_INLINE)
def _setpoints(a, k):
    """Columns 12 on of an observation row: the reference row."""
    return (a[k, 12], a[k, 13], a[k, 14], a[k, 15], a[k, 16], a[k, 17], a[k, 18], a[k, 19], a[k, 20], a[k, 21],
            a[k, 22], a[k, 23], a[k, 24], a[k, 25], a[k, 26])


@njit(**_OPTS)
def _control_range(lo, hi, observed, per, gains, ki, windup, integ, P, dt, commands):
    for i in range(lo, hi):
        bad = False
        for q in range(OBSERVATION):
            v = observed[i, q]
            bad = bad | ((v - v) != 0.0)   # NaN exactly where v is not finite; no chain of adds to wait on
        if bad:
            continue
        c = i // per
        u, ig = control(_row12(observed, i), _row8(gains, c), _row4(ki, c), _row8(windup, c), _row4(integ, i),
                        _setpoints(observed, i), P, dt)
        for q in range(4):
            commands[i, q] = u[q]
            integ[i, q] = ig[q]


@njit(parallel=True, **_OPTS)
def batch_control(observed, per, gains, ki, windup, integ, P, dt, commands, k):
    """The controller node's step: commands[N, 4] from observations[N, OBSERVATION] (measured state, reference row);
    drone i flies gains[i // per]. A drone whose observation is not finite keeps its command and its
    integrator."""
    n = observed.shape[0]
    for t in prange(k):
        _control_range(n * t // k, n * (t + 1) // k, observed, per, gains, ki, windup, integ, P, dt, commands)


@njit(**_INLINE)
def _delayed(u, queue, step, da, Pc):
    """The command that reaches the rotors now: ``u`` itself, or the one ``da`` steps old from the
    ring ``queue`` [da + 1, 4] (which takes ``u``); the nominal hover command before the first one."""
    if da == 0:
        return u
    for q in range(4):
        queue[step % (da + 1), q] = u[q]
    return _row4(queue, (step - da) % (da + 1)) if step >= da else (Pc[MASS] * Pc[GRAVITY], 0.0, 0.0, 0.0)


@njit(**_INLINE)
def _score(i, s, u, cut, clipped, step, R, dm, lim, obj, want, states, history, acc, status):
    """Store drone i's state after ``step`` (and in its delay history) and add it to its objectives."""
    for q in range(12):
        states[i, q] = s[q]
    _remember(history, i, step, dm, s)   # a loop of its own: a branch inside the one above cost the step 25 %
    prev, iae = objectives.kept(acc[i])
    alive, prev, iae = objectives.accumulate(s, _ref(R, step + 1), _ref(R, step), lim, step + 1, u, cut, clipped,
                                             obj, want, acc[i], prev, iae)
    objectives.keep(acc[i], prev, iae)
    if not alive:
        status[i, 0] = 0.0
        status[i, 1] = step + 1


@njit(**_OPTS)
def batch_observe(measured, refs, per, out):
    """What each controller gets, into ``out`` [N, OBSERVATION]: drone i's measurement and the reference row
    ``refs`` [S, NR] of its scenario i % per."""
    for i in range(measured.shape[0]):
        for q in range(12):
            out[i, q] = measured[i, q]
        j = i % per
        for q in range(NR):
            out[i, 12 + q] = refs[j, q]


@njit(**_OPTS)
def _plant_step_range(lo, hi, states, commands, step, per, Pc, plant, ref, wind, delays, lim, obj, want, dt, substeps,
                      history, queue, rotor_speeds, acc, status):
    for i in range(lo, hi):
        if status[i, 0] == 0.0:
            continue
        j = i % per
        u = _row4(commands, i)
        act = _delayed(u, queue[i], step, delays[j, 1], Pc)
        s, w, cut, clipped = plant_step(_row12(states, i), act, plant[j], _row3(wind[j], step), dt, substeps,
                                        _row4(rotor_speeds, i))
        for q in range(4):
            rotor_speeds[i, q] = w[q]
        _score(i, s, u, cut, clipped, step, ref[j], delays[j, 0], lim, obj, want, states, history, acc, status)


@njit(parallel=True, **_OPTS)
def batch_plant_step(states, commands, step, per, Pc, plant, ref, wind, delays, lim, obj, want, dt, substeps,
                     history, queue, rotor_speeds, acc, status, k):
    """The simulator node's step: delay the commands, advance live drones in the wind, accumulate objectives."""
    n = states.shape[0]
    for t in prange(k):
        _plant_step_range(n * t // k, n * (t + 1) // k, states, commands, step, per, Pc, plant, ref, wind, delays,
                          lim, obj, want, dt, substeps, history, queue, rotor_speeds, acc, status)


@njit(**_OPTS)
def batch_delay(commands, step, per, Pc, delays, queue, status, acted):
    """For a plant of its own (``plants/``): the commands [N, 4] of live drones as they reach the plant
    after the actuation delay, into ``acted``."""
    for i in range(commands.shape[0]):
        if status[i, 0] != 0.0:
            act = _delayed(_row4(commands, i), queue[i], step, delays[i % per, 1], Pc)
            for q in range(4):
                acted[i, q] = act[q]


@njit(**_OPTS)
def batch_score(states, new_states, commands, cut, clipped, step, per, ref, delays, lim, obj, want, history, acc,
                status):
    """For a plant of its own: take live drones' states [N, 12] after ``step`` (from ``new_states``), with the
    commands demanded and what the limits cut ([N, 4], [N]), into the objectives and divergence checks."""
    for i in range(states.shape[0]):
        if status[i, 0] != 0.0:
            j = i % per
            _score(i, _row12(new_states, i), _row4(commands, i), _row4(cut, i), clipped[i], step, ref[j],
                   delays[j, 0], lim, obj, want, states, history, acc, status)


@njit(**_OPTS)
def batch_start(states, x0, per, Pc, plant, ref, obj, history, rotor_speeds, acc, status):
    """Put every drone at its scenario's start: states, delay history, hover rotor speeds, objective sums."""
    for i in range(states.shape[0]):
        j = i % per
        for q in range(12):
            states[i, q] = x0[j, q]
            history[i, 0, q] = x0[j, q]
        w = hover_speeds(Pc, plant[j])
        for q in range(4):
            rotor_speeds[i, q] = w[q]
        objectives.start(_row12(x0, j), _ref(ref[j], 0), obj, acc[i])
        status[i, 0] = 1.0
        status[i, 1] = 0.0


@njit(**_OPTS)
def batch_finish(acc, status, lim, dt, steps, want, metrics):
    """Objectives [N, ROWS + 1, 4] at episode end."""
    for i in range(acc.shape[0]):
        objectives.finish(acc[i], status[i], lim, dt, steps, want, metrics[i])
