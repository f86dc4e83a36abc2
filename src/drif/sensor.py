"""What the learned model may see: an ego-centric BEV grid built from a LiDAR-like ray caster.

Feature builders live here and see only sensor returns: a ray stops at the first vehicle or
object it hits (occlusion), road-surface and lane-marking returns exist only where rays reach
the ground (with dropout and a limited range), and a traffic light's state is seen only when
the ray to its stop line is not blocked. Target builders (``drif.labels``) see everything.

Grid: ego frame, x forward, y to the right; row 0 is the far front edge (x = x_max), column 0
the left edge (y = y_min). Default extent 64 m ahead, 16 m behind, +-24 m, 0.5 m cells.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from drif.sim.geometry import box_corners


@functools.lru_cache(maxsize=None)
def _cell_centers(x_min: float, x_max: float, y_min: float, y_max: float, res: float) -> np.ndarray:
    h, w = GridConfig(x_min, x_max, y_min, y_max, res).shape
    xs = x_max - (np.arange(h) + 0.5) * res
    ys = y_min + (np.arange(w) + 0.5) * res
    cc = np.stack(np.meshgrid(xs, ys, indexing="ij"), -1)
    cc.flags.writeable = False                   # shared by every caller: read-only
    return cc


@functools.lru_cache(maxsize=None)
def _cell_polar(x_min: float, x_max: float, y_min: float, y_max: float, res: float, n_rays: int):
    cc = _cell_centers(x_min, x_max, y_min, y_max, res)
    dist = np.hypot(cc[..., 0], cc[..., 1])
    ang = np.arctan2(cc[..., 1], cc[..., 0]) % (2 * np.pi)
    k = np.round(ang / (2 * np.pi) * n_rays).astype(np.int64) % n_rays
    dist.flags.writeable = k.flags.writeable = False
    return dist, k


@dataclass
class GridConfig:
    x_min: float = -16.0
    x_max: float = 64.0
    y_min: float = -24.0
    y_max: float = 24.0
    res: float = 0.5

    @property
    def shape(self) -> tuple[int, int]:
        return int(round((self.x_max - self.x_min) / self.res)), int(round((self.y_max - self.y_min) / self.res))

    def cell_centers(self) -> np.ndarray:
        """(H, W, 2) ego-frame coordinates of the cell centres (computed once per grid; read-only)."""
        return _cell_centers(self.x_min, self.x_max, self.y_min, self.y_max, self.res)

    def cell_polar(self, n_rays: int) -> tuple[np.ndarray, np.ndarray]:
        """(H, W) distance of each cell centre from the ego, and the index of the ray through it
        (computed once per grid and ray count; read-only)."""
        return _cell_polar(self.x_min, self.x_max, self.y_min, self.y_max, self.res, n_rays)

    def index(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Row, column and in-grid mask of ego-frame points (M, 2)."""
        r = np.floor((self.x_max - pts[:, 0]) / self.res).astype(np.int64)
        c = np.floor((pts[:, 1] - self.y_min) / self.res).astype(np.int64)
        h, w = self.shape
        ok = (r >= 0) & (r < h) & (c >= 0) & (c < w)
        return r, c, ok


@dataclass
class SensorConfig:
    n_rays: int = 360
    max_range: float = 70.0
    range_noise: float = 0.05       # m, std of the range noise
    dropout: float = 0.02           # object returns lost
    ground_range: float = 40.0      # road-surface returns
    ground_dropout: float = 0.3
    marking_range: float = 30.0
    marking_dropout: float = 0.2
    light_range: float = 50.0
    frames: int = 4                 # 1 or 4: LiDAR hit history aligned to the current pose


def to_ego(pts: np.ndarray, pose) -> np.ndarray:
    x, y, h = pose
    d = np.asarray(pts, float) - np.array([x, y])
    c, s = np.cos(h), np.sin(h)
    return np.stack([d[..., 0] * c + d[..., 1] * s, -d[..., 0] * s + d[..., 1] * c], -1)


def to_world(pts: np.ndarray, pose) -> np.ndarray:
    x, y, h = pose
    c, s = np.cos(h), np.sin(h)
    p = np.asarray(pts, float)
    return np.stack([x + p[..., 0] * c - p[..., 1] * s, y + p[..., 0] * s + p[..., 1] * c], -1)


