"""Node processes: start them with parameter files and a namespace, stop them by pid.

Used by ``dronetune tune``, ``dronetune bench ros``, :func:`ros_evaluator.ros_backend` and the
tests. Each node runs as ``python -m dronetune_ros.nodes.<name> --ros-args ...`` in a session of
its own (so a terminal's Ctrl-C reaches only the parent, which stops the children in order), with
stdout and stderr in a log file, and gets SIGTERM from the kernel when its parent dies however it
dies (Linux's parent-death signal), so a killed ``dronetune tune`` leaves no node behind.

A ``pair`` process runs the simulator and the controller on one thread (:mod:`.pair`), the default
of ``dronetune tune``: its lockstep crosses no process, and it steps on one thread unless its
``threads`` parameter says more (``--workers`` puts a pair on each CPU instead). Started
apart, the two take turns (one runs while the other waits), so nothing is lost by putting both on
one CPU, and much is gained: a wake-up across CPUs costs more than the whole round trip on one
(docs/ros.md, "Speed").
:func:`lockstep_cpu` picks that CPU.
"""
from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from ..tuning.files import atomic_write, parameter_file

NODES = ('simulator', 'controller', 'optimiser', 'pair')
#: The nodes each process runs (``pair``: the simulator and the controller in one process).
NODES_OF = {'pair': ('simulator', 'controller')}


def node_command(node: str, params_files=(), namespace: str | None = None) -> list:
    """The command line of one node process."""
    if node not in NODES:
        raise ValueError(f'unknown node {node!r}; known: {", ".join(NODES)}')
    command = [sys.executable, '-m', f'dronetune_ros.nodes.{node}', '--ros-args']
    for path in params_files:
        command += ['--params-file', str(path)]
    if namespace:
        # each tuning keeps its own simulated time: the simulator publishes <namespace>/clock
        command += ['-r', f'__ns:={namespace}', '-r', '/clock:=clock']
    return command


def localhost_dds() -> None:
    """Keep this process's DDS discovery on this machine unless the user chose otherwise (call
    before ``rclpy.init``). An empty value is no choice: rmw would read it as the default, SUBNET."""
    if not os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '').strip():
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


def node_environment() -> dict:
    """This process's environment with DDS kept on this machine (unless set) and unbuffered logs."""
    localhost_dds()
    env = dict(os.environ)
    env['PYTHONUNBUFFERED'] = '1'
    env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    return env


def lockstep_cpu(choice: int | None = None) -> int | None:
    """The CPU for the simulator and controller: ``choice``, or by default the last one this process
    may use if it may use two; None (a negative ``choice``): wherever the OS puts them."""
    if not hasattr(os, 'sched_getaffinity') or (choice is not None and choice < 0):
        return None
    cpus = sorted(os.sched_getaffinity(0))
    if choice is None:
        return cpus[-1] if len(cpus) > 1 else None
    if choice not in cpus:
        raise ValueError(f'CPU {choice} is not available; this process may use {", ".join(map(str, cpus))}')
    return choice


_PR_SET_PDEATHSIG = 1


def _die_with(parent: int, cpu: int | None):
    """A pre-exec hook: SIGTERM to the child when ``parent`` exits (and at once if it already has); the
    child bound to ``cpu`` before it starts, so that numba counts its threads from that one CPU."""
    libc = ctypes.CDLL(None, use_errno=True)

    def arm() -> None:
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        if os.getppid() != parent:
            os.kill(os.getpid(), signal.SIGTERM)
        if cpu is not None:
            os.sched_setaffinity(0, {cpu})
    return arm


#: Seconds between the starts of two pair processes. Started in the same instant, the second of two pairs
#: was seen by the optimiser 2.3-3.6 s late (Fast DDS, localhost discovery range); 0.25 s apart, 0.05-0.6 s.
PAIR_STAGGER = 0.25


def staggered(pairs):
    """The items of ``pairs``, PAIR_STAGGER seconds apart: start one pair process per item."""
    for k, pair in enumerate(pairs):
        if k:
            time.sleep(PAIR_STAGGER)
        yield pair


def worker_cpus(workers: int) -> list:
    """Distinct CPUs for ``workers`` simulator/controller pairs, the last CPUs first (None: no affinity)."""
    if not hasattr(os, 'sched_getaffinity'):
        return [None] * workers
    cpus = sorted(os.sched_getaffinity(0))
    return [cpus[-1 - i % len(cpus)] for i in range(workers)]


class NodeProcess:
    """One node process writing to ``log_path``, optionally bound to one CPU, ended with its parent."""

    def __init__(self, node: str, command: list, log_path: Path, cpu: int | None = None, namespace: str | None = None):
        self.node, self.log_path, self.namespace = node, Path(log_path), namespace
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.log_path, 'wb') as log:
            self.popen = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                          start_new_session=True, env=node_environment(),
                                          preexec_fn=_die_with(os.getpid(), cpu))

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def running(self) -> bool:
        return self.popen.poll() is None

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def interrupt(self, sig=signal.SIGINT) -> None:
        if self.running:
            self.popen.send_signal(sig)

    def wait(self, timeout: float) -> int | None:
        try:
            return self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            return None

    def kill(self) -> None:
        """SIGKILL to the process's own group (it leads it), then reap it."""
        if self.running:
            os.killpg(self.pid, signal.SIGKILL)
        self.popen.wait()

    def log(self) -> str:
        try:
            return self.log_path.read_text(errors='replace')
        except OSError:
            return ''

    def last_error(self) -> str:
        """The last line of the log that reports an error (or the last line)."""
        lines = [line for line in self.log().splitlines() if line.strip()]
        errors = [line for line in lines if 'error' in line.lower()]
        return (errors or lines or ['(no output)'])[-1]

    def ending(self) -> str:
        """How the process ended, in words: killed by a signal, or its exit status and last error."""
        what = 'simulator and controller pair' if self.node == 'pair' else f'{self.node} node'
        code, node = self.returncode, what + (f' of {self.namespace}' if self.namespace else '')
        if code is not None and code < 0:
            return f'the {node} was killed by {signal.Signals(-code).name}'
        return f'the {node} exited ({code}): {self.last_error()}'


def start_node(node: str, log_dir, params_files=(), namespace: str | None = None,
               overrides: dict | None = None, cpu: int | None = None) -> NodeProcess:
    """Start one node (on ``cpu`` if given); its output goes to ``<log_dir>/<node>.log``.

    ``overrides`` are written to ``<log_dir>/<node>.overrides.yaml``, passed last: rcl lets a
    file's ``/**/<node>`` block win over ``-p``, so overrides must be a file too.
    """
    files = list(params_files)
    if overrides:
        files.append(atomic_write(Path(log_dir) / f'{node}.overrides.yaml',
                                  parameter_file({f'/**/{name}': overrides for name in NODES_OF.get(node, (node,))})))
    return NodeProcess(node, node_command(node, files, namespace), Path(log_dir) / f'{node}.log', cpu, namespace)


def stop_all(processes, timeout: float = 10.0) -> None:
    """SIGINT to every running process, then SIGKILL for those still running after ``timeout``."""
    for proc in processes:
        proc.interrupt()
    for proc in processes:
        if proc.wait(timeout) is None:
            proc.kill()
