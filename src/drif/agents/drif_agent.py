"""The learned agent: a DRiF (or TF++-style) checkpoint driving on its sensor input alone.

It is not privileged: each tick it gets ``obs["bev"]`` (the ray-cast BEV tensor the
environment's :class:`~drif.sensor.OnlineSensor` builds, the same feature builder as the
training data) and ``obs["ego_vec"]`` (speed, acceleration, yaw rate, command, navigation
point), and returns the model's waypoints and target speed for the shared controller. Only the
planning head runs unless ``outputs`` asks for more (the animations add the risk head).
"""
from __future__ import annotations

import json
import os

import numpy as np
import torch

from drif.agents.base import Agent


class DRiFAgent(Agent):
    name, privileged = "drif", False

    def __init__(self, ckpt: str, device: str = "cpu", outputs=("plan",)):
        if not os.path.exists(ckpt):
            raise FileNotFoundError(f"checkpoint {ckpt} not found; train it first (python -m drif.run +ablation=drif)")
        from drif.model import DRiFModel
        from drif.sensor import GridConfig, SensorConfig
        with open(os.path.join(os.path.dirname(ckpt), "config.json")) as f:
            meta = json.load(f)["config"]
        self.meta = meta
        self.model = DRiFModel(meta["in_ch"], meta["ego_dim"], meta["encoder"], meta["heads"])
        self.model.load_state_dict(torch.load(ckpt, map_location=device, weights_only=False)["model"])
        self.model.eval().to(device)
        self.device = device
        self.outputs = set(outputs)        # the heads run each tick; add "risk" to record the field
        self.sensor = {"grid": GridConfig(**meta["grid"]), "sensor": SensorConfig(frames=meta["frames"]),
                       "stride": meta["stride"], "seed": meta.get("seed", 0)}

    @torch.no_grad()
    def act(self, obs, privileged=None):
        bev = torch.as_tensor(obs["bev"][None], device=self.device)
        ego = torch.as_tensor(obs["ego_vec"][None], device=self.device)
        out = self.model(bev, ego, outputs=self.outputs)
        self.last = {k: v[0].cpu().numpy() for k, v in out.items() if isinstance(v, torch.Tensor)}
        return {"waypoints": self.last["waypoints"], "target_speed": float(max(self.last["target_speed"], 0.0))}


class AgentFromCheckpoint:
    """Picklable factory (worker processes build their own agent)."""

    def __init__(self, ckpt: str):
        self.ckpt = ckpt

    def __call__(self):
        torch.set_num_threads(1)
        return DRiFAgent(self.ckpt)
