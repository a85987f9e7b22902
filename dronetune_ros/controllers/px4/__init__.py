"""PX4's multicopter cascade as a controller family: its parameters, its law in the kernel, its episodes."""
from ...paramfiles import qgc
from . import margins, parameters, rollout, tuning  # noqa: F401  (the family's parts)

STACK, VERSION = 'PX4', 'PX4 v1.15.4'
#: What the vehicle's defaults are called as a run's reference.
REFERENCE = 'PX4 defaults'
#: The file a run writes for the stack's ground station, and how to load it.
GAINS_FILE, GAINS_KIND = 'best_gains.params', 'QGroundControl parameter file'
LOAD = 'Load in QGroundControl: Vehicle Setup > Parameters > Tools > Load from file.'
gains_text = qgc.text
