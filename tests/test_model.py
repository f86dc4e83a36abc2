"""Model, losses and two-stage training: hand-computed losses, overfit, resume, cache ids, variants."""
import glob
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

import synthetic
from drif.losses import compute_losses, dice_loss, map_loss, ranking_hinge
from drif.pipeline import build_model, stage1_key
from drif.sensor import GridConfig
from drif.train import MovingAverage, config_digest, stage_outputs, to_torch, train_stage, warm_up_cpu_math
from drif.run import ConfigError, validate
from test_config import ABLATIONS, PATH_RECIPE, _compose

LEARNED = [a for a in ABLATIONS if a not in ("expert", "sanity_stop", "sanity_cruise")]
GRID = GridConfig(res=2.0)


def test_ranking_hinge_by_hand():
    r_i = torch.tensor([1.0, 0.0, 2.0, 0.3])
    r_j = torch.tensor([0.0, 1.0, 2.0, 0.0])
    y = torch.tensor([1, 1, 0, -1])
    # pair 1: max(0, 1 - 1) = 0; pair 2: max(0, 1 + 1) = 2; tie ignored; pair 4: max(0, 1 + 0.3) = 1.3
    assert torch.isclose(ranking_hinge(r_i, r_j, y, 1.0), torch.tensor((0 + 2 + 1.3) / 3))
    assert ranking_hinge(r_i, r_j, torch.zeros(4, dtype=torch.long)) == 0


def test_ce_plus_dice_by_hand():
    logits = torch.tensor([[[[2.0, 0.0]], [[0.0, 0.0]]]])        # B=1, K=2, H=1, W=2
    target = torch.tensor([[[0, 1]]])
    p = logits.softmax(1)
    ce = -(torch.log(p[0, 0, 0, 0]) + torch.log(p[0, 1, 0, 1])) / 2
    d0 = 1 - (2 * p[0, 0, 0, 0] + 1) / (p[0, 0].sum() + 1 + 1)
    d1 = 1 - (2 * p[0, 1, 0, 1] + 1) / (p[0, 1].sum() + 1 + 1)
    assert torch.isclose(dice_loss(logits, target), (d0 + d1) / 2)
    assert torch.isclose(map_loss(logits, target), ce + (d0 + d1) / 2)


def _cfg(name="drif", *extra):
    return _compose(f"+ablation={name}", "scale=smoke", *extra)


def test_a_few_steps_overfit():
    torch.manual_seed(0)
    cfg = _cfg()
    model, mc = build_model(cfg, in_ch=10)
    batch = to_torch(synthetic.items(8, 10, GRID), "cpu")
    opt = torch.optim.Adam(model.parameters(), 1e-3)
    first = None
    for step in range(40):
        out = model(batch["bev"], batch["ego"], outputs={"plan", "static", "risk"})
        losses = compute_losses(out, batch, mc["heads"], GRID, 2, False)
        loss = sum(losses.values())
        first = first if first is not None else {k: float(v.detach()) for k, v in losses.items()}
        opt.zero_grad()
        loss.backward()
        opt.step()
    losses = {k: float(v.detach()) for k, v in losses.items()}
    assert losses["plan"] < 0.5 * first["plan"]
    assert losses["risk"] < first["risk"] and losses["map"] < first["map"]


@pytest.mark.parametrize("name", LEARNED)
def test_every_variant_instantiates_and_trains_one_step(name):
    cfg = _cfg(name)
    in_ch = int(cfg.data.frames) + 6
    batch = to_torch(synthetic.items(2, in_ch, GRID), "cpu")
    for stage in (1, 2):
        model, mc = build_model(cfg, in_ch, stage=stage)
        if stage == 1:
            assert model.heads == {"aux"}
        else:
            assert ("static" in model.heads) == (cfg.model.heads.static is not None)
            assert ("risk" in model.heads) == (cfg.model.heads.risk is not None)
        out = model(batch["bev"], batch["ego"], outputs=stage_outputs(model.heads, stage, bool(cfg.train.stage2_aux)))
        losses = compute_losses(out, batch, mc["heads"], GRID, stage, bool(cfg.train.stage2_aux))
        loss = sum(losses.values())
        assert torch.isfinite(loss)
        loss.backward()
        if stage == 2:
            assert ("aux" in losses) == bool(cfg.train.stage2_aux)
            assert ("risk" in losses) == (cfg.model.heads.risk is not None)


