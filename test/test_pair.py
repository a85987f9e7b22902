"""The ``pair`` process (simulator and controller composed in one process), met as a user meets it:
started with ``--ros-args``, driven by service and parameter clients and read by subscribers in
this test's process, a second one started beside it, signals to its pid."""
import signal
import subprocess
import time
from pathlib import Path

import numba
import numpy as np
import pytest
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from patience import patience
from support import QUADROTOR, model_of, start, write_params

from dronetune_ros.model import CONVENTIONAL_GAINS, GAIN_NAMES, BatchController, BatchSimulator, rollout
from dronetune_ros.model.reference import OBSERVATION
from dronetune_ros.nodes.interface import LOCKSTEP_QOS, RESULT, RESULT_QOS, STATE
from dronetune_ros.nodes.messages import result_fields, unpack
from dronetune_ros.nodes.processes import node_command
from dronetune_ros.tuning.settings import TuningSettings
from dronetune_ros.commands.tune import config_file


def _pair(processes, tmp_path, probe, namespace: str, batch: int, model=None):
    """A pair process of ``batch`` candidates in ``namespace`` (``model`` adds to its ``/**`` block) and a
    probe there: (parameter files, process, log, probe, reset client, episode results received)."""
    files = [QUADROTOR, write_params(tmp_path / 'p.yaml', {
        '/**': model or {}, '/**/simulator': {'batch_size': batch, 'publish_clock': False},
        '/**/controller': {'batch_size': batch}})]
    pair, log = start(processes, tmp_path, 'pair', files, namespace)
    p = probe(namespace)
    results = []
    p.node.create_subscription(Float64MultiArray, 'simulator/episode_result', results.append, RESULT_QOS)
    return files, pair, log, p, p.node.create_client(Trigger, 'simulator/reset'), results


def _episode(p, reset, results, timeout=30.0):
    """Reset until the pair starts an episode, then its result: (episode id, header, rows)."""
    deadline = time.monotonic() + patience(timeout)
    while not (answer := p.call(reset, Trigger.Request())).success:
        assert time.monotonic() < deadline, answer.message
        time.sleep(0.1)
    episode = float(answer.message)
    p.spin_until(lambda: any(unpack(m, RESULT)[0][0] == episode for m in results), timeout, 'the episode result')
    header, values = unpack(next(m for m in results if unpack(m, RESULT)[0][0] == episode), RESULT)
    return episode, header, values


def test_a_pair_process_runs_the_lockstep_others_can_watch_and_stops_cleanly(tmp_path, processes, probe):
    files, pair, log, p, reset, results = _pair(processes, tmp_path, probe, '/duo', 3, {'duration': 0.5})
    params, scenario = model_of(*files)
    states = []
    p.node.create_subscription(Float64MultiArray, 'simulator/state', states.append, LOCKSTEP_QOS)
    # gains set through the controller's parameter service, as `ros2 param set` does
    gains = np.array([CONVENTIONAL_GAINS, CONVENTIONAL_GAINS * 1.5, CONVENTIONAL_GAINS * 0.7])
    setter = p.node.create_client(SetParameters, 'controller/set_parameters')
    reply = p.call(setter, SetParameters.Request(parameters=[
        Parameter(name, value=gains[:, k].tolist()).to_parameter_msg() for k, name in enumerate(GAIN_NAMES)]
        + [Parameter('gains_id', value=42.0).to_parameter_msg()]))
    assert all(r.successful for r in reply.results), [r.reason for r in reply.results]
    refused = p.call(setter, SetParameters.Request(parameters=[Parameter('kp_phi', value=[-1.0]).to_parameter_msg()]))
    assert not refused.results[0].successful and 'kp_phi[0] = -1.0' in refused.results[0].reason

    episode, header, values = _episode(p, reset, results)
    metrics, _, diverged, _ = result_fields(values)
    expected = rollout(gains, params, scenario)
    assert header[3] == 42.0 and np.array_equal(metrics[:, 0], expected.objectives)  # bit for bit
    assert np.array_equal(diverged, expected.diverged)
    # the lockstep ran inside the pair, and a process beside it saw its states
    p.spin_until(lambda: any(unpack(m, STATE)[0][0] == episode for m in states), what='the states of the episode')
    get = p.node.create_client(GetParameters, 'simulator/get_parameters')
    assert p.call(get, GetParameters.Request(names=['batch_size'])).values[0].integer_value == 3

    pair.send_signal(signal.SIGTERM)
    assert pair.wait(patience(20)) == 0, log.read_text()
    assert 'Traceback' not in log.read_text()


def test_a_second_pair_in_the_namespace_refuses_to_start_and_the_first_goes_on(tmp_path, processes, probe):
    files, first, first_log, p, reset, results = _pair(processes, tmp_path, probe, '/taken', 2, {'duration': 0.2})
    _episode(p, reset, results)  # the first pair is past its namespace check
    second = subprocess.run(node_command('pair', files, '/taken'), capture_output=True, text=True, timeout=patience(60))
    assert second.returncode == 2, second.stderr
    assert "namespace '/taken' already has another publisher" in second.stderr
    _, _, values = _episode(p, reset, results)
    assert values.shape[0] == 2 and first.poll() is None
    first.send_signal(signal.SIGINT)
    assert first.wait(patience(20)) == 0, first_log.read_text()


