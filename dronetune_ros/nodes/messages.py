"""Batches as ``std_msgs/Float64MultiArray`` (design §5; the layouts are in ``nodes/interface.py``), and the
odometry of one drone.

A batch message has two labelled dimensions, (rows, columns), and ``layout.data_offset`` header
values in front of the row-major array:

- states ``[episode_id, step]``: per drone what its controller may know, the measured state (12 values,
  noise and delay of its scenario included) and the reference row of the step (``model.reference``: the setpoints
  ``phi_d theta_d psi_d z_d``, then a mission's trajectory);
- commands ``[episode_id, step, controller_id, gains_id]``: the state's pair echoed, the id of the
  controller process that computed them and the id of the gain set it used;
- episode results ``[episode_id, simulator_id, controller_id, gains_id]``: who ran the episode with
  which gains (the optimiser accepts a result only if all four are the ones it expects); per drone
  every metric row of ``model.objectives.ROW_NAMES`` (4 axes each; the kinds the simulator was not
  asked for are NaN), the rotor-saturation share, the diverged flag and the divergence time (NaN);
- the optimiser's front ``[generation]``: per point its gains (8, or 12 with the integral gains) and 4 objectives.

Ids are random integers below 2**52 from :func:`random_id`, exact in a float64 header and
unguessable for anyone who does not read the topics (see docs/ros.md, "Threat model and faults").
"""
from __future__ import annotations

import array
import math
import secrets
import struct
from typing import NamedTuple

import numpy as np
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from ..model.objectives import ROWS
from . import rcl
from .interface import Layout


def result_rows(result) -> np.ndarray:
    """A RolloutResult as RESULT rows [N, width]."""
    n = len(result.diverged)
    return np.column_stack([result.metrics.reshape(n, ROWS * 4), result.saturation, result.diverged,
                            result.divergence_time])


def result_fields(values: np.ndarray) -> tuple:
    """RESULT rows [N, width] as (metrics [N, ROWS, 4], saturation [N], diverged [N], divergence_time [N])."""
    values = np.asarray(values, dtype=float)
    return (values[:, :ROWS * 4].reshape(-1, ROWS, 4), values[:, -3].copy(), values[:, -2] != 0.0,
            values[:, -1].copy())


def random_id() -> float:
    """A fresh unguessable id in [1, 2**52), exactly representable as a float64 header value."""
    return float(secrets.randbelow(2**52 - 1) + 1)


def _dims(layout: Layout, rows: int) -> tuple:
    """(label, size, stride) of a batch's two dimensions."""
    return (layout.rows, rows, rows * layout.width), (layout.columns, layout.width, layout.width)


def pack(layout: Layout, header, values) -> Float64MultiArray:
    """A batch message of ``values`` [rows, width] behind ``header``."""
    values = np.asarray(values, dtype=float).reshape(-1, layout.width)
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=label, size=size, stride=stride)
                      for label, size, stride in _dims(layout, len(values))]
    msg.layout.data_offset = layout.header
    msg.data = array.array('d', np.concatenate([np.asarray(header, dtype=float), values.ravel()]).tobytes())
    return msg