def test_stage1_cache_id_follows_the_stage1_config_only():
    base = config_digest(stage1_key(_cfg("drif"), "d"))
    for other in ("r3", "r1_r2", "absolute", "stage2_aux", "wo_static", "wo_risk"):
        assert config_digest(stage1_key(_cfg(other), "d")) == base, other
    assert config_digest(stage1_key(_cfg("drif_single"), "d")) != base
    assert config_digest(stage1_key(_cfg("drif", "model.encoder.kind=resnet"), "d")) != base
    assert config_digest(stage1_key(_cfg("drif", "seed=1"), "d")) != base
    assert config_digest(stage1_key(_cfg("drif"), "other-dataset")) != base


SCRIPT = r'''
import os, sys, torch
sys.path[:0] = [{src!r}, {tests!r}]
import synthetic
from drif.pipeline import build_model
from drif.sensor import GridConfig
from drif.train import train_stage
from test_config import _compose
torch.set_num_threads(1)
cfg = _compose("+ablation=drif", "scale=smoke")
model, mc = build_model(cfg, 10)
data = synthetic.items(160, 10, GridConfig(res=2.0))
out = {out!r}
init = "resume" if os.path.exists(os.path.join(out, "last.pt")) else "scratch"
train_stage(2, model, data, data[:4], GridConfig(res=2.0), mc["heads"], dict(epochs=4, lr=1e-3, batch_size=4),
            {{"plan": 1, "map": 1, "risk": 1}}, out, {{"lr": {lr}}}, init, False, 0, "cpu", False)
'''


def _script(tmp, out, lr=1e-3):
    src = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src")
    p = tmp / f"train_{os.path.basename(out)}.py"
    p.write_text(SCRIPT.format(src=src, tests=os.path.dirname(os.path.abspath(__file__)), out=str(out), lr=lr))
    return [sys.executable, str(p)]


def test_kill_minus_9_then_the_same_command_ends_with_the_same_weights(tmp_path):
    ref = tmp_path / "ref"
    assert subprocess.run(_script(tmp_path, ref), timeout=300).returncode == 0
    run = tmp_path / "run"
    cmd = _script(tmp_path, run)
    p = subprocess.Popen(cmd)
    t0 = time.time()
    while not (run / "last.pt").exists() and time.time() - t0 < 200:
        time.sleep(0.05)
    time.sleep(0.1)                                   # now early in epoch 2 of 4
    p.send_signal(signal.SIGKILL)
    p.wait()
    assert subprocess.run(cmd, timeout=300).returncode == 0
    a = torch.load(ref / "final.pt", weights_only=False)["model"]
    b = torch.load(run / "final.pt", weights_only=False)["model"]
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert (run / "config.json").exists() and (run / "metrics.csv").exists() and glob.glob(str(run / "tb" / "*"))


def test_resuming_with_a_changed_config_is_refused(tmp_path):
    out = tmp_path / "r"
    assert subprocess.run(_script(tmp_path, out), timeout=300).returncode == 0
    bad = subprocess.run(_script(tmp_path, out, lr=5e-4), capture_output=True, text=True, timeout=300)
    assert bad.returncode != 0 and "refusing to resume" in bad.stderr


def _lr_run(out, schedule, epochs=2, ema=None):
    torch.manual_seed(0)
    model, mc = build_model(_cfg(), 10)
    data = synthetic.items(12, 10, GRID)                                 # 3 batches of 4 an epoch
    train_stage(2, model, data, data[:4], GRID, mc["heads"],
                dict(epochs=epochs, lr=1e-3, batch_size=4, schedule=schedule, ema=ema), {"plan": 1, "map": 1, "risk": 1},
                str(out), {"schedule": schedule, "ema": ema}, "scratch" if not (out / "last.pt").exists() else "resume",
                False, 0, "cpu", False)
    return torch.load(out / "last.pt", weights_only=False)


