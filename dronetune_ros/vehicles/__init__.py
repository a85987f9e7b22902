"""Vehicles: descriptions of real drones (presets and files), their allocation from geometry, and the model's
view of them (docs/vehicles.md). Below the model: it imports only the schema."""
from .vehicle import FIELDS, Vehicle, load_vehicle, parse, presets

__all__ = ['FIELDS', 'Vehicle', 'load_vehicle', 'parse', 'presets']
