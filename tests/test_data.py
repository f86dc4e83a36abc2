"""Training data: sensor leakage, static map, shards (manifest, corruption, determinism), frames."""
import json
import os

import numpy as np
import pytest

import synthetic
from drif.collect import CollectConfig, ShardError, collect, dataset_id, load_shard, read_manifest
from drif.dataset import FrameConfig, ShardDataset
from drif.labels import MapRaster
from drif.sensor import GridConfig, SensorConfig, features, scan
from drif.sim import layouts as L
from drif.sim.geometry import box_corners


def _features(boxes, seed=0):
    grid, cfg = GridConfig(), SensorConfig(frames=1)
    lay = L.build("highway")
    static = MapRaster(lay).sample(grid, (100.0, 3.6, 0.0))
    sweep = scan((100.0, 3.6, 0.0), boxes, cfg, np.random.default_rng(seed))
    return features(grid, cfg, (100.0, 3.6, 0.0), sweep, [], MapRaster.sensor_maps(static), [], boxes,
                    np.random.default_rng(seed + 1))


def test_hidden_objects_do_not_leak_into_the_sensor():
    occluder = box_corners(np.array([[115.0, 3.6]]), np.array([0.0]), np.array([12.0]), np.array([3.0]))
    hidden = lambda y: box_corners(np.array([[135.0, y]]), np.array([0.0]), np.array([5.0]), np.array([2.0]))  # noqa: E731
    a = _features(np.concatenate([occluder, hidden(3.6)]))
    b = _features(np.concatenate([occluder, hidden(3.9)]))          # moved, still in the shadow
    assert np.array_equal(a, b)
    c = _features(np.concatenate([occluder, hidden(12.0)]))         # moved into view
    assert not np.array_equal(a, c)


def test_static_map_has_road_structure_and_no_objects():
    grid = GridConfig()
    lay = L.build("highway", n_lanes=3)
    m = MapRaster(lay).sample(grid, (100.0, 3.6, 0.0))
    counts = np.bincount(m.ravel(), minlength=5)
    assert all(counts[k] > 0 for k in range(5)), counts
    assert m.shape == grid.shape


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    root = str(tmp_path_factory.mktemp("data"))
    cfg = CollectConfig(n_routes=2, stride=5, routes_per_shard=1, workers=1)
    man = collect(cfg, root, progress=False)
    return root, cfg, man


def test_manifest_lists_shards_with_checksums(tiny):
    root, cfg, man = tiny
    d = os.path.join(root, dataset_id(cfg))
    assert man == read_manifest(d)
    assert len(man["shards"]) == 2 and man["n_frames"] == sum(s["n_frames"] for s in man["shards"]) > 20
    assert man["config_hash"] == dataset_id(cfg) and man["frames_per_s"] > 0
    for s in man["shards"]:
        assert load_shard(d, s)["ranges"].shape[1] == cfg.n_rays


