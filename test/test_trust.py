"""Trust (issue 8): no silent wrong numbers, no code from a checkpoint, no lost results, nodes that stay up.

Every test drives real processes as a user meets them: ``dronetune`` commands and node processes in
namespaces of their own, parameter and service clients, a stranger publishing on the same domain,
signals to the real process tree, hostile files. Each failed on the code before the fix.
"""
import json
import math
import os
import pickle
import select
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from patience import patience
from support import (QUADROTOR, expected_run, experiment, leftovers, log_has, model_of, objectives, start, wait_for,
                     write_params)

from dronetune_ros.model import CONVENTIONAL_GAINS, GAIN_NAMES, KI_NAMES, BatchController
from dronetune_ros.model.arrays import reference_rows
from dronetune_ros.nodes.interface import COMMAND, LOCKSTEP_QOS, RESULT_QOS, STATE
from dronetune_ros.nodes.messages import pack, unpack
from dronetune_ros.nodes.processes import node_command

HERE = Path(__file__).resolve().parent


def tune_command(exp: Path, out: Path, *extra) -> list:
    return ['-m', 'dronetune_ros.cli', 'tune', '--params-file', str(exp), '--out', str(out), *extra]


def same_rows_as_inprocess(exp: Path, run_dir: Path, tmp_path: Path) -> None:
    """The run's evaluations equal, row for row, the uninterrupted in-process run of the experiment."""
    want = expected_run(exp, tmp_path / f'expected_{run_dir.parent.name}')
    got, ref = objectives(run_dir), objectives(want.run_dir)
    assert got.shape == ref.shape and np.array_equal(got, ref)
    assert (run_dir / 'front.csv').read_text() == (want.run_dir / 'front.csv').read_text()


# -- 1. orphaned nodes -------------------------------------------------------------------------------

@pytest.mark.parametrize('sig', [signal.SIGKILL, signal.SIGHUP])
def test_nodes_die_with_a_killed_tune_and_the_next_run_is_exact(tmp_path, processes, sig):
    exp = experiment(tmp_path, 'orphan', 5, simulator={'realtime_factor': 2.0})
    first = processes.python(*tune_command(exp, tmp_path / 'first', '--namespace', '/orphan'))
    wait_for(lambda: (tmp_path / 'first' / 'orphan_nsbbo_seed5' / 'history.csv').exists(), 90, 'the first generation')
    first.send_signal(sig)  # the terminal closed (SIGHUP) or the process was killed (SIGKILL)
    first.wait(patience(30))
    wait_for(lambda: not leftovers(tmp_path), 10, 'every node of the killed run to end')
    second = processes.python(*tune_command(exp, tmp_path / 'second', '--namespace', '/orphan'))
    _, err = second.communicate(timeout=patience(120))
    assert second.returncode == 0, err
    same_rows_as_inprocess(exp, tmp_path / 'second' / 'orphan_nsbbo_seed5', tmp_path)


def test_nodes_die_with_a_tune_killed_while_they_build_a_large_scenario_set(tmp_path, processes):
    """Issue 27, finding 4: SIGKILL of 'dronetune tune' while its nodes start on a large scenario set left the
    pair and the optimiser running. The kill lands while the pair draws and packs 20,000 scenarios (tens of
    seconds of Python, its memory growing): its parent-death signal stops it there, not once the set is built
    (rclpy's own handler let it finish the build, then fail with a traceback), and every node ends."""
    exp = write_params(tmp_path / 'large.yaml', {
        '/**': {'duration': 10.0, 'scenarios': {'seed': 1, 'n_scenarios': 20_000, 'wind_speed': [0.0, 5.0],
                                                'turbulence': [0.0, 7.7], 'gusts': [0, 2]}},
        '/**/optimiser': {'algorithm': 'nsbbo', 'population_size': 4, 'iterations': 2}})
    tune = processes.python(*tune_command(exp, tmp_path / 'out', '--namespace', '/large'))

    def pair_building() -> bool:   # the pair's memory has grown past what its imports take: it packs the set
        for pid in leftovers(tmp_path):
            try:
                status = Path(f'/proc/{pid}/status').read_text()
                if b'nodes.pair' in Path(f'/proc/{pid}/cmdline').read_bytes():
                    return int(status.split('VmRSS:')[1].split()[0]) > 400_000
            except (OSError, IndexError):
                pass
        return False
    wait_for(pair_building, 60, 'the pair to build the scenario set')
    assert len(leftovers(tmp_path)) == 3   # the command, the pair and the optimiser
    tune.kill()
    tune.wait(patience(10))
    wait_for(lambda: not leftovers(tmp_path), 10, 'every node of the killed run to end')
    for node in ('pair', 'optimiser'):   # each stopped where it was, not once the set was built
        log = (tmp_path / 'out' / 'logs' / 'large' / f'{node}.log').read_text()
        assert 'Traceback' not in log and 'candidates x 20000 scenarios' not in log, log


@pytest.mark.parametrize('signals', [(signal.SIGTERM, signal.SIGTERM), (signal.SIGINT, signal.SIGHUP)])
def test_a_second_signal_during_the_clean_up_does_not_leave_the_nodes_behind(tmp_path, processes, signals):
    """Issue 27: SIGTERM after SIGTERM, or Ctrl-C then SIGHUP (a terminal closed), made 'dronetune tune' exit at
    once with its nodes still running; it now ends them first."""
    exp = experiment(tmp_path, 'twice_signalled', 5, simulator={'realtime_factor': 2.0})
    tune = processes.python(*tune_command(exp, tmp_path / 'out', '--namespace', '/signalled'))
    wait_for(lambda: (tmp_path / 'out' / 'signalled_nsbbo_seed5' / 'history.csv').exists(), 90, 'the first generation')
    tune.send_signal(signals[0])
    time.sleep(0.2)   # in the clean-up now
    tune.send_signal(signals[1])
    assert tune.wait(patience(30)) == 130
    assert leftovers(tmp_path) == []   # every node ended before the command did


# -- 2. two runs in one namespace -----------------------------------------------------------------------

