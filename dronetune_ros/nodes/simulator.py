"""The simulator node: a batch of quadrotors stepped in lockstep with the controller (design §5).

The batch is ``batch_size`` candidates, each flying every scenario of the set (the ``scenarios``
parameters; without them the one scenario of the model block): ``batch_size`` x S drones, drone
``c S + j`` being candidate c in scenario j. The simulator owns the scenarios and their disturbances.

``simulator/reset`` (std_srvs/Trigger) starts an episode and answers with its id, a fresh random
number; the node then publishes ``simulator/state`` ``[episode_id, step]`` + what each drone's
controller may know (its measured state, noise and delay included, and its setpoints), waits at most
``command_timeout`` for the ``controller/command`` carrying the same pair, integrates one step, and
so on; at the end it publishes ``simulator/episode_result`` (per drone every metric of the kinds
``objectives`` asks for, saturation, divergence; no rows if the episode was aborted) behind
``[episode_id, simulator_id, controller_id, gains_id]``,
and idles. The first command of an episode fixes its controller and gain set: a command of the
episode from another controller or with other gains aborts it, as does a second publisher on a
lockstep topic. ``simulator/abort`` ends a running episode. The node's status (idle, running,
aborted and why, step, step rate, stale commands) goes to ``/diagnostics`` twice a second.

For people and tools (only while someone subscribes): ``simulator/odom`` (one drone, every step),
and at most ``visualization_rate`` times a wall second ``simulator/poses`` (every drone,
geometry_msgs/PoseArray), ``simulator/markers`` (visualization_msgs/MarkerArray, coloured by each
drone's cost so far, grey once diverged), ``simulator/paths`` (MarkerArray: the path each of the first
``PATH_DRONES`` drones has flown this episode, namespace ``paths``, coloured as its marker, and the reference
position of each of the first ``PATH_DRONES`` scenarios over the whole episode, namespace ``references``,
``PATH_POINTS`` points at most each) and ``simulator/state_sample`` (the state batch,
best effort, keep-last 1: an inspection copy tools can read at their own pace). Frames follow
REP 105 (``odom`` -> ``drone<i>/base_link``) and stamps are simulated time, also published on
``clock`` (``/clock`` in the root namespace; in a namespace the tuning's own clock, which its nodes
get as ``/clock`` through a remap).
"""
from __future__ import annotations

if __name__ == '__main__':   # a node process (python -m): quiet on SIGINT while it imports (nodes/entry.py)
    from .entry import quiet
    quiet()

import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose, PoseArray
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger
from visualization_msgs.msg import Marker, MarkerArray

from ..model import reference
from ..plants import make_plant
from .interface import (ABORT_SERVICE, CLOCK_TOPIC, COMMAND, COMMAND_TOPIC, DEFAULT_DEPTH, DIAGNOSTICS_TOPIC,
                        LOCKSTEP_QOS, MARKERS_TOPIC, ODOM_TOPIC, PATHS_TOPIC, POSES_TOPIC, RESET_SERVICE, RESULT,
                        RESULT_QOS, RESULT_TOPIC, SAMPLE_QOS, STATE, STATE_SAMPLE_TOPIC, STATE_TOPIC)
from .messages import Inbox, Outbox, cost_colours, fill_odometry, fill_poses, pack, random_id, result_rows
from .parameters import (declare_identity, declare_model, declare_plant, declare_table, prefer_command_line,
                         reject_unknown)
from .runtime import (IDLE_PERIOD, SERVICE_PERIOD, UNTRUSTED, NamespaceGuard, NamespaceTaken, SubscriptionWaiter,
                      run_node, serve_turn, step_on)
from .specs import SIMULATOR, check_simulator

#: Seconds without a command after which the state is sent again (a controller that has just
#: been matched missed it).
RESEND_PERIOD = 0.1
#: Seconds between two status messages on /diagnostics (the optimiser's sign that an episode progresses).
STATUS_PERIOD = 0.5
#: simulator/paths: the drones (and scenarios) drawn, and the most points a line has (a path drops every other
#: one when full; a reference is sampled evenly).
PATH_DRONES, PATH_POINTS = 50, 500


