"""The ROS-free run loop and the files of a run (design §6): atomic, exact, resumable."""
from pathlib import Path

import numpy as np
import pytest

from dronetune_ros.model import GAIN_NAMES, load_config, read_param_file
from dronetune_ros.model.params import PHYSICAL_KEYS, SCENARIO_KEYS
from dronetune_ros.nodes.specs import OPTIMISER
from dronetune_ros.tuning.files import OBJECTIVE_COLUMNS, atomic_write, gains_block, parameter_file, points_csv, read_csv
from dronetune_ros.tuning.settings import TuningSettings
from dronetune_ros.tuning.tuning import Tuning

CONFIG = Path(__file__).resolve().parents[1] / 'config'
SMALL = {'population_size': 8, 'iterations': 4}


def settings(tmp_path, algorithm='nsbbo', **changes):
    return TuningSettings(**{'algorithm': algorithm, 'options': dict(SMALL), 'seed': 7, 'output_dir': str(tmp_path),
                             **changes})


def test_atomic_write_replaces_whole_files_and_leaves_nothing_on_failure(tmp_path):
    path = atomic_write(tmp_path / 'a' / 'f.txt', 'first')
    atomic_write(path, 'second')
    assert path.read_text() == 'second'
    with pytest.raises(TypeError):
        atomic_write(path, 12345)  # fails while writing the temporary file
    assert path.read_text() == 'second'
    assert sorted(p.name for p in path.parent.iterdir()) == ['f.txt']


def test_csv_numbers_read_back_bit_for_bit(tmp_path):
    rng = np.random.default_rng(1)
    X = rng.random((5, 8)) * 10.0 ** rng.integers(-12, 12, (5, 8))
    F = rng.random((5, 4)) / 3.0
    atomic_write(tmp_path / 'p.csv', points_csv(X, F, [1.0, 2.0, 3.0, 4.0], generations=[0, 0, 1, 1, 2]))
    table = read_csv(tmp_path / 'p.csv')
    assert np.array_equal(np.column_stack([table[n] for n in GAIN_NAMES]), X)
    assert np.array_equal(np.column_stack([table[c] for c in OBJECTIVE_COLUMNS]), F)
    assert np.array_equal(table['cost'], F @ [1.0, 2.0, 3.0, 4.0])
    assert table['generation'].tolist() == [0, 0, 1, 1, 2]


def test_gains_file_is_a_controller_parameter_file(tmp_path):
    gains = np.array([17.25, 1e-7, 3.0, 0.0, 9.999999999999998, 2.5, 3.0, 1.0 / 3.0])
    path = atomic_write(tmp_path / 'g.yaml', parameter_file({'/**/controller': gains_block(gains)}, 'a\nb'))
    block = read_param_file(path)['/**/controller']
    assert list(block) == list(GAIN_NAMES)
    assert [v[0] for v in block.values()] == gains.tolist()
    assert all(isinstance(v[0], float) for v in block.values())  # doubles for ROS, even 3.0 and 0.0


def test_run_writes_every_result_and_an_interrupted_run_resumes_to_the_same_front(tmp_path):
    full = Tuning(settings(tmp_path)).run()
    files = {p.name for p in full.run_dir.iterdir()}
    assert files == {'parameters.yaml', 'history.csv', 'evaluations.csv', 'front.csv', 'best_gains.yaml',
                     'checkpoint.npz', 'summary.json', 'report.md', 'history.png', 'front.png'}
    assert full.summary['evaluations'] == 32 and len(read_csv(full.run_dir / 'history.csv')['generation']) == 4
    assert full.summary['selection']['method'] == 'knee'

    stopped = Tuning(settings(tmp_path, run_id='stopped'))
    stopped.step()
    stopped.step()
    assert not (stopped.files.front).exists()  # no results before the end, only the checkpoint
    resumed = Tuning(settings(tmp_path, run_id='stopped'), resume=True)
    assert resumed.resumed and resumed.generation == 2
    outcome = resumed.run()
    assert np.array_equal(outcome.F, full.F) and np.array_equal(outcome.X, full.X)
    assert (outcome.run_dir / 'front.csv').read_text() == (full.run_dir / 'front.csv').read_text()
    assert (outcome.run_dir / 'evaluations.csv').read_text() == (full.run_dir / 'evaluations.csv').read_text()


def test_resume_refuses_other_settings_and_a_fresh_run_replaces_old_results_only_if_asked(tmp_path):
    first = Tuning(settings(tmp_path, run_id='r')).run()
    with pytest.raises(ValueError, match='seed = 7'):
        Tuning(settings(tmp_path, run_id='r', seed=8), resume=True)
    with pytest.raises(ValueError, match='already holds a run'):
        Tuning(settings(tmp_path, run_id='r'))
    assert (first.run_dir / 'front.csv').exists()
    fresh = Tuning(settings(tmp_path, run_id='r'), overwrite=True)
    assert not fresh.resumed and (first.run_dir / 'front.csv').exists()  # kept until a generation replaces it
    fresh.step()
    assert not (first.run_dir / 'front.csv').exists() and fresh.files.checkpoint.exists()


def test_aggregation_run_picks_its_lowest_cost_with_weighted_selection(tmp_path):
    outcome = Tuning(settings(tmp_path, algorithm='aggregate_pso', selection='weighted')).run()
    assert outcome.cost == outcome.summary['best_cost'] < outcome.summary['reference_cost']
    block = read_param_file(outcome.run_dir / 'best_gains.yaml')['/**/controller']
    assert [v[0] for v in block.values()] == outcome.gains.tolist()


@pytest.mark.parametrize('change, words', [
    ({'lower_bounds': (1.0,) * 8, 'upper_bounds': (0.5,) * 8}, 'kp_phi'),
    ({'initial_gains': (1.0,) * 7}, '7 values'),
    ({'run_id': 'a/b'}, 'plain directory'),
    ({'selection': 'best'}, "'best'"),
    ({'options': {'population_size': 8, 'iterations': 4, 'archive': 3}}, "'archive'"),
    ({'options': {'population_size': 1}}, 'population_size'),
    ({'seed': -1}, 'seed'),
])
def test_bad_settings_are_refused_naming_the_value(tmp_path, change, words):
    values = {'algorithm': 'nsbbo', 'options': dict(SMALL), 'output_dir': str(tmp_path), **change}
    with pytest.raises(ValueError, match=words):
        TuningSettings(**values)


@pytest.mark.parametrize('name', sorted(p.name for p in CONFIG.glob('paper*.yaml')))
def test_every_experiment_file_holds_valid_settings(name):
    blocks = read_param_file(CONFIG / name)
    params, scenario = load_config(CONFIG / 'quadrotor.yaml')
    assert set(blocks) <= {'/**', '/**/simulator', '/**/controller', '/**/optimiser'}
    assert set(blocks.get('/**', {})) <= set(PHYSICAL_KEYS + SCENARIO_KEYS)
    s = TuningSettings.from_parameters(blocks['/**/optimiser'], params, scenario)
    node_keys = set(OPTIMISER)
    assert set(blocks['/**/optimiser']) <= set(s.parameters()) | node_keys
    assert s.budget == (30, 1500)
