"""What a tuning of the px4 family varies: a choice of PX4's parameters (``tuned``), their search box from
PX4's own ranges, the vehicle's defaults as the seed and reference, and the episodes of candidates that
set those parameters over the vehicle's defaults."""
from __future__ import annotations

from ..stack import StackTuning
from .parameters import GAIN_FILES, TABLE, defaults, read
from .rollout import rollout

#: Tuned by default: each axis's rate-loop P, I, D (yaw: P, I; PX4's default yaw D is 0), the attitude P of
#: each axis and the altitude loop's P, velocity P and I, the gains PX4's tuning guide has a user tune.
TUNED = ('MC_ROLLRATE_P', 'MC_ROLLRATE_I', 'MC_ROLLRATE_D', 'MC_PITCHRATE_P', 'MC_PITCHRATE_I', 'MC_PITCHRATE_D',
         'MC_YAWRATE_P', 'MC_YAWRATE_I', 'MC_ROLL_P', 'MC_PITCH_P', 'MC_YAW_P', 'MPC_Z_P', 'MPC_Z_VEL_P_ACC',
         'MPC_Z_VEL_I_ACC')
#: Upper ends of the search where PX4 gives its parameter no maximum (ours: five times PX4's default for an
#: I gain, the roll D's maximum 0.01 for the pitch and yaw D, a torque of 1 for a feed-forward).
SEARCH_MAX = {'MC_ROLLRATE_I': 1.0, 'MC_PITCHRATE_I': 1.0, 'MC_YAWRATE_I': 0.5, 'MC_PITCHRATE_D': 0.01,
              'MC_YAWRATE_D': 0.01, 'MC_ROLLRATE_FF': 1.0, 'MC_PITCHRATE_FF': 1.0, 'MC_YAWRATE_FF': 1.0}


#: The search of a px4 tuning (controllers.stack.StackTuning).
TUNING = StackTuning(TABLE, defaults, rollout, TUNED, SEARCH_MAX, read, GAIN_FILES,
                     'a QGroundControl .params file, a PX4 log (.ulg) or a px4 controller parameter file (.yaml)')
