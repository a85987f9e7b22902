"""The fast path: the drones of a batch stepped in SIMD lanes.

A block of :data:`LANES` candidates in one scenario keeps its state in structure-of-arrays form (entry q of
lane l at ``q * LANES + l``) and takes each control step in loops over the lanes free of branches that split
them, which LLVM vectorises (4 doubles an instruction with AVX2). libm's sine and cosine are not vectorised,
so the lanes bring their own (:func:`sincos`: Cephes's ``sin.c`` polynomials, within 2^-53 of libm's): the
objectives agree with the reference path (``kernel.py``) to a few 1e-15 relative as a rule, not bit for bit (a
trajectory that passes an integrator gate or a limit within that last bit can differ by more);
``test/test_lanes.py`` states the tolerance and what it was measured on. The law, the equations of motion, the
mixer, the rotors, the divergence test and the objectives' end are the reference path's own functions
(``kernel.law``, ``kernel.motion``, ``kernel.mix``, ``objectives.has_diverged``, ``objectives.finish``, ...).

What the lanes fly (:func:`unsupported` names what they do not): the Luukkonen law with its integrator and
windup, one RK4 step a control step, and every scenario feature (uncertain vehicles, references that move,
wind, sensor noise and bias, measurement and actuation delays, the rotor model with its limits, torque
priority, the geometric mixer and motor lag); the IAE and the rotor-limit share. Not missions.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from numba.np.unsafe.ndarray import to_fixed_tuple

from . import kernel, objectives
from .jit import INLINE as _INLINE, OPTS as _OPTS
from .params import KI_NAMES
from .reference import MISSION, PHI, PSI, THETA, Z

#: The packed vehicle's length (kernel.PARAMS), a constant for to_fixed_tuple.
_NP = kernel.NP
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
def _derivatives(s, u, P, wind):
    """``kernel.derivatives`` with :func:`sincos`."""
    sp, cp = sincos(s[6])
    st, ct = sincos(s[7])
    ss, cs = sincos(s[8])
    return kernel.motion(s, u, P, wind, sp, cp, st, ct, ss, cs)


@njit(**_INLINE)
def _lane(a, q, l):
    return a[q * LANES + l]


@njit(**_INLINE)
def _lanes12(a, at, l):
    """The 12 entries from row ``at`` of the SoA array ``a`` for lane l, as a tuple."""
    b = at * LANES + l
    return (a[b], a[b + LANES], a[b + 2 * LANES], a[b + 3 * LANES], a[b + 4 * LANES], a[b + 5 * LANES],
            a[b + 6 * LANES], a[b + 7 * LANES], a[b + 8 * LANES], a[b + 9 * LANES], a[b + 10 * LANES],
            a[b + 11 * LANES])


@njit(**_INLINE)
def _lanes4(a, at, l):
    b = at * LANES + l
    return (a[b], a[b + LANES], a[b + 2 * LANES], a[b + 3 * LANES])


@njit(**_INLINE)
def _law_of(LAW, l):
    """Lane l's gains, integral gains and windup bounds from ``LAW`` (rows 0-7, 8-11, 12-19)."""
    return ((_lane(LAW, 0, l), _lane(LAW, 1, l), _lane(LAW, 2, l), _lane(LAW, 3, l), _lane(LAW, 4, l),
             _lane(LAW, 5, l), _lane(LAW, 6, l), _lane(LAW, 7, l)), _lanes4(LAW, 8, l),
            (_lane(LAW, 12, l), _lane(LAW, 13, l), _lane(LAW, 14, l), _lane(LAW, 15, l), _lane(LAW, 16, l),
             _lane(LAW, 17, l), _lane(LAW, 18, l), _lane(LAW, 19, l)))


