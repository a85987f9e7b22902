"""The fast path: the drones of a batch stepped in SIMD lanes, for episodes with every disturbance off.

A block of :data:`LANES` drones of one scenario keeps its state in structure-of-arrays form (entry q of lane l
at ``q * LANES + l``) and steps all of them in one loop free of branches, which LLVM vectorises (4 doubles an
instruction with AVX2). libm's sine and cosine are not vectorised, so the lanes bring their own
(:func:`sincos`: Cephes's ``sin.c`` polynomials, within 2^-53 of libm's): the objectives agree with the
reference path (``kernel.py``) to a few 1e-15 relative as a rule, not bit for bit (a trajectory that passes an
integrator gate or a limit within that last bit can differ by more); ``test/test_lanes.py`` states the
tolerance and what it was measured on. The law, the equations of motion, the divergence test and the objectives' end are the reference
path's own functions (``kernel.law``, ``kernel.motion``, ``objectives.has_diverged``, ``objectives.finish``).

What the lanes fly (:func:`unsupported` names what they do not): the Luukkonen law with its integrator and
windup, one RK4 step a control step, no rotor model, no wind, noise or delay, a constant reference, the IAE.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from . import kernel, objectives
from .jit import INLINE as _INLINE, OPTS as _OPTS
from .params import KI_NAMES
from .reference import MISSION, PHI, PSI, THETA, Z

#: Drones a block steps together: a few AVX2 vectors, small enough for the block's arrays to stay in L1.
LANES = 16

# Cephes sin.c (Moshier): sin r = r + r^3 S(r^2), cos r = 1 - r^2 / 2 + r^4 C(r^2) on |r| <= pi / 4, after
# r = x - n pi / 2 in three parts (Cody and Waite), n the nearest integer to x 2 / pi.
_S = (1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
      -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1)
_C = (-1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
      2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2)
_PIO2 = (1.57079625129699707031, 7.54978941586159635336e-8, 5.39030285815811905290e-15)
_ROUND = 6755399441055744.0   # 1.5 * 2^52: (x + _ROUND) - _ROUND is x rounded to the nearest integer


@njit(**_INLINE)
def sincos(x):
    """(sin x, cos x) without a branch or a call, for |x| up to about 1e6."""
    n = (x * (2.0 / math.pi) + _ROUND) - _ROUND
    r = ((x - n * _PIO2[0]) - n * _PIO2[1]) - n * _PIO2[2]
    z = r * r
    s = r + r * z * (((((_S[0] * z + _S[1]) * z + _S[2]) * z + _S[3]) * z + _S[4]) * z + _S[5])
    c = 1.0 - 0.5 * z + z * z * (((((_C[0] * z + _C[1]) * z + _C[2]) * z + _C[3]) * z + _C[4]) * z + _C[5])
    q = n - 4.0 * math.floor(n * 0.25)   # the quadrant, 0..3
    return ((s if q == 0.0 else (c if q == 1.0 else (-s if q == 2.0 else -c))),
            (c if q == 0.0 else (-s if q == 1.0 else (-c if q == 2.0 else s))))


@njit(**_INLINE)
def _derivatives(s, u, P):
    """``kernel.derivatives`` in still air with :func:`sincos`."""
    sp, cp = sincos(s[6])
    st, ct = sincos(s[7])
    ss, cs = sincos(s[8])
    return kernel.motion(s, u, P, (0.0, 0.0, 0.0), sp, cp, st, ct, ss, cs)


@njit(**_INLINE)
def _lane(a, q, l):
    return a[q * LANES + l]


@njit(**_INLINE)
def _step(S, G, KI, WU, IN, E, SUM, alive, kd, Pc, P, ref, lim, dt, k):
    """Control step k of every lane: the law, one RK4 step, the divergence test and the IAE sums. A lane that
    has diverged keeps its sums and flies on from the zero state, so that no lane branches."""
    h = dt
    for l in range(LANES):
        s = (_lane(S, 0, l), _lane(S, 1, l), _lane(S, 2, l), _lane(S, 3, l), _lane(S, 4, l), _lane(S, 5, l),
             _lane(S, 6, l), _lane(S, 7, l), _lane(S, 8, l), _lane(S, 9, l), _lane(S, 10, l), _lane(S, 11, l))
        gains = (_lane(G, 0, l), _lane(G, 1, l), _lane(G, 2, l), _lane(G, 3, l), _lane(G, 4, l), _lane(G, 5, l),
                 _lane(G, 6, l), _lane(G, 7, l))
        windup = (_lane(WU, 0, l), _lane(WU, 1, l), _lane(WU, 2, l), _lane(WU, 3, l), _lane(WU, 4, l),
                  _lane(WU, 5, l), _lane(WU, 6, l), _lane(WU, 7, l))
        ki = (_lane(KI, 0, l), _lane(KI, 1, l), _lane(KI, 2, l), _lane(KI, 3, l))
        integ = (_lane(IN, 0, l), _lane(IN, 1, l), _lane(IN, 2, l), _lane(IN, 3, l))
        sp, cp = sincos(s[6])
        st, ct = sincos(s[7])
        ss, cs = sincos(s[8])
        u, integ = kernel.law(s, gains, ki, windup, integ, ref, Pc, dt, cp, ct)
        k1 = kernel.motion(s, u, P, (0.0, 0.0, 0.0), sp, cp, st, ct, ss, cs)
        k2 = _derivatives(kernel._axpy(s, 0.5 * h, k1), u, P)
        k3 = _derivatives(kernel._axpy(s, 0.5 * h, k2), u, P)
        k4 = _derivatives(kernel._axpy(s, h, k3), u, P)
        # k1 + 2 k2 + 2 k3 + k4 in kernel.rk4's order
        n = kernel._axpy(s, h / 6.0, kernel._axpy(kernel._axpy(kernel._axpy(k1, 2.0, k2), 2.0, k3), 1.0, k4))
        was = alive[l] != 0.0
        div = objectives.has_diverged(n, ref, lim)
        live = was & (not div)
        # objectives._signed_errors off a mission
        e = (abs(n[6] - ref[PHI]), abs(n[7] - ref[THETA]), abs(n[8] - ref[PSI]), abs(n[2] - ref[Z]))
        for ax in range(4):
            SUM[ax * LANES + l] = SUM[ax * LANES + l] + (E[ax * LANES + l] + e[ax]) if live else SUM[ax * LANES + l]
            E[ax * LANES + l] = e[ax]
            IN[ax * LANES + l] = integ[ax]
        kd[l] = k + 1.0 if was & div else kd[l]
        alive[l] = 1.0 if live else 0.0
        for q in range(12):
            S[q * LANES + l] = n[q] if live else 0.0


@njit(**_OPTS)
def _block(j, c0, C, x0, gains, ki, windup, Pc, P, ref, lim, dt, steps, want, status, metrics):
    """Candidates c0 .. c0 + LANES - 1 (the last repeated past C) in scenario j, to the end of their episodes;
    drone c * per + j gets its status and metrics."""
    per = x0.shape[0]
    S, G, WU = np.empty(12 * LANES), np.empty(8 * LANES), np.empty(8 * LANES)
    KI, IN, E, SUM = np.empty(4 * LANES), np.zeros(4 * LANES), np.empty(4 * LANES), np.zeros(4 * LANES)
    alive, kd = np.ones(LANES), np.zeros(LANES)
    start = (abs(x0[j, 6] - ref[PHI]), abs(x0[j, 7] - ref[THETA]), abs(x0[j, 8] - ref[PSI]), abs(x0[j, 2] - ref[Z]))
    for l in range(LANES):
        c = min(c0 + l, C - 1)
        for q in range(12):
            S[q * LANES + l] = x0[j, q]
        for q in range(8):
            G[q * LANES + l] = gains[c, q]
            WU[q * LANES + l] = windup[c, q]
        for q in range(4):
            KI[q * LANES + l] = ki[c, q]
            E[q * LANES + l] = start[q]
    for k in range(steps):
        _step(S, G, KI, WU, IN, E, SUM, alive, kd, Pc, P, ref, lim, dt, k)
        if alive.max() == 0.0:
            break
    a = np.zeros((objectives.ACC_ROWS, 4))
    for l in range(min(LANES, C - c0)):
        i = (c0 + l) * per + j
        status[i, 0] = alive[l]
        status[i, 1] = 0.0 if alive[l] != 0.0 else kd[l]
        for ax in range(4):
            a[0, ax] = SUM[ax * LANES + l]
        objectives.finish(a, status[i], lim, dt, steps, want, metrics[i])


@njit(parallel=True, **_OPTS)
def lanes_kernel(x0, gains, ki, windup, Pc, plant, ref, lim, dt, steps, want, status, metrics):
    """Every candidate in every scenario (drone c * per + j), in blocks of LANES candidates, in parallel."""
    per, C = x0.shape[0], gains.shape[0]
    blocks = (C + LANES - 1) // LANES
    for b in prange(per * blocks):
        j, c0 = b % per, (b // per) * LANES
        _block(np.int64(j), np.int64(c0), C, x0, gains, ki, windup, Pc, plant[j], ref[j, 0], lim, dt, steps, want,
               status, metrics)


def unsupported(arr) -> str:
    """Why the lanes cannot fly the scenarios ``arr`` (a ``ScenarioArrays``), or '' when they can."""
    base = arr.scenario
    reasons = [(base.controller != 'luukkonen', f'controller {base.controller!r}: the lanes fly the Luukkonen law'),
               (arr.params.rotor_model, 'rotor_model: true'),
               (base.substeps != 1, f'substeps {base.substeps}: the lanes take one RK4 step a control step'),
               (np.any(arr.wind != 0.0), 'wind'), (np.any(arr.noise != 0.0), 'sensor noise or bias'),
               (np.any(arr.delays != 0), 'a measurement or actuation delay'),
               (np.any(arr.references != arr.references[:, :1]), 'a reference that changes'),
               (np.any(arr.references[:, 0, MISSION] != 0.0), 'a mission')]
    return '; '.join(why for on, why in reasons if on)


def rollout(gains, params=None, scenario=None, ki=None, *, scenarios=None, integral_limit=None,
            integral_gate=None, kinds=('iae',)):
    """``model.rollout`` (the IAE) on the lanes: a ``RolloutResult`` whose objectives are the reference path's to
    within the tolerance above. Scenarios the lanes do not fly are refused in one line naming what they hold."""
    from .rollout import _result, as_gain_matrix, buffers, episode_arrays, wanted, windup_bounds
    if tuple(np.atleast_1d(kinds)) != ('iae',):
        raise ValueError(f'the lanes compute the IAE alone, not kinds {kinds!r}')
    arr = episode_arrays(params, scenario, scenarios)
    why = unsupported(arr)
    if why:
        raise ValueError(f'the lanes do not fly these scenarios: {why}')
    g = as_gain_matrix(gains, None)
    k_i = np.zeros((len(g), 4)) if ki is None else as_gain_matrix(ki, len(g), KI_NAMES, 'ki')
    windup = windup_bounds(k_i, integral_limit, integral_gate)
    base = arr.scenario
    _, status, metrics, _, _, _ = buffers(len(g) * len(arr), base.steps, False)
    lanes_kernel(arr.initial_states, g, k_i, windup, arr.controller, arr.plant, arr.references, arr.limits, base.dt,
                 base.steps, wanted(('iae',)), status, metrics)
    return _result(metrics, status, base)
