"""Test-wide environment: DDS on loopback, a domain of this run's own, processes ended by pid."""
import os
import signal
import subprocess
import sys
import time

import pytest

if not os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', '').strip():  # empty is no choice: rmw reads SUBNET
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

# A suite started in the background of a shell without job control (`make test &`, some CI runners)
# inherits SIGINT ignored, and so would every process it starts: Python then installs no Ctrl-C
# handler and the tests that interrupt a command would see it finish instead. The tests send the
# SIGINT a terminal would, so their processes start with SIGINT's default disposition.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


def _domain() -> int:
    """A DDS domain of this test run's own, and of its xdist worker's own, so that concurrent runs on
    this machine never cross-talk: ids 10-99 (safe on every platform), chosen by the run (xdist's run
    id shared by its workers, else the pid) and the worker's number."""
    worker = int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0')[2:])
    run = os.environ.get('PYTEST_XDIST_TESTRUNUID')
    base = int(run[:8], 16) if run else os.getpid()
    return 10 + (base * 8 + worker) % 90


os.environ['ROS_DOMAIN_ID'] = str(int(os.environ.get('DRONETUNE_TEST_DOMAIN', _domain())))

if os.environ.get('PYTEST_XDIST_WORKER'):
    # Each of the suite's workers runs its in-process kernels on one numba thread: with numba's default two
    # workers ran 4 threads on 2 cores (issue 25 saw a model test take 97.6 s beside the other worker, 1.2 s
    # alone). A test that means to split a batch sets its threads itself; the processes the tests start
    # keep numba's default (the nodes choose theirs by their threads parameter).
    import numba
    numba.set_num_threads(1)


class Processes:
    """Processes a test starts; every one is ended by its pid when the test finishes."""

    def __init__(self):
        self.procs = []

    def start(self, args, **kwargs) -> subprocess.Popen:
        kwargs.setdefault('stdout', subprocess.PIPE)
        kwargs.setdefault('stderr', subprocess.PIPE)
        kwargs.setdefault('text', True)
        kwargs.setdefault('env', dict(os.environ))
        proc = subprocess.Popen(args, start_new_session=True, **kwargs)
        self.procs.append(proc)
        return proc

    def python(self, *args, **kwargs) -> subprocess.Popen:
        return self.start([sys.executable, *args], **kwargs)

    def end_all(self, timeout=10.0):
        for proc in self.procs:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        deadline = time.monotonic() + timeout
        for proc in self.procs:
            try:
                proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
            for stream in (proc.stdout, proc.stderr):
                if stream:
                    stream.close()


@pytest.fixture
def processes():
    group = Processes()
    yield group
    group.end_all()


@pytest.fixture
def probe():
    """``probe(namespace)``: a ROS node of the test in a context of its own, closed after the test."""
    from support import Probe
    probes = []

    def make(namespace):
        probes.append(Probe(namespace))
        return probes[-1]
    yield make
    for p in probes:
        p.close()
