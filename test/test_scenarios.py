"""Scenario sets: the file format and its errors, seeded draws, the signals, evaluation and aggregation."""
import math

import numpy as np
import pytest
import yaml

from dronetune_ros.model import CONVENTIONAL_GAINS, BatchController, BatchSimulator, QuadrotorParams, Scenario, rollout
from dronetune_ros.optim.drone import DroneTuningProblem, InProcessEvaluator
from dronetune_ros.scenarios import ScenarioSet, load_scenario_set, nest, signals
from dronetune_ros.scenarios.evaluate import Evaluation, SetEvaluation, aggregate
from test_model import assert_lockstep_equals_fused, random_gains

ROTORS = QuadrotorParams(rotor_model=True, rotor_speed_min=80.0, rotor_speed_max=880.0)
EVERYTHING = {
    'seed': 5, 'n_scenarios': 10,
    'profiles': ['hover', 'altitude_step', 'yaw_step', 'roll_doublet', 'pitch_doublet'],
    'initial_attitude': [-0.5, 0.5], 'initial_altitude': [-1.0, 1.0], 'initial_rate': [-0.3, 0.3],
    'step_time': [1.0, 3.0], 'ramp_time': [0.0, 0.5],
    'mass': [0.8, 1.2], 'inertia': [0.7, 1.3], 'drag': [0.5, 1.5], 'thrust_coefficient': [0.9, 1.1],
    'motor_time_constant': [0.0125, 0.025], 'wind_speed': [0.0, 5.0], 'wind_vertical': [-0.5, 0.5],
    'turbulence': [0.0, 7.7], 'gusts': [0, 2], 'gust_amplitude': [0.5, 3.0], 'gust_duration': [0.5, 2.0],
    'noise_attitude': 0.01, 'noise_rate': 0.05, 'noise_altitude': 0.1, 'noise_vertical_speed': 0.1,
    'bias_attitude': [-0.01, 0.01], 'bias_altitude': [-0.1, 0.1], 'measurement_delay': [0, 2],
    'actuation_delay': [0, 1], 'mixer': 'torque_priority',
}


def test_a_set_without_disturbances_reproduces_today_s_numbers_exactly():
    gains = np.vstack([random_gains(12, seed=12), CONVENTIONAL_GAINS])
    today = rollout(gains)
    for block in (None, {}, {'n_scenarios': 3, 'seed': 9}, {'explicit': {'paper': {}, 'again': {}}}):
        s = ScenarioSet(block)
        r = SetEvaluation(s).run(gains)
        for j in range(len(s)):
            np.testing.assert_array_equal(r.objectives('iae')[:, j], today.objectives)
    assert ScenarioSet.nominal().arrays().labels == ('nominal',)
    short = ScenarioSet.nominal(scenario=Scenario(duration=0.5))   # the default final window fits the episode
    assert short.success.final_window == 0.5 and InProcessEvaluator(scenarios=short)(CONVENTIONAL_GAINS).shape == (1, 4)
    assert InProcessEvaluator()(CONVENTIONAL_GAINS)[0].sum() == today.cost[-1] == 0.39309815289721106


def test_draws_are_seeded_independent_of_chunking_and_of_other_keys():
    s = ScenarioSet(EVERYTHING, ROTORS)
    a, b = s.arrays(), ScenarioSet(EVERYTHING, ROTORS).arrays(3, 7)
    for name in ('initial_states', 'references', 'plant', 'wind', 'noise', 'delays'):
        np.testing.assert_array_equal(getattr(a, name)[3:7], getattr(b, name), err_msg=name)
    other = ScenarioSet({**EVERYTHING, 'wind_speed': [1.0, 2.0], 'seed': 5}, ROTORS)
    assert [other.spec(j).factors for j in range(10)] == [s.spec(j).factors for j in range(10)]
    assert [other.spec(j).wind_speed for j in range(10)] != [s.spec(j).wind_speed for j in range(10)]
    assert s.with_options(seed=6).spec(0).factors != s.spec(0).factors
    assert len(s.with_options(n=4)) == 4 and s.with_options(n=4).spec(3) == s.spec(3)


