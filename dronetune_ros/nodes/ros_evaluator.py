"""The ROS evaluator: gains[N, 8] -> objectives[N, 4] through the simulator and controller nodes.

Per batch of ``batch_size`` candidates (the last batch padded with copies of its last row): set all
the controller's gains (PD and integral) with a fresh ``gains_id`` through
``controller/set_parameters_atomically``, call ``simulator/reset``, and wait for
``simulator/episode_result`` with that episode id. A result counts only if its header names the
simulator and the controller whose parameters were checked at :meth:`RosEvaluator.connect` and
the gain set just sent, so no other node's episode, no stale gains and no stranger's message can
become a row. The episode may take as long as it needs while the simulator reports it running on
``/diagnostics``; ``episode_timeout`` s without a word from it fail the episode. A failed episode
(aborted, no word in time, a node missing, a result from someone else) is retried up to
``max_retries`` times, after 1, 2, 4, ... s, once any episode still running was aborted
(``simulator/abort``); then the run stops with :class:`EpisodeError`.

The caller's executor must be spinning in another thread (:class:`runtime.Spinner`): this class
blocks the calling thread on futures and events only, so the node answers its services meanwhile.
"""
from __future__ import annotations

import os
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.srv import GetParameters, SetParametersAtomically
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from ..model import GAIN_NAMES, KI_NAMES, QuadrotorParams, Scenario
from ..results import atomic_write, model_block, parameter_file, ros_value
from .messages import RESULT, random_id, unpack
from .processes import localhost_dds, lockstep_cpu, start_node, stop_all
from .runtime import Spinner
from .simulator import RESULT_QOS


#: Seconds after which an unanswered idempotent service request is sent again.
RESEND_PERIOD = 1.0
#: Seconds before the first retry of a failed episode, doubling for each further one: time for a
#: node to come back and be discovered (a restarted node can take seconds after a SIGKILL).
RETRY_DELAY = 1.0
#: Seconds to wait, after an aborted episode, for the simulator's status saying why.
REASON_WAIT = 0.5


class EpisodeError(RuntimeError):
    """An episode that gave no result."""


