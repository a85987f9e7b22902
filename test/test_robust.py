"""Robust tuning in process: the shipped experiment and hold-out set, PID runs, their files and their record."""
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dronetune_ros.model import GAIN_NAMES, KI_NAMES, read_param_file
from dronetune_ros.tuning.files import read_csv, read_gains
from dronetune_ros.tuning.settings import TuningSettings
from dronetune_ros.tuning.tuning import Tuning
from dronetune_ros.scenarios import SCENARIO_KEYS, load_scenario_set

CONFIG = Path(__file__).resolve().parents[1] / 'config'


def small(tmp_path, **changes):
    """config/robust.yaml with 4 scenarios, 8 candidates and 3 generations."""
    s = TuningSettings.from_files([CONFIG / 'robust.yaml'], output_dir=tmp_path)
    return replace(s, options={**s.options, 'population_size': 8, 'iterations': 3},
                   scenarios={**s.scenarios, 'n_scenarios': 4, 'seed': 3}, **changes)


def test_the_shipped_experiment_and_hold_out_set_are_valid_and_the_hold_out_is_wider():
    s = TuningSettings.from_files([CONFIG / 'robust.yaml'])
    assert s.tune_integral and s.variables == GAIN_NAMES + KI_NAMES and len(s.lower_bounds) == 12
    assert s.budget == (30, 1500) and len(s.scenario_set) == 32 and s.params.rotor_model
    # hover near half throttle: 4 k w_max^2 = 2 m g
    assert 4 * s.params.thrust_coefficient * s.params.rotor_speed_max ** 2 == pytest.approx(
        2 * s.params.mass * s.params.gravity, rel=1e-3)
    robust, holdout = load_scenario_set(CONFIG / 'robust.yaml'), load_scenario_set(CONFIG / 'holdout.yaml')
    assert len(holdout) == 1000 and holdout.seed != robust.seed and holdout.mixer == robust.mixer
    assert holdout.success == robust.success and holdout.params == robust.params
    for key in SCENARIO_KEYS:
        if key not in robust.block:
            continue
        mine, wider = np.atleast_1d(robust.block[key]), np.atleast_1d(holdout.block[key])
        if key == 'turbulence_altitude':
            assert (mine == wider).all()
        elif len(mine) == 1:      # a fixed value (a noise level, a delay): larger on the hold-out set
            assert wider.min() >= mine[0] and wider.max() > mine[0], key
        else:                     # a range: strictly contains the tuning set's
            assert wider[0] <= mine[0] and wider[1] >= mine[1] and (wider != mine).any(), key

def test_a_robust_pid_run_writes_twelve_gains_its_anti_windup_and_margins(tmp_path):
    outcome = Tuning(small(tmp_path)).run()
    front = read_csv(outcome.run_dir / 'front.csv')
    assert [c for c in front if c in GAIN_NAMES + KI_NAMES] == list(GAIN_NAMES + KI_NAMES)
    text = (outcome.run_dir / 'best_gains.yaml').read_text()
    assert 'IAE over 4 scenarios (cvar)' in text and '# Stability margins, linearised about hover (delay 1 step' in text
    assert all(f'#   {axis}: gain margin' in text for axis in ('phi', 'theta', 'psi', 'z'))
    g = read_gains(outcome.run_dir / 'best_gains.yaml')
    np.testing.assert_array_equal(np.concatenate([g.gains, g.ki]), outcome.gains)
    assert g.integral_limit == (1.0, 1.0, 1.0, 4.0) and g.integral_gate == (0.5, 0.5, 0.5, 0.2)
    assert outcome.summary['margins']['conditions']['delay_steps'] == 1
    assert outcome.summary['scenarios'] == 4 and outcome.summary['aggregate'] == 'cvar'


def test_a_run_s_parameters_file_reproduces_its_settings(tmp_path):
    first = small(tmp_path)
    Tuning(first)
    again = TuningSettings.from_files([tmp_path / first.run_id / 'parameters.yaml'], output_dir=tmp_path)
    assert again.fingerprint() == first.fingerprint()
    assert read_param_file(tmp_path / first.run_id / 'parameters.yaml')['/**']['scenarios']['n_scenarios'] == 4


