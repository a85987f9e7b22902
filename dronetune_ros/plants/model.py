"""The model plant: the project's Euler-Lagrange quadrotor (``model.BatchSimulator``) behind the plant interface."""
from __future__ import annotations

from ..model import BatchSimulator
from .protocol import check_options


class ModelPlant(BatchSimulator):
    """``BatchSimulator`` itself; its physics switches are the model's parameters (``torque_input``,
    ``rotor_model``, ...) and the scenario set's, so it takes no options of its own."""

    NAME = 'model'
    OPTIONS: dict = {}

    def __init__(self, params, scenario, n, *, scenarios=None, kinds=('iae',), options=None):
        self.options = check_options(self.NAME, self.OPTIONS, options)
        super().__init__(params, scenario, n, scenarios=scenarios, kinds=kinds)
