"""ROS-native use (issue 9): command-line overrides, the controller left with the chosen gains,
/diagnostics, the population as poses and markers, episodes recorded as a rosbag2 bag, --help.

Nodes run as separate processes started the way ``ros2 run`` starts them; the test talks to them
through topics and parameter services only.
"""
import subprocess
import sys

import numpy as np
import yaml
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from rcl_interfaces.srv import GetParameters
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from patience import patience
from support import QUADROTOR, experiment, model_of, start, write_params
from visualization_msgs.msg import MarkerArray

from dronetune_ros.model import GAIN_NAMES, KI_NAMES, read_param_file, rollout
from dronetune_ros.model.arrays import reference_rows
from dronetune_ros.nodes.interface import LOCKSTEP_QOS, SAMPLE_QOS, STATE
from dronetune_ros.nodes.messages import quaternions, unpack
from dronetune_ros.nodes.recording import TOPICS, WHAT
from dronetune_ros.tuning.files import read_csv

PAPER = QUADROTOR.parent / 'paper.yaml'


def test_command_line_overrides_win_over_the_optimiser_block(tmp_path):
    # paper.yaml's /**/optimiser block sets seed 1, output_dir results, the ros backend and 30 iterations
    command = [sys.executable, '-m', 'dronetune_ros.nodes.optimiser', '--ros-args', '--params-file', str(QUADROTOR),
               '--params-file', str(PAPER), '-p', 'seed:=7', '-p', f'output_dir:={tmp_path / "x"}',
               '-p', 'backend:=inprocess', '-p', 'iterations:=2', '-r', '__ns:=/cli']
    run = subprocess.run(command, capture_output=True, text=True, timeout=patience(120), cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    run_dir = tmp_path / 'x' / 'cli_aggregate_bbo_seed7'
    assert (run_dir / 'summary.json').exists()
    block = read_param_file(run_dir / 'parameters.yaml')['/**/optimiser']
    assert (block['seed'], block['iterations'], block['backend']) == (7, 2, 'inprocess')


def test_after_a_tuning_the_controller_holds_the_chosen_gains_and_diagnostics_showed_it(tmp_path, processes, probe):
    exp = experiment(tmp_path, 'native', 3, simulator={'realtime_factor': 4.0},
                     optimiser={'output_dir': str(tmp_path / 'out')})
    p = probe('/native')
    statuses = []
    p.node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: statuses.extend(m.status), 10)
    procs = {node: start(processes, tmp_path, node, [QUADROTOR, exp], '/native')[0]
             for node in ('simulator', 'controller', 'optimiser')}
    p.spin_until(lambda: procs['optimiser'].poll() is not None, 120, 'the tuning to end')
    assert procs['optimiser'].returncode == 0, (tmp_path / 'optimiser.log').read_text()
    best = read_param_file(tmp_path / 'out' / 'native_nsbbo_seed3' / 'best_gains.yaml')['/**/controller']
    get = p.node.create_client(GetParameters, 'controller/get_parameters')
    reply = p.call(get, GetParameters.Request(names=[*GAIN_NAMES, *KI_NAMES]))
    held = {n: list(v.double_array_value) for n, v in zip([*GAIN_NAMES, *KI_NAMES], reply.values)}
    assert {n: held[n] for n in GAIN_NAMES} == best and all(held[n] == [0.0] for n in KI_NAMES)
    mine = [s for s in statuses if s.name == '/native/optimiser']
    p.spin_until(lambda: any(s.message.startswith('done') for s in statuses if s.name == '/native/optimiser'), 10,
                 "the optimiser's last status")   # sent before it ended; our callback may not have run yet
    running = [{kv.key: kv.value for kv in s.values} for s in mine if s.message.startswith('running')]
    assert running and {'generation', 'evaluations', 'hypervolume', 'eta'} <= set(running[-1])
    assert any(s.name == '/native/simulator' and 'steps_per_s' in {kv.key for kv in s.values} for s in statuses)


def test_the_population_is_published_as_poses_and_markers_of_the_models_states(tmp_path, processes, probe):
    files = [QUADROTOR, write_params(tmp_path / 'p.yaml', {
        '/**': {'duration': 2.0}, '/**/simulator': {'batch_size': 5, 'realtime_factor': 1.0},
        '/**/controller': {'batch_size': 5, 'kp_z': [0.5, 1.0, 1.5, 2.0, 2.5]}})]
    params, scenario = model_of(*files)
    for node in ('simulator', 'controller'):
        start(processes, tmp_path, node, files, '/rviz')
    p = probe('/rviz')
    poses, markers, samples, states, clocks, root_clocks = [], [], [], {}, [], []
    p.node.create_subscription(PoseArray, 'simulator/poses', poses.append, SAMPLE_QOS)
    p.node.create_subscription(MarkerArray, 'simulator/markers', markers.append, SAMPLE_QOS)
    p.node.create_subscription(Float64MultiArray, 'simulator/state_sample', samples.append, SAMPLE_QOS)
    p.node.create_subscription(Clock, 'clock', clocks.append, 10)
    p.node.create_subscription(Clock, '/clock', root_clocks.append, 10)

    def keep(msg):
        (_, step), x = unpack(msg, STATE)
        states[int(step)] = x.copy()
    p.node.create_subscription(Float64MultiArray, 'simulator/state', keep, LOCKSTEP_QOS)
    reset = p.node.create_client(Trigger, 'simulator/reset')
    p.spin_until(reset.service_is_ready, 90, 'the simulator to start')   # slow under a loaded machine
    p.spin_until(lambda: p.call(reset, Trigger.Request()).success, 60, 'an episode to start')
    p.spin_until(lambda: len(poses) >= 5 and len(markers) >= 5 and samples and clocks, 30, 'displays')

    def stamped_step(msg):
        return round((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9) / scenario.dt)
    # The probe's copy of the lockstep topic may miss a state under load (keep-last history): compare
    # the poses whose state it has, at least three.
    p.spin_until(lambda: sum(stamped_step(m) in states for m in poses[1:]) >= 3, 10, 'states of three poses')
    compared = [m for m in poses[1:] if stamped_step(m) in states][:3]
    for msg in compared:
        assert msg.header.frame_id == 'odom' and len(msg.poses) == 5
        x = states[stamped_step(msg)]
        got = np.array([[q.position.x, q.position.y, q.position.z, q.orientation.w, q.orientation.x,
                         q.orientation.y, q.orientation.z] for q in msg.poses])
        assert np.array_equal(got[:, :3], x[:, :3]) and np.allclose(got[:, 3:], quaternions(x[:, 6:9]), atol=1e-15)
    last = markers[-1].markers
    assert len(last) == 5 and {m.header.frame_id for m in last} == {'odom'}
    assert all(0.0 <= m.color.r <= 1.0 and m.color.a > 0 for m in last)
    assert unpack(samples[-1], STATE, 5)[1].shape == (5, STATE.width)
    assert not root_clocks  # in a namespace the tuning keeps its own clock


