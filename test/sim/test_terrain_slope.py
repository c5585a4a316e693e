"""The curriculum's slope tiles have Table 3's inclination (or the scaled grade older recipes replay)."""

import numpy as np
import pytest

from multigait_sim import terrain as T


@pytest.mark.parametrize("scale", [1.0, 0.5])
def test_slope_tile_grade_is_table3_inclination_times_the_scale(scale):
    params = T.TerrainParams(slope_deg=15.0, slope_scale=scale)
    res, n = 0.05, 120
    h = T.make_tile("slope", 1.0, n, res, params, np.random.default_rng(0))
    row = h[n // 2]
    grade = np.abs(np.diff(row[n // 2 + 5:n - 5])) / res  # down the far side of the pyramid
    assert grade == pytest.approx(np.tan(np.radians(15.0)) * scale, rel=1e-6)


def test_curriculum_terrain_passes_the_scale_to_its_slope_tiles():
    full = T.curriculum_terrain("trot", levels=2, tile_size=3.0, seed=0, kinds=("slope",))
    half = T.curriculum_terrain("trot", levels=2, tile_size=3.0, seed=0, kinds=("slope",), slope_scale=0.5)
    assert np.ptp(full.heights) == pytest.approx(2 * np.ptp(half.heights), rel=1e-6)