def test_a_second_tuning_in_the_same_namespace_is_refused_and_the_first_stays_exact(tmp_path, processes, probe):
    exp = experiment(tmp_path, 'twice', 6, simulator={'realtime_factor': 2.0})
    first = processes.python(*tune_command(exp, tmp_path / 'first', '--namespace', '/twice'))
    wait_for(lambda: (tmp_path / 'first' / 'twice_nsbbo_seed6' / 'history.csv').exists(), 90, 'the first generation')
    # the first is held at a step a second (its running episode too) until the second is refused: a second
    # tuning that started slowly under load once found the first already finished, and ran
    p = probe('/twice')
    pace = p.node.create_client(SetParameters, 'simulator/set_parameters')

    def paced(factor):
        factor = Parameter('realtime_factor', value=factor).to_parameter_msg()
        reply = p.call(pace, SetParameters.Request(parameters=[factor]))
        assert reply.results[0].successful, reply.results[0].reason
    paced(0.01)
    second = processes.python(*tune_command(exp, tmp_path / 'second', '--namespace', '/twice'))
    _, err2 = second.communicate(timeout=patience(120))
    assert first.poll() is None
    paced(2.0)
    assert second.returncode != 0
    assert "namespace '/twice'" in err2 and 'already' in err2, err2
    assert not (tmp_path / 'second' / 'twice_nsbbo_seed6' / 'evaluations.csv').exists()
    _, err1 = first.communicate(timeout=patience(120))
    assert first.returncode == 0, err1
    same_rows_as_inprocess(exp, tmp_path / 'first' / 'twice_nsbbo_seed6', tmp_path)


# -- 3. foreign messages ------------------------------------------------------------------------------------

@pytest.mark.parametrize('when, topics', [('before', 'command,state,result'), ('during', 'command,state,result'),
                                          ('during', 'result')])
def test_a_stranger_publishing_on_the_lockstep_topics_never_yields_wrong_rows(tmp_path, processes, when, topics):
    """The stranger floods from before the nodes start (they refuse to start) or from the middle of
    the run (the simulator aborts its episode and refuses resets, and the run stops after the
    retries); if the run ends anyway, every row is the in-process one. A flood of results alone
    overwrites the awaited result in the optimiser's queue: the optimiser must not wait for it
    forever (the simulator's status says the episode is over)."""
    exp = experiment(tmp_path, 'stranger', 7, optimiser={'max_retries': 1, 'iterations': 3 if when == 'before' else 30})
    out = tmp_path / 'out'
    run_dir = out / 'stranger_nsbbo_seed7'
    rogue = (str(HERE / 'rogue.py'), '/stranger', '4', topics)

    def flooding():
        # Until it floods, a SIGINT (the test's, once the run is over) would end it before its handler is in
        # place: seen once, exit -2 with no output, when the run ended while the stranger was starting.
        stranger = processes.python(*rogue)
        ready, _, _ = select.select([stranger.stdout], [], [], patience(60))
        assert ready and stranger.stdout.readline().strip() == 'flooding', 'the stranger did not start'
        return stranger

    stranger = flooding() if when == 'before' else None
    tune = processes.python(*tune_command(exp, out, '--namespace', '/stranger'))
    if when == 'during':
        wait_for(lambda: (run_dir / 'history.csv').exists() or tune.poll() is not None, 120, 'a first generation')
        stranger = flooding()
    _, err = tune.communicate(timeout=patience(180))
    assert stranger.poll() is None, 'the stranger stopped before the tuning ended'
    stranger.send_signal(signal.SIGINT)
    sent, why = stranger.communicate(timeout=patience(30))
    assert stranger.returncode == 0 and int(sent.split()[-1]) >= 10, (sent, why)   # it flooded until the end
    if tune.returncode == 0:
        same_rows_as_inprocess(exp, run_dir, tmp_path)
    else:
        assert 'publisher' in err and "'/stranger/" in err, err
        if when == 'during':  # resets refused as untrusted: each attempt failed at once, not after startup_timeout
            assert 'the lockstep cannot be trusted' in err, err
        assert not (run_dir / 'evaluations.csv').exists()


# -- 4. a NaN in a state ------------------------------------------------------------------------------------

def answer(commands: list, episode: float, step: int):
    """(header, command) of the last of ``commands`` (2 drones) that answers (episode, step), or None."""
    for msg in reversed(commands):
        header, command = unpack(msg, COMMAND, 2)
        if header[:2].tolist() == [episode, step]:
            return header, command
    return None


def test_a_non_finite_state_never_enters_the_controller(tmp_path, processes, probe):
    files = [QUADROTOR, write_params(tmp_path / 'c.yaml', {'/**/controller': {'batch_size': 2}})]
    params, scenario = model_of(*files)
    start(processes, tmp_path, 'controller', files, '/nan')
    p = probe('/nan')
    got = []
    p.node.create_subscription(Float64MultiArray, 'controller/command', got.append, LOCKSTEP_QOS)
    states = p.node.create_publisher(Float64MultiArray, 'simulator/state', LOCKSTEP_QOS)
    p.spin_until(lambda: states.get_subscription_count() > 0, 30, 'the controller to subscribe')
    x = np.repeat(scenario.initial_state()[None, :], 2, axis=0)
    poisoned = x.copy()
    poisoned[1, 7] = math.nan
    setpoints = np.tile(reference_rows(scenario.reference), (2, 1))
    law = BatchController(params, scenario, np.repeat(CONVENTIONAL_GAINS[None, :], 2, axis=0))  # never given the NaN
    for step, batch in enumerate((x, poisoned, x)):
        # Sent again until answered: the controller may ignore states while it checks its namespace, and
        # answers each copy, so answers to the previous step's copies may still come in.
        message = pack(STATE, [11, step], np.hstack([batch, setpoints]))
        p.spin_until(lambda: answer(got, 11, step) is not None or states.publish(message), 30, f'command {step}')
        header, command = answer(got, 11, step)
        assert header[:2].tolist() == [11.0, float(step)]
        expected = law.compute(x)
        if step == 1:
            assert np.array_equal(command[0], expected[0])  # the finite drone is answered as usual
        else:
            assert np.all(np.isfinite(command)) and np.array_equal(command, expected)


