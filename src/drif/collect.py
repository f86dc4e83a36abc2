"""Data collection: the expert drives the training route set and every frame is logged.

A frame holds the raw sensor sweep (ray ranges), the ego state (pose, speed, acceleration,
yaw rate), the route command and navigation point, the states and boxes of all agents, the
traffic-light states and the static objects; the route spec of each route (layout and its
parameters) gives the lane polylines near the ego. The expert's future trajectory is read from
the log itself. Sensor BEV grids and labels are built from these raw frames by
``drif.dataset`` (feature builders see only the sweep; target builders see everything).

Storage: ``<cache>/datasets/<id>/shard_XXXX.npz`` (a zip with fixed timestamps, so the same
config and seed give the same bytes) and ``manifest.json`` with frame counts, per-shard
SHA-256 and the hash of the config that made them. ``id`` is that hash: the dataset is keyed
by its content, not by a name.
"""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import io
import json
import os
import time
import zipfile
from dataclasses import dataclass

import numpy as np

from drif.sensor import SensorConfig, cast_rays, scene_boxes

DATA_VERSION = 1
MAX_STOP_LINES = 4            # light / sign states per frame, padded with -1
FIELDS = ("t", "ego", "speed", "accel", "yaw_rate", "command", "nav", "ranges", "lights", "n_agents")


@dataclass
class PerturbConfig:
    """DART-style recovery data (beyond the paper, off by default; ``+perturb=dart``).

    An expert never leaves the lane centre, so its log holds no frame from which a learner must
    recover. While collecting, bursts of steering noise push the ego off its plan: a burst starts
    with probability ``rate`` per second of driving, lasts 0.3 to ``max_s`` seconds and turns the
    expert's waypoints by a random angle of ``min_deg`` to ``max_deg`` degrees (either side), so
    the shared controller steers off. The expert then plans back from where it is, with the real
    sensor view of the off-centre pose. The waypoint targets are the log's own future, so a
    waypoint whose time span holds a perturbed tick is marked invalid and not trained on
    (``drif.dataset.build_frame``); the frames inside and after a burst stay as inputs."""
    rate: float = 0.1
    min_deg: float = 5.0
    max_deg: float = 20.0
    max_s: float = 1.5


@dataclass
class CollectConfig:
    seed: int = 0                 # training suite seed (split "train")
    n_routes: int = 220
    stride: int = 2               # log every stride-th tick (10 Hz / stride)
    routes_per_shard: int = 8
    n_rays: int = 360
    max_range: float = 70.0
    scenarios: tuple | None = None   # restrict to these scenario types (None: all)
    workers: int = 0
    perturb: PerturbConfig | None = None   # recovery data (None: the expert's own driving)


def dataset_id(cfg: CollectConfig) -> str:
    c = dataclasses.asdict(cfg)
    c.pop("workers")
    for key in ("scenarios", "perturb"):           # unset: the id of the datasets made before the key
        if c[key] is None:
            c.pop(key)
    c["version"] = DATA_VERSION
    return hashlib.sha1(json.dumps(c, sort_keys=True).encode()).hexdigest()[:12]


