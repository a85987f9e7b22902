"""Many hosts over DDS (issue 25): three network namespaces joined by a bridge that reaches no physical
interface, the optimiser in one and a simulator/controller pair in each of the others, discovery over
their subnet; one pair killed mid-run; the evaluations equal the in-process run, and the machine's own
interfaces carry no RTPS packet meanwhile. Skips, with the reason, where namespaces cannot be made."""
import os
import shutil
import signal
import select
import subprocess
import sys
from pathlib import Path

import pytest

from patience import patience
from support import QUADROTOR, expected_run, experiment, log_has, wait_for

from dronetune_ros.nodes.processes import node_command


def _ip(*args, ns=None):
    command = ['ip', *(['netns', 'exec', ns, 'ip'] if ns else []), *args]
    subprocess.run(command, check=True, capture_output=True, text=True)


@pytest.fixture
def hosts():
    """Namespaces ``opt``, ``w0`` and ``w1`` on 10.77.N.0/24, joined by a bridge in a namespace of its own."""
    if os.geteuid() != 0 or shutil.which('ip') is None:
        pytest.skip('network namespaces need root and iproute2')
    tag = f'dt{os.getpid() % 100000}'
    names = {host: f'{tag}_{host}' for host in ('opt', 'w0', 'w1', 'br')}
    made = []
    try:
        for ns in names.values():
            _ip('netns', 'add', ns)
            made.append(ns)
            _ip('link', 'set', 'lo', 'up', ns=ns)
        _ip('link', 'add', 'br0', 'type', 'bridge', ns=names['br'])
        _ip('link', 'set', 'br0', 'up', ns=names['br'])
        subnet = 1 + os.getpid() % 250
        for i, host in enumerate(('opt', 'w0', 'w1')):
            _ip('link', 'add', f'p{i}', 'netns', names[host], 'type', 'veth', 'peer', 'name', f'b{i}', 'netns', names['br'])
            _ip('link', 'set', f'b{i}', 'master', 'br0', 'up', ns=names['br'])
            _ip('addr', 'add', f'10.77.{subnet}.{i + 1}/24', 'dev', f'p{i}', ns=names[host])
            _ip('link', 'set', f'p{i}', 'up', 'multicast', 'on', ns=names[host])
            _ip('route', 'add', '224.0.0.0/4', 'dev', f'p{i}', ns=names[host])   # DDS discovery's multicast
    except subprocess.CalledProcessError as err:
        for ns in made:
            subprocess.run(['ip', 'netns', 'del', ns], capture_output=True)
        pytest.skip(f'cannot make network namespaces here: {" ".join(err.cmd)}: {err.stderr.strip()}')
    yield names
    for ns in made:
        subprocess.run(['ip', 'netns', 'del', ns], capture_output=True)


def counting(processes, *where):
    """A tests/rtps_count.py process, in the namespace ``where`` names (none: the machine's own)."""
    proc = processes.start([*(['ip', 'netns', 'exec', *where] if where else []), sys.executable,
                            str(Path(__file__).parent / 'rtps_count.py')])
    ready, _, _ = select.select([proc.stdout], [], [], patience(30))
    assert ready and proc.stdout.readline().strip() == 'counting', 'the capture did not start'
    return proc


def counted(proc) -> tuple:
    """(RTPS datagrams, frames) the capture saw."""
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=patience(10))
    _, rtps, _, frames = out.split()
    return int(rtps), int(frames)


def test_workers_on_other_hosts_tune_over_their_subnet_and_one_dies(tmp_path, processes, hosts):
    # the pairs' start is a hang guard, not a verdict: under the whole suite on 2 cores they took over 20 s
    exp = experiment(tmp_path, 'hosts', 1, simulator={'realtime_factor': 4.0},
                     optimiser={'workers': 2, 'episode_timeout': 2.0, 'max_retries': 1,
                                'startup_timeout': patience(20.0), 'output_dir': str(tmp_path / 'ros')})
    env = {**os.environ, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'PYTHONUNBUFFERED': '1'}
    machine, bridge = counting(processes), counting(processes, hosts['br'])
    try:
        logs, procs = {}, {}
        for host in ('w0', 'w1', 'opt'):
            node, ns = ('optimiser', '/hosts') if host == 'opt' else ('pair', f'/hosts/{host}')
            logs[host] = tmp_path / f'{host}.log'
            with open(logs[host], 'wb') as stream:
                procs[host] = processes.start(['ip', 'netns', 'exec', hosts[host],
                                               *node_command(node, [QUADROTOR, exp], ns)],
                                              env=env, stdout=stream, stderr=subprocess.STDOUT)
        optimiser = procs['opt']
        run_dir = tmp_path / 'ros' / 'hosts_nsbbo_seed1'
        wait_for(lambda: (run_dir / 'history.csv').exists() or optimiser.poll() is not None, 120,
                 'the first generation over the subnet')
        os.killpg(procs['w1'].pid, signal.SIGKILL)   # the host's pair dies (ip netns exec runs it in its place)
        assert optimiser.wait(patience(180)) == 0, logs['opt'].read_text()
    finally:
        on_machine, on_bridge = counted(machine), counted(bridge)
    got = (run_dir / 'evaluations.csv').read_text()
    assert got == (expected_run(exp, tmp_path / 'inprocess').run_dir / 'evaluations.csv').read_text()
    text = logs['opt'].read_text()
    # dropped at once when its status falls silent mid-run, else given up after its retries
    assert '/hosts/w1 dropped at once' in text or ('/hosts/w1' in text and 'giving up' in text), text
    assert log_has(logs['w0'], ' steps in ')()
    assert on_bridge[0] > 0, on_bridge   # the tuning spoke over the bridge, and the capture sees RTPS
    assert on_machine[0] == 0, f'{on_machine[0]} RTPS datagrams of {on_machine[1]} frames on the machine\'s interfaces'