def unpack(msg: Float64MultiArray, layout: Layout, rows: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(header, values [rows, width]) of a batch message; ValueError if its layout is not ``layout``."""
    dims, offset = msg.layout.dim, msg.layout.data_offset
    labels = tuple(d.label for d in dims)
    if labels != (layout.rows, layout.columns) or dims[1].size != layout.width or offset != layout.header:
        raise ValueError(f'expected a ({layout.rows}, {layout.columns} {layout.width}) batch with data_offset '
                         f'{layout.header}, got dims {[(d.label, d.size) for d in dims]} and data_offset {offset}')
    n = dims[0].size
    if rows is not None and n != rows:
        raise ValueError(f'expected {rows} {layout.rows} rows, got {n}')
    data = np.frombuffer(msg.data, dtype=np.float64)
    if data.size != offset + n * layout.width:
        raise ValueError(f'{layout.rows} x {layout.columns} batch of {n} rows needs {offset + n * layout.width} '
                         f'values, got {data.size}')
    return data[:offset], data[offset:].reshape(n, layout.width)


# -- the lockstep's serialized batches ----------------------------------------------------------------
#
# States and commands cross the lockstep every step. rclpy turns a message into Python objects
# (the message, its layout, two dimensions, an array) on every take and reads them back on every
# publish: about 12 us a take and 4 us a publish whatever the size, more than Fast DDS needs to
# deliver a small batch within a process (measured: docs/ros.md, "The lockstep loop"). The nodes
# therefore publish and take these two topics serialized (``raw=True``): the same
# std_msgs/Float64MultiArray on the wire, so every other subscriber and publisher is unaffected.

#: The CDR encapsulation of a little-endian payload, as rmw_fastrtps writes ROS 2 messages.
_CDR_LE = b'\x00\x01\x00\x00'
_FLOAT64 = np.dtype('<f8')


class Wire(NamedTuple):
    """A batch of one layout and size in CDR: the bytes before its float64 data (padding zeroed), the
    spans of them a reader checks (padding excluded: a sender may leave it unset, as Fast CDR does),
    and the message's length."""

    prefix: bytes
    spans: tuple
    size: int


def wire(layout: Layout, rows: int) -> Wire:
    """How a Float64MultiArray batch of ``rows`` rows of ``layout`` is serialized."""
    out, spans = bytearray(_CDR_LE), [(0, len(_CDR_LE))]

    def align(to: int) -> None:   # CDR aligns fields within the body, which follows the encapsulation
        out.extend(bytes(-(len(out) - len(_CDR_LE)) % to))

    def put(data: bytes) -> None:
        align(4)
        start = spans.pop()[0] if spans[-1][1] == len(out) else len(out)
        out.extend(data)
        spans.append((start, len(out)))

    put(struct.pack('<I', 2))
    for label, size, stride in _dims(layout, rows):
        text = label.encode() + b'\0'
        put(struct.pack('<I', len(text)) + text)
        put(struct.pack('<II', size, stride))
    values = layout.header + rows * layout.width
    put(struct.pack('<II', layout.header, values))   # data_offset, then the length of data
    align(8)                                           # where the float64s begin
    return Wire(bytes(out), tuple(spans), len(out) + 8 * values)


def _aligned_buffer(size: int, offset: int) -> bytearray:
    """A zeroed bytearray of ``size`` whose byte ``offset`` lies on an 8-byte boundary.

    CDR puts the doubles 4 bytes off the alignment of the buffer that holds the message; numpy views
    of them would be unaligned, and numba compiles other kernels for unaligned arrays. Deleting a
    bytearray's first bytes moves its start within the same allocation (CPython), which aligns them.
    """
    buf = bytearray(size + 8)
    del buf[:-(np.frombuffer(buf, np.uint8).ctypes.data + offset) % 8]
    del buf[size:]
    if (np.frombuffer(buf, np.uint8).ctypes.data + offset) % 8:
        raise RuntimeError('could not align a serialized batch: this Python does not keep a bytearray in place')
    return buf


class Outbox:
    """A reusable outgoing batch, kept serialized: write ``header`` and ``values`` in place (aligned,
    writable numpy views of ``wire``), then :meth:`publish` it. A step costs no allocation and no
    message object."""

    def __init__(self, layout: Layout, rows: int):
        spec = wire(layout, rows)
        at = len(spec.prefix)
        self.wire = _aligned_buffer(spec.size, at)
        self.wire[:at] = spec.prefix
        view = np.frombuffer(self.wire, dtype=_FLOAT64, offset=at)
        self.header = view[:layout.header]
        self.values = view[layout.header:].reshape(rows, layout.width)

    def publish(self, publisher) -> None:
        """Send the batch on ``publisher`` (a Float64MultiArray publisher), without a copy."""
        rcl.publish_serialized(publisher, self.wire)


class Inbox:
    """Reads serialized batches of one layout and size (messages of a ``raw=True`` subscription).

    One in the encoding this package and rclpy write (little-endian CDR, these dimensions) is read in
    place: a length check and a comparison of its fixed bytes. Anything else is deserialized and
    checked field by field by :func:`unpack`, which names what is wrong.
    """

    def __init__(self, layout: Layout, rows: int):
        self.layout, self.rows = layout, rows
        self._wire = wire(layout, rows)
        self._checks = tuple((a, b, self._wire.prefix[a:b]) for a, b in self._wire.spans)
        at = len(self._wire.prefix)
        self._header_at, self._values_at = at, at + 8 * layout.header

    def read(self, raw: bytes) -> tuple[np.ndarray, np.ndarray]:
        """(header, values [rows, width]) of a serialized batch, read-only views that live as long as
        ``raw``; ValueError if it is not a batch of this layout and size."""
        layout, prefix = self.layout, self._wire.prefix
        if len(raw) == self._wire.size and (raw.startswith(prefix) or  # padding zeroed, as this package sends
                                            all(raw[a:b] == fixed for a, b, fixed in self._checks)):
            return (np.ndarray((layout.header,), _FLOAT64, raw, self._header_at),
                    np.ndarray((self.rows, layout.width), _FLOAT64, raw, self._values_at))
        try:
            msg = deserialize_message(raw, Float64MultiArray)
        except RuntimeError as err:
            raise ValueError(f'{len(raw)} bytes that are not a serialized std_msgs/Float64MultiArray: '
                             f'{" ".join(str(err).split())}') from None
        return unpack(msg, layout, self.rows)


def quaternions(attitude: np.ndarray) -> np.ndarray:
    """(w, x, y, z) [N, 4] of Z-Y-X Euler angles (phi, theta, psi) [N, 3]: R = Rz(psi) Ry(theta) Rx(phi)."""
    half = np.asarray(attitude, dtype=float) / 2
    cr, cp, cy = np.cos(half).T
    sr, sp, sy = np.sin(half).T
    return np.column_stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def _set_pose(pose, position, q) -> None:
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in position)
    o = pose.orientation
    o.w, o.x, o.y, o.z = (float(v) for v in q)


