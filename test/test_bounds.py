"""Runaway inputs (issue 27, finding 5) are refused up front with one line and exit 2, before any node starts
or any memory goes: scenario counts and scenario steps, gusts, substeps, workers, a generation's episodes, a
parameter file's size and depth, the gain sets of a front.csv."""
import subprocess
import sys

import pytest
import yaml

from support import patience


def _cli(*args):
    return subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', *map(str, args)], capture_output=True, text=True,
                          timeout=patience(120))


def _file(tmp_path, model=None, optimiser=None):
    blocks = {'/**': {'ros__parameters': {'duration': 1.0, **(model or {})}}}
    if optimiser:
        blocks['/**/optimiser'] = {'ros__parameters': optimiser}
    path = tmp_path / 'exp.yaml'
    path.write_text(yaml.safe_dump(blocks))
    return path


def _refused(run, words):
    assert run.returncode == 2, run.stderr
    assert words in run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr


@pytest.mark.parametrize('model, optimiser, words', [
    ({'scenarios': {'n_scenarios': 1_000_000}}, None, '1,000,000 scenarios of 100 steps; a set holds at most 100,000'),
    ({'duration': 100.0, 'scenarios': {'n_scenarios': 10_000}}, None, 'at most 100,000 scenarios and 50,000,000'),
    ({'scenarios': {'n_scenarios': 2, 'gusts': 1_000_000_000}}, None, 'gusts must be'),
    ({'substeps': 1_000_000_000}, None, 'substeps must be an integer >= 1 and <= 1000'),
    ({'scenarios': {'n_scenarios': 10_000}}, {'population_size': 100_000},
     'population_size 100,000 x 10,000 scenarios is 1,000,000,000 episodes a generation; at most 1,000,000'),
])
def test_a_runaway_set_or_tuning_is_refused_before_it_starts(tmp_path, model, optimiser, words):
    run = _cli('tune', '--params-file', _file(tmp_path, model, optimiser), '--out', tmp_path / 'out', '--backend',
               'inprocess')
    _refused(run, words)
    assert not (tmp_path / 'out').exists()


def test_too_many_workers_and_scenarios_to_validate_are_refused(tmp_path):
    _refused(_cli('tune', '--params-file', _file(tmp_path), '--out', tmp_path / 'out', '--workers', 1000),
             '--workers must be an integer >= 1 and <= 32, got 1000')
    _refused(_cli('validate', '--gains', 'conventional', '--scenarios', _file(tmp_path, {'scenarios': {
        'n_scenarios': 10}}), '--n', 10_000_000), '10,000,000 scenarios')


def test_a_huge_or_deep_parameter_file_is_refused_without_reading_it_all(tmp_path):
    big = tmp_path / 'big.yaml'
    with big.open('w') as out:
        out.write('/**:\n  ros__parameters:\n    initial_attitude: [')
        out.write('0.1, ' * 4_000_000 + '0.1]\n')
    _refused(_cli('simulate', '--params-file', big), 'bytes; a parameter file is at most 16,777,216')
    deep = tmp_path / 'deep.yaml'
    deep.write_text('/**:\n  ros__parameters:\n    initial_attitude: ' + '[' * 500 + ']' * 500 + '\n')
    _refused(_cli('simulate', '--params-file', deep), 'nested 500 deep; a parameter file nests at most 64 deep')
    deep.write_text('/**:\n  ros__parameters:\n' + ''.join(' ' * (2 * k + 4) + f'k{k}:\n' for k in range(300)))
    _refused(_cli('simulate', '--params-file', deep), 'a parameter file nests at most 64 deep')


def test_a_front_of_too_many_gain_sets_is_refused(tmp_path):
    from dronetune_ros.model import CONVENTIONAL_GAINS, GAIN_NAMES
    front = tmp_path / 'front.csv'
    front.write_text(','.join(GAIN_NAMES) + '\n' + (','.join(map(str, CONVENTIONAL_GAINS)) + '\n') * 1001)
    _refused(_cli('validate', '--gains', front, '--scenarios', 'nominal'),
             '1,001 gain sets; validate takes at most 1,000 from one file')


