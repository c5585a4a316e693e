"""The TSR test courses of section 4.2.3 (Fig. 4), ROS-free: five 10 m lanes in one height field.

One height field holds every course side by side, one lane of ``lane_width`` m each along y,
so one batched environment runs all the trials of a column at once (each robot in its own
lane; the robots do not see each other). Along x, every lane has a flat start pad from
``-start_pad`` to 0 (the robot spawns at ``SPAWN_X``), the course region from 0 to
``length`` (the finish line: a trial succeeds when the trunk crosses it), then ``run_out``
m more of the same terrain, so that a robot is still on the course when it crosses, and
running off the end is never what ends a trial (it is over by then).

The lanes (COURSES), as the paper gives them:
    fractal     fractal noise (terrain.fractal_noise) scaled to a height standard deviation
                of ``fractal_std`` (0.08 m) over the region, faded in over its first
                ``fade_in`` m so the pad does not end in a step
    slope       ramps of ``slope_deg`` (20 deg) up and down, ``ramp_length`` m each
    discrete    square blocks of ``block_size`` m, each at a uniform random height in
                [0, ``block_max``]: no two points differ by more than 0.1 m
    gaps        trenches across the lane, ``gap_depth`` deep, open ``gap_widths`` m at the
                surface (a multiple of the resolution, up to 0.1 m), ``gap_interval`` m of
                ground between them
    projectile  flat ground; the harness throws a ``projectile_mass`` kg sphere at
                ``projectile_speed`` m/s at the trunk every ``projectile_interval`` s from a
                random horizontal direction (projectile_dv)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from multigait_sim import terrain as T

COURSES: tuple[str, ...] = ("fractal", "slope", "discrete", "gaps", "projectile")
#: Where each robot spawns along x (m): on the start pad, half a metre before the region.
SPAWN_X = -0.5


@dataclass(frozen=True)
class CourseConfig:
    """The test courses (section 4.2.3); lengths in m, angles in deg.

    Attributes:
        length: the region each trial must cross (m): 10 in the paper.
        start_pad: flat ground before the region (m).
        run_out: terrain after the finish line (m).
        lane_width: width of one lane (m); robots spawn within ``spawn_spread`` m of its centre.
        spawn_spread: half-width (m) of the band of lateral spawn positions.
        resolution: height-field cell (m); the gap widths are multiples of it.
        fractal_std: height standard deviation of the fractal lane's region (m).
        fade_in: length over which the fractal heights fade in from the pad (m).
        slope_deg: ramp inclination (deg).
        ramp_length: horizontal length of one ramp (m).
        block_size: edge of a discrete block (m).
        block_max: the discrete blocks' heights are uniform in [0, block_max] (m).
        gap_max: widest gap at the surface (m).
        gap_min: narrowest gap at the surface (m).
        gap_interval: (min, max) ground between two gaps (m).
        gap_depth: depth of the gaps (m).
        projectile_mass: kg.
        projectile_speed: m/s.
        projectile_interval: s between two hits.
    """

    length: float = 10.0
    start_pad: float = 1.5
    run_out: float = 4.0
    lane_width: float = 6.0
    spawn_spread: float = 1.0
    resolution: float = 0.025
    fractal_std: float = 0.08
    fade_in: float = 0.5
    slope_deg: float = 20.0
    ramp_length: float = 2.5
    block_size: float = 0.15
    block_max: float = 0.1
    gap_max: float = 0.1
    gap_min: float = 0.05
    gap_interval: tuple[float, float] = (0.12, 0.4)
    gap_depth: float = 0.3
    projectile_mass: float = 0.1
    projectile_speed: float = 40.0
    projectile_interval: float = 0.5


@dataclass
class Course:
    """The lanes' height field and where each lane lies.

    ``terrain``: the height field (multigait_sim.terrain.Terrain); ``lane_y``: {course: the
    lane's centre line y (m)}; ``gaps``: the gaps' (x start, width) at the surface (m), in order.
    """

    terrain: T.Terrain
    lane_y: dict[str, float]
    config: CourseConfig
    gaps: list[tuple[float, float]]

    def spawn(self, course: str, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, 3) spawn poses x, y (m), yaw (rad, 0: facing the finish) in ``course``'s lane."""
        y = self.lane_y[course] + rng.uniform(-self.config.spawn_spread, self.config.spawn_spread, n)
        return np.stack([np.full(n, SPAWN_X), y, np.zeros(n)], axis=1)


def _xs(cfg: CourseConfig) -> np.ndarray:
    cols = int(round((cfg.start_pad + cfg.length + cfg.run_out) / cfg.resolution)) + 1
    return -cfg.start_pad + np.arange(cols) * cfg.resolution


def fractal_lane(xs: np.ndarray, rows: int, cfg: CourseConfig, rng: np.random.Generator) -> np.ndarray:
    """(rows, len(xs)) heights: fractal noise with std ``fractal_std`` over the region x in [0, length]."""
    h = T.fractal_noise((rows, len(xs)), rng)
    h *= np.clip(xs / max(cfg.fade_in, 1e-9), 0.0, 1.0)[None, :]
    region = (xs >= 0) & (xs <= cfg.length)
    h -= h[:, region].mean()
    h *= cfg.fractal_std / h[:, region].std()
    h[:, xs < 0] = 0.0
    return h


def slope_profile(xs: np.ndarray, cfg: CourseConfig) -> np.ndarray:
    """Heights (m) along x: from 0 at x = 0, up ``ramp_length`` m at ``slope_deg``, down as long, repeated."""
    grade = np.tan(np.radians(cfg.slope_deg))
    s = np.mod(np.maximum(xs, 0.0), 2.0 * cfg.ramp_length)
    return grade * np.where(s < cfg.ramp_length, s, 2.0 * cfg.ramp_length - s)


def discrete_lane(xs: np.ndarray, rows: int, cfg: CourseConfig, rng: np.random.Generator) -> np.ndarray:
    """(rows, len(xs)) heights: ``block_size`` squares at uniform heights in [0, block_max] over x >= 0."""
    k = max(1, int(round(cfg.block_size / cfg.resolution)))
    nb_r, nb_c = -(-rows // k), -(-len(xs) // k)
    blocks = rng.uniform(0.0, cfg.block_max, (nb_r, nb_c))
    h = np.kron(blocks, np.ones((k, k)))[:rows, :len(xs)]
    h[:, xs < 0] = 0.0
    return h


def gap_profile(xs: np.ndarray, cfg: CourseConfig, rng: np.random.Generator) -> tuple[np.ndarray, list]:
    """Heights (m) along x with trenches from x = 0.1 m on, and the gaps' (x start, width) at the surface.

    A height field interpolates between vertices, so a trench with w / res - 1 deep vertices
    opens exactly w between the last vertex of ground before it and the first after it.
    """
    res = cfg.resolution
    widths = np.arange(int(np.ceil(cfg.gap_min / res - 1e-9)), int(np.floor(cfg.gap_max / res + 1e-9)) + 1)
    if len(widths) == 0 or widths[0] < 2:
        raise ValueError(f"gaps of {cfg.gap_min}-{cfg.gap_max} m need at least two cells of {res} m")
    h = np.zeros(len(xs))
    gaps = []
    i = int(np.searchsorted(xs, 0.1 - 1e-9))
    while True:
        cells = int(rng.choice(widths))
        if i + cells >= len(xs):
            break
        h[i + 1:i + cells] = -cfg.gap_depth  # vertices i and i + cells stay ground
        gaps.append((float(xs[i]), round(cells * res, 9)))
        i += cells + int(round(rng.uniform(*cfg.gap_interval) / res))
    return h, gaps


def build_course(cfg: CourseConfig = CourseConfig(), seed: int = 0, courses: tuple[str, ...] = COURSES) -> Course:
    """All ``courses`` as lanes of one height field, lane i centred at y = i * lane_width."""
    rng = np.random.default_rng(seed)
    xs = _xs(cfg)
    rows = int(round(cfg.lane_width / cfg.resolution))
    lanes, lane_y, gaps = [], {}, []
    for i, name in enumerate(courses):
        if name == "fractal":
            h = fractal_lane(xs, rows, cfg, rng)
        elif name == "slope":
            h = np.tile(slope_profile(xs, cfg), (rows, 1))
        elif name == "discrete":
            h = discrete_lane(xs, rows, cfg, rng)
        elif name == "gaps":
            profile, gaps = gap_profile(xs, cfg, rng)
            h = np.tile(profile, (rows, 1))
        elif name == "projectile":
            h = np.zeros((rows, len(xs)))
        else:
            raise ValueError(f"unknown course {name!r}; expected one of {COURSES}")
        lanes.append(h)
        lane_y[name] = i * cfg.lane_width
    heights = np.concatenate(lanes + [lanes[-1][-1:]], axis=0)  # one more row closes the last lane
    origin = (float(xs[0]), -cfg.lane_width / 2)
    return Course(T.Terrain(heights, cfg.resolution, origin), lane_y, cfg, gaps)


def projectile_dv(rng: np.random.Generator, robot_mass: np.ndarray, cfg: CourseConfig = CourseConfig()) -> np.ndarray:
    """(n, 2) world-frame change (m/s) of each robot's trunk velocity from one hit.

    The sphere (``projectile_mass`` kg at ``projectile_speed`` m/s, from a uniformly random
    horizontal direction) stops in the robot (a plastic impact), so the robot's momentum
    changes by m_p v_p: added to the floating base's linear velocity, which carries the legs
    with it, that is a velocity change of m_p v_p / ``robot_mass`` (kg, (n,)).
    """
    m = np.asarray(robot_mass, float).reshape(-1)
    ang = rng.uniform(-np.pi, np.pi, len(m))
    dv = cfg.projectile_mass * cfg.projectile_speed / m
    return np.stack([dv * np.cos(ang), dv * np.sin(ang)], axis=1)
