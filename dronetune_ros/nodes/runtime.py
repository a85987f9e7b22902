"""What the three nodes share at run time: signals handled on the main thread, a fast wait on one
subscription, the namespace guard, a background spinner, and ``main``.

The lockstep loop (design §5) is one DDS round trip per step; rclpy's executor rebuilds its wait
set over every entity of the node on each ``spin_once``, which costs more than the round trip
itself. :class:`SubscriptionWaiter` waits on the one subscription that matters (as
``rclpy.wait_for_message`` does), and the nodes let the executor serve their services in between,
every :data:`SERVICE_PERIOD` of wall time whatever the steps do.
"""
from __future__ import annotations

import faulthandler
import os
import signal
import sys
import threading
import time

import numba
import rclpy
from rclpy.executors import ExternalShutdownException, ShutdownException, SingleThreadedExecutor, TimeoutException
from rclpy.guard_condition import GuardCondition
from rclpy.signals import SignalHandlerOptions

from . import rcl

#: Seconds between two turns of the executor while a lockstep loop runs (services, parameters): a
#: small share of the loop's time for answers within a few tens of ms (docs/ros.md, "Speed").
SERVICE_PERIOD = 0.02
#: Seconds an idle node's executor waits at most (no episode running): a request, a message or a signal
#: wakes it at once, so this only spaces the namespace checks; at SERVICE_PERIOD an idle pair took 7.6 %
#: of a core.
IDLE_PERIOD = 0.2
#: Callbacks a turn may run: one ``spin_once`` runs one, and a request queued behind a timer or a
#: parameter event would wait a whole period more for each.
TURN_CALLBACKS = 4
#: Seconds after start during which a node looks for another node of its kind in its namespace
#: before it acts: longer than DDS discovery of an older node takes with every CPU busy
#: (``dronetune bench ros --parts discovery``; figures in docs/ros.md, "Threat model and faults").
GUARD_SECONDS = 3.0
#: How the simulator's refusal of a reset begins when a second publisher of states spoils the lockstep:
#: the optimiser fails that attempt at once (retried with back-off, then the run stops) rather than
#: asking again until its startup_timeout, as it does while the simulator is busy or sees two
#: controllers (one may be a killed one that DDS lists until its lease ends).
UNTRUSTED = 'the lockstep cannot be trusted: '


class Stop:
    """SIGINT and SIGTERM stop this process on its main thread, which alone then tears ROS down.

    rclpy's own handlers shut the context down from a thread of their own while the main thread may
    be publishing, taking or destroying a node: nodes died of SIGSEGV or never exited at a signal
    (docs/ros.md, "Signals"). Here the first signal raises KeyboardInterrupt in the main thread (later
    ones are ignored, so clean-up runs to its end), and a thread of this class wakes the waits the
    main thread may be in (:attr:`guard`, the executors of :meth:`watch`), so that it does so at once.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, context):
        self.signal, self.context = None, context
        self.received = threading.Event()   # set on the first signal, for threads other than the main one
        self.guard = GuardCondition(None, None, context)
        self._executors = []
        read, write = os.pipe()
        os.set_blocking(write, False)
        signal.set_wakeup_fd(write, warn_on_full_buffer=False)
        for sig in self.SIGNALS:
            signal.signal(sig, self._handle)
        threading.Thread(target=self._wake, args=(read,), name='signals', daemon=True).start()

    def watch(self, executor) -> None:
        """Wake ``executor``'s waits at a signal too."""
        self._executors.append(executor)

    def _handle(self, signum, frame) -> None:
        if self.signal is None:
            self.signal = signum
            raise KeyboardInterrupt

    def _wake(self, fd: int) -> None:
        while data := os.read(fd, 64):
            if not any(sig in data for sig in self.SIGNALS):
                continue
            self.received.set()
            for trigger in (self.guard.trigger, *(e.wake for e in self._executors)):
                try:
                    trigger()
                except Exception:  # noqa: BLE001 - destroyed by the main thread's clean-up
                    pass


_STOP: Stop | None = None


def init(args=None) -> Stop:
    """``rclpy.init`` with SIGINT and SIGTERM handled by :class:`Stop` instead of rclpy's handlers."""
    global _STOP
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    _STOP = Stop(rclpy.get_default_context())
    return _STOP


def stopping() -> bool:
    """Whether this process received SIGINT or SIGTERM (for threads other than the main one)."""
    return _STOP is not None and _STOP.received.is_set()


def step_on(threads: int) -> None:
    """Let the lockstep steps of this thread use ``threads`` numba threads (at most the pool's): a
    step's parallel region wakes that many whatever its drones, and one that waits for a thread
    another process keeps off its CPU took 3-10 times longer (docs/ros.md, "The pair process")."""
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))


class NamespaceTaken(ValueError):
    """Another node of the same kind runs in this namespace: the newcomer refuses to start."""


