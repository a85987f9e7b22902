"""The fast path (model/lanes.py) against the reference path: its sine and cosine against libm's, its objectives
within the stated tolerance of the reference path's with the same divergences, and the scenarios it refuses."""
import math
from dataclasses import replace

import numpy as np
import pytest

from dronetune_ros.model import CONVENTIONAL_GAINS, GAIN_LOWER, GAIN_UPPER, QuadrotorParams, Scenario, lanes, rollout
from dronetune_ros.model.params import with_vehicle
from dronetune_ros.scenarios import ScenarioSet
from dronetune_ros.scenarios.evaluate import SetEvaluation
from test_golden import CASES, GAINS
from test_scenarios import EVERYTHING, ROTORS

#: The tolerance of the objectives, relative: nearly every episode within TYPICAL, every one within WORST.
#: Measured on the paper's scenario over 6 seeds of 1000 random gain sets, each PD, PID and PID with windup:
#: the largest difference 1.3e-15 to 4.8e-15 per seed and case but for 2 episodes of the 18,000 (7.7e-12 and
#: 2.6e-10, PID trajectories that pass an integrator gate or a limit within the sines' last bit).
TYPICAL, SHARE, WORST = 1e-13, 0.995, 1e-8
#: With every scenario feature on (test_scenarios.EVERYTHING: wind, gusts, turbulence, noise, biases, delays,
#: profiles, rotor limits with torque priority and motor lag), 1000 random PID gain sets with windup over 4 of its
#: scenarios, 3 seeds: the paper's drone at most 2.3e-13, 99.8-100 % of the episodes within 1e-13; the x500 (its
#: geometric mixer, body torques) at most 4.1e-9, 99.18-99.40 % within 1e-13 (100 gain sets over 10 scenarios, 4
#: seeds: 1.2e-8 and 99.1 % at worst); the same divergences and rotor-limit shares in all.
FEATURES_SHARE, FEATURES_WORST = 0.98, 1e-6
X500 = replace(with_vehicle(QuadrotorParams(), 'x500'), rotor_model=True, torque_input='body')
#: Drawn vehicles and starts, no disturbance.
PLAIN = {'seed': 3, 'n_scenarios': 16, 'mass': [0.8, 1.2], 'inertia': [0.7, 1.3], 'drag': [0.5, 1.5],
         'initial_attitude': [-0.8, 0.8], 'initial_altitude': [-1.0, 1.0], 'initial_rate': [-0.3, 0.3]}


def ulps(a, b):
    return np.abs(a - b) / np.spacing(np.abs(b))


def test_the_lanes_sine_and_cosine_are_libm_s_within_half_an_ulp_of_one():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(-1.5, 1.5, 20000), rng.uniform(-40.0, 40.0, 20000),
                        np.arange(-8, 9) * math.pi / 4, [0.0, 1e-300, -1e-8, 1e3]])
    sc = np.array([lanes.sincos(v) for v in x])
    for mine, libm in ((sc[:, 0], np.sin(x)), (sc[:, 1], np.cos(x))):
        # measured: 1.1e-16 (2^-53) at most, 1 ulp where |value| >= 1/16
        assert np.abs(mine - libm).max() <= 2.0 ** -52
        large = np.abs(libm) >= 1.0 / 16
        assert ulps(mine[large], libm[large]).max() <= 2.0
    assert lanes.sincos(0.0) == (0.0, 1.0)


def assert_close(fast, ref, share=SHARE, worst=WORST):
    assert np.array_equal(fast.diverged, ref.diverged)
    assert np.array_equal(fast.divergence_time, ref.divergence_time, equal_nan=True)
    rel = np.abs(fast.objectives - ref.objectives) / np.abs(ref.objectives)
    assert rel.max() <= worst
    assert np.mean(rel.max(axis=1) <= TYPICAL) >= share
    assert np.array_equal(fast.saturation, ref.saturation)


@pytest.mark.parametrize('name', CASES)
def test_the_golden_cases_agree_with_the_reference_path(name):
    params, scenario, ki, _ = CASES[name]
    ref = rollout(GAINS, params, scenario, ki=ki)
    assert ref.diverged.any() and not ref.diverged.all()
    if scenario.substeps != 1:
        with pytest.raises(ValueError, match=f'substeps {scenario.substeps}'):
            lanes.rollout(GAINS, params, scenario, ki=ki)
        return
    assert_close(lanes.rollout(GAINS, params, scenario, ki=ki), ref)


def test_the_conventional_cost_is_today_s_within_the_tolerance():
    assert lanes.rollout(CONVENTIONAL_GAINS).cost[0] == pytest.approx(0.39309815289721106, rel=TYPICAL)


def test_a_thousand_random_gain_sets_agree_with_the_reference_path_pd_and_pid_with_windup():
    rng = np.random.default_rng(11)
    gains = rng.uniform(GAIN_LOWER, GAIN_UPPER, (1000, 8))
    assert_close(lanes.rollout(gains), rollout(gains))
    ki = rng.uniform(0.0, 2.0, (1000, 4))
    windup = dict(integral_limit=[0.5, 0.5, 0.5, 2.0], integral_gate=[1.0, 1.0, 1.0, 0.5])
    ref = rollout(gains, ki=ki, **windup)
    assert ref.diverged.mean() > 0.05 and not ref.diverged.all()
    assert_close(lanes.rollout(gains, ki=ki, **windup), ref)


def test_a_plain_scenario_set_evaluates_on_the_lanes_as_on_the_reference_path():
    s = ScenarioSet(PLAIN)
    gains = np.vstack([np.random.default_rng(5).uniform(GAIN_LOWER, GAIN_UPPER, (37, 8)), CONVENTIONAL_GAINS])
    ref = SetEvaluation(s, kinds=('iae',)).run(gains)
    fast = SetEvaluation(s, kinds=('iae',), rollout=lanes.rollout).run(gains)
    assert np.array_equal(fast.diverged, ref.diverged)
    np.testing.assert_allclose(fast.cost(), ref.cost(), rtol=WORST, atol=0.0)


@pytest.mark.parametrize('params', [ROTORS, X500], ids=['paper-rotors', 'x500'])
def test_every_scenario_feature_on_agrees_with_the_reference_path(params):
    arrays = ScenarioSet({**EVERYTHING, 'seed': 40, 'n_scenarios': 4}, params).arrays()
    rng = np.random.default_rng(200)
    gains, ki = rng.uniform(GAIN_LOWER, GAIN_UPPER, (1000, 8)), rng.uniform(0.0, 1.0, (1000, 4))
    windup = dict(integral_limit=[1.0, 1.0, 1.0, 4.0], integral_gate=[0.5, 0.5, 0.5, 0.2])
    ref = rollout(gains, ki=ki, scenarios=arrays, **windup)
    assert ref.diverged.any() and (ref.saturation > 0).any()
    assert_close(lanes.rollout(gains, ki=ki, scenarios=arrays, **windup), ref, FEATURES_SHARE, FEATURES_WORST)


@pytest.mark.parametrize('scenario, named', [
    (Scenario(substeps=3), 'substeps 3'),
    (Scenario(controller='px4'), "controller 'px4'"),
])
def test_scenarios_the_lanes_do_not_fly_are_refused_naming_what_they_hold(scenario, named):
    with pytest.raises(ValueError, match=named):
        lanes.rollout(CONVENTIONAL_GAINS, None, scenario)
    with pytest.raises(ValueError, match="kinds"):
        lanes.rollout(CONVENTIONAL_GAINS, kinds=('ise',))
