"""``dronetune validate`` as users meet it: JSON shape, files, gains files, and bad input (exit 2, one line)."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from dronetune_ros import cli
from dronetune_ros.model import CONVENTIONAL_GAINS, rollout
from dronetune_ros.tuning.files import atomic_write, gains_block, parameter_file
from patience import patience

SMALL_SET = {'/**': {'ros__parameters': {
    'rotor_model': True, 'rotor_speed_max': 877.7, 'rotor_speed_min': 100.0, 'max_distance': 100.0,
    'scenarios': {'seed': 4, 'n_scenarios': 6, 'mixer': 'torque_priority', 'initial_attitude': [-0.5, 0.5],
                  'mass': [0.9, 1.1], 'wind_speed': [0.0, 3.0], 'noise_attitude': 0.01, 'measurement_delay': 1,
                  'profiles': ['hover', 'altitude_step']}}}}


def run(capsys, *argv):
    code = cli.main(['validate', *argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def files(tmp_path):
    scenarios = tmp_path / 'set.yaml'
    scenarios.write_text(yaml.safe_dump(SMALL_SET))
    pid = atomic_write(tmp_path / 'pid.yaml', parameter_file({'/**/controller': gains_block(
        np.concatenate([CONVENTIONAL_GAINS, [0.1, 0.1, 0.1, 1.0]]), ((1.0, 1.0, 1.0, 4.0), (0.5, 0.5, 0.5, 0.2)))}))
    return scenarios, pid


def test_the_nominal_set_gives_today_s_cost_in_the_issue_s_shape(capsys):
    code, out, err = run(capsys, '--gains', 'conventional', '--scenarios', 'nominal', '--json')
    assert code == 0 and err == ''
    data = json.loads(out)
    assert {'gains', 'episodes', 'success_rate', 'cost', 'objectives', 'margins'} <= set(data)
    assert data['gains'] == 'conventional' and data['episodes'] == 1 and data['success_rate'] == 1.0
    assert data['cost'] == {'mean': 0.39309815289721106, 'p50': 0.39309815289721106, 'p95': 0.39309815289721106,
                            'worst': 0.39309815289721106}
    assert set(data['objectives']['iae']) == {'phi', 'theta', 'psi', 'z'}
    assert set(data['margins']) == {'conditions', 'phi', 'theta', 'psi', 'z'}
    assert data['margins']['phi']['phase_margin_deg'] > 30


def test_several_gain_sets_a_table_and_the_files(files, tmp_path, capsys):
    scenarios, pid = files
    out_dir = tmp_path / 'out'
    code, out, _ = run(capsys, '--gains', str(pid), '--gains', 'conventional', '--scenarios', str(scenarios),
                       '--out', str(out_dir))
    assert code == 0 and '| conventional |' in out and f'| {pid} |' in out
    assert sorted(p.name for p in out_dir.iterdir()) == ['cost.png', 'objectives.png', 'validation.json',
                                                         'validation.md']
    data = json.loads((out_dir / 'validation.json').read_text())['results']
    assert [r['gains'] for r in data] == [str(pid), 'conventional'] and data[0]['episodes'] == 6
    assert data[0]['margins']['conditions']['delay_steps'] == 1
    code, out, _ = run(capsys, '--gains', 'conventional', '--scenarios', str(scenarios), '--n', '3', '--seed', '9',
                       '--json')
    assert json.loads(out)['episodes'] == 3


@pytest.mark.parametrize('mutate, words', [
    (lambda b: b['scenarios'].update(wind_speed=[5.0, 1.0]), 'scenarios.wind_speed must be a number or [low, high] '
                                                            'with low <= high'),
    (lambda b: b['scenarios'].update(gustz=2), "unknown key 'gustz'"),
    (lambda b: b.update(mass=-1.0), 'mass must be a finite number > 0'),
    (lambda b: b.pop('scenarios'), 'no scenarios block'),
])
def test_a_bad_scenario_file_exits_2_in_one_line_and_writes_nothing(tmp_path, capsys, mutate, words):
    data = json.loads(json.dumps(SMALL_SET))
    mutate(data['/**']['ros__parameters'])
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(data))
    code, out, err = run(capsys, '--gains', 'conventional', '--scenarios', str(path), '--out', str(tmp_path / 'o'))
    assert code == 2 and out == '' and words in err and err.count('\n') == 1
    assert str(path) in err and not (tmp_path / 'o').exists()


def test_a_bad_gains_file_exits_2_naming_the_key(tmp_path, capsys):
    path = tmp_path / 'g.yaml'
    path.write_text('/**/controller:\n  ros__parameters:\n    kp_phi: [-1.0]\n')
    code, _, err = run(capsys, '--gains', str(path), '--scenarios', 'nominal')
    assert code == 2 and 'kp_phi must be a number >= 0' in err
    path.write_text('/**/controller:\n  ros__parameters:\n    kp_phi: [1.0]\n    kp_roll: [1.0]\n')
    assert 'unknown controller parameter' in run(capsys, '--gains', str(path), '--scenarios', 'nominal')[2]


def test_validate_runs_as_its_own_process(files, tmp_path):
    scenarios, pid = files
    env = {**os.environ, 'PYTHONPATH': str(Path(__file__).resolve().parents[1])}
    proc = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'validate', '--gains', str(pid),
                           '--scenarios', str(scenarios), '--json'], capture_output=True, text=True, env=env,
                          timeout=patience(300))
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data['episodes'] == 6 and 0.0 <= data['success_rate'] <= 1.0
    simulate = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'simulate', '--gains', str(pid), '--json'],
                              capture_output=True, text=True, env=env, timeout=patience(300))
    assert simulate.returncode == 0 and json.loads(simulate.stdout)['diverged'] is False


def test_simulate_flies_a_pid_gains_file_with_its_anti_windup(files, capsys):
    _, pid = files
    assert cli.main(['simulate', '--gains', str(pid), '--json']) == 0
    cost = json.loads(capsys.readouterr()[0])['cost']
    expected = rollout(CONVENTIONAL_GAINS, ki=[0.1, 0.1, 0.1, 1.0], integral_limit=[1.0, 1.0, 1.0, 4.0],
                       integral_gate=[0.5, 0.5, 0.5, 0.2]).cost[0]
    assert cost == expected != rollout(CONVENTIONAL_GAINS).cost[0]


def test_each_failed_scenario_says_why_and_what_was_drawn(tmp_path, capsys):
    """A gain set without attitude gains tips over: each failure names the limit and the time it was
    crossed, the trajectory flown again agrees with the divergence time, and the drawn values come with it
    (issue 25); a settled run that misses its band says which axis."""
    zero = atomic_write(tmp_path / 'zero.yaml', parameter_file({'/**/controller': gains_block(
        np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.5, 2.5]))}))
    holdout = str(Path(__file__).resolve().parents[1] / 'config' / 'holdout.yaml')
    code, out, _ = run(capsys, '--gains', str(zero), '--gains', 'conventional', '--scenarios', holdout, '--n', '4',
                       '--json', '--out', str(tmp_path / 'v'))
    assert code == 0
    tipped, conventional = json.loads(out)['results']
    assert len(tipped['failures']) == 4 - round(4 * tipped['success_rate'])
    diverged = [f for f in tipped['failures'] if 'diverged_at' in f]
    assert len(diverged) == tipped['diverged'] >= 1
    for f in diverged:
        assert f['why'].startswith(f'diverged at {f["diverged_at"]:.3g} s: tilt: |') and 'max_tilt 1.4' in f['why']
        assert {'profile', 'factors', 'wind_speed', 'gusts', 'measurement_delay'} <= set(f['drawn'])
    for f in conventional['failures']:
        assert 'diverged_at' not in f and ('beyond the band' in f['why'] or 'left the envelope' in f['why'])
    table = (tmp_path / 'v' / 'validation.md').read_text()
    assert f'Failed scenarios of {zero}' in table and diverged[0]['why'] in table
