"""Gain and phase margins of each axis loop, linearised about hover, computed with python-control.

About hover with small angles every axis is a double integrator driven by the law's commanded
acceleration (the law multiplies by the nominal inertia or mass, so the nominal plant has unit
gain): phi_dd = a_phi, theta_dd = a_theta, psi_dd = a_psi, z_dd = a_z - (A_z / m) z_d. The
rotors add a first-order lag 1 / (tau s + 1) on each axis's force (thrust ~ w^2, linearised),
the sample-and-hold of the 100 Hz loop is the plant's ZOH discretisation, and the measurement
and actuation delays are whole steps z^-d. The law measures both the angle and its rate:
u = (kp + ki dt z / (z - 1)) (r - y) - kd y_dot, so the loop broken at the plant input is
L(z) = (kp + ki dt z / (z - 1)) G_y(z) + kd G_ydot(z), times z^-d. Margins come from
``control.stability_margins`` on the exact frequency response of that discrete loop (state-space
form, well conditioned near the double pole at z = 1) up to the Nyquist frequency. The gain
margin is the smallest one at a phase crossover above the gain crossover (with an integrator
the phase also crosses -180 deg at low frequency, where lowering the gain is the risk).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from ..model import OBJECTIVE_NAMES, QuadrotorParams

#: Frequency grid points between 1e-3 rad/s and the Nyquist frequency (crossings are interpolated).
GRID = 2_000


@dataclass(frozen=True)
class AxisLoop:
    """One axis's loop: PID gains, drag pole (1/s), motor time constant (s), delay (steps), period (s)."""

    kp: float
    kd: float
    ki: float
    drag: float = 0.0
    motor_time_constant: float = 0.0
    delay_steps: int = 0
    dt: float = 0.01

    def system(self):
        """The open loop L(z) as a python-control state-space system."""
        import control as ct
        a, tau, dt = self.drag, self.motor_time_constant, self.dt
        if tau > 0.0:
            A = np.array([[0.0, 1.0, 0.0], [0.0, -a, 1.0], [0.0, 0.0, -1.0 / tau]])
            B, C = np.array([[0.0], [0.0], [1.0 / tau]]), np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        else:
            A, B, C = np.array([[0.0, 1.0], [0.0, -a]]), np.array([[0.0], [1.0]]), np.eye(2)
        plant = ct.c2d(ct.ss(A, B, C, np.zeros((2, 1))), dt, 'zoh')
        if self.ki > 0.0:  # i_k = i_{k-1} + e_k dt: the state is i_{k-1}
            law = ct.ss([[1.0]], [[self.ki * dt, 0.0]], [[1.0]], [[self.kp + self.ki * dt, self.kd]], dt)
        else:
            law = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[self.kp, self.kd]], dt)
        loop = ct.series(plant, law)
        d = self.delay_steps
        if d:
            delay = ct.ss(np.eye(d, k=-1), np.eye(d, 1), np.eye(1, d, d - 1), [[0.0]], dt)
            loop = ct.series(delay, loop)
        return loop

    def margins(self) -> dict:
        """Gain margin (dB; None if infinite), phase margin (deg; None without gain crossover), and
        the gain and phase crossover frequencies (rad/s)."""
        import control as ct
        omega = frequency_grid(self.dt)
        return response_margins(omega, ct.FRD(self.system(), omega, smooth=False))


def frequency_grid(dt: float) -> np.ndarray:
    """The GRID frequencies (rad/s) a loop of control step ``dt`` is read at: 1e-3 rad/s to just below Nyquist."""
    return np.logspace(-3.0, math.log10(0.999 * math.pi / dt), GRID)


