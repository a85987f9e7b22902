"""Flight stacks' parameter files: QGroundControl's .params (PX4), Mission Planner's .parm (ArduPilot), PX4 logs."""
