"""Per-axis episode objectives, accumulated step by step in the numba kernel (one drone at a time).

Every kind is computed for the four axes (phi, theta, psi, z) from the TRUE state (the sensors'
noise and delay are the controller's problem, not the score's); on a mission (``reference.MISSION``) the
axes are (along-track, cross-track, psi, z): the horizontal position error split along the path's tangent and
across it (left positive), in m. Errors are e = x - x_d, sampled at the K + 1 step boundaries of an episode of
T = K dt:

``iae``               time-averaged |e| (trapezoid): the paper's objective
``itae``              (2 / T^2) int t |e| dt (trapezoid): |e| weighted by time, a weighted mean of |e|
``ise``               time-averaged e^2 (trapezoid)
``overshoot``         largest excursion past the setpoint, opposite to the error when the setpoint last moved
``settling_time``     seconds from each setpoint change until |e| stays inside the band, summed
``control_effort``    time-averaged |u - u_hover| / authority of the axis's command, each sample at most 1
``rotor_saturation``  share of the steps in which the rotor limits cut the axis's command

Two more rows feed the success check: the largest |e| of the episode and of its final window.
A drone that diverges at step k_d gets every objective B (2 - k_d / K), with B the bound of the
kind (the divergence limits L for the error kinds, max_distance for a mission's along- and cross-track,
L^2 for ise, T for settling time, 1 for the shares), which exceeds the objective of a drone that stays within
the limits and is better the longer the drone survived.

``obj`` (packed in ``arrays.py``): settling band (4), 1 / authority (4, axis order), hover
thrust, first sample of the final window. ``want`` [ROWS] says which rows to compute (IAE is
always computed, and ``want[0]`` says whether any other is); the others come out NaN, and a
tuning that needs one kind does not pay for all.
"""
import math

from numba import njit

from .jit import INLINE as _INLINE, OPTS as _OPTS
from .reference import MISSION, PSI, PHI, THETA, TX, TY, X, Y, Z


#: The objective kinds, in the order of the rows of a metrics array.
KINDS = ('iae', 'itae', 'ise', 'overshoot', 'settling_time', 'control_effort', 'rotor_saturation')
#: Rows after the kinds: the largest |error| of the episode and of its final window.
MAX_ERROR, FINAL_ERROR = len(KINDS), len(KINDS) + 1
ROW_NAMES = KINDS + ('max_error', 'final_error')
ROWS = len(ROW_NAMES)
#: Extra accumulator rows: approach sign, segment start, last sample outside the band, previous |e|,
#: saturated steps (column 0) and whether the episode is a mission (its column 1).
_SIGN, _SEGMENT, _LAST_OUT, _PREV, _SATURATED = ROWS, ROWS + 1, ROWS + 2, ROWS + 3, ROWS + 4
_MISSION = _SATURATED
ACC_ROWS = ROWS + 5
#: Which command drives each axis (phi, theta, psi, z) in (T, tau_phi, tau_theta, tau_psi).
_COMMAND_OF_AXIS = (1, 2, 3, 0)
_IAE, _ITAE, _ISE, _OVERSHOOT, _SETTLING, _EFFORT, _CUT = range(7)


@njit(**_OPTS)
def _signed_errors(s, ref):
    if ref[MISSION] != 0.0:
        ex, ey = s[0] - ref[X], s[1] - ref[Y]
        return (ex * ref[TX] + ey * ref[TY], ey * ref[TX] - ex * ref[TY], s[8] - ref[PSI], s[2] - ref[Z])
    return _attitude_errors(s, ref)


@njit(**_OPTS)
def _attitude_errors(s, ref):
    return (s[6] - ref[PHI], s[7] - ref[THETA], s[8] - ref[PSI], s[2] - ref[Z])


@njit(**_OPTS)
def _iae_sums(e, prev, iae):
    """(|errors|, IAE sums with the trapezoid's new term) of the signed errors ``e``."""
    ea = (abs(e[0]), abs(e[1]), abs(e[2]), abs(e[3]))
    return ea, (iae[0] + (prev[0] + ea[0]), iae[1] + (prev[1] + ea[1]), iae[2] + (prev[2] + ea[2]),
                iae[3] + (prev[3] + ea[3]))


@njit(**_OPTS)
def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(**_INLINE)
def has_diverged(s, ref, lim):
    """Non-finite state, tilt at the limit, yaw run away, or position run away (from x_d, y_d, z_d)."""
    # Any NaN or inf among the states makes their sum non-finite, and then total - total is NaN. The tests are
    # joined by | rather than or: no branch, so that a loop over drones (lanes.py) can be vectorised.
    total = (s[0] + s[1] + s[2] + s[3] + s[4] + s[5] + s[6] + s[7] + s[8] + s[9] + s[10] + s[11])
    dx, dy, dz = s[0] - ref[X], s[1] - ref[Y], s[2] - ref[Z]
    return (((total - total) != 0.0) | (abs(s[6]) >= lim[0]) | (abs(s[7]) >= lim[0])
            | (abs(s[8] - ref[PSI]) > lim[1]) | (dx * dx + dy * dy + dz * dz > lim[2] * lim[2]))


@njit(**_INLINE)
def start(s, ref, obj, a):
    """Reset the accumulator rows ``a`` [ACC_ROWS, 4] with sample 0 (the start state); returns its |errors|."""
    e = _signed_errors(s, ref)
    for ax in range(4):
        for r in range(ACC_ROWS):
            a[r, ax] = 0.0
        ea = abs(e[ax])
        a[_PREV, ax] = ea
        a[_SIGN, ax] = _sign(e[ax])
        a[_LAST_OUT, ax] = 0.0 if ea > obj[ax] else -1.0
        a[MAX_ERROR, ax] = ea
        if obj[9] <= 0.0:
            a[FINAL_ERROR, ax] = ea
    a[_MISSION, 1] = ref[MISSION]
    return (abs(e[0]), abs(e[1]), abs(e[2]), abs(e[3]))


