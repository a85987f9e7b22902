"""The ROS evaluator: gains[N, 8 or 12] -> objectives[N, 4] through simulator and controller nodes.

It evaluates what :class:`~dronetune_ros.optim.drone.InProcessEvaluator` evaluates, with the same
numbers: every candidate flies every scenario of the set (the simulator's batch is ``batch_size``
candidates times S scenarios), each axis's ``objective`` aggregated over the scenarios; and
:meth:`RosEvaluator.run` gives the whole per-scenario result, as ``SetEvaluation.run`` does.
A generation is cut into batches of ``batch_size`` candidates (the last padded with copies of its
last row) and the batches are run on a pool of workers, each one simulator/controller pair in a
namespace of its own (by default just the pair in the optimiser's namespace), one episode per batch
and worker at a time. Per batch and worker: set all the controller's gains (PD and integral) with a
fresh ``gains_id`` through ``set_parameters_atomically``, call ``simulator/reset``, and wait for
``simulator/episode_result`` with that episode id. A result counts only if its header names the
simulator and the controller whose parameters were checked at :meth:`RosEvaluator.connect` and the
gain set just sent, so no other node's episode, no stale gains and no stranger's message can become
a row. An episode may take as long as it needs while the simulator reports it running on
``/diagnostics``; ``episode_timeout`` s without a word from it fail the episode, and so does a
result still missing :data:`RESULT_WAIT` s after the simulator's status says the episode is over (a
flood of other messages on the result topic can push it out of the subscription's queue).

A failed episode (aborted, no word in time, a node missing, a result from someone else) goes back
to the queue for any worker, with back-off and give-up after ``max_retries`` failures in a row
(:class:`~dronetune_ros.pool.Dispatcher`, ROS-free); the run stops with :class:`EpisodeError` only
when no worker is left. Every candidate's objectives are the same whichever worker runs it.

The caller's executor must be spinning in another thread (:class:`runtime.Spinner`): this module
blocks on futures and events only, so the node answers its services meanwhile.
"""
from __future__ import annotations

import os
import secrets
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters, SetParametersAtomically
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from ..controllers import family
from ..model import GAIN_NAMES, KI_NAMES, QuadrotorParams, Scenario
from ..model.objectives import KINDS
from ..tuning.files import atomic_write, model_block, parameter_file, ros_value
from ..pool import Dispatcher, EpisodeError
from ..scenarios import ScenarioSet, flatten
from ..scenarios.evaluate import Evaluation, SetResult
from .interface import ABORT_SERVICE, DEFAULT_DEPTH, DIAGNOSTICS_TOPIC, RESET_SERVICE, RESULT, RESULT_QOS, RESULT_TOPIC
from .messages import random_id, result_fields, unpack
from .processes import localhost_dds, lockstep_cpu, staggered, start_node, stop_all, worker_cpus
from .runtime import UNTRUSTED, Spinner, stopping
from .specs import OPTIMISER, worker_namespaces


#: Seconds after which an unanswered idempotent service request is sent again.
RESEND_PERIOD = 1.0
#: Seconds between two log lines of a wait for a node's services (its first start may compile for a minute).
WAIT_NOTICE = 10.0
#: Seconds to wait, after an aborted episode, for the simulator's status saying why.
REASON_WAIT = 0.5
#: Seconds a result may take to arrive after the simulator's status says its episode is over (it is
#: published just before that status when done, just after it when aborted); then it counts as lost.
RESULT_WAIT = 2.0
#: Seconds of silence after which a worker whose simulator has published its status (every 0.5 s, even
#: during an episode) is taken for gone: its process died. The pool then drops it at once.
SILENT = 5.0
#: Seconds per scenario added to the wait for the pair at start: the simulator draws and packs its set before it
#: answers (docs/ros.md, the threat model's large set).
DRAW_SECONDS = 0.02