def test_the_step_schedule_decays_the_rate_to_zero_a_batch_at_a_time_and_resumes_to_the_same_weights(tmp_path):
    per_epoch, per_step = _lr_run(tmp_path / "e", "epoch"), _lr_run(tmp_path / "s", "step")
    assert per_epoch["sched"]["last_epoch"] == 2 and per_step["sched"]["last_epoch"] == 6
    epoch_1 = torch.load(tmp_path / "e" / "epoch_001.pt", weights_only=False)
    assert epoch_1["opt"]["param_groups"][0]["lr"] == pytest.approx(5e-4)   # epoch 2 of 2 trains at half the peak
    assert per_step["opt"]["param_groups"][0]["lr"] == pytest.approx(0.0, abs=1e-12)
    assert torch.load(tmp_path / "s" / "epoch_001.pt", weights_only=False)["opt"]["param_groups"][0]["lr"] == pytest.approx(5e-4)
    run = tmp_path / "s"                                                  # stopped after epoch 1, then the same command
    os.replace(run / "epoch_001.pt", run / "last.pt")
    os.remove(run / "final.pt")
    resumed = _lr_run(run, "step")
    assert all(torch.equal(per_step["model"][k], resumed["model"][k]) for k in per_step["model"])
    assert not all(torch.equal(per_step["model"][k], per_epoch["model"][k]) for k in per_step["model"])
    with pytest.raises(ValueError, match="schedule='linear': use one of epoch, step"):
        _lr_run(tmp_path / "x", "linear")


def test_a_moving_average_is_warmed_up_is_what_the_stage_ends_with_and_resumes_with_it(tmp_path):
    torch.manual_seed(0)
    start = build_model(_cfg(), 10)[0].state_dict()                     # _lr_run's initial weights
    one = dict(epochs=1, lr=1e-3, batch_size=12, schedule="epoch")       # one update: average = d start + (1 - d) trained
    for decay, d in ((0.1, 0.1), (0.9, 2 / 11)):                         # the first update keeps at most 2/11
        torch.manual_seed(0)
        model, mc = build_model(_cfg(), 10)
        data = synthetic.items(12, 10, GRID)
        train_stage(2, model, data, data[:4], GRID, mc["heads"], dict(one, ema=decay), {"plan": 1, "map": 1, "risk": 1},
                    str(tmp_path / str(decay)), {}, "scratch", False, 0, "cpu", False)
        ck = torch.load(tmp_path / str(decay) / "last.pt", weights_only=False)
        assert set(ck["ema"]) == set(ck["model"]) and int(ck["ema"]["enc.body.0.1.num_batches_tracked"]) == 1
        for k, v in ck["model"].items():
            if v.is_floating_point():
                assert torch.allclose(ck["ema"][k], d * start[k] + (1 - d) * v, atol=1e-6), (decay, k)
        final = torch.load(tmp_path / str(decay) / "final.pt", weights_only=False)
        assert all(torch.equal(final["model"][k], ck["ema"][k]) for k in ck["ema"]) and final["metrics"] == ck["metrics"]
    ref = _lr_run(tmp_path / "c", "epoch", ema=0.5)
    run = tmp_path / "c"                                                  # stopped after epoch 1, then the same command
    os.replace(run / "epoch_001.pt", run / "last.pt")
    os.remove(run / "final.pt")
    resumed = _lr_run(run, "epoch", ema=0.5)
    assert all(torch.equal(ref["ema"][k], resumed["ema"][k]) for k in ref["ema"])
    assert not all(torch.equal(ref["ema"][k], ref["model"][k]) for k in ref["ema"])
    with pytest.raises(ValueError, match="ema=1.5: a moving average's decay lies between 0 and 1"):
        _lr_run(tmp_path / "x", "epoch", ema=1.5)
    with pytest.raises(ConfigError, match=r"train.stage2.ema=0.0: a moving average's decay lies between 0 and 1"):
        validate(_compose("scale=smoke", "train.stage2.ema=0.0"))