def test_a_binary_gains_file_or_gains_whose_loops_overflow_are_named_in_one_line(tmp_path):
    from dronetune_ros.model import CONVENTIONAL_GAINS, GAIN_NAMES
    binary = tmp_path / 'gains.yaml'
    binary.write_bytes(b'\x00\x01\xff\xfe binary')
    _refused(_cli('simulate', '--gains', binary), f'{binary}: not a text file (byte 2 is not UTF-8)')
    _refused(_cli('validate', '--scenarios', 'nominal', '--gains', binary), 'not a text file')
    for key, value, words in (('kp_phi', 1e308, 'kp_phi 1e+308'), ('ki_phi', 1e300, 'ki_phi 1e+300')):
        gains = dict(zip(GAIN_NAMES, map(float, CONVENTIONAL_GAINS)), **{key: value})
        path = tmp_path / f'{key}.yaml'
        path.write_text(yaml.safe_dump({'/**/controller': {'ros__parameters': {k: [v] for k, v in gains.items()}}}))
        run = _cli('validate', '--scenarios', 'nominal', '--gains', path)
        _refused(run, f'{path}: the phi loop (')
        assert words in run.stderr and 'its frequency response overflows' in run.stderr and not run.stdout


def test_a_plant_option_or_scenario_a_plant_cannot_fly_is_named_before_it_flies(tmp_path):
    rotorpy = tmp_path / 'rotorpy.yaml'
    rotorpy.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'duration': 1.0}}, '/**/simulator': {
        'ros__parameters': {'plant': 'rotorpy', 'rotorpy': {'motor_time_constant': 0.0}}}}))
    _refused(_cli('validate', '--scenarios', 'nominal', '--gains', 'conventional', '--params-file', rotorpy,
                  '--plant', 'rotorpy'), 'rotorpy.motor_time_constant must be')
    tiny = _file(tmp_path, {'scenarios': {'n_scenarios': 1, 'inertia': 1.0e-12}})
    _refused(_cli('validate', '--scenarios', tiny, '--gains', 'conventional', '--plant', 'mujoco'),
             'has a moment below 1e-11 kg m^2, which MuJoCo cannot integrate')


def test_settings_the_nodes_would_refuse_are_refused_before_they_start(tmp_path):
    seeds = [6.0, 1.75, 6.0, 1.75, 6.0, 1.75, 1.5, 2.5] * 5
    exp = _file(tmp_path, optimiser={'population_size': 4, 'iterations': 1, 'initial_gains': seeds})
    _refused(_cli('tune', '--params-file', exp, '--out', tmp_path / 'out'),
             "initial_gains: 5 gain sets (with initial_gains_file's) exceed population_size 4")
    _refused(_cli('tune', '--params-file', _file(tmp_path), '--out', tmp_path / 'out', '--resume', '--overwrite'),
             'resume and overwrite together')
    assert not (tmp_path / 'out').exists()
    mujoco = tmp_path / 'mujoco.yaml'
    mujoco.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'duration': 1.0}}, '/**/simulator': {
        'ros__parameters': {'plant': 'mujoco', 'mujoco': {'substeps': 2.5}}}}))
    _refused(_cli('validate', '--scenarios', 'nominal', '--gains', 'conventional', '--params-file', mujoco,
                  '--plant', 'mujoco'), 'mujoco.substeps must be like its default 0')


def test_a_batch_too_large_and_a_front_with_a_column_twice_are_refused(tmp_path):
    from dronetune_ros.model import CONVENTIONAL_GAINS, GAIN_NAMES
    batch = tmp_path / 'batch.yaml'
    batch.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'duration': 1.0}},
                                     '/**/simulator': {'ros__parameters': {'batch_size': 2 ** 63 - 1}}}))
    _refused(_cli('tune', '--params-file', batch, '--out', tmp_path / 'out'), 'batch_size')
    front = tmp_path / 'front.csv'
    front.write_text(','.join(GAIN_NAMES + ('kp_phi',)) + '\n' + ','.join(map(str, [*CONVENTIONAL_GAINS, 9.0])) + '\n')
    _refused(_cli('validate', '--gains', front, '--scenarios', 'nominal'), "column 'kp_phi' is given twice")