class SimulatorNode(Node):
    """Thin ROS shell around a plant (``plants.make_plant``; the model's ``BatchSimulator`` by default)."""

    def __init__(self, argv=(), partner_keys=()):
        super().__init__('simulator')
        prefer_command_line(self, argv)
        self.params, self.scenario, self.scenario_set = declare_model(self)
        self.instance_id = declare_identity(self)
        values = declare_table(self, SIMULATOR)
        self.plant, self.plant_options = values['plant'], declare_plant(self, values['plant'])
        reject_unknown(self, partner_keys)
        check_simulator(values)
        self.batch_size, self.publish_clock = values['batch_size'], values['publish_clock']
        self.inspect_drone = values['inspect_drone']
        self.command_timeout, self.realtime_factor = values['command_timeout'], values['realtime_factor']
        self.visualization_rate, self.threads = values['visualization_rate'], values['threads']
        self.add_on_set_parameters_callback(self._check_set)
        self.add_post_set_parameters_callback(self._apply_set)

        self._arrays = self.scenario_set.arrays()
        self.n_drones = self.batch_size * len(self._arrays)
        if not self.inspect_drone < self.n_drones:
            raise ValueError(f"parameter 'inspect_drone' must be in [0, {self.n_drones}), got {self.inspect_drone}")
        self.objectives = values['objectives']
        self.sim = self._simulator(self.objectives)
        self.sim.step(np.zeros((self.n_drones, 4)))  # compile or load the kernels now, not in episode 1
        self._state = Outbox(STATE, self.n_drones)
        self._commands = Inbox(COMMAND, self.n_drones)
        self._command_kept = np.zeros((self.n_drones, COMMAND.width))  # the awaited command, aligned for the plant
        self._state_pub = self.create_publisher(Float64MultiArray, STATE_TOPIC, LOCKSTEP_QOS)
        self._result_pub = self.create_publisher(Float64MultiArray, RESULT_TOPIC, RESULT_QOS)
        self._odom_pub = self.create_publisher(Odometry, ODOM_TOPIC, DEFAULT_DEPTH)
        self._poses_pub = self.create_publisher(PoseArray, POSES_TOPIC, SAMPLE_QOS)
        self._markers_pub = self.create_publisher(MarkerArray, MARKERS_TOPIC, SAMPLE_QOS)
        self._paths_pub = self.create_publisher(MarkerArray, PATHS_TOPIC, SAMPLE_QOS)
        self._sample_pub = self.create_publisher(Float64MultiArray, STATE_SAMPLE_TOPIC, SAMPLE_QOS)
        self._clock_pub = self.create_publisher(ClockMsg, CLOCK_TOPIC, DEFAULT_DEPTH) if self.publish_clock else None
        self._status_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DEFAULT_DEPTH)
        self._command_sub = self.create_subscription(Float64MultiArray, COMMAND_TOPIC, self._on_command,
                                                     LOCKSTEP_QOS, raw=True)
        self._command_topic = self._command_sub.topic_name
        self.guard = NamespaceGuard(self, 'simulator', STATE_TOPIC, values['namespace_guard'])
        self.create_service(Trigger, RESET_SERVICE, self._on_reset)
        self.create_service(Trigger, ABORT_SERVICE, self._on_abort)
        self.create_timer(STATUS_PERIOD, self._publish_status, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._odom = Odometry()
        self._odom.header.frame_id, self._odom.child_frame_id = 'odom', f'drone{self.inspect_drone}/base_link'
        self._poses = PoseArray(poses=[Pose() for _ in range(self.n_drones)])
        self._poses.header.frame_id = 'odom'
        self._markers = MarkerArray(markers=[self._marker(i) for i in range(self.n_drones)])
        self._paths = MarkerArray(markers=[self._line('paths', i) for i in range(min(self.n_drones, PATH_DRONES))]
                                  + self._references())
        self._trail = np.empty((min(self.n_drones, PATH_DRONES), PATH_POINTS, 3))
        self._trail_points = 0
        self._show_at = 0.0
        self._clock_msg = ClockMsg()
        self._dt_ns = round(self.scenario.dt * 1e9)
        self._sim_steps = 0          # steps simulated since start: the /clock time
        self.episode = 0.0           # id of the current or last episode
        self.running = False
        self.completed = 0           # episodes run to the end
        self._command = None         # the awaited command, once it arrived
        self._driver = None          # (controller_id, gains_id) of the episode's first command
        self._abort_reason = None    # set while an episode runs: why it must stop
        self._last_outcome = 'idle'
        self._step_rate = 0.0
        self._serve_at = 0.0
        self.stale_commands = 0      # commands of other (episode, step) pairs, this episode
        self._answer = None          # the controller in this process, if any (run)
        self.get_logger().info(f'plant {self.plant}: {self.batch_size} candidates x {len(self._arrays)} scenarios ({self.scenario_set.name}), '
                               f'{self.scenario.steps} steps of {self.scenario.dt} s; '
                               f'waiting for {self.resolve_service_name("simulator/reset")}')

    # -- parameters ---------------------------------------------------------------------------------
    def _check_set(self, parameters) -> SetParametersResult:
        """Refuse what the descriptors' ranges cannot say (an objectives kind, inspect_drone within the batch);
        rcl refuses a value outside a range before this is asked."""
        values = {name: self.get_parameter(name).value for name in SIMULATOR}
        values.update({p.name: p.value for p in parameters if p.name in values})
        try:
            check_simulator(values)
        except ValueError as err:
            return SetParametersResult(successful=False, reason=str(err))
        return SetParametersResult(successful=True)

    def _apply_set(self, parameters) -> None:
        """A new realtime_factor paces the running episode from its next step (the others apply per episode)."""
        for p in parameters:
            if p.name == 'realtime_factor':
                self.realtime_factor = p.value

    # -- services -----------------------------------------------------------------------------------
    def _why_not_start(self) -> str | None:
        if not self.guard.settled:
            return f'starting: checking namespace {self.get_namespace()!r} for another simulator'
        if self.running:
            return f'episode {self.episode:.0f} is running (step {self.sim.step_index} of {self.scenario.steps})'
        if reason := self.guard.intruder() or self._stranger_on_results():
            return UNTRUSTED + reason  # a second publisher of states or results: nothing to wait for
        if reason := self._second_controller():
            return reason  # maybe a killed controller, listed by DDS until its lease ends (20 s): ask again
        if self._state_pub.get_subscription_count() == 0 or self.count_publishers(self._command_topic) == 0:
            return (f'no controller: nothing subscribes to {self._state_pub.topic_name} '
                    f'and publishes {self._command_topic}')
        return None

    def _on_reset(self, request, response):
        reason = self._why_not_start()
        response.success = reason is None
        if reason is None:
            self.episode = random_id()
            self.running = True
            self._abort_reason = None
            response.message = f'{self.episode:.0f}'
        else:
            response.message = reason
        return response

    def _on_abort(self, request, response):
        response.success = self.running
        if self.running:
            self._abort_reason = 'aborted on request (simulator/abort)'
            response.message = f'episode {self.episode:.0f} aborted'
        else:
            response.message = 'no episode is running'
        return response

    def _intruder(self) -> str | None:
        """Why the lockstep cannot be trusted now: a second publisher on one of its topics."""
        return self.guard.intruder() or self._stranger_on_results() or self._second_controller()

    def _stranger_on_results(self) -> str | None:
        return self._second_publisher(self._result_pub.topic_name, 'a stranger publishes episode results in this '
                                                                   'namespace')

    def _second_controller(self) -> str | None:
        return self._second_publisher(self._command_topic, 'a second controller, or a stranger on its topic')

    def _second_publisher(self, topic: str, who: str) -> str | None:
        """Why ``topic`` has a publisher too many (``who`` it may be), or None."""
        count = self.count_publishers(topic)
        return None if count <= 1 else f'{count} publishers on {topic!r} ({who})'

    def _serve(self, executor) -> None:
        """Give the executor a turn (services, parameters, status) and check the namespace; at most
        every SERVICE_PERIOD of wall time, however short the steps are."""
        now = time.monotonic()
        if now < self._serve_at:
            return
        self._serve_at = now + SERVICE_PERIOD
        serve_turn(executor)
        if self.completed == 0 and not self.running and (reason := self.guard.intruder()):
            raise NamespaceTaken(reason)
        if self.running and self._abort_reason is None:
            self._abort_reason = self._intruder()

    # -- commands -----------------------------------------------------------------------------------
    def _on_command(self, msg: bytes) -> None:
        """Keep the command of the awaited (episode, step); count and drop the others; abort the episode
        when a command of it comes from another controller or gain set than its first one."""
        if not self.running:
            self.stale_commands += 1
            return
        try:
            header, commands = self._commands.read(msg)
        except ValueError as err:
            self.get_logger().warning(f'ignoring a malformed command: {err}', throttle_duration_sec=5.0)
            return
        episode, step, controller, gains = header
        if episode != self.episode:
            self.stale_commands += 1
            return
        if self._driver is None:
            self._driver = (controller, gains)
        elif (controller, gains) != self._driver and self._abort_reason is None:
            what = ('two controllers answer' if controller != self._driver[0] else 'the gains changed during')
            self._abort_reason = (f'{what} episode {self.episode:.0f} (controller {self._driver[0]:.0f} with gains '
                                  f'{self._driver[1]:.0f}, then controller {controller:.0f} with gains {gains:.0f})')
            return
        if step == self.sim.step_index and self._command is None:
            np.copyto(self._command_kept, commands)
            self._command = self._command_kept
        else:
            self.stale_commands += 1

    # -- episodes -----------------------------------------------------------------------------------
    def run(self, executor, answer=None) -> int:
        """Serve resets and run episodes until shutdown. ``answer()``, if given, is called after each
        state is published and before waiting for its command: a controller in this process (``pair``)
        answers there, on this thread."""
        self._answer = answer
        if answer is None:
            step_on(self.threads)  # a pair sets its own
        waiter = SubscriptionWaiter(self, self._command_sub)
        try:
            self.guard.wait(executor)
            while True:
                if self.running:
                    self._episode(executor, waiter)
                else:
                    executor.spin_once(timeout_sec=IDLE_PERIOD)
                    self._serve_at = 0.0
                    self._serve(executor)
        finally:
            waiter.destroy()

    def _publish_state(self) -> None:
        self._state.header[:] = (self.episode, self.sim.step_index)
        self.sim.observe(self._state.values)
        self._state.publish(self._state_pub)
        if self._clock_pub is not None and self._clock_pub.get_subscription_count():
            self._clock_pub.publish(self._clock_msg)
        if self._odom_pub.get_subscription_count():
            self._odom.header.stamp = self._clock_msg.clock
            fill_odometry(self._odom, self.sim.states[self.inspect_drone])
            self._odom_pub.publish(self._odom)
        if self.visualization_rate > 0 and time.monotonic() >= self._show_at:
            self._show_at = time.monotonic() + 1.0 / self.visualization_rate
            self._show()

    def _simulator(self, objectives: str):
        """The plant's batch for the metric kinds ``objectives`` asks for (one kind, or ``all``)."""
        sim = make_plant(self.plant, self.params, self.scenario, self.batch_size, scenarios=self._arrays,
                         kinds='all' if objectives == 'all' else (objectives,), options=self.plant_options)
        sim.threads = self.threads
        return sim

    def _marker(self, i: int) -> Marker:
        """Drone i as a disc of the rotor span, in the odom frame."""
        marker = Marker(ns='drones', id=i, type=Marker.CYLINDER, action=Marker.ADD)
        marker.header.frame_id = 'odom'
        span = 2.0 * self.params.arm_length
        marker.scale.x, marker.scale.y, marker.scale.z = span, span, 0.04
        marker.frame_locked = False
        return marker

    def _line(self, ns: str, i: int) -> Marker:
        """A line strip in the odom frame: drone i's path (``paths``) or scenario i's reference (``references``)."""
        line = Marker(ns=ns, id=i, type=Marker.LINE_STRIP, action=Marker.ADD)
        line.header.frame_id = 'odom'
        line.scale.x = 0.02 if ns == 'paths' else 0.01
        line.color.r = line.color.g = line.color.b = 0.8
        line.color.a = 0.9
        return line

    def _references(self) -> list:
        """The reference positions of the first PATH_DRONES scenarios, PATH_POINTS at most each."""
        refs = self._arrays.references
        stride = max(1, -(-refs.shape[1] // PATH_POINTS))
        lines = []
        for j in range(min(len(self._arrays), PATH_DRONES)):
            line = self._line('references', j)
            line.points = [Point(x=float(x), y=float(y), z=float(z))
                           for x, y, z in refs[j, ::stride][:, [reference.X, reference.Y, reference.Z]]]
            lines.append(line)
        return lines

    def _show_paths(self, stamp, rgba) -> None:
        """Add the drones' positions to their paths (every other point dropped when a path is full) and publish
        them with the references."""
        n = len(self._trail)
        if self._trail_points == PATH_POINTS:
            kept = self._trail[:, ::2].copy()
            self._trail[:, :len(kept[0])] = kept
            self._trail_points = len(kept[0])
        self._trail[:, self._trail_points] = self.sim.states[:n, :3]
        self._trail_points += 1
        for i, line in enumerate(self._paths.markers[:n]):
            line.header.stamp = stamp
            line.color.r, line.color.g, line.color.b, line.color.a = (float(v) for v in rgba[i])
            line.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in self._trail[i, :self._trail_points]]
        for line in self._paths.markers[n:]:
            line.header.stamp = stamp
        self._paths_pub.publish(self._paths)

    def _show(self) -> None:
        """Every drone's pose, marker and state, for RViz/Foxglove and ``ros2 topic echo``."""
        states, stamp = self.sim.states, self._clock_msg.clock
        if self._sample_pub.get_subscription_count():
            self._state.publish(self._sample_pub)
        if self._poses_pub.get_subscription_count():
            self._poses.header.stamp = stamp
            fill_poses(self._poses.poses, states)
            self._poses_pub.publish(self._poses)
        markers, paths = self._markers_pub.get_subscription_count(), self._paths_pub.get_subscription_count()
        if markers or paths:
            colours = cost_colours(self.sim.running_cost(), self.sim.diverged)
        if markers:
            poses = [m.pose for m in self._markers.markers]
            fill_poses(poses, states)
            for marker, rgba in zip(self._markers.markers, colours):
                marker.header.stamp = stamp
                marker.color.r, marker.color.g, marker.color.b, marker.color.a = (float(v) for v in rgba)
            self._markers_pub.publish(self._markers)
        if paths:
            self._show_paths(stamp, colours)

    def _tick(self) -> None:
        """One step of simulated time: the /clock (and odometry stamp) time advances by dt."""
        self._sim_steps += 1
        self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = divmod(self._sim_steps * self._dt_ns,
                                                                          1_000_000_000)

    def _header(self) -> list:
        controller, gains = self._driver or (0.0, 0.0)
        return [self.episode, self.instance_id, controller, gains]

    def _episode(self, executor, waiter) -> None:
        episode, steps = self.episode, self.scenario.steps
        self.command_timeout = self.get_parameter('command_timeout').value
        self.visualization_rate = self.get_parameter('visualization_rate').value
        if self.get_parameter('objectives').value != self.objectives:
            self.objectives = self.get_parameter('objectives').value
            self.sim = self._simulator(self.objectives)
        self.sim.reset()
        self._trail_points = 0
        self.stale_commands = 0
        self._driver = None
        start = due = time.monotonic()
        self._last_outcome = 'running'
        self._publish_status()
        for step in range(steps):
            due = self._pace(executor, due) if step and self.realtime_factor > 0 else time.monotonic()
            self._command = None
            self._publish_state()
            if not self._await_command(executor, waiter):
                reason = self._abort_reason or f'no command within command_timeout {self.command_timeout} s'
                self._finish_aborted(episode, step, reason)
                return
            self.sim.step(self._command)
            self._tick()
        self._serve_at = 0.0
        self._serve(executor)  # a second publisher that appeared late still spoils the episode
        if self._abort_reason:
            self._finish_aborted(episode, steps, self._abort_reason)
            return
        result = self.sim.result()
        self._result_pub.publish(pack(RESULT, self._header(), result_rows(result)))
        seconds = time.monotonic() - start
        self._step_rate = steps / seconds if seconds > 0 else 0.0
        self.running = False
        self.completed += 1
        self._last_outcome = f'episode {episode:.0f} done'
        self._publish_status()
        self.get_logger().info(f'episode {episode:.0f}: {steps} steps in {seconds:.3f} s '
                               f'({seconds / steps * 1e3:.3f} ms/step), {int(result.diverged.sum())} diverged, '
                               f'{self.stale_commands} stale commands ignored')

    def _finish_aborted(self, episode: float, step: int, reason: str) -> None:
        self.get_logger().error(f'episode {episode:.0f} aborted at step {step}: {reason}')
        self.running = False
        self._last_outcome = f'episode {episode:.0f} aborted at step {step}: {reason}'
        self._publish_status()  # before the result, so that the optimiser can read why
        self._result_pub.publish(pack(RESULT, self._header(), np.empty((0, RESULT.width))))

    def _pace(self, executor, previous: float) -> float:
        """Sleep to dt / realtime_factor of wall time after the previous step's due time ``previous``, serving
        the executor, with the factor as it is meanwhile (a change applies within SERVICE_PERIOD, 0 ends the
        wait); this step's due time."""
        while (factor := self.realtime_factor) > 0:
            due = previous + self.scenario.dt / factor
            if (left := due - time.monotonic()) <= 0:
                return due
            time.sleep(min(left, SERVICE_PERIOD))
            self._serve(executor)
        return time.monotonic()

    def _await_command(self, executor, waiter) -> bool:
        """Wait for the command of the current step, serving the executor; False on timeout or abort."""
        now = time.monotonic()
        deadline = now + self.command_timeout
        resend_at = now + RESEND_PERIOD
        while True:
            self._serve(executor)  # may deliver the command through _on_command
            if self._abort_reason is not None:
                return False
            if self._command is not None:
                return True
            now = time.monotonic()
            if now >= deadline:
                return False
            if now >= resend_at:
                self._state.publish(self._state_pub)
                resend_at = now + RESEND_PERIOD
            if self._answer is not None:
                self._answer()
            msg = waiter.take(min(deadline, self._serve_at, resend_at) - now)
            if msg is not None:
                self._on_command(msg)

    # -- status -------------------------------------------------------------------------------------
    def _publish_status(self) -> None:
        if self.running:
            level, message = DiagnosticStatus.OK, f'episode {self.episode:.0f} running'
        elif 'aborted' in self._last_outcome:
            level, message = DiagnosticStatus.WARN, self._last_outcome
        else:
            level, message = DiagnosticStatus.OK, f'idle ({self._last_outcome})'
        values = {'plant': self.plant, 'episode': f'{self.episode:.0f}', 'running': str(self.running).lower(),
                  'step': str(self.sim.step_index), 'steps': str(self.scenario.steps),
                  'batch_size': str(self.batch_size), 'scenarios': str(len(self._arrays)),
                  'stale_commands': str(self.stale_commands),
                  'episodes_completed': str(self.completed), 'steps_per_s': f'{self._step_rate:.1f}',
                  'simulator_id': f'{self.instance_id:.0f}'}
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [DiagnosticStatus(level=level, name=self.get_fully_qualified_name(), message=message,
                                       hardware_id='dronetune_simulator',
                                       values=[KeyValue(key=k, value=v) for k, v in values.items()])]
        self._status_pub.publish(msg)


def main(argv=None) -> int:
    return run_node('simulator', SimulatorNode, argv)


if __name__ == '__main__':
    sys.exit(main())
