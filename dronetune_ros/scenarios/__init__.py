"""ROS-free scenario sets: the file format, the draws, the disturbance signals and set evaluation."""
from .spec import PROFILES, SCENARIO_KEYS, ScenarioSet, ScenarioSpec, Success, flatten, load_scenario_set, nest

__all__ = ['PROFILES', 'SCENARIO_KEYS', 'ScenarioSet', 'ScenarioSpec', 'Success', 'flatten', 'load_scenario_set', 'nest']
