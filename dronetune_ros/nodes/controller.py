"""The controller node: the batched PD/PID law between ``simulator/state`` and ``controller/command``.

Each state ``[episode_id, step]`` + [N, OBSERVATION] (measured state and reference row per drone) is answered by a command
``[episode_id, step, controller_id, gains_id]`` with (T, tau_phi, tau_theta, tau_psi) per drone. The
gains are ROS parameters (double arrays: one value for every candidate, or one per candidate of the
batch; each candidate's gains fly the S drones of its scenarios), with the anti-windup
(``integral_limit``, ``integral_gate``), checked in an on-set callback that refuses non-finite,
negative or wrongly sized values with a reason and keeps the old gains. The law uses the nominal
model only: a real controller does not know the true mass. ``gains_id`` names the gain set (the optimiser sets it with every batch; a change of
gains without it sets it to 0). New gains take effect at the next episode's step 0, so an episode
never mixes two gain sets.
"""
from __future__ import annotations

if __name__ == '__main__':   # a node process (python -m): quiet on SIGINT while it imports (nodes/entry.py)
    from .entry import quiet
    quiet()

import math
import sys
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import Float64MultiArray

from ..controllers import family
from ..model import GAIN_NAMES, KI_NAMES, BatchController
from .interface import COMMAND, COMMAND_TOPIC, LOCKSTEP_QOS, STATE, STATE_TOPIC
from .messages import Inbox, Outbox
from .parameters import declare_identity, declare_model, declare_table, prefer_command_line, reject_unknown
from .runtime import (IDLE_PERIOD, SERVICE_PERIOD, NamespaceGuard, NamespaceTaken, SubscriptionWaiter, run_node,
                      serve_turn, step_on)
from .specs import WINDUP_NAMES, check_controller, controller_table, gain_error, stack_gain_error, windup_error

#: Seconds without a state after which the node goes back to spinning its executor only.
IDLE_AFTER = 0.5
GAIN_PARAMETERS = GAIN_NAMES + KI_NAMES