@njit(**_INLINE)
def _score(n, ref_next, lim, l, k, S, E, SUM, alive, kd):
    """Lane l after step k in the new state ``n``: the divergence test, the IAE sums (a diverged lane keeps its
    own), the state (a diverged lane's set to zero); whether the lane is alive."""
    was = alive[l] != 0.0
    div = objectives.has_diverged(n, ref_next, lim)
    live = was & (not div)
    # objectives._signed_errors off a mission
    e = (abs(n[6] - ref_next[PHI]), abs(n[7] - ref_next[THETA]), abs(n[8] - ref_next[PSI]), abs(n[2] - ref_next[Z]))
    for ax in range(4):
        SUM[ax * LANES + l] = SUM[ax * LANES + l] + (E[ax * LANES + l] + e[ax]) if live else SUM[ax * LANES + l]
        E[ax * LANES + l] = e[ax]
    kd[l] = k + 1.0 if was & div else kd[l]
    alive[l] = 1.0 if live else 0.0
    for q in range(12):
        S[q * LANES + l] = n[q] if live else 0.0
    return live


@njit(**_INLINE)
def _rk4(s, u0, u_half, u1, P, wind, h, sp, cp, st, ct, ss, cs):
    """``kernel.rk4`` with :func:`sincos`, given the first stage's sines and cosines."""
    k1 = kernel.motion(s, u0, P, wind, sp, cp, st, ct, ss, cs)
    k2 = _derivatives(kernel._axpy(s, 0.5 * h, k1), u_half, P, wind)
    k3 = _derivatives(kernel._axpy(s, 0.5 * h, k2), u_half, P, wind)
    k4 = _derivatives(kernel._axpy(s, h, k3), u1, P, wind)
    # k1 + 2 k2 + 2 k3 + k4 in kernel.rk4's order
    return kernel._axpy(s, h / 6.0, kernel._axpy(kernel._axpy(kernel._axpy(k1, 2.0, k2), 2.0, k3), 1.0, k4))


# A control step is two loops over the lanes, each a function of its own: LLVM vectorised neither the loops
# inlined into the block's loop over steps (numba's inline='always'), nor one loop that reads a delay ring's slot
# and writes another of the same ring, nor one that writes a ring's slot chosen at run time beside its other
# arrays (measured, docs/architecture.md). So the first loop reads the measurement ring and writes the commands,
# the second reads the actuation ring and writes the state, and each ring takes its slot in a copy of its own.
@njit(**_OPTS)
def _command(H, U, LAW, IN, Pc, R, N, x0, dt, k, dm, nl):
    """Control step k's commands of every lane: the sensors (the delay ring ``H``, the noise), the law (``LAW``:
    the 8 gains, the 4 integral gains, the 8 windup bounds; one array, as every array is an alias check more),
    into ``U``."""
    ref, noise = kernel._ref(R, k), kernel._row8(N, k)
    seen_at, early = (k - dm) % (dm + 1), k < dm
    for l in range(nl):
        seen = _lanes12(H, 12 * seen_at, l)
        if early:
            seen = x0
        m = kernel.measure(seen, noise)
        gains, ki, windup = _law_of(LAW, l)
        _, cphi = sincos(m[6])
        _, ctheta = sincos(m[7])
        u, integ = kernel.law(m, gains, ki, windup, _lanes4(IN, 0, l), ref, Pc, dt, cphi, ctheta, True)
        for q in range(4):
            U[q * LANES + l] = u[q]
            IN[q * LANES + l] = integ[q]


