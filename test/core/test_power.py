"""Joint dynamics and power accounting: hand-made arrays, and the accounting against MuJoCo's own forces."""

import mujoco
import numpy as np
import pytest

from multigait_control.core import metrics
from multigait_control.core.policy_file import LEGACY_JOINT_DYNAMICS, trained_joint_dynamics
from multigait_control.evaluation.feasibility import feasible_range, range_mean
from multigait_control.evaluation.power import rise_time
from multigait_sim.core import SimConfig, Simulator
from multigait_sim.dynamics import JointDynamics


def test_power_terms_on_hand_made_arrays():
    qd = np.array([[1.0, -2.0, 0.5] + [0.0] * 9])
    tau = np.array([[3.0, 4.0, -2.0] + [1.0] * 9])
    p = metrics.joint_power_terms(qd, tau, damping=0.5, frictionloss=0.2, pd_kd=0.5)
    # joint powers 3, -8, -1: |.| sums to 12, positive 3, negative -9
    assert p["abs"][0] == pytest.approx(12.0)
    assert p["positive"][0] == pytest.approx(3.0)
    assert p["negative"][0] == pytest.approx(-9.0)
    assert p["damping"][0] == pytest.approx(0.5 * (1 + 4 + 0.25))
    assert p["friction"][0] == pytest.approx(0.2 * 3.5)
    assert p["pd_damping"][0] == pytest.approx(0.5 * (1 + 4 + 0.25))
    np.testing.assert_allclose(p["per_joint"][0, :3], [3.0, 8.0, 1.0])
    assert p["abs"][0] == pytest.approx(metrics.joint_power(qd, tau)[0])
    assert p["net_abs"][0] == pytest.approx(6.0)  # |3 - 8 - 1|: eq. 24's |q_dot^T tau|


def test_leg_net_separates_cancellation_within_a_leg_from_across_legs():
    # FR: thigh +6 W, calf -4 W (net +2); FL: hip -2 W (net -2); RR, RL idle.
    qd = np.zeros((1, 12))
    tau = np.zeros((1, 12))
    qd[0, [1, 2, 3]] = [2.0, -1.0, 1.0]
    tau[0, [1, 2, 3]] = [3.0, 4.0, -2.0]
    p = metrics.joint_power_terms(qd, tau)
    assert p["abs"][0] == pytest.approx(12.0)
    assert p["leg_net"][0] == pytest.approx(4.0)  # |6 - 4| + |-2|
    assert p["net_abs"][0] == pytest.approx(0.0)  # the two legs' nets cancel too
    b = metrics.power_breakdown(qd, tau, mass=10.0, speed=np.ones(1))
    assert b["leg_net_w"] == 4.0
    assert b["within_leg_share"] == pytest.approx(8.0 / 12.0, abs=1e-4)
    assert b["across_leg_share"] == pytest.approx(4.0 / 12.0, abs=1e-4)
    assert b["cot_net"] == 0.0


def test_power_terms_take_per_environment_damping():
    qd = np.ones((2, 5, 12))
    p = metrics.joint_power_terms(qd, np.zeros((2, 5, 12)), damping=np.array([[0.0], [2.0]]))
    np.testing.assert_allclose(p["damping"], [[0.0] * 5, [24.0] * 5])


def test_action_jitter_is_the_share_above_the_cutoff():
    t = np.arange(500) * 0.02
    slow = np.sin(2 * np.pi * 2.0 * t)[:, None] * np.ones(12)
    fast = np.sin(2 * np.pi * 20.0 * t)[:, None] * np.ones(12)
    assert metrics.action_jitter(slow, 0.02) < 0.01
    assert metrics.action_jitter(fast, 0.02) > 0.99
    assert metrics.action_jitter(slow + fast, 0.02) == pytest.approx(0.5, abs=0.02)
    assert metrics.action_jitter(np.ones((100, 12)), 0.02) == 0.0
    assert np.isnan(metrics.action_jitter(np.ones((2, 12)), 0.02))


def test_power_breakdown_shares_and_cot():
    qd = np.tile([2.0] + [0.0] * 11, (10, 1))
    tau = np.tile([5.0] + [0.0] * 11, (10, 1))
    b = metrics.power_breakdown(qd, tau, mass=10.0, speed=np.full(10, 1.0), damping=1.0, frictionloss=0.5, pd_kd=0.5)
    assert b["abs_w"] == 10.0 and b["positive_w"] == 10.0 and b["negative_w"] == 0.0
    assert b["damping_w"] == 4.0 and b["damping_share"] == 0.4
    assert b["friction_w"] == 1.0 and b["friction_share"] == 0.1
    assert b["pd_damping_w"] == 2.0 and b["pd_damping_share"] == 0.2
    assert b["cot"] == pytest.approx(10.0 / (10.0 * metrics.GRAVITY), abs=1e-4)
    assert b["per_joint_w"]["j0"] == 10.0 and np.isnan(b["jitter"])