def fill_odometry(msg, state) -> None:
    """Pose and body-frame twist of one drone's state (x y z vx vy vz phi theta psi dphi dtheta dpsi).

    The attitude is the Z-Y-X Euler rotation R = Rz(psi) Ry(theta) Rx(phi) of the model; the twist
    is expressed in the body frame (the child frame), as nav_msgs/Odometry asks.
    """
    x, y, z, vx, vy, vz, phi, theta, psi, dphi, dtheta, dpsi = (float(v) for v in state)
    _set_pose(msg.pose.pose, (x, y, z), quaternions(np.array([[phi, theta, psi]]))[0])
    twist = msg.twist.twist
    c_phi, s_phi = math.cos(phi), math.sin(phi)
    c_th, s_th = math.cos(theta), math.sin(theta)
    c_psi, s_psi = math.cos(psi), math.sin(psi)
    # v_body = R^T v
    r = ((c_psi * c_th, c_psi * s_th * s_phi - s_psi * c_phi, c_psi * s_th * c_phi + s_psi * s_phi),
         (s_psi * c_th, s_psi * s_th * s_phi + c_psi * c_phi, s_psi * s_th * c_phi - c_psi * s_phi),
         (-s_th, c_th * s_phi, c_th * c_phi))
    lin = twist.linear
    lin.x = r[0][0] * vx + r[1][0] * vy + r[2][0] * vz
    lin.y = r[0][1] * vx + r[1][1] * vy + r[2][1] * vz
    lin.z = r[0][2] * vx + r[1][2] * vy + r[2][2] * vz
    # body rates (p, q, r) = W(eta) eta_dot
    ang = twist.angular
    ang.x = dphi - s_th * dpsi
    ang.y = c_phi * dtheta + s_phi * c_th * dpsi
    ang.z = -s_phi * dtheta + c_phi * c_th * dpsi


def fill_poses(poses: list, states: np.ndarray) -> None:
    """Set the geometry_msgs/Pose objects ``poses`` (one per drone) from states [N, 12]."""
    for pose, position, q in zip(poses, states[:, 0:3], quaternions(states[:, 6:9])):
        _set_pose(pose, position, q)


#: Marker colour scale: a running cost of 0 is green, COST_SCALE or more red; a diverged drone is grey.
COST_SCALE = 1.0


def cost_colours(costs: np.ndarray, diverged: np.ndarray) -> np.ndarray:
    """RGBA [N, 4] for the drones' markers."""
    t = np.clip(np.nan_to_num(np.asarray(costs, dtype=float) / COST_SCALE, nan=1.0), 0.0, 1.0)
    rgba = np.column_stack([t, 1.0 - t, np.full_like(t, 0.2), np.ones_like(t)])
    rgba[np.asarray(diverged, dtype=bool)] = (0.5, 0.5, 0.5, 0.8)
    return rgba
