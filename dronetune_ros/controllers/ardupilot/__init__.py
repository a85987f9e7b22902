"""ArduCopter's attitude, rate and altitude controllers and motors as a controller family: its parameters, its
law in the kernel, its episodes."""
from ...paramfiles import parm
from . import margins, parameters, rollout, tuning  # noqa: F401  (the family's parts)

STACK, VERSION = 'ArduPilot', 'ArduCopter 4.5/4.6'
#: What the vehicle's defaults are called as a run's reference.
REFERENCE = 'ArduPilot defaults'
#: The file a run writes for the stack's ground station, and how to load it.
GAINS_FILE, GAINS_KIND = 'best_gains.parm', 'Mission Planner / MAVProxy parameter file'
LOAD = ('Load in Mission Planner: Config > Full Parameter List > Load from file, then Write Params; in MAVProxy: '
        'param load best_gains.parm.')
gains_text = parm.text