@pytest.mark.parametrize('block, extra, named', [
    ({'/**/controller': {'kp_phi': [-1.0]}}, [], 'kp_phi[0] = -1.0'),
    ({'/**/simulator': {'namespace_guard': -1.0}}, [], "'namespace_guard'"),
    ({'/**/controller': {'threads': 0}}, [], "parameter 'threads' must be an integer >= 1, got 0"),
    ({}, ['-p', 'realtime_factr:=2.0'], "unknown parameter 'realtime_factr' for node simulator"),
    ({}, ['-p', 'kp_phi:=[-2.0]'], 'kp_phi[0] = -2.0')])
def test_a_pair_with_a_bad_parameter_names_the_key_and_exits_2(tmp_path, block, extra, named):
    bad = write_params(tmp_path / 'bad.yaml', block)
    run = subprocess.run([*node_command('pair', [QUADROTOR, bad], '/bad'), *extra], capture_output=True, text=True,
                         timeout=patience(60))
    assert run.returncode == 2 and named in run.stderr and 'Traceback' not in run.stderr


def test_each_node_of_a_pair_takes_the_command_line_values_it_declares(tmp_path, processes, probe):
    log = tmp_path / 'pair.log'
    with open(log, 'wb') as stream:
        processes.start([*node_command('pair', [QUADROTOR], '/cli'), '-p', 'realtime_factor:=2.5',
                         '-p', 'kp_phi:=[9.25]', '-p', 'batch_size:=3'], stdout=stream, stderr=subprocess.STDOUT)
    p = probe('/cli')
    values = {}
    for node, name in (('simulator', 'realtime_factor'), ('controller', 'kp_phi'), ('simulator', 'batch_size'),
                       ('controller', 'batch_size')):
        got = p.call(p.node.create_client(GetParameters, f'{node}/get_parameters'), GetParameters.Request(names=[name]),
                     timeout=60).values[0]
        values[node, name] = got.double_value or list(got.double_array_value) or got.integer_value
    assert values == {('simulator', 'realtime_factor'): 2.5, ('controller', 'kp_phi'): [9.25],
                      ('simulator', 'batch_size'): 3, ('controller', 'batch_size'): 3}, log.read_text()


def test_a_pair_told_its_namespace_is_new_starts_on_the_first_reset(tmp_path, processes, probe):
    *_, p, reset, results = _pair(processes, tmp_path, probe, '/fresh', 2, {'duration': 0.2, 'namespace_guard': 0.0})
    first = p.call(reset, Trigger.Request(), timeout=60)
    assert first.success, first.message  # with the default guard: 'starting: checking namespace ...'
    p.spin_until(lambda: results, 30, 'the episode result')
    assert unpack(results[0], RESULT)[1].shape[0] == 2


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason='one CPU: nothing to split')
def test_the_node_steps_give_the_same_numbers_on_one_thread_and_on_two():
    # The robust set (wind, noise, delay, rotor limits) at a batch the steps split between threads.
    scenario_set = TuningSettings.from_files([config_file('robust.yaml')]).scenario_set
    arrays = scenario_set.arrays()
    gains = CONVENTIONAL_GAINS * np.linspace(0.6, 1.6, 20)[:, None]

    def fly(threads):
        sim = BatchSimulator(scenario_set.params, scenario_set.base, len(gains), scenarios=arrays)
        law = BatchController(scenario_set.params, scenario_set.base, gains, repeat=len(arrays))
        sim.threads = law.threads = threads
        seen, commands = np.empty((sim.n_drones, OBSERVATION)), np.zeros((sim.n_drones, 4))
        while not sim.done:
            sim.observe(seen)
            law.command(seen, commands)
            sim.step(commands)
        return sim.result(), sim.states.copy()
    (one, states_one), (two, states_two) = fly(1), fly(2)
    assert np.array_equal(one.metrics, two.metrics, equal_nan=True) and np.array_equal(states_one, states_two,
                                                                                       equal_nan=True)
    assert np.array_equal(one.objectives, rollout(gains, scenarios=arrays).objectives)


def _cpu_ticks(pid: int) -> dict:
    """CPU time (user + system, clock ticks) of each thread of process ``pid``."""
    ticks = {}
    for task in Path(f'/proc/{pid}/task').iterdir():
        fields = (task / 'stat').read_text().rsplit(')', 1)[1].split()
        ticks[int(task.name)] = int(fields[11]) + int(fields[12])
    return ticks


@pytest.mark.parametrize('threads', [None, 2])
def test_a_pair_steps_on_one_thread_unless_its_threads_parameter_says_more(tmp_path, processes, probe, threads):
    # Steps in a parallel region on a pool of two made a pair 5-10 times slower whenever another
    # process kept a CPU busy: by default, the threads besides the one that steps stay idle.
    if threads and numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip('one CPU: nothing to split')
    extra = {'threads': threads} if threads else {}
    _, pair, _, p, reset, results = _pair(processes, tmp_path, probe, '/threads', 1000, {'namespace_guard': 0.0, **extra})
    _episode(p, reset, results, timeout=60)
    before = _cpu_ticks(pair.pid)
    for _ in range(4):   # 4 x 1,000 steps of 1,000 drones
        _episode(p, reset, results)
    used = {tid: t - before.get(tid, 0) for tid, t in _cpu_ticks(pair.pid).items()}
    main, others = used.pop(pair.pid), sorted(used.values())
    assert main > 50, used
    if threads:
        assert others[-1] > 0.3 * main, (main, others)   # a second thread stepped half the drones
    else:
        assert sum(others) < 0.1 * main, (main, others)
