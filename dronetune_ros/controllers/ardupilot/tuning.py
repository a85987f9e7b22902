"""What a tuning of the ardupilot family varies: a choice of ArduCopter's parameters (``tuned``), their
search box from ArduPilot's ranges, the vehicle's defaults as the seed and reference
(:class:`dronetune_ros.controllers.stack.StackTuning`)."""
from __future__ import annotations

from ..stack import StackTuning
from .parameters import GAIN_FILES, MOTOR_CURVE, TABLE, defaults, frame_tune, read
from .rollout import rollout

#: Tuned by default: each axis's rate P, I, D (yaw: P, I; ArduPilot's default yaw D is 0), the angle P of each
#: axis and the vertical loops' position P, velocity P and acceleration P and I: what ArduPilot's tuning
#: guide has a user tune (AutoTune tunes the rate P, D and the angle P).
TUNED = ('ATC_RAT_RLL_P', 'ATC_RAT_RLL_I', 'ATC_RAT_RLL_D', 'ATC_RAT_PIT_P', 'ATC_RAT_PIT_I', 'ATC_RAT_PIT_D',
         'ATC_RAT_YAW_P', 'ATC_RAT_YAW_I', 'ATC_ANG_RLL_P', 'ATC_ANG_PIT_P', 'ATC_ANG_YAW_P', 'PSC_POSZ_P',
         'PSC_VELZ_P', 'PSC_ACCZ_P', 'PSC_ACCZ_I')
#: Upper ends of the search narrower than ArduPilot's ranges: the angle P to 30 (AutoTune may go to 40; the
#: X500 V2 frame tune has 26.4).
SEARCH_MAX = {'ATC_ANG_RLL_P': 30.0, 'ATC_ANG_PIT_P': 30.0, 'ATC_ANG_YAW_P': 30.0}

#: The search of an ardupilot tuning.
TUNING = StackTuning(TABLE, defaults, rollout, TUNED, SEARCH_MAX, read, GAIN_FILES,
                     'a Mission Planner / MAVProxy .parm file or an ardupilot controller parameter file (.yaml)',
                     {'frame': frame_tune}, {name: "it is the vehicle's motors' (set it in the vehicle's .parm); the "
                                             'hover throttle follows from it' for name in MOTOR_CURVE})