def response_margins(omega, response) -> dict:
    """The margins of an open loop given by its frequency ``response`` (an FRD, or complex values at
    ``omega`` rad/s), as :meth:`AxisLoop.margins` says them."""
    import control as ct
    frd = response if isinstance(response, ct.FRD) else ct.FRD(np.asarray(response, dtype=complex), omega, smooth=False)
    values = np.asarray(frd.frdata)
    if not np.all(np.isfinite(values)) or np.max(np.abs(values)) > 1e150:   # squared, it would overflow python-control
        raise ValueError('its frequency response overflows')
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        gm, pm, _, wpc, wgc, _ = ct.stability_margins(frd, returnall=True)
    gm, pm, wpc, wgc = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (gm, pm, wpc, wgc))
    out = {'gain_margin_db': None, 'phase_margin_deg': None, 'crossover_rad_s': None,
           'phase_crossover_rad_s': None}
    if wgc.size:
        k = int(np.argmin(pm))
        out['phase_margin_deg'], out['crossover_rad_s'] = float(pm[k]), float(wgc[k])
    above = wpc > (wgc.max() if wgc.size else 0.0)
    if above.any():
        k = int(np.flatnonzero(above)[np.argmin(gm[above])])
        out['gain_margin_db'], out['phase_crossover_rad_s'] = float(20.0 * np.log10(gm[k])), float(wpc[k])
    return out


def grid_margins(omega, response) -> tuple:
    """(phase margin in deg, gain margin in dB) of an open loop's ``response`` at ``omega``, read off the grid
    (linear between its points): the quick reading a tuning's margin floors use of what
    :func:`response_margins` computes; None where infinite (no gain crossover; no phase crossover above the
    highest gain crossover)."""
    mag, phase = np.abs(response), np.degrees(np.unwrap(np.angle(response)))
    log = np.log(np.maximum(mag, 1e-300))
    at = np.flatnonzero(np.sign(log[:-1]) * np.sign(log[1:]) < 0)
    pm, top = None, 0.0
    if at.size:
        t = -log[at] / (log[at + 1] - log[at])
        pm = float(np.min((phase[at] + t * (phase[at + 1] - phase[at]) + 360.0) % 360.0 - 180.0))
        top = float(omega[at + 1].max())
    turns = np.floor((phase + 180.0) / 360.0)
    at = np.flatnonzero((turns[:-1] != turns[1:]) & (omega[1:] > top))
    if not at.size:
        return pm, None
    edge = np.maximum(turns[at], turns[at + 1]) * 360.0 - 180.0
    t = (edge - phase[at]) / (phase[at + 1] - phase[at])
    return pm, float(np.min(-20.0 / math.log(10.0) * (log[at] + t * (log[at + 1] - log[at]))))


def zoh_response(omega, dt, gain, tau, integrators):
    """The zero-order-hold response of ``gain / (s^integrators (tau s + 1))`` at ``z = e^(j omega dt)``: the
    discretised state space (the matrix exponential of the augmented system, as scipy's cont2discrete) solved
    at every z at once."""
    from scipy.linalg import expm
    n = integrators + (1 if tau > 0.0 else 0)
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = np.eye(n, k=1)
    if tau > 0.0:
        M[n - 1, n - 1] = -1.0 / tau
        M[n - 1, n] = gain / tau
    else:
        M[n - 1, n] = gain
    E = expm(M * dt)
    Ad, Bd = E[:n, :n], E[:n, n]
    z = np.exp(1j * np.asarray(omega) * dt)
    x = np.linalg.solve(z[:, None, None] * np.eye(n) - Ad, np.broadcast_to(Bd, (len(z), n))[..., None])
    return x[:, 0, 0]


def axis_loops(gains, ki, params: QuadrotorParams, dt: float, delay_steps: int = 0,
               motor_time_constant: float = 0.0) -> dict:
    """The four loops (phi, theta, psi, z) of PD gains (GAIN_NAMES order) and integral gains (KI_NAMES)."""
    g = np.asarray(gains, dtype=float)
    k = np.zeros(4) if ki is None else np.asarray(ki, dtype=float)
    tau = motor_time_constant if params.rotor_model else 0.0
    drag = (0.0, 0.0, 0.0, params.drag[2] / params.mass)
    return {axis: AxisLoop(float(g[2 * a]), float(g[2 * a + 1]), float(k[a]), drag[a], tau, int(delay_steps), dt)
            for a, axis in enumerate(OBJECTIVE_NAMES)}


def loop_conditions(scenario_set) -> dict:
    """The worst loop a set asks for: its longest total delay (steps) and slowest motor (s)."""
    specs = [scenario_set.spec(j) for j in range(len(scenario_set))]
    return {'delay_steps': max(s.measurement_delay + s.actuation_delay for s in specs),
            'motor_time_constant': max(s.motor_time_constant for s in specs) if scenario_set.params.rotor_model
            else 0.0}