def test_the_moving_average_update_keeps_the_warmed_up_share_and_copies_counts():
    live = torch.nn.Module()
    live.w = torch.nn.Parameter(torch.ones(3))
    live.register_buffer("n", torch.tensor(7))
    average = MovingAverage(live, 0.998)
    with torch.no_grad():
        average.model.w.zero_()
        average.model.n.fill_(5)
    average.update(0)                                    # update 1 keeps 2/11 of the average
    assert torch.allclose(average.model.w, torch.full((3,), 9 / 11)) and int(average.model.n) == 7
    with torch.no_grad():
        average.model.w.zero_()
    average.update(10_000)                               # late: the decay itself
    assert torch.allclose(average.model.w, torch.full((3,), 1 - 0.998), atol=1e-7)
    assert torch.equal(live.w, torch.ones(3))            # the trained weights are only read


DDP_SCRIPT = r'''
import os, sys, torch
sys.path[:0] = [{src!r}, {tests!r}]
import synthetic
from drif.pipeline import build_model
from drif.sensor import GridConfig
from drif.train import train_stage
from test_config import _compose
torch.set_num_threads(1)
cfg = _compose("+ablation=drif", "scale=smoke")
model, mc = build_model(cfg, 10)
data = synthetic.items(21, 10, GridConfig(res=2.0))
m = train_stage(2, model, data, data[:4], GridConfig(res=2.0), mc["heads"], dict(epochs=2, lr=1e-3, batch_size=4),
                {{"plan": 1, "map": 1, "risk": 1}}, {out!r}, {{"ddp": 1}}, "scratch", False, 0, "cpu", False)
print("RANK", os.environ["RANK"], "OK", sorted(m))
'''


def test_torchrun_data_parallel_on_cpu(tmp_path):
    src = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "src")
    p = tmp_path / "ddp.py"
    p.write_text(DDP_SCRIPT.format(src=src, tests=os.path.dirname(os.path.abspath(__file__)), out=str(tmp_path / "o")))
    r = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2", str(p)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "RANK 0 OK" in r.stdout and "RANK 1 OK" in r.stdout
    assert (tmp_path / "o" / "final.pt").exists()


def test_the_cpu_warm_up_leaves_the_random_streams_alone():
    """warm_up_cpu_math runs before every CPU training; it must not draw from torch's RNG, or the
    weights of every run would change with it."""
    torch.manual_seed(3)
    expected = torch.rand(8)
    torch.manual_seed(3)
    warm_up_cpu_math()
    assert torch.equal(torch.rand(8), expected)


def test_dense_heads_convolve_at_the_stride_and_return_full_grid_maps():
    import torch.nn.functional as F
    from drif.model import DenseHead
    torch.manual_seed(0)
    f = torch.randn(2, 64, 20, 12)
    full, half = DenseHead(64, 5), DenseHead(64, 5, stride=2)
    half.load_state_dict(full.state_dict())             # the same weights: only where post runs differs
    full.eval(), half.eval()
    with torch.no_grad():
        ref = full.post(F.interpolate(full.pre(f), size=(80, 48), mode="bilinear", align_corners=False))
        assert torch.equal(full(f, (80, 48)), ref)       # stride 1: the head as it always was
        coarse = half.post(F.interpolate(half.pre(f), size=(40, 24), mode="bilinear", align_corners=False))
        y = half(f, (80, 48))
        assert y.shape == (2, 5, 80, 48) and not torch.allclose(y, ref)
        assert torch.equal(y, F.interpolate(coarse, size=(80, 48), mode="bilinear", align_corners=False))
        assert half(f, (81, 47)).shape == (2, 5, 81, 47)   # odd sizes: the coarse grid rounds up