def test_rotor_power_is_the_armatures_share_of_the_motor_torque():
    # One joint at 2 rad/s speeding up at 100 rad/s^2 with 3 N m, armature 0.01: the rotor
    # takes 0.01 * 100 * 2 = 2 W of the 6 W; the link alone would have needed (3 - 1) * 2 = 4 W.
    qd = np.zeros((4, 12))
    qdd = np.zeros((4, 12))
    tau = np.zeros((4, 12))
    qd[:, 1], qdd[:, 1], tau[:, 1] = 2.0, [100.0, 100.0, -100.0, -100.0], 3.0
    r = metrics.rotor_power(qd, qdd, tau, 0.01)
    assert r["rotor"] == pytest.approx([2.0] * 4)
    assert r["abs_link"] == pytest.approx([4.0, 4.0, 8.0, 8.0])
    b = metrics.power_breakdown(qd, tau, mass=10.0, speed=np.ones(4), joint_acc=qdd, armature=0.01)
    assert b["rotor_w"] == 2.0 and b["abs_link_w"] == 6.0 and b["rotor_share"] == pytest.approx(2.0 / 6.0, abs=1e-4)
    assert "rotor_w" not in metrics.power_breakdown(qd, tau, mass=10.0, speed=np.ones(4))


def test_power_shares_of_the_summed_absolute_power_and_zero_without_power():
    mean = {"abs": 20.0, "damping": 2.0, "friction": 1.0, "pd_damping": 5.0, "leg_net": 12.0, "net_abs": 8.0}
    s = metrics.power_shares(mean)
    assert s == {"damping_share": 0.1, "friction_share": 0.05, "pd_damping_share": 0.25,
                 "within_leg_share": 0.4, "across_leg_share": 0.2}
    assert set(metrics.power_shares({k: 0.0 for k in mean}).values()) == {0.0}


def test_speed_ratio_by_band_splits_the_frequency_range_at_its_midpoint():
    v = np.array([0.2, 0.3, 0.6, 0.1, 0.5])
    cmd = np.array([0.4, 0.4, 0.4, 0.01, 0.5])
    freq = np.array([0.8, 1.1, 1.2, 1.6, 1.6])  # (0.8, 1.6): the midpoint 1.2 is high
    r = metrics.speed_ratio_by_band(v, cmd, freq, (0.8, 1.6))
    assert r["low"] == pytest.approx(0.5 / 0.8)
    assert r["high"] == pytest.approx(1.1 / 0.9)  # the 0.01 m/s command is left out
    assert metrics.speed_ratio_by_band(v, cmd, np.full(5, 0.8), (0.8, 1.6)).keys() == {"low"}
    assert metrics.speed_ratio_by_band(v, np.zeros(5), freq, (0.8, 1.6)) == {}


def test_joint_dynamics_defaults_are_the_papers_and_bad_values_are_refused():
    jd = JointDynamics()
    assert (jd.damping, jd.frictionloss) == (0.0, 0.0) and jd.armature > 0
    for bad in ({"damping": -1.0}, {"frictionloss": float("nan")}, {"armature": float("inf")}):
        with pytest.raises(ValueError, match="joint"):
            JointDynamics(**bad)


def test_simulator_writes_the_joint_dynamics_and_the_accounting_matches_mujoco():
    sim = Simulator(SimConfig())
    dof = sim.ids.dof_adr
    assert np.all(sim.model.dof_damping[dof] == 0) and np.all(sim.model.dof_frictionloss[dof] == 0)
    jd = JointDynamics(damping=0.7, frictionloss=0.3, armature=0.02)
    sim = Simulator(SimConfig(joint=jd))
    m, d = sim.model, sim.data
    np.testing.assert_allclose(m.dof_damping[dof], 0.7)
    np.testing.assert_allclose(m.dof_armature[dof], 0.02)
    d.qvel[dof] = np.random.default_rng(0).uniform(-8, 8, 12)
    mujoco.mj_forward(m, d)
    # MuJoCo's damper force is -d q_dot; the power it dissipates is what we account.
    dissipated = -float(np.sum(d.qfrc_damper[dof] * d.qvel[dof]))
    p = metrics.joint_power_terms(d.qvel[dof], np.zeros(12), jd.damping, jd.frictionloss)
    assert p["damping"] == pytest.approx(dissipated, rel=1e-9)


def test_trained_joint_dynamics_from_metadata():
    assert trained_joint_dynamics({}) == LEGACY_JOINT_DYNAMICS
    jd = trained_joint_dynamics({"joint_dynamics": {"damping": 0.0, "frictionloss": 0.0, "armature": 0.01}})
    assert jd == JointDynamics()


def test_feasible_range_with_the_speed_criterion():
    r = {"command": [0.0, 0.1, 0.2, 0.3, 0.4], "failure_rate": [0] * 5, "tracking_rmse": [0.1] * 5,
         "contact_error": [0.1] * 5, "mean_speed": [0.0, 0.05, 0.1, 0.28, 0.35]}
    assert feasible_range(r) == (0.0, 0.4)
    # 0.1 and 0.2 m/s commanded, half reached: under 80 %; the standstill command needs no speed.
    assert feasible_range(r, speed_ratio=0.8) == (0.3, 0.4)
    r["mean_speed"][1:3] = [0.09, 0.17]
    assert feasible_range(r, speed_ratio=0.8) == (0.0, 0.4)