def test_state_batches_that_are_not_ones_are_ignored_with_the_reason_and_the_next_answered(tmp_path, processes,
                                                                                            probe):
    """The controller takes its states serialized and reads them itself: bytes that are no
    Float64MultiArray, a batch of another size or layout, are refused by name and the node goes on."""
    files = [QUADROTOR, write_params(tmp_path / 'c.yaml', {'/**/controller': {'batch_size': 2}})]
    params, scenario = model_of(*files)
    proc, log = start(processes, tmp_path, 'controller', files, '/junk')
    p = probe('/junk')
    got = []
    p.node.create_subscription(Float64MultiArray, 'controller/command', got.append, LOCKSTEP_QOS)
    states = p.node.create_publisher(Float64MultiArray, 'simulator/state', LOCKSTEP_QOS)
    p.spin_until(lambda: states.get_subscription_count() > 0, 30, 'the controller to subscribe')
    x = np.hstack([np.repeat(scenario.initial_state()[None, :], 3, axis=0),
                   np.tile(reference_rows(scenario.reference), (3, 1))])
    first = pack(STATE, [12, 0], x[:2])
    p.spin_until(lambda: got or states.publish(first), 30, 'a first command')
    for junk in (b'\x00\x01\x00\x00' + b'\xff' * 40, serialize_message(pack(STATE, [12, 1], x)),
                 serialize_message(pack(COMMAND, [12, 1, 0, 0], np.ones((2, 4))))):
        states.publish(junk)
    p.spin_until(log_has(log, 'ignoring a state batch: 44 bytes that are not a serialized std_msgs/Float64MultiArray'),
                 30, 'the refusal in the log')
    second = pack(STATE, [12, 1], x[:2])
    p.spin_until(lambda: answer(got, 12, 1) is not None or states.publish(second), 30, 'the next good state answered')
    header, command = answer(got, 12, 1)
    assert header[:2].tolist() == [12.0, 1.0] and proc.poll() is None
    law = BatchController(params, scenario, np.repeat(CONVENTIONAL_GAINS[None, :], 2, axis=0))
    law.compute(x[:2, :12])  # step 0
    assert np.array_equal(command, law.compute(x[:2, :12]))


# -- 5. a checkpoint that runs code ------------------------------------------------------------------------

class _Payload:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (Path(self.marker),))


def _inprocess_experiment(tmp_path: Path, seed: int = 2) -> Path:
    return write_params(tmp_path / 'inproc.yaml', {
        '/**': {'duration': 0.5},
        '/**/optimiser': {'algorithm': 'nsbbo', 'population_size': 6, 'iterations': 4, 'seed': seed}})


@pytest.mark.parametrize('name', ['checkpoint.pkl', 'checkpoint.npz'])
def test_a_crafted_checkpoint_cannot_run_code_on_resume(tmp_path, name):
    from dronetune_ros.cli import main
    exp, out = _inprocess_experiment(tmp_path), tmp_path / 'out'
    run_dir = out / 'nsbbo_seed2'
    run_dir.mkdir(parents=True)
    marker = tmp_path / 'code_ran'
    payload = pickle.dumps({'fingerprint': {}, 'algorithm': _Payload(marker), 'seconds': {}})
    if name.endswith('.npz'):
        with open(run_dir / name, 'wb') as stream:
            np.savez(stream, meta=np.array([_Payload(marker)], dtype=object), X=np.zeros((1, 8)))
    else:
        (run_dir / name).write_bytes(payload)
    code = main(['tune', '--backend', 'inprocess', '--params-file', str(exp), '--out', str(out), '--resume'])
    assert not marker.exists()
    assert code == 2


def _stopped_inprocess_run(tmp_path, processes, seed: int, sig) -> tuple:
    """(experiment, out, run_dir) of an in-process tune stopped by ``sig`` after its first checkpoint."""
    exp, out = _inprocess_experiment(tmp_path, seed=seed), tmp_path / 'out'
    run_dir = out / f'nsbbo_seed{seed}'
    tune = processes.python(*tune_command(exp, out, '--backend', 'inprocess'))
    wait_for(lambda: (run_dir / 'history.csv').exists(), 60, 'a checkpoint')
    tune.send_signal(sig)
    tune.communicate(timeout=patience(60))
    return exp, out, run_dir


def test_resume_from_the_data_only_checkpoint_is_bit_identical(tmp_path, processes):
    exp, out, run_dir = _stopped_inprocess_run(tmp_path, processes, 3, signal.SIGINT)
    resumed = processes.python(*tune_command(exp, out, '--backend', 'inprocess', '--resume'))
    _, err = resumed.communicate(timeout=patience(60))
    assert resumed.returncode == 0, err
    assert not list(run_dir.glob('*.pkl'))
    same_rows_as_inprocess(exp, run_dir, tmp_path)
    mode = (run_dir / 'checkpoint.npz').stat().st_mode & 0o777
    assert not mode & 0o022  # neither group- nor world-writable, whatever the umask


@pytest.mark.parametrize('doctor, said', [
    (lambda F: F * 0.5, 'flown again: the file was changed'),   # every rank kept: the asks replay
    (lambda F: np.vstack([F[:-1], [[-1e9, 0.0, 0.0, 0.0]]]), 'objectives are finite and >= 0')])
def test_a_checkpoint_with_doctored_objectives_is_refused_on_resume(tmp_path, processes, doctor, said):
    """Issue 27: a checkpoint whose objectives were rewritten (arrays, dtypes and shapes kept) resumed to
    wrong numbers with exit 0; the rows that drive the run are now flown again first."""
    from dronetune_ros.cli import main
    exp, out, run_dir = _stopped_inprocess_run(tmp_path, processes, 5, signal.SIGINT)
    with np.load(run_dir / 'checkpoint.npz', allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files}
    assert not (run_dir / 'summary.json').exists() and len(arrays['sizes']) >= 1
    arrays['F'] = doctor(arrays['F'])
    with open(run_dir / 'checkpoint.npz', 'wb') as stream:
        np.savez(stream, **arrays)
    doctored = (run_dir / 'checkpoint.npz').read_bytes()
    assert main(['tune', '--backend', 'inprocess', '--params-file', str(exp), '--out', str(out), '--resume']) == 2
    assert (run_dir / 'checkpoint.npz').read_bytes() == doctored and not (run_dir / 'summary.json').exists()
    assert said in (out / 'logs' / 'root' / 'optimiser.log').read_text()


