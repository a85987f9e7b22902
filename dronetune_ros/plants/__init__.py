"""ROS-free plants behind the simulator node: the model, MuJoCo and RotorPy, found by name.

``make_plant(name, params, scenario, n, scenarios=..., options=...)`` builds one as the simulator
node builds ``BatchSimulator`` today; ``protocol.Plant`` says what it offers; ``frames`` converts
between the model's Euler-angle state and a rigid body's quaternion and body rates.
"""
from .episode import fly, plant_rollout
from .protocol import Option, Plant, check_options
from .registry import GROUP, make_plant, names, options_table, plant_class

__all__ = ['GROUP', 'Option', 'Plant', 'check_options', 'fly', 'make_plant', 'names', 'options_table', 'plant_class',
           'plant_rollout']
