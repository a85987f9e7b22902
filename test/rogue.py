"""A stranger on the domain: publishes well-formed but random lockstep messages into a namespace.

``python rogue.py NAMESPACE BATCH [TOPICS]`` publishes, until it is stopped, for every small
guessable episode id (1-20) in turn, a ``controller/command`` and a ``simulator/state`` batch with a
random step (0-200) and a ``simulator/episode_result`` batch, each with the layout the nodes accept
(TOPICS, e.g. ``result``, limits it to some of ``command,state,result``); at SIGINT it prints how
many rounds it sent. What another tuning, a replayed bag or a careless script
in the same namespace would send.
"""
import sys
import time

import numpy as np
import rclpy
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from dronetune_ros.nodes.interface import COMMAND, LOCKSTEP_QOS, RESULT, RESULT_QOS, STATE
from dronetune_ros.nodes.messages import pack
from dronetune_ros.nodes.runtime import init

#: Seconds between rounds (60 messages): about 12,000 messages/s. A tighter loop starves the process's
#: own DDS discovery (measured: with 1 ms the nodes had not matched it after 25 s, so none of its
#: messages ever arrived), which would leave a test nothing to check.
ROUND_PAUSE = 0.005


def main() -> None:
    namespace, batch = sys.argv[1], int(sys.argv[2])
    topics = set((sys.argv[3] if len(sys.argv) > 3 else 'command,state,result').split(','))
    init()   # SIGINT handled on this thread: rclpy's own handler crashed this process once at SIGINT
    node = Node('stranger', namespace=namespace)

    def publisher(kind: str, topic: str, qos):
        return node.create_publisher(Float64MultiArray, topic, qos) if kind in topics else None

    commands = publisher('command', 'controller/command', LOCKSTEP_QOS)
    states = publisher('state', 'simulator/state', LOCKSTEP_QOS)
    results = publisher('result', 'simulator/episode_result', RESULT_QOS)
    rng = np.random.default_rng(0)
    rounds = 0
    print('flooding', flush=True)   # the test waits for this: a SIGINT before init() would kill the process
    try:
        while rclpy.ok():
            for episode in range(1, 21):
                step = int(rng.integers(0, 201))
                extra = rng.random(COMMAND.header - 2) * 1e6
                if commands:
                    commands.publish(pack(COMMAND, [episode, step, *extra], rng.normal(0, 5, (batch, 4))))
                if states:
                    states.publish(pack(STATE, [episode, step], rng.normal(0, 1, (batch, STATE.width))))
                header = [episode, *(rng.random(RESULT.header - 1) * 1e6)]
                values = rng.random((batch, RESULT.width))
                values[:, -2] = 0.0   # not diverged
                if results:
                    results.publish(pack(RESULT, header, values))
            rounds += 1
            time.sleep(ROUND_PAUSE)
    except KeyboardInterrupt:
        pass
    finally:
        print(f'rounds {rounds}', flush=True)
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
