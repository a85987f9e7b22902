"""The floor of a lockstep step: a bare rclpy round trip of the same messages, between two processes
(the simulator and controller started apart) or two nodes of one process (a ``pair``).

``python -m dronetune_ros.bench.roundtrip pong N NS`` answers every ``[N, OBSERVATION]`` state batch on
``NS/simulator/state`` with an ``[N, 4]`` command batch on ``NS/controller/command``, doing nothing
else, until SIGTERM (then it exits cleanly: a process killed by the signal's default action leaves
its Fast DDS shared-memory segment in /dev/shm). :func:`floor` starts it (on the lockstep CPU, as
the simulator and controller run), sends batches from this process as the nodes send them
(serialized, with :class:`~dronetune_ros.nodes.messages.Outbox` and
:class:`~dronetune_ros.nodes.messages.Inbox`), with the same QoS and wait-set take, and times the
round trips. What the simulator and controller add to it (reading, the model, the law, bookkeeping)
is the cost a cheaper step can cut.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np


def node_in_context(namespace: str, signals: bool = False, name: str = 'roundtrip'):
    """A context and a node ``name`` of their own; ``signals``: rclpy's SIGINT/SIGTERM handlers shut them down."""
    import rclpy
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    from ..nodes.processes import localhost_dds
    localhost_dds()
    context = rclpy.Context()
    rclpy.init(args=[], context=context,
               signal_handler_options=SignalHandlerOptions.ALL if signals else SignalHandlerOptions.NO)
    return context, Node(name, namespace=namespace, context=context)


def pong(n: int, namespace: str) -> None:
    """Answer state batches with command batches until SIGINT or SIGTERM, then exit cleanly."""
    from rclpy.executors import ExternalShutdownException
    from std_msgs.msg import Float64MultiArray

    from ..nodes.interface import COMMAND, STATE
    from ..nodes.messages import Inbox, Outbox
    from ..nodes.runtime import SubscriptionWaiter
    from ..nodes.interface import COMMAND_TOPIC, LOCKSTEP_QOS, STATE_TOPIC
    context, node = node_in_context(namespace, signals=True)
    pub = node.create_publisher(Float64MultiArray, COMMAND_TOPIC, LOCKSTEP_QOS)
    sub = node.create_subscription(Float64MultiArray, STATE_TOPIC, lambda msg: None, LOCKSTEP_QOS, raw=True)
    waiter, states, out = SubscriptionWaiter(node, sub), Inbox(STATE, n), Outbox(COMMAND, n)
    print('ready', flush=True)
    try:
        while True:
            msg = waiter.take(1.0)
            if msg is not None:
                out.header[:2] = states.read(msg)[0]
                out.publish(pub)
    except ExternalShutdownException:
        pass
    finally:
        waiter.destroy()
        node.destroy_node()
        context.try_shutdown()