def test_record_writes_a_rosbag2_bag_of_each_generations_best_episode(tmp_path):
    from rosbags.highlevel import AnyReader

    from dronetune_ros.cli import main
    exp = write_params(tmp_path / 'rec.yaml', {
        '/**': {'duration': 0.5},
        '/**/optimiser': {'algorithm': 'aggregate_bbo', 'population_size': 6, 'iterations': 3, 'seed': 4}})
    out = tmp_path / 'out'
    assert main(['tune', '--backend', 'inprocess', '--params-file', str(exp), '--out', str(out), '--record']) == 0
    run_dir = out / 'aggregate_bbo_seed4'
    bag = run_dir / 'episodes'
    params, scenario = model_of(QUADROTOR, exp)
    table = read_csv(run_dir / 'evaluations.csv')
    X = np.column_stack([table[n] for n in GAIN_NAMES])
    best = [X[table['generation'] == g][np.argmin(table['cost'][table['generation'] == g])] for g in range(3)]
    want = rollout(np.array(best), params, scenario, traces=True).traces
    with AnyReader([bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {'/' + topic: 3 * (scenario.steps + (0 if key == 'command' else 1))
                          for key, (topic, _) in TOPICS.items()}
        assert {c.msgtype for c in reader.connections if c.topic == '/simulator/odom'} == {'nav_msgs/msg/Odometry'}
        state = [c for c in reader.connections if c.topic == '/simulator/state']
        for number, (connection, stamp, raw) in enumerate(reader.messages(connections=state)):
            if number == (scenario.steps + 1) + 10:  # generation 1, step 10
                msg = reader.deserialize(raw, connection.msgtype)
                assert list(msg.data[:2]) == [1.0, 10.0]
                assert np.array_equal(msg.data[2:14], want.states[1, 10])
                assert np.array_equal(msg.data[14:], reference_rows(scenario.reference))
                assert stamp == round(((scenario.steps + 1) + 10) * scenario.dt * 1e9)
                break
        else:
            pytest.fail('the state of generation 1, step 10 is missing')
    assert 'the episode the run flew' in yaml.safe_load((bag / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']['custom_data'][WHAT]


def test_a_recording_of_a_robust_run_says_it_is_a_replay_in_the_base_scenario(tmp_path):
    """With a scenario set the bag cannot hold the episodes the run flew: its metadata and the log say so."""
    from dronetune_ros.cli import main
    exp = write_params(tmp_path / 'rec.yaml', {
        '/**': {'duration': 0.5, 'scenarios': {'n_scenarios': 3, 'seed': 2, 'mass': [0.9, 1.1]}},
        '/**/optimiser': {'algorithm': 'aggregate_bbo', 'population_size': 4, 'iterations': 2, 'seed': 4}})
    out = tmp_path / 'out'
    assert main(['tune', '--backend', 'inprocess', '--params-file', str(exp), '--out', str(out), '--record']) == 0
    meta = yaml.safe_load((out / 'aggregate_bbo_seed4' / 'episodes' / 'metadata.yaml').read_text())
    what = meta['rosbag2_bagfile_information']['custom_data'][WHAT]
    assert 'flown again on the model in the base scenario, not the episodes the run flew (3 scenarios' in what
    log = (out / 'logs' / 'root' / 'optimiser.log').read_text()
    assert 'WARN' in log and 'not the episodes the run flew' in log, log


@pytest.mark.parametrize('node', ['simulator', 'controller', 'optimiser'])
def test_node_executables_answer_help_with_their_parameters(node):
    run = subprocess.run([sys.executable, '-m', f'dronetune_ros.nodes.{node}', '--help'], capture_output=True,
                         text=True, timeout=patience(60))
    assert run.returncode == 0 and f'ros2 run dronetune_ros {node}' in run.stdout
    expected = {'simulator': 'command_timeout', 'controller': 'kp_phi', 'optimiser': 'episode_timeout'}[node]
    assert expected in run.stdout and 'mass' in run.stdout
