"""How long a newcomer takes to see an older node of its kind: what the namespace guard waits for.

Each node refuses to start if another publisher on its kind's topic shows within
:data:`~dronetune_ros.nodes.runtime.GUARD_SECONDS` of its start (see docs/ros.md, "Threat model and
faults"), so that span must outlast discovery. :func:`discovery_ms` holds a publisher on
``NS/simulator/state`` in one process and starts newcomers in fresh processes, each timing from the
creation of its own publisher until it counts two; on the idle machine and with every CPU kept busy
(discovery slows most under load).

``python -m dronetune_ros.bench.discovery old|new NS`` is one side.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time

from .load import busy_cpus
from .roundtrip import node_in_context

#: A newcomer that has not seen the older publisher by then counts as never (inf).
GIVE_UP = 10.0


def _old(namespace: str) -> None:
    """Hold a publisher until SIGINT or SIGTERM (rclpy's handlers end the context), then exit cleanly."""
    from std_msgs.msg import Float64MultiArray

    from ..nodes.interface import STATE_TOPIC
    context, node = node_in_context(namespace, signals=True, name='older')
    node.create_publisher(Float64MultiArray, STATE_TOPIC, 4)
    print('ready', flush=True)
    while context.ok():
        time.sleep(0.05)
    node.destroy_node()
    context.try_shutdown()


def _new(namespace: str) -> None:
    """Print the ms from creating a publisher until the older one is counted too."""
    from std_msgs.msg import Float64MultiArray

    from ..nodes.interface import STATE_TOPIC
    context, node = node_in_context(namespace, name='newcomer')
    node.create_publisher(Float64MultiArray, STATE_TOPIC, 4)
    start = time.monotonic()
    topic = node.resolve_topic_name(STATE_TOPIC)
    while node.count_publishers(topic) < 2 and time.monotonic() - start < GIVE_UP:
        time.sleep(0.002)
    seen = node.count_publishers(topic) >= 2
    print(f'{(time.monotonic() - start) * 1e3:.1f}' if seen else 'inf', flush=True)
    node.destroy_node()
    context.try_shutdown()


def discovery_ms(trials: int = 10, busy: bool = False) -> list[float]:
    """ms for each of ``trials`` newcomers to see the older publisher; ``busy``: every CPU kept busy."""
    from ..nodes.processes import node_environment
    env, namespace = node_environment(), f'/dronetune_discovery_{os.getpid()}'
    command = [sys.executable, '-m', __name__]
    with busy_cpus((os.cpu_count() or 1) if busy else 0):
        older = subprocess.Popen([*command, 'old', namespace], stdout=subprocess.PIPE, text=True, env=env)
        try:
            if older.stdout.readline().strip() != 'ready':
                raise RuntimeError('the older publisher did not start')
            times = []
            for _ in range(trials):
                out = subprocess.run([*command, 'new', namespace], capture_output=True, text=True, env=env, timeout=60)
                if out.returncode:
                    raise RuntimeError(f'a newcomer failed: {out.stderr.strip().splitlines()[-1:]}')
                times.append(float(out.stdout.split()[-1]))
        finally:
            older.terminate()
            older.wait(10)
    if older.returncode != 0:
        raise RuntimeError(f'the older publisher did not stop cleanly on SIGTERM (exit status {older.returncode})')
    return times


if __name__ == '__main__' and sys.argv[1:2] in (['old'], ['new']):
    (_old if sys.argv[1] == 'old' else _new)(sys.argv[2])
