"""The three nodes as separate processes over DDS: lockstep, parameters, faults, signals, the CLI.

Each test runs its nodes in a namespace of its own; every process is ended by pid (the
``processes`` fixture), and the CLI tests check that ``dronetune tune`` left none of its nodes.
"""
import json
import math
import signal
import time

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rcl_interfaces.srv import GetParameters, SetParameters, SetParametersAtomically
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from patience import patience
from support import (QUADROTOR, expected_run, experiment, leftovers, log_has, model_of, objectives, start, wait_for,
                     write_params)

from dronetune_ros.model import (CONVENTIONAL_GAINS, GAIN_LOWER, GAIN_NAMES, GAIN_UPPER, BatchController, QuadrotorParams,
                                 Scenario, rollout)
from dronetune_ros.model.arrays import reference_rows
from dronetune_ros.nodes.interface import COMMAND, LOCKSTEP_QOS, RESULT, RESULT_QOS, STATE
from dronetune_ros.nodes.messages import pack, result_fields, unpack
from dronetune_ros.nodes.processes import node_command
from dronetune_ros.nodes.ros_evaluator import RosEvaluator, ros_backend
from dronetune_ros.nodes.runtime import Spinner
from dronetune_ros.tuning.files import gains_block


def _start_episode(p, reset, refused_with=None):
    """Reset until the simulator (past its namespace check) starts an episode; returns its id."""
    deadline = time.monotonic() + patience(30)
    while not (answer := p.call(reset, Trigger.Request())).success:
        assert time.monotonic() < deadline, answer.message
        if refused_with is not None and not answer.message.startswith('starting'):
            assert refused_with in answer.message
        time.sleep(0.1)
    return float(answer.message)