def test_every_drawn_value_is_inside_its_range():
    s = ScenarioSet({**EVERYTHING, 'n_scenarios': 40}, ROTORS)
    specs = [s.spec(j) for j in range(40)]
    assert {sp.profile for sp in specs} == {'hover', 'altitude_step', 'yaw_step', 'roll_doublet', 'pitch_doublet'}
    for sp in specs:
        assert all(-0.5 <= v <= 0.5 for v in sp.initial_state[6:9]) and 0.8 <= sp.factors['mass'] <= 1.2
        assert 0 <= sp.measurement_delay <= 2 and 0 <= sp.actuation_delay <= 1 and len(sp.gusts) <= 2
        assert 0.0 <= sp.wind_speed <= 5.0 and sp.noise == (0.01,) * 3 + (0.05,) * 3 + (0.1, 0.1)
        for start, duration, amplitude, direction in sp.gusts:
            assert 0.0 <= start <= 10.0 and 0.5 <= duration <= 2.0 and 0.5 <= amplitude <= 3.0
    assert len({sp.measurement_delay for sp in specs}) == 3


@pytest.mark.parametrize('block, words', [
    ({'wind_sped': 3.0}, "unknown key 'wind_sped'"),
    ({'wind_speed': -1.0}, 'scenarios.wind_speed must be a number >= 0'),
    ({'wind_speed': [5.0, 1.0]}, 'scenarios.wind_speed must be a number or [low, high] with low <= high'),
    ({'mass': 'heavy'}, 'scenarios.mass must be a number'),
    ({'mass': [0.8, 1.0, 1.2]}, 'scenarios.mass must be a number or [low, high]'),
    ({'inertia': [1.0, 0.0, 1.0]}, 'scenarios.inertia[1] must be a number > 0'),
    ({'measurement_delay': 1.5}, 'scenarios.measurement_delay must be an integer'),
    ({'measurement_delay': 500}, 'at most 100 steps'),
    ({'n_scenarios': 0}, 'scenarios.n_scenarios must be an integer > 0'),
    ({'seed': True}, 'scenarios.seed must be an integer'),
    ({'profiles': ['hover', 'loop']}, "scenarios.profiles[1] must be one of hover"),
    ({'profiles': 'hover'}, 'scenarios.profiles must be a list'),
    ({'initial_attitude': [-1.5, 1.5]}, 'below max_tilt'),
    ({'doublet_amplitude': 1.45}, 'below max_tilt'),
    ({'step_time': 12.0}, 'within the episode'),
    ({'explicit': {'a': {'wind': 3.0}}}, "scenarios.explicit.a: unknown key 'wind'"),
    ({'explicit': {'a': {'profile': 'flip'}}}, 'scenarios.explicit.a.profile must be one of'),
    ({'explicit': {}, 'n_scenarios': 2}, 'take no n_scenarios'),
    ({'explicit': {'a': 3}}, 'scenarios.explicit.a must be a mapping'),
    ({'success': {'band': [0.1, 0.1]}}, 'scenarios.success.band must be 4 numbers'),
    ({'success': {'final_window': 20.0}}, 'scenarios.success.final_window must be within the episode'),
    ({'success': {'window': 1.0}}, "scenarios.success: unknown key 'window'"),
    ({'mixer': 'airmode'}, 'scenarios.mixer must be one of clip, torque_priority'),
])
def test_a_bad_block_is_refused_in_one_line_naming_the_key(block, words):
    with pytest.raises(ValueError) as err:
        ScenarioSet(block)
    assert words in str(err.value) and '\n' not in str(err.value)


def test_files_load_with_the_model_block_and_overrides(tmp_path):
    path = tmp_path / 'set.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'rotor_model': True, 'rotor_speed_max': 880.0, 'max_distance': 100.0,
        'scenarios': {'n_scenarios': 8, 'seed': 2, 'mass': [0.9, 1.1]}}}}))
    s = load_scenario_set(path, n=5, seed=3)
    assert len(s) == 5 and s.seed == 3 and s.params.rotor_model and s.base.max_distance == 100.0
    assert s.params.mass == 0.468 and s.describe()['scenarios']['n_scenarios'] == 5
    assert load_scenario_set('nominal').is_nominal
    (tmp_path / 'plain.yaml').write_text('mass: 0.5\n')
    with pytest.raises(ValueError, match='no scenarios block'):
        load_scenario_set(tmp_path / 'plain.yaml')
    (tmp_path / 'typo.yaml').write_text('scenarios: {gusts: -1}\n')
    with pytest.raises(ValueError, match=r'typo.yaml: scenarios.gusts must be an integer >= 0'):
        load_scenario_set(tmp_path / 'typo.yaml')
    with pytest.raises(ValueError, match='nominal set is one scenario'):
        load_scenario_set('nominal', n=3)


