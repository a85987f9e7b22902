"""Batched episodes of the ardupilot family in process and its stepwise controller of a batch
(:mod:`dronetune_ros.controllers.rollout` with ArduCopter's law and kernels)."""
from .. import rollout as stack
from . import kernel, law
from .parameters import NAMES, law_vector

ROLLOUT = stack.StackRollout('ardupilot', NAMES, law_vector, law.NM, kernel)
flyable, gain_matrix, rollout = ROLLOUT.flyable, ROLLOUT.gain_matrix, ROLLOUT.rollout


class BatchController(stack.BatchController):
    """ArduCopter's controllers for a batch, stepwise (see
    :class:`dronetune_ros.controllers.rollout.BatchController`)."""

    family = ROLLOUT