def test_lockstep_by_hand_ignores_stale_commands_and_reproduces_the_model(tmp_path, processes, probe):
    files = [QUADROTOR, write_params(tmp_path / 'p.yaml', {
        '/**': {'duration': 0.2}, '/**/simulator': {'batch_size': 3, 'inspect_drone': 1}})]
    params, scenario = model_of(*files)
    start(processes, tmp_path, 'simulator', files, '/by_hand')
    p = probe('/by_hand')
    states, clocks, odoms, results = [], [], [], []
    p.node.create_subscription(Float64MultiArray, 'simulator/state', states.append, LOCKSTEP_QOS)
    p.node.create_subscription(Clock, 'clock', clocks.append, 10)  # the tuning's own clock, /by_hand/clock
    p.node.create_subscription(Odometry, 'simulator/odom', odoms.append, 10)
    p.node.create_subscription(Float64MultiArray, 'simulator/episode_result', results.append, RESULT_QOS)
    reset = p.node.create_client(Trigger, 'simulator/reset')
    get = p.node.create_client(GetParameters, 'simulator/get_parameters')
    simulator_id = p.call(get, GetParameters.Request(names=['instance_id'])).values[0].double_value
    p.spin_until(lambda: not p.call(reset, Trigger.Request()).message.startswith('starting'), 30, 'the namespace check')
    refused = p.call(reset, Trigger.Request())
    assert not refused.success and 'no controller' in refused.message

    commands = p.node.create_publisher(Float64MultiArray, 'controller/command', LOCKSTEP_QOS)
    p.spin_until(lambda: commands.get_subscription_count() > 0, what='the simulator to see our commands')
    started = _start_episode(p, reset)
    assert started >= 1 and started == int(started)
    gains = np.array([CONVENTIONAL_GAINS, CONVENTIONAL_GAINS * 1.5, CONVENTIONAL_GAINS * 0.7])
    law = BatchController(params, scenario, gains)
    garbage = np.full((3, 4), np.nan)
    me, gain_set = 77.0, 5.0  # this test's controller id and gain set
    answered, last = 0, None
    while answered < scenario.steps:
        p.spin_until(lambda: states, what=f'state {answered}')
        (episode, step), x = unpack(states.pop(0), STATE, 3)
        x, setpoints = x[:, :12], x[:, 12:]
        assert np.array_equal(setpoints, np.tile(reference_rows(scenario.reference), (3, 1)))
        if step < answered:
            continue  # a state sent again while we were slow
        assert episode == started
        if step == 5:
            busy = p.call(reset, Trigger.Request())
            assert not busy.success and f'episode {started:.0f} is running' in busy.message
        commands.publish(pack(COMMAND, [episode, step - 1, me, gain_set], garbage))  # stale: an earlier step
        commands.publish(pack(COMMAND, [episode + 1, step, 9.0, 9.0], garbage))       # stale: another episode
        commands.publish(pack(COMMAND, [episode, step, me, gain_set], law.compute(x)))
        answered, last = answered + 1, x
    p.spin_until(lambda: results, what='the episode result')
    header, values = unpack(results[-1], RESULT, 3)
    metrics, _, diverged, _ = result_fields(values)
    expected = rollout(gains, params, scenario)
    assert header.tolist() == [started, simulator_id, me, gain_set]
    assert np.array_equal(metrics[:, 0], expected.objectives)  # bit for bit, stale NaNs never applied
    assert np.array_equal(diverged, expected.diverged)
    p.spin_until(lambda: clocks and odoms, what='clock and odometry')
    assert clocks[-1].clock.sec * 10**9 + clocks[-1].clock.nanosec == (scenario.steps - 1) * 10_000_000
    position = odoms[-1].pose.pose.position
    assert (position.x, position.y, position.z) == tuple(last[1, :3])

    # A second controller answering the same episode aborts it: no result row may mix two controllers.
    states.clear()
    second = _start_episode(p, reset)
    results.clear()
    p.spin_until(lambda: states, what='the first state of the second episode')
    (episode, step), x = unpack(states[0], STATE, 3)
    commands.publish(pack(COMMAND, [episode, step, me, gain_set], law.compute(x[:, :12])))
    commands.publish(pack(COMMAND, [episode, step, me + 1, gain_set], law.compute(x[:, :12])))
    p.spin_until(lambda: results, what='the aborted episode')
    header, values = unpack(results[-1], RESULT)
    assert header[0] == second and values.shape == (0, RESULT.width)


def test_controller_loads_best_gains_and_refuses_bad_ones_keeping_the_old(tmp_path, processes, probe):
    chosen = np.array([12.5, 3.0, 7.25, 2.0, 9.0, 1.0, 2.75, 0.5])
    best = write_params(tmp_path / 'best_gains.yaml', {'/**/controller': gains_block(chosen)})
    files = [QUADROTOR, write_params(tmp_path / 'n.yaml', {'/**/controller': {'batch_size': 3}}), best]
    params, scenario = model_of(*files)
    start(processes, tmp_path, 'controller', files, '/gains')
    p = probe('/gains')
    get = p.node.create_client(GetParameters, 'controller/get_parameters')
    set_one = p.node.create_client(SetParameters, 'controller/set_parameters')
    set_all = p.node.create_client(SetParametersAtomically, 'controller/set_parameters_atomically')

    def current():
        reply = p.call(get, GetParameters.Request(names=list(GAIN_NAMES)))
        return [list(v.double_array_value) for v in reply.values]
    assert current() == [[g] for g in chosen]
    for value, words in (([-1.0], 'kp_phi[0] = -1.0'), ([math.nan], 'kp_phi[0] = nan'), ([1.0, 2.0], '2 values')):
        reply = p.call(set_one, SetParameters.Request(parameters=[Parameter('kp_phi', value=value).to_parameter_msg()]))
        assert not reply.results[0].successful and words in reply.results[0].reason
    reply = p.call(set_all, SetParametersAtomically.Request(parameters=[
        Parameter('kd_z', value=[1.0]).to_parameter_msg(), Parameter('kp_z', value=[-0.5]).to_parameter_msg()]))
    assert not reply.result.successful and 'kp_z[0] = -0.5' in reply.result.reason
    assert current() == [[g] for g in chosen]  # nothing of a refused set applies

    reply = p.call(set_one, SetParameters.Request(parameters=[Parameter('kp_z', value=[1.0, 2.0, 3.0]).to_parameter_msg()]))
    assert reply.results[0].successful
    per_drone = np.repeat(chosen[None, :], 3, axis=0)
    per_drone[:, 6] = [1.0, 2.0, 3.0]
    got = []
    p.node.create_subscription(Float64MultiArray, 'controller/command', got.append, LOCKSTEP_QOS)
    states = p.node.create_publisher(Float64MultiArray, 'simulator/state', LOCKSTEP_QOS)
    p.spin_until(lambda: states.get_subscription_count() > 0, what='the controller to subscribe')
    x = np.repeat(scenario.initial_state()[None, :], 3, axis=0) + np.linspace(0.0, 0.1, 36).reshape(3, 12)
    # sent again until answered: the controller says nothing while it checks its namespace
    batch = np.hstack([x, np.tile(reference_rows(scenario.reference), (3, 1))])  # measured states, then references
    p.spin_until(lambda: got or states.publish(pack(STATE, [9, 0], batch)), what='a command')
    header, command = unpack(got[0], COMMAND, 3)
    controller_id = p.call(get, GetParameters.Request(names=['instance_id'])).values[0].double_value
    assert header.tolist() == [9.0, 0.0, controller_id, 0.0]  # gains set by hand: gain set 0
    assert np.array_equal(command, BatchController(params, scenario, per_drone).compute(x))