def test_feasible_range_with_the_body_contact_criterion():
    r = {"command": [0.0, 0.1, 0.2, 0.3, 0.4], "failure_rate": [0] * 5, "tracking_rmse": [0.1] * 5,
         "contact_error": [0.1] * 5, "body_contact_share": [0.0, 0.3, 0.0, 0.0, 0.01]}
    assert feasible_range(r) == (0.0, 0.4)
    assert feasible_range(r, body_contact=0.01) == (0.2, 0.4)  # the knee down at 0.1 m/s splits it
    del r["body_contact_share"]  # a sweep from before the measurement cannot pass it
    assert feasible_range(r, body_contact=0.01) is None


def test_range_mean_averages_inside_the_range_only():
    r = {"command": [0.0, 0.1, 0.2, 0.3], "cot": [9.0, 2.0, 1.0, 5.0]}
    assert range_mean(r, "cot", (0.1, 0.2)) == pytest.approx(1.5)
    assert range_mean(r, "cot", None) is None


def test_rise_time_uses_a_window_mean():
    t = np.arange(0, 5, 0.001)
    v = np.clip(t - 1.0, 0.0, 1.0)  # ramps from 0 to 1 m/s between t = 1 and 2 s
    assert rise_time(t, v, 1.0, window=0.001) == pytest.approx(1.9, abs=0.002)
    # the mean over [T - 0.5, T] is 0.9 where (u^2 - 2u + 0.9) = 0, u = T - 1.5: T = 2.5 - sqrt(0.1)
    assert rise_time(t, v, 1.0, window=0.5) == pytest.approx(2.5 - np.sqrt(0.1), abs=0.002)
    assert rise_time(t, v, 2.0) == float("inf")


def test_stride_breakdown_on_hand_made_arrays():
    t = np.arange(2000) * 0.001
    qd = np.zeros((2000, 12))
    tau = np.zeros((2000, 12))
    qd[:, [1, 2]] = [2.0, 1.0]  # FR thigh +6 W, calf -2 W: 8 W, 4 W of it against each other
    tau[:, [1, 2]] = [3.0, -2.0]
    qd[:, 4], tau[:, 4] = 1.0, 5.0  # FL thigh 5 W
    contact = np.zeros((2000, 4), bool)
    contact[:1000, 0] = True  # FR on the ground for the first half
    z = 0.28 + 0.01 * np.sin(2 * np.pi * 2.0 * t)  # 1 cm, 2 Hz
    s = metrics.stride_breakdown(qd, tau, contact, 10.0, z, np.full(2000, 1.0), 0.001)
    assert s["per_leg_w"] == {"FR": 8.0, "FL": 5.0, "RR": 0.0, "RL": 0.0}
    assert s["stance_w"] == pytest.approx(4.0) and s["swing_w"] == pytest.approx(9.0)
    assert s["stance_within_leg_w"] == pytest.approx(2.0) and s["swing_within_leg_w"] == pytest.approx(2.0)
    assert s["stance_share"] == 0.125
    assert s["trunk_forward_w"] == pytest.approx(0.0, abs=1e-9)
    # m g z swings by m g 2 pi f A sin(.): mean |.| is m g 4 f A (z_dot^2 adds a few %)
    assert s["trunk_vertical_w"] == pytest.approx(10.0 * metrics.GRAVITY * 4 * 2.0 * 0.01, rel=0.05)
    # leg-axis split (FR in stance half the time): length |(-2 - 3/2) 1| = 3.5 W, rotation |3 (2 + 1/2)| = 7.5 W
    assert s["stance_leg_length_w"] == pytest.approx(1.75) and s["stance_leg_rotation_w"] == pytest.approx(3.75)


def test_leg_axis_turns_by_half_the_knee_angle_on_the_model():
    """stride_breakdown's leg-axis split against the model's own kinematics: the hip-to-foot
    line of the FR leg turns by LEG_AXIS_KNEE_RATE times a knee change, and its length is
    2 l cos(knee / 2)."""
    sim = Simulator(SimConfig())
    m, d = sim.model, sim.data
    thigh = m.joint("FR_thigh_joint")
    foot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "FR_foot")

    def axis(q_thigh, q_calf):
        d.qpos[thigh.qposadr[0]], d.qpos[m.joint("FR_calf_joint").qposadr[0]] = q_thigh, q_calf
        mujoco.mj_kinematics(m, d)
        rel = d.geom_xpos[foot] - d.xanchor[thigh.id]
        return np.arctan2(rel[0], -rel[2]), np.linalg.norm(rel[[0, 2]])

    d.qpos[:] = m.qpos0
    a0, r0 = axis(0.8, -1.5)
    a1, _ = axis(0.8, -1.3)
    assert abs(a1 - a0) == pytest.approx(metrics.LEG_AXIS_KNEE_RATE * 0.2, abs=1e-6)
    assert r0 == pytest.approx(2 * 0.2 * np.cos(1.5 / 2), abs=1e-6)