def test_dense_stride_is_in_the_stage1_key_model_key_and_checkpoint_meta_unless_it_is_1():
    from drif.pipeline import _meta, _model_key
    half, full = _cfg("drif", "scale.dense_stride=2"), _cfg("drif")
    assert half.model.dense_stride == 2 and full.model.dense_stride == 1   # full resolution is the default
    assert stage1_key(half, "d")["dense_stride"] == 2 and "dense_stride" not in stage1_key(full, "d")
    assert _model_key(half)["dense_stride"] == 2 and "dense_stride" not in _model_key(full)
    m2, mc2 = build_model(half, in_ch=7)
    m1, mc1 = build_model(full, in_ch=7)
    assert m2.static.stride == m2.risk.stride == m2.aux_dense.stride == 2 and m1.risk.stride == 1
    assert _meta(half, 7, mc2, {})["dense_stride"] == 2 and "dense_stride" not in _meta(full, 7, mc1, {})
    for scale in ("smoke", "default", "paper"):
        assert _compose("+ablation=drif", f"scale={scale}").model.dense_stride == 1


def test_a_dense_heads_width_is_in_the_stage1_key_model_key_checkpoint_meta_and_agent_unless_it_is_32(tmp_path):
    import json
    from drif.agents.drif_agent import DRiFAgent
    from drif.pipeline import _meta, _model_key
    thin = _cfg("drif", "model.heads.risk.hidden=8")
    aux16 = _cfg("drif", "model.heads.aux.hidden=16")
    wide = _cfg("drif", "dense_heads=wide")                          # the runs made before 2026-12-19
    default = _cfg("drif")
    assert default.model.heads.static.hidden == default.model.heads.risk.hidden == 16   # the default recipe's widths
    assert default.model.heads.aux.hidden == 32                                          # 16 broke stage 1
    assert _model_key(default)["heads"]["risk"]["hidden"] == 16                         # so it hashes apart from 32
    assert wide.model.heads.static.hidden == wide.model.heads.risk.hidden == wide.model.heads.aux.hidden == 32
    assert stage1_key(thin, "d") == stage1_key(wide, "d")                 # stage 1 trains the aux head only
    assert stage1_key(aux16, "d")["aux"]["hidden"] == 16 and "hidden" not in stage1_key(wide, "d")["aux"]
    assert _model_key(thin)["heads"]["static"]["hidden"] == 16 and "hidden" not in _model_key(wide)["heads"]["static"]
    m, mc = build_model(thin, in_ch=7)
    assert m.static.pre[0].out_channels == m.static.post.in_channels == 16
    assert m.risk.post.in_channels == 8 and m.aux_dense.post.in_channels == 32
    meta = _meta(thin, 7, mc, {})
    assert meta["heads"]["static"]["hidden"] == 16 and mc["heads"]["aux"]["hidden"] == 32   # mc untouched
    assert "hidden" not in meta["heads"]["aux"]
    assert all("hidden" not in h for h in _meta(wide, 7, build_model(wide, in_ch=7)[1], {})["heads"].values() if h)
    torch.save({"model": m.state_dict()}, tmp_path / "final.pt")          # the agent rebuilds the thin heads
    (tmp_path / "config.json").write_text(json.dumps({"config": meta, "digest": "t"}))
    agent = DRiFAgent(str(tmp_path / "final.pt"))
    assert agent.model.static.post.in_channels == 16 and agent.model.risk.post.in_channels == 8