class _Waiting:
    """Blocking waits for a thread that is not the executor's: on a condition the callbacks notify,
    on futures, on services, always giving up when the context shuts down."""

    def __init__(self, node: Node):
        self.node = node
        self.lock = threading.Condition()

    def alive(self) -> None:
        if stopping() or not self.node.context.ok():
            raise ExternalShutdownException()

    def until(self, predicate, timeout: float) -> bool:
        """Wait until ``predicate()`` (checked under the lock) or ``timeout`` s."""
        deadline = time.monotonic() + timeout
        with self.lock:
            while not predicate():
                self.alive()
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self.lock.wait(min(left, 0.1))
        return True

    def pause(self, seconds: float) -> None:
        until = time.monotonic() + seconds
        while (left := until - time.monotonic()) > 0:
            self.alive()
            time.sleep(min(left, 0.1))

    def service(self, client, deadline: float, what: str, check=None) -> None:
        said = time.monotonic()
        while not client.service_is_ready():
            self.alive()
            if check is not None:
                check()
            where = self.node.resolve_service_name(client.srv_name)
            if time.monotonic() > deadline:
                raise EpisodeError(f'{what}: no {where} in time: are the simulator and controller nodes running '
                                   f'in namespace {where.rsplit("/", 2)[0] or "/"!r}?')
            if time.monotonic() - said > WAIT_NOTICE:   # a node's first start compiles its kernels for a while
                said = time.monotonic()
                self.node.get_logger().info(f'{what}: waiting for {where} ({deadline - said:.0f} s left)')
            time.sleep(0.05)

    def call(self, client, request, deadline: float, what: str, resend: bool = True, check=None):
        """The answer to ``request`` before ``deadline``; an idempotent request (``resend``) is sent
        again every RESEND_PERIOD s, as a server that restarted never saw the first one; ``check()`` may
        raise to give up sooner."""
        while True:
            self.service(client, deadline, what, check)
            future = client.call_async(request)
            done = threading.Event()
            future.add_done_callback(lambda _: done.set())
            wait = max(0.0, deadline - time.monotonic())
            end = time.monotonic() + (min(wait, RESEND_PERIOD) if resend else wait)
            while not done.wait(0.1) and time.monotonic() < end:
                self.alive()
                if check is not None:
                    check()
            if future.done():
                return future.result()
            client.remove_pending_request(future)
            if time.monotonic() >= deadline:
                raise EpisodeError(f'{what}: no answer from {client.srv_name} in time')


