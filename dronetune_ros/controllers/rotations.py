"""Rotations both flight-stack families use, as numba functions the kernels inline: quaternions (w, x, y, z)
of ZYX Euler angles and of rotation matrices, their Hamilton product, and the body rates of the model's Euler
angles and rates."""
import math

from numba import njit

from ..model.jit import INLINE as _INLINE, OPTS as _OPTS


@njit(**_OPTS)
def euler_quaternion(phi, theta, psi):
    """The unit quaternion (w, x, y, z) of the ZYX Euler angles, as the model's rotation R = Rz Ry Rx."""
    cr, sr = math.cos(0.5 * phi), math.sin(0.5 * phi)
    cp, sp = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cy, sy = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


@njit(**_OPTS)
def product(a, b):
    """The Hamilton product a b."""
    return (a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
            a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
            a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0])


@njit(**_INLINE)
def body_rates(m):
    """Body angular velocity (p, q, r) of the measured Euler angles and rates ``m`` (the model's W eta_d)."""
    sp, cp = math.sin(m[6]), math.cos(m[6])
    st, ct = math.sin(m[7]), math.cos(m[7])
    return (m[9] - st * m[11], cp * m[10] + sp * ct * m[11], -sp * m[10] + cp * ct * m[11])


@njit(**_OPTS)
def dcm_quaternion(x, y, z):
    """The unit quaternion (w, x, y, z) of the rotation whose matrix has the columns ``x``, ``y``, ``z`` (the body
    axes in the world frame), by Shepperd's branches on the largest diagonal term (as PX4's Quaternion(Dcm))."""
    trace = x[0] + y[1] + z[2]
    if trace > 0.0:
        t = math.sqrt(1.0 + trace)
        h = 0.5 / t
        return (0.5 * t, (y[2] - z[1]) * h, (z[0] - x[2]) * h, (x[1] - y[0]) * h)
    if x[0] > y[1] and x[0] > z[2]:
        t = math.sqrt(1.0 + x[0] - y[1] - z[2])
        h = 0.5 / t
        return ((y[2] - z[1]) * h, 0.5 * t, (x[1] + y[0]) * h, (z[0] + x[2]) * h)
    if y[1] > z[2]:
        t = math.sqrt(1.0 - x[0] + y[1] - z[2])
        h = 0.5 / t
        return ((z[0] - x[2]) * h, (x[1] + y[0]) * h, 0.5 * t, (y[2] + z[1]) * h)
    t = math.sqrt(1.0 - x[0] - y[1] + z[2])
    h = 0.5 / t
    return ((x[1] - y[0]) * h, (z[0] + x[2]) * h, (y[2] + z[1]) * h, 0.5 * t)