def test_the_gru_decoder_steps_towards_the_navigation_point_and_is_keyed_unless_mlp(tmp_path):
    import json
    from drif.agents.drif_agent import DRiFAgent
    from drif.model import EGO_FIELDS, DRiFModel
    from drif.pipeline import _meta, _model_key
    gru, mlp = _cfg("drif", "model.heads.plan.decoder=gru"), _cfg("drif")
    assert mlp.model.heads.plan.decoder == "mlp"
    assert stage1_key(gru, "d") == stage1_key(mlp, "d")                  # stage 1 has no planner
    assert _model_key(gru)["heads"]["plan"]["decoder"] == "gru" and "decoder" not in _model_key(mlp)["heads"]["plan"]
    m, mc = build_model(gru, in_ch=7)
    assert hasattr(m, "plan_gru") and not hasattr(m, "plan_mlp")
    assert not hasattr(build_model(mlp, in_ch=7)[0], "plan_gru")
    meta = _meta(gru, 7, mc, {})
    assert meta["heads"]["plan"]["decoder"] == "gru" and "decoder" not in _meta(mlp, 7, build_model(mlp, in_ch=7)[1], {})["heads"]["plan"]
    bev, ego = torch.rand(2, 7, 80, 48), torch.zeros(2, 11)
    m.eval()
    with torch.no_grad():
        a = m(bev, ego, outputs={"plan"})
        ego2 = ego.clone()
        ego2[:, EGO_FIELDS["nav"]] = torch.tensor([25.0, 10.0])
        b = m(bev, ego2, outputs={"plan"})
    assert a["waypoints"].shape == (2, 8, 2) and a["target_speed"].shape == (2,)
    assert not torch.allclose(a["waypoints"], b["waypoints"])              # the nav point enters every step
    torch.save({"model": m.state_dict()}, tmp_path / "final.pt")          # the agent rebuilds the decoder
    (tmp_path / "config.json").write_text(json.dumps({"config": meta, "digest": "t"}))
    assert hasattr(DRiFAgent(str(tmp_path / "final.pt")).model, "plan_gru")
    with pytest.raises(ValueError, match="decoder 'rnn'"):
        DRiFModel(7, 11, {"kind": "small_cnn"}, {"aux": None, "static": None, "risk": None,
                                                 "plan": {"n_waypoints": 8, "decoder": "rnn"}})


def test_path_checkpoints_are_a_keyed_opt_in_output_trained_where_valid_and_driven_by_the_agent(tmp_path):
    import json
    from drif.agents.drif_agent import DRiFAgent
    from drif.config import ABSENT_AT
    from drif.losses import plan_loss
    from drif.pipeline import _meta, _model_key, artifacts
    path, plain = _cfg("drif"), _cfg("drif", "path=none")             # on in the default
    assert ABSENT_AT["model.heads.plan.path"] is None and plain.model.heads.plan.path is None
    assert "path" not in _model_key(plain)["heads"]["plan"] and _model_key(path)["heads"]["plan"]["path"]["n_points"] == 20
    assert stage1_key(path, "d") == stage1_key(plain, "d")                # stage 1 has no planner
    a, b = artifacts(path), artifacts(plain)
    assert a["labels"] == b["labels"] and "paths" not in b and a["paths"].startswith(os.path.join(path.paths.cache, "paths"))
    m, mc = build_model(path, in_ch=7)
    assert hasattr(m, "plan_path") and not hasattr(build_model(plain, in_ch=7)[0], "plan_path")
    bev, ego = torch.rand(2, 7, 80, 48), torch.zeros(2, 11)
    out = m(bev, ego, outputs={"plan"})
    assert out["path"].shape == (2, 20, 2) and "path" not in m(bev, ego, outputs={"static"})
    # the loss counts valid points only
    batch = {"waypoints": out["waypoints"].detach(), "waypoints_valid": torch.ones(2, 8),
             "target_speed": out["target_speed"].detach(), "path": out["path"].detach() + 1.0, "path_valid": torch.zeros(2, 20)}
    assert float(plan_loss(out, batch).detach()) == 0.0
    batch["path_valid"][0, 3] = 1.0
    assert abs(float(plan_loss(out, batch).detach()) - 1.0) < 1e-5
    meta = _meta(path, 7, mc, {})
    assert meta["heads"]["plan"]["path"] == {"n_points": 20, "spacing": 1.0}
    torch.save({"model": m.state_dict()}, tmp_path / "final.pt")          # the agent rebuilds it and hands it on
    (tmp_path / "config.json").write_text(json.dumps({"config": meta, "digest": "t"}))
    agent = DRiFAgent(str(tmp_path / "final.pt"))
    obs = {"bev": np.random.default_rng(0).random((7, 80, 48)).astype(np.float32), "ego_vec": np.zeros(11, np.float32)}
    plan = agent.act(obs)
    assert plan["path"].shape == (20, 2) and plan["waypoints"].shape == (8, 2)