@njit(**_INLINE)
def _fly(S, Q, WR, E, SUM, SAT, alive, kd, Pc, P, R, W, lim, dt, k, da, nl, rotors, lag):
    """Control step k's flight of every lane: the command that reaches the rotors (the ring ``Q``), the rotors
    (with ``rotors``: mixer and limits; with ``lag``: the motors' lag, speeds ``WR``), one RK4 step in the wind
    (``kernel.plant_step`` with one substep), the divergence test, the IAE sums and the rotor-limit count; the
    new state into ``S``. No branch splits the lanes; a lane that has diverged keeps its sums and flies on from
    the zero state. ``rotors`` is a constant of the two callers below, so that LLVM drops the rotors where a
    scenario has none (computed in every lane and dropped, with the lag, they made the paper's step twice as
    dear); the lag is computed and dropped where the motors have none."""
    ref_next, wind = kernel._ref(R, k + 1), kernel._row3(W, k)
    sent_at, hover = (k - da) % (da + 1), k < da
    thrust = Pc[kernel.MASS] * Pc[kernel.GRAVITY]
    zero = (0.0, 0.0, 0.0, 0.0)
    for l in range(nl):
        s = _lanes12(S, 0, l)
        act = _lanes4(Q, 4 * sent_at, l)
        if hover:
            act = (thrust, 0.0, 0.0, 0.0)
        w = _lanes4(WR, 0, l)
        applied, target, clipped = act, zero, False
        if rotors:
            w2, clipped = kernel.mix(act, P)
            target = kernel._roots(w2)
            if not lag:
                applied = kernel.true_forces(w2, P)
        start, half, end = applied, applied, applied
        if lag:
            w_half = kernel._toward(target, w, P[kernel.MOTOR_DECAY_HALF])
            w_end = kernel._toward(target, w, P[kernel.MOTOR_DECAY])
            start, half, end = (kernel.true_forces(kernel._squares(w), P), kernel.true_forces(kernel._squares(w_half), P),
                                kernel.true_forces(kernel._squares(w_end), P))
            target = w_end
        sp, cp = sincos(s[6])
        st, ct = sincos(s[7])
        ss, cs = sincos(s[8])
        n = _rk4(s, start, half, end, P, wind, dt, sp, cp, st, ct, ss, cs)
        live = _score(n, ref_next, lim, l, k, S, E, SUM, alive, kd)
        for ax in range(4):
            WR[ax * LANES + l] = target[ax]
        SAT[l] = SAT[l] + 1.0 if live & clipped else SAT[l]


@njit(**_OPTS)
def _fly_ideal(S, Q, WR, E, SUM, SAT, alive, kd, Pc, P, R, W, lim, dt, k, da, nl):
    _fly(S, Q, WR, E, SUM, SAT, alive, kd, Pc, P, R, W, lim, dt, k, da, nl, False, False)


@njit(**_OPTS)
def _fly_rotors(S, Q, WR, E, SUM, SAT, alive, kd, Pc, P, R, W, lim, dt, k, da, nl):
    _fly(S, Q, WR, E, SUM, SAT, alive, kd, Pc, P, R, W, lim, dt, k, da, nl, True, P[kernel.MOTOR_LAG] != 0.0)


@njit(**_OPTS)
def _plain(S, LAW, IN, E, SUM, alive, kd, Pc, P, R, W, lim, dt, k, nl):
    """Control step k of every lane without sensors' noise or delays, an actuation delay or the rotor model: the
    two loops above in one, the law reading the true state and sharing its sines and cosines with RK4's first
    stage (the same numbers as the two loops give: 1.5x as fast on the paper's episode, measured)."""
    ref, ref_next, wind = kernel._ref(R, k), kernel._ref(R, k + 1), kernel._row3(W, k)
    for l in range(nl):
        s = _lanes12(S, 0, l)
        gains, ki, windup = _law_of(LAW, l)
        sp, cp = sincos(s[6])
        st, ct = sincos(s[7])
        ss, cs = sincos(s[8])
        u, integ = kernel.law(s, gains, ki, windup, _lanes4(IN, 0, l), ref, Pc, dt, cp, ct, True)
        n = _rk4(s, u, u, u, P, wind, dt, sp, cp, st, ct, ss, cs)
        _score(n, ref_next, lim, l, k, S, E, SUM, alive, kd)
        for ax in range(4):
            IN[ax * LANES + l] = integ[ax]