@njit(**_INLINE)
def accumulate(s, ref, ref_prev, lim, n, u, cut, clipped, obj, want, a, prev, iae):
    """Add sample ``n`` (the state after step n - 1 under the demanded command ``u``).

    The IAE sums ``iae`` and the previous |errors| ``prev`` are tuples (registers in the fused
    loop); the other kinds wanted accumulate in ``a`` (``want[0]``: any of them). Returns
    (alive, |errors|, IAE sums); a diverged drone keeps its old sums.
    """
    if has_diverged(s, ref, lim):
        return False, prev, iae
    e = _signed_errors(s, ref)
    ea, sums = _iae_sums(e, prev, iae)
    if want[0]:
        for ax in range(4):
            now, ep = ea[ax], prev[ax]
            if want[_ITAE]:
                a[_ITAE, ax] += (n - 1) * ep + n * now
            if want[_ISE]:
                a[_ISE, ax] += ep * ep + now * now
            if want[_OVERSHOOT] or want[_SETTLING]:
                if ref[ax] != ref_prev[ax]:  # the setpoint moved: a new segment for overshoot and settling
                    a[_SETTLING, ax] += a[_LAST_OUT, ax] + 1.0 - a[_SEGMENT, ax]
                    a[_SEGMENT, ax] = n
                    a[_LAST_OUT, ax] = n - 1.0
                    a[_SIGN, ax] = _sign(e[ax])
                if now > obj[ax]:
                    a[_LAST_OUT, ax] = n
                a[_OVERSHOOT, ax] = max(a[_OVERSHOOT, ax], -a[_SIGN, ax] * e[ax])
            if want[_EFFORT]:
                c = _COMMAND_OF_AXIS[ax]
                a[_EFFORT, ax] += min(abs(u[c] - (obj[8] if c == 0 else 0.0)) * obj[4 + ax], 1.0)
            if want[_CUT]:
                a[_CUT, ax] += cut[ax]
            if want[MAX_ERROR]:
                a[MAX_ERROR, ax] = max(a[MAX_ERROR, ax], now)
            if want[FINAL_ERROR] and n >= obj[9]:
                a[FINAL_ERROR, ax] = max(a[FINAL_ERROR, ax], now)
    if clipped:
        a[_SATURATED, 0] += 1.0
    return True, ea, sums


@njit(**_OPTS)
def iae_step(s, ref, lim, prev, iae):
    """:func:`accumulate` of the plain path (``kernel.plain_rollout_kernel``): the IAE alone, no mission."""
    if has_diverged(s, ref, lim):
        return False, prev, iae
    ea, sums = _iae_sums(_attitude_errors(s, ref), prev, iae)
    return True, ea, sums


@njit(**_INLINE)
def keep(a, prev, iae):
    """Store the tuple part of the sums in ``a`` (between stepwise calls, and before ``finish``)."""
    for ax in range(4):
        a[_PREV, ax] = prev[ax]
        a[_IAE, ax] = iae[ax]


@njit(**_INLINE)
def kept(a):
    """(previous |errors|, IAE sums) of ``a`` as tuples."""
    return (a[_PREV, 0], a[_PREV, 1], a[_PREV, 2], a[_PREV, 3]), (a[_IAE, 0], a[_IAE, 1], a[_IAE, 2], a[_IAE, 3])


@njit(**_INLINE)
def finish(a, status, lim, dt, steps, want, out):
    """Objectives of every kind into ``out`` [ROWS + 1, 4]; row ROWS, column 0: the saturated share of steps.

    ``status`` is (alive, divergence step).
    """
    if status[0] != 0.0:
        for ax in range(4):
            out[_IAE, ax] = a[_IAE, ax] * 0.5 / steps
            out[_ITAE, ax] = a[_ITAE, ax] / (steps * steps)
            out[_ISE, ax] = a[_ISE, ax] * 0.5 / steps
            out[_OVERSHOOT, ax] = a[_OVERSHOOT, ax]
            out[_SETTLING, ax] = (a[_SETTLING, ax] + min(a[_LAST_OUT, ax] + 1.0, steps) - a[_SEGMENT, ax]) * dt
            out[_EFFORT, ax] = a[_EFFORT, ax] / steps
            out[_CUT, ax] = a[_CUT, ax] / steps
            out[MAX_ERROR, ax] = a[MAX_ERROR, ax]
            out[FINAL_ERROR, ax] = a[FINAL_ERROR, ax]
        out[ROWS, 0] = a[_SATURATED, 0] / steps
    else:
        frac = 2.0 - status[1] / steps
        for ax in range(4):
            bound = (lim[2] if a[_MISSION, 1] != 0.0 else lim[0]) if ax < 2 else (lim[1] if ax == 2 else lim[2])
            out[_IAE, ax] = bound * frac
            out[_ITAE, ax] = bound * frac
            out[_ISE, ax] = bound * bound * frac
            out[_OVERSHOOT, ax] = bound * frac
            out[_SETTLING, ax] = steps * dt * frac
            out[_EFFORT, ax] = frac
            out[_CUT, ax] = frac
            out[MAX_ERROR, ax] = bound * frac
            out[FINAL_ERROR, ax] = bound * frac
        out[ROWS, 0] = a[_SATURATED, 0] / status[1]
    for ax in range(4):
        for r in range(1, ROWS):
            if not want[r]:
                out[r, ax] = math.nan
        if ax:
            out[ROWS, ax] = 0.0
