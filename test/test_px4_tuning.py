"""A tuning of the px4 family as a user runs it: ``dronetune tune`` writes the QGroundControl file of the
chosen gains, which ``simulate`` and ``validate`` fly as the tuning did; a stopped run resumes to the
uninterrupted result; what the family cannot do yet is refused in one line before anything runs."""
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from dronetune_ros.controllers.px4 import parameters as px4p
from dronetune_ros.controllers.px4.tuning import TUNED, TUNING
from dronetune_ros.paramfiles import qgc
from dronetune_ros.tuning.settings import TuningSettings
from dronetune_ros.tuning.tuning import Tuning
from support import patience

CONFIG = Path(__file__).resolve().parents[1] / 'config'
QUADROTOR = CONFIG / 'quadrotor.yaml'
#: The x500 with PX4's cascade in the paper's upset, 2 s, a small budget.
MODEL = {'vehicle': 'x500', 'controller': 'px4', 'rotor_model': True, 'torque_input': 'body', 'dt': 0.004,
         'duration': 2.0}
OPTIMISER = {'algorithm': 'aggregate_bbo', 'population_size': 8, 'iterations': 3, 'seed': 3, 'selection': 'weighted'}


def _experiment(tmp_path, model=None, optimiser=None, name='px4.yaml', batch=None) -> Path:
    path = tmp_path / name
    blocks = {'/**': {'ros__parameters': {**MODEL, **(model or {})}},
              '/**/optimiser': {'ros__parameters': {**OPTIMISER, **(optimiser or {})}}}
    if batch:
        blocks.update({f'/**/{node}': {'ros__parameters': {'batch_size': batch}} for node in ('simulator', 'controller')})
    path.write_text(yaml.safe_dump(blocks))
    return path


def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', *map(str, args)], capture_output=True, text=True,
                          timeout=patience(timeout))


def test_a_tuning_writes_the_params_file_that_flies_its_chosen_numbers(tmp_path):
    exp, out = _experiment(tmp_path), tmp_path / 'out'
    run = _cli('tune', '--params-file', exp, '--out', out, '--backend', 'inprocess')
    assert run.returncode == 0, run.stderr
    run_dir = out / 'aggregate_bbo_seed3'
    summary = json.loads((run_dir / 'summary.json').read_text())
    assert summary['controller'] == 'px4' and summary['gains_file'] == 'best_gains.params'
    assert f'(PX4 defaults {summary["reference_cost"]:.6g}); gains in {run_dir}/best_gains.params' in run.stdout
    chosen = summary['selection']
    assert list(chosen['gains']) == list(TUNED)
    params = qgc.read(run_dir / 'best_gains.params')
    assert params == {name: qgc.float32(v) for name, v in chosen['gains'].items()}   # only the tuned ones
    lower, upper = TUNING.bounds(TUNED)
    assert all(lo <= params[n] <= hi for n, lo, hi in zip(TUNED, lower, upper))
    # the file is what the tuning flew: simulate gives its objectives bit for bit, and PX4's defaults the reference
    flown = _cli('simulate', '--params-file', exp, '--gains', run_dir / 'best_gains.params', '--json')
    assert json.loads(flown.stdout)['objectives'] == chosen['objectives'], flown.stderr
    default = json.loads(_cli('simulate', '--params-file', exp, '--gains', 'default', '--json').stdout)
    assert default['objectives'] == summary['reference_point']
    assert chosen['cost'] <= summary['reference_cost']   # PX4's defaults seed the run, the lowest cost is chosen
    report = (run_dir / 'report.md').read_text()
    assert '| | chosen | PX4 defaults |' in report and '| MC_ROLLRATE_P |' in report
    recorded = yaml.safe_load((run_dir / 'parameters.yaml').read_text())
    assert recorded['/**']['ros__parameters']['controller'] == 'px4'
    assert recorded['/**/optimiser']['ros__parameters']['tuned'] == list(TUNED)
    # validate compares "the gains on my vehicle now" with the tuned file on one set (and the node's file alike)
    checked = _cli('validate', '--params-file', exp, '--gains', 'default', '--gains', run_dir / 'best_gains.params',
                   '--gains', run_dir / 'best_gains.yaml', '--json')
    assert checked.returncode == 0, checked.stderr
    default_row, tuned_row, node_row = json.loads(checked.stdout)['results']
    assert node_row['cost'] == tuned_row['cost'] and node_row['objectives'] == tuned_row['objectives']
    assert tuned_row['cost']['mean'] == pytest.approx(chosen['cost'], rel=1e-12)
    assert default_row['cost']['mean'] == pytest.approx(summary['reference_cost'], rel=1e-12)
    # the margins of each loop, in the file's header, the run's summary and validate's figures alike
    assert tuned_row['margins'] == summary['margins'] and tuned_row['margins']['roll']['rate']['phase_margin_deg'] > 0
    rate = summary['margins']['roll']['rate']
    assert (f'#   roll rate: gain margin {rate["gain_margin_db"]:.3g} dB at {rate["phase_crossover_rad_s"]:.3g} rad/s'
            in (run_dir / 'best_gains.params').read_text())
    table = _cli('validate', '--params-file', exp, '--gains', 'default').stdout
    assert '| saturation | PM rate roll | pitch | yaw | PM attitude roll | pitch | yaw |' in table, table