def test_corrupt_or_missing_shards_are_named(tiny, tmp_path):
    root, cfg, man = tiny
    src = os.path.join(root, dataset_id(cfg))
    d = tmp_path / "copy"
    d.mkdir()
    for f in os.listdir(src):
        (d / f).write_bytes(open(os.path.join(src, f), "rb").read())
    raw = bytearray((d / "shard_0001.npz").read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    (d / "shard_0001.npz").write_bytes(bytes(raw))
    with pytest.raises(ShardError, match="shard_0001.npz is corrupt"):
        ShardDataset(str(d))
    (d / "shard_0001.npz").unlink()
    with pytest.raises(ShardError, match="shard_0001.npz is missing"):
        ShardDataset(str(d))
    with pytest.raises(ShardError, match="manifest.json not found"):
        ShardDataset(str(tmp_path))


def test_same_seed_same_shards_bit_for_bit(tiny, tmp_path):
    root, cfg, man = tiny
    again = collect(CollectConfig(n_routes=2, stride=5, routes_per_shard=1, workers=2), str(tmp_path), progress=False)
    assert [s["sha256"] for s in again["shards"]] == [s["sha256"] for s in man["shards"]]


def test_frames_have_inputs_and_targets(tiny):
    root, cfg, man = tiny
    ds = ShardDataset(os.path.join(root, dataset_id(cfg)), FrameConfig())
    x = ds[len(ds) // 2]
    assert x["bev"].shape == (10, 160, 96) and x["ego"].shape == (11,)
    assert x["waypoints"].shape == (8, 2) and x["waypoints"][-1, 0] > x["waypoints"][0, 0]
    assert x["static"].shape == (160, 96) and x["aux"]["semantic"].shape == (160, 96)
    assert x["aux"]["range"].shape == (360,) and x["aux"]["heatmap"].max() > 0.9
    r = x["risk"]
    assert r["pairs"].shape == (1000, 2) and r["points"].shape == (300, 2)
    assert np.array_equal(ds[len(ds) // 2]["bev"], x["bev"])          # deterministic


def test_cached_frames_without_aux_are_the_same_frames_minus_the_aux_targets(tiny, tmp_path):
    from drif.dataset import CachedFrames, build_label_cache
    root, cfg, _ = tiny
    lab = build_label_cache(os.path.join(root, dataset_id(cfg)), FrameConfig(grid=GridConfig(res=2.0)),
                            str(tmp_path), workers=1, progress=False)
    full, lean = CachedFrames(lab, [0, 3]), CachedFrames(lab, [0, 3], aux=False)
    for k in range(2):
        a, b = full[k], lean[k]
        assert "aux" in a and "aux" not in b and set(a) - set(b) == {"aux"}
        assert all(np.array_equal(a[f], b[f]) for f in b)


def test_recovery_perturbations_are_flagged_deterministic_and_keep_the_default_id():
    """DART-style collection (+perturb=dart): bursts turn the expert's waypoints, every frame says
    whether a perturbed action follows it, a waypoint reached through one is no target, and the
    unperturbed collection keeps its id and its fields (the committed runs' dataset id)."""
    from drif.collect import PerturbConfig, collect_route
    from drif.dataset import build_frame
    from drif.sim.routes import make_suite
    assert dataset_id(CollectConfig()) == "0e292ec9a8af"                 # the default data, as committed
    pert = CollectConfig(n_routes=1, stride=2, perturb=PerturbConfig(rate=0.5))
    assert dataset_id(pert) != dataset_id(CollectConfig(n_routes=1, stride=2))
    route = next(r for r in make_suite(0, 14, split="train") if r["scenario"] == "SlowTruck")
    clean = collect_route(route, CollectConfig(n_routes=1, stride=2))["arrays"]
    a, b = collect_route(route, pert)["arrays"], collect_route(route, pert)["arrays"]
    assert "perturbed" not in clean and all(np.array_equal(a[k], b[k]) for k in a)
    p = a["perturbed"]
    assert p.dtype == bool and len(p) == len(a["t"]) and 0 < p.sum() < len(p)
    n = min(len(a["t"]), len(clean["t"]))
    assert not np.allclose(a["ego"][:n, 1], clean["ego"][:n, 1])      # the noise moved the ego
    # frames of the perturbed route: waypoint k is valid iff no perturbed action lies before it
    fr = synthetic.route_frames(route, a)
    cfg = FrameConfig(grid=GridConfig(res=2.0), sensor=SensorConfig(frames=1))
    step = int(round(cfg.waypoint_dt / float(fr.t[1] - fr.t[0])))
    first = int(np.argmax(p))
    i = max(0, first - 3 * step)                    # three waypoints before the first burst
    valid = build_frame(fr, i, cfg)["waypoints_valid"]
    expect = [(i + step * k <= fr.n - 1) and not p[i:i + step * k].any() for k in range(1, cfg.n_waypoints + 1)]
    assert valid.tolist() == [float(e) for e in expect] and valid[:3].all() and not valid[3:].any()


def test_path_checkpoints_follow_the_logged_path_every_metre_however_slow_the_expert():
    """TF++'s path checkpoints (+path=tfpp): the logged future positions resampled every metre of
    driven distance, in the ego frame; informative while the expert stands (where time-spaced
    waypoints all sit at the ego); points the log never reaches, or reaches through a perturbed
    action, are no targets."""
    from types import SimpleNamespace
    from drif.dataset import path_target
    # stand for 10 frames at (10, 5) facing +y, then drive 0.5 m per frame along +y
    y = np.r_[np.zeros(10), 0.5 * np.arange(1, 31)]
    ego = np.stack([np.full(40, 10.0), 5.0 + y, np.full(40, np.pi / 2)], 1)
    fr = SimpleNamespace(ego=ego, perturbed=np.zeros(40, bool))
    p, v = path_target(fr, 0, n_points=20, spacing=1.0)
    assert p.shape == (20, 2) and v.dtype == np.float32
    assert v.tolist() == [1.0] * 15 + [0.0] * 5                      # the log drives 15 m
    assert np.allclose(p[:15], np.stack([np.arange(1, 16), np.zeros(15)], 1), atol=1e-9)   # straight ahead
    fr.perturbed[20] = True                                           # the step from frame 20 to 21
    _, v = path_target(fr, 0, n_points=20, spacing=1.0)
    assert v.tolist() == [1.0] * 5 + [0.0] * 15                      # frame 20 is at 5 m
    _, v = path_target(fr, 21, n_points=20, spacing=1.0)             # after the burst, valid again
    assert v[:9].all()


def test_the_path_cache_joins_the_label_cache_frame_for_frame(tiny, tmp_path):
    from drif.dataset import CachedFrames, PathConfig, build_label_cache, build_path_cache, path_cache_id, path_target
    root, cfg, _ = tiny
    ds = os.path.join(root, dataset_id(cfg))
    lab = build_label_cache(ds, FrameConfig(grid=GridConfig(res=2.0)), str(tmp_path), workers=1, progress=False)
    pc = build_path_cache(ds, PathConfig(n_points=5, spacing=2.0), str(tmp_path / "paths"))
    assert os.path.basename(pc) == path_cache_id(ds, PathConfig(n_points=5, spacing=2.0)) != path_cache_id(ds, PathConfig())
    frames, plain = CachedFrames(lab, path=pc), CachedFrames(lab)
    sd = ShardDataset(ds, FrameConfig(grid=GridConfig(res=2.0)))
    s, r, i = sd.index[7]
    want = path_target(sd.route_frames(s, r), i, 5, 2.0)
    assert np.array_equal(frames[7]["path"], want[0]) and np.array_equal(frames[7]["path_valid"], want[1])
    assert "path" not in plain[7] and all(np.array_equal(plain[7][k], frames[7][k]) for k in plain[7] if k != "aux")
    # a path cache of other data is refused by name
    other = tmp_path / "other"
    os.makedirs(other)
    meta = json.load(open(os.path.join(pc, "index.json")))
    meta["routes"] = meta["routes"][::-1] + [1]
    json.dump(meta, open(other / "index.json", "w"))
    with pytest.raises(ValueError, match="does not match label cache"):
        CachedFrames(lab, path=str(other))


def test_waypoints_step_whole_frames_and_the_risk_labels_read_the_same_spacing(tiny):
    """0.4 s and the committed 0.5 s give the same waypoints (two 0.2 s frames; round(2.5) = 2),
    but only at 0.4 s do the risk labels read the futures at the times they were logged (here
    with this fixture's frame period: 2.5 periods against 2)."""
    from drif.dataset import build_frame
    root, cfg, _ = tiny
    sd = ShardDataset(os.path.join(root, dataset_id(cfg)), FrameConfig(grid=GridConfig(res=2.0)))
    fr = sd.route_frames(0, 0)
    stride_t = float(fr.t[1] - fr.t[0])
    a, b = (build_frame(fr, 3, FrameConfig(grid=GridConfig(res=2.0), waypoint_dt=k * stride_t)) for k in (2.5, 2))
    assert np.array_equal(a["waypoints"], b["waypoints"]) and np.array_equal(a["ego_future"], b["ego_future"])
    assert not np.array_equal(a["risk"]["scalar"], b["risk"]["scalar"])
