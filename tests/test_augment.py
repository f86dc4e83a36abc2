"""Shift/rotate augmentation: exact on whole-cell shifts, consistent between rasters and points,
deterministic, off by default, and wired into stage-2 training."""
import numpy as np
import torch

import synthetic
from drif.augment import AugmentConfig, augment_frame, move_binary, move_points, move_raster, source_cells
from drif.pipeline import build_model
from drif.sensor import GridConfig
from drif.train import train_stage
from test_config import BEFORE_PATH, _compose

GRID = GridConfig(res=1.0)


def _item(seed=0):
    it = synthetic.items(1, 10, GRID, seed)[0]
    ag = np.zeros((24, 8), np.float32)
    ag[0] = (1, 20.0, 3.0, 0.2, 4.5, 2.0, 5.0, 0.5)
    it["agents"] = ag
    return it


def test_a_whole_cell_shift_moves_every_raster_by_one_column():
    x = np.random.default_rng(0).random((3, *GRID.shape))
    y = move_raster(x, source_cells(GRID, GRID.res, 0.0))      # the ego pretends to stand 1 m to the right
    assert np.array_equal(y[..., :-1], x[..., 1:]) and not y[..., -1].any()
    assert np.allclose(move_points(np.array([[10.0, 2.0]]), 1.0, 0.0), [[10.0, 1.0]])


def test_rasters_and_points_move_together():
    rng = np.random.default_rng(1)
    for _ in range(20):
        dy, dyaw = rng.uniform(-1, 1), np.deg2rad(rng.uniform(-10, 10))
        p = np.array([[rng.uniform(-5, 40), rng.uniform(-15, 15)]])
        x = np.zeros(GRID.shape, np.float32)
        r, c, ok = GRID.index(p)
        x[r[0], c[0]] = 1.0
        y = move_binary(x[None], source_cells(GRID, dy, dyaw), GRID, dy, dyaw)[0]
        r2, c2, ok2 = GRID.index(move_points(p, dy, dyaw))
        assert ok2[0]
        hit = np.argwhere(y > 0)
        assert len(hit) and np.abs(hit - [r2[0], c2[0]]).max() <= 1       # nearest-cell resampling


def test_augment_is_deterministic_off_when_p_is_zero_and_moves_every_target():
    it = _item()
    cfg = AugmentConfig(p=1.0)
    a = augment_frame(it, GRID, np.random.default_rng(5), cfg, with_aux=True)
    b = augment_frame(it, GRID, np.random.default_rng(5), cfg, with_aux=True)
    for k in ("bev", "static", "waypoints", "ego", "risk_points", "agents"):
        assert np.array_equal(a[k], b[k]), k
        assert not np.array_equal(a[k], it[k]), k
    assert np.array_equal(a["ego"][:-2], it["ego"][:-2])               # speed, accel, yaw rate, command kept
    assert np.array_equal(a["target_speed"], it["target_speed"]) and a["waypoints_valid"] is it["waypoints_valid"]
    peak = np.unravel_index(np.argmax(a["aux"]["heatmap"]), GRID.shape)
    r, c, _ = GRID.index(a["agents"][:1, 1:3])
    assert (peak[0], peak[1]) == (r[0], c[0])                           # the aux heatmap follows the agent
    assert augment_frame(it, GRID, np.random.default_rng(5), AugmentConfig(p=0.0)) is it


def test_stage2_training_with_augmentation_is_deterministic_and_differs(tmp_path):
    torch.set_num_threads(1)
    cfg = _compose("+ablation=drif", "scale=smoke", "+augment=shift_rotate")
    assert cfg.train.augment.p == 0.5 and _compose("+ablation=drif").train.augment is None
    data = [_item(k) for k in range(24)]
    aug = dict(cfg.train.augment)
    finals = []
    for name, a in (("a", aug), ("b", aug), ("c", None)):
        torch.manual_seed(0)
        model, mc = build_model(cfg, 10)
        train_stage(2, model, data, data[:4], GRID, mc["heads"], dict(epochs=1, lr=1e-3, batch_size=8),
                    {"plan": 1, "map": 1, "risk": 1}, str(tmp_path / name), {"x": name}, "scratch", False, 0, "cpu",
                    False, augment=a)
        finals.append(torch.load(tmp_path / name / "final.pt", weights_only=False)["model"])
    assert all(torch.equal(finals[0][k], finals[1][k]) for k in finals[0])
    assert not all(torch.equal(finals[0][k], finals[2][k]) for k in finals[0])