def cast_rays(origin, boxes: np.ndarray, n_rays: int, max_range: float, heading: float = 0.0) -> np.ndarray:
    """Range of the first hit of each ray against oriented boxes (B, 4, 2) -> (n_rays,).

    Rays start at ``origin`` at angles ``heading + 2*pi*k/n_rays``; no hit reads ``max_range``.
    """
    ang = heading + 2 * np.pi * np.arange(n_rays) / n_rays
    d = np.stack([np.cos(ang), np.sin(ang)], 1)                          # R, 2
    if len(boxes) == 0:
        return np.full(n_rays, max_range)
    p = boxes.reshape(-1, 4, 2)
    # a box wholly beyond max_range can only give hits that the final min() caps anyway
    ctr = p.mean(1)
    rad = np.sqrt(((p - ctr[:, None]) ** 2).sum(-1)).max(1)
    dc = ctr - np.asarray(origin, float)
    p = p[np.sqrt((dc * dc).sum(1)) - rad <= max_range + 1.0]       # 1 m: far above rounding
    if len(p) == 0:
        return np.full(n_rays, max_range)
    a = p.reshape(-1, 2)
    b = np.roll(p, -1, axis=1).reshape(-1, 2)
    e = b - a                                                           # S, 2
    w = a - np.asarray(origin, float)                                   # S, 2
    denom = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]   # R, S
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[None, :, 0] * e[None, :, 1] - w[None, :, 1] * e[None, :, 0]) / denom
        u = (w[None, :, 0] * d[:, None, 1] - w[None, :, 1] * d[:, None, 0]) / denom
    ok = (np.abs(denom) > 1e-9) & (t > 0) & (u >= 0) & (u <= 1)
    t = np.where(ok, t, np.inf).min(axis=1)
    return np.minimum(t, max_range)


