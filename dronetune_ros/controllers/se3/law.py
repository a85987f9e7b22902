"""The geometric SE(3) tracking controller on one drone (Lee, Leok and McClamroch 2010, as RotorPy's
``SE3Control.update`` computes it): the force F = m (-kp (x - x_d) - kd (v - v_d) + a_d + g e3) of the reference's
position, velocity and acceleration, the thrust F . b3 along the body axis, the attitude that points b3 along F
with the reference's heading, the attitude error e_R = vee(R_d^T R - R^T R_d) / 2 and the torque
I (-kp_att e_R - kd_att omega) + omega x I omega. Away from a mission the reference row still holds a point
(x_d, y_d, z_d) and a yaw: the controller holds them. Its command (thrust in N, body torques in N m) goes to the
plant's mixer, as RotorPy's ``cmd_ctbm`` abstraction takes it."""
import math

from numba import njit

from ...model.jit import INLINE as _INLINE
from ...model.reference import AX, PSI, VX, X, Z
from ..rotations import body_rates


#: The per-candidate law vector: position and velocity gains per axis, the attitude gains, the nominal mass,
#: gravity and inertia.
LAW = ('KP_X', 'KP_Y', 'KP_Z', 'KD_X', 'KD_Y', 'KD_Z', 'KP_ATT', 'KD_ATT', 'MASS', 'GRAVITY', 'IXX', 'IYY', 'IZZ')
KP, KD, KP_ATT, KD_ATT, MASS, GRAVITY, INERTIA = (LAW.index(n) for n in ('KP_X', 'KD_X', 'KP_ATT', 'KD_ATT', 'MASS',
                                                                         'GRAVITY', 'IXX'))
NL = len(LAW)
#: The law keeps no state between steps; a drone's row holds one unused entry.
MEM = ('UNUSED',)
NM = len(MEM)


@njit(**_INLINE)
def _columns(phi, theta, psi):
    """The columns of R = Rz(psi) Ry(theta) Rx(phi): the body axes in the world frame."""
    sp, cp, st, ct, ss, cs = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta), math.sin(psi), math.cos(psi)
    return ((cs * ct, ss * ct, -st), (cs * st * sp - ss * cp, ss * st * sp + cs * cp, ct * sp),
            (cs * st * cp + ss * sp, ss * st * cp - cs * sp, ct * cp))


@njit(**_INLINE)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(**_INLINE)
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(**_INLINE)
def _unit(a):
    n = math.sqrt(_dot(a, a))
    return (a[0] / n, a[1] / n, a[2] / n)


@njit(**_INLINE)
def control(m, ref, law, c, mem, i, Pc, dt):
    """One step on measurement ``m`` (the model's 12 states) and reference row ``ref``: (thrust, body torques)."""
    mass = law[c, MASS]
    force = (mass * (-law[c, KP] * (m[0] - ref[X]) - law[c, KD] * (m[3] - ref[VX]) + ref[AX]),
             mass * (-law[c, KP + 1] * (m[1] - ref[X + 1]) - law[c, KD + 1] * (m[4] - ref[VX + 1]) + ref[AX + 1]),
             mass * (-law[c, KP + 2] * (m[2] - ref[Z]) - law[c, KD + 2] * (m[5] - ref[VX + 2]) + ref[AX + 2]
                     + law[c, GRAVITY]))
    r = _columns(m[6], m[7], m[8])
    thrust = _dot(force, r[2])
    b3 = _unit(force)
    b2 = _unit(_cross(b3, (math.cos(ref[PSI]), math.sin(ref[PSI]), 0.0)))
    b1 = _cross(b2, b3)
    d = (b1, b2, b3)
    # e_R = vee(S), S = (R_d^T R - R^T R_d) / 2, S_ij = (b_i . r_j - r_i . b_j) / 2
    e = (-0.5 * (_dot(d[1], r[2]) - _dot(r[1], d[2])), 0.5 * (_dot(d[0], r[2]) - _dot(r[0], d[2])),
         -0.5 * (_dot(d[0], r[1]) - _dot(r[0], d[1])))
    w = body_rates(m)
    ix, iy, iz = law[c, INERTIA], law[c, INERTIA + 1], law[c, INERTIA + 2]
    gyro = _cross(w, (ix * w[0], iy * w[1], iz * w[2]))
    return (thrust, ix * (-law[c, KP_ATT] * e[0] - law[c, KD_ATT] * w[0]) + gyro[0],
            iy * (-law[c, KP_ATT] * e[1] - law[c, KD_ATT] * w[1]) + gyro[1],
            iz * (-law[c, KP_ATT] * e[2] - law[c, KD_ATT] * w[2]) + gyro[2])
