"""The learned agent: a DRiF (or TF++-style) checkpoint driving on its sensor input alone.

It is not privileged: each tick it gets ``obs["bev"]`` (the ray-cast BEV tensor the
environment's :class:`~drif.sensor.OnlineSensor` builds, the same feature builder as the
training data) and ``obs["ego_vec"]`` (speed, acceleration, yaw rate, command, navigation
point), and returns the model's waypoints and target speed (and path checkpoints, when the model
has them) for the shared controller. Only the planning head runs unless ``outputs`` asks for
more (the animations add the risk head).
"""
from __future__ import annotations

import json
import os

import numpy as np
import torch

from drif.agents.base import Agent

DT = 0.1     # the simulator tick [s]


class Creep:
    """TF++'s creep controller, at our tick rate (``agent.creep``, off by default).

    An imitation planner that has stopped tends to stay stopped: in expert data a standing ego
    almost always keeps standing (the inertia problem). TF++'s agent therefore creeps forward
    for ``creep_s`` once it has stood for ``stuck_s`` (TF++: 1100 frames at 20 Hz = 55 s, 20
    frames of creep), unless its LiDAR shows a return in a box ahead of the bumper. The box
    reads the current sweep channel of the agent's own BEV input; nothing privileged."""

    def __init__(self, cfg: dict, grid, frames: int):
        self.stuck_ticks = int(round(cfg["stuck_s"] / DT))
        self.creep_ticks = int(round(cfg["creep_s"] / DT))
        self.speed = float(cfg["speed"])
        cc = grid.cell_centers()
        self.box = (cc[..., 0] > 2.5) & (cc[..., 0] < cfg["box_ahead_m"]) & (np.abs(cc[..., 1]) < cfg["box_half_width_m"])
        self.channel = frames - 1                     # the current sweep: channels are oldest first
        self.reset()

    def reset(self) -> None:
        self.stopped, self.left, self.fired = 0, 0, 0

    def __call__(self, obs, plan: dict) -> dict:
        self.stopped = self.stopped + 1 if float(obs["ego_vec"][0]) < 0.1 else 0
        if self.left == 0 and self.stopped >= self.stuck_ticks and not obs["bev"][self.channel][self.box].any():
            self.left, self.fired = self.creep_ticks, self.fired + 1
        if self.left == 0:
            return plan
        self.left -= 1
        wp = np.asarray(plan["waypoints"], float)
        if np.linalg.norm(np.diff(np.vstack([[0.0, 0.0], wp]), axis=0), axis=1).sum() < 2.0:
            wp = np.stack([np.arange(1, len(wp) + 1) * 0.5 * self.speed, np.zeros(len(wp))], 1)  # straight ahead
        return {"waypoints": wp, "target_speed": self.speed}


class DRiFAgent(Agent):
    name, privileged = "drif", False

    def __init__(self, ckpt: str, device: str = "cpu", outputs=("plan",), creep: dict | None = None,
                 smooth: dict | None = None):
        if not os.path.exists(ckpt):
            raise FileNotFoundError(f"checkpoint {ckpt} not found; train it first (python -m drif.run +ablation=drif)")
        from drif.model import DRiFModel
        from drif.sensor import GridConfig, SensorConfig
        with open(os.path.join(os.path.dirname(ckpt), "config.json")) as f:
            meta = json.load(f)["config"]
        self.meta = meta
        self.model = DRiFModel(meta["in_ch"], meta["ego_dim"], meta["encoder"], meta["heads"],
                                blind=meta.get("blind"), dense_stride=meta.get("dense_stride", 1))
        self.model.load_state_dict(torch.load(ckpt, map_location=device, weights_only=False)["model"])
        self.model.eval().to(device)
        self.device = device
        self.outputs = set(outputs)        # the heads run each tick; add "risk" to record the field
        self.sensor = {"grid": GridConfig(**meta["grid"]), "sensor": SensorConfig(frames=meta["frames"]),
                       "stride": meta["stride"], "seed": meta.get("seed", 0)}
        self.creep = None if creep is None else Creep(creep, self.sensor["grid"], meta["frames"])
        self.smooth = smooth               # the controller's comfort limits (drif.control.SmoothConfig), or None

    def reset(self, route) -> None:
        if self.creep is not None:
            self.creep.reset()

    @torch.inference_mode()
    def act(self, obs, privileged=None):
        bev = torch.as_tensor(obs["bev"][None], device=self.device)
        ego = torch.as_tensor(obs["ego_vec"][None], device=self.device)
        out = self.model(bev, ego, outputs=self.outputs)
        self.last = {k: v[0].cpu().numpy() for k, v in out.items() if isinstance(v, torch.Tensor)}
        plan = {"waypoints": self.last["waypoints"], "target_speed": float(max(self.last["target_speed"], 0.0))}
        if "path" in self.last:                    # TF++'s path checkpoints: the controller steers along them
            plan["path"] = self.last["path"]
        return plan if self.creep is None else self.creep(obs, plan)


class AgentFromCheckpoint:
    """Picklable factory (worker processes build their own agent)."""

    def __init__(self, ckpt: str, creep: dict | None = None, smooth: dict | None = None):
        self.ckpt, self.creep, self.smooth = ckpt, creep, smooth

    def __call__(self):
        torch.set_num_threads(1)
        return DRiFAgent(self.ckpt, creep=self.creep, smooth=self.smooth)
