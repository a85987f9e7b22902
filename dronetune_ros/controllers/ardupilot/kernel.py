"""The episodes of the ``ardupilot`` family: the model's plant, delays, noise and objectives (``model/kernel``)
around ArduCopter's controllers (``law``), fused for the in-process path, and the cascade's step of a batch for the
stepwise path (any plant's lockstep)."""
import math

import numpy as np
from numba import njit, prange

from ...model import objectives
from ...model.reference import OBSERVATION
from ...model.jit import OPTS as _OPTS
from ...model.kernel import _ref, _row8, _row12, _seen, _setpoints, ended, fly, hover_speeds, measure, rings
from . import law as ardupilot


@njit(**_OPTS)
def _rollout_drone(i, per, x0, law, mem, Pc, plant, ref, wind, noise, delays, lim, obj, want, dt, steps, substeps,
                   acc, status, trace_s, trace_u, trace_w):
    c, j = i // per, i % per
    s = _row12(x0, j)
    P, R, W, N = plant[j], ref[j], wind[j], noise[j]
    dm, da = delays[j, 0], delays[j, 1]
    a = acc[i]
    prev, iae = objectives.start(s, _ref(R, 0), obj, a), (0.0, 0.0, 0.0, 0.0)
    w = hover_speeds(Pc, P)
    history, queue, traced = rings(i, j, x0, dm, da, trace_s)
    start = _row12(x0, j)
    alive, k = True, 0
    while alive and k < steps:
        seen = _seen(s, history, 0, k, dm, start)
        u = ardupilot.control(measure(seen, _row8(N, k)), _ref(R, k), law, c, mem, i, Pc, dt)
        s, w, alive, prev, iae = fly(i, k, u, s, w, Pc, P, R, W, lim, obj, want, dt, substeps, queue, history, da, dm,
                                     a, prev, iae, traced, trace_s, trace_u, trace_w)
        k += 1
    ended(a, prev, iae, alive, k, status[i])


@njit(parallel=True, **_OPTS)
def rollout_kernel(per, x0, law, mem, Pc, plant, ref, wind, noise, delays, lim, obj, want, dt, steps, substeps, acc,
                   status, metrics, trace_s, trace_u, trace_w):
    """Fused closed-loop episodes of ArduCopter's controllers, in parallel over drones; drone i flies candidate
    i // per's law in scenario i % per, its controller state in ``mem[i]`` (zeros at the start)."""
    for i in prange(acc.shape[0]):
        _rollout_drone(np.int64(i), per, x0, law, mem, Pc, plant, ref, wind, noise, delays, lim, obj, want, dt, steps,
                       substeps, acc, status, trace_s, trace_u, trace_w)
        objectives.finish(acc[i], status[i], lim, dt, steps, want, metrics[i])


@njit(**_OPTS)
def batch_control(observed, per, law, mem, Pc, dt, commands):
    """One fast-loop step for a batch: commands[N, 4] (thrust, body torques) from observations[N, OBSERVATION]
    (measured state, setpoints); drone i flies law[i // per] with its state in mem[i]. A drone whose
    observation is not finite keeps its command and its state."""
    for i in range(observed.shape[0]):
        total = 0.0
        for q in range(OBSERVATION):
            total += observed[i, q]
        if not math.isfinite(total):
            continue
        u = ardupilot.control(_row12(observed, i), _setpoints(observed, i), law, i // per, mem, i, Pc, dt)
        for q in range(4):
            commands[i, q] = u[q]