def floor(n: int = 50, steps: int = 3000, cpu: int | None = None) -> dict:
    """Median and mean ms per round trip of ``[n, OBSERVATION]`` states against ``[n, 4]`` commands."""
    from std_msgs.msg import Float64MultiArray

    from ..nodes.interface import COMMAND, STATE
    from ..nodes.messages import Inbox, Outbox
    from ..nodes.processes import node_environment
    from ..nodes.runtime import SubscriptionWaiter
    from ..nodes.interface import COMMAND_TOPIC, LOCKSTEP_QOS, STATE_TOPIC
    namespace = f'/dronetune_floor_{os.getpid()}'
    peer = subprocess.Popen([sys.executable, '-m', __name__, 'pong', str(n), namespace],
                            stdout=subprocess.PIPE, text=True, env=node_environment())
    mine = os.sched_getaffinity(0) if cpu is not None else None
    try:
        if cpu is not None:
            os.sched_setaffinity(peer.pid, {cpu})
            os.sched_setaffinity(0, {cpu})
        assert peer.stdout.readline().strip() == 'ready'
        context, node = node_in_context(namespace)
        pub = node.create_publisher(Float64MultiArray, STATE_TOPIC, LOCKSTEP_QOS)
        sub = node.create_subscription(Float64MultiArray, COMMAND_TOPIC, lambda msg: None, LOCKSTEP_QOS,
                                       raw=True)
        waiter, box, commands = SubscriptionWaiter(node, sub), Outbox(STATE, n), Inbox(COMMAND, n)
        box.values[:] = np.random.default_rng(0).random((n, STATE.width))
        deadline = time.monotonic() + 30
        while pub.get_subscription_count() == 0 or node.count_publishers(COMMAND_TOPIC) == 0:
            if time.monotonic() > deadline:
                raise RuntimeError('the round-trip peer was not discovered')
            time.sleep(0.05)
        times = []
        for k in range(steps + 200):  # the first 200 warm up (and let discovery settle)
            box.header[:] = (1.0, float(k))
            start = time.perf_counter()
            box.publish(pub)
            while True:
                msg = waiter.take(1.0)
                if msg is None:
                    box.publish(pub)  # a message lost to a late match: send again
                elif commands.read(msg)[0][1] == k:
                    break
            if k >= 200:
                times.append(time.perf_counter() - start)
        waiter.destroy()
        node.destroy_node()
        context.try_shutdown()
    finally:
        if mine is not None:
            os.sched_setaffinity(0, mine)
        peer.terminate()
        peer.wait(10)
    if peer.returncode != 0:
        raise RuntimeError(f'the round-trip peer did not stop cleanly on SIGTERM (exit status {peer.returncode})')
    ms = np.array(times) * 1e3
    return {'floor_ms_per_step': float(np.median(ms)), 'floor_ms_per_step_mean': float(ms.mean()), 'drones': n}


def floor_one_process(n: int = 50, steps: int = 3000) -> dict:
    """The same round trip between two nodes of this process on this thread, as a ``pair`` process
    steps: the state published, taken and answered by the other node, the command taken."""
    from rclpy.node import Node
    from std_msgs.msg import Float64MultiArray

    from ..nodes.interface import COMMAND, STATE
    from ..nodes.messages import Inbox, Outbox
    from ..nodes.runtime import SubscriptionWaiter
    from ..nodes.interface import COMMAND_TOPIC, LOCKSTEP_QOS, STATE_TOPIC
    namespace = f'/dronetune_floor_{os.getpid()}'
    context, ping = node_in_context(namespace, name='ping')
    pong = Node('pong', namespace=namespace, context=context)
    try:
        state_pub = ping.create_publisher(Float64MultiArray, STATE_TOPIC, LOCKSTEP_QOS)
        answers = pong.create_publisher(Float64MultiArray, COMMAND_TOPIC, LOCKSTEP_QOS)
        to_pong = SubscriptionWaiter(pong, pong.create_subscription(Float64MultiArray, STATE_TOPIC,
                                                                    lambda msg: None, LOCKSTEP_QOS, raw=True))
        to_ping = SubscriptionWaiter(ping, ping.create_subscription(Float64MultiArray, COMMAND_TOPIC,
                                                                    lambda msg: None, LOCKSTEP_QOS, raw=True))
        box, out = Outbox(STATE, n), Outbox(COMMAND, n)
        states, commands = Inbox(STATE, n), Inbox(COMMAND, n)
        box.values[:] = np.random.default_rng(0).random((n, STATE.width))
        deadline = time.monotonic() + 30
        while state_pub.get_subscription_count() == 0 or answers.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                raise RuntimeError('the two nodes of this process did not match')
            time.sleep(0.01)
        times = []
        for k in range(steps + 200):
            box.header[:] = (1.0, float(k))
            start = time.perf_counter()
            box.publish(state_pub)
            out.header[:2] = states.read(to_pong.take(1.0))[0]
            out.publish(answers)
            back = to_ping.take(1.0)
            if back is None or commands.read(back)[0][1] != k:
                raise RuntimeError(f'round trip {k} in one process lost its answer')
            if k >= 200:
                times.append(time.perf_counter() - start)
        to_pong.destroy()
        to_ping.destroy()
    finally:
        pong.destroy_node()
        ping.destroy_node()
        context.try_shutdown()
    ms = np.array(times) * 1e3
    return {'floor_ms_per_step': float(np.median(ms)), 'floor_ms_per_step_mean': float(ms.mean()), 'drones': n}


if __name__ == '__main__' and sys.argv[1:2] == ['pong']:
    pong(int(sys.argv[2]), sys.argv[3])