def test_dotted_ros_parameter_names_nest_back_into_the_block():
    flat = {'seed': 1, 'success.band': [0.1] * 4, 'explicit.gusty.gusts': 2, 'explicit.gusty.wind_speed': 3.0}
    assert nest(flat) == {'seed': 1, 'success': {'band': [0.1] * 4},
                          'explicit': {'gusty': {'gusts': 2, 'wind_speed': 3.0}}}
    assert len(ScenarioSet(nest(flat))) == 1
    with pytest.raises(ValueError, match='both a value and a group'):
        nest({'a': 1, 'a.b': 2})


def test_reference_profiles_step_ramp_and_doublet():
    times = np.arange(0, 501) * 0.01
    ref = signals.reference((0.0, 0.0, 0.1, 0.0), [(3, 1.0, 0.0, 2.0), (2, 2.0, 1.0, 0.5)], times)
    assert (ref[:100, 3] == 0.0).all() and (ref[100:, 3] == 2.0).all()
    np.testing.assert_allclose(ref[250, 2], 0.1 + 0.25, rtol=1e-12)
    assert (ref[:200, 2] == 0.1).all() and ref[-1, 2] == pytest.approx(0.6)
    s = ScenarioSet({'explicit': {'d': {'profile': 'roll_doublet', 'step_time': 1.0, 'doublet_amplitude': 0.2,
                                        'doublet_width': 0.5}}})
    phi = s.arrays().references[0, :, 0]
    assert (phi[:100] == 0).all() and (phi[100:150] == 0.2).all() and (phi[150:200] == -0.2).all()
    np.testing.assert_allclose(phi[200:], 0.0, atol=1e-16)


def test_dryden_turbulence_has_the_model_s_variance_and_correlation():
    rng = np.random.default_rng(13)
    dt, tau = 0.01, 0.5
    for order, lag_correlation in ((1, math.exp(-1.0)), (2, math.exp(-1.0) * 0.5)):
        x = np.concatenate([signals._filtered_noise(rng, order, tau, 20_000, dt) for _ in range(20)])
        assert x.var() == pytest.approx(1.0, rel=0.05)
        lag = int(tau / dt)
        pieces = x.reshape(20, -1)
        corr = np.mean([np.mean(p[:-lag] * p[lag:]) for p in pieces])
        assert corr == pytest.approx(lag_correlation, abs=0.04)
    sigmas, lengths = signals.dryden_parameters(15 * 0.5144, 10.0)   # W20 = 15 kt ('light') at 10 m
    assert sigmas[2] == pytest.approx(0.7716) and lengths[2] == 10.0
    assert sigmas[0] / sigmas[2] == pytest.approx(1 / (0.177 + 0.000823 * 10 / 0.3048) ** 0.4)


def test_wind_is_mean_plus_turbulence_plus_one_minus_cosine_gusts():
    s = ScenarioSet({'explicit': {'g': {'wind_speed': 2.0, 'wind_direction': 0.0, 'gusts': 1, 'gust_start': 4.0,
                                        'gust_duration': 2.0, 'gust_amplitude': 3.0, 'gust_direction': math.pi / 2}}})
    w = s.arrays().wind[0]
    np.testing.assert_allclose(w[:, 0], 2.0, atol=1e-15)
    assert w[500, 1] == pytest.approx(3.0) and w[399, 1] == 0.0 and abs(w[601, 1]) < 1e-12
    assert w[450, 1] == pytest.approx(1.5)
    calm = ScenarioSet({'explicit': {'t': {'wind_speed': 5.0, 'turbulence': 7.7}}}).arrays().wind[0]
    assert 0.3 < calm[:, 2].std() < 1.5 and abs(calm[:, :2].mean(0)).max() < 7.0


def test_sensor_noise_has_its_sigma_and_bias():
    s = ScenarioSet({'explicit': {'n': {'noise_attitude': 0.01, 'noise_altitude': 0.1, 'bias_attitude': 0.02,
                                        'bias_rate': [-0.1, -0.1]}}})
    n = s.arrays().noise[0]
    assert n[:, :3].std() == pytest.approx(0.01, rel=0.05) and n[:, :3].mean() == pytest.approx(0.02, abs=1e-3)
    np.testing.assert_array_equal(n[:, 3:6], -0.1)
    assert n[:, 6].std() == pytest.approx(0.1, rel=0.1)
    np.testing.assert_array_equal(n[:, 7], 0.0)