class Recorder:
    """Collects raw frames of one route (called by ``run_route`` before every step)."""

    def __init__(self, cfg: CollectConfig):
        self.cfg = cfg
        self.rows = {k: [] for k in FIELDS}
        self.agents = []
        self.tick = 0
        self.perturbed_ticks = []      # per tick: was the action applied after it perturbed

    def __call__(self, env, obs, out):
        k, self.tick = self.tick, self.tick + 1
        self.perturbed_ticks.append(bool(out.get("perturbed", False)))
        if k % self.cfg.stride:
            return
        e = env.vehicle
        pose = (float(e.position[0]), float(e.position[1]), float(e.heading))
        boxes = scene_boxes(env)
        r = self.rows
        r["t"].append(env.t)
        r["ego"].append(pose)
        r["speed"].append(obs["ego_state"][0])
        r["accel"].append(obs["ego_state"][1])
        r["yaw_rate"].append(obs["ego_state"][2])
        r["command"].append(obs["command"])
        r["nav"].append(obs["nav_point"])
        r["ranges"].append(cast_rays(e.position, boxes, self.cfg.n_rays, self.cfg.max_range, e.heading))
        states = [{"green": 0, "amber": 1, "red": 2}[env.layout.cycle.state(sl.group, env.t)]
                  if sl.kind == "light" else 3 for sl in env.layout.stop_lines]
        r["lights"].append((states + [-1] * MAX_STOP_LINES)[:MAX_STOP_LINES])
        ag = [(a.uid, a.position[0], a.position[1], a.heading, a.LENGTH, a.WIDTH,
               a.speed * np.cos(a.heading), a.speed * np.sin(a.heading)) for a in env.traffic.actors]
        r["n_agents"].append(len(ag))
        self.agents.extend(ag)

    def arrays(self, env) -> dict:
        r = self.rows
        objs = np.array([(o.position[0], o.position[1], o.heading, o.LENGTH, o.WIDTH) for o in env.road.objects],
                        np.float64).reshape(-1, 5)
        extra = {}
        if self.cfg.perturb is not None:   # per frame: a perturbed action between it and the next frame
            st, n = self.cfg.stride, len(r["t"])
            flags = np.zeros(n * st, bool)            # the last frame's stride may be cut short
            flags[:len(self.perturbed_ticks)] = self.perturbed_ticks
            extra["perturbed"] = flags.reshape(n, st).any(1)
        return extra | {
            "t": np.array(r["t"], np.float32), "ego": np.array(r["ego"], np.float64).reshape(-1, 3),
            "speed": np.array(r["speed"], np.float32), "accel": np.array(r["accel"], np.float32),
            "yaw_rate": np.array(r["yaw_rate"], np.float32), "command": np.array(r["command"], np.int8),
            "nav": np.array(r["nav"], np.float32).reshape(-1, 2),
            "ranges": np.array(r["ranges"], np.float16).reshape(-1, self.cfg.n_rays),
            "lights": np.array(r["lights"], np.int8).reshape(len(r["t"]), MAX_STOP_LINES),
            "n_agents": np.array(r["n_agents"], np.int32),
            "agents": np.array(self.agents, np.float64).reshape(-1, 8), "objects": objs,
        }


class Perturbed:
    """The expert with DART-style steering bursts (see :class:`PerturbConfig`); ``act`` returns
    the turned waypoints and ``perturbed=True`` while a burst lasts. Deterministic in the route."""

    def __init__(self, agent, cfg: PerturbConfig, seed: int = 0):
        from drif.sim.env import DT                  # the simulator tick: one act per tick
        self.agent, self.cfg, self.seed, self.dt = agent, cfg, seed, DT
        self.name, self.privileged = agent.name, agent.privileged

    def reset(self, route) -> None:
        self.agent.reset(route)
        self.rng = np.random.default_rng([self.seed, int(route["id"]), 17])
        self.left, self.angle = 0, 0.0

    def act(self, obs, privileged=None):
        out = dict(self.agent.act(obs, privileged))
        c = self.cfg
        if self.left == 0 and self.rng.random() < c.rate * self.dt:
            self.left = int(round(self.rng.uniform(0.3, c.max_s) / self.dt))
            self.angle = float(np.deg2rad(self.rng.uniform(c.min_deg, c.max_deg)) * self.rng.choice([-1.0, 1.0]))
        out["perturbed"] = self.left > 0
        if self.left > 0:
            self.left -= 1
            ca, sa = np.cos(self.angle), np.sin(self.angle)
            wp = np.asarray(out["waypoints"], float)
            out["waypoints"] = wp @ np.array([[ca, sa], [-sa, ca]])
        return out


def collect_route(route: dict, cfg: CollectConfig) -> dict:
    from drif.agents.expert import Expert
    from drif.evaluate import run_route
    rec = Recorder(cfg)
    make = Expert if cfg.perturb is None else functools.partial(Perturbed, Expert(), cfg.perturb, cfg.seed)
    holder = {}

    def on_tick(env, obs, out):
        holder["env"] = env
        rec(env, obs, out)
    log = run_route(route, make, on_tick=on_tick)
    if log.get("error") or "env" not in holder:
        raise RuntimeError(f"collection of route {route['id']} failed: {log.get('error')}")
    return {"route": route, "arrays": rec.arrays(holder["env"]), "status": log}


def _zip_bytes(arrays: dict) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name in sorted(arrays):
            b = io.BytesIO()
            np.lib.format.write_array(b, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, b.getvalue())
    return buf.getvalue()


def write_shard(path: str, items: list[dict]) -> tuple[int, str]:
    """Concatenate routes into one shard; returns (frames, sha256)."""
    arrays = {"routes_json": np.frombuffer(json.dumps([it["route"] for it in items]).encode(), np.uint8)}
    keys = items[0]["arrays"].keys()
    for k in keys:
        arrays[k] = np.concatenate([it["arrays"][k] for it in items])
    for k, counter in (("frames_per_route", "t"), ("agents_per_route", "agents"), ("objects_per_route", "objects")):
        arrays[k] = np.array([len(it["arrays"][counter]) for it in items], np.int64)
    data = _zip_bytes(arrays)
    tmp = f"{path}.tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)
    return int(len(arrays["t"])), hashlib.sha256(data).hexdigest()