class Worker:
    """One simulator/controller pair in ``namespace`` (relative to the node's, '' for its own)."""

    def __init__(self, waiting: _Waiting, namespace: str, episode_timeout: float, startup_timeout: float,
                 simulator_node: str, controller_node: str):
        node, self.waiting = waiting.node, waiting
        self.episode_timeout, self.startup_timeout = episode_timeout, startup_timeout
        prefix = namespace.rstrip('/') + '/' if namespace else ''
        self.name = node.resolve_topic_name(prefix + 'simulator').rsplit('/', 1)[0] or '/'
        self._reset = node.create_client(Trigger, prefix + RESET_SERVICE)
        self._abort = node.create_client(Trigger, prefix + ABORT_SERVICE)
        self._set_gains = node.create_client(SetParametersAtomically,
                                             f'{prefix}{controller_node}/set_parameters_atomically')
        self._get = {'simulator': node.create_client(GetParameters, f'{prefix}{simulator_node}/get_parameters'),
                     'controller': node.create_client(GetParameters, f'{prefix}{controller_node}/get_parameters')}
        self._list = {'simulator': node.create_client(ListParameters, f'{prefix}{simulator_node}/list_parameters'),
                      'controller': node.create_client(ListParameters, f'{prefix}{controller_node}/list_parameters')}
        self._set_simulator = node.create_client(SetParameters, f'{prefix}{simulator_node}/set_parameters')
        self.status_name = node.resolve_service_name(prefix + simulator_node)  # its status on /diagnostics
        self.results = {}
        self.status = (0.0, '', {})  # (monotonic time, message, values) of the simulator's last status
        self._results = node.create_subscription(Float64MultiArray, prefix + RESULT_TOPIC,
                                                 self._on_result, RESULT_QOS)
        self.batch_size = self.simulator_id = self.controller_id = self._model = self.plant = None
        self.plant_options, self.stack = {}, None
        self.episodes = self.failed_attempts = self.failures_in_a_row = 0
        self.lockstep_seconds = 0.0
        self.heard = None   # when the simulator's status last came (None: not yet)
        self.pooled = False   # one of several workers: a silent one ends its waits (a lone one is waited for)

    # -- connection -------------------------------------------------------------------------------
    def connect(self, model: dict, objectives: str, check=None, drawing: float = 0.0) -> None:
        """Wait for the pair's services (``drawing`` s more than ``startup_timeout``: its set's drawing), check
        they run ``model`` (the model block and the scenario set's parameters, no more and no fewer), have the
        simulator compute the metric kinds ``objectives``, learn the batch size and the two nodes' ids."""
        deadline = time.monotonic() + self.startup_timeout + drawing
        for client in (self._reset, self._abort, self._set_gains, self._set_simulator, *self._get.values(),
                       *self._list.values()):
            self.waiting.service(client, deadline, 'connecting', check)
        self._model = model
        self.stack = family(model.get('controller', 'luukkonen'))   # a flight stack: the gains are its parameters
        sim, ctrl = self._checked('simulator', deadline, ('plant',)), self._checked('controller', deadline)
        self.plant = sim['plant']
        self.plant_options = self._plant_options(deadline)
        for node, client in self._list.items():
            names = set(self.waiting.call(client, ListParameters.Request(prefixes=['scenarios']), deadline,
                                          f'{node} parameters').result.names)
            ours = {k for k in model if k.startswith('scenarios.')}
            if names != ours:
                extra = sorted(names ^ ours)[0]
                raise ValueError(f'the {node} node of {self.name} and the optimiser differ in their scenario sets '
                                 f'({extra!r} only in {"the " + node if extra in names else "the optimiser"}): '
                                 'give all nodes the same /** block')
        self.objectives = objectives
        self._set_objectives(deadline)
        if sim['batch_size'] != ctrl['batch_size']:
            raise ValueError(f"batch_size differs in {self.name}: simulator {sim['batch_size']}, "
                             f"controller {ctrl['batch_size']}")
        self.batch_size = sim['batch_size']
        self.simulator_id, self.controller_id = sim['instance_id'], ctrl['instance_id']

    def _set_objectives(self, deadline: float) -> None:
        """Have the simulator compute the metric kinds this run needs (``objectives``)."""
        request = SetParameters.Request(parameters=[Parameter('objectives', value=self.objectives).to_parameter_msg()])
        reply = self.waiting.call(self._set_simulator, request, deadline, 'setting the simulator\'s objectives')
        if not reply.results[0].successful:
            raise ValueError(f'the simulator of {self.name} refused objectives {self.objectives!r}: '
                             f'{reply.results[0].reason}')

    def _missing_kind(self, values: np.ndarray) -> str | None:
        """A metric kind this run needs that the episode's rows lack (NaN where IAE is not): someone set the
        simulator's ``objectives`` to another kind while the run went on."""
        metrics = result_fields(values)[0]
        if not np.isfinite(metrics[:, 0]).any():
            return None
        for kind in (KINDS if self.objectives == 'all' else (self.objectives,)):
            if np.isnan(metrics[:, KINDS.index(kind)]).all():
                return kind
        return None

    def _checked(self, node: str, deadline: float, extra=()) -> dict:
        """The node's batch size, instance id, model block and ``extra`` parameters, refused (ValueError)
        if the model differs."""
        names = [*self._model, 'batch_size', 'instance_id', *extra]
        reply = self.waiting.call(self._get[node], GetParameters.Request(names=names), deadline, f'{node} parameters')
        if len(reply.values) != len(names):
            raise EpisodeError(f'the {node} node answered {len(reply.values)} of {len(names)} parameters')
        values = {n: ros_value(parameter_value_to_python(v)) for n, v in zip(names, reply.values)}
        for key, value in self._model.items():
            if values[key] != value:
                raise ValueError(f'the {node} node has {key} = {values[key]!r}, the optimiser {value!r}: '
                                 'give all nodes the same /** block')
        return values

    def _plant_options(self, deadline: float) -> dict:
        """The simulator's plant options (its ``<plant>.<option>`` parameters), checked as the node checks them."""
        from ..plants import check_options, options_table
        table = options_table(self.plant)
        names = [f'{self.plant}.{name}' for name in table]
        if not names:
            return {}
        reply = self.waiting.call(self._get['simulator'], GetParameters.Request(names=names), deadline,
                                  'simulator plant options')
        if len(reply.values) != len(names):
            raise EpisodeError(f'the simulator node answered {len(reply.values)} of {len(names)} plant options')
        given = {n: ros_value(parameter_value_to_python(v)) for n, v in zip(table, reply.values)}
        return check_options(self.plant, table, given)

    def _replaced(self, node: str, seen: float) -> bool:
        """Whether the node now answering as ``node`` is the one with id ``seen`` and passes the checks
        (a restarted node has a new id); it becomes the node results must come from."""
        try:
            extra = ('plant',) if node == 'simulator' else ()
            values = self._checked(node, time.monotonic() + RESEND_PERIOD * 5, extra)
        except (EpisodeError, ValueError):
            return False
        if values['instance_id'] != seen or values['batch_size'] != self.batch_size or \
                values.get('plant', self.plant) != self.plant:
            return False
        setattr(self, f'{node}_id', seen)
        self.waiting.node.get_logger().info(f'the {node} of {self.name} was restarted: results now come from '
                                            f'{node} {seen:.0f}')
        return True

    # -- episodes ---------------------------------------------------------------------------------
    def episode(self, gains: np.ndarray, windup) -> np.ndarray:
        """RESULT rows [batch_size x S, width] of one episode with ``gains`` [batch_size, 12] (PD, then
        integral gains; a flight stack: whole gain vectors) and the anti-windup ``windup`` (limit, gate; a stack: None);
        EpisodeError if none."""
        waiting = self.waiting
        deadline = time.monotonic() + self.startup_timeout
        gains_id = random_id()
        self.send_gains(gains, windup, gains_id, deadline)
        with waiting.lock:
            self.results.clear()
        episode = self._start(deadline)
        started = time.monotonic()
        with waiting.lock:
            self.status = (started, *self.status[1:])
        over = None  # when the simulator's status first said the episode is over
        while not waiting.until(lambda: episode in self.results, 0.2):
            seen, message, values = self.status
            now = time.monotonic()
            self._check_alive()
            if now - seen > self.episode_timeout:
                raise EpisodeError(f'no word from the simulator of {self.name} about episode {episode:.0f} for '
                                   f'{now - seen:.1f} s (episode_timeout {self.episode_timeout} s)')
            if values.get('episode') == f'{episode:.0f}' and values.get('running') == 'false':
                over = over or now
                if now - over > RESULT_WAIT:
                    raise EpisodeError(self._lost(episode, message))
        with waiting.lock:
            header, values = self.results.pop(episode)
        if len(values) == 0:
            raise EpisodeError(f'the simulator of {self.name} aborted episode {episode:.0f}: '
                               f'{self._abort_reason(episode)}')
        for node, seen in (('simulator', header[1]), ('controller', header[2])):
            if seen != getattr(self, f'{node}_id') and seen:
                self._replaced(node, seen)
        expected = (self.simulator_id, self.controller_id, gains_id)
        if tuple(header[1:]) != expected:
            raise EpisodeError(
                f'episode {episode:.0f} was run by simulator {header[1]:.0f} and controller {header[2]:.0f} with gain '
                f'set {header[3]:.0f}, not by simulator {expected[0]:.0f} and controller {expected[1]:.0f} with '
                f'{expected[2]:.0f}: another node answers in namespace {self.name!r}')
        missing = self._missing_kind(values)
        if missing:   # the optimiser owns this parameter: set it back, and the dispatcher runs the batch again
            self._set_objectives(time.monotonic() + self.startup_timeout)
            raise EpisodeError(f'the simulator of {self.name} sent no {missing} in episode {episode:.0f} (its '
                               f'objectives parameter was changed while the run went on): set back to '
                               f'{self.objectives!r}')
        self.lockstep_seconds += time.monotonic() - started
        self.episodes += 1
        return values

    def abort_running(self) -> None:
        """Ask the simulator to end an episode still running (one this worker gave up on)."""
        if self._abort.service_is_ready():
            try:
                self.waiting.call(self._abort, Trigger.Request(), time.monotonic() + 2.0, 'aborting', resend=False)
            except EpisodeError:
                pass

    def _lost(self, episode: float, message: str) -> str:
        """Why the result of an episode the simulator says is over never came."""
        topic = self._results.topic_name
        count = self.waiting.node.count_publishers(topic)
        who = (f'{count} publishers on {topic!r}: a stranger publishes results in this namespace' if count > 1
               else f'lost on {topic!r}')
        return (f'the simulator of {self.name} reports episode {episode:.0f} over ({message}) but its result did '
                f'not arrive within {RESULT_WAIT} s ({who})')

    def _abort_reason(self, episode: float) -> str:
        tag = f'episode {episode:.0f} aborted'
        if self.waiting.until(lambda: tag in self.status[1], REASON_WAIT):
            return self.status[1].split(': ', 1)[-1]
        return 'no reason given (see the simulator log)'

    def send_gains(self, gains: np.ndarray, windup, gains_id: float, deadline: float) -> None:
        """Every gain of the batch [batch_size, 12], the anti-windup and their id, in one atomic set; for the
        flight-stack family every parameter of the stack's batch [batch_size, len(NAMES)] (no anti-windup: None)."""
        if self.stack is not None:
            columns = {name: gains[:, j] for j, name in enumerate(self.stack.parameters.NAMES)}
        else:
            columns = {name: gains[:, j] for j, name in enumerate(GAIN_NAMES + KI_NAMES)}
            columns.update(zip(('integral_limit', 'integral_gate'), windup))
        request = SetParametersAtomically.Request(parameters=[
            *(Parameter(name, value=[float(v) for v in values]).to_parameter_msg() for name, values in columns.items()),
            Parameter('gains_id', value=gains_id).to_parameter_msg()])
        result = self.waiting.call(self._set_gains, request, deadline, "setting the controller's gains",
                                   check=self._check_alive).result
        if not result.successful:
            raise ValueError(f'the controller of {self.name} refused the gains: {result.reason}')

    def _start(self, deadline: float) -> float:
        """Reset the simulator; while it refuses (starting, an episode running, no controller), ask again;
        a refusal because the lockstep cannot be trusted fails the attempt at once."""
        while True:
            # Not sent again unanswered: a reset that did arrive has started an episode.
            response = self.waiting.call(self._reset, Trigger.Request(), deadline, 'starting an episode', resend=False)
            if response.success:
                return float(response.message)
            if time.monotonic() > deadline or response.message.startswith(UNTRUSTED):
                raise EpisodeError(f'the simulator of {self.name} refused to start an episode: {response.message}')
            self.waiting.pause(0.05)

    # -- callbacks (executor thread) --------------------------------------------------------------
    def _on_result(self, msg) -> None:
        try:
            header, values = unpack(msg, RESULT)
        except ValueError as err:
            self.waiting.node.get_logger().warning(f'ignoring an episode result: {err}', throttle_duration_sec=5.0)
            return
        with self.waiting.lock:
            self.results[float(header[0])] = (header.copy(), values.copy())
            self.waiting.lock.notify_all()

    def on_status(self, status) -> None:
        with self.waiting.lock:
            self.heard = time.monotonic()
            self.status = (self.heard, status.message, {kv.key: kv.value for kv in status.values})
            self.waiting.lock.notify_all()

    def gone(self) -> str | None:
        """Why this worker is taken for dead (its simulator, heard before, silent for SILENT s), or None."""
        heard = self.heard
        if heard is not None and time.monotonic() - heard > SILENT:
            return (f'the simulator of {self.name} has published no status for {time.monotonic() - heard:.0f} s: '
                    'its process is gone')
        return None

    def _check_alive(self) -> None:
        reason = self.gone() if self.pooled else None
        if reason:
            raise EpisodeError(reason)


