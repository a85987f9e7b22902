"""Filter designs both flight-stack families use: the second-order Butterworth low-pass that PX4's and
ArduPilot's LowPassFilter2p compute the same way, and the frequency responses of it and of a first-order
low-pass ``y += alpha (x - y)``, for the loops' margins."""
import math


def biquad(cutoff: float, rate: float) -> tuple:
    """LowPassFilter2p's coefficients (b0, b1, b2, a1, a2) of ``cutoff`` Hz at ``rate`` Hz (PX4's and ArduPilot's
    design); a pass-through where the cutoff is 0 or not below half the rate."""
    if not (rate > 0.0 and 0.0 < cutoff < rate / 2.0):
        return (1.0, 0.0, 0.0, 0.0, 0.0)
    ohm = math.tan(math.pi * max(cutoff, 0.001 * rate) / rate)
    c = 1.0 + 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm
    b0 = ohm * ohm / c
    return (b0, 2.0 * b0, b0, 2.0 * (ohm * ohm - 1.0) / c, (1.0 - 2.0 * math.cos(math.pi / 4.0) * ohm + ohm * ohm) / c)


def biquad_response(coefficients: tuple, z):
    """The response at ``z`` of the biquad of ``coefficients`` (b0, b1, b2, a1, a2)."""
    b0, b1, b2, a1, a2 = coefficients
    return (b0 + b1 / z + b2 / z ** 2) / (1.0 + a1 / z + a2 / z ** 2)


def low_pass_response(alpha: float, z):
    """The response at ``z`` of the first-order low-pass ``y += alpha (x - y)``."""
    return alpha / (1.0 - (1.0 - alpha) / z)
