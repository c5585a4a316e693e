"""What the training environment draws for its episodes: velocity commands and gait frequencies.

Pure functions of a NumPy generator and an ``EnvConfig`` (read by attribute), so that the
draws are tested on their own and the order in which they consume the generator, which a
resumed or replayed run depends on, is fixed in one place.
"""

from __future__ import annotations

import numpy as np


def draw_commands(rng: np.random.Generator, n: int, cfg, vx_max: float) -> tuple[np.ndarray, np.ndarray]:
    """n forward speeds (m/s, uniform over ``cfg.vx_range[0]`` to ``vx_max``, the command
    curriculum's top) and yaw rates (rad/s, uniform over ``cfg.yaw_range``); a share
    ``cfg.zero_command_prob`` of them standing still (both zero)."""
    vx = rng.uniform(cfg.vx_range[0], vx_max, n)
    wz = rng.uniform(*cfg.yaw_range, n)
    stand = rng.random(n) < cfg.zero_command_prob
    vx[stand] = 0.0
    wz[stand] = 0.0
    return vx, wz


def draw_frequencies(rng: np.random.Generator, n: int, cfg) -> np.ndarray:
    """n gait frequencies (Hz): uniform over ``cfg.freq_range``, except a share
    ``cfg.freq_low_share`` of them at its low end exactly.

    With a share of 0 this draws exactly what the committed runs drew (one uniform draw, no
    other use of the generator), so their recipes replay unchanged.
    """
    if not 0.0 <= cfg.freq_low_share <= 1.0:
        raise ValueError(f"env.freq_low_share must be within [0, 1], got {cfg.freq_low_share}")
    freq = rng.uniform(*cfg.freq_range, n)
    if cfg.freq_low_share > 0.0:
        freq[rng.random(n) < cfg.freq_low_share] = cfg.freq_range[0]
    return freq