def _windup(integral_limit, integral_gate) -> tuple:
    """The controller's anti-windup parameters: 4 values each, infinite for none."""
    return tuple([float('inf')] * 4 if w is None else [float(v) for v in w] for w in (integral_limit, integral_gate))


class RosEvaluator:
    """Evaluates gain sets by running episodes on a pool of simulator/controller pairs.

    ``node`` belongs to the caller (the optimiser node), whose executor spins in another thread;
    ``workers`` are the pairs' namespaces relative to the node's (none: the pair in its own).
    ``evaluation`` makes the objectives, as for :class:`~dronetune_ros.optim.drone.InProcessEvaluator`.
    ``objectives`` is what the simulator computes (default: the evaluation's kind; ``'all'`` for
    :meth:`run` with success and every kind). With a flight-stack family (the connected scenario's
    ``controller``: px4, ardupilot, se3) a candidate is the values of the stack's parameters ``tuned`` over the
    vehicle's defaults.
    """

    def __init__(self, node: Node, episode_timeout: float = OPTIMISER['episode_timeout'].default,
                 max_retries: int = OPTIMISER['max_retries'].default,
                 startup_timeout: float = OPTIMISER['startup_timeout'].default, simulator_node: str = 'simulator',
                 controller_node: str = 'controller',
                 workers=(), *, evaluation: Evaluation = Evaluation(), objectives: str | None = None, tuned=()):
        if not episode_timeout > 0 or not startup_timeout > 0:
            raise ValueError(f'episode_timeout and startup_timeout must be > 0, got {episode_timeout}, {startup_timeout}')
        names = list(workers) or ['']
        if len(set(names)) != len(names):
            raise ValueError(f'workers must be distinct namespaces, got {names}')
        self.node = node
        self.evaluation = evaluation
        self.objectives = objectives or evaluation.objective
        self.waiting = _Waiting(node)
        self.workers = [Worker(self.waiting, ns, episode_timeout, startup_timeout, simulator_node, controller_node)
                        for ns in names]
        self._by_status = {w.status_name: w for w in self.workers}
        for worker in self.workers:
            worker.pooled = len(self.workers) > 1
        self.pool = Dispatcher(self.workers, max_retries, pause=self.waiting.pause, alive=self.waiting.alive,
                               warn=node.get_logger().warning)
        node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_status, DEFAULT_DEPTH)
        self.batch_size = self.steps = self.scenario_set = self.plant = None
        self.plant_options, self.tuned, self.stack = {}, tuple(tuned), None

    def connect(self, params: QuadrotorParams, scenario: Scenario, check=None,
                scenario_set: ScenarioSet | None = None) -> None:
        """Connect every worker (see :meth:`Worker.connect`) to run ``scenario_set`` (default: the one
        scenario of ``params``/``scenario``); they must share one batch size."""
        self.scenario_set = scenario_set if scenario_set is not None else ScenarioSet.nominal(params, scenario)
        model = {**model_block(params, scenario), **flatten(self.scenario_set.describe())}
        connected = []
        drawing = 0.0 if self.scenario_set.is_nominal else DRAW_SECONDS * len(self.scenario_set)
        for worker in self.workers:
            try:
                worker.connect(model, self.objectives, check, drawing)
                connected.append(worker)
            except EpisodeError as err:   # not there in time (killed while it started?): the others may run
                if len(self.workers) == 1 or (worker is self.workers[-1] and not connected):
                    raise
                self.node.get_logger().warning(f'{err}: {worker.name} left out; the other workers go on')
                worker.failures_in_a_row = self.pool.max_retries + 1
        sizes = {w.name: w.batch_size for w in connected}
        if len(set(sizes.values())) != 1:
            raise ValueError(f'the workers have different batch sizes: {sizes}')
        plants = {w.name: (w.plant, w.plant_options) for w in connected}
        if any(p != plants[connected[0].name] for p in plants.values()):
            raise ValueError(f'the workers fly different plants: {plants}')
        self.batch_size, self.steps, self.plant = connected[0].batch_size, scenario.steps, connected[0].plant
        self.stack = family(scenario.controller)
        self.plant_options = connected[0].plant_options

    def __call__(self, X) -> np.ndarray:
        """Objectives [N, 4] of candidates X [N, 8 or 12] (PD gains, then the integral gains)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        e = self.evaluation
        if self.stack is not None:
            return e.objectives(self.run(self._full(X)))
        return e.objectives(self.run(X[:, :8], X[:, 8:12] if X.shape[1] == 12 else None, e.integral_limit,
                                     e.integral_gate))

    def _full(self, X) -> np.ndarray:
        """The whole flight-stack gain vectors of candidates X of the tuned parameters."""
        return self.stack.tuning.TUNING.full(X, self.tuned, self.scenario_set.params)

    def run(self, gains, ki=None, integral_limit=None, integral_gate=None) -> SetResult:
        """Every candidate (a row of ``gains`` [C, 8], ``ki`` [C, 4]) in every scenario of the set, with the
        anti-windup (None: none), as ``scenarios.evaluate.SetEvaluation.run`` gives it in process."""
        if self.batch_size is None:
            raise RuntimeError('RosEvaluator: call connect() first')
        if self.stack is not None:   # whole gain vectors of a flight stack, its integrators among them
            candidates, windup = np.atleast_2d(np.asarray(gains, dtype=float)), None
        else:
            gains = np.atleast_2d(np.asarray(gains, dtype=float)).reshape(-1, len(GAIN_NAMES))
            ki = np.zeros((len(gains), 4)) if ki is None else np.atleast_2d(np.asarray(ki, dtype=float))
            candidates, windup = np.hstack([gains, ki]), _windup(integral_limit, integral_gate)
        n, s = self.batch_size, len(self.scenario_set)
        batches = [candidates[a:a + n] for a in range(0, len(candidates), n)]
        padded = [np.vstack([b, np.repeat(b[-1:], n - len(b), axis=0)]) for b in batches]
        rows = np.vstack([r[:len(b) * s] for r, b in zip(self._run(padded, windup), batches)])
        metrics, saturation, diverged, divergence_time = result_fields(rows)
        c = len(candidates)
        return SetResult.of(self.scenario_set, metrics.reshape(c, s, *metrics.shape[1:]), saturation.reshape(c, s),
                            diverged.reshape(c, s), divergence_time.reshape(c, s), self.objectives == 'all')

    def _run(self, batches: list, windup) -> list:
        """Every batch's RESULT rows, run on the pool (:class:`~dronetune_ros.pool.Dispatcher`)."""
        return self.pool.run(batches, lambda worker, batch: worker.episode(batch, windup))

    def hand_over(self, gains) -> None:
        """Leave every worker's controller holding one gain set (the run's chosen one, 8 or 12 gains; a flight
        stack: its tuned parameters over the vehicle's defaults)."""
        gains = np.asarray(gains, dtype=float).ravel()
        if self.stack is not None:
            full, windup = self._full(gains), None
        else:
            full = np.concatenate([gains, np.zeros(12 - len(gains))])[None, :]
            windup = _windup(self.evaluation.integral_limit, self.evaluation.integral_gate)
        for worker in self.pool.live():
            if worker.gone():
                self.node.get_logger().warning(f'{worker.gone()}: its controller keeps the gains it had')
                continue
            worker.send_gains(full, windup, random_id(), time.monotonic() + worker.startup_timeout)

    def _on_status(self, msg) -> None:
        for status in msg.status:
            worker = self._by_status.get(status.name)
            if worker is not None:
                worker.on_status(status)

    def stats(self) -> dict:
        episodes = sum(w.episodes for w in self.workers)
        steps = episodes * (self.steps or 0)
        seconds = sum(w.lockstep_seconds for w in self.workers)
        return {'backend': 'ros', 'plant': self.plant, 'batch_size': self.batch_size, 'workers': len(self.workers), 'episodes': episodes,
                'lockstep_steps': steps, 'lockstep_seconds': seconds,
                'lockstep_steps_per_s': steps / seconds if seconds else 0.0,
                'failed_attempts': sum(w.failed_attempts for w in self.workers)}