def gain_set_margins(gains, ki, scenario_set, conditions: dict | None = None) -> dict:
    """Margins per axis of a gain set on a set's nominal drone, at the set's worst delay and motor lag."""
    conditions = conditions or loop_conditions(scenario_set)
    loops = axis_loops(gains, ki, scenario_set.params, scenario_set.base.dt, **conditions)
    return {'conditions': dict(conditions), **{axis: _margins_of(axis, loop) for axis, loop in loops.items()}}


def _margins_of(axis: str, loop: 'AxisLoop') -> dict:
    """``loop.margins()``, or ValueError in one line naming the axis and its gains where python-control cannot
    compute them (gains so large that the loop's response overflows)."""
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        try:
            return loop.margins()
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as err:
            raise ValueError(f'the {axis} loop (kp_{axis} {loop.kp:g}, kd_{axis} {loop.kd:g}, ki_{axis} {loop.ki:g}) has '
                             f'no margins python-control can compute: {" ".join(str(err).split())}') from None


def stack_margins(axis_loops, axes, loops, family: str) -> tuple:
    """The margin functions of a flight stack's loops ``loops`` on ``axes``, whose responses ``axis_loops(gains,
    params, dt, **conditions)`` gives (the family's ``margins.axis_loops``): ``loop_margins(gains,
    scenario_set, conditions=None)``, on a set's nominal vehicle at its worst delay and motor lag
    (:func:`loop_conditions`), ``{'conditions', axis: {loop: margins}}``; ``describe(margins)``, one line
    per axis and loop; and ``shortfall(gains, scenario_set, conditions, phase, gain)``, how far below margin
    floors the loops fall."""
    def loop_margins(gains, scenario_set, conditions: dict | None = None) -> dict:
        conditions = conditions or loop_conditions(scenario_set)
        omega, responses = axis_loops(gains, scenario_set.params, scenario_set.base.dt, **conditions)
        return {'conditions': dict(conditions),
                **{axis: {loop: response_margins(omega, values) for loop, values in pair.items()}
                   for axis, pair in responses.items()}}

    def shortfall(gains, scenario_set, conditions: dict, phase: float, gain: float) -> float:
        """How far the loops fall below the floors ``phase`` (deg) and ``gain`` (dB), on the grid
        (:func:`grid_margins`): the sum over loops of each shortfall over its floor (0: every loop clears)."""
        omega, responses = axis_loops(gains, scenario_set.params, scenario_set.base.dt, **conditions)
        return sum(_short(grid_margins(omega, values), phase, gain) for pair in responses.values()
                   for values in pair.values())

    def describe_loops(margins: dict) -> list:
        return describe(margins, [(f'{axis} {loop}', margins[axis][loop]) for axis in axes for loop in loops],
                        f'Stability margins of the {family} loops')

    return loop_margins, describe_loops, shortfall


def _short(margins: tuple, phase: float, gain: float) -> float:
    """The shortfall of one loop's (phase margin, gain margin) below the floors, each over its floor."""
    pm, gm = margins
    out = 0.0
    if phase > 0.0 and pm is not None and pm < phase:
        out += (phase - pm) / phase
    if gain > 0.0 and gm is not None and gm < gain:
        out += (gain - gm) / gain
    return out


def describe(margins: dict, loops=None, what: str = 'Stability margins') -> list:
    """One line per loop, e.g. ``phi: gain margin 14.7 dB at 48.2 rad/s, phase margin 43.8 deg at 5.58 rad/s``;
    ``loops`` are (label, the loop's margins) (default: Luukkonen's axes), under a line of ``what`` and the
    conditions."""
    def figure(value, unit, at):
        return 'infinite' if value is None else f'{value:.3g} {unit} at {at:.3g} rad/s'
    c = margins['conditions']
    steps = c['delay_steps']
    lines = [f'{what}, linearised about hover (delay {steps} step{"" if steps == 1 else "s"}, '
             f'motor time constant {c["motor_time_constant"]:g} s):']
    for label, m in (loops if loops is not None else [(axis, margins[axis]) for axis in OBJECTIVE_NAMES]):
        lines.append(f'  {label}: gain margin {figure(m["gain_margin_db"], "dB", m["phase_crossover_rad_s"] or 0.0)}, '
                     f'phase margin {figure(m["phase_margin_deg"], "deg", m["crossover_rad_s"] or 0.0)}')
    return lines
