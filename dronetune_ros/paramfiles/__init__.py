"""Flight stacks' parameter files: QGroundControl's .params (PX4)."""
