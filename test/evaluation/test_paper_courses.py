"""The TSR courses and the projectile (evaluation.courses) on the ROS-free core."""

import mujoco
import numpy as np
import pytest

from multigait_control.evaluation import courses as C
from multigait_control.training.env import EnvConfig, GaitEnv
from multigait_msgs_py import robot
from multigait_sim.core import SimConfig, Simulator


@pytest.fixture(scope="module")
def course():
    return C.build_course(C.CourseConfig(), seed=3)


def lane_rows(course, name):
    cfg = course.config
    r0 = int(round((course.lane_y[name] - cfg.lane_width / 2 - course.terrain.origin[1]) / cfg.resolution))
    return course.terrain.heights[r0:r0 + int(round(cfg.lane_width / cfg.resolution))]


def xs(course):
    t = course.terrain
    return t.origin[0] + np.arange(t.heights.shape[1]) * t.resolution


def test_every_course_is_longer_than_the_run(course):
    cfg = course.config
    assert set(course.lane_y) == set(C.COURSES)
    x = xs(course)
    assert x[0] == pytest.approx(-cfg.start_pad) and x[-1] == pytest.approx(cfg.length + cfg.run_out)
    assert cfg.length == 10.0 and cfg.run_out > 0 and C.SPAWN_X < 0 < cfg.length
    # the start pad is flat in every lane, so no robot spawns on an obstacle
    for name in C.COURSES:
        assert np.all(lane_rows(course, name)[:, x < 0] == 0.0)


def test_fractal_height_std_is_0_08(course):
    h = lane_rows(course, "fractal")[:, (xs(course) >= 0) & (xs(course) <= 10.0)]
    assert h.std() == pytest.approx(0.08, rel=1e-6)


def test_slopes_are_20_degrees(course):
    profile = lane_rows(course, "slope")[0]
    grade = np.abs(np.diff(profile)) / course.config.resolution
    assert np.degrees(np.arctan(grade.max())) == pytest.approx(20.0, abs=0.01)
    assert profile.max() == pytest.approx(np.tan(np.radians(20.0)) * 2.5, abs=1e-3)


def test_discrete_blocks_differ_by_at_most_0_1_m(course):
    h = lane_rows(course, "discrete")[:, xs(course) >= 0]
    assert 0.09 < h.max() - h.min() <= 0.1
    k = int(round(0.15 / course.config.resolution))
    assert np.all(h[:k, :k] == h[0, 0])  # one block is one height


def test_gaps_open_at_most_0_1_m_at_the_surface(course):
    profile = lane_rows(course, "gaps")[0]
    x, res = xs(course), course.config.resolution
    deep = profile < -0.1
    starts = np.flatnonzero(np.diff(deep.astype(int)) == 1)  # last ground vertex before a gap
    ends = np.flatnonzero(np.diff(deep.astype(int)) == -1) + 1  # first ground vertex after it
    widths = (ends - starts) * res
    assert len(widths) == len(course.gaps) > 20
    np.testing.assert_allclose(widths, [w for _, w in course.gaps], atol=1e-9)
    np.testing.assert_allclose(x[starts], [x0 for x0, _ in course.gaps], atol=1e-9)
    assert widths.max() == pytest.approx(0.1) and widths.min() >= 0.05 - 1e-9
    assert np.all(x[starts[1:]] - x[ends[:-1]] >= 0.12 - res)
    assert profile.min() == pytest.approx(-0.3)


def test_a_projectile_imparts_its_momentum():
    sim = Simulator(SimConfig(seed=0))
    m, d = sim.model, sim.data
    total = float(np.sum(m.body_mass))

    def momentum():
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        return d.subtree_linvel[1] * float(np.sum(m.body_mass[1:]))

    before = momentum()
    dv = C.projectile_dv(np.random.default_rng(5), np.array([total]))[0]
    d.qvel[0:2] += dv
    change = momentum() - before
    assert np.linalg.norm(change) == pytest.approx(0.1 * 40.0, rel=1e-6)
    np.testing.assert_allclose(change[:2] / np.linalg.norm(change[:2]), dv / np.linalg.norm(dv), atol=1e-9)
    angles = np.arctan2(*C.projectile_dv(np.random.default_rng(1), np.full(4000, 12.0)).T[::-1])
    assert np.histogram(angles, bins=4, range=(-np.pi, np.pi))[0].min() > 850  # every direction


def test_the_training_env_runs_on_a_course():
    course = C.build_course(C.CourseConfig(length=1.0, run_out=0.5, lane_width=2.0), seed=0)
    spawn = np.concatenate([course.spawn(n, np.random.default_rng(0), 1) for n in C.COURSES])
    env = GaitEnv(EnvConfig(num_envs=len(spawn), num_models=1, randomize=False, curriculum=False, init_noise=0.0,
                            projectile_rate=0.0), terrain=course.terrain)
    env.spawn_pose = spawn
    env.reset_idx(np.arange(len(spawn)), first=True)
    qpos = env.state[:, 1:1 + env.nq]
    np.testing.assert_allclose(qpos[:, 0:2], spawn[:, 0:2])
    np.testing.assert_allclose(qpos[:, 2], robot.SPAWN_HEIGHT, atol=1e-9)  # the pad is at 0
    np.testing.assert_allclose(qpos[:, 3:7], np.tile([1.0, 0, 0, 0], (len(spawn), 1)), atol=1e-12)
    assert env.terrain is course.terrain
