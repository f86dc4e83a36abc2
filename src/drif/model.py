"""The DRiF model: a shared BEV encoder conditioned on ego state, route command and navigation
point, and four heads, each built only when its config is present.

    F_t = Phi(o_t, s_t, c_t, p_t)          encoder (small CNN or ResNet-style) + FiLM conditioning
    (the dense heads convolve at 1/dense_stride of the grid and upsample their logits)
    aux    (stage 1): CenterNet heatmap + boxes, BEV semantics, range per ray
           (the stage-1 model is the encoder and this head only; stage 2 adds the others)
    static: K-class map logits M_hat (H x W)
    risk:   scalar map R_hat_dyn (H x W)
    plan:   T waypoints (+ target speed), from the pooled F_t and the ego vector by an MLP
            (decoder: mlp, the default) or by TF++'s GRU that steps towards the navigation
            point (decoder: gru, beyond what the committed runs used); with ``path`` set, also
            TF++'s path checkpoints (N points every ``spacing`` m) by a second MLP
"""
from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F


def _conv(cin, cout, stride=1):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))


class Block(nn.Module):
    """ResNet basic block."""

    def __init__(self, cin, cout, stride=1):
        super().__init__()
        self.c1 = nn.Conv2d(cin, cout, 3, stride, 1, bias=False)
        self.b1 = nn.BatchNorm2d(cout)
        self.c2 = nn.Conv2d(cout, cout, 3, 1, 1, bias=False)
        self.b2 = nn.BatchNorm2d(cout)
        self.skip = None if (cin == cout and stride == 1) else nn.Sequential(
            nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))

    def forward(self, x):
        y = F.relu(self.b1(self.c1(x)))
        y = self.b2(self.c2(y))
        return F.relu(y + (x if self.skip is None else self.skip(x)))


class Encoder(nn.Module):
    """BEV grid (B, C, H, W) + ego vector (B, E) -> F_t (B, D, H/4, W/4)."""

    def __init__(self, in_ch: int, ego_dim: int, kind: str = "small_cnn", width: int = 32):
        super().__init__()
        w = width
        if kind == "small_cnn":
            self.body = nn.Sequential(_conv(in_ch, w, 2), _conv(w, 2 * w, 2), _conv(2 * w, 2 * w), _conv(2 * w, 2 * w))
        elif kind == "resnet":
            self.body = nn.Sequential(_conv(in_ch, w, 2), Block(w, w), Block(w, 2 * w, 2), Block(2 * w, 2 * w),
                                      Block(2 * w, 2 * w))
        else:
            raise ValueError(f"unknown encoder kind {kind!r}; use small_cnn or resnet")
        self.dim = 2 * w
        self.film = nn.Sequential(nn.Linear(ego_dim, 64), nn.ReLU(inplace=True), nn.Linear(64, 2 * self.dim))

    def forward(self, bev, ego):
        f = self.body(bev)
        g, b = self.film(ego).chunk(2, dim=1)
        return f * (1 + g[..., None, None]) + b[..., None, None]


