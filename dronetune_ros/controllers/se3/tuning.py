"""What a tuning of the se3 family varies: its gains (all by default) in their search box, RotorPy's SE3Control
gains as the seed and reference."""
from __future__ import annotations

from ..stack import StackTuning
from .parameters import GAIN_FILES, TABLE, defaults, read
from .rollout import rollout

#: Tuned by default: every gain (the law has no other).
TUNED = TABLE.names
#: Upper ends of the search: three times RotorPy's gains. Tuned to the gains' ranges, the position gains went to
#: 31-38 (kp) and 11-14 (kd), the rotors were at a limit in 45-70 % of the steps of the missions they lost, and
#: 2 of 48 held-out missions diverged on RotorPy that the model flew (bench missions, 2026-12-24).
SEARCH_MAX = {name: 3.0 * float(value) for name, value in zip(TABLE.names, TABLE.defaults)}

#: The search of an se3 tuning.
TUNING = StackTuning(TABLE, defaults, rollout, TUNED, SEARCH_MAX, read, GAIN_FILES,
                     "a run's best_gains_se3.yaml or an se3 controller parameter file (.yaml)")