def test_two_runs_into_one_run_directory_the_second_is_refused_and_the_first_keeps_its_results(tmp_path, processes):
    """Issue 27: two tunings with the same run_id and --out both exited 0 and the first's results were
    lost. The run directory is held (a lock beside it) from the optimiser's start to its last file."""
    first_exp = write_params(tmp_path / 'first.yaml', {
        '/**': {'duration': 0.5},
        '/**/optimiser': {'algorithm': 'nsbbo', 'population_size': 6, 'iterations': 400, 'seed': 3, 'run_id': 'shared'}})
    second_exp = write_params(tmp_path / 'second.yaml', {
        '/**': {'duration': 0.5},
        '/**/optimiser': {'algorithm': 'nsbbo', 'population_size': 6, 'iterations': 4, 'seed': 4, 'run_id': 'shared'}})
    out, run_dir = tmp_path / 'out', tmp_path / 'out' / 'shared'
    first = processes.python(*tune_command(first_exp, out, '--backend', 'inprocess', '--namespace', '/one'))
    wait_for(lambda: (run_dir / 'history.csv').exists(), 60, 'the first run under way')
    second = subprocess.run([sys.executable, *tune_command(second_exp, out, '--backend', 'inprocess', '--namespace',
                                                          '/two', '--overwrite')],
                            capture_output=True, text=True, timeout=patience(60))
    assert second.returncode == 2 and f'{run_dir} is in use by another run (pid ' in second.stderr, second.stderr
    first.send_signal(signal.SIGINT)   # the first stops where it is: its checkpoint is its own
    _, err = first.communicate(timeout=patience(60))
    assert first.returncode == 130, err
    assert json.loads(np.load(run_dir / 'checkpoint.npz')['meta'].tobytes())['fingerprint']['seed'] == 3


# -- 6. parameters set while the nodes run ------------------------------------------------------------------

#: A valid new value for every writable parameter of every node (the test fails if a node has more).
WRITABLE = {
    'simulator': {'command_timeout': 2.0, 'realtime_factor': 1.0, 'visualization_rate': 5.0, 'objectives': 'all',
                  'use_sim_time': False},
    'controller': {**{name: [7.0] for name in GAIN_NAMES + KI_NAMES}, 'integral_limit': [1.0, 2.0, 3.0, 4.0],
                   'integral_gate': [0.5, 0.5, 0.5, 0.2], 'gains_id': 5.0, 'use_sim_time': False},
    'optimiser': {'use_sim_time': False},
}


def _value(msg):
    return {ParameterType.PARAMETER_DOUBLE: lambda: msg.double_value, ParameterType.PARAMETER_BOOL: lambda: msg.bool_value,
            ParameterType.PARAMETER_STRING: lambda: msg.string_value,
            ParameterType.PARAMETER_DOUBLE_ARRAY: lambda: list(msg.double_array_value)}[msg.type]()


def test_every_writable_parameter_of_every_node_can_be_set_while_it_runs(tmp_path, processes, probe):
    # In /params the test drives the simulator and controller itself (1 s episodes in real time), so
    # nothing else sets the gains; in /params_opt an optimiser tunes through its own pair, slowly.
    exp = experiment(tmp_path, 'params', 8, simulator={'realtime_factor': 1.0},
                     optimiser={'output_dir': str(tmp_path / 'out')})
    procs = {node: start(processes, tmp_path, node, [QUADROTOR, exp], '/params')[0]
             for node in ('simulator', 'controller')}
    (tmp_path / 'opt').mkdir()
    tuning = {node: start(processes, tmp_path / 'opt', node, [QUADROTOR, exp], '/params_opt')[0]
              for node in ('simulator', 'controller', 'optimiser')}
    procs['optimiser'] = tuning['optimiser']
    p = probe('/params')
    wait_for(log_has(tmp_path / 'opt' / 'optimiser.log', 'starting nsbbo'), 60, 'the tuning to start')
    reset = p.node.create_client(Trigger, 'simulator/reset')
    for node, values in WRITABLE.items():
        name_of = f'/params_opt/{node}' if node == 'optimiser' else node
        setter = p.node.create_client(SetParameters, f'{name_of}/set_parameters')
        getter = p.node.create_client(GetParameters, f'{name_of}/get_parameters')
        names = p.call(p.node.create_client(ListParameters, f'{name_of}/list_parameters'),
                       ListParameters.Request()).result.names
        described = p.call(p.node.create_client(DescribeParameters, f'{name_of}/describe_parameters'),
                           DescribeParameters.Request(names=names)).descriptors
        assert {d.name for d in described if not d.read_only} == set(values), node
        for name, value in values.items():
            p.call(reset, Trigger.Request())  # an episode under way (or refused: one already is)
            reply = p.call(setter, SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()]))
            assert reply.results[0].successful, (node, name, reply.results[0].reason)
            assert _value(p.call(getter, GetParameters.Request(names=[name])).values[0]) == value, (node, name)
        time.sleep(0.5)
        assert procs[node].poll() is None, node


#: Numeric parameters whose range the schema states, by node, with (from, to) as ROS states it.
RANGED = {
    'simulator': {'dt': (math.nextafter(0.0, 1.0), math.inf), 'duration': (math.nextafter(0.0, 1.0), 3600.0),
                  'batch_size': (1, 100_000), 'visualization_rate': (0.0, math.inf),
                  'command_timeout': (math.nextafter(0.0, 1.0), math.inf), 'substeps': (1, 1000)},
    'controller': {'dt': (math.nextafter(0.0, 1.0), math.inf), 'batch_size': (1, 100_000),
                   'threads': (1, 2 ** 63 - 1), 'gains_id': (0.0, math.inf)},
    'optimiser': {'population_size': (2, 2 ** 63 - 1), 'cvar_alpha': (math.nextafter(0.0, 1.0), 1.0),
                  'episode_timeout': (math.nextafter(0.0, 1.0), math.inf), 'max_tilt': (math.nextafter(0.0, 1.0),
                                                                                    math.nextafter(math.pi / 2, 0.0))},
}