def test_a_stopped_px4_tuning_resumes_to_the_uninterrupted_result(tmp_path):
    def settings(out):
        s = TuningSettings.from_files([_experiment(tmp_path, optimiser={'iterations': 4,
                                                                        'tuned': ['MC_ROLLRATE_P', 'MC_ROLL_P']})],
                                      output_dir=str(out))
        return s
    whole = Tuning(settings(tmp_path / 'whole')).run()
    stopped = Tuning(settings(tmp_path / 'stopped'))
    assert stopped.run(should_stop=lambda: stopped.generation >= 2) is None
    resumed = Tuning(settings(tmp_path / 'stopped'), resume=True)
    assert resumed.generation == 2
    outcome = resumed.run()
    assert np.array_equal(outcome.X, whole.X) and np.array_equal(outcome.F, whole.F)
    assert (tmp_path / 'stopped' / resumed.settings.run_id / 'evaluations.csv').read_bytes() == \
        (tmp_path / 'whole' / whole.run_dir.name / 'evaluations.csv').read_bytes()
    # another choice of tuned parameters is another run: the checkpoint refuses it by name
    other = replace(settings(tmp_path / 'stopped'), tuned=('MC_ROLLRATE_P', 'MC_PITCH_P'))
    with pytest.raises(ValueError, match="written with tuned = \\['MC_ROLLRATE_P', 'MC_ROLL_P'\\]"):
        Tuning(other, resume=True)


def test_the_search_box_and_seed_come_from_pxs_ranges_and_the_vehicles_defaults(tmp_path):
    s = TuningSettings.from_files([_experiment(tmp_path, optimiser={'tuned': ['MPC_THR_HOVER', 'MC_YAWRATE_I']})])
    assert s.variables == ('MPC_THR_HOVER', 'MC_YAWRATE_I')
    assert s.lower_bounds == (0.1, 0.0) and s.upper_bounds == (0.8, 0.5)   # PX4's range; ours where PX4 has no max
    hover = px4p.defaults(s.params)[px4p.NAMES.index('MPC_THR_HOVER')]
    assert s.initial_gains == (hover, qgc.float32(0.1)) and 0.7 < hover < 0.8   # the x500 hovers at 0.76


def test_a_px4_tuning_through_the_nodes_equals_the_one_in_process(tmp_path):
    exp = _experiment(tmp_path, optimiser={'tuned': ['MC_ROLLRATE_P', 'MC_PITCHRATE_P', 'MC_ROLL_P', 'MPC_Z_P']},
                      batch=5)
    runs = {}
    for backend in ('ros', 'inprocess'):
        run = _cli('tune', '--params-file', exp, '--out', tmp_path / backend, '--backend', backend, timeout=300)
        assert run.returncode == 0, run.stderr
        runs[backend] = tmp_path / backend / 'aggregate_bbo_seed3'
    for name in ('evaluations.csv', 'front.csv', 'best_gains.params'):
        assert (runs['ros'] / name).read_bytes() == (runs['inprocess'] / name).read_bytes(), name
    assert json.loads((runs['ros'] / 'summary.json').read_text())['evaluator']['backend'] == 'ros'