def collect(cfg: CollectConfig, root: str, progress: bool = True) -> dict:
    """Collect the training set into ``root/<dataset id>/``; returns the manifest.

    An existing complete dataset (manifest present) is reused."""
    from drif.evaluate import parallel_map
    from drif.sim.routes import make_suite
    out = os.path.join(root, dataset_id(cfg))
    man_path = os.path.join(out, "manifest.json")
    if os.path.exists(man_path):
        with open(man_path) as f:
            return json.load(f)
    os.makedirs(out, exist_ok=True)
    routes = make_suite(cfg.seed, cfg.n_routes, split="train",
                        scenarios=list(cfg.scenarios) if cfg.scenarios else None)
    t0 = time.time()
    items = parallel_map(functools.partial(collect_route, cfg=cfg), routes, cfg.workers, progress,
                         "collect", "route")
    shards = []
    for k in range(0, len(items), cfg.routes_per_shard):
        name = f"shard_{k // cfg.routes_per_shard:04d}.npz"
        n, sha = write_shard(os.path.join(out, name), items[k:k + cfg.routes_per_shard])
        shards.append({"file": name, "n_frames": n, "n_routes": len(items[k:k + cfg.routes_per_shard]), "sha256": sha})
    wall = time.time() - t0
    total = sum(s["n_frames"] for s in shards)
    manifest = {"id": dataset_id(cfg), "version": DATA_VERSION, "config": dataclasses.asdict(cfg),
                "config_hash": dataset_id(cfg), "n_frames": total, "shards": shards,
                "wall_time_s": round(wall, 1), "frames_per_s": round(total / max(wall, 1e-9), 1)}
    tmp = f"{man_path}.tmp"
    with open(tmp, "w") as f:
        json.dump(manifest, f, indent=1)
    os.replace(tmp, man_path)
    if progress:
        print(f"[drif] collected {total} frames from {len(routes)} routes in {wall:.0f} s "
              f"({total / max(wall, 1e-9):.0f} frames/s) -> {out}")
    return manifest


class ShardError(RuntimeError):
    pass


def load_shard(root: str, entry: dict, verify: bool = True) -> dict:
    """Read one shard, checking it against its manifest entry; a mismatch names the file."""
    path = os.path.join(root, entry["file"])
    if not os.path.exists(path):
        raise ShardError(f"shard {path} is missing; delete {root} and collect again")
    with open(path, "rb") as f:
        data = f.read()
    if verify and hashlib.sha256(data).hexdigest() != entry["sha256"]:
        raise ShardError(f"shard {path} is corrupt (checksum differs from manifest.json); "
                         f"delete {root} and collect again")
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except Exception as e:  # noqa: BLE001
        raise ShardError(f"shard {path} cannot be read ({e}); delete {root} and collect again") from None
    if len(arrays["t"]) != entry["n_frames"]:
        raise ShardError(f"shard {path} holds {len(arrays['t'])} frames, manifest.json says {entry['n_frames']}")
    arrays["routes"] = json.loads(arrays.pop("routes_json").tobytes().decode())
    return arrays


def read_manifest(root: str) -> dict:
    path = os.path.join(root, "manifest.json")
    if not os.path.exists(path):
        raise ShardError(f"{path} not found: {root} is not a complete dataset (collect it first)")
    with open(path) as f:
        return json.load(f)


def main(argv=None):
    import argparse
    ap = argparse.ArgumentParser(prog="python -m drif.collect",
                                 description="Collect expert data on the training route set.")
    ap.add_argument("--routes", type=int, default=CollectConfig.n_routes)
    ap.add_argument("--seed", type=int, default=CollectConfig.seed)
    ap.add_argument("--stride", type=int, default=CollectConfig.stride)
    ap.add_argument("--workers", type=int, default=0)
    ap.add_argument("--out", default="cache/datasets")
    a = ap.parse_args(argv)
    man = collect(CollectConfig(seed=a.seed, n_routes=a.routes, stride=a.stride, workers=a.workers), a.out)
    print(json.dumps({k: man[k] for k in ("id", "n_frames", "wall_time_s", "frames_per_s")}))


if __name__ == "__main__":
    main()
