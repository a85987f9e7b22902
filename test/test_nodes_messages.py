"""Batch messages (design §5) and the odometry of one drone, without DDS."""
import math

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Float64MultiArray

from dronetune_ros.model import CONVENTIONAL_GAINS, rollout
from dronetune_ros.nodes.interface import COMMAND, RESULT, STATE
from dronetune_ros.nodes.messages import (Inbox, Outbox, fill_odometry, pack, random_id, result_fields, result_rows,
                                          unpack, wire)


def test_outbox_views_write_into_the_message_and_unpack_reads_them_back():
    box = Outbox(STATE, 3)
    states = np.arange(3.0 * STATE.width).reshape(3, STATE.width)
    box.header[:] = (7, 42)
    box.values[:] = states
    msg = deserialize_message(bytes(box.wire), Float64MultiArray)
    assert [(d.label, d.size, d.stride) for d in msg.layout.dim] == [('drone', 3, 3 * STATE.width),
                                                                     ('measurement_reference', STATE.width, STATE.width)]
    assert msg.layout.data_offset == 2 and len(msg.data) == 2 + 3 * STATE.width
    header, values = unpack(msg, STATE, 3)
    assert header.tolist() == [7.0, 42.0] and np.array_equal(values, states)


@pytest.mark.parametrize('layout', [STATE, COMMAND, RESULT])
@pytest.mark.parametrize('rows', [1, 3, 2340])
def test_an_outbox_holds_the_bytes_rclpy_serializes_with_aligned_views(layout, rows):
    """The nodes publish their batches serialized: the same bytes as rclpy's serializer writes for the
    message object (but for padding, which Fast CDR leaves unset), so every subscriber reads them."""
    box = Outbox(layout, rows)
    box.header[:] = np.arange(layout.header) + random_id()
    box.values[:] = np.random.default_rng(rows).normal(size=(rows, layout.width))
    assert box.values.flags.aligned and box.values.flags.writeable   # numba's usual kernels write into them
    theirs, spec = serialize_message(pack(layout, box.header, box.values)), wire(layout, rows)
    assert len(theirs) == len(box.wire) == spec.size
    assert all(theirs[a:b] == box.wire[a:b] for a, b in spec.spans)
    assert theirs[len(spec.prefix):] == box.wire[len(spec.prefix):]
    checked = {i for a, b in spec.spans for i in range(a, b)}
    assert all(spec.prefix[i] == 0 for i in range(len(spec.prefix)) if i not in checked)   # only padding skipped
    header, values = unpack(deserialize_message(bytes(box.wire), Float64MultiArray), layout, rows)
    assert np.array_equal(header, box.header) and np.array_equal(values, box.values)


def test_an_inbox_reads_what_rclpy_serializes_and_refuses_anything_else_with_the_reason():
    states = np.random.default_rng(1).normal(size=(3, STATE.width))
    inbox = Inbox(STATE, 3)
    for raw in (serialize_message(pack(STATE, [5, 9], states)), bytes(Outbox(STATE, 3).wire)):
        header, values = inbox.read(raw)
        assert header.shape == (2,) and values.shape == (3, STATE.width) and values.base is raw   # in place
    theirs = serialize_message(pack(STATE, [5, 9], states))
    header, values = inbox.read(theirs)
    assert header.tolist() == [5.0, 9.0] and np.array_equal(values, states)
    assert values.base is theirs   # read in place: rclpy's bytes pass the check despite their padding
    with pytest.raises(ValueError, match='expected 3 drone rows, got 2'):
        inbox.read(serialize_message(pack(STATE, [5, 9], states[:2])))
    with pytest.raises(ValueError, match='data_offset 4'):
        inbox.read(serialize_message(pack(COMMAND, [1, 2, 3, 4], np.ones((3, 4)))))
    with pytest.raises(ValueError, match='44 bytes that are not a serialized std_msgs/Float64MultiArray'):
        inbox.read(b'\x00\x01\x00\x00' + b'\xff' * 40)
    truncated = bytes(Outbox(STATE, 3).wire)[:-8]
    with pytest.raises(ValueError, match='not a serialized'):
        inbox.read(truncated)


def test_results_with_no_rows_mean_an_aborted_episode():
    header, values = unpack(pack(RESULT, [5, 6, 7, 8], np.empty((0, RESULT.width))), RESULT)
    assert header.tolist() == [5.0, 6.0, 7.0, 8.0] and values.shape == (0, RESULT.width)


def test_results_carry_every_metric_of_a_rollout_and_read_back_exactly():
    result = rollout(np.array([CONVENTIONAL_GAINS, CONVENTIONAL_GAINS * 3]), kinds='all')
    header, values = unpack(pack(RESULT, [1, 2, 3, 4], result_rows(result)), RESULT, 2)
    metrics, saturation, diverged, divergence_time = result_fields(values)
    assert np.array_equal(metrics, result.metrics) and np.array_equal(saturation, result.saturation)
    assert np.array_equal(diverged, result.diverged)
    assert np.array_equal(divergence_time, result.divergence_time, equal_nan=True)


def test_ids_are_exact_in_a_float64_header_and_do_not_repeat():
    ids = [random_id() for _ in range(1000)]
    assert len(set(ids)) == 1000
    assert all(1 <= i < 2**52 and i == int(i) and float(int(i)) == i for i in ids)
    header, _ = unpack(pack(COMMAND, [ids[0], 3, ids[1], ids[2]], np.ones((1, 4))), COMMAND, 1)
    assert header.tolist() == [ids[0], 3.0, ids[1], ids[2]]


@pytest.mark.parametrize('change, words', [
    (lambda m: setattr(m.layout, 'data_offset', 1), 'data_offset 1'),
    (lambda m: setattr(m.layout.dim[1], 'label', 'state'), r"\('state', 4\)"),
    (lambda m: setattr(m, 'data', m.data[:-1]), 'needs 12 values, got 11'),
])
def test_malformed_batches_are_refused_with_the_reason(change, words):
    msg = pack(COMMAND, [1, 2, 3, 4], np.ones((2, 4)))
    change(msg)
    with pytest.raises(ValueError, match=words):
        unpack(msg, COMMAND, 2)
    with pytest.raises(ValueError):
        unpack(pack(COMMAND, [1, 2, 3, 4], np.ones((3, 4))), COMMAND, 2)


def test_odometry_pose_and_body_twist():
    msg = Odometry()
    state = np.zeros(12)
    state[0:3] = (1.0, 2.0, -1.0)
    state[3:6] = (0.5, 0.0, 0.0)       # moving along inertial x
    state[8] = math.pi / 2              # yawed 90 degrees
    state[11] = 0.3                     # yaw rate
    fill_odometry(msg, state)
    p, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    assert (p.x, p.y, p.z) == (1.0, 2.0, -1.0)
    assert (q.w, q.x, q.y, q.z) == pytest.approx((math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)))
    # inertial +x is the body's -y after a +90 degree yaw
    assert (tw.linear.x, tw.linear.y, tw.linear.z) == pytest.approx((0.0, -0.5, 0.0), abs=1e-12)
    assert (tw.angular.x, tw.angular.y, tw.angular.z) == pytest.approx((0.0, 0.0, 0.3))