@contextmanager
def ros_backend(params: QuadrotorParams | None = None, scenario: Scenario | None = None, batch_size: int = 50,
                namespace: str | None = None, episode_timeout: float = 10.0, max_retries: int = 3,
                log_dir: str | Path | None = None, cpu: int | None = None,
                scenario_set: ScenarioSet | None = None, simulator: dict | None = None, composed: bool = True,
                workers: int = 1, **options):
    """A connected :class:`RosEvaluator` over simulator and controller processes started for it.

    For callers that are not ROS nodes (reports, validate, scripts, tests): the two nodes are started
    with a parameter file of ``params``/``scenario`` and ``scenario_set``, as one ``pair`` process or
    (not ``composed``) two (on ``cpu``; None: a pair anywhere, two nodes on :func:`lockstep_cpu`'s
    CPU; -1: anywhere), in ``namespace`` (default: a random one of this process's own, so that nothing
    else in the domain answers, and the nodes skip the namespace guard's wait), without a clock, and
    stopped by pid on exit. ``workers`` > 1 starts that many pair processes instead, one on each CPU
    (``w0`` ... under the namespace), each running ``batch_size`` drones. ``simulator`` adds to the
    simulator's parameters (e.g. ``{'plant': 'rotorpy', 'rotorpy': {'aero': False}}``). ``options`` go
    to the evaluator (``evaluation``, ``objectives``).
    """
    params, scenario = params or QuadrotorParams(), scenario or Scenario()
    scenario_set = scenario_set if scenario_set is not None else ScenarioSet.nominal(params, scenario)
    # A namespace of its own nobody can know before the nodes appear in it: no older node can be there,
    # so they need not spend the guard's seconds looking for one (the checks during episodes stay).
    guard = {} if namespace else {'namespace_guard': 0.0}
    namespace = namespace or f'/dronetune_evaluator_{os.getpid()}_{secrets.token_hex(8)}'
    with tempfile.TemporaryDirectory(prefix='dronetune-ros-') as tmp:
        logs = Path(log_dir or tmp)
        config = atomic_write(Path(tmp) / 'parameters.yaml', parameter_file({
            '/**': {**model_block(params, scenario), **scenario_set.describe(), 'batch_size': int(batch_size)},
            '/**/simulator': {'publish_clock': False, **guard, **(simulator or {})}, '/**/controller': guard}))
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f'workers must be an integer >= 1, got {workers!r}')
        if workers > 1:
            if not composed:
                raise ValueError('workers > 1 runs pair processes: composed must be True')
            procs = [start_node('pair', logs / w, [config], f'{namespace}/{w}', cpu=where)
                     for w, where in staggered(zip(worker_namespaces(workers), worker_cpus(workers)))]
        else:
            where = lockstep_cpu(cpu) if cpu is not None or not composed else None
            procs = [start_node(name, logs, [config], namespace, cpu=where)
                     for name in (('pair',) if composed else ('simulator', 'controller'))]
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
            evaluator = RosEvaluator(node, episode_timeout, max_retries, workers=worker_namespaces(workers)
                                     if workers > 1 else (), **options)
            evaluator.connect(params, scenario, check, scenario_set)
            yield evaluator
        finally:
            spinner.stop()
            node.destroy_node()
            context.try_shutdown()
            stop_all(procs)
