"""The nodes' interface in one place: topic and service names (relative, so a namespace moves them
all), their QoS profiles, and the layouts of the batch messages (``nodes/messages.py`` packs them).
docs/ros.md lists the same names for users."""
from __future__ import annotations

from typing import NamedTuple

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..model.objectives import ROWS
from ..model.reference import OBSERVATION

# The lockstep: states out of the simulator, commands back from the controller.
STATE_TOPIC = 'simulator/state'
COMMAND_TOPIC = 'controller/command'
# One message per episode: every drone's objectives, and who ran it with which gains.
RESULT_TOPIC = 'simulator/episode_result'
RESET_SERVICE = 'simulator/reset'
ABORT_SERVICE = 'simulator/abort'
# For people and tools watching (RViz, plotjuggler, ros2 topic echo).
ODOM_TOPIC = 'simulator/odom'
POSES_TOPIC = 'simulator/poses'
MARKERS_TOPIC = 'simulator/markers'
PATHS_TOPIC = 'simulator/paths'
STATE_SAMPLE_TOPIC = 'simulator/state_sample'
CLOCK_TOPIC = 'clock'
DIAGNOSTICS_TOPIC = '/diagnostics'
PROGRESS_TOPIC = 'optimiser/progress'
FRONT_TOPIC = 'optimiser/pareto_front'

#: Reliable keep-last, for states and commands (a few deep, so that a stale command never
#: pushes out the awaited one).
LOCKSTEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=4, reliability=ReliabilityPolicy.RELIABLE)
#: Episode results, progress and the front stay available to a late subscriber.
RESULT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: For tools reading at their own pace: the newest message only, never holding the publisher back.
SAMPLE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
#: Depth of the topics with the default reliable profile (odometry, clock, diagnostics).
DEFAULT_DEPTH = 10


class Layout(NamedTuple):
    """Labels of the two dimensions, the row width and the header length of a batch message."""

    rows: str
    columns: str
    width: int
    header: int


STATE = Layout('drone', 'measurement_reference', OBSERVATION, 2)   # 12 measured, the reference row (model.reference)
COMMAND = Layout('drone', 'command', 4, 4)
RESULT = Layout('drone', 'result', ROWS * 4 + 3, 4)       # metrics, saturation, diverged, divergence time


def front_layout(n_var: int) -> Layout:
    """The optimiser's front: ``n_var`` gains (8, or 12 with the integral gains), then 4 objectives."""
    return Layout('point', 'gains_objectives', n_var + 4, 1)