@pytest.mark.parametrize('node, blocks, words', [
    ('simulator', {'/**': {'mas': 0.4}}, "unknown parameter 'mas'"),
    ('simulator', {'/**': {'mass': -1.0}}, 'mass must be a finite number > 0'),
    ('controller', {'/**': {'dt': 1}}, "parameter 'dt' must be a double"),
    ('controller', {'/**/controller': {'kp_phi': [-1.0]}}, 'kp_phi[0] = -1.0'),
    ('optimiser', {'/**/optimiser': {'algorithm': 'nsbbo', 'w': 0.5}}, "unknown parameter 'w'"),
    ('optimiser', {'/**/optimiser': {'population_size': 1}}, "'population_size' must be >= 2"),
    ('simulator', '/**:\n  ros__parameters:\n    mass: [0.4\n', 'parse'),
])
def test_a_malformed_parameter_file_stops_the_node_naming_the_key(tmp_path, processes, node, blocks, words):
    path = tmp_path / 'bad.yaml'
    if isinstance(blocks, str):
        path.write_text(blocks)
    else:
        write_params(path, blocks)
    proc = processes.start(node_command(node, [QUADROTOR, path], '/bad'))
    _, err = proc.communicate(timeout=patience(60))
    assert proc.returncode == 2
    assert words in err and f'{node}: error' in err and 'Traceback' not in err


