"""rosbag2 bags (MCAP or SQLite storage) of this project's own recordings, read with rosbags: the simulator's
state batches (``simulator/state`` as ``dronetune tune --record`` writes it, or ``ros2 bag record`` of a live
run, which also catches ``simulator/state_sample``).

A state row is the model's measured state (x y z, vx vy vz in ENU; phi theta psi, Z-Y-X Euler angles of body
FLU; their rates) and its reference row (phi_d theta_d psi_d z_d first, then a mission's trajectory; recordings
made before missions have the four setpoints alone); the angular velocity is the body rates made
from the Euler rates. Of a batch of several drones, the first drone's row is read (said in the notes).
Times are the bag's stamps (simulated time).
"""
from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from ..model.reference import NR
from ..plants.frames import body_rates
from .signals import FlightLog, standard

#: The topics read, first found first (relative names; a namespace in front is allowed).
STATE_TOPICS = ('simulator/state', 'simulator/state_sample')
#: A state row: 12 measured values and the reference row, behind a header of 2 (see ``nodes/interface.STATE``);
#: rows of 16 (4 setpoints) are the recordings made before missions.
WIDTHS, HEADER = (12 + NR, 16), 2


def read(path) -> FlightLog:
    """The standard signals of the bag at ``path`` (its directory, or an .mcap file)."""
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.rosbag2 import ReaderError
    path = Path(path)
    try:
        with AnyReader([path]) as reader:
            topics = {c.topic: c for c in reader.connections}
            chosen = next((t for want in STATE_TOPICS for t in sorted(topics) if t.lstrip('/').endswith(want)), None)
            if chosen is None:
                raise ValueError(f'{path}: the bag has no simulator/state topic (it has: '
                                 f'{", ".join(sorted(topics)) or "none"})')
            connection = topics[chosen]
            if connection.msgtype != 'std_msgs/msg/Float64MultiArray':
                raise ValueError(f'{path}: {chosen} is {connection.msgtype}, not std_msgs/msg/Float64MultiArray')
            stamps, rows, drones = [], [], 1
            for _, stamp, raw in reader.messages(connections=[connection]):
                msg = reader.deserialize(raw, connection.msgtype)
                dims = msg.layout.dim
                data = np.asarray(msg.data, dtype=float)
                width = dims[1].size if len(dims) == 2 else 0
                if (len(dims) != 2 or width not in WIDTHS or msg.layout.data_offset != HEADER
                        or data.size != HEADER + dims[0].size * width or dims[0].size < 1):
                    raise ValueError(f'{path}: a {chosen} message at {stamp} ns is not a state batch '
                                     f'(dims {[(d.label, d.size) for d in dims]}, {data.size} values)')
                drones = max(drones, dims[0].size)
                stamps.append(stamp)
                rows.append(data[HEADER:HEADER + 16])   # the state and the setpoints phi_d theta_d psi_d z_d
    except (AnyReaderError, ReaderError, KeyError, IndexError, EOFError, struct.error, OSError) as err:
        raise ValueError(f'{path}: not a readable rosbag2 bag ({type(err).__name__}: '
                         f'{" ".join(str(err).split())[:200]})') from None
    if not rows:
        raise ValueError(f'{path}: {chosen} holds no messages')
    time, x = np.asarray(stamps, dtype=float) * 1e-9, np.array(rows)
    source = f'{chosen} (std_msgs/Float64MultiArray, the model\'s state)'
    signals = {'attitude': standard('attitude', time, x[:, 6:9], source),
               'attitude_setpoint': standard('attitude_setpoint', time, x[:, 12:15], source),
               'angular_velocity': standard('angular_velocity', time, body_rates(x[:, 6:9], x[:, 9:12]), source)}
    notes = (f'the first of {drones} drones of each batch',) if drones > 1 else ()
    return FlightLog(str(path), 'rosbag2', signals, notes)
