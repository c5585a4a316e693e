import numpy as np
import pytest

from multigait_msgs_py.codec import (
    CodecError,
    GaitCommand,
    decode_gait_command,
    encode_gait_command,
    gait_command_from_msg,
    gait_command_msg,
)
from multigait_msgs_py.gait_table import GAITS


def test_round_trip_every_gait():
    for gait in GAITS:
        cmd = GaitCommand.for_gait(gait, 1.5)
        labels, sizes, data = encode_gait_command(cmd)
        assert labels == ["weights", "phase_offset", "duty_cycle", "period"]
        assert sizes == [3, 4, 4, 4]
        back = decode_gait_command(labels, sizes, data)
        assert back.active_gait == gait
        np.testing.assert_allclose(back.theta, cmd.theta, atol=1e-6)
        assert back.frequency == pytest.approx(1.5, rel=1e-6)


def test_table4_values():
    th = GaitCommand.for_gait("trot").theta
    np.testing.assert_allclose(th[0:4], [0, np.pi, np.pi, 0])
    np.testing.assert_allclose(th[4:8], 0.5)
    np.testing.assert_allclose(th[8:12], 1 / 1.8)


def good():
    return encode_gait_command(GaitCommand.for_gait("walk", 0.8))


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda lab, s, d: (lab, s, d[:-1]), "data length"),
        (lambda lab, s, d: (["weights", "offset", "duty_cycle", "period"], s, d), "labels"),
        (lambda lab, s, d: (lab, [2, 4, 4, 5], d), "size"),
        (lambda lab, s, d: (lab, s, np.where(np.arange(15) == 5, np.nan, d)), "NaN"),
        (lambda lab, s, d: (lab, s, np.where(np.arange(15) == 12, -0.5, d)), "periods must be positive"),
        (lambda lab, s, d: (lab, s, np.concatenate([[0.7, 0.7, 0.0], d[3:]])), "sum to 1"),
        (lambda lab, s, d: (lab, s, np.concatenate([[1.5, -0.5, 0.0], d[3:]])), "non-negative"),
        (lambda lab, s, d: (lab, s, np.where(np.arange(15) == 8, 1.0, d)), "duty"),
    ],
)
def test_malformed_gait_command_is_rejected(mutate, match):
    labels, sizes, data = mutate(*good())
    with pytest.raises(CodecError, match=match):
        decode_gait_command(labels, sizes, data)


def test_convex_weights_accepted():
    cmd = GaitCommand(np.array([0.25, 0.75, 0.0]), GAITS["trot"].theta())
    back = decode_gait_command(*encode_gait_command(cmd))
    np.testing.assert_allclose(back.weights, [0.25, 0.75, 0.0], atol=1e-6)


def test_ros_message_round_trip():
    msg = gait_command_msg(GaitCommand.for_gait("gallop", 3.2))
    assert [d.label for d in msg.layout.dim] == ["weights", "phase_offset", "duty_cycle", "period"]
    back = gait_command_from_msg(msg)
    assert back.active_gait == "gallop"
    assert back.frequency == pytest.approx(3.2, rel=1e-5)


def test_height_map_round_trip_keeps_the_sim_stamp_exactly():
    from builtin_interfaces.msg import Time

    from multigait_msgs_py.codec import height_map_from_msg, height_map_msg

    heights = np.linspace(0.2, 0.4, 91).reshape(7, 13)
    for sec, nanosec in [(0, 0), (12, 200_000_000), (86_399, 999_000_000)]:  # sim stamps: whole ms
        heights_back, stamp = height_map_from_msg(height_map_msg(heights, Time(sec=sec, nanosec=nanosec)), 91)
        np.testing.assert_allclose(heights_back, heights.ravel(), atol=1e-6)
        assert stamp == sec + nanosec * 1e-9  # exact: float32 holds whole-ms nanoseconds


def test_height_map_without_a_stamp_or_with_a_bad_one():
    from multigait_msgs_py.codec import decode_height_map

    heights, stamp = decode_height_map(["height"], [91], np.full(91, 0.3), 91)
    assert stamp is None and heights.shape == (91,)
    with pytest.raises(CodecError, match="nanosec"):
        decode_height_map(["height", "stamp"], [91, 2], np.r_[np.full(91, 0.3), 1.0, 2e9], 91)
    with pytest.raises(CodecError, match="size 90"):
        decode_height_map(["height", "stamp"], [90, 2], np.zeros(92), 91)
    with pytest.raises(CodecError, match="labels"):
        decode_height_map(["stamp", "height"], [2, 91], np.zeros(93), 91)
