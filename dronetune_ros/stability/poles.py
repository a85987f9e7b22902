"""The closed loop linearised about hover: per-axis poles, damping and the linear initial response.

The Jacobian is taken of the model's own sampled loop (the controller's command held for one ``dt``,
the plant advanced by the simulator's RK4), by central differences through the public
:class:`BatchController` / :class:`BatchSimulator`, so it follows whatever control law and plant the
model implements. About hover each controlled axis (phi, theta, psi, z) is a 2-state block
(angle or height, and its rate) that no other state feeds: its discrete eigenvalues z give the
continuous-time poles s = ln(z) / dt. For Luukkonen's law (torque = I (Kp e - Kd rate), thrust
compensating gravity and tilt) the blocks are s^2 + Kd s + Kp for the angles and
s^2 + (Kd + A_z / m) s + Kp for z.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, logm

from ..model import BatchController, BatchSimulator, QuadrotorParams, Scenario, STATE_NAMES

#: Controlled axes and the (state, rate) indices of their blocks.
AXES = {'phi': ('phi', 'dphi'), 'theta': ('theta', 'dtheta'), 'psi': ('psi', 'dpsi'), 'z': ('z', 'vz')}
#: Relative central-difference step.
STEP = 1e-6


@dataclass(frozen=True)
class AxisPoles:
    """Continuous-time poles of one axis (slow first), with the dominant pole's damping and frequency."""

    poles: np.ndarray      # [2] complex, ordered by |Re| (the slow, dominant one first)
    damping: float         # zeta of the dominant pole: -Re(s) / |s| (1 for a real pole)
    natural_frequency: float  # |s| of the dominant pole, 1/s
    A: np.ndarray          # [2, 2] continuous-time block, d/dt (x, x_dot) = A (x, x_dot)

    @property
    def time_constant(self) -> float:
        """1 / |Re| of the dominant pole (s): the error shrinks by e no faster than this."""
        return 1.0 / abs(self.poles[0].real)


def hover_state(scenario: Scenario) -> np.ndarray:
    """The equilibrium: on the reference (attitude and height), at rest, at the origin in x and y."""
    s = np.zeros(12)
    phi_d, theta_d, psi_d, z_d = scenario.reference
    s[[STATE_NAMES.index(n) for n in ('phi', 'theta', 'psi', 'z')]] = phi_d, theta_d, psi_d, z_d
    return s


def step_jacobian(gains, params: QuadrotorParams | None = None, scenario: Scenario | None = None) -> np.ndarray:
    """Jacobian [12, 12] of one closed-loop control step of the model about hover."""
    params, scenario = params or QuadrotorParams(), scenario or Scenario()
    x0 = hover_state(scenario)
    h = STEP * np.maximum(1.0, np.abs(x0))
    X = np.vstack([x0 + np.diag(h), x0 - np.diag(h)])     # [24, 12]: +h then -h per state
    sim = BatchSimulator(params, scenario, len(X))
    controller = BatchController(params, scenario, np.repeat(np.asarray(gains, dtype=float)[None, :], len(X), 0))
    sim.reset()
    sim.states[:] = X
    after = sim.step(controller.compute(sim.states)).copy()
    return ((after[:12] - after[12:]) / (2.0 * h)).T


def axis_poles(gains, params: QuadrotorParams | None = None, scenario: Scenario | None = None) -> dict:
    """{axis: AxisPoles} of the linearised closed loop, for gains [8] in GAIN_NAMES order."""
    scenario = scenario or Scenario()
    Phi = step_jacobian(gains, params, scenario)
    out = {}
    for axis, names in AXES.items():
        idx = [STATE_NAMES.index(n) for n in names]
        A = np.real(logm(Phi[np.ix_(idx, idx)])) / scenario.dt
        poles = np.linalg.eigvals(A).astype(complex)
        poles = poles[np.argsort(np.abs(poles.real))]
        slow = poles[0]
        out[axis] = AxisPoles(poles, float(-slow.real / abs(slow)), float(abs(slow)), A)
    return out


def coupling(gains, params: QuadrotorParams | None = None, scenario: Scenario | None = None) -> float:
    """Largest entry by which another state feeds an axis block (0 when the axes decouple about hover)."""
    Phi = step_jacobian(gains, params, scenario)
    worst = 0.0
    for names in AXES.values():
        idx = [STATE_NAMES.index(n) for n in names]
        others = [j for j in range(12) if j not in idx]
        worst = max(worst, float(np.abs(Phi[np.ix_(idx, others)]).max()))
    return worst


def initial_response(axis: AxisPoles, x0: float, time: np.ndarray) -> np.ndarray:
    """The linear axis released from x0 at rest: x(t) over ``time`` (the step the paper's figures show)."""
    return np.array([(expm(axis.A * t) @ np.array([x0, 0.0]))[0] for t in time])