class ControllerNode(Node):
    """Thin ROS shell around :class:`dronetune_ros.model.BatchController`, or with ``controller: px4`` or
    ``ardupilot`` the stack's controller (:class:`dronetune_ros.controllers.rollout.BatchController`), its gains
    the stack's parameters by their own names."""

    def __init__(self, argv=(), partner_keys=()):
        super().__init__('controller')
        prefer_command_line(self, argv)
        self.params, self.scenario, scenario_set = declare_model(self)
        self.instance_id = declare_identity(self)
        self.stack = family(self.scenario.controller)   # a flight stack's family, or None (Luukkonen's law)
        values = declare_table(self, controller_table(self.scenario.controller, self.params))
        reject_unknown(self, partner_keys)
        check_controller({**values, 'controller': self.scenario.controller})
        self.batch_size, self.repeat = values['batch_size'], len(scenario_set)
        self.n_drones = self.batch_size * self.repeat
        if self.stack is not None:
            names = self.stack.parameters.NAMES
            self.gain_names, self.windup_names = names, ()
            self.law = self.stack.rollout.BatchController(self.params, self.scenario, self._matrix(names),
                                                          repeat=self.repeat)
        else:
            self.gain_names, self.windup_names = GAIN_PARAMETERS, WINDUP_NAMES
            self.law = BatchController(self.params, self.scenario, self._matrix(GAIN_NAMES), self._matrix(KI_NAMES),
                                       repeat=self.repeat, **self._windup())
        self.threads = self.law.threads = values['threads']
        self.law.command(np.zeros((self.n_drones, STATE.width)), np.zeros((self.n_drones, 4)))  # compile or load the kernel now
        self.gains_id = self.get_parameter('gains_id').value
        self._pending = False  # gains set since the current episode began
        self.add_pre_set_parameters_callback(self._name_gain_set)
        self.add_on_set_parameters_callback(self._check_gains)
        self.add_post_set_parameters_callback(self._note_gains)
        self._out = Outbox(COMMAND, self.n_drones)
        self._in = Inbox(STATE, self.n_drones)
        self._states = np.zeros((self.n_drones, STATE.width))  # the law's input: aligned and writable
        self._pub = self.create_publisher(Float64MultiArray, COMMAND_TOPIC, LOCKSTEP_QOS)
        self._sub = self.create_subscription(Float64MultiArray, STATE_TOPIC, self._on_state, LOCKSTEP_QOS,
                                             raw=True)
        self.guard = NamespaceGuard(self, 'controller', COMMAND_TOPIC, values['namespace_guard'])
        self._last = (math.nan, math.nan)  # (episode, step) last answered
        self._busy_until = 0.0
        self._last_step = self.scenario.steps - 1
        self.established = False           # has answered a whole episode
        self.foreign_states = 0
        shown = self.gain_names[:8]
        self.get_logger().info(f'{self.batch_size} candidates x {self.repeat} scenarios; gains of candidate 0: '
                               + ', '.join(f'{n} {v:g}' for n, v in zip(shown, self.law.gains[0]))
                               + (f' (and {len(self.gain_names) - len(shown)} more)' if self.stack else ''))

    def _windup(self) -> dict:
        return {name: self.get_parameter(name).value for name in WINDUP_NAMES}

    def _matrix(self, names) -> np.ndarray:
        return np.column_stack([np.broadcast_to(np.asarray(self.get_parameter(n).value, dtype=float),
                                                (self.batch_size,)) for n in names])

    def _name_gain_set(self, parameters):
        """Gains set without a ``gains_id`` are a gain set of nobody's: their id is 0."""
        names = {p.name for p in parameters}
        if names & set(self.gain_names + self.windup_names) and 'gains_id' not in names:
            parameters = [*parameters, Parameter('gains_id', value=0.0)]
        return parameters

    def _check_gains(self, parameters) -> SetParametersResult:
        for p in parameters:
            if p.name in self.gain_names:
                reason = (stack_gain_error(self.scenario.controller, p.name, p.value, self.batch_size) if self.stack
                          else gain_error(p.name, p.value, self.batch_size))
            elif p.name in WINDUP_NAMES:
                reason = windup_error(p.name, p.value)
            elif p.name == 'gains_id':
                ok = isinstance(p.value, float) and math.isfinite(p.value) and p.value >= 0 and p.value == int(p.value)
                reason = None if ok else f'gains_id = {p.value!r}: must be a whole number >= 0'
            else:
                continue
            if reason:
                self.get_logger().warning(f'refused {p.name}: {reason}')
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _note_gains(self, parameters) -> None:
        if any(p.name in (*self.gain_names, *self.windup_names, 'gains_id') for p in parameters):
            self._pending = True

    def _start_episode(self) -> None:
        """Step 0: the gains set since the last episode take effect; integrators and commands start from zero."""
        if self._pending:
            if self.stack is not None:
                self.law.set_gains(self._matrix(self.gain_names))
            else:
                self.law.set_gains(self._matrix(GAIN_NAMES), self._matrix(KI_NAMES), **self._windup())
            self.gains_id = self.get_parameter('gains_id').value
            self._pending = False
        else:
            self.law.reset()
        self._out.values[:] = 0.0

    def _on_state(self, msg: bytes) -> None:
        if not self.guard.settled:
            return  # not a word before the namespace is known to be ours
        try:
            header, states = self._in.read(msg)
        except ValueError as err:
            self.get_logger().warning(f'ignoring a state batch: {err}', throttle_duration_sec=5.0)
            return
        episode, step = header
        if (episode, step) != self._last:  # a state sent again is answered with the same command
            if step == 0:
                self._start_episode()
            elif episode != self._last[0]:
                self.foreign_states += 1  # an episode whose step 0 this controller never saw
                self.get_logger().warning(f'ignoring states of episode {episode:.0f} (step {step:.0f}) whose start '
                                          'this controller did not see', throttle_duration_sec=5.0)
                return
            np.copyto(self._states, states)
            self.law.command(self._states, self._out.values)  # a drone with a non-finite state keeps its command
            self._out.header[:] = (episode, step, self.instance_id, self.gains_id)
            self._last = (episode, step)
        self._out.publish(self._pub)
        # After the last step of an episode the next request is for the gains: idle at once.
        if step >= self._last_step:
            self._busy_until = 0.0
            self.established = True
        else:
            self._busy_until = time.monotonic() + IDLE_AFTER

    def state_waiter(self) -> SubscriptionWaiter:
        """A waiter on this node's states, for :meth:`answer_waiting` (destroy it when done)."""
        return SubscriptionWaiter(self, self._sub)

    def answer_waiting(self, waiter: SubscriptionWaiter) -> None:
        """Answer the state already waiting, if one is: how a simulator in this process (``pair``) gets
        its command within its own step, with no thread or process to wake."""
        msg = waiter.take(0.0)
        if msg is not None:
            self._on_state(msg)

    def _check_namespace(self) -> None:
        if not self.established and (reason := self.guard.intruder()):
            raise NamespaceTaken(reason)

    def run(self, executor) -> int:
        """Answer states through the fast waiter while they come, through the executor when idle."""
        step_on(self.threads)
        waiter = self.state_waiter()
        serve_at = 0.0
        try:
            self.guard.wait(executor)
            while True:
                if time.monotonic() >= self._busy_until:
                    executor.spin_once(timeout_sec=IDLE_PERIOD)
                    self._check_namespace()
                    continue
                msg = waiter.take(SERVICE_PERIOD)
                if msg is not None:
                    self._on_state(msg)
                if msg is None or time.monotonic() >= serve_at:
                    serve_turn(executor)
                    serve_at = time.monotonic() + SERVICE_PERIOD
        finally:
            waiter.destroy()


def main(argv=None) -> int:
    return run_node('controller', ControllerNode, argv)


if __name__ == '__main__':
    sys.exit(main())