def test_two_tunings_in_two_namespaces_match_the_inprocess_path(tmp_path, processes):
    runs = {ns: (experiment(tmp_path, ns, seed), tmp_path / ns) for ns, seed in (('w0', 1), ('w1', 2))}
    tunes = [processes.python('-m', 'dronetune_ros.cli', 'tune', '--params-file', str(exp), '--out', str(out),
                              '--namespace', f'/{ns}') for ns, (exp, out) in runs.items()]
    inprocess = processes.python('-m', 'dronetune_ros.cli', 'tune', '--params-file', str(runs['w0'][0]),
                                 '--out', str(tmp_path / 'inprocess'), '--backend', 'inprocess')
    errors = []
    for proc in [*tunes, inprocess]:
        out, err = proc.communicate(timeout=patience(120))
        assert proc.returncode == 0, err
        assert 'results: ' in out and 'Traceback' not in err
        errors.append(err)
    assert '3/3 generations, 30/30 evaluations' in errors[0]  # the progress bar
    for ns, seed in (('w0', 1), ('w1', 2)):
        exp, out = runs[ns]
        want = expected_run(exp, tmp_path / f'expected_{ns}')
        got = out / f'{ns}_nsbbo_seed{seed}'
        assert np.max(np.abs(objectives(got) - objectives(want.run_dir))) <= 1e-12
        assert (got / 'front.csv').read_text() == (want.run_dir / 'front.csv').read_text()
        summary = (got / 'summary.json').read_text()
        assert '"backend": "ros"' in summary and '"episodes": 9' in summary  # 3 batches of <= 4, 3 generations
    assert (tmp_path / 'inprocess' / 'nsbbo_seed1' / 'front.csv').read_text() == \
        (runs['w0'][1] / 'w0_nsbbo_seed1' / 'front.csv').read_text()
    assert not leftovers(tmp_path)


def _killed_mid_episode(tmp_path, processes, probe, ns, optimiser):
    """Start the three nodes (episodes slowed down to 0.5 s) and SIGKILL the controller mid-episode."""
    exp = experiment(tmp_path, ns, 3, simulator={'command_timeout': 0.5, 'realtime_factor': 2.0},
                     optimiser={'output_dir': str(tmp_path / 'out'), **optimiser})
    files = [QUADROTOR, exp]
    p = probe(f'/{ns}')
    states = []
    p.node.create_subscription(Float64MultiArray, 'simulator/state', states.append, LOCKSTEP_QOS)
    start(processes, tmp_path, 'simulator', files, f'/{ns}')
    controller, _ = start(processes, tmp_path, 'controller', files, f'/{ns}')
    optimiser_proc, log = start(processes, tmp_path, 'optimiser', files, f'/{ns}')
    p.spin_until(lambda: states and unpack(states[-1], STATE)[0][1] >= 10, 60, 'an episode under way')
    controller.kill()
    controller.wait()
    return exp, files, optimiser_proc, log


def test_controller_killed_mid_episode_is_retried_once_it_is_back(tmp_path, processes, probe):
    exp, files, optimiser, log = _killed_mid_episode(tmp_path, processes, probe, 'fault',
                                                     {'episode_timeout': 20.0, 'max_retries': 4})
    wait_for(log_has(tmp_path / 'simulator.log', 'aborted'), 30, 'the simulator to give up waiting')
    wait_for(log_has(log, 'retry 1 of 4'), 30, 'the optimiser to report the failed episode')
    start(processes, tmp_path, 'controller', files, '/fault')
    assert optimiser.wait(patience(60)) == 0, log.read_text()
    got = tmp_path / 'out' / 'fault_nsbbo_seed3'
    want = expected_run(exp, tmp_path / 'expected')
    assert np.array_equal(objectives(got), objectives(want.run_dir))
    assert (got / 'front.csv').read_text() == (want.run_dir / 'front.csv').read_text()
    assert not list(got.glob('.*.tmp'))


def test_controller_that_stays_away_stops_the_run_with_a_message_and_no_partial_results(tmp_path, processes, probe):
    _, _, optimiser, log = _killed_mid_episode(tmp_path, processes, probe, 'gone',
                                               {'episode_timeout': 1.5, 'max_retries': 1, 'startup_timeout': 3.0})
    assert optimiser.wait(patience(60)) == 1
    text = log.read_text()
    assert 'retry 1 of 1' in text and 'giving up after 2 attempts (max_retries 1)' in text
    assert 'Traceback' not in text
    run_dir = tmp_path / 'out' / 'gone_nsbbo_seed3'
    assert {p.name for p in run_dir.iterdir()} <= {'parameters.yaml', 'checkpoint.npz', 'history.csv'}


