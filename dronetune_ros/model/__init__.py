"""ROS-free quadrotor model: parameters, scenario, batched rollout and objectives."""
from .arrays import ScenarioArrays
from .objectives import KINDS as OBJECTIVE_KINDS
from .params import (COMMAND_NAMES, CONVENTIONAL_GAINS, GAIN_LOWER, GAIN_NAMES, GAIN_UPPER, KI_NAMES,
                     OBJECTIVE_NAMES, STATE_NAMES, QuadrotorParams, Scenario, load_config, read_param_file,
                     split_config)
from .rollout import BatchController, BatchSimulator, RolloutResult, Traces, rollout

__all__ = ['COMMAND_NAMES', 'CONVENTIONAL_GAINS', 'GAIN_LOWER', 'GAIN_NAMES', 'GAIN_UPPER', 'KI_NAMES',
           'OBJECTIVE_KINDS', 'OBJECTIVE_NAMES', 'STATE_NAMES', 'QuadrotorParams', 'Scenario', 'ScenarioArrays',
           'load_config', 'read_param_file', 'split_config', 'BatchController', 'BatchSimulator', 'RolloutResult',
           'Traces', 'rollout']