def test_the_nodes_describe_their_ranges_and_refuse_a_set_outside_one(tmp_path, processes, probe):
    """``ros2 param describe`` shows each range of the schema, and rcl refuses a value outside it while the
    node goes on (issue 21)."""
    exp = experiment(tmp_path, 'ranges', 8, simulator={'realtime_factor': 1.0},
                     optimiser={'output_dir': str(tmp_path / 'out')})
    procs = {node: start(processes, tmp_path, node, [QUADROTOR, exp], '/ranges')[0]
             for node in ('simulator', 'controller', 'optimiser')}
    p = probe('/ranges')
    wait_for(log_has(tmp_path / 'optimiser.log', 'starting nsbbo'), 60, 'the tuning to start')
    for node, ranges in RANGED.items():
        described = p.call(p.node.create_client(DescribeParameters, f'{node}/describe_parameters'),
                           DescribeParameters.Request(names=list(ranges))).descriptors
        got = {d.name: ((d.integer_range[0].from_value, d.integer_range[0].to_value) if d.integer_range else
                        (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value)
                        if d.floating_point_range else None) for d in described}
        assert got == ranges, node
    for node, name, value in (('simulator', 'visualization_rate', -1.0), ('simulator', 'command_timeout', 0.0),
                              ('controller', 'gains_id', -2.0)):
        setter = p.node.create_client(SetParameters, f'{node}/set_parameters')
        reply = p.call(setter, SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()]))
        assert not reply.results[0].successful and 'range' in reply.results[0].reason, (node, name, reply)
    # issue 27, finding 8: a pace so slow that the run only looks stalled (1e-4: a 10 s episode in 28 h)
    setter = p.node.create_client(SetParameters, 'simulator/set_parameters')
    reply = p.call(setter, SetParameters.Request(parameters=[Parameter('realtime_factor', value=1e-4)
                                                             .to_parameter_msg()]))
    assert not reply.results[0].successful and 'at least 0.01' in reply.results[0].reason, reply
    time.sleep(0.5)
    assert all(proc.poll() is None for proc in procs.values()), {n: proc.poll() for n, proc in procs.items()}


def test_the_simulator_s_objectives_changed_mid_run_are_set_back_and_the_run_stays_exact(tmp_path, processes, probe):
    """Issue 27, finding 8: ``objectives := iae`` on the simulator during an itae tuning was accepted and the run
    died (``row 0 gave nan``); the optimiser owns that parameter, sets it back and flies the batch again."""
    exp = experiment(tmp_path, 'kinds', 9, simulator={'realtime_factor': 4.0},
                     optimiser={'output_dir': str(tmp_path / 'out'), 'objective': 'itae', 'iterations': 4})
    procs = {node: start(processes, tmp_path, node, [QUADROTOR, exp], '/kinds')[0]
             for node in ('simulator', 'controller', 'optimiser')}
    p = probe('/kinds')
    wait_for(log_has(tmp_path / 'optimiser.log', 'generation 1/'), 120, 'a first generation')
    setter = p.node.create_client(SetParameters, 'simulator/set_parameters')
    for _ in range(2):
        reply = p.call(setter, SetParameters.Request(parameters=[Parameter('objectives', value='iae')
                                                                 .to_parameter_msg()]))
        assert reply.results[0].successful, reply
        time.sleep(1.0)
    # and simulated time on the optimiser (finding 8: once an AttributeError from its spinner thread)
    reply = p.call(p.node.create_client(SetParameters, 'optimiser/set_parameters'), SetParameters.Request(
        parameters=[Parameter('use_sim_time', value=True).to_parameter_msg()]))
    assert reply.results[0].successful, reply
    assert procs['optimiser'].wait(timeout=patience(300)) == 0, (tmp_path / 'optimiser.log').read_text()[-3000:]
    log = (tmp_path / 'optimiser.log').read_text()
    assert 'sent no itae' in log and 'Traceback' not in log, log[-3000:]
    same_rows_as_inprocess(exp, next((tmp_path / 'out').iterdir()), tmp_path)


# -- 7. services during an episode -------------------------------------------------------------------------

def test_services_are_answered_during_an_episode_and_a_reset_then_is_refused(tmp_path, processes, probe):
    # A 600 s episode at full speed lasts tens of seconds of wall time.
    files = [QUADROTOR, write_params(tmp_path / 'long.yaml', {
        '/**': {'duration': 600.0}, '/**/simulator': {'batch_size': 2, 'publish_clock': False},
        '/**/controller': {'batch_size': 2}})]
    for node in ('simulator', 'controller'):
        start(processes, tmp_path, node, files, '/busy')
    p = probe('/busy')
    results = []
    p.node.create_subscription(Float64MultiArray, 'simulator/episode_result', results.append, RESULT_QOS)
    reset = p.node.create_client(Trigger, 'simulator/reset')
    get = {node: p.node.create_client(GetParameters, f'{node}/get_parameters') for node in ('simulator', 'controller')}
    deadline = time.monotonic() + patience(60)
    while not (answer := p.call(reset, Trigger.Request())).success:  # refused until the controller is there
        assert time.monotonic() < deadline, answer.message
        time.sleep(0.2)
    time.sleep(1.0)
    for node, client in get.items():
        assert p.call(client, GetParameters.Request(names=['dt']), timeout=90).values[0].double_value == 0.01
        assert not results, f'the {node} answered only after the episode'
    busy = p.call(reset, Trigger.Request(), timeout=90)
    assert not busy.success and 'running' in busy.message
    assert not results


# -- 8. an empty discovery range --------------------------------------------------------------------------

def _rtps_packets_on(interface: str, seconds_until, packets: list) -> None:
    sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.ntohs(0x0003))
    sock.bind((interface, 0))
    sock.settimeout(0.2)
    while not seconds_until():
        try:
            data = sock.recv(65535)
        except socket.timeout:
            continue
        if b'RTPS' in data:
            packets.append(len(data))
    sock.close()


