"""The ``view`` executable: draw the robot from a bag's /tf, /tf_static and /robot_description.

    python -m multigait_control.bags.view BAG -o robot.png                # 4 moments, evenly spaced
    python -m multigait_control.bags.view BAG -o robot.png --times 5 12 30

What a 3D viewer (Foxglove, RViz) would draw from the bag, without one: at each requested sim
time (s, the /tf header stamps) the newest /tf at or before it, composed with /tf_static from
``odom``, gives every link's pose; the figure shows the trunk box of the URDF and each leg as
lines through its joint frames to the foot, in the odom frame, followed by the trunk's path
seen from above. A bag that draws here has a complete TF tree and robot description.

Exit status 0; 2 with a one-line message for a bag without the three topics. Runs without ROS.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from multigait_control.bags.reader import Bag
from multigait_control.bags.types import NS, BagError
from multigait_msgs_py import topics

TF_TYPE = topics.TOPIC_TYPES[topics.TF]


def _pose(t) -> np.ndarray:
    q = t.transform.rotation
    w, x, y, z = q.w, q.x, q.y, q.z
    rot = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
    pose = np.eye(4)
    pose[:3, :3] = rot
    tr = t.transform.translation
    pose[:3, 3] = [tr.x, tr.y, tr.z]
    return pose


@dataclass
class BagFrames:
    """The TF tree of a bag: ``times`` (N,) sim s of the /tf messages, ``moving`` their transforms,
    ``static`` the /tf_static ones, ``edges`` (parent, child) and the URDF text."""

    times: np.ndarray
    moving: list[list]
    static: list
    edges: list[tuple[str, str]]
    urdf: str

    def world(self, i: int) -> dict[str, np.ndarray]:
        """Pose (4x4, odom frame) of every frame at /tf message ``i``."""
        poses = {"odom": np.eye(4)}
        pending = list(self.moving[i]) + list(self.static)
        while pending:  # parents first, whatever order the messages list them in
            rest = [t for t in pending if t.header.frame_id not in poses]
            for t in pending:
                if t.header.frame_id in poses:
                    poses[t.child_frame_id] = poses[t.header.frame_id] @ _pose(t)
            if len(rest) == len(pending):
                raise BagError(f"TF frames {sorted(t.child_frame_id for t in rest)} do not reach odom")
            pending = [t for t in rest if t.child_frame_id not in poses]
        return poses


def load_frames(path: str | Path) -> BagFrames:
    """Read the TF tree and robot description of a bag (BagError if it lacks them)."""
    with Bag(path) as bag:
        bag.require({topics.TF: TF_TYPE, topics.TF_STATIC: TF_TYPE,
                     topics.ROBOT_DESCRIPTION: topics.TOPIC_TYPES[topics.ROBOT_DESCRIPTION]})
        times, moving, static, urdf = [], [], [], ""
        for topic, msgtype, _, data in bag.messages([topics.TF, topics.TF_STATIC, topics.ROBOT_DESCRIPTION]):
            msg = bag.decode(data, msgtype)
            if topic == topics.TF and msg.transforms:
                s = msg.transforms[0].header.stamp
                times.append(s.sec + s.nanosec / NS)
                moving.append(list(msg.transforms))
            elif topic == topics.TF_STATIC:
                static = list(msg.transforms)
            elif topic == topics.ROBOT_DESCRIPTION:
                urdf = msg.data
    if not moving or not urdf:
        raise BagError(f"bag {path} holds no /tf messages or an empty /robot_description")
    edges = [(t.header.frame_id, t.child_frame_id) for t in moving[-1] + static]
    return BagFrames(np.array(times), moving, static, edges, urdf)


def _trunk_box(urdf: str) -> tuple[np.ndarray, np.ndarray]:
    """(size (3,), origin (3,)) of the first box of base_link in the URDF (a 0.1 m cube if none)."""
    root = ET.fromstring(urdf)
    for link in root.iter("link"):
        if link.get("name") != "base_link":
            continue
        for vis in link.iter("visual"):
            box = vis.find("geometry/box")
            if box is not None:
                org = vis.find("origin")
                xyz = np.array(org.get("xyz", "0 0 0").split(), float) if org is not None else np.zeros(3)
                return np.array(box.get("size").split(), float), xyz
    return np.full(3, 0.1), np.zeros(3)


def draw(frames: BagFrames, times: list[float], out: str | Path) -> list[float]:
    """Write the figure; returns the sim times of the /tf messages drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    size, origin = _trunk_box(frames.urdf)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * size / 2 + origin
    box_edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    fig = plt.figure(figsize=(4 * len(times) + 4, 4.2))
    drawn = []
    for k, t in enumerate(times):
        i = max(int(np.searchsorted(frames.times, t, side="right")) - 1, 0)
        drawn.append(float(frames.times[i]))
        world = frames.world(i)
        ax = fig.add_subplot(1, len(times) + 1, k + 1, projection="3d")
        base = world["base_link"]
        c = np.c_[corners, np.ones(8)] @ base.T
        for a, b in box_edges:
            ax.plot(*zip(c[a, :3], c[b, :3]), color="tab:blue", lw=1.2)
        for parent, child in frames.edges:
            if parent in world and child in world and parent != "odom":
                p, q = world[parent][:3, 3], world[child][:3, 3]
                ax.plot(*zip(p, q), color="tab:orange" if child.endswith("foot") else "k", lw=2)
        feet = np.array([world[c][:3, 3] for _, c in frames.edges if c.endswith("foot")])
        if len(feet):
            ax.scatter(*feet.T, color="tab:red", s=12)
        cx, cy = base[0, 3], base[1, 3]
        ax.set_xlim(cx - 0.4, cx + 0.4)
        ax.set_ylim(cy - 0.4, cy + 0.4)
        ax.set_zlim(0.0, 0.8)
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=10, azim=-75)  # nearly from the side, the robot's left
        ax.set_title(f"t = {frames.times[i]:.2f} s")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    ax = fig.add_subplot(1, len(times) + 1, len(times) + 1)
    path = np.array([[tf[0].transform.translation.x, tf[0].transform.translation.y] for tf in frames.moving])
    ax.plot(path[:, 0], path[:, 1], color="tab:blue")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("base_link in odom, from above")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return drawn


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="view", description=__doc__.splitlines()[0])
    ap.add_argument("bag")
    ap.add_argument("-o", "--output", required=True, help="PNG to write")
    ap.add_argument("--times", type=float, nargs="+", help="sim times to draw (s; default: 4 evenly spaced)")
    a = ap.parse_args(argv)
    try:
        frames = load_frames(a.bag)
        times = a.times or list(np.linspace(frames.times[0], frames.times[-1], 4))
        drawn = draw(frames, times, a.output)
    except BagError as exc:
        print(f"view: error: {exc}", file=sys.stderr)
        return 2
    print(f"view: {a.output}: {len(frames.times)} /tf messages, drawn at t = "
          + ", ".join(f"{t:.2f}" for t in drawn) + " s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