def rasterize(grid: GridConfig, pts: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    h, w = grid.shape
    out = np.zeros((h, w), np.float32) if out is None else out
    if len(pts):
        r, c, ok = grid.index(np.asarray(pts).reshape(-1, 2))
        out[r[ok], c[ok]] = 1.0
    return out


def scan(ego_pose, boxes_world: np.ndarray, cfg: SensorConfig, rng) -> dict:
    """One LiDAR sweep: noisy ranges with dropout, and the hit points in world coordinates."""
    x, y, h = ego_pose
    true = cast_rays((x, y), boxes_world, cfg.n_rays, cfg.max_range, h)
    rng_n = true + rng.normal(0.0, cfg.range_noise, cfg.n_rays)
    hit = (true < cfg.max_range) & (rng.random(cfg.n_rays) >= cfg.dropout)
    ang = h + 2 * np.pi * np.arange(cfg.n_rays) / cfg.n_rays
    pts = np.stack([x + rng_n * np.cos(ang), y + rng_n * np.sin(ang)], 1)
    return {"ranges": np.where(hit, rng_n, cfg.max_range).astype(np.float32), "true_ranges": true.astype(np.float32),
            "hits_world": pts[hit]}


def visible_mask(grid: GridConfig, ranges: np.ndarray, n_rays: int) -> np.ndarray:
    """Cells a ray passes through before its first return (the free space the sensor saw)."""
    dist, k = grid.cell_polar(n_rays)
    return (dist < ranges[k] - 0.3).astype(np.float32)


def light_visible(ego_pose, target_xy, boxes_world) -> bool:
    x, y, _ = ego_pose
    d = np.asarray(target_xy, float) - np.array([x, y])
    dist = float(np.hypot(*d))
    if dist < 1e-3:
        return True
    heading = float(np.arctan2(d[1], d[0]))
    return bool(cast_rays((x, y), boxes_world, 1, dist, heading)[0] >= dist - 0.5)


def features(grid: GridConfig, cfg: SensorConfig, pose, sweep: dict, past: list, maps: dict,
             lights: list, boxes_world: np.ndarray, rng) -> np.ndarray:
    """The BEV sensor tensor (C, H, W), float32.

    Channels: LiDAR hits for each of ``cfg.frames`` sweeps (oldest first, re-projected into the
    current ego frame), visible free space, road-surface returns, lane-marking returns, and the
    red / amber / green light states painted at the stop lines the sensor can see.
    ``past``: the previous sweeps (hits_world arrays), most recent last. ``maps``: ego-frame
    drivable and marking rasters (H, W) from ``drif.labels.MapRaster`` — used only inside the
    cells the rays actually reached. ``lights``: (stop-line world xy, state) pairs.
    """
    h, w = grid.shape
    chans = []
    sweeps = (list(past)[-(cfg.frames - 1):] if cfg.frames > 1 else []) + [sweep["hits_world"]]
    while len(sweeps) < cfg.frames:
        sweeps.insert(0, np.zeros((0, 2)))
    for hw in sweeps:
        chans.append(rasterize(grid, to_ego(hw, pose) if len(hw) else hw))
    vis = visible_mask(grid, sweep["ranges"], cfg.n_rays)
    chans.append(vis)
    dist = grid.cell_polar(cfg.n_rays)[0]
    ground = vis * maps["drivable"] * (dist < cfg.ground_range) * (rng.random((h, w)) >= cfg.ground_dropout)
    mark = vis * maps["marking"] * (dist < cfg.marking_range) * (rng.random((h, w)) >= cfg.marking_dropout)
    chans += [ground.astype(np.float32), mark.astype(np.float32)]
    lt = np.zeros((3, h, w), np.float32)
    for xy, state in lights:
        p = to_ego(np.asarray(xy)[None], pose)[0]
        if np.hypot(*p) > cfg.light_range or not light_visible(pose, xy, boxes_world):
            continue
        k = {"red": 0, "amber": 1, "green": 2}[state]
        r, c, ok = grid.index(p[None] + np.stack([np.zeros(9), np.linspace(-1.6, 1.6, 9)], 1))
        lt[k, r[ok], c[ok]] = 1.0
    chans += list(lt)
    return np.stack(chans).astype(np.float32)


def n_channels(cfg: SensorConfig) -> int:
    return cfg.frames + 3 + 3


def scene_boxes(env, exclude_ego: bool = True) -> np.ndarray:
    """World-frame boxes (B, 4, 2) of every vehicle and object but the ego."""
    objs = [v for v in env.road.vehicles if not (exclude_ego and v is env.vehicle)] + list(env.road.objects)
    if not objs:
        return np.zeros((0, 4, 2))
    xy = np.array([o.position for o in objs])
    hd = np.array([o.heading for o in objs])
    L = np.array([o.LENGTH for o in objs])
    W = np.array([o.WIDTH for o in objs])
    return box_corners(xy, hd, L, W)


class OnlineSensor:
    """The feature builder in closed loop: the same BEV tensor as the training frames, built
    each tick from what a sensor would return (ray hits, visible ground, visible lights)."""

    def __init__(self, grid: GridConfig, cfg: SensorConfig, stride: int = 2, seed: int = 0):
        self.grid, self.cfg, self.stride, self.seed = grid, cfg, stride, seed
        self.raster = None
        self.history: list = []

    def reset(self, env) -> None:
        from drif.labels import MapRaster
        self.raster = MapRaster(env.layout)
        self.history = []
        self.tick = 0

    def __call__(self, env) -> np.ndarray:
        from drif.labels import MapRaster
        e = env.vehicle
        pose = (float(e.position[0]), float(e.position[1]), float(e.heading))
        boxes = scene_boxes(env)
        rng = np.random.default_rng([self.seed, env.route["id"], self.tick, 7])
        sweep = scan(pose, boxes, self.cfg, rng)
        self.history.append(sweep["hits_world"])
        keep = self.stride * max(self.cfg.frames - 1, 0) + 1
        self.history = self.history[-keep:]
        past = [self.history[-1 - k * self.stride] for k in range(self.cfg.frames - 1, 0, -1)
                if len(self.history) > k * self.stride]
        static = self.raster.sample(self.grid, pose)
        lights = []
        for sl in env.layout.stop_lines:
            if sl.kind != "light":
                continue
            p = next(iter(sl.at))
            xy = env.layout.paths[p].point_at(sl.at[p])
            lights.append((xy, env.layout.cycle.state(sl.group, env.t)))
        self.tick += 1
        return features(self.grid, self.cfg, pose, sweep, past, MapRaster.sensor_maps(static), lights, boxes, rng)