@njit(**_OPTS)
def _block(j, c0, C, x0, gains, ki, windup, Pc, P, R, W, N, dm, da, lim, obj, dt, steps, want, status, metrics):
    """Candidates c0 .. c0 + nl - 1 (nl at most LANES, fewer in the last block) in scenario j, to the end of their
    episodes; drone c * per + j gets its status and metrics. The loops over the lanes run over the nl that fly."""
    per, nl = x0.shape[0], min(LANES, C - c0)
    S, H, Q = np.empty(12 * LANES), np.empty(12 * (dm + 1) * LANES), np.empty(4 * (da + 1) * LANES)
    LAW, IN, WR, U = np.empty(20 * LANES), np.zeros(4 * LANES), np.empty(4 * LANES), np.empty(4 * LANES)
    E, SUM, SAT, alive, kd = np.empty(4 * LANES), np.zeros(4 * LANES), np.zeros(LANES), np.zeros(LANES), \
        np.zeros(LANES)
    alive[:nl] = 1.0
    a = np.zeros((objectives.ACC_ROWS, 4))
    start = kernel._row12(x0, j)
    first = objectives.start(start, kernel._ref(R, 0), obj, a)
    speeds = kernel.hover_speeds(Pc, P)
    for l in range(nl):
        c = c0 + l
        for q in range(12):
            S[q * LANES + l] = start[q]
            H[q * LANES + l] = start[q]
        for q in range(8):
            LAW[q * LANES + l] = gains[c, q]
            LAW[(12 + q) * LANES + l] = windup[c, q]
        for q in range(4):
            LAW[(8 + q) * LANES + l] = ki[c, q]
            E[q * LANES + l] = first[q]
            WR[q * LANES + l] = speeds[q]
    # The vehicle as tuples: a branch of the step that reads an array could not become a select.
    Pc_t, P_t = to_fixed_tuple(Pc, _NP), to_fixed_tuple(P, _NP)
    plain = dm == 0 and da == 0 and P[kernel.ROTOR_ON] == 0.0 and not np.any(N != 0.0)
    for k in range(steps):
        if plain:
            _plain(S, LAW, IN, E, SUM, alive, kd, Pc_t, P_t, R, W, lim, dt, k, nl)
        else:
            _command(H, U, LAW, IN, Pc_t, R, N, start, dt, k, dm, nl)
            queued = 4 * LANES * (k % (da + 1))   # the commands into the actuation ring, in a loop of its own
            for q in range(4 * LANES):
                Q[queued + q] = U[q]
            if P[kernel.ROTOR_ON] == 0.0:
                _fly_ideal(S, Q, WR, E, SUM, SAT, alive, kd, Pc_t, P_t, R, W, lim, dt, k, da, nl)
            else:
                _fly_rotors(S, Q, WR, E, SUM, SAT, alive, kd, Pc_t, P_t, R, W, lim, dt, k, da, nl)
            kept = 12 * LANES * ((k + 1) % (dm + 1))   # the new state into the measurement ring, likewise
            for q in range(12 * LANES):
                H[kept + q] = S[q]
        if alive.max() == 0.0:
            break
    for l in range(nl):
        i = (c0 + l) * per + j
        status[i, 0] = alive[l]
        status[i, 1] = 0.0 if alive[l] != 0.0 else kd[l]
        for ax in range(4):
            a[0, ax] = SUM[ax * LANES + l]
        a[objectives._SATURATED, 0] = SAT[l]
        objectives.finish(a, status[i], lim, dt, steps, want, metrics[i])


@njit(parallel=True, **_OPTS)
def lanes_kernel(x0, gains, ki, windup, Pc, plant, ref, wind, noise, delays, lim, obj, dt, steps, want, status,
                 metrics):
    """Every candidate in every scenario (drone c * per + j), in blocks of LANES candidates, in parallel."""
    per, C = x0.shape[0], gains.shape[0]
    blocks = (C + LANES - 1) // LANES
    for b in prange(per * blocks):
        j, c0 = b % per, (b // per) * LANES
        _block(np.int64(j), np.int64(c0), C, x0, gains, ki, windup, Pc, plant[j], ref[j], wind[j], noise[j],
               delays[j, 0], delays[j, 1], lim, obj, dt, steps, want, status, metrics)


def unsupported(arr) -> str:
    """Why the lanes cannot fly the scenarios ``arr`` (a ``ScenarioArrays``), or '' when they can."""
    base = arr.scenario
    reasons = [(base.controller != 'luukkonen', f'controller {base.controller!r}: the lanes fly the Luukkonen law'),
               (base.substeps != 1, f'substeps {base.substeps}: the lanes take one RK4 step a control step'),
               (np.any(arr.references[:, :, MISSION] != 0.0), 'a mission')]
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
    lanes_kernel(arr.initial_states, g, k_i, windup, arr.controller, arr.plant, arr.references, arr.wind, arr.noise,
                 arr.delays, arr.limits, arr.objective, base.dt, base.steps, wanted(('iae',)), status, metrics)
    return _result(metrics, status, base)