def test_an_absent_augment_block_keeps_the_hashes_of_earlier_runs():
    import hashlib
    import json

    from omegaconf import OmegaConf

    from drif.pipeline import _train_key
    from drif.run import RUN_CONTROL, config_hash
    cfg = _compose("+ablation=drif", "blind=none", "scale.dense_stride=1", *BEFORE_PATH)
    c = OmegaConf.to_container(cfg, resolve=True)
    c["train"].pop("augment")
    c["data"].pop("perturb")
    c["agent"].pop("checkpoint")
    c["agent"].pop("creep")
    c["agent"].pop("smooth")
    c["model"].pop("blind")
    c["model"].pop("dense_stride")
    c["scale"].pop("dense_stride")
    for head in ("aux", "static", "risk"):
        c["model"]["heads"][head].pop("hidden")
    c["model"]["heads"]["plan"].pop("decoder")
    c["model"]["heads"]["plan"].pop("path")
    c["data"].pop("waypoint_dt")
    for stage in ("stage1", "stage2"):
        c["train"][stage].pop("schedule")
        c["train"][stage].pop("ema")
    for k in ("force", "progress"):
        c.pop(k)
    c["bench"].pop("workers")
    c["bench"].pop("contacts")
    c.pop("paths")
    assert config_hash(cfg) == hashlib.sha1(json.dumps(c, sort_keys=True).encode()).hexdigest()[:12]
    assert "augment" not in _train_key(cfg)
    # the archived paper-recipe drif seed-1 run (results/paper_recipe/runs/drif/seed_1/run.json) was
    # made before the block existed (and before the dense heads' stride)
    assert config_hash(_compose("+ablation=drif", "seed=1", "blind=none", "scale.dense_stride=1", *BEFORE_PATH),
                       drop=RUN_CONTROL[:-1]) == "baf9b21f8a8f"
    on = _compose("+ablation=drif", "blind=none", "+augment=shift_rotate", "scale.dense_stride=1", *BEFORE_PATH)
    assert config_hash(on) != config_hash(cfg) and _train_key(on)["augment"]["p"] == 0.5


def _dilate(m):
    out = np.zeros_like(m)
    pad = np.pad(m, 1)
    for r in range(3):
        for c in range(3):
            out |= pad[r:r + m.shape[0], c:c + m.shape[1]]
    return out


def _pretend(pose, dy, dyaw):
    from drif.sensor import to_world
    p = to_world(np.array([0.0, dy]), pose)
    return (float(p[0]), float(p[1]), pose[2] + dyaw)


class _Draw:
    """An rng stand-in that makes augment_frame draw exactly (dy, yaw in degrees)."""

    def __init__(self, dy, yaw_deg):
        self.v = [dy, yaw_deg]

    def random(self):
        return 0.0

    def uniform(self, a, b):
        return self.v.pop(0)