@pytest.mark.parametrize('signals', [
    {'simulator': signal.SIGTERM, 'controller': signal.SIGINT, 'optimiser': signal.SIGTERM},
    {'simulator': signal.SIGINT, 'controller': signal.SIGTERM, 'optimiser': signal.SIGINT},
])
def test_every_node_exits_cleanly_on_sigint_and_sigterm_mid_episode(tmp_path, processes, signals):
    exp = experiment(tmp_path, 'sig', 4, simulator={'realtime_factor': 4.0},
                     optimiser={'output_dir': str(tmp_path / 'out')})
    procs = {node: start(processes, tmp_path, node, [QUADROTOR, exp], '/sig') for node in signals}
    run_dir = tmp_path / 'out' / 'sig_nsbbo_seed4'
    wait_for(lambda: (run_dir / 'history.csv').exists(), 60, 'the first generation')
    for node, sig in signals.items():  # the next episode is under way
        procs[node][0].send_signal(sig)
    for node, (proc, log) in procs.items():
        assert proc.wait(patience(20)) == 0, log.read_text()
        assert 'Traceback' not in log.read_text()
    assert 'interrupted at generation 1: checkpoint' in procs['optimiser'][1].read_text()
    assert (run_dir / 'checkpoint.npz').exists() and not (run_dir / 'front.csv').exists()


def test_a_node_that_crashes_in_native_code_leaves_its_python_stacks_in_its_log(tmp_path, processes):
    """A SIGSEGV (seen once from the optimiser at shutdown in a suite run, not reproduced since) is
    reported with where every thread was, not just as exit status -11."""
    proc, log = start(processes, tmp_path, 'controller', [QUADROTOR], '/crash')
    wait_for(log_has(log, 'gains of candidate 0'), 60, 'the controller to start')
    proc.send_signal(signal.SIGSEGV)
    assert proc.wait(patience(20)) == -signal.SIGSEGV
    text = log.read_text()
    assert 'Fatal Python error: Segmentation fault' in text and 'Current thread' in text, text


@pytest.mark.parametrize('sig, resume', [(signal.SIGINT, True), (signal.SIGTERM, False)])
def test_tune_interrupted_then_resumed_ends_with_the_uninterrupted_front(tmp_path, processes, sig, resume):
    exp = experiment(tmp_path, 'resume', 6, simulator={'realtime_factor': 2.5},
                     optimiser={'population_size': 4, 'iterations': 6})
    out = tmp_path / 'out'
    run_dir = out / 'resume_nsbbo_seed6'
    tune = processes.python('-m', 'dronetune_ros.cli', 'tune', '--params-file', str(exp), '--out', str(out),
                            '--namespace', '/resume')
    wait_for(lambda: (run_dir / 'history.csv').exists(), 60, 'the first checkpoint')
    tune.send_signal(sig)
    _, err = tune.communicate(timeout=patience(30))
    assert tune.returncode == 130 and 'interrupted' in err and 'Traceback' not in err
    assert (run_dir / 'checkpoint.npz').exists() and not (run_dir / 'front.csv').exists()
    assert not leftovers(tmp_path)
    if not resume:
        return
    resumed = processes.python('-m', 'dronetune_ros.cli', 'tune', '--params-file', str(exp), '--out', str(out),
                               '--namespace', '/resume', '--resume')
    text, err = resumed.communicate(timeout=patience(120))
    assert resumed.returncode == 0, err
    assert f'results: {run_dir}' in text
    assert 'resuming nsbbo at generation' in (out / 'logs' / 'resume' / 'optimiser.log').read_text()
    want = expected_run(exp, tmp_path / 'expected')
    assert (run_dir / 'front.csv').read_text() == (want.run_dir / 'front.csv').read_text()
    assert np.array_equal(objectives(run_dir), objectives(want.run_dir))
    assert not leftovers(tmp_path)


