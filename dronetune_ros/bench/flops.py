"""Floating-point operations per control step of the paper's episode, counted by running the kernel's own source.

In a child interpreter with ``NUMBA_DISABLE_JIT=1`` the kernels are plain Python; every array the fused rollout
gets holds :class:`Counted` numbers, which count each add, subtract, multiply and divide they take part in, and
the kernels' ``math`` counts its elementary functions (sin, cos, sqrt, ...). So the figure is what the compiled
code is asked to compute on this episode's path (its branches as the episode takes them), not an estimate
written beside it. ``dronetune bench sim`` turns it into a share of the core's peak (:func:`peak_flops`).
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from collections import Counter

#: Floating-point operations counted for one elementary function (sin, cos, sqrt, ...) in the flop-equivalent
#: total: a vectorised sin or cos is a polynomial of about this many multiply-adds after range reduction.
ELEMENTARY_FLOPS = 20
_ARITHMETIC = ('add', 'sub', 'mul', 'div')
COUNTS = Counter()


class Counted(float):
    """A float that counts the arithmetic it takes part in (into :data:`COUNTS`)."""

    def _op(name, f):
        def op(a, b):
            COUNTS[name] += 1
            return Counted(f(float(a), float(b)))
        return op

    __add__ = _op('add', lambda a, b: a + b)
    __radd__ = _op('add', lambda a, b: b + a)
    __sub__ = _op('sub', lambda a, b: a - b)
    __rsub__ = _op('sub', lambda a, b: b - a)
    __mul__ = _op('mul', lambda a, b: a * b)
    __rmul__ = _op('mul', lambda a, b: b * a)
    __truediv__ = _op('div', lambda a, b: a / b)
    __rtruediv__ = _op('div', lambda a, b: b / a)
    __pow__ = _op('mul', lambda a, b: a ** b)
    del _op

    def __neg__(self):  # a sign flip, no arithmetic
        return Counted(-float(self))

    def __abs__(self):
        return Counted(abs(float(self)))


class _CountingMath:
    """``math`` for the kernels: its elementary functions count their calls and return :class:`Counted`."""

    def __getattr__(self, name):
        f = getattr(math, name)
        if name in ('sin', 'cos', 'tan', 'asin', 'acos', 'atan', 'atan2', 'sqrt', 'exp', 'log', 'tanh', 'hypot'):
            def counted(*args):
                COUNTS[name] += 1
                return Counted(f(*(float(a) for a in args)))
            return counted
        return f


def _count(steps: int) -> dict:
    """In this (JIT-less) interpreter: the counts of one paper episode cut to ``steps`` control steps, per step."""
    import numpy as np

    from ..model import CONVENTIONAL_GAINS, Scenario, kernel, objectives, rollout
    kernel.math = objectives.math = _CountingMath()

    def counting(fused):
        def counted(*args):
            objects = [np.vectorize(Counted, otypes=[object])(a) if isinstance(a, np.ndarray) and a.dtype == float
                       and a.size else (Counted(a) if isinstance(a, float) else a) for a in args]
            COUNTS.clear()
            fused(*objects)
            for a, o in zip(args, objects):
                if a is not o and isinstance(a, np.ndarray):
                    a[...] = o.astype(float)
        return counted
    kernel.rollout_kernel = counting(kernel.rollout_kernel)
    kernel.plain_rollout_kernel = counting(kernel.plain_rollout_kernel)
    scenario = dataclasses.replace(Scenario(), duration=steps * Scenario().dt)
    result = rollout(np.asarray([CONVENTIONAL_GAINS]), scenario=scenario)
    if result.diverged[0]:
        raise RuntimeError('the counted episode diverged: its steps would not be the paper episode\'s')
    return {name: n / steps for name, n in COUNTS.items()}


def per_step(steps: int = 50) -> dict:
    """Operations per control step of the paper's episode with its conventional gains: each kind counted, the
    arithmetic, the elementary functions and the flop-equivalent total (:data:`ELEMENTARY_FLOPS` each)."""
    env = {**os.environ, 'NUMBA_DISABLE_JIT': '1'}
    proc = subprocess.run([sys.executable, '-m', __name__, str(steps)], capture_output=True, text=True, env=env,
                          check=True, timeout=600)
    counts = json.loads(proc.stdout)
    arithmetic = sum(counts.get(k, 0.0) for k in _ARITHMETIC)
    elementary = sum(v for k, v in counts.items() if k not in _ARITHMETIC)
    return {'counts': counts, 'arithmetic': arithmetic, 'elementary': elementary,
            'flop_equivalent': arithmetic + ELEMENTARY_FLOPS * elementary, 'elementary_flops': ELEMENTARY_FLOPS}


def peak_flops() -> dict:
    """One core's peak double-precision flop rate from /proc/cpuinfo: the clock it reports times 16 flops per cycle
    with AVX2 and FMA (two 256-bit FMA pipes: AMD Zen 2 on, Intel Haswell on), 32 with AVX-512, 4 otherwise."""
    mhz, flags = 0.0, set()
    try:
        with open('/proc/cpuinfo') as f:
            for line in f:
                key, _, value = line.partition(':')
                if key.strip() == 'cpu MHz' and not mhz:
                    mhz = float(value)
                elif key.strip() == 'flags' and not flags:
                    flags = set(value.split())
    except OSError:
        return {'flops_per_s': math.nan, 'ghz': math.nan, 'flops_per_cycle': 0}
    per_cycle = 32 if 'avx512f' in flags else 16 if {'avx2', 'fma'} <= flags else 4
    return {'flops_per_s': mhz * 1e6 * per_cycle, 'ghz': mhz / 1e3, 'flops_per_cycle': per_cycle}


if __name__ == '__main__':
    print(json.dumps(_count(int(sys.argv[1]))))
