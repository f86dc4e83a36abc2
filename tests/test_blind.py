"""``model.blind``: the named ego inputs never reach the model (training and closed loop alike),
an unknown name fails at once, and an unset block changes no committed key."""
import json
import os

import pytest
import torch

from drif.model import EGO_FIELDS, DRiFModel
from test_config import BEFORE_PATH, _compose

HEADS = {"plan": {"n_waypoints": 8}, "static": None, "risk": None, "aux": None}
ENC = {"kind": "small_cnn", "width": 8}


def _plan(model, ego):
    torch.manual_seed(0)
    bev = torch.rand(2, 7, 64, 64, generator=torch.Generator().manual_seed(1))
    return model(bev, ego, outputs={"plan"})["waypoints"]


def _egos():
    base = torch.rand(2, 11, generator=torch.Generator().manual_seed(2))
    moved = base.clone()
    moved[:, 0:3] += torch.tensor([7.0, -2.0, 0.4])      # speed, accel, yaw rate
    turned = base.clone()
    turned[:, 3:9] = torch.eye(6)[[1, 4]]                # another command
    return base, moved, turned


def test_a_blind_model_ignores_its_motion_inputs_but_not_the_command():
    torch.manual_seed(0)
    blind = DRiFModel(7, 11, ENC, HEADS, blind=["speed", "accel", "yaw_rate"]).eval()
    torch.manual_seed(0)
    sees = DRiFModel(7, 11, ENC, HEADS).eval()
    base, moved, turned = _egos()
    with torch.no_grad():
        assert torch.equal(_plan(blind, base), _plan(blind, moved))
        assert not torch.allclose(_plan(blind, base), _plan(blind, turned))
        assert not torch.allclose(_plan(sees, base), _plan(sees, moved))   # the mask is what does it
    # same weights either way: the mask is not saved, so checkpoints load across the switch
    assert blind.state_dict().keys() == sees.state_dict().keys()
    assert sorted(EGO_FIELDS) == ["accel", "command", "nav", "speed", "yaw_rate"]
    assert sum(len(v) for v in EGO_FIELDS.values()) == 11


def test_an_unknown_ego_input_fails_with_the_choices():
    with pytest.raises(ValueError, match=r"model.blind: unknown ego input\(s\) \['velocity'\]; choose from"):
        DRiFModel(7, 11, ENC, HEADS, blind=["velocity"])


def test_blind_is_in_every_key_when_set_and_in_none_when_unset():
    from drif.pipeline import _meta, _model_key, build_model, stage1_key
    from drif.run import RUN_CONTROL, config_hash
    off, on = _compose("+ablation=drif", "seed=1", "blind=none"), _compose("+ablation=drif", "seed=1")
    assert off.model.blind is None and list(on.model.blind) == ["speed", "accel", "yaw_rate"]   # blind is the default
    # the archived paper-recipe drif seed-1 run, and the drif_blind seed-0 run the first default
    # recipe's drif rows come from (both before the dense heads' stride: scale.dense_stride=1)
    full = ("scale.dense_stride=1", *BEFORE_PATH)
    assert config_hash(_compose("+ablation=drif", "seed=1", "blind=none", *full), drop=RUN_CONTROL[:-1]) == "baf9b21f8a8f"
    assert config_hash(_compose("name=drif_blind", *full), drop=RUN_CONTROL[:-1]) == "3671407b8a1b"
    assert config_hash(_compose("name=drif_blind", "scale.dense_stride=2")) != config_hash(_compose("name=drif_blind"))
    assert config_hash(on) != config_hash(off)
    assert "blind" not in stage1_key(off, "d") and stage1_key(on, "d")["blind"] == ["accel", "speed", "yaw_rate"]
    assert "blind" not in _model_key(off) and _model_key(on)["blind"] == ["speed", "accel", "yaw_rate"]
    # the paper-recipe stage-1 checkpoint of drif seed 0 keeps its address
    from drif.train import config_digest
    assert config_digest(stage1_key(_compose("+ablation=drif", "blind=none", *full), "0e292ec9a8af")) == "01d2c10e9585"
    model, mc = build_model(on, in_ch=7)
    assert model.blind == ["accel", "speed", "yaw_rate"]
    assert _meta(on, 7, mc, {})["blind"] == ["accel", "speed", "yaw_rate"] and "blind" not in _meta(off, 7, build_model(off, 7)[1], {})


def test_the_closed_loop_agent_is_blind_when_its_checkpoint_was(tmp_path):
    from drif.agents.drif_agent import DRiFAgent
    from drif.pipeline import _meta, build_model
    cfg = _compose("+ablation=drif", "scale=smoke", "scale.dense_stride=2")   # blind: motion is the default
    model, mc = build_model(cfg, in_ch=7)
    torch.save({"model": model.state_dict()}, tmp_path / "final.pt")
    with open(tmp_path / "config.json", "w") as f:
        json.dump({"config": _meta(cfg, 7, mc, {}), "digest": "x"}, f)
    agent = DRiFAgent(os.fspath(tmp_path / "final.pt"), device="cpu")
    assert agent.model.blind == ["accel", "speed", "yaw_rate"]
    assert agent.model.risk.stride == 2               # and its dense heads convolve where they were trained to
    grid = agent.sensor["grid"]
    bev = torch.rand(7, *grid.shape).numpy()
    base, moved, _ = _egos()
    a = agent.act({"bev": bev, "ego_vec": base[0].numpy()})
    b = agent.act({"bev": bev, "ego_vec": moved[0].numpy()})
    assert (a["waypoints"] == b["waypoints"]).all()
