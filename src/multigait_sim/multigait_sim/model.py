"""Loading the A1 MJCF and looking up MuJoCo IDs by the names of multigait_msgs_py.robot."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from multigait_msgs_py import robot


def models_dir() -> Path:
    """Directory holding a1.xml: $MULTIGAIT_MODELS, the repo's models/, or the installed share."""
    env = os.environ.get("MULTIGAIT_MODELS")
    if env:
        return Path(env)
    repo = Path(__file__).resolve().parents[3] / "models"
    if (repo / "a1.xml").exists():
        return repo
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("multigait_sim")) / "models"
    except Exception:  # noqa: BLE001 - any failure means "not installed with colcon"
        pass
    raise FileNotFoundError(
        "cannot find the A1 model: set MULTIGAIT_MODELS to the folder holding a1.xml"
    )


def load_spec(scene: str = "scene_flat.xml") -> mujoco.MjSpec:
    """The scene as an editable MjSpec (terrains add height fields to it)."""
    return mujoco.MjSpec.from_file(str(models_dir() / scene))


@dataclass(frozen=True)
class RobotIds:
    """MuJoCo indices of the robot's named parts, looked up once per model."""

    qpos_adr: np.ndarray  # (12,) qpos address of each joint, JOINT_NAMES order
    dof_adr: np.ndarray  # (12,) qvel address of each joint
    actuator: np.ndarray  # (12,) actuator id driving each joint
    trunk_body: int
    foot_geoms: np.ndarray  # (4,)
    fall_geoms: np.ndarray
    floor_geoms: np.ndarray
    sensor_adr: dict  # sensor name -> (adr, dim)

    @classmethod
    def from_model(cls, m: mujoco.MjModel) -> RobotIds:
        def jid(name: str) -> int:
            return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)

        joints = [jid(n) for n in robot.JOINT_NAMES]
        if min(joints) < 0:
            missing = [n for n, j in zip(robot.JOINT_NAMES, joints) if j < 0]
            raise ValueError(f"model lacks joints {missing}")
        act = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in robot.ACTUATOR_NAMES]
        for a, j in zip(act, joints):
            if a < 0 or m.actuator_trnid[a, 0] != j:
                raise ValueError("actuators must drive the joints in JOINT_NAMES order")
        geom = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n)  # noqa: E731
        sensors = {}
        for i in range(m.nsensor):
            sensors[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, i)] = (
                int(m.sensor_adr[i]),
                int(m.sensor_dim[i]),
            )
        robot_bodies = set()
        trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, robot.TRUNK_BODY)
        for b in range(m.nbody):
            r = b
            while r > 0 and r != trunk:
                r = m.body_parentid[r]
            if r == trunk:
                robot_bodies.add(b)
        floors = [g for g in range(m.ngeom) if m.geom_bodyid[g] == 0 and m.geom_contype[g] & 1]
        return cls(
            qpos_adr=np.array([m.jnt_qposadr[j] for j in joints]),
            dof_adr=np.array([m.jnt_dofadr[j] for j in joints]),
            actuator=np.array(act),
            trunk_body=trunk,
            foot_geoms=np.array([geom(n) for n in robot.FOOT_GEOMS]),
            fall_geoms=np.array([geom(n) for n in robot.FALL_GEOMS]),
            floor_geoms=np.array(floors),
            sensor_adr=sensors,
        )

    def sensor(self, sensordata: np.ndarray, name: str) -> np.ndarray:
        """Slice of ``sensordata`` (..., nsensordata) for one named sensor."""
        adr, dim = self.sensor_adr[name]
        return sensordata[..., adr : adr + dim]