class NamespaceGuard:
    """One node of a kind per namespace, told by the publishers of the topic only that kind publishes.

    ``settled`` is False during the first ``seconds`` (:data:`GUARD_SECONDS` unless the node's
    ``namespace_guard`` says otherwise), while the node must not act; a
    second publisher seen by then (:meth:`check`) makes the newcomer refuse to start. Later, a
    second publisher is reported by :meth:`intruder` so the running node can stop trusting its
    lockstep (the simulator aborts the episode).
    """

    def __init__(self, node, kind: str, topic: str, seconds: float = GUARD_SECONDS):
        self.node, self.kind, self.topic = node, kind, node.resolve_topic_name(topic)
        self.until = time.monotonic() + seconds

    @property
    def settled(self) -> bool:
        return time.monotonic() >= self.until

    def publishers(self) -> int:
        return self.node.count_publishers(self.topic)

    def intruder(self) -> str | None:
        """Why this namespace holds another node of this kind, or None."""
        count = self.publishers()
        if count <= 1:
            return None
        return (f'namespace {self.node.get_namespace()!r} already has another publisher on {self.topic!r} '
                f'({count} in all: another {self.kind}, or a stranger on its topic); run one tuning per namespace '
                '(dronetune tune --namespace NS, or -r __ns:=NS)')

    def check(self) -> None:
        """Refuse to start (NamespaceTaken) if the namespace holds another node of this kind."""
        reason = self.intruder()
        if reason:
            raise NamespaceTaken(reason)

    def wait(self, executor) -> None:
        """Spin until settled, refusing to start as soon as another node of this kind shows."""
        while not self.settled:
            self.check()
            executor.spin_once(timeout_sec=0.1)
        self.check()


#: The GIL switch interval while a Spinner runs: a request needs the GIL a few times, and at Python's
#: default of 5 ms a computing main thread delayed answers by 60-140 ms (measured), at 1 ms by less.
SWITCH_INTERVAL = 0.001


def serve_turn(executor) -> None:
    """One turn of the executor inside a lockstep loop: what is ready now, up to TURN_CALLBACKS
    callbacks taken from one wait, and no further wait once nothing is ready (each wait builds a
    wait set over every entity of the node: four ``spin_once`` calls with nothing ready cost 0.87 ms
    in the simulator node, this 0.22 ms)."""
    for _ in range(TURN_CALLBACKS):
        try:
            handler, _, _ = executor.wait_for_ready_callbacks(timeout_sec=0.0)
        except (TimeoutException, ShutdownException):
            return
        handler()
        if handler.exception() is not None:
            raise handler.exception()


class Spinner:
    """Spins an executor in a daemon thread until the context shuts down, so that services and
    parameters are answered at any time while the main thread computes or waits (the process's
    GIL switch interval becomes ``SWITCH_INTERVAL``)."""

    def __init__(self, executor):
        self.executor = executor
        sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL))
        self.thread = threading.Thread(target=self._spin, name='spinner', daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except (ExternalShutdownException, KeyboardInterrupt):
            pass
        except Exception:  # noqa: BLE001 - an entity destroyed while shutting down
            if self.executor.context.ok():
                raise

    def stop(self, timeout: float = 5.0) -> None:
        """Stop spinning and wait for the thread."""
        self.executor.shutdown(timeout_sec=timeout)
        self.thread.join(timeout)


class SubscriptionWaiter:
    """Takes the next message of one subscription, waiting at most a timeout, outside the executor.

    Messages may also reach the subscription's callback when the executor spins; both paths take
    from the same queue, so none is seen twice.
    """

    def __init__(self, node, subscription):
        self._sub = subscription
        self._context = node.context
        self._wait_set = rcl.wait_set(node.context)
        self._stop = _STOP.guard if _STOP is not None and _STOP.context is node.context else None

    def take(self, timeout: float):
        """The next message, or None after ``timeout`` s; ExternalShutdownException on shutdown.

        A message already there is taken without building the wait set (in a pair process the
        awaited message always is: Fast DDS delivers it within the publish call)."""
        if not self._context.ok():
            raise ExternalShutdownException()
        taken = rcl.take(self._sub)
        if taken is not None:
            return taken
        rcl.wait(self._wait_set, self._sub, self._stop, timeout)
        if not self._context.ok():
            raise ExternalShutdownException()
        return rcl.take(self._sub)

    def destroy(self) -> None:
        self._wait_set = None


def run_node(name: str, make_node, argv=None) -> int:
    """``main`` of a node: build it, run ``node.run(executor)``, exit cleanly on SIGINT/SIGTERM.

    ``make_node`` may also build several nodes of one process (``pair``): an object whose ``nodes``
    all join the executor and whose ``run(executor)`` runs them. A configuration error (ValueError,
    e.g. a bad parameter file) stops the process at start with one line naming the key, exit status
    2; ``run`` returns the exit status otherwise.
    """
    faulthandler.enable()  # a crash in native code (rclpy, DDS, numba) leaves the Python stacks in the log
    args = sys.argv if argv is None else argv
    plain = args[1:args.index('--ros-args')] if '--ros-args' in args else args[1:]
    if '--help' in plain or '-h' in plain:
        from .specs import help_text
        print(help_text(name))
        return 0
    try:
        stop = init(args)
    except rcl.RCLError as err:
        print(f'{name}: error: {" ".join(str(err).split())}', file=sys.stderr)
        return 2
    built = None
    status = 0
    try:
        built = make_node(args)
        executor = SingleThreadedExecutor()
        stop.watch(executor)
        for node in getattr(built, 'nodes', (built,)):
            executor.add_node(node)
        status = built.run(executor)
    except ValueError as err:
        print(f'{name}: error: {err}', file=sys.stderr)
        status = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (RuntimeError, SystemError):
        # The signal's KeyboardInterrupt, landing while rclpy's C++ layer builds a message or request it took,
        # comes out as one of these (test_trust: a signal landing while a node takes a request).
        if stop.signal is None:
            raise
    finally:
        # A terminal's Ctrl-C reaches a launched node twice (from the terminal and from launch): Stop
        # ignores the second, so it cannot cut the clean-up (or the interpreter's exit) short.
        for node in getattr(built, 'nodes', (built,)) if built is not None else ():
            node.destroy_node()
        rclpy.try_shutdown()
    return status
