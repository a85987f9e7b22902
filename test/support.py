"""Helpers of the tests that drive real node processes: experiments, expected runs, probes, leftovers."""
import os
import subprocess
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from dronetune_ros.model import read_param_file, split_config
from dronetune_ros.nodes.processes import node_command
from dronetune_ros.tuning.files import OBJECTIVE_COLUMNS, atomic_write, parameter_file, read_csv
from dronetune_ros.tuning.settings import TuningSettings
from dronetune_ros.tuning.tuning import Tuning
from patience import patience

RESEND = 2.0  # s without an answer before a probe sends its request again
QUADROTOR = Path(__file__).resolve().parents[1] / 'config' / 'quadrotor.yaml'


def write_params(path: Path, blocks: dict) -> Path:
    return atomic_write(path, parameter_file(blocks))


def model_of(*files):
    """(params, scenario) of parameter files layered like the nodes read them."""
    block = {}
    for path in files:
        block.update(read_param_file(path).get('/**', {}))
    return split_config(block)


def experiment(tmp_path: Path, name: str, seed: int, simulator=None, optimiser=None, batch=4) -> Path:
    """A small tuning: nsbbo, 10 x 3, episodes of 1 s in batches of ``batch``."""
    return write_params(tmp_path / f'{name}.yaml', {
        '/**': {'duration': 1.0},
        '/**/simulator': {'batch_size': batch, 'publish_clock': False, **(simulator or {})},
        '/**/controller': {'batch_size': batch},
        '/**/optimiser': {'algorithm': 'nsbbo', 'population_size': 10, 'iterations': 3, 'seed': seed,
                          **(optimiser or {})}})


def expected_run(exp: Path, out: Path):
    """The uninterrupted in-process run of an experiment file (what every path must reproduce)."""
    params, scenario = model_of(QUADROTOR, exp)
    values = read_param_file(exp)['/**/optimiser']
    return Tuning(TuningSettings.from_parameters({**values, 'output_dir': str(out)}, params, scenario)).run()


def objectives(run_dir: Path) -> np.ndarray:
    table = read_csv(run_dir / 'evaluations.csv')
    return np.column_stack([table[c] for c in OBJECTIVE_COLUMNS])


def start(processes, tmp_path: Path, node: str, files, namespace: str):
    """A node process with its output in ``<tmp_path>/<node>.log``; returns (process, log path)."""
    log = tmp_path / f'{node}.log'
    with open(log, 'ab') as stream:
        proc = processes.start(node_command(node, files, namespace), stdout=stream, stderr=subprocess.STDOUT)
    return proc, log


def wait_for(predicate, timeout: float, what: str):
    """Wait until ``predicate()``; ``timeout`` (s on a quiet machine, scaled by patience) guards a hang."""
    deadline = time.monotonic() + patience(timeout)
    while not predicate():
        assert time.monotonic() < deadline, f'timed out waiting for {what}'
        time.sleep(0.05)


def log_has(path: Path, text: str):
    return lambda: path.exists() and text in path.read_text(errors='replace')


def leftovers(tmp_path: Path) -> list:
    """Pids of processes whose command line mentions this test's directory."""
    pids = []
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit() and int(entry.name) != os.getpid():
            try:
                if str(tmp_path) in (entry / 'cmdline').read_bytes().decode(errors='replace'):
                    pids.append(int(entry.name))
            except OSError:
                pass
    return pids


class Probe:
    """A ROS node of the test, in a context of its own."""

    def __init__(self, namespace: str):
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node('probe', namespace=namespace, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate, timeout: float = 20.0, what: str = 'a condition'):
        deadline = time.monotonic() + patience(timeout)
        while not predicate():
            assert time.monotonic() < deadline, f'timed out waiting for {what}'
            self.executor.spin_once(timeout_sec=0.05)

    def call(self, client, request, timeout: float = 20.0):
        """The answer to ``request``, sent again every RESEND s: a server drops its answer when it has
        not yet discovered the client's reader 100 ms after the request came (rmw_fastrtps PR #390, #467),
        which a loaded machine's discovery takes; the nodes' own clients resend the same way."""
        deadline = time.monotonic() + patience(timeout)
        while True:
            self.spin_until(client.service_is_ready, timeout, client.srv_name)
            future = client.call_async(request)
            resend = min(deadline, time.monotonic() + RESEND)
            while not future.done() and time.monotonic() < resend:
                self.executor.spin_once(timeout_sec=0.05)
            if future.done():
                return future.result()
            client.remove_pending_request(future)
            assert time.monotonic() < deadline, f'timed out waiting for an answer of {client.srv_name}'

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()