def test_the_plant_is_uncertain_and_the_controller_is_nominal():
    """A drone 20 % heavier than the controller believes settles below the setpoint by g (1.2 - 1) / kp_z."""
    scenario = Scenario(duration=30.0, initial_position=(0, 0, 0), initial_attitude=(0, 0, 0))
    s = ScenarioSet({'explicit': {'heavy': {'mass': 1.2}}}, scenario=scenario)
    assert s.true_params(s.spec(0)).mass == pytest.approx(1.2 * 0.468)
    r = rollout(CONVENTIONAL_GAINS, scenarios=s.arrays(), traces=True)
    assert r.traces.states[0, -1, 2] == pytest.approx(-9.81 * 0.2 / CONVENTIONAL_GAINS[6], rel=1e-3)


def test_fused_equals_lockstep_bitwise_over_a_drawn_set():
    s = ScenarioSet(EVERYTHING, ROTORS, Scenario(duration=4.0))
    arrays = s.arrays()
    gains = np.vstack([random_gains(3, seed=14), CONVENTIONAL_GAINS])
    ki = np.random.default_rng(15).uniform(0.0, 1.0, (4, 4))
    fused = rollout(gains, ki=ki, integral_limit=[1.0, 1.0, 1.0, 3.0], scenarios=arrays, traces=True, kinds='all')
    assert_lockstep_equals_fused(
        BatchSimulator(None, None, 4, scenarios=arrays, kinds='all'),
        BatchController(s.params, s.base, gains, ki, integral_limit=[1.0, 1.0, 1.0, 3.0], repeat=len(s)), fused)


def test_aggregates_by_hand():
    v = np.array([[[1.0, 4.0, 0.0, 2.0], [3.0, 2.0, 0.0, 2.0], [2.0, 0.0, 9.0, 2.0], [6.0, 1.0, 3.0, 2.0]]])
    np.testing.assert_array_equal(aggregate(v, 'mean'), [[3.0, 1.75, 3.0, 2.0]])
    np.testing.assert_array_equal(aggregate(v, 'worst'), [[6.0, 4.0, 9.0, 2.0]])
    np.testing.assert_array_equal(aggregate(v, 'cvar', 0.5), [[4.5, 3.0, 6.0, 2.0]])
    np.testing.assert_array_equal(aggregate(v, 'cvar', 0.1), aggregate(v, 'worst'))   # at least one scenario
    np.testing.assert_array_equal(aggregate(v, 'cvar', 1.0), aggregate(v, 'mean'))
    with pytest.raises(ValueError, match='cvar_alpha'):
        aggregate(v, 'cvar', 0.0)
    with pytest.raises(ValueError, match="'median'"):
        aggregate(v, 'median')


def test_success_needs_no_divergence_the_envelope_and_the_final_band():
    s = ScenarioSet({'n_scenarios': 2, 'success': {'envelope': [1.0, 1.0, 3.2, 1.5], 'band': [0.05, 0.05, 0.05, 0.05],
                                                   'final_window': 2.0}})
    gains = np.vstack([CONVENTIONAL_GAINS, np.zeros(8), [6.0, 1.75, 6.0, 1.75, 6.0, 1.75, 0.05, 2.5]])
    r = SetEvaluation(s).run(gains)
    assert r.success[0].all() and not r.success[1].any() and not r.success[2].any()
    assert not r.diverged[2].any()   # a lazy altitude loop is stable but ends outside the band
    summary = r.summary(0)
    assert summary['episodes'] == 2 and summary['success_rate'] == 1.0
    assert summary['cost']['mean'] == pytest.approx(0.39309815289721106)
    assert set(summary['objectives']) == {'iae', 'itae', 'ise', 'overshoot', 'settling_time', 'control_effort',
                                          'rotor_saturation'}


def test_a_robust_problem_has_twelve_variables_and_aggregates_over_the_set():
    s = ScenarioSet({**EVERYTHING, 'n_scenarios': 4}, ROTORS, Scenario(duration=3.0))
    problem = DroneTuningProblem(tune_integral=True, scenarios=s, evaluation=Evaluation(aggregate='worst'))
    assert problem.n_var == 12 and problem.xu[8:].tolist() == [5.0, 5.0, 5.0, 3.0]
    X = np.vstack([problem.conventional_gains, np.concatenate([CONVENTIONAL_GAINS, [0.5, 0.5, 0.5, 1.0]])])
    F = problem.evaluate(X)
    np.testing.assert_array_equal(F[0], problem.reference_point)
    per = SetEvaluation(s).run(X[:, :8], X[:, 8:]).objectives('iae')
    np.testing.assert_array_equal(F, per.max(axis=1))
    np.testing.assert_array_equal(DroneTuningProblem(tune_integral=True).reference_point,
                                  DroneTuningProblem().reference_point)
