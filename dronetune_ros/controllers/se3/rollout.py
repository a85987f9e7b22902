"""Batched episodes of the se3 family in process and its stepwise controller of a batch
(:mod:`dronetune_ros.controllers.rollout` with the SE(3) law and kernels)."""
from .. import rollout as stack
from . import kernel, law
from .parameters import NAMES, law_vector

ROLLOUT = stack.StackRollout('se3', NAMES, law_vector, law.NM, kernel)
flyable, gain_matrix, rollout = ROLLOUT.flyable, ROLLOUT.gain_matrix, ROLLOUT.rollout


class BatchController(stack.BatchController):
    """The SE(3) controller for a batch, stepwise (see :class:`dronetune_ros.controllers.rollout.BatchController`)."""

    family = ROLLOUT
