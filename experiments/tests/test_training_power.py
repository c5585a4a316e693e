"""experiments.training_power: the energy kernel's slope and the per-bin summary, on hand-made arrays."""

import numpy as np
import pytest

from experiments.training_power import kernel_slope, summarise
from multigait_control.training.rewards import kernel


def test_kernel_slope_is_the_derivative_of_the_reward_kernel():
    x = np.array([0.2, 0.6, 1.0, 1.8, 3.0])
    h = 1e-6
    numeric = (kernel(x - h, 1.3, 0.5) - kernel(x + h, 1.3, 0.5)) / (2 * h)
    np.testing.assert_allclose(kernel_slope(x, 1.3, 0.5), numeric, rtol=1e-6)
    # steepest at 1/sqrt(2 beta); nearly flat at 3 for beta 0.5, where training's per-step CoT often lies
    assert kernel_slope(np.array([1.0]), 1.0, 0.5)[0] == pytest.approx(np.exp(-0.5))
    assert kernel_slope(np.array([3.0]), 1.0, 0.5)[0] < 0.06 * kernel_slope(np.array([1.0]), 1.0, 0.5)[0]


def test_summarise_bins_by_command_and_skips_thin_bins():
    n = 200
    data = {
        "vx_cmd": np.r_[np.full(n, 0.05), np.full(n, 1.0), np.full(10, 2.0)],
        "vx": np.r_[np.full(n, 0.04), np.full(n, 0.95), np.full(10, 1.9)],
        "power": np.r_[np.full(n, 40.0), np.full(n, 150.0), np.full(10, 300.0)],
        "pd_damping": np.r_[np.full(n, 10.0), np.full(n, 100.0), np.full(10, 200.0)],
        "cot": np.r_[np.full(n, 3.0), np.linspace(0.5, 1.5, n), np.full(10, 1.2)],
    }
    s = summarise(data, 1.0, 0.5)
    assert set(s["bins"]) == {"0.0-0.1", "0.9-1.2"}  # 10 samples at 2.0 m/s are too few for a bin
    fast = s["bins"]["0.9-1.2"]
    assert fast["n"] == n and fast["power_w"] == pytest.approx(150.0) and fast["pd_damping_w"] == pytest.approx(100.0)
    assert fast["cot_p10"] < fast["cot_p50"] < fast["cot_p90"] and fast["cot_p50"] == pytest.approx(1.0)
    assert s["bins"]["0.0-0.1"]["kernel_slope"] == pytest.approx(3.0 * np.exp(-4.5))
    assert s["all"]["n"] == 2 * n + 10
