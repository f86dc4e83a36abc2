"""Frames -> (features, targets): the sensor input and every label, built from raw shards.

``features`` (what the model may see): the BEV sensor tensor (``drif.sensor.features``) and the
ego vector [speed, acceleration, yaw rate, one-hot route command, navigation point].
``targets`` (ground truth): expert waypoints, static map M_t, auxiliary perception targets and
the pairwise risk labels of the paper.
"""
from __future__ import annotations

import dataclasses
import functools
import json
from dataclasses import dataclass, field

import numpy as np

from drif.collect import load_shard, read_manifest
from drif.labels import MapRaster, aux_targets
from drif.risk import RiskConfig, risk_labels
from drif.sensor import GridConfig, SensorConfig, features, to_ego
from drif.sim import layouts as L
from drif.sim.env import COMMANDS

LIGHT_STATES = ("green", "amber", "red")


@dataclass
class FrameConfig:
    grid: GridConfig = field(default_factory=GridConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    risk: RiskConfig = field(default_factory=RiskConfig)
    n_waypoints: int = 8
    waypoint_dt: float = 0.5
    seed: int = 0


@functools.lru_cache(maxsize=64)
def _layout(name: str, params_json: str):
    lay = L.build(name, **json.loads(params_json))
    return lay, MapRaster(lay)


def layout_of(route: dict):
    return _layout(route["layout"], json.dumps(route["layout_params"], sort_keys=True))


def lanes_near(layout, pose, grid: GridConfig, names=None) -> list[np.ndarray]:
    """Ego-frame centerlines of the layout's paths that pass through the grid (map information)."""
    out = []
    for name, p in layout.paths.items():
        if names is not None and name not in names:
            continue
        e = to_ego(p.xy, pose)
        inside = (e[:, 0] > grid.x_min) & (e[:, 0] < grid.x_max) & (e[:, 1] > grid.y_min) & (e[:, 1] < grid.y_max)
        if inside.any():
            out.append(e[inside])
    return out


class RouteFrames:
    """The frames of one route inside a loaded shard."""

    def __init__(self, arrays: dict, k: int):
        fpr, apr, opr = arrays["frames_per_route"], arrays["agents_per_route"], arrays["objects_per_route"]
        f0, a0, o0 = int(fpr[:k].sum()), int(apr[:k].sum()), int(opr[:k].sum())
        n = int(fpr[k])
        self.route = arrays["routes"][k]
        self.n = n
        for key in ("t", "ego", "speed", "accel", "yaw_rate", "command", "nav", "ranges", "lights", "n_agents"):
            setattr(self, key, arrays[key][f0:f0 + n])
        ag = arrays["agents"][a0:a0 + int(apr[k])]
        starts = np.concatenate([[0], np.cumsum(self.n_agents)])
        self.agents = [ag[starts[i]:starts[i + 1]] for i in range(n)]
        self.objects = arrays["objects"][o0:o0 + int(opr[k])]


def _boxes(agents: np.ndarray, objects: np.ndarray) -> np.ndarray:
    from drif.sim.geometry import box_corners
    rows = [agents[:, 1:6]] if len(agents) else []
    if len(objects):
        rows.append(objects)
    if not rows:
        return np.zeros((0, 4, 2))
    a = np.concatenate(rows)
    return box_corners(a[:, :2], a[:, 2], a[:, 3], a[:, 4])


def _sweep(fr: RouteFrames, i: int, cfg: SensorConfig, rng) -> dict:
    x, y, h = fr.ego[i]
    true = fr.ranges[i].astype(np.float64)
    noisy = true + rng.normal(0.0, cfg.range_noise, len(true))
    hit = (true < cfg.max_range - 1e-3) & (rng.random(len(true)) >= cfg.dropout)
    ang = h + 2 * np.pi * np.arange(len(true)) / len(true)
    pts = np.stack([x + noisy * np.cos(ang), y + noisy * np.sin(ang)], 1)
    return {"ranges": np.where(hit, noisy, cfg.max_range), "true_ranges": true, "hits_world": pts[hit]}


def build_frame(fr: RouteFrames, i: int, cfg: FrameConfig, with_targets: bool = True) -> dict:
    """Features (and targets) of frame ``i`` of a route; deterministic in (route id, i, seed)."""
    layout, raster = layout_of(fr.route)
    pose = tuple(fr.ego[i])
    rng = np.random.default_rng([cfg.seed, fr.route["id"], i])
    stride_t = float(fr.t[1] - fr.t[0]) if fr.n > 1 else 0.2
    # history sweeps at the frame rate of the log (same noise stream per frame, so re-used sweeps match)
    past = [_sweep(fr, j, cfg.sensor, np.random.default_rng([cfg.seed, fr.route["id"], j]))["hits_world"]
            for j in range(max(0, i - cfg.sensor.frames + 1), i)]
    sweep = _sweep(fr, i, cfg.sensor, np.random.default_rng([cfg.seed, fr.route["id"], i]))
    static = raster.sample(cfg.grid, pose)
    boxes = _boxes(fr.agents[i], fr.objects)
    lights = []
    for k, sl in enumerate(layout.stop_lines):
        st = int(fr.lights[i][k]) if k < fr.lights.shape[1] else -1
        if sl.kind != "light" or st < 0:
            continue
        p = next(iter(sl.at))
        xy = layout.paths[p].at(np.array([sl.at[p]]))[0][0]
        lights.append((xy, LIGHT_STATES[st]))
    bev = features(cfg.grid, cfg.sensor, pose, sweep, past, MapRaster.sensor_maps(static), lights, boxes, rng)
    cmd = np.zeros(len(COMMANDS), np.float32)
    cmd[int(fr.command[i])] = 1.0
    ego_vec = np.concatenate([[fr.speed[i], fr.accel[i], fr.yaw_rate[i]], cmd, fr.nav[i]]).astype(np.float32)
    out = {"bev": bev, "ego": ego_vec}
    if not with_targets:
        return out
    # future ego poses (expert trajectory, from the log), in the current ego frame
    step = max(1, int(round(cfg.waypoint_dt / stride_t)))
    idx = np.minimum(i + step * np.arange(1, cfg.n_waypoints + 1), fr.n - 1)
    fut = fr.ego[idx]
    wp = to_ego(fut[:, :2], pose).astype(np.float32)
    valid = (i + step * np.arange(1, cfg.n_waypoints + 1) <= fr.n - 1).astype(np.float32)
    ego_fut = np.concatenate([wp, (fut[:, 2:3] - pose[2])], 1)
    # agents' futures by id (hold the last pose once an agent leaves)
    cur = fr.agents[i]
    ag_fut = np.zeros((len(cur), cfg.n_waypoints, 3))
    for n_, a in enumerate(cur):
        last = a
        for k, j in enumerate(idx):
            m = fr.agents[j][fr.agents[j][:, 0] == a[0]] if len(fr.agents[j]) else np.zeros((0, 8))
            if len(m):
                last = m[0]
            p = to_ego(last[None, 1:3], pose)[0]
            ag_fut[n_, k] = (p[0], p[1], last[3] - pose[2])
    rcfg = dataclasses.replace(cfg.risk, times=tuple(cfg.waypoint_dt * np.arange(1, cfg.n_waypoints + 1)))
    lanes = lanes_near(layout, pose, cfg.grid, names=fr.route["corridor"] if fr.route["corridor"] else None)
    lanes = lanes or lanes_near(layout, pose, cfg.grid)
    risk = risk_labels(ego_fut, ag_fut, cur[:, 4:6] if len(cur) else np.zeros((0, 2)), lanes, cfg=rcfg, rng=rng)
    light_xy = [xy for xy, _ in lights]
    agents_w = cur[:, 1:8] if len(cur) else np.zeros((0, 7))
    aux = aux_targets(cfg.grid, pose, agents_w, static, light_xy, sweep["true_ranges"])
    out.update({"waypoints": wp, "waypoints_valid": valid, "target_speed": np.float32(fr.speed[min(i + step, fr.n - 1)]),
                "static": static.astype(np.int64), "aux": aux, "risk": risk,
                "ego_future": ego_fut, "agent_futures": ag_fut, "agent_sizes": cur[:, 4:6] if len(cur) else np.zeros((0, 2))})
    return out


class ShardDataset:
    """Random access to every frame of a collected dataset (shards are loaded lazily, checked)."""

    def __init__(self, root: str, cfg: FrameConfig | None = None, verify: bool = True):
        self.root, self.cfg, self.verify = root, cfg or FrameConfig(), verify
        self.manifest = read_manifest(root)
        self.index = []          # (shard k, route k, frame i)
        self._routes = {}
        for s, entry in enumerate(self.manifest["shards"]):
            arrays = load_shard(root, entry, verify)
            for r in range(len(arrays["frames_per_route"])):
                for i in range(int(arrays["frames_per_route"][r])):
                    self.index.append((s, r, i))
            self._routes[s] = [RouteFrames(arrays, r) for r in range(len(arrays["frames_per_route"]))]

    def __len__(self) -> int:
        return len(self.index)

    def route_frames(self, s: int, r: int) -> RouteFrames:
        return self._routes[s][r]

    def __getitem__(self, k: int) -> dict:
        s, r, i = self.index[k]
        return build_frame(self._routes[s][r], i, self.cfg)
