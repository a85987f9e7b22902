"""The margins of the px4 loops: exact on a loop solved by hand, and a gain margin that says where the
x500's roll rate loop starts to oscillate in the simulation."""
import math
from dataclasses import replace

import numpy as np
import pytest

from dronetune_ros.controllers.px4 import margins, parameters as px4p
from dronetune_ros.controllers.px4.rollout import rollout
from dronetune_ros.model import QuadrotorParams, Scenario
from dronetune_ros.model.params import with_vehicle
from dronetune_ros.scenarios import ScenarioSet
from dronetune_ros.stability.margins import response_margins

X500 = replace(with_vehicle(QuadrotorParams(), 'x500'), rotor_model=True, torque_input='body')
DT = 0.004


def test_a_pure_p_rate_loop_with_a_delay_has_the_margins_solved_by_hand():
    # no filters, no D, I or motor lag: L(z) = P g dt / (z - 1) z^-d, |L| = P g dt / (2 sin(w dt / 2)), its phase
    # -pi/2 - w dt / 2 - d w dt: PM = pi/2 - theta/2 - d theta at sin(theta/2) = P g dt / 2; the phase is -pi at
    # theta = (pi/2) / (d + 1/2), where the gain margin is 2 sin(theta/2) / (P g dt)
    p, d = 0.1, 2
    gains = px4p.vector({'MC_ROLLRATE_P': p, 'MC_ROLLRATE_I': 0.0, 'MC_ROLLRATE_D': 0.0, 'IMU_GYRO_CUTOFF': 0.0,
                         'IMU_DGYRO_CUTOFF': 0.0})
    g = margins.torque_gains(X500)[0]
    omega, loops = margins.axis_loops(gains, X500, DT, delay_steps=d)
    got = response_margins(omega, loops['roll']['rate'])
    k = float(gains[px4p.NAMES.index('MC_ROLLRATE_P')]) * g * DT
    theta = 2.0 * math.asin(k / 2.0)
    assert got['phase_margin_deg'] == pytest.approx(math.degrees(math.pi / 2 - theta / 2 - d * theta), abs=1e-3)
    assert got['crossover_rad_s'] == pytest.approx(theta / DT, rel=1e-4)
    theta_pc = (math.pi / 2) / (d + 0.5)
    assert got['gain_margin_db'] == pytest.approx(20 * math.log10(2 * math.sin(theta_pc / 2) / k), abs=1e-3)
    assert got['phase_crossover_rad_s'] == pytest.approx(theta_pc / DT, rel=1e-4)


def test_the_torque_gain_is_the_x500s_rotors_over_its_inertia():
    # X frame, arm 0.174 m each way: a unit of normalised roll torque moves each rotor's actuator by 1/sqrt(2) (PX4's
    # mix), its speed by that x 1000 rad/s, its thrust by 2 k w_h times that, four of them at 0.174 m
    k, m, g = X500.thrust_coefficient, X500.mass, X500.gravity
    hover = math.sqrt(m * g / (4 * k))
    mix = px4p.normalised_allocation(X500)[0]
    assert np.allclose(np.abs(mix[:, 0]), 1 / math.sqrt(2))
    expected = 4 * 0.174 * 2 * k * hover * (1 / math.sqrt(2)) * 1000.0 / X500.inertia[0]
    assert margins.torque_gains(X500)[0] == pytest.approx(expected, rel=1e-12)


def _roll_rate_amplitudes(s, k) -> tuple:
    """The largest |roll rate| (rad/s) over the first and the last second of the episode at MC_ROLLRATE_K = k."""
    out = rollout(px4p.vector({'MC_ROLLRATE_K': k}), scenarios=s.arrays(), traces=True)
    p = np.abs(out.traces.states[0][:, 9])
    n = int(round(1.0 / DT))
    return float(p[:n].max()), float(p[-n:].max())


@pytest.mark.parametrize('delay', [1, 3])
def test_the_rate_loops_gain_margin_is_where_the_x500_starts_to_oscillate(delay):
    # the x500 tilted 0.1 rad in roll at hover, no noise, its rotors' lag and a delay: below the gain the margin
    # names the roll oscillation dies out, above it lasts (measured: gone at 0.95x, sustained from 1.05x)
    base = Scenario(dt=DT, duration=4.0, initial_attitude=(0.1, 0.0, 0.0), initial_position=(0.0, 0.0, 0.0),
                    controller='px4')
    s = ScenarioSet({'n_scenarios': 1, 'seed': 1, 'measurement_delay': delay, 'motor_time_constant': 0.02}, X500, base)
    gm = margins.loop_margins(px4p.defaults(X500), s)['roll']['rate']['gain_margin_db']
    edge = 10 ** (gm / 20)          # the MC_ROLLRATE_K at which the loop has no margin left
    first, last = _roll_rate_amplitudes(s, 0.9 * edge)
    assert last < 0.01 * first, (gm, first, last)
    first, last = _roll_rate_amplitudes(s, 1.1 * edge)
    assert last > 0.5 * first, (gm, first, last)