class DenseHead(nn.Module):
    """F_t -> full-resolution map with ``out`` channels. With ``stride`` 1 the features are
    upsampled to the grid and the last convolution runs there; with ``stride`` s it runs on a
    grid s times coarser and its logits are upsampled (bilinear) to the grid: the same weights,
    about half the training time of the whole model at s = 2 (bench/bench_train.py), but in
    closed loop `drif` seed 0 lost 6.85 +- 3.93 DS against s = 1 (results/dense_stride/), so
    every scale keeps s = 1 and s > 1 is opt-in (scale.dense_stride)."""

    def __init__(self, dim: int, out: int, hidden: int = 32, stride: int = 1):
        super().__init__()
        if stride < 1:
            raise ValueError(f"dense head stride {stride}: use 1 (full resolution) or more")
        self.pre = _conv(dim, hidden)
        self.post = nn.Conv2d(hidden, out, 3, 1, 1)
        self.stride = stride

    def forward(self, f, size):
        if self.stride == 1:
            return self.post(F.interpolate(self.pre(f), size=size, mode="bilinear", align_corners=False))
        coarse = (-(-size[0] // self.stride), -(-size[1] // self.stride))
        y = self.post(F.interpolate(self.pre(f), size=coarse, mode="bilinear", align_corners=False))
        return F.interpolate(y, size=size, mode="bilinear", align_corners=False)


#: Where each named ego input sits in the ego vector (drif.dataset.build_frame and the online
#: sensor, drif.sim.env, build it in this order): speed, acceleration, yaw rate, 6-way command, navigation point.
EGO_FIELDS = {"speed": [0], "accel": [1], "yaw_rate": [2], "command": list(range(3, 9)), "nav": [9, 10]}


class GRUPlanner(nn.Module):
    """TF++'s (TransFuser's) waypoint decoder: a latent from the pooled features and the ego
    vector sets the GRU's state; each step takes the last waypoint and the vector from it to the
    navigation point and adds an offset, so the plan is tied to the route by construction."""

    def __init__(self, feat_dim: int, ego_dim: int, n_wp: int, hidden: int = 64):
        super().__init__()
        self.n_wp = n_wp
        self.z = nn.Sequential(nn.Linear(feat_dim + ego_dim, 256), nn.ReLU(inplace=True))
        self.h0 = nn.Linear(256, hidden)
        self.cell = nn.GRUCell(4, hidden)
        self.step = nn.Linear(hidden, 2)
        self.speed = nn.Linear(256, 1)

    def forward(self, feat, ego, nav):
        z = self.z(torch.cat([feat, ego], 1))
        h = self.h0(z)
        x = feat.new_zeros(feat.shape[0], 2)
        wps = []
        for _ in range(self.n_wp):
            h = self.cell(torch.cat([x, nav - x], 1), h)
            x = x + self.step(h)
            wps.append(x)
        return torch.stack(wps, 1), self.speed(z)[:, 0]


PLAN_DECODERS = ("mlp", "gru")


class DRiFModel(nn.Module):
    def __init__(self, in_ch: int, ego_dim: int, encoder: dict, heads: dict, n_rays: int = 360,
                 blind: list | None = None, dense_stride: int = 1):
        super().__init__()
        # ego inputs the model never sees (zeroed in training and closed loop alike)
        unknown = sorted(set(blind or ()) - set(EGO_FIELDS))
        if unknown:
            raise ValueError(f"model.blind: unknown ego input(s) {unknown}; choose from {sorted(EGO_FIELDS)}")
        self.blind = sorted(set(blind or ()))
        if self.blind:
            keep = torch.ones(ego_dim)
            for name in self.blind:
                keep[EGO_FIELDS[name]] = 0.0
            self.register_buffer("ego_keep", keep, persistent=False)
        else:
            self.ego_keep = None
        self.enc = Encoder(in_ch, ego_dim, encoder.get("kind", "small_cnn"), encoder.get("width", 32))
        d = self.enc.dim
        self.heads = set(k for k, v in heads.items() if v is not None)
        if "aux" in self.heads:
            self.aux_dense = DenseHead(d, 1 + 6 + 4, heads["aux"].get("hidden", 32), dense_stride)          # heatmap, boxes(6), semantic(4)
            self.aux_range = nn.Sequential(nn.AdaptiveAvgPool2d((4, 4)), nn.Flatten(), nn.Linear(16 * d, n_rays))
        # a width absent from a checkpoint's config is the 32 of the runs made before it was a key
        if "static" in self.heads:
            self.static = DenseHead(d, heads["static"].get("classes", 5), heads["static"].get("hidden", 32),
                                    dense_stride)
        if "risk" in self.heads:
            self.risk = DenseHead(d, 1, heads["risk"].get("hidden", 32), dense_stride)
        if "plan" in self.heads:
            t = heads["plan"].get("n_waypoints", 8)
            self.n_wp = t
            self.decoder = heads["plan"].get("decoder", "mlp")
            if self.decoder not in PLAN_DECODERS:
                raise ValueError(f"model.heads.plan.decoder {self.decoder!r}: use one of {PLAN_DECODERS}")
            self.plan = nn.Sequential(nn.AdaptiveAvgPool2d((4, 4)), nn.Flatten())
            if self.decoder == "mlp":
                self.plan_mlp = nn.Sequential(nn.Linear(16 * d + ego_dim, 256), nn.ReLU(inplace=True),
                                              nn.Linear(256, 2 * t + 1))
            else:
                self.plan_gru = GRUPlanner(16 * d, ego_dim, t)
            path = heads["plan"].get("path")
            self.n_path = 0 if path is None else int(path.get("n_points", 20))
            if self.n_path:            # TF++'s path checkpoints, from the same pooled features
                self.plan_path = nn.Sequential(nn.Linear(16 * d + ego_dim, 256), nn.ReLU(inplace=True),
                                               nn.Linear(256, 2 * self.n_path))

    def forward(self, bev, ego, outputs=None):
        """The outputs of the heads named in ``outputs`` (default: every head the model has).
        Heads not asked for are not computed: closed loop asks for ``{"plan"}`` only."""
        want = self.heads if outputs is None else self.heads & set(outputs)
        size = bev.shape[-2:]
        if self.ego_keep is not None:
            ego = ego * self.ego_keep
        f = self.enc(bev, ego)
        out = {}
        if "plan" in want:
            pooled = self.plan(f)
            if self.decoder == "mlp" or self.n_path:
                x = torch.cat([pooled, ego], 1)
            if self.decoder == "mlp":
                p = self.plan_mlp(x)
                out["waypoints"], out["target_speed"] = p[:, :2 * self.n_wp].view(-1, self.n_wp, 2), p[:, -1]
            else:
                out["waypoints"], out["target_speed"] = self.plan_gru(pooled, ego, ego[:, EGO_FIELDS["nav"]])
            if self.n_path:
                out["path"] = self.plan_path(x).view(-1, self.n_path, 2)
        if "static" in want:
            out["static"] = self.static(f, size)
        if "risk" in want:
            out["risk"] = self.risk(f, size)[:, 0]
        if "aux" in want:
            a = self.aux_dense(f, size)
            out["aux"] = {"heatmap": a[:, 0], "boxes": a[:, 1:7], "semantic": a[:, 7:11], "range": self.aux_range(f)}
        return out
