"""The ROS 2 nodes and what they share. Every node and command imports this package first, so it checks
the PyPI requirements here: a ROS 2 workspace without one stops at start, saying how to install it."""
from ..requirements import check

check('dronetune_ros')
