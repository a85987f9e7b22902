"""A rosbag2 bag (MCAP storage) of each generation's best episode, readable by ``ros2 bag``, Foxglove
and PlotJuggler.

For every generation, the candidate with the lowest weighted cost is simulated again in process
(``model.rollout`` with traces) and its steps are written
as the live system publishes them: ``simulator/state`` and ``controller/command`` (one-drone
batches behind headers ``[generation, step]`` and ``[generation, step, 0, 0]``; the state is the
true state with the setpoints, in the base scenario of the run), ``simulator/odom``,
``simulator/poses`` and ``clock``, stamped in simulated time, the generations one after another.
Messages are rclpy's own, serialised by rclpy; the bag is written by the ``rosbags`` library.
For a run on the model in its base scenario alone that is the episode the ROS path ran, bit for bit;
for a scenario set or another plant it is not, and the bag's metadata (``custom_data``, key
:data:`WHAT`) and the optimiser's log say so (:func:`what_is_recorded`).
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from geometry_msgs.msg import Pose, PoseArray
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock

from ..model import rollout
from ..model.arrays import reference_rows
from .interface import CLOCK_TOPIC, COMMAND, COMMAND_TOPIC, ODOM_TOPIC, POSES_TOPIC, STATE, STATE_TOPIC
from .messages import fill_odometry, fill_poses, pack

#: (topic relative to the namespace, ROS type name) of the bag's connections.
TOPICS = {'state': (STATE_TOPIC, 'std_msgs/msg/Float64MultiArray'),
          'command': (COMMAND_TOPIC, 'std_msgs/msg/Float64MultiArray'),
          'odom': (ODOM_TOPIC, 'nav_msgs/msg/Odometry'),
          'poses': (POSES_TOPIC, 'geometry_msgs/msg/PoseArray'),
          'clock': (CLOCK_TOPIC, 'rosgraph_msgs/msg/Clock')}


#: The key of the bag's ``custom_data`` that says what its episodes are.
WHAT = 'dronetune_ros.episodes'


def what_is_recorded(plant: str, scenario_set) -> tuple[bool, str]:
    """(whether the bag holds the episodes the run flew, the sentence that says what it holds)."""
    scenarios = len(scenario_set)
    if plant == 'model' and scenario_set.is_nominal:
        return True, "each generation's best candidate: the episode the run flew"
    flew = f'{scenarios} scenario{"s" if scenarios > 1 else ""} on plant {plant}'
    return False, (f"each generation's best candidate flown again on the model in the base scenario, not the "
                   f'episodes the run flew ({flew})')


def best_of_generations(X: np.ndarray, F: np.ndarray, sizes, weights) -> np.ndarray:
    """The gains [G, 8] of each generation's lowest weighted cost."""
    bounds = np.cumsum([0, *sizes])
    cost = F @ np.asarray(weights, dtype=float)
    return np.array([X[a + int(np.argmin(cost[a:b]))] for a, b in zip(bounds[:-1], bounds[1:])])


def write_bag(path: Path, gains: np.ndarray, params, scenario, namespace: str = '/', integral_limit=None,
              integral_gate=None, what: str = '') -> Path:
    """Write the episodes of ``gains`` [G, 8 or 12] (one per generation; PD, then the integral gains with
    their anti-windup; with a family's ``controller`` (px4, ardupilot, se3), whole gain vectors of the
    stack flown by its controller) as a bag directory at ``path``, with ``what`` they are in its metadata.

    The bag is written beside ``path`` and renamed into place when complete; an older bag there is replaced.
    """
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    gains = np.atleast_2d(gains)
    from ..controllers import family
    stack = family(scenario.controller)
    if stack is not None:
        traces = stack.rollout.rollout(gains, params, scenario, traces=True).traces
    else:
        ki = gains[:, 8:12] if gains.shape[1] == 12 else None
        traces = rollout(gains[:, :8], params, scenario, ki, traces=True, integral_limit=integral_limit,
                         integral_gate=integral_gate).traces
    steps, dt_ns = scenario.steps, round(scenario.dt * 1e9)
    prefix = namespace.rstrip('/') + '/'
    staging = path.with_name(f'.{path.name}.partial')
    shutil.rmtree(staging, ignore_errors=True)
    partial = staging / path.name
    store = get_typestore(Stores.ROS2_JAZZY)
    odom, poses, clock = Odometry(child_frame_id='drone0/base_link'), PoseArray(poses=[Pose()]), Clock()
    odom.header.frame_id = poses.header.frame_id = 'odom'
    writer = Writer(partial, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)  # zstd chunks, as ros2 bag's presets
    if what:
        writer.set_custom_data(WHAT, what)
    with writer:
        connections = {key: writer.add_connection(prefix + topic, kind, typestore=store)
                       for key, (topic, kind) in TOPICS.items()}

        def write(key, msg, stamp):
            writer.write(connections[key], stamp, serialize_message(msg))

        for generation, (states, commands) in enumerate(zip(traces.states, traces.commands)):
            for k in range(steps + 1):
                if not np.all(np.isfinite(states[k])):
                    break  # the drone diverged: its episode ends here
                stamp = (generation * (steps + 1) + k) * dt_ns
                clock.clock.sec, clock.clock.nanosec = divmod(stamp, 1_000_000_000)
                odom.header.stamp = poses.header.stamp = clock.clock
                fill_odometry(odom, states[k])
                fill_poses(poses.poses, states[k:k + 1])
                write('clock', clock, stamp)
                write('state', pack(STATE, [generation, k], np.hstack([states[k], reference_rows(scenario.reference)])[None, :]), stamp)
                write('odom', odom, stamp)
                write('poses', poses, stamp)
                if k < steps:
                    write('command', pack(COMMAND, [generation, k, 0, 0], commands[k:k + 1]), stamp)
    shutil.rmtree(path, ignore_errors=True)
    partial.rename(path)
    staging.rmdir()
    return path


__all__ = ['TOPICS', 'WHAT', 'best_of_generations', 'what_is_recorded', 'write_bag']