class RosEvaluator:
    """Evaluates gain sets by running episodes on the simulator and controller nodes.

    ``node`` belongs to the caller (the optimiser node), whose executor spins in another thread.
    """

    def __init__(self, node: Node, episode_timeout: float = 10.0, max_retries: int = 3,
                 startup_timeout: float = 30.0, simulator_node: str = 'simulator', controller_node: str = 'controller'):
        if not episode_timeout > 0 or not startup_timeout > 0:
            raise ValueError(f'episode_timeout and startup_timeout must be > 0, got {episode_timeout}, {startup_timeout}')
        if isinstance(max_retries, bool) or not isinstance(max_retries, int) or max_retries < 0:
            raise ValueError(f'max_retries must be an integer >= 0, got {max_retries!r}')
        self.node = node
        self.episode_timeout, self.max_retries, self.startup_timeout = episode_timeout, max_retries, startup_timeout
        self._reset = node.create_client(Trigger, 'simulator/reset')
        self._abort = node.create_client(Trigger, 'simulator/abort')
        self._set_gains = node.create_client(SetParametersAtomically, f'{controller_node}/set_parameters_atomically')
        self._get = {'simulator': node.create_client(GetParameters, f'{simulator_node}/get_parameters'),
                     'controller': node.create_client(GetParameters, f'{controller_node}/get_parameters')}
        self._simulator_name = node.resolve_service_name(simulator_node)  # its status on /diagnostics
        self._lock = threading.Condition()
        self._results = {}
        self._status = (0.0, '', {})  # (monotonic time, message, values) of the simulator's last status
        node.create_subscription(Float64MultiArray, 'simulator/episode_result', self._on_result, RESULT_QOS)
        node.create_subscription(DiagnosticArray, '/diagnostics', self._on_status, 10)
        self.batch_size = self.steps = None
        self.simulator_id = self.controller_id = None
        self.episodes = self.failed_attempts = 0
        self.lockstep_seconds = 0.0

    # -- waiting without spinning -------------------------------------------------------------------
    def _alive(self) -> None:
        if not self.node.context.ok():
            raise ExternalShutdownException()

    def _wait(self, predicate, timeout: float) -> bool:
        """Wait (on the condition the callbacks notify) until ``predicate()`` or ``timeout`` s."""
        deadline = time.monotonic() + timeout
        with self._lock:
            while not predicate():
                self._alive()
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._lock.wait(min(left, 0.1))
        return True

    def _await_service(self, client, deadline: float, what: str, check=None) -> None:
        while not client.service_is_ready():
            self._alive()
            if check is not None:
                check()
            if time.monotonic() > deadline:
                raise EpisodeError(f'{what}: no {self.node.resolve_service_name(client.srv_name)} in time: are the '
                                   f'simulator and controller nodes running in namespace {self.node.get_namespace()!r}?')
            time.sleep(0.05)

    def _call(self, client, request, deadline: float, what: str, resend: bool = True):
        """The answer to ``request`` before ``deadline``; an idempotent request (``resend``) is sent
        again every RESEND_PERIOD s, as a server that restarted never saw the first one."""
        while True:
            self._await_service(client, deadline, what)
            future = client.call_async(request)
            done = threading.Event()
            future.add_done_callback(lambda _: done.set())
            wait = max(0.0, deadline - time.monotonic())
            end = time.monotonic() + (min(wait, RESEND_PERIOD) if resend else wait)
            while not done.wait(0.1) and time.monotonic() < end:
                self._alive()
            if future.done():
                return future.result()
            client.remove_pending_request(future)
            if time.monotonic() >= deadline:
                raise EpisodeError(f'{what}: no answer from {client.srv_name} in time')

    # -- connection -------------------------------------------------------------------------------
    def connect(self, params: QuadrotorParams, scenario: Scenario, check=None) -> None:
        """Wait for the nodes' services, check they run ``params``/``scenario``, learn the batch size
        and the ids of the two nodes.

        ``check()`` is called while waiting and may raise to give up early (e.g. a node process exited).
        """
        deadline = time.monotonic() + self.startup_timeout
        for client in (self._reset, self._abort, self._set_gains, *self._get.values()):
            self._await_service(client, deadline, 'connecting', check)
        self._model = model_block(params, scenario)
        sim, ctrl = self._checked('simulator', deadline), self._checked('controller', deadline)
        if sim['batch_size'] != ctrl['batch_size']:
            raise ValueError(f"batch_size differs: simulator {sim['batch_size']}, controller {ctrl['batch_size']}")
        self.batch_size, self.steps = sim['batch_size'], scenario.steps
        self.simulator_id, self.controller_id = sim['instance_id'], ctrl['instance_id']

    def _checked(self, node: str, deadline: float) -> dict:
        """The node's batch size, instance id and model block, refused (ValueError) if the model differs."""
        names = [*self._model, 'batch_size', 'instance_id']
        reply = self._call(self._get[node], GetParameters.Request(names=names), deadline, f'{node} parameters')
        if len(reply.values) != len(names):
            raise EpisodeError(f'the {node} node answered {len(reply.values)} of {len(names)} parameters')
        values = {n: ros_value(parameter_value_to_python(v)) for n, v in zip(names, reply.values)}
        for key, value in self._model.items():
            if values[key] != value:
                raise ValueError(f'the {node} node has {key} = {values[key]!r}, the optimiser {value!r}: '
                                 'give all nodes the same /** block')
        return values

    def _replaced(self, node: str, seen: float) -> bool:
        """Whether the node now answering as ``node`` is the one with id ``seen`` and passes the checks
        (a restarted node has a new id); it becomes the node results must come from."""
        try:
            values = self._checked(node, time.monotonic() + RESEND_PERIOD * 5)
        except (EpisodeError, ValueError):
            return False
        if values['instance_id'] != seen or values['batch_size'] != self.batch_size:
            return False
        setattr(self, f'{node}_id', seen)
        self.node.get_logger().info(f'the {node} was restarted: results now come from {node} {seen:.0f}')
        return True

    # -- evaluation -------------------------------------------------------------------------------
    def __call__(self, gains) -> np.ndarray:
        if self.batch_size is None:
            raise RuntimeError('RosEvaluator: call connect() first')
        gains = np.asarray(gains, dtype=float).reshape(-1, len(GAIN_NAMES))
        out = np.empty((len(gains), 4))
        for start in range(0, len(gains), self.batch_size):
            chunk = gains[start:start + self.batch_size]
            padded = np.vstack([chunk, np.repeat(chunk[-1:], self.batch_size - len(chunk), axis=0)])
            out[start:start + len(chunk)] = self.episode(padded)[:len(chunk)]
        return out

    def episode(self, gains: np.ndarray) -> np.ndarray:
        """Objectives [batch_size, 4] of one episode with ``gains`` [batch_size, 8], retried on failure."""
        for attempt in range(self.max_retries + 1):
            try:
                return self._attempt(gains)
            except EpisodeError as err:
                self.failed_attempts += 1
                if attempt == self.max_retries:
                    raise EpisodeError(f'{err}; giving up after {attempt + 1} attempts '
                                       f'(max_retries {self.max_retries})') from None
                self.node.get_logger().warning(f'{err}; retry {attempt + 1} of {self.max_retries} '
                                               'once the simulator and controller answer')
                self._pause(RETRY_DELAY * 2 ** attempt)
                self._abort_running()

    def _pause(self, seconds: float) -> None:
        until = time.monotonic() + seconds
        while (left := until - time.monotonic()) > 0:
            self._alive()
            time.sleep(min(left, 0.1))

    def _abort_running(self) -> None:
        """Ask the simulator to end an episode still running (one this evaluator gave up on)."""
        if self._abort.service_is_ready():
            try:
                self._call(self._abort, Trigger.Request(), time.monotonic() + 2.0, 'aborting', resend=False)
            except EpisodeError:
                pass

    def _attempt(self, gains: np.ndarray) -> np.ndarray:
        deadline = time.monotonic() + self.startup_timeout
        gains_id = random_id()
        self._send_gains(gains, gains_id, deadline)
        with self._lock:
            self._results.clear()
        episode = self._start(deadline)
        started = time.monotonic()
        with self._lock:
            self._status = (started, self._status[1], self._status[2])
        while not self._wait(lambda: episode in self._results, 0.2):
            quiet = time.monotonic() - self._status[0]
            if quiet > self.episode_timeout:
                raise EpisodeError(f'no word from the simulator about episode {episode:.0f} for {quiet:.1f} s '
                                   f'(episode_timeout {self.episode_timeout} s)')
        with self._lock:
            header, values = self._results.pop(episode)
        if len(values) == 0:
            raise EpisodeError(f'the simulator aborted episode {episode:.0f}: {self._abort_reason(episode)}')
        for node, seen in (('simulator', header[1]), ('controller', header[2])):
            if seen != getattr(self, f'{node}_id') and seen:
                self._replaced(node, seen)
        expected = (self.simulator_id, self.controller_id, gains_id)
        if tuple(header[1:]) != expected:
            raise EpisodeError(
                f'episode {episode:.0f} was run by simulator {header[1]:.0f} and controller {header[2]:.0f} with gain '
                f'set {header[3]:.0f}, not by simulator {expected[0]:.0f} and controller {expected[1]:.0f} with '
                f'{expected[2]:.0f}: another node answers in namespace {self.node.get_namespace()!r}')
        self.lockstep_seconds += time.monotonic() - started
        self.episodes += 1
        return values[:, :4]

    def _abort_reason(self, episode: float) -> str:
        tag = f'episode {episode:.0f} aborted'
        if self._wait(lambda: tag in self._status[1], REASON_WAIT):
            return self._status[1].split(': ', 1)[-1]
        return 'no reason given (see the simulator log)'

    def hand_over(self, gains) -> None:
        """Leave the controller holding one gain set (the run's chosen one) for every drone."""
        self._send_gains(np.asarray(gains, dtype=float).reshape(1, -1), random_id(),
                         time.monotonic() + self.startup_timeout)

    def _send_gains(self, gains: np.ndarray, gains_id: float, deadline: float) -> None:
        """All gains of the batch (the integral ones zero) and their id, in one atomic set."""
        columns = {name: gains[:, j] for j, name in enumerate(GAIN_NAMES)}
        columns.update({name: np.zeros(1) for name in KI_NAMES})
        request = SetParametersAtomically.Request(parameters=[
            *(Parameter(name, value=[float(v) for v in values]).to_parameter_msg() for name, values in columns.items()),
            Parameter('gains_id', value=gains_id).to_parameter_msg()])
        result = self._call(self._set_gains, request, deadline, 'setting the controller\'s gains').result
        if not result.successful:
            raise ValueError(f'the controller refused the gains: {result.reason}')

    def _start(self, deadline: float) -> float:
        """Reset the simulator; while it refuses (starting, an episode running, no controller), ask again."""
        while True:
            # Not sent again unanswered: a reset that did arrive has started an episode.
            response = self._call(self._reset, Trigger.Request(), deadline, 'starting an episode', resend=False)
            if response.success:
                return float(response.message)
            if time.monotonic() > deadline:
                raise EpisodeError(f'the simulator refused to start an episode: {response.message}')
            self._pause(0.05)

    # -- callbacks (executor thread) --------------------------------------------------------------
    def _on_result(self, msg) -> None:
        try:
            header, values = unpack(msg, RESULT)
        except ValueError as err:
            self.node.get_logger().warning(f'ignoring an episode result: {err}', throttle_duration_sec=5.0)
            return
        with self._lock:
            self._results[float(header[0])] = (header.copy(), values.copy())
            self._lock.notify_all()

    def _on_status(self, msg) -> None:
        for status in msg.status:
            if status.name == self._simulator_name:
                with self._lock:
                    self._status = (time.monotonic(), status.message, {kv.key: kv.value for kv in status.values})
                    self._lock.notify_all()

    def stats(self) -> dict:
        steps = self.episodes * (self.steps or 0)
        return {'backend': 'ros', 'batch_size': self.batch_size, 'episodes': self.episodes,
                'lockstep_steps': steps, 'lockstep_seconds': self.lockstep_seconds,
                'lockstep_steps_per_s': steps / self.lockstep_seconds if self.lockstep_seconds else 0.0,
                'failed_attempts': self.failed_attempts}


