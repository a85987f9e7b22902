"""Batched episodes of the px4 family in process and its stepwise controller of a batch
(:mod:`dronetune_ros.controllers.rollout` with PX4's law and kernels)."""
from .. import rollout as stack
from . import kernel, law
from .parameters import NAMES, law_vector

ROLLOUT = stack.StackRollout('px4', NAMES, law_vector, law.NM, kernel)
flyable, gain_matrix, rollout = ROLLOUT.flyable, ROLLOUT.gain_matrix, ROLLOUT.rollout


class BatchController(stack.BatchController):
    """PX4's cascade for a batch, stepwise (see :class:`dronetune_ros.controllers.rollout.BatchController`)."""

    family = ROLLOUT