def _external_interface() -> str | None:
    for name in sorted(os.listdir('/sys/class/net')):
        if name != 'lo' and (Path('/sys/class/net') / name / 'operstate').read_text().strip() == 'up':
            return name
    return None


def test_an_empty_discovery_range_keeps_dds_on_loopback(tmp_path, processes):
    interface = _external_interface()
    if interface is None:
        pytest.skip('no network interface besides loopback is up')
    try:
        socket.socket(socket.AF_PACKET, socket.SOCK_RAW).close()
    except PermissionError:
        pytest.skip('capturing packets needs CAP_NET_RAW')
    exp = experiment(tmp_path, 'range', 9)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='')
    packets, done = [], threading.Event()
    capture = threading.Thread(target=_rtps_packets_on, args=(interface, done.is_set, packets))
    capture.start()
    try:
        tune = processes.python(*tune_command(exp, tmp_path / 'out', '--namespace', '/range'), env=env)
        _, err = tune.communicate(timeout=patience(120))
    finally:
        done.set()
        capture.join()
    assert tune.returncode == 0, err
    assert packets == [], f'{len(packets)} RTPS packets left on {interface}'


# -- 9. results and checkpoints that are easy to lose -------------------------------------------------------

def test_a_finished_run_is_not_overwritten_unless_asked_and_resume_needs_a_checkpoint(tmp_path, capsys):
    from dronetune_ros.cli import main
    exp, out = _inprocess_experiment(tmp_path), tmp_path / 'out'
    args = ['tune', '--backend', 'inprocess', '--params-file', str(exp), '--out', str(out)]
    assert main(args) == 0
    summary = (out / 'nsbbo_seed2' / 'summary.json').read_text()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert '--overwrite' in err and '--resume' in err and 'nsbbo_seed2' in err
    assert (out / 'nsbbo_seed2' / 'summary.json').read_text() == summary
    assert main([*args, '--overwrite']) == 0
    assert main(['tune', '--backend', 'inprocess', '--params-file', str(exp), '--out', str(tmp_path / 'typo'),
                 '--resume']) == 2
    assert 'no checkpoint' in capsys.readouterr().err
    assert not (tmp_path / 'typo' / 'nsbbo_seed2').exists()


# -- 10. long episodes -------------------------------------------------------------------------------------

def test_episodes_longer_than_the_episode_timeout_finish(tmp_path, processes):
    # 1 s episodes at 0.4 x real time take 2.5 s each, far beyond a 1 s episode_timeout: the simulator
    # reports progress, so nothing times out.
    exp = experiment(tmp_path, 'slow', 10, simulator={'realtime_factor': 0.4},
                     optimiser={'population_size': 4, 'iterations': 2, 'episode_timeout': 1.0, 'max_retries': 1})
    tune = processes.python(*tune_command(exp, tmp_path / 'out', '--namespace', '/slow'))
    _, err = tune.communicate(timeout=patience(120))
    assert tune.returncode == 0, err
    same_rows_as_inprocess(exp, tmp_path / 'out' / 'slow_nsbbo_seed10', tmp_path)


def test_a_large_scenario_set_is_waited_for_while_the_simulator_draws_it(tmp_path, processes):
    """A 50,000-scenario set, within the bounds, failed: the simulator draws and packs its set before it answers
    (over 30 s here) and the optimiser gave up after its startup_timeout (30 s) asking whether the nodes were
    running. The wait at start now allows 0.02 s a scenario more: 3,000 turbulent scenarios (about 8 s to draw
    here) with a startup_timeout of 2 s."""
    exp = write_params(tmp_path / 'drawn.yaml', {
        '/**': {'duration': 1.0, 'scenarios': {'seed': 2, 'n_scenarios': 3000, 'wind_speed': [0.0, 5.0],
                                                'turbulence': [0.0, 7.7], 'gusts': [0, 2]}},
        '/**/simulator': {'batch_size': 4, 'publish_clock': False}, '/**/controller': {'batch_size': 4},
        '/**/optimiser': {'algorithm': 'nsbbo', 'population_size': 4, 'iterations': 1, 'seed': 2,
                          'startup_timeout': 2.0}})
    tune = processes.python(*tune_command(exp, tmp_path / 'out', '--namespace', '/drawn'))
    _, err = tune.communicate(timeout=patience(180))
    assert tune.returncode == 0, err


# -- 11. bad input, before any node starts ------------------------------------------------------------------

def _bad(tmp_path, case):
    good = {'/**/simulator': {'batch_size': 4}, '/**/controller': {'batch_size': 4},
            '/**/optimiser': {'algorithm': 'nsbbo', 'population_size': 4, 'iterations': 1}}
    out, extra, text = tmp_path / 'out', [], None
    if case == 'out is a file':
        out.write_text('not a directory')
    elif case == 'out unwritable':
        out = Path('/proc/dronetune-cannot-write-here')
    elif case in ('namespace /w0/', 'namespace bad ns'):
        extra = ['--namespace', case.split(' ', 1)[1]]
    elif case == 'unknown simulator key':
        good['/**/simulator']['realtime_factr'] = 1.0
    elif case == 'dt: 1':
        good['/**'] = {'dt': 1}
    elif case == 'batch_size: 0':
        good['/**/simulator']['batch_size'] = 0
    elif case == 'realtime_factor: 1e-4':
        good['/**/simulator']['realtime_factor'] = 1e-4
    elif case == 'no ros__parameters':
        text = 'optimiser:\n  algorithm: nsbbo\n'
    exp = tmp_path / 'exp.yaml'
    if text is None:
        write_params(exp, good)
    else:
        exp.write_text(text)
    return exp, out, extra


BAD_CASES = {
    'out is a file': 'is not a directory', 'out unwritable': 'cannot write', 'namespace /w0/': "'/w0/'",
    'namespace bad ns': "'bad ns'", 'unknown simulator key': "'realtime_factr'", 'dt: 1': "'dt' must be a double",
    'batch_size: 0': "'batch_size' must be >= 1", 'no ros__parameters': 'ros__parameters',
    'realtime_factor: 1e-4': "'realtime_factor' must be 0 (as fast as possible) or at least 0.01",
}


