"""Terrains as MuJoCo height fields (Table 3 curriculum; section 4.2.3 test course).

A terrain is a height grid (metres) on a regular x-y lattice. ``Terrain`` holds it with
its geometry and answers height queries; ``add_to_spec`` turns it into an hfield geom
(world geoms: contype 1, conaffinity 2) in a scene MjSpec.

The training curriculum is a grid of square tiles: rows are difficulty levels (0 =
nearly flat, last = Table 3's full value for the gait), columns are terrain kinds
(fractal, platforms, slope, gaps). Each environment spawns at the centre of its tile
and moves up a level when it walks far enough, down when it falls or lags.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import mujoco
import numpy as np

KINDS: tuple[str, ...] = ("fractal", "platforms", "slope", "gaps")

#: The height map's grid (m, body-frame x forward and y left, about the trunk): 13 x 7 points
#: from 0.5 m behind to 0.7 m ahead and 0.3 m to each side. The sim node publishes it on
#: /height_map and the learned gait selector observes it (eq. 1's H).
HEIGHT_MAP_XS = np.linspace(-0.5, 0.7, 13)
HEIGHT_MAP_YS = np.linspace(-0.3, 0.3, 7)


def height_map(terrain: Terrain | None, base_pos: np.ndarray, yaw: np.ndarray,
               xs: np.ndarray = HEIGHT_MAP_XS, ys: np.ndarray = HEIGHT_MAP_YS) -> np.ndarray:
    """Trunk height (m) above the ground at the body-frame grid offsets xs (nx,), ys (ny,)
    around each trunk: base_pos (N, 3) world position, yaw (N,) rad -> (N, ny, nx); the
    grid turns with the heading only (not roll or pitch). ``terrain`` None is flat ground at 0."""
    pos = np.atleast_2d(np.asarray(base_pos, float))
    yaw = np.atleast_1d(np.asarray(yaw, float))[:, None, None]
    X, Y = np.meshgrid(xs, ys)
    wx = pos[:, 0, None, None] + np.cos(yaw) * X - np.sin(yaw) * Y
    wy = pos[:, 1, None, None] + np.sin(yaw) * X + np.cos(yaw) * Y
    ground = np.zeros_like(wx) if terrain is None else terrain.height_at(wx, wy)
    return pos[:, 2, None, None] - ground


@dataclass(frozen=True)
class TerrainParams:
    """Full-difficulty terrain figures (Table 3, one column per gait).

    Attributes:
        fractal_height: peak-to-peak height of the fractal terrain (m).
        platform_height: maximum platform height (m).
        platform_density: platforms per square metre (1/m^2).
        platform_size: platform edge length (m).
        slope_deg: slope inclination (deg).
        gap_width: maximum gap width (m).
        gap_interval: minimum distance between gaps (m).
        slope_scale: share of the grade tan(slope_deg) that slope tiles get: 1 is Table 3's
            inclination; the policies trained before the fix had 0.5 (a 15 deg trot slope was
            7.6 deg), which their YAMLs replay with ``env.curriculum_slope_scale``.
    """

    fractal_height: float = 0.12
    platform_height: float = 0.08
    platform_density: float = 40.0
    platform_size: float = 0.15
    slope_deg: float = 15.0
    gap_width: float = 0.12
    gap_interval: float = 0.12
    slope_scale: float = 1.0


TABLE3: dict[str, TerrainParams] = {
    "walk": TerrainParams(0.15, 0.08, 40.0, 0.15, 20.0, 0.12, 0.12),
    "trot": TerrainParams(0.12, 0.08, 40.0, 0.15, 15.0, 0.12, 0.12),
    "gallop": TerrainParams(0.08, 0.04, 40.0, 0.15, 10.0, 0.12, 0.12),
}


@dataclass
class Terrain:
    """A height grid. heights[r, c] is the ground height (m) at x = x0 + c res, y = y0 + r res."""

    heights: np.ndarray
    resolution: float
    origin: tuple[float, float]
    tile_size: float = 0.0
    levels: int = 0
    kinds: tuple[str, ...] = field(default_factory=tuple)

    @property
    def size_xy(self) -> tuple[float, float]:
        rows, cols = self.heights.shape
        return (cols - 1) * self.resolution, (rows - 1) * self.resolution

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Ground height (m) at world points, bilinear, clamped to the grid's edge."""
        rows, cols = self.heights.shape
        fx = np.clip((np.asarray(x) - self.origin[0]) / self.resolution, 0, cols - 1.001)
        fy = np.clip((np.asarray(y) - self.origin[1]) / self.resolution, 0, rows - 1.001)
        c0 = np.floor(fx).astype(int)
        r0 = np.floor(fy).astype(int)
        tx, ty = fx - c0, fy - r0
        h = self.heights
        return (
            h[r0, c0] * (1 - tx) * (1 - ty)
            + h[r0, c0 + 1] * tx * (1 - ty)
            + h[r0 + 1, c0] * (1 - tx) * ty
            + h[r0 + 1, c0 + 1] * tx * ty
        )

    def tile_centre(self, level: np.ndarray, kind: np.ndarray) -> np.ndarray:
        """World (x, y) of curriculum tile centres, (N, 2)."""
        x = self.origin[0] + (np.asarray(level) + 0.5) * self.tile_size
        y = self.origin[1] + (np.asarray(kind) + 0.5) * self.tile_size
        return np.stack([x, y], axis=-1)

    def add_to_spec(self, spec: mujoco.MjSpec, name: str = "terrain", friction: float = 1.0) -> None:
        """Add the grid to a scene as an hfield geom, removing the flat floor if there is one."""
        for g in list(spec.geoms):
            if g.name == "floor":
                spec.delete(g)
        base = 1.0
        hmin = float(self.heights.min())
        span = max(float(self.heights.max()) - hmin, 1e-3)
        rows, cols = self.heights.shape
        sx, sy = self.size_xy
        hf = spec.add_hfield(name=name, size=[sx / 2, sy / 2, span, base], nrow=rows, ncol=cols)
        hf.userdata = ((self.heights - hmin) / span).astype(np.float32).ravel().tolist()
        spec.worldbody.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_HFIELD,
            hfieldname=name,
            pos=[self.origin[0] + sx / 2, self.origin[1] + sy / 2, hmin],
            contype=1,
            conaffinity=2,
            friction=[friction, 0.005, 0.0001],
            rgba=[0.45, 0.5, 0.55, 1],
        )


