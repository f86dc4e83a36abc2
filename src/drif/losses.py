"""Training losses, as a named dict; the weights lambda live in one table in the config.

    L_plan  L1 on the waypoints (valid ones) + L1 on the target speed (+ L1 on the valid path
            checkpoints when the plan head has them)
    L_aux   CenterNet focal heatmap + L1 boxes at centres + BEV-semantic CE + L1 range
    L_map   CE + Dice on the static map (the paper's eq.)
    L_risk  relative: mean over ordered pairs (y != 0) of max(0, gamma - y (r_i - r_j));
            absolute (ablation): L1 between r at the candidates and the handcrafted scalar score
"""
from __future__ import annotations

import torch
import torch.nn.functional as F

from drif.augment import IGNORE   # map cells without a label (drif.augment: their source left the grid)


def sample_map(m: torch.Tensor, pts: torch.Tensor, grid) -> torch.Tensor:
    """Bilinear read of maps (B, H, W) at ego-frame points (B, P, 2) -> (B, P)."""
    u = (pts[..., 1] - grid.y_min) / (grid.y_max - grid.y_min) * 2 - 1          # columns
    v = (grid.x_max - pts[..., 0]) / (grid.x_max - grid.x_min) * 2 - 1          # rows
    g = torch.stack([u, v], -1)[:, None]                                        # B, 1, P, 2
    return F.grid_sample(m[:, None], g, mode="bilinear", align_corners=False)[:, 0, 0]


def ranking_hinge(r_i: torch.Tensor, r_j: torch.Tensor, y: torch.Tensor, gamma: float = 1.0) -> torch.Tensor:
    """max(0, gamma - y (r_i - r_j)) averaged over ordered pairs; y == 0 pairs are ignored."""
    m = (y != 0).float()
    h = torch.clamp(gamma - y.float() * (r_i - r_j), min=0.0) * m
    return h.sum() / m.sum().clamp(min=1.0)


def dice_loss(logits: torch.Tensor, target: torch.Tensor, eps: float = 1.0) -> torch.Tensor:
    """Multi-class soft Dice, averaged over classes present in the batch or predicted;
    cells labelled IGNORE count for nothing."""
    k = logits.shape[1]
    p = logits.softmax(1)
    keep = target != IGNORE
    if bool(keep.all()):
        t = F.one_hot(target, k).permute(0, 3, 1, 2).float()
    else:
        p = p * keep[:, None]
        t = F.one_hot(torch.where(keep, target, 0), k).permute(0, 3, 1, 2).float() * keep[:, None]
    inter = (p * t).sum((0, 2, 3))
    den = p.sum((0, 2, 3)) + t.sum((0, 2, 3))
    return (1 - (2 * inter + eps) / (den + eps)).mean()


def map_loss(logits, target):
    return F.cross_entropy(logits, target, ignore_index=IGNORE) + dice_loss(logits, target)


def focal_heatmap(pred_logits, gt, alpha=2.0, beta=4.0):
    p = pred_logits.sigmoid().clamp(1e-4, 1 - 1e-4)
    pos = gt.ge(0.99).float()
    neg = 1 - pos
    pl = -((1 - p) ** alpha) * torch.log(p) * pos
    nl = -((1 - gt) ** beta) * (p ** alpha) * torch.log(1 - p) * neg
    return (pl.sum() + nl.sum()) / pos.sum().clamp(min=1.0)


def aux_loss(out, tgt, max_range: float = 70.0):
    pos = tgt["heatmap"].ge(0.99).float()
    box = (F.l1_loss(out["boxes"], tgt["boxes"], reduction="none").sum(1) * pos).sum() / pos.sum().clamp(min=1.0)
    return (focal_heatmap(out["heatmap"], tgt["heatmap"]) + 0.1 * box
            + F.cross_entropy(out["semantic"], tgt["semantic"], ignore_index=IGNORE) + F.l1_loss(out["range"], tgt["range"] / max_range))


def _valid_l1(pred, target, valid):
    """L1 over the valid points of (B, T, 2) point sequences (``valid``: B, T)."""
    v = valid[..., None]
    return (F.l1_loss(pred, target, reduction="none") * v).sum() / (2 * v.sum()).clamp(min=1.0)


def plan_loss(out, batch):
    loss = _valid_l1(out["waypoints"], batch["waypoints"], batch["waypoints_valid"])
    loss = loss + 0.5 * F.l1_loss(out["target_speed"], batch["target_speed"])
    if "path" in out:                              # TF++'s path checkpoints, the valid ones
        loss = loss + _valid_l1(out["path"], batch["path"], batch["path_valid"])
    return loss


def risk_loss(risk_map, batch, grid, supervision: str = "relative", gamma: float = 1.0):
    r = sample_map(risk_map, batch["risk_points"], grid)                        # B, P
    if supervision == "absolute":
        s = batch["risk_scalar"]
        ok = torch.isfinite(s)                    # NaN: a candidate the augmentation moved off the grid
        if not bool(ok.all()):
            return (r - torch.nan_to_num(s)).abs().mul(ok).sum() / ok.sum().clamp(min=1)
        return F.l1_loss(r, s)
    pairs = batch["risk_pairs"].long()                                           # B, Q, 2
    r_i = torch.gather(r, 1, pairs[..., 0])
    r_j = torch.gather(r, 1, pairs[..., 1])
    return ranking_hinge(r_i, r_j, batch["risk_labels"], gamma)


def compute_losses(out, batch, cfg_heads: dict, grid, stage: int, stage2_aux: bool) -> dict:
    """The named losses for this stage (unweighted); which are present follows the heads."""
    losses = {}
    use_aux = "aux" in out and (stage == 1 or stage2_aux)
    if stage == 1:
        losses["aux"] = aux_loss(out["aux"], batch["aux"])
        return losses
    losses["plan"] = plan_loss(out, batch)
    if "static" in out:
        losses["map"] = map_loss(out["static"], batch["static"])
    if "risk" in out:
        rc = cfg_heads["risk"]
        losses["risk"] = risk_loss(out["risk"], batch, grid, rc.get("supervision", "relative"), rc.get("gamma", 1.0))
    if use_aux:
        losses["aux"] = aux_loss(out["aux"], batch["aux"])
    return losses
