"""Shift/rotate augmentation: exact on whole-cell shifts, consistent between rasters and points,
deterministic, off by default, and wired into stage-2 training."""
import numpy as np
import torch

import synthetic
from drif.augment import AugmentConfig, augment_frame, move_binary, move_points, move_raster, source_cells
from drif.pipeline import build_model
from drif.sensor import GridConfig
from drif.train import train_stage
from test_config import _compose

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
    from drif.run import config_hash
    cfg = _compose("+ablation=drif")
    c = OmegaConf.to_container(cfg, resolve=True)
    c["train"].pop("augment")
    for k in ("force", "progress"):
        c.pop(k)
    c["bench"].pop("workers")
    assert config_hash(cfg) == hashlib.sha1(json.dumps(c, sort_keys=True).encode()).hexdigest()[:12]
    assert "augment" not in _train_key(cfg)
    on = _compose("+ablation=drif", "+augment=shift_rotate")
    assert config_hash(on) != config_hash(cfg) and _train_key(on)["augment"]["p"] == 0.5
