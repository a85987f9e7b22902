"""The rclpy internals the nodes use, behind one small adapter: each is a thing Jazzy's public API
does not offer (checked against rclpy 7.1), named here so that a change of rclpy breaks one file."""
from __future__ import annotations

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.parameter import Parameter

#: rcl's error for a bad ``--ros-args`` or an invalid name, raised from rclpy's C extension.
RCLError = _rclpy.RCLError


def parameter_overrides(node) -> dict:
    """The node's overrides (name -> Parameter) from ``--ros-args -p`` and parameter files, declared or
    not: what a node checks before it declares (no public getter exists)."""
    return node._parameter_overrides


def set_parameter_override(node, name: str, value) -> None:
    """Give ``name`` an override before it is declared (a value the command line asked for)."""
    node._parameter_overrides[name] = Parameter(name, value=value)


def publish_serialized(publisher, buffer: bytearray) -> None:
    """Publish an already serialized message held in a reusable ``bytearray`` (``Publisher.publish``
    takes only ``bytes``, which would copy it every step)."""
    with publisher.handle:
        publisher.handle.publish_raw(buffer)


def wait_set(context):
    """A wait set for one subscription and one guard condition (what ``rclpy.wait_for_message`` builds)."""
    return _rclpy.WaitSet(1, 1, 0, 0, 0, 0, context.handle)


def take(subscription):
    """The subscription's next message (serialized bytes for a ``raw`` one), or None, without the executor."""
    taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
    return None if taken is None else taken[0]


def wait(waits, subscription, guard, timeout: float) -> None:
    """Block until ``subscription`` has a message, ``guard`` (a GuardCondition or None) triggers, or
    ``timeout`` s pass."""
    waits.clear_entities()
    waits.add_subscription(subscription.handle)
    if guard is not None:
        waits.add_guard_condition(guard.handle)
    waits.wait(max(0, int(timeout * 1e9)))
