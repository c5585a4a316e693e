"""The A1 model, the PD law and the simulator core (unit and seeded behaviour tests)."""

import mujoco
import numpy as np
import pytest

from multigait_msgs_py import robot
from multigait_sim.core import SimConfig, SimulationDiverged, Simulator
from multigait_sim.model import RobotIds, load_spec
from multigait_sim.pd import PDConfig, apply_pd_gains, delayed_targets, pd_torque


def test_model_mass_joint_order_and_names():
    m = load_spec().compile()
    assert np.sum(m.body_mass) == pytest.approx(robot.NOMINAL_MASS, abs=1e-6)
    assert np.sum(m.body_mass) == pytest.approx(12.453, abs=0.01)
    ids = RobotIds.from_model(m)
    hinge_names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(1, m.njnt)]
    assert hinge_names == list(robot.JOINT_NAMES)
    assert list(ids.qpos_adr) == list(range(7, 19))
    for j, name in enumerate(robot.JOINT_NAMES):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        np.testing.assert_allclose(m.jnt_range[jid], [robot.JOINT_LOWER[j], robot.JOINT_UPPER[j]])
    for g in robot.FOOT_GEOMS:
        gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        assert m.geom_type[gid] == mujoco.mjtGeom.mjGEOM_SPHERE
        assert m.geom_size[gid][0] == pytest.approx(0.02)


def test_pd_law_matches_closed_form_and_clips():
    m = load_spec().compile()
    ids = RobotIds.from_model(m)
    cfg = PDConfig(kp=20.0, kd=0.5)
    apply_pd_gains(m, ids.actuator, cfg, motor_strength=1.1, pd_factor=0.9)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    q = robot.DEFAULT_JOINT_POS + rng.uniform(-0.3, 0.3, 12)
    qd = rng.uniform(-5, 5, 12)
    target = robot.DEFAULT_JOINT_POS + rng.uniform(-0.5, 0.5, 12)
    target[4] = q[4] + 3.0  # large error: must clip at 33.5 N m
    d.qpos[ids.qpos_adr] = q
    d.qvel[ids.dof_adr] = qd
    d.ctrl[ids.actuator] = target
    mujoco.mj_forward(m, d)
    expected = pd_torque(target, q, qd, cfg, 1.1, 0.9)
    # Hand-worked: joint 0 = 1.1*0.9*(20*(t-q) - 0.5*qd), before clipping.
    hand = 0.99 * (20 * (target[0] - q[0]) - 0.5 * qd[0])
    assert expected[0] == pytest.approx(hand)
    np.testing.assert_allclose(d.actuator_force[ids.actuator], expected, atol=1e-9)
    assert d.actuator_force[ids.actuator[4]] == pytest.approx(33.5)


def test_delayed_targets_hold_previous_for_latency():
    prev = np.zeros((2, 12))
    new = np.ones((2, 12))
    out = delayed_targets(prev, new, np.array([0, 3]), 5)
    assert out.shape == (2, 5, 12)
    np.testing.assert_array_equal(out[0, :, 0], [1, 1, 1, 1, 1])
    np.testing.assert_array_equal(out[1, :, 0], [0, 0, 0, 1, 1])


def test_latency_in_simulator():
    sim = Simulator(SimConfig(latency_ms=5.0))
    target = robot.DEFAULT_JOINT_POS + 0.2
    sim.set_target(target)
    ctrls = []
    for _ in range(8):
        sim.step()
        ctrls.append(sim.data.ctrl[sim.ids.actuator[0]])
    np.testing.assert_allclose(ctrls[:5], robot.DEFAULT_JOINT_POS[0])
    np.testing.assert_allclose(ctrls[5:], target[0])


def test_robot_stands_for_10_seconds_without_command():
    sim = Simulator(SimConfig(seed=3))
    heights, tilts, torques = [], [], []
    for k in range(10_000):
        sim.step()
        if k % 20 == 0:
            r = sim.readings()
            heights.append(r.base_pos[2])
            w, x, y, z = r.base_quat
            tilts.append(np.degrees(np.arccos(np.clip(1 - 2 * (x * x + y * y), -1, 1))))
            torques.append(np.abs(r.tau).max())
    heights = np.array(heights[25:])
    assert 0.20 < heights.min() and heights.max() < 0.33
    assert max(tilts) < 10.0
    assert max(torques) <= 33.5 + 1e-9
    assert not sim.has_command


