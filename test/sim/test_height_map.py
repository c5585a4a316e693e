"""multigait_sim.terrain.height_map: the /height_map grid, shared by the sim node and the selector."""

import numpy as np

from multigait_sim import terrain as T


def test_the_grid_turns_with_the_heading_and_reads_the_terrain():
    heights = np.zeros((41, 41))
    heights[:, 21:] = 0.1  # a 0.1 m step at x > 0.05 m
    ter = T.Terrain(heights, 0.05, (-1.0, -1.0))
    hm = T.height_map(ter, np.array([[0.0, 0.0, 0.3], [0.0, 0.0, 0.3]]), np.array([0.0, np.pi]))
    assert hm.shape == (2, T.HEIGHT_MAP_YS.size, T.HEIGHT_MAP_XS.size) == (2, 7, 13)
    ahead = T.HEIGHT_MAP_XS > 0.1
    np.testing.assert_allclose(hm[0][:, ahead], 0.2)  # facing +x: the step is ahead
    np.testing.assert_allclose(hm[1][:, ahead], 0.3)  # facing -x: ahead is low ground
    np.testing.assert_allclose(T.height_map(None, np.array([[1.0, 2.0, 0.31]]), np.array([0.4])), 0.31)


def test_the_simulator_publishes_the_same_grid():
    from multigait_sim.core import SimConfig, Simulator

    sim = Simulator(SimConfig())
    d = sim.data
    yaw = 2 * np.arctan2(d.qpos[6], d.qpos[3])
    np.testing.assert_allclose(sim.height_map(), T.height_map(sim.terrain, d.qpos[None, 0:3], np.array([yaw]))[0])