def test_the_px4_controller_node_takes_pxs_parameters_by_name_within_pxs_ranges(tmp_path, processes, probe):
    from rcl_interfaces.srv import GetParameters, SetParameters
    from rclpy.parameter import Parameter
    from support import start
    exp = _experiment(tmp_path, batch=3)
    run = _cli('tune', '--params-file', exp, '--out', tmp_path / 'out', '--backend', 'inprocess')
    assert run.returncode == 0, run.stderr
    run_dir = tmp_path / 'out' / 'aggregate_bbo_seed3'
    chosen = json.loads((run_dir / 'summary.json').read_text())['selection']['gains']
    start(processes, tmp_path, 'controller', [QUADROTOR, exp, run_dir / 'best_gains.yaml'], '/px4_node')
    p = probe('/px4_node')
    set_ = p.node.create_client(SetParameters, 'controller/set_parameters')
    get = p.node.create_client(GetParameters, 'controller/get_parameters')
    got = p.call(get, GetParameters.Request(names=list(chosen)))   # the run's best_gains.yaml loads into the node
    assert [v.double_array_value[0] for v in got.values] == [qgc.float32(v) for v in chosen.values()]
    answer = p.call(set_, SetParameters.Request(parameters=[Parameter('MC_ROLLRATE_P', value=[0.12]).to_parameter_msg()]))
    assert answer.results[0].successful, answer.results[0].reason
    for values, words in (([0.9], 'MC_ROLLRATE_P[0] must be >= 0.01 and <= 0.5, got 0.9'),
                          ([0.1, 0.2], 'MC_ROLLRATE_P has 2 values; expected 1 (all drones) or 3 (one per drone)')):
        answer = p.call(set_, SetParameters.Request(parameters=[Parameter('MC_ROLLRATE_P', value=values).to_parameter_msg()]))
        assert not answer.results[0].successful and words in answer.results[0].reason, answer.results[0].reason
    got = p.call(get, GetParameters.Request(names=['MC_ROLLRATE_P', 'MPC_THR_HOVER', 'gains_id']))
    assert list(got.values[0].double_array_value) == [0.12] and got.values[2].double_value == 0.0
    assert 0.7 < got.values[1].double_array_value[0] < 0.8   # the x500's hover thrust, PX4's estimate stands for
    answer = p.call(set_, SetParameters.Request(parameters=[Parameter('kp_phi', value=[1.0]).to_parameter_msg()]))
    assert not answer.results[0].successful   # Luukkonen's gains are not this controller's


@pytest.mark.parametrize('model, optimiser, backend, named', [
    ({}, {'tuned': ['MC_ROLLRATE_P', 'MC_ROLLRATE_Q']}, 'inprocess', "tuned: 'MC_ROLLRATE_Q' is not a parameter of "
                                                                   'the px4 family'),
    ({}, {'tuned': ['MC_ROLLRATE_P', 'MC_ROLLRATE_P']}, 'inprocess', "tuned: 'MC_ROLLRATE_P' is given twice"),
    ({}, {'tuned': 'MC_ROLLRATE_P'}, 'inprocess', "parameter 'tuned' must be a list of strings, got 'MC_ROLLRATE_P'"),
    ({}, {'tune_integral': True}, 'inprocess', "tune_integral is the luukkonen law's"),
    ({}, {'lower_bounds': [0.0] * 3}, 'inprocess', 'lower_bounds must be 14 finite numbers (MC_ROLLRATE_P, '),
    ({'controller': 'luukkonen'}, {'tuned': ['MC_ROLLRATE_P']}, 'inprocess', "unknown parameter 'tuned' for node "
                                                                           'optimiser'),
    ({'controller': 'px5'}, {}, 'inprocess', "controller must be one of luukkonen, px4, ardupilot, se3, got 'px5'"),
])
def test_what_a_px4_tuning_cannot_be_is_refused_in_one_line_before_it_starts(tmp_path, model, optimiser, backend,
                                                                            named):
    exp, out = _experiment(tmp_path, model, optimiser), tmp_path / 'out'
    run = _cli('tune', '--params-file', exp, '--out', out, '--backend', backend)
    assert run.returncode == 2 and named in run.stderr, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and not out.exists() or not any(out.iterdir())


def test_validate_names_a_gain_set_px4_cannot_fly(tmp_path):
    exp = _experiment(tmp_path)
    log = Path(__file__).resolve().parent / 'data' / 'px4_ulog' / 'sample_log_small.ulg'
    run = _cli('validate', '--params-file', exp, '--gains', log, '--json')   # a flight log's gains fly
    assert run.returncode == 0 and json.loads(run.stdout)['gains'] == str(log), run.stderr
    run = _cli('validate', '--params-file', exp, '--gains', 'default', '--plant', 'rotorpy', '--json')
    assert run.returncode == 0 and abs(json.loads(run.stdout)['difference']['cost']) < 0.05, run.stderr
    run = _cli('validate', '--params-file', exp, '--gains', 'conventional')
    assert run.returncode == 2 and "a gain set of the px4 family is 'default', NAME=VALUE pairs, or a QGroundControl .params file, " \
        'a PX4 log' in run.stderr, run.stderr
    bad = qgc.write(tmp_path / 'bad.params', {'MC_ROLLRATE_P': 0.9})
    run = _cli('validate', '--params-file', exp, '--gains', bad)
    assert run.returncode == 2 and 'MC_ROLLRATE_P must be >= 0.01 and <= 0.5, got 0.899999976158142' in run.stderr, \
        run.stderr