@pytest.mark.parametrize('case', sorted(BAD_CASES))
def test_bad_input_is_one_line_and_exit_2_before_any_node_starts(tmp_path, case):
    exp, out, extra = _bad(tmp_path, case)
    run = subprocess.run([sys.executable, *tune_command(exp, out, *extra)], capture_output=True, text=True,
                         timeout=patience(60), env=dict(os.environ))
    assert run.returncode == 2, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('dronetune: error:') and BAD_CASES[case] in lines[0], run.stderr
    assert not (tmp_path / 'out' / 'logs').exists()


def test_values_rcl_reads_as_doubles_are_doubles(tmp_path):
    from dronetune_ros.model import read_param_file
    path = tmp_path / 'floats.yaml'
    path.write_text('/**:\n  ros__parameters:\n    duration: 1.0e1\n    dt: 1e-2\n    mass: .468\n    substeps: 1\n')
    block = read_param_file(path)['/**']
    assert block == {'duration': 10.0, 'dt': 0.01, 'mass': 0.468, 'substeps': 1}
    assert [type(v) for v in block.values()] == [float, float, float, int]


@pytest.mark.parametrize('layout, module, named', [
    (('--separate',), b'nodes.controller', 'the controller node of /killed'),
    ((), b'nodes.pair', 'the simulator and controller pair of /killed')])
def test_a_killed_node_is_reported_as_killed(tmp_path, processes, layout, module, named):
    exp = experiment(tmp_path, 'killed', 12, simulator={'realtime_factor': 2.0}, optimiser={'max_retries': 0})
    tune = processes.python(*tune_command(exp, tmp_path / 'out', '--namespace', '/killed', *layout))
    wait_for(lambda: (tmp_path / 'out' / 'killed_nsbbo_seed12' / 'history.csv').exists(), 90, 'the first generation')
    victim = [pid for pid in leftovers(tmp_path) if module in Path(f'/proc/{pid}/cmdline').read_bytes()]
    os.kill(victim[0], signal.SIGKILL)
    _, err = tune.communicate(timeout=patience(60))
    assert tune.returncode == 1
    assert f'{named} was killed by SIGKILL' in err, err


def test_a_killed_worker_is_dropped_at_once_and_the_others_finish_the_run_exactly(tmp_path, processes):
    """Issue 27, finding 6: with --workers 2 and one pair SIGKILLed mid-run, the run took 150 s instead of 13 s
    (each of 4 attempts waited out a timeout for the dead pair, the hand-over 30 s more); its simulator's
    silent status now drops it at once."""
    exp = experiment(tmp_path, 'dropped', 5, simulator={'realtime_factor': 4.0},
                     optimiser={'population_size': 16, 'iterations': 6})
    out, ns = tmp_path / 'out', f'/drop_{os.getpid()}'
    tune = processes.python(*tune_command(exp, out, '--workers', '2', '--namespace', ns))
    log = out / 'logs' / ns.strip('/') / 'optimiser.log'
    wait_for(log_has(log, 'generation 2/'), 120, 'two generations')
    victim = [pid for pid in leftovers(tmp_path) if b'nodes.pair' in Path(f'/proc/{pid}/cmdline').read_bytes()
              and f'{ns}/w1'.encode() in Path(f'/proc/{pid}/cmdline').read_bytes()]
    os.kill(victim[0], signal.SIGKILL)
    _, err = tune.communicate(timeout=patience(300))
    assert tune.returncode == 0, err[-2000:]
    text = log.read_text()
    assert f'{ns}/w1 dropped at once' in text and 'giving up after' not in text, text[-3000:]
    assert 'waiting for' not in text.split('dropped at once')[-1], text[-3000:]   # nor waited for at the hand-over
    same_rows_as_inprocess(exp, next(d for d in out.iterdir() if (d / 'summary.json').exists()), tmp_path)


def test_a_worker_killed_while_it_starts_is_left_out_and_the_others_run(tmp_path, processes):
    """Issue 27, finding 6: a pair killed while the run connected ended it with exit 1 (``no .../get_parameters
    in time``) although the tune command said the other workers go on."""
    exp = experiment(tmp_path, 'left_out', 5, optimiser={'population_size': 16, 'iterations': 2,
                                                          'startup_timeout': patience(3.0)})
    out, ns = tmp_path / 'out', f'/start_{os.getpid()}'
    tune = processes.python(*tune_command(exp, out, '--workers', '2', '--namespace', ns))

    def w1():
        return [pid for pid in leftovers(tmp_path) if b'nodes.pair' in Path(f'/proc/{pid}/cmdline').read_bytes()
                and f'{ns}/w1'.encode() in Path(f'/proc/{pid}/cmdline').read_bytes()]
    wait_for(w1, 60, 'the second pair to start')
    os.kill(w1()[0], signal.SIGKILL)   # at once: long before its nodes are up
    _, err = tune.communicate(timeout=patience(300))
    assert tune.returncode == 0, err[-2000:]
    assert f'{ns}/w1 left out; the other workers go on' in (out / 'logs' / ns.strip('/') / 'optimiser.log').read_text()
    same_rows_as_inprocess(exp, next(d for d in out.iterdir() if (d / 'summary.json').exists()), tmp_path)


# -- 12. interrupts ----------------------------------------------------------------------------------------