def fractal_noise(shape: tuple[int, int], rng: np.random.Generator, octaves: int = 5) -> np.ndarray:
    """Zero-mean fractal noise in [-0.5, 0.5] (sum of bilinearly upsampled random grids)."""
    rows, cols = shape
    out = np.zeros(shape)
    amp = 1.0
    for o in range(octaves):
        n = 2 ** (o + 2)
        coarse = rng.uniform(-1, 1, (n + 1, n + 1))
        yi = np.linspace(0, n, rows)
        xi = np.linspace(0, n, cols)
        r0 = np.minimum(np.floor(yi).astype(int), n - 1)
        c0 = np.minimum(np.floor(xi).astype(int), n - 1)
        ty = (yi - r0)[:, None]
        tx = (xi - c0)[None, :]
        g = coarse
        out += amp * (
            g[r0][:, c0] * (1 - ty) * (1 - tx)
            + g[r0][:, c0 + 1] * (1 - ty) * tx
            + g[r0 + 1][:, c0] * ty * (1 - tx)
            + g[r0 + 1][:, c0 + 1] * ty * tx
        )
        amp *= 0.5
    out -= out.mean()
    span = out.max() - out.min()
    return out / span if span > 0 else out


def make_tile(kind: str, difficulty: float, n: int, res: float, params: TerrainParams,
              rng: np.random.Generator) -> np.ndarray:
    """One square tile (n x n heights, m) of ``kind`` at difficulty in [0, 1]; the centre stays flat."""
    d = float(np.clip(difficulty, 0.0, 1.0))
    h = np.zeros((n, n))
    xs = (np.arange(n) - (n - 1) / 2) * res
    X, Y = np.meshgrid(xs, xs)
    if kind == "fractal":
        h = fractal_noise((n, n), rng) * params.fractal_height * d
    elif kind == "platforms":
        count = int(params.platform_density * (n * res) ** 2 * d * 0.25)
        k = max(1, int(round(params.platform_size / res)))
        for _ in range(count):
            r, c = rng.integers(0, n - k, 2)
            h[r : r + k, c : c + k] = rng.uniform(0, params.platform_height * d)
    elif kind == "slope":
        # A pyramid: up then down along x, so a robot walking forward meets both.
        grade = np.tan(np.radians(params.slope_deg * d))
        half = (n - 1) / 2 * res
        h = grade * (half - np.abs(X)) * params.slope_scale
        h = h - h[n // 2, n // 2]
    elif kind == "gaps":
        width = params.gap_width * d
        if width >= res:
            x = -n * res / 2 + 0.5
            while x < n * res / 2:
                w = rng.uniform(0.5 * width, width)
                h[:, (xs >= x) & (xs < x + w)] = -0.3
                x += w + params.gap_interval + rng.uniform(0, 0.3)
    else:
        raise ValueError(f"unknown terrain kind {kind!r}; expected one of {KINDS}")
    centre = (np.abs(X) < 0.3) & (np.abs(Y) < 0.3)
    h[centre] = 0.0 if kind != "slope" else h[centre]
    return h


def curriculum_terrain(gait: str, levels: int = 6, tile_size: float = 6.0, resolution: float = 0.05,
                       seed: int = 0, kinds: tuple[str, ...] = KINDS, slope_scale: float = 1.0) -> Terrain:
    """The training grid: ``levels`` rows of increasing difficulty by ``len(kinds)`` columns
    (``slope_scale``: TerrainParams.slope_scale)."""
    params = replace(TABLE3[gait], slope_scale=slope_scale)
    rng = np.random.default_rng(seed)
    n = int(round(tile_size / resolution))
    grid = np.zeros((len(kinds) * n + 1, levels * n + 1))
    for li in range(levels):
        for ki, kind in enumerate(kinds):
            tile = make_tile(kind, li / max(levels - 1, 1), n, resolution, params, rng)
            grid[ki * n : (ki + 1) * n, li * n : (li + 1) * n] = tile
    return Terrain(grid, resolution, (0.0, 0.0), tile_size, levels, tuple(kinds))


def flat_terrain(size: float = 20.0, resolution: float = 0.1) -> Terrain:
    n = int(size / resolution) + 1
    return Terrain(np.zeros((n, n)), resolution, (-size / 2, -size / 2))


#: Section 4.2.3's test terrains: fractal (height std 0.08 m), gaps up to 0.1 m,
#: discrete (platforms up to 0.1 m), slopes of 20 deg.
COURSE_PARAMS = TerrainParams(fractal_height=0.08 * 4.0, platform_height=0.1, platform_density=40.0,
                              platform_size=0.15, slope_deg=20.0, gap_width=0.1, gap_interval=0.12)


def test_course(seed: int = 0, length: float = 10.0, width: float = 4.0, padding: float = 2.0,
                resolution: float = 0.05, kinds: tuple[str, ...] = KINDS) -> Terrain:
    """Regions of ``length`` m along +x, one per kind, after ``padding`` m of flat start."""
    rng = np.random.default_rng(seed)
    n = int(round(length / resolution))
    rows = int(round(width / resolution)) + 1
    pad = int(round(padding / resolution))
    cols = [np.zeros((rows, pad))]
    for kind in kinds:
        tile = make_tile(kind, 1.0, max(n, rows), resolution, COURSE_PARAMS, rng)
        r0 = (tile.shape[0] - rows) // 2
        cols.append(tile[r0 : r0 + rows, :n] - tile[r0 + rows // 2, 0])
    cols.append(np.zeros((rows, pad)))
    return Terrain(np.concatenate(cols, axis=1), resolution, (-padding, -width / 2))