def test_off_foot_touch_zones_see_a_kneeling_robot_and_not_a_standing_one():
    """Standing, the feet carry the whole weight and nothing else touches; dropped low with its
    legs folded under it, the robot lands on its knees or trunk, which the zones report."""
    sim = Simulator(SimConfig())
    for _ in range(1000):
        sim.step()
    r = sim.readings()
    assert r.off_foot_force.shape == (len(robot.OFF_FOOT_TOUCH_SENSORS),) == (9,)
    assert np.all(r.off_foot_force == 0.0)
    assert r.foot_force.sum() == pytest.approx(sim.mass * 9.81, rel=0.05)
    folded = robot.DEFAULT_JOINT_POS.copy()
    folded[1::3], folded[2::3] = 0.9, -2.6
    sim.reset()
    sim.data.qpos[2] = 0.12
    sim.data.qpos[sim.ids.qpos_adr] = folded
    sim.set_target(folded)
    for _ in range(500):
        sim.step()
    r = sim.readings()
    on_body = r.off_foot_force[list(robot.FALL_TOUCH_INDEX)]
    assert on_body.sum() > 0.3 * sim.mass * 9.81
    assert [robot.OFF_FOOT_TOUCH_SENSORS[i] for i in robot.FALL_TOUCH_INDEX] == \
        [f"{g}_touch" for g in robot.FALL_GEOMS[1:]] + ["trunk_touch"]


def test_divergence_is_detected_and_reset_is_clean():
    sim = Simulator(SimConfig())
    sim.data.qvel[7] = np.nan
    with pytest.raises(SimulationDiverged, match="diverged"):
        sim.step()
    sim.reset()
    sim.step_control()
    r = sim.readings()
    assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.qd))


def test_bad_target_rejected():
    sim = Simulator(SimConfig())
    with pytest.raises(ValueError):
        sim.set_target(np.full(12, np.nan))
    with pytest.raises(ValueError):
        sim.set_target(np.zeros(11))


def test_target_clamped_to_what_a_driver_takes():
    """The sim takes targets up to TARGET_MARGIN_FREE beyond the joint range (a policy may ask
    for more torque than the limit's position gives) and clamps the rest; the servos' own control
    range does not clip them tighter."""
    from multigait_sim.pd import TARGET_MARGIN_FREE

    sim = Simulator(SimConfig())
    sim.set_target(np.full(12, 10.0))
    np.testing.assert_allclose(sim.target, robot.JOINT_UPPER + TARGET_MARGIN_FREE)
    sim.set_target(np.full(12, -10.0))
    np.testing.assert_allclose(sim.target, robot.JOINT_LOWER - TARGET_MARGIN_FREE)
    ranges = sim.model.actuator_ctrlrange[sim.ids.actuator]
    np.testing.assert_allclose(ranges[:, 1], robot.JOINT_UPPER + TARGET_MARGIN_FREE)


def test_a_target_past_the_knee_stop_pushes_harder():
    """A knee held bent at -1.5 rad: a target at its stop (-0.92) gives kp x 0.58 N m; one past
    the stop gives more, up to the torque limit (what the target margin is for)."""
    from multigait_sim.pd import PDConfig, clip_target, pd_torque

    q = robot.DEFAULT_JOINT_POS.copy()
    asked = q.copy()
    asked[2] = -0.2
    at_stop = pd_torque(clip_target(asked, 0.0), q, np.zeros(12), PDConfig())[2]
    free = pd_torque(clip_target(asked, 2.5), q, np.zeros(12), PDConfig())[2]
    assert at_stop == pytest.approx(20.0 * (robot.JOINT_UPPER[2] - q[2]))
    assert free == pytest.approx(20.0 * 1.3) and free > at_stop
    with pytest.raises(ValueError, match="target_margin"):
        PDConfig(target_margin=3.0)


@pytest.mark.parametrize("name", ["fractal", "slope", "gaps", "discrete", "course"])
def test_terrains_build_and_robot_spawns_above_ground(name):
    sim = Simulator(SimConfig(terrain=name, seed=1))
    sim.step_control()
    r = sim.readings()
    ground = sim.terrain.height_at(r.base_pos[0], r.base_pos[1])
    assert r.base_pos[2] - ground > 0.15


def test_initial_noise_comes_from_the_seed_and_stays_within_its_bound():
    def start(seed, noise):
        return Simulator(SimConfig(seed=seed, init_noise=noise)).readings().q

    nominal = start(1, 0.0)
    np.testing.assert_array_equal(nominal, robot.DEFAULT_JOINT_POS)
    a, b, again = start(1, 0.1), start(2, 0.1), start(1, 0.1)
    np.testing.assert_array_equal(a, again)  # one seed, one start: lock-step runs stay identical
    assert np.abs(a - b).max() > 0.01
    assert np.abs(a - robot.DEFAULT_JOINT_POS).max() <= 0.1 + 1e-9
    assert np.all(a >= robot.JOINT_LOWER) and np.all(a <= robot.JOINT_UPPER)
    sim = Simulator(SimConfig(seed=1, init_noise=0.1))
    sim.reset()  # the next draw of the same stream: a restarted run starts elsewhere
    assert np.abs(sim.readings().q - a).max() > 0.01