def test_the_augmented_frame_is_what_the_pretended_pose_would_see():
    """Against the world: points via to_ego, rasters via rasterize, agent rows, and the ray
    ranges via cast_rays, each computed at the shifted and turned pose."""
    from drif.sensor import cast_rays, rasterize, to_ego, to_world
    from drif.sim.geometry import box_corners
    rng = np.random.default_rng(3)
    for _ in range(10):
        pose = (rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-np.pi, np.pi))
        dy, yaw = rng.uniform(-1, 1), rng.uniform(-10, 10)
        pose2 = _pretend(pose, dy, np.deg2rad(yaw))
        world = to_world(np.stack([rng.uniform(-10, 55, 400), rng.uniform(-18, 18, 400)], 1), pose)
        p1, p2 = to_ego(world, pose), to_ego(world, pose2)
        it = _item()
        it["risk_points"] = p1[:300].astype(np.float32)
        it["waypoints"] = p1[300:308].astype(np.float32)
        it["bev"] = np.repeat(rasterize(GRID, p1)[None], 10, 0)
        dense = (GRID.cell_centers()[..., 1] > 0).astype(np.int64)          # right half of the grid: class 1
        it["static"] = dense
        it["bev"][1] = dense                                                # a dense sensor channel too
        b = box_corners(world[:3], pose[2] + np.array([0.1, 1.0, -0.5]), np.full(3, 4.5), np.full(3, 2.0))
        it["aux"]["range"] = cast_rays(pose[:2], b, 360, 70.0, pose[2]).astype(np.float32)
        a = augment_frame(it, GRID, _Draw(dy, yaw), AugmentConfig(p=1.0), with_aux=True)
        assert np.abs(a["risk_points"] - p2[:300]).max() < 1e-4 and np.abs(a["waypoints"] - p2[300:308]).max() < 1e-4
        truth = rasterize(GRID, p2) > 0
        got = a["bev"][0] > 0
        assert truth.sum() > 100
        assert _dilate(got)[truth].all()                             # every true hit is there, up to one cell
        assert _dilate(truth)[got].all()                             # and nothing far from a true hit
        cc = to_world(GRID.cell_centers().reshape(-1, 2), pose2)       # the dense map at the pretended pose
        y_src = to_ego(cc, pose)[:, 1].reshape(GRID.shape)
        want = y_src > 0
        inside = a["static"] != 255
        clear = inside & (np.abs(y_src) > 1.5)                        # away from the class boundary
        assert inside.mean() > 0.85 and (a["static"][clear] == want[clear]).all()
        assert (a["bev"][1][clear] == want[clear]).all()               # no holes in a dense channel
        shift = int(round(np.deg2rad(yaw) / (2 * np.pi) * 360))
        ranges2 = cast_rays(pose[:2], b, 360, 70.0, pose[2] + 2 * np.pi * shift / 360)
        assert np.allclose(a["aux"]["range"], ranges2, atol=1e-4)    # rays rotate with the ego (not re-cast for dy)
    # agent rows: position, yaw and velocity as seen from the pretended pose
    pose, dy, yaw = (3.0, -7.0, 0.7), 0.8, 7.0
    pose2 = _pretend(pose, dy, np.deg2rad(yaw))
    w = np.array([[23.0, -2.0, 1.1, 4.5, 2.0, 6.0, -1.0], [8.0, -10.0, -0.4, 4.0, 1.8, 2.0, 3.0]])

    def rows(ps):
        c, s = np.cos(ps[2]), np.sin(ps[2])
        v = np.stack([w[:, 5] * c + w[:, 6] * s, -w[:, 5] * s + w[:, 6] * c], 1)
        return np.concatenate([np.ones((2, 1)), to_ego(w[:, :2], ps), (w[:, 2] - ps[2])[:, None], w[:, 3:5], v], 1)
    it = _item()
    it["agents"][:] = 0
    it["agents"][:2] = rows(pose)
    a = augment_frame(it, GRID, _Draw(dy, yaw), AugmentConfig(p=1.0), with_aux=True)
    assert np.abs(a["agents"][:2] - rows(pose2)).max() < 1e-4


def test_cells_and_candidates_that_leave_the_grid_carry_no_label():
    it = _item()
    it["risk_points"][:] = [10.0, 0.0]
    it["risk_points"][0] = [60.0, 23.0]                     # front right corner: a left turn moves it out
    it["risk_pairs"][:] = [0, 1]
    it["risk_pairs"][0] = [1, 1]
    it["risk_labels"][:] = 1
    a = augment_frame(it, GRID, _Draw(0.0, -10.0), AugmentConfig(p=1.0))
    assert (a["static"] == 255).any() and (a["static"][64] != 255).all()        # row 64: beside the ego
    assert (a["risk_labels"][1:] == 0).all() and a["risk_labels"][0] == 1
    assert np.isnan(a["risk_scalar"][0]) and np.isfinite(a["risk_scalar"][1:]).all()


def test_the_losses_skip_unlabelled_cells_and_are_unchanged_without_them():
    import torch.nn.functional as F

    from drif.losses import dice_loss, map_loss, risk_loss
    g = torch.Generator().manual_seed(0)
    logits = torch.randn(2, 5, 8, 6, generator=g)
    target = torch.randint(0, 5, (2, 8, 6), generator=g)
    t = logits.softmax(1)
    oh = F.one_hot(target, 5).permute(0, 3, 1, 2).float()
    old = F.cross_entropy(logits, target) + (1 - (2 * (t * oh).sum((0, 2, 3)) + 1) / (t.sum((0, 2, 3)) + oh.sum((0, 2, 3)) + 1)).mean()
    assert torch.equal(map_loss(logits, target), old)                   # bit for bit when nothing is ignored
    masked = target.clone()
    masked[:, :2] = 255
    assert torch.allclose(map_loss(logits, masked), map_loss(logits[:, :, 2:], target[:, 2:]))
    assert torch.allclose(dice_loss(logits, masked), dice_loss(logits[:, :, 2:], target[:, 2:]))
    batch = {"risk_points": torch.tensor([[[10.0, 0.0], [20.0, 1.0]]]), "risk_scalar": torch.tensor([[0.5, float("nan")]])}
    rmap = torch.zeros(1, *GRID.shape)
    one = risk_loss(rmap, batch, GRID, "absolute")
    assert torch.isfinite(one) and abs(float(one) - 0.5) < 1e-6