@contextmanager
def ros_backend(params: QuadrotorParams | None = None, scenario: Scenario | None = None, batch_size: int = 50,
                namespace: str | None = None, episode_timeout: float = 10.0, max_retries: int = 3,
                log_dir: str | Path | None = None, cpu: int | None = lockstep_cpu()):
    """A connected :class:`RosEvaluator` over simulator and controller processes started for it.

    For callers that are not ROS nodes (reports, scripts, tests): the two nodes are started with a
    parameter file of ``params``/``scenario`` (both on ``cpu``, None: anywhere), in ``namespace``
    (default: one of this process's own, so that nothing else in the domain answers), without
    ``/clock``, and stopped by pid on exit.
    """
    params, scenario = params or QuadrotorParams(), scenario or Scenario()
    namespace = namespace or f'/dronetune_evaluator_{os.getpid()}'
    with tempfile.TemporaryDirectory(prefix='dronetune-ros-') as tmp:
        logs = Path(log_dir or tmp)
        config = atomic_write(Path(tmp) / 'parameters.yaml', parameter_file({
            '/**': {**model_block(params, scenario), 'batch_size': int(batch_size)},
            '/**/simulator': {'publish_clock': False}}))
        procs = [start_node(name, logs, [config], namespace, cpu=cpu) for name in ('simulator', 'controller')]
        localhost_dds()
        context = rclpy.Context()
        rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
        node = Node('dronetune_evaluator', namespace=namespace, context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        spinner = Spinner(executor)

        def check():
            for proc in procs:
                if not proc.running:
                    raise ValueError(proc.ending())
        try:
            evaluator = RosEvaluator(node, episode_timeout, max_retries)
            evaluator.connect(params, scenario, check)
            yield evaluator
        finally:
            spinner.stop()
            node.destroy_node()
            context.try_shutdown()
            stop_all(procs)