@pytest.mark.parametrize('how', ['module', 'executable'])
def test_a_sigint_while_a_node_imports_ends_it_quietly(tmp_path, processes, how):
    """Issue 27, finding 8: Ctrl-C during a node's imports (about a second of rclpy, numba, kernels) left a
    KeyboardInterrupt traceback in its log; now it ends as SIGINT's default does, without a word."""
    for node in ('simulator', 'pair', 'optimiser'):
        command = node_command(node, namespace='/quiet')
        if how == 'executable':   # what ros2 run starts: the console script
            command = [str(Path(sys.executable).parent / node), *command[3:]]
        proc = processes.start(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        # numpy mapped: the node's own imports have begun (after its handler), rclpy's init is most of a second off
        wait_for(lambda: proc.poll() is not None or 'numpy' in Path(f'/proc/{proc.pid}/maps').read_text(), 30,
                 f'the {node} to import numpy')
        proc.send_signal(signal.SIGINT)
        out = proc.communicate(timeout=patience(20))[0]
        assert proc.returncode == -signal.SIGINT and 'Traceback' not in out, (node, proc.returncode, out[-2000:])


def test_simulate_refuses_an_absurd_duration_and_stops_on_ctrl_c(tmp_path, processes):
    huge = write_params(tmp_path / 'huge.yaml', {'/**': {'duration': 1.0e7}})
    run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'simulate', '--params-file', str(huge)],
                         capture_output=True, text=True, timeout=patience(60))
    assert run.returncode == 2 and 'duration' in run.stderr
    long = write_params(tmp_path / 'long.yaml', {'/**': {'duration': 3600.0, 'dt': 1.0e-4}})
    sim = processes.python('-m', 'dronetune_ros.cli', 'simulate', '--params-file', str(long))
    time.sleep(3.0)
    sim.send_signal(signal.SIGINT)
    start_wait = time.monotonic()
    out, err = sim.communicate(timeout=patience(60))
    assert sim.returncode == 130 and 'interrupted' in err and 'cost' not in out
    assert time.monotonic() - start_wait < patience(5.0)   # not the hour the episode would take


def test_an_interrupt_during_the_final_writes_never_leaves_a_complete_summary(tmp_path, monkeypatch):
    from dronetune_ros.tuning.files import RunFiles
    from dronetune_ros.tuning.settings import TuningSettings
    from dronetune_ros.tuning.tuning import Tuning
    settings = TuningSettings(algorithm='nsbbo', options={'population_size': 4, 'iterations': 2},
                              output_dir=str(tmp_path))
    tuning = Tuning(settings)
    while not tuning.done:
        tuning.step()

    def interrupted(self, path, figure):
        raise KeyboardInterrupt
    monkeypatch.setattr(RunFiles, 'write_figure', interrupted)
    with pytest.raises(KeyboardInterrupt):
        tuning.finish()
    summary = tuning.files.summary
    assert not summary.exists() or json.loads(summary.read_text())['complete'] is False
    assert not list(tuning.files.dir.glob('.*.tmp'))


def test_stale_temporary_files_of_a_killed_run_are_cleaned_up(tmp_path, processes):
    exp, out, run_dir = _stopped_inprocess_run(tmp_path, processes, 4, signal.SIGKILL)
    (run_dir / '.history.csv.x1y2.tmp').write_text('half a file')  # what a SIGKILL mid-write leaves
    resumed = processes.python(*tune_command(exp, out, '--backend', 'inprocess', '--resume'))
    _, err = resumed.communicate(timeout=patience(60))
    assert resumed.returncode == 0, err
    assert not list(run_dir.glob('.*.tmp'))


def test_overwrite_keeps_the_old_run_until_the_new_one_has_a_generation(tmp_path, capsys):
    # With no simulator to talk to, the new run fails before its first generation: the old run stays whole.
    from dronetune_ros.cli import main
    exp, out = _inprocess_experiment(tmp_path), tmp_path / 'out'
    assert main(['tune', '--backend', 'inprocess', '--params-file', str(exp), '--out', str(out)]) == 0
    run_dir = out / 'nsbbo_seed2'
    before = {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file()}
    node = subprocess.run([sys.executable, '-m', 'dronetune_ros.nodes.optimiser', '--ros-args', '--params-file',
                           str(QUADROTOR), '--params-file', str(exp), '-p', f'output_dir:={out}', '-p', 'overwrite:=true',
                           '-p', 'startup_timeout:=1.0', '-p', 'run_id:=nsbbo_seed2', '-r', '__ns:=/nobody_here'],
                          capture_output=True, text=True, timeout=patience(60))
    assert node.returncode == 1 and 'no /nobody_here/simulator/reset' in node.stderr, node.stderr
    assert {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file()} == before


def in_take(where: str, module: str, *args) -> list:
    """The arguments that run ``module`` with SIGINT sent while rclpy builds a ``where`` it takes."""
    return [str(HERE / 'signal_in_take.py'), where, module, *args]


def test_ctrl_c_landing_while_a_progress_message_is_taken_stops_dronetune_tune_with_130(tmp_path, processes):
    """CI, 2026-12-24: Ctrl-C arrived while rclpy's C++ layer was building the progress message it took; the
    KeyboardInterrupt raised there came out as 'RuntimeError: Unable to convert call argument' and the command
    exited 1. The signal is now noted, and the loop stops between its steps: exit 130, the nodes ended."""
    exp = experiment(tmp_path, 'taken', 5, simulator={'realtime_factor': 0.5})   # a run long enough to be heard
    tune = processes.python(*in_take('diagnostic_msgs.msg:DiagnosticStatus', 'dronetune_ros.cli',
                                     *tune_command(exp, tmp_path / 'out', '--namespace', '/taken')[2:]))
    _, err = tune.communicate(timeout=patience(120))
    assert tune.returncode == 130, err
    assert 'RuntimeError' not in err and 'dronetune: interrupted' in err
    assert leftovers(tmp_path) == []


def test_a_signal_landing_while_a_node_takes_a_request_ends_it_cleanly(tmp_path, processes, probe):
    """The nodes raise the signal's KeyboardInterrupt on their main thread; landing while rclpy's C++ layer builds
    a request the executor took, it came out as a RuntimeError: a traceback and exit 1. It is the stop."""
    exp = experiment(tmp_path, 'request', 5)
    log = tmp_path / 'simulator.log'
    with open(log, 'ab') as stream:
        sim = processes.python(*in_take('rcl_interfaces.srv:GetParameters_Request', 'dronetune_ros.nodes.simulator',
                                        *node_command('simulator', [QUADROTOR, exp], '/request')[3:]),
                               stdout=stream, stderr=subprocess.STDOUT)
    p = probe('/request')
    getter = p.node.create_client(GetParameters, 'simulator/get_parameters')
    p.spin_until(getter.service_is_ready, 60, 'the simulator')
    getter.call_async(GetParameters.Request(names=['dt']))
    assert sim.wait(patience(30)) == 0, log.read_text()
    assert 'Traceback' not in log.read_text()
