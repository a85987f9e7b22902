"""Stability margins against loops worked out by hand."""
import math

import numpy as np
import pytest

from dronetune_ros.model import CONVENTIONAL_GAINS, QuadrotorParams
from dronetune_ros.scenarios import ScenarioSet
from dronetune_ros.stability import AxisLoop, axis_loops, describe, gain_set_margins


def pd_on_double_integrator(kp, kd, a=0.0):
    """L(s) = (kd s + kp) / (s (s + a)): |L(j w)| = 1 at w^2 = (kd^2 - a^2 + sqrt((kd^2 - a^2)^2 + 4 kp^2)) / 2,
    phase margin 90 + atan(kd w / kp) - atan(w / a) degrees (180 + atan(kd w / kp) for a = 0)."""
    b = kd * kd - a * a
    w = math.sqrt((b + math.sqrt(b * b + 4 * kp * kp)) / 2)
    lag = math.degrees(math.atan(w / a)) if a else 90.0
    return w, 90.0 + math.degrees(math.atan(kd * w / kp)) - lag


@pytest.mark.parametrize('kp, kd, a', [(6.0, 1.75, 0.0), (18.0, 4.6, 0.0), (1.5, 2.5, 0.534)])
def test_a_fast_sampled_second_order_loop_has_the_continuous_margins(kp, kd, a):
    w, pm = pd_on_double_integrator(kp, kd, a)
    m = AxisLoop(kp, kd, 0.0, drag=a, dt=1e-4).margins()
    assert m['crossover_rad_s'] == pytest.approx(w, rel=1e-4)
    assert m['phase_margin_deg'] == pytest.approx(pm - math.degrees(w * 1e-4 / 2), abs=0.01)
    assert m['gain_margin_db'] is None  # a second-order loop never reaches -180 degrees


def test_sampling_costs_half_a_step_and_each_delay_step_costs_a_whole_one():
    kp, kd, dt = 6.0, 1.75, 0.01
    w, pm = pd_on_double_integrator(kp, kd)
    zoh = AxisLoop(kp, kd, 0.0, dt=dt).margins()
    assert zoh['phase_margin_deg'] == pytest.approx(pm - math.degrees(w * dt / 2), abs=0.05)
    for d in (1, 2, 3):
        late = AxisLoop(kp, kd, 0.0, delay_steps=d, dt=dt).margins()
        assert late['crossover_rad_s'] == pytest.approx(zoh['crossover_rad_s'], rel=1e-9)
        assert late['phase_margin_deg'] == pytest.approx(zoh['phase_margin_deg'] - math.degrees(d * dt * w), rel=1e-6)
        # the phase reaches -180 deg at last; there |L| is the inverse gain margin
        assert late['gain_margin_db'] > 0 and late['phase_crossover_rad_s'] > late['crossover_rad_s']


def test_motor_lag_and_an_integrator_cost_phase():
    base = AxisLoop(6.0, 1.75, 0.0, delay_steps=1).margins()
    lag = AxisLoop(6.0, 1.75, 0.0, motor_time_constant=0.025, delay_steps=1).margins()
    pid = AxisLoop(6.0, 1.75, 1.0, motor_time_constant=0.025, delay_steps=1).margins()
    assert lag['phase_margin_deg'] < base['phase_margin_deg'] and lag['gain_margin_db'] < base['gain_margin_db']
    assert pid['phase_margin_deg'] < lag['phase_margin_deg']
    assert lag['phase_margin_deg'] == pytest.approx(base['phase_margin_deg'] - math.degrees(math.atan(
        0.025 * base['crossover_rad_s'])), abs=0.3)


def test_gain_sets_over_a_set_use_its_worst_delay_and_motor():
    params = QuadrotorParams(rotor_model=True, rotor_speed_max=880.0)
    s = ScenarioSet({'n_scenarios': 6, 'measurement_delay': [0, 2], 'actuation_delay': 1,
                     'motor_time_constant': [0.01, 0.03]}, params)
    m = gain_set_margins(CONVENTIONAL_GAINS, None, s)
    c = m['conditions']
    assert c['delay_steps'] == max(s.spec(j).measurement_delay for j in range(6)) + 1
    assert c['motor_time_constant'] == max(s.spec(j).motor_time_constant for j in range(6))
    loops = axis_loops(CONVENTIONAL_GAINS, [0, 0, 0, 0.5], params, 0.01, **c)
    assert loops['z'].drag == pytest.approx(0.25 / 0.468) and loops['z'].ki == 0.5 and loops['phi'].drag == 0.0
    assert m['phi'] == loops['phi'].margins()
    lines = describe(m)
    assert len(lines) == 5 and lines[1].startswith('  phi: gain margin') and 'deg at' in lines[1]
    nominal = gain_set_margins(CONVENTIONAL_GAINS, None, ScenarioSet.nominal())
    assert nominal['conditions'] == {'delay_steps': 0, 'motor_time_constant': 0.0}
    assert nominal['phi']['phase_margin_deg'] > m['phi']['phase_margin_deg']
    assert np.isfinite(nominal['z']['phase_margin_deg'])