def test_bench_stacks_tunes_holds_out_and_times_the_px4_family(tmp_path):
    tuning = _experiment(tmp_path, {'scenarios': {'seed': 1, 'n_scenarios': 2, 'wind_speed': [0.0, 2.0],
                                                  'measurement_delay': [1, 2]}}, name='set.yaml')
    holdout = tmp_path / 'holdout.yaml'
    holdout.write_text(yaml.safe_dump({'/**': {'ros__parameters': {**MODEL, 'scenarios': {
        'seed': 2, 'n_scenarios': 3, 'wind_speed': [0.0, 3.0], 'measurement_delay': [1, 3]}}}}))
    run = _cli('bench', 'stacks', '--json', '--families', 'px4', '--px4-params-file', tuning, '--px4-holdout', holdout,
               '--out', tmp_path / 'out', '--repeats', '1', timeout=300)
    assert run.returncode == 0, run.stderr
    r = json.loads(run.stdout)
    p = r['px4']
    assert r['ardupilot'] is None and r['episodes_per_s_ratio_px4'] == p['speed']['ratio'] > 0
    assert Path(p['params_file']).parent.parent == tmp_path / 'out' / 'px4'
    assert p['episodes'] == 3 and 0 <= p['success_rate'] <= 1 and 0 <= p['default_success_rate'] <= 1
    assert p['cost_ratio_default'] == p['cost_mean'] / p['default_cost_mean']
    assert p['margin_conditions']['delay_steps'] == 3 and p['min_phase_margin_deg'] is not None
    summary = json.loads((Path(p['params_file']).parent / 'summary.json').read_text())
    assert qgc.read(p['params_file']) == {n: qgc.float32(v) for n, v in summary['selection']['gains'].items()}
    assert p['speed']['episodes'] == 20 * 2
    # a held-out set of another family is refused in one line
    holdout.write_text(yaml.safe_dump({'/**': {'ros__parameters': {**MODEL, 'controller': 'luukkonen',
                                                                   'scenarios': {'n_scenarios': 3}}}}))
    run = _cli('bench', 'stacks', '--families', 'px4', '--px4-params-file', tuning, '--px4-holdout', holdout, '--out',
               tmp_path / 'out')
    assert run.returncode == 2 and 'the held-out set must fly the px4 family' in run.stderr, run.stderr


def test_a_px4_run_records_each_generations_best_episode_flown_by_pxs_cascade(tmp_path):
    from rosbags.highlevel import AnyReader

    from dronetune_ros.controllers.px4.rollout import rollout
    from dronetune_ros.model import load_config
    from dronetune_ros.tuning.files import read_csv
    exp = _experiment(tmp_path, optimiser={'tuned': ['MC_ROLLRATE_P', 'MC_ROLL_P'], 'iterations': 2})
    run = _cli('tune', '--params-file', exp, '--out', tmp_path / 'out', '--backend', 'inprocess', '--record')
    assert run.returncode == 0, run.stderr
    run_dir = tmp_path / 'out' / 'aggregate_bbo_seed3'
    table = read_csv(run_dir / 'evaluations.csv')
    X = np.column_stack([table[n] for n in ('MC_ROLLRATE_P', 'MC_ROLL_P')])
    best = [X[table['generation'] == g][np.argmin(table['cost'][table['generation'] == g])] for g in range(2)]
    params, scenario = load_config(exp)
    want = rollout(TUNING.full(np.array(best), ('MC_ROLLRATE_P', 'MC_ROLL_P'), params), params, scenario, traces=True).traces
    with AnyReader([run_dir / 'episodes']) as reader:
        state = [c for c in reader.connections if c.topic == '/simulator/state']
        for number, (connection, _, raw) in enumerate(reader.messages(connections=state)):
            if number == (scenario.steps + 1) + 10:   # generation 1, step 10
                msg = reader.deserialize(raw, connection.msgtype)
                assert list(msg.data[:2]) == [1.0, 10.0] and np.array_equal(msg.data[2:14], want.states[1, 10])
                break
        else:
            raise AssertionError('the bag has fewer states than two episodes')
