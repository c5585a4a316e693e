"""Labelled Float32MultiArray codecs: /gait_command, /gait_phase, /foot_contacts, /height_map.

Every dimension of ``layout.dim`` carries a label; a /gait_command array is the
concatenation of four segments, in this order:
    weights (3: walk, trot, gallop), phase_offset (4, rad), duty_cycle (4), period (4, s)
with one ``layout.dim`` entry per segment (label, size, stride = size). Decoders work on
plain (labels, sizes, data) so that they can be tested and used without ROS; the
``*_msg`` helpers build and read std_msgs messages.

A malformed array raises ``CodecError`` with a message saying what is wrong; nodes
catch it, log it and keep their last valid input.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from multigait_msgs_py.gait_table import GAIT_NAMES, GAITS, gait_index


class CodecError(ValueError):
    """A labelled array that does not match its layout."""


GAIT_SEGMENTS: tuple[tuple[str, int], ...] = (
    ("weights", len(GAIT_NAMES)),
    ("phase_offset", 4),
    ("duty_cycle", 4),
    ("period", 4),
)
WEIGHT_TOL = 1e-4


@dataclass(frozen=True)
class GaitCommand:
    """Decoded /gait_command.

    Attributes:
        weights: (3,) gait weights w, order walk, trot, gallop; one-hot or convex.
        theta: (12,) [phase offsets (rad), duty cycles (swing share), periods (s)].
    """

    weights: np.ndarray
    theta: np.ndarray

    @property
    def active_gait(self) -> str:
        return GAIT_NAMES[int(np.argmax(self.weights))]

    @property
    def frequency(self) -> float:
        return float(1.0 / np.mean(self.theta[8:12]))

    @property
    def label(self) -> str:
        """The active gait and frequency for logs and reports, e.g. ``trot 1.2 Hz``."""
        return f"{self.active_gait} {self.frequency:.1f} Hz"

    @classmethod
    def for_gait(cls, gait: str, frequency: float | None = None) -> GaitCommand:
        """One-hot command for a Table 4 gait at ``frequency`` Hz (its nominal one by default)."""
        w = np.zeros(len(GAIT_NAMES))
        w[gait_index(gait)] = 1.0
        cmd = cls(w, GAITS[gait].theta(frequency))
        validate_gait_command(cmd.weights, cmd.theta)
        return cmd


def validate_gait_command(weights: np.ndarray, theta: np.ndarray) -> None:
    """Raise CodecError unless weights are convex (or one-hot) and theta is well formed."""
    w = np.asarray(weights, float)
    th = np.asarray(theta, float)
    if w.shape != (len(GAIT_NAMES),):
        raise CodecError(f"weights must have {len(GAIT_NAMES)} entries (walk, trot, gallop), got {w.shape}")
    if th.shape != (12,):
        raise CodecError(f"theta must have 12 entries, got {th.shape}")
    if not (np.all(np.isfinite(w)) and np.all(np.isfinite(th))):
        raise CodecError("gait command contains NaN or infinite values")
    if np.any(w < -WEIGHT_TOL) or abs(w.sum() - 1.0) > WEIGHT_TOL:
        raise CodecError(f"weights must be non-negative and sum to 1 (convex), got {w.tolist()}")
    duty, period = th[4:8], th[8:12]
    if np.any(period <= 0.0):
        raise CodecError(f"periods must be positive seconds, got {period.tolist()}")
    if np.any((duty <= 0.0) | (duty >= 1.0)):
        raise CodecError(f"duty cycles must lie strictly between 0 and 1, got {duty.tolist()}")


def encode_segments(segments: list[tuple[str, np.ndarray]]) -> tuple[list[str], list[int], np.ndarray]:
    labels = [name for name, _ in segments]
    arrays = [np.asarray(a, np.float32).ravel() for _, a in segments]
    return labels, [a.size for a in arrays], np.concatenate(arrays) if arrays else np.zeros(0, np.float32)


def decode_segments(labels: list[str], sizes: list[int], data, expected: tuple[tuple[str, int], ...]
                    ) -> dict[str, np.ndarray]:
    """Split a labelled array into its expected segments, checking labels, sizes and length."""
    want = [name for name, _ in expected]
    if list(labels) != want:
        raise CodecError(f"layout labels {list(labels)} do not match the expected {want}")
    if len(sizes) != len(labels):
        raise CodecError(f"layout has {len(labels)} labels but {len(sizes)} sizes")
    for (name, size), got in zip(expected, sizes):
        if size is not None and int(got) != size:
            raise CodecError(f"segment {name!r} has size {got}, expected {size}")
    arr = np.asarray(data, float)
    if arr.size != sum(int(s) for s in sizes):
        raise CodecError(f"data length {arr.size} does not match the layout total {sum(int(s) for s in sizes)}")
    out, i = {}, 0
    for name, s in zip(labels, sizes):
        out[name] = arr[i : i + int(s)]
        i += int(s)
    return out


def encode_gait_command(cmd: GaitCommand) -> tuple[list[str], list[int], np.ndarray]:
    validate_gait_command(cmd.weights, cmd.theta)
    th = np.asarray(cmd.theta, float)
    return encode_segments([("weights", cmd.weights), ("phase_offset", th[0:4]),
                            ("duty_cycle", th[4:8]), ("period", th[8:12])])


def decode_gait_command(labels: list[str], sizes: list[int], data) -> GaitCommand:
    seg = decode_segments(labels, sizes, data, GAIT_SEGMENTS)
    theta = np.concatenate([seg["phase_offset"], seg["duty_cycle"], seg["period"]])
    validate_gait_command(seg["weights"], theta)
    return GaitCommand(seg["weights"].copy(), theta)


def decode_height_map(labels: list[str], sizes: list[int], data, size: int) -> tuple[np.ndarray, float | None]:
    """A /height_map array: the heights (size,) in m and its stamp (s), None when it has none."""
    if list(labels) == ["height"]:
        return decode_segments(labels, sizes, data, (("height", size),))["height"], None
    seg = decode_segments(labels, sizes, data, (("height", size), HEIGHT_MAP_SEGMENTS[1]))
    sec, nanosec = seg["stamp"]
    if not (np.isfinite(sec) and np.isfinite(nanosec) and sec >= 0 and 0 <= nanosec < 1e9):
        raise CodecError(f"stamp must be [sec >= 0, 0 <= nanosec < 1e9], got {seg['stamp'].tolist()}")
    return seg["height"], int(round(sec)) + int(round(nanosec)) * 1e-9


# ------------------------------------------------------------------ ROS side
def _layout_of(msg) -> tuple[list[str], list[int]]:
    return [d.label for d in msg.layout.dim], [int(d.size) for d in msg.layout.dim]


def to_msg(labels: list[str], sizes: list[int], data):
    """std_msgs/Float32MultiArray with one labelled dim per segment."""
    from std_msgs.msg import Float32MultiArray, MultiArrayDimension

    msg = Float32MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=lab, size=int(s), stride=int(s)) for lab, s in zip(labels, sizes)]
    msg.data = np.asarray(data, np.float32).tolist()
    return msg


def gait_command_msg(cmd: GaitCommand):
    return to_msg(*encode_gait_command(cmd))


def gait_command_from_msg(msg) -> GaitCommand:
    labels, sizes = _layout_of(msg)
    return decode_gait_command(labels, sizes, msg.data)


def labelled_msg(segments: list[tuple[str, np.ndarray]]):
    return to_msg(*encode_segments(segments))


def height_map_msg(heights, stamp):
    """/height_map for ``heights`` (m, any shape: sent flat) measured at ``stamp`` (builtin_interfaces/Time)."""
    return labelled_msg([("height", np.ravel(heights)), ("stamp", np.array([stamp.sec, stamp.nanosec], float))])


def height_map_from_msg(msg, size: int) -> tuple[np.ndarray, float | None]:
    labels, sizes = _layout_of(msg)
    return decode_height_map(labels, sizes, msg.data, size)


def labelled_from_msg(msg, expected: tuple[tuple[str, int], ...]) -> dict[str, np.ndarray]:
    labels, sizes = _layout_of(msg)
    return decode_segments(labels, sizes, msg.data, expected)


#: /gait_phase: sin/cos signal (8), phi (4, rad), swing indicator C (4).
PHASE_SEGMENTS = (("signal", 8), ("phase", 4), ("swing", 4))
#: /foot_contacts: normal force per foot (4, N) and contact flag (4).
CONTACT_SEGMENTS = (("force", 4), ("contact", 4))
#: /height_map: trunk height above the ground (m) on the sim's grid (multigait_sim.terrain), and
#: the sim time it was measured at as [sec, nanosec]. float32 holds sec exactly up to 2^24 s and
#: nanosec to 64 ns (exactly for the sim's stamps, multiples of its 1 ms step). A publisher
#: without a clock may send the height alone (the first layout of the topic).
HEIGHT_MAP_SEGMENTS = (("height", None), ("stamp", 2))