def test_ros_backend_evaluates_uneven_batches_like_the_model():
    scenario = Scenario(duration=0.3)
    gains = GAIN_LOWER + (GAIN_UPPER - GAIN_LOWER) * np.random.default_rng(3).random((7, 8))
    # two at once in one process: each in a random namespace of its own, apart and as a pair
    with ros_backend(QuadrotorParams(), scenario, batch_size=3) as evaluator, \
            ros_backend(QuadrotorParams(), scenario, batch_size=3, composed=False) as apart:
        F = evaluator(gains)  # batches of 3, 3 and 1 padded to 3
        assert evaluator.stats()['episodes'] == 3
        assert np.array_equal(apart(gains), F)
        assert evaluator.node.get_namespace() != apart.node.get_namespace()
    assert np.array_equal(F, rollout(gains, QuadrotorParams(), scenario).objectives)


def test_the_optimiser_refuses_nodes_that_simulate_another_drone(tmp_path, processes, probe):
    files = [QUADROTOR, write_params(tmp_path / 'heavy.yaml', {'/**': {'mass': 0.5}})]
    for node in ('simulator', 'controller'):
        start(processes, tmp_path, node, files, '/heavy')
    p = probe('/heavy')
    spinner = Spinner(p.executor)
    try:
        with pytest.raises(ValueError, match=r'the simulator node has mass = 0.5, the optimiser 0.468'):
            RosEvaluator(p.node, startup_timeout=60.0).connect(QuadrotorParams(), Scenario())
    finally:
        spinner.stop()


@pytest.mark.parametrize('blocks, words', [
    (None, 'cannot read parameter file'),
    ({'/**/optimiser': {'algorithm': 'nsbbo', 'population_size': 1}}, "'population_size' must be >= 2"),
    ({'/**': {'mass': 0.0}}, 'mass must be a finite number > 0'),
])
def test_tune_refuses_a_bad_experiment_before_starting_any_node(tmp_path, capsys, blocks, words):
    from dronetune_ros.cli import main
    path = tmp_path / 'exp.yaml'
    if blocks is not None:
        write_params(path, blocks)
    assert main(['tune', '--params-file', str(path), '--out', str(tmp_path / 'out')]) == 2
    err = capsys.readouterr().err
    assert words in err and err.startswith('dronetune: error:')
    assert not (tmp_path / 'out').exists()


def test_bench_ros_json_has_the_documented_keys(tmp_path, processes):
    exp = experiment(tmp_path, 'bench', 8, optimiser={'population_size': 4, 'iterations': 2})
    bench = processes.python('-m', 'dronetune_ros.cli', 'bench', 'ros', '--json', '--params-file', str(exp),
                             '--parts', 'paper,floor')
    out, err = bench.communicate(timeout=patience(120))
    assert bench.returncode == 0, err
    figures = json.loads(out)
    assert figures['lockstep_steps'] == 2 * 100 and figures['episodes'] == 8
    assert figures['ros_seconds_paper_run'] > 0 and figures['inprocess_seconds_paper_run'] > 0
    assert figures['ros_seconds_paper_run_probed'] > 0 and set(figures['service_latency_ms']) == {
        'simulator', 'controller', 'optimiser'}
    assert figures['lockstep_steps_per_s'] > 0 and 'ratio_ros_to_inprocess' in figures
    assert figures['max_abs_objective_diff'] == 0.0 and figures['same_front']
    assert all(0 < figures[f'floor_ms_per_step_{n}{kind}'] for n in (50, 800, 1600) for kind in ('', '_one_process'))
    assert figures['ros_seconds_paper_run_separate'] > 0 and figures['lockstep_ms_per_step_separate'] > 0
    assert set(figures['goals']) == {'paper_run_at_most_20_s'}


def test_discovery_times_a_newcomer_seeing_an_older_publisher_and_the_older_exits_cleanly():
    from dronetune_ros.bench.discovery import GIVE_UP, discovery_ms
    times = discovery_ms(2)   # raises if the older publisher did not exit cleanly on SIGTERM
    assert len(times) == 2 and all(0 < t < GIVE_UP * 1e3 for t in times)
