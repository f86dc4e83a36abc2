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
import os
from dataclasses import dataclass, field

import numpy as np

from drif.collect import load_shard, read_manifest
from drif.labels import MapRaster, aux_targets
from drif.risk import RiskConfig, risk_labels
from drif.sensor import GridConfig, SensorConfig, features, to_ego
from drif.sim import layouts as L
from drif.sim.env import COMMANDS

LIGHT_STATES = ("green", "amber", "red")


#: Seconds between training waypoints, and between the risk labels' future steps: two logged
#: frames at the default stride (2 x 0.1 s). The one default of ``data.waypoint_dt``
#: (``drif.config.DataConfig``) and of ``FrameConfig``.
WAYPOINT_DT = 0.4


@dataclass
class FrameConfig:
    grid: GridConfig = field(default_factory=GridConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    risk: RiskConfig = field(default_factory=RiskConfig)
    n_waypoints: int = 8
    waypoint_dt: float = WAYPOINT_DT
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
        # recovery data (drif.collect.PerturbConfig): a perturbed action between frame j and j+1
        self.perturbed = arrays["perturbed"][f0:f0 + n] if "perturbed" in arrays else np.zeros(n, bool)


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


def _unperturbed(fr: RouteFrames, i: int, n: int) -> np.ndarray:
    """``u[k]`` (k = 0..n): no perturbed action (recovery data) among the k steps after frame ``i``."""
    hit = np.zeros(n, bool)
    ahead = fr.perturbed[i:i + n]
    hit[:len(ahead)] = ahead
    return np.r_[True, ~np.logical_or.accumulate(hit)]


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
    ks = step * np.arange(1, cfg.n_waypoints + 1)          # frames from i to each waypoint
    idx = np.minimum(i + ks, fr.n - 1)
    fut = fr.ego[idx]
    wp = to_ego(fut[:, :2], pose).astype(np.float32)
    # a waypoint reached through a perturbed action is the noise's, not the expert's: not a target
    valid = ((i + ks <= fr.n - 1) & _unperturbed(fr, i, ks[-1])[ks]).astype(np.float32)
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


def path_target(fr: RouteFrames, i: int, n_points: int, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """TF++'s path checkpoints: the expert's own future positions (from the log) resampled every
    ``spacing`` metres of driven distance from frame ``i``, in the current ego frame, however long
    the expert takes to drive them (so they stay informative while it stands or creeps, where
    time-spaced waypoints bunch at the ego). A point the expert did not reach before the log ends,
    or reached through a perturbed action (recovery data), is not a target (``valid`` 0)."""
    pose = tuple(fr.ego[i])
    xy = fr.ego[i:, :2]
    seg = np.hypot(*np.diff(xy, axis=0).T) if len(xy) > 1 else np.zeros(0)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = spacing * np.arange(1, n_points + 1)
    reached = s <= cum[-1]
    pts = np.stack([np.interp(s, cum, xy[:, 0]), np.interp(s, cum, xy[:, 1])], 1)
    # the first logged frame at or past each point; a perturbed step before it voids the point
    j = np.minimum(np.searchsorted(cum, s), len(cum) - 1)
    valid = (reached & _unperturbed(fr, i, len(cum) - 1)[j]).astype(np.float32)
    return to_ego(pts, pose).astype(np.float32), valid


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


# ============================================================ the label cache (training arrays)
MAX_AGENTS = 24
CACHE_FIELDS = ("bev", "ego", "waypoints", "waypoints_valid", "target_speed", "static", "semantic", "range",
                "agents", "risk_points", "risk_pairs", "risk_labels", "risk_scalar")


def _frame_arrays(item) -> dict:
    """build_frame output -> the compact arrays stored in the cache (one frame)."""
    x = item
    ag = np.zeros((MAX_AGENTS, 8), np.float32)
    return {
        "bev": np.packbits(x["bev"] > 0.5, axis=-1), "ego": x["ego"], "waypoints": x["waypoints"],
        "waypoints_valid": x["waypoints_valid"], "target_speed": np.float32(x["target_speed"]),
        "static": x["static"].astype(np.uint8), "semantic": x["aux"]["semantic"].astype(np.uint8),
        "range": x["aux"]["range"].astype(np.float16), "agents": ag,
        "risk_points": x["risk"]["points"].astype(np.float32), "risk_pairs": x["risk"]["pairs"].astype(np.int16),
        "risk_labels": x["risk"]["labels"].astype(np.int8), "risk_scalar": x["risk"]["scalar"].astype(np.float32),
    }


def _build_route_cache(args):
    root, cfg, s, r = args
    ds = _SHARD_CACHE.get(root)
    if ds is None:
        ds = _SHARD_CACHE[root] = ShardDataset(root, cfg)
    fr = ds.route_frames(s, r)
    rows = []
    for i in range(fr.n):
        x = build_frame(fr, i, cfg)
        a = _frame_arrays(x)
        pose = tuple(fr.ego[i])
        cur = fr.agents[i][:MAX_AGENTS]
        if len(cur):
            c = to_ego(cur[:, 1:3], pose)
            yaw = cur[:, 3] - pose[2]
            cs, sn = np.cos(pose[2]), np.sin(pose[2])
            vx = cur[:, 6] * cs + cur[:, 7] * sn
            vy = -cur[:, 6] * sn + cur[:, 7] * cs
            a["agents"][:len(cur)] = np.stack([np.ones(len(cur)), c[:, 0], c[:, 1], yaw, cur[:, 4], cur[:, 5], vx, vy], 1)
        rows.append(a)
    return rows


_SHARD_CACHE: dict = {}


def cache_id(dataset: str, cfg: FrameConfig) -> str:
    import hashlib
    blob = json.dumps({"dataset": os.path.basename(os.path.normpath(dataset)), "frame": dataclasses.asdict(cfg)},
                      sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:12]


def build_label_cache(dataset: str, cfg: FrameConfig, root: str, workers: int = 0, progress: bool = True) -> str:
    """Build every frame's features and targets once into ``root/<id>/*.npy``; returns the folder.
    Keyed by the dataset id and the frame config, so a changed grid or risk source is a new cache."""
    from drif.evaluate import parallel_map
    out = os.path.join(root, cache_id(dataset, cfg))
    if os.path.exists(os.path.join(out, "index.json")):
        return out
    probe = ShardDataset(dataset, cfg)
    jobs = [(dataset, cfg, s, r) for s in range(len(probe.manifest["shards"])) for r in range(len(probe._routes[s]))]
    per_route = parallel_map(_build_route_cache, jobs, workers, progress, "labels", "route")
    rows = [a for route in per_route for a in route]
    os.makedirs(out, exist_ok=True)
    for k in CACHE_FIELDS:
        arr = np.stack([r[k] for r in rows])
        tmp = os.path.join(out, f"{k}.tmp.npy")
        np.save(tmp, arr)
        os.replace(tmp, os.path.join(out, f"{k}.npy"))
    meta = {"n": len(rows), "dataset": dataset, "bev_channels": int(probe[0]["bev"].shape[0]),
            "grid": dataclasses.asdict(cfg.grid), "routes": [len(r) for r in per_route]}
    tmp = os.path.join(out, "index.json.tmp")
    with open(tmp, "w") as f:
        json.dump(meta, f)
    os.replace(tmp, os.path.join(out, "index.json"))
    return out


@dataclass
class PathConfig:
    """TF++'s path checkpoints (``path_target``; ``model.heads.plan.path``): the plan head also
    predicts ``n_points`` of the expert's future path every ``spacing`` m, and the controller
    steers along them (the speed still from the plan)."""
    n_points: int = 20
    spacing: float = 1.0


PATH_VERSION = 1


def path_cache_id(dataset: str, cfg: PathConfig) -> str:
    import hashlib
    blob = json.dumps({"dataset": os.path.basename(os.path.normpath(dataset)), "path": dataclasses.asdict(cfg),
                       "version": PATH_VERSION}, sort_keys=True)
    return hashlib.sha1(blob.encode()).hexdigest()[:12]


def build_path_cache(dataset: str, cfg: PathConfig, root: str) -> str:
    """Every frame's path checkpoints into ``root/<id>/`` (``path.npy``, ``path_valid.npy``), in
    the label cache's frame order (shards, routes, frames). Poses only: seconds, not minutes.
    Keyed by the dataset id and ``cfg``; returns the folder."""
    out = os.path.join(root, path_cache_id(dataset, cfg))
    if os.path.exists(os.path.join(out, "index.json")):
        return out
    ds = ShardDataset(dataset)
    paths, valid, routes = [], [], []
    for s in range(len(ds.manifest["shards"])):
        for fr in ds._routes[s]:
            for i in range(fr.n):
                p, v = path_target(fr, i, cfg.n_points, cfg.spacing)
                paths.append(p)
                valid.append(v)
            routes.append(fr.n)
    os.makedirs(out, exist_ok=True)
    for name, arr in (("path", np.stack(paths)), ("path_valid", np.stack(valid))):
        tmp = os.path.join(out, f"{name}.tmp.npy")
        np.save(tmp, arr)
        os.replace(tmp, os.path.join(out, f"{name}.npy"))
    tmp = os.path.join(out, "index.json.tmp")
    with open(tmp, "w") as f:
        json.dump({"n": len(paths), "dataset": dataset, "path": dataclasses.asdict(cfg), "routes": routes}, f)
    os.replace(tmp, os.path.join(out, "index.json"))
    return out


def render_aux(agents: np.ndarray, grid: GridConfig) -> tuple[np.ndarray, np.ndarray]:
    """CenterNet heatmap (H, W) and box regression (6, H, W) from ego-frame agent rows."""
    h, w = grid.shape
    heat = np.zeros((h, w), np.float32)
    reg = np.zeros((6, h, w), np.float32)
    live = agents[agents[:, 0] > 0]
    if len(live):
        r, c, ok = grid.index(live[:, 1:3])
        xs = grid.x_max - (np.arange(h) + 0.5) * grid.res
        ys = grid.y_min + (np.arange(w) + 0.5) * grid.res
        for k in np.flatnonzero(ok):
            sig = max(1.0, 0.25 * live[k, 4] / grid.res) * grid.res
            gx = np.exp(-((xs - live[k, 1]) ** 2) / (2 * sig * sig))
            gy = np.exp(-((ys - live[k, 2]) ** 2) / (2 * sig * sig))
            heat = np.maximum(heat, gx[:, None] * gy[None])
            heat[r[k], c[k]] = 1.0
            reg[:, r[k], c[k]] = (live[k, 4], live[k, 5], np.sin(live[k, 3]), np.cos(live[k, 3]), live[k, 6], live[k, 7])
    return heat, reg


class CachedFrames:
    """Training frames from a label cache (memory-mapped). Items are dicts of numpy arrays."""

    def __init__(self, folder: str, indices=None, aux: bool = True, path: str | None = None):
        """``path``: a path cache (``build_path_cache``) of the same dataset; its checkpoints
        join each item as ``path`` and ``path_valid``. ``aux=False`` leaves out the stage-1
        targets (rendered heatmaps and boxes, semantics, ranges): stage 2 without its aux losses
        never reads them. Building them is about two fifths of the loading time per frame, but
        that made no measurable part of stage 2's wall time (README, Speed): training is the
        model's compute."""
        self.aux = aux
        with open(os.path.join(folder, "index.json")) as f:
            self.meta = json.load(f)
        self.a = {k: np.load(os.path.join(folder, f"{k}.npy"), mmap_mode="r") for k in CACHE_FIELDS}
        self.grid = GridConfig(**self.meta["grid"])
        self.idx = np.arange(self.meta["n"]) if indices is None else np.asarray(indices)
        self.c = self.meta["bev_channels"]
        self.path = None
        if path is not None:
            with open(os.path.join(path, "index.json")) as f:
                pm = json.load(f)
            if pm["routes"] != self.meta["routes"]:
                raise ValueError(f"path cache {path} does not match label cache {folder} (frames per route differ); "
                                 "build both from the same dataset")
            self.path = {k: np.load(os.path.join(path, f"{k}.npy"), mmap_mode="r") for k in ("path", "path_valid")}

    def __len__(self):
        return len(self.idx)

    def __getitem__(self, k):
        i = int(self.idx[k])
        w = self.grid.shape[1]
        bev = np.unpackbits(self.a["bev"][i], axis=-1, count=w).astype(np.float32)
        item = {
            "bev": bev, "ego": np.asarray(self.a["ego"][i]), "waypoints": np.asarray(self.a["waypoints"][i]),
            "waypoints_valid": np.asarray(self.a["waypoints_valid"][i]),
            "target_speed": np.float32(self.a["target_speed"][i]),
            "static": np.asarray(self.a["static"][i]).astype(np.int64),
            "risk_points": np.asarray(self.a["risk_points"][i]), "risk_pairs": np.asarray(self.a["risk_pairs"][i]).astype(np.int64),
            "risk_labels": np.asarray(self.a["risk_labels"][i]).astype(np.int64),
            "risk_scalar": np.asarray(self.a["risk_scalar"][i]), "agents": np.asarray(self.a["agents"][i]),
        }
        if self.path is not None:
            item["path"] = np.asarray(self.path["path"][i])
            item["path_valid"] = np.asarray(self.path["path_valid"][i])
        if self.aux:
            heat, reg = render_aux(item["agents"], self.grid)
            item["aux"] = {"heatmap": heat, "boxes": reg, "semantic": np.asarray(self.a["semantic"][i]).astype(np.int64),
                           "range": np.asarray(self.a["range"][i]).astype(np.float32)}
        return item