def test_robust_runs_are_bitwise_reproducible_and_resume_to_the_same_result(tmp_path):
    full = Tuning(small(tmp_path, run_id='full')).run()
    twice = Tuning(small(tmp_path, run_id='twice')).run()
    assert np.array_equal(full.X, twice.X) and np.array_equal(full.F, twice.F)
    stopped = Tuning(small(tmp_path, run_id='stopped'))
    stopped.step()
    resumed = Tuning(small(tmp_path, run_id='stopped'), resume=True).run()
    assert np.array_equal(resumed.X, full.X) and np.array_equal(resumed.F, full.F)
    assert (resumed.run_dir / 'evaluations.csv').read_text() == (full.run_dir / 'evaluations.csv').read_text()


def test_the_fingerprint_holds_the_scenario_set_and_the_objective(tmp_path):
    s = small(tmp_path)
    assert s.fingerprint()['scenarios']['seed'] == 3 and s.fingerprint()['aggregate'] == 'cvar'
    assert 'scenarios' not in TuningSettings().fingerprint()            # the paper's run: as before
    other = replace(s, scenarios={**s.scenarios, 'seed': 4})
    assert other.fingerprint() != s.fingerprint()
    Tuning(s).step()
    with pytest.raises(ValueError, match='scenarios'):
        Tuning(other, resume=True)


@pytest.mark.parametrize('change, words', [
    ({'objective': 'rmse'}, "objective must be one of iae, itae"),
    ({'aggregate': 'median'}, "aggregate must be one of mean, worst, cvar, got 'median'"),
    ({'cvar_alpha': 0.0}, 'cvar_alpha must be a number in (0, 1]'),
    ({'integral_limit': (1.0, 1.0, 1.0)}, 'integral_limit must be 4 finite numbers > 0'),
    ({'integral_gate': (0.5, 0.5, -0.5, 0.2)}, 'integral_gate must be 4 finite numbers > 0'),
    ({'tune_integral': 'yes'}, 'tune_integral must be true or false'),
    ({'tune_integral': True, 'lower_bounds': (0.0,) * 8}, 'lower_bounds must be 12 finite numbers'),
    ({'tune_integral': True, 'initial_gains': (1.0,) * 8}, 'sets of 12 values each, got 8 values'),
    ({'scenarios': {'wind_speed': -2.0}}, 'scenarios.wind_speed must be a number >= 0'),
])
def test_bad_robust_settings_are_refused_naming_the_value(change, words):
    with pytest.raises(ValueError) as err:
        TuningSettings(**change)
    assert words in str(err.value)


def test_a_pd_run_over_a_set_keeps_eight_gains(tmp_path):
    s = small(tmp_path, tune_integral=False, lower_bounds=(), upper_bounds=(), initial_gains=None)
    outcome = Tuning(s).run()
    assert outcome.X.shape[1] == 8
    block = read_param_file(outcome.run_dir / 'best_gains.yaml')['/**/controller']
    assert list(block) == list(GAIN_NAMES)


def test_bench_robust_times_the_evaluation_and_the_tuning(tmp_path, capsys):
    import json

    import yaml

    from dronetune_ros import cli
    data = yaml.safe_load((CONFIG / 'robust.yaml').read_text())
    data['/**']['ros__parameters']['scenarios']['n_scenarios'] = 4
    data['/**/optimiser']['ros__parameters'].update(population_size=8, iterations=2)
    path = tmp_path / 'robust_small.yaml'
    path.write_text(yaml.safe_dump(data))
    code = cli.main(['bench', 'robust', '--params-file', str(path), '--batches', '1', '--repeats', '1',
                     '--out', str(tmp_path / 'results'), '--json'])
    r = json.loads(capsys.readouterr()[0])
    assert code == 0 and r['scenarios'] == 4
    for row in r['evaluation'].values():
        assert row['one_scenario']['episodes'] == 50 and row['4_scenarios']['episodes'] == 200 and row['ratio'] > 0
        assert row['lanes']['ratio'] > 0 and row['lanes']['many_scenarios_over_reference'] > 0
    assert r['tuning']['episodes'] == 8 * 2 * 4
    assert (Path(r['tuning']['run_dir']) / 'best_gains.yaml').exists()
