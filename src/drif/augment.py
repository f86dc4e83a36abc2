"""Shift-and-rotate augmentation of stage-2 training frames (TF++ style), off by default.

An expert never leaves the lane centre, so a planner trained on its frames alone has never seen
the frames from which it must recover, and its small errors compound in closed loop. This
module pretends that the ego stood ``dy`` metres to the side and ``dyaw`` radians off the
expert's heading: every ego-frame quantity of a training frame is moved into that pretended
frame, so the expert's future positions become a trajectory that leads back to the lane.

    p' = R(-dyaw) (p - (0, dy))          points (waypoints, navigation point, risk candidates, agents)
    raster'(c') = raster(R(dyaw) c' + (0, dy))     nearest cell; outside the grid reads 0
    (map labels read IGNORE there, and the map losses skip those cells; risk candidates that
    leave the grid drop out of the pairs)
    (the binary sensor channels also carry each set cell forward, so single hits are not lost)

Approximations (documented, not hidden): the sensor rays still start at the true ego, so the
free-space channel is shifted with the rest rather than re-cast; the auxiliary range target is
rotated by whole rays and not re-cast for the shift. The paper trains without augmentation;
drif uses it only when ``train.augment`` is set (``python -m drif.run +augment=shift_rotate``).

Measured (results/recovery/README.md): a planner trained with it recovers from these synthetic
shifts but not from a real offset. On a closed-loop frame 1.07 m off the lane centre its second
waypoint corrected by -0.01 m, while the same frame shifted here by 1 m either way gave
+0.62 / -0.72 m: the moved frames carry their own tell (the free-space fan no longer starts at
the ego), and the model reads that instead of the lane. ``drif.collect.PerturbConfig`` logs real
off-centre frames instead (``+perturb=dart``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drif.sensor import GridConfig


@dataclass
class AugmentConfig:
    p: float = 0.5              # share of training frames that are augmented
    max_shift_m: float = 1.0    # lateral shift drawn uniformly in [-max, max]
    max_yaw_deg: float = 10.0   # heading offset drawn uniformly in [-max, max]


def _rot(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s], [s, c]])


def move_points(pts: np.ndarray, dy: float, dyaw: float) -> np.ndarray:
    """Ego-frame points (..., 2) into the frame shifted by ``dy`` and rotated by ``dyaw``."""
    p = np.asarray(pts, np.float64)
    return ((p - np.array([0.0, dy])) @ _rot(-dyaw).T).astype(np.float32)


def source_cells(grid: GridConfig, dy: float, dyaw: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For every cell of the moved grid, the (row, col, inside) of the original cell it shows."""
    c = grid.cell_centers().reshape(-1, 2)
    src = c @ _rot(dyaw).T + np.array([0.0, dy])
    r, k, ok = grid.index(src)
    h, w = grid.shape
    return r.reshape(h, w), k.reshape(h, w), ok.reshape(h, w)


#: label of a map cell whose source lies outside the grid: the map losses ignore it
IGNORE = 255


def move_raster(x: np.ndarray, cells, fill=0) -> np.ndarray:
    """Resample (..., H, W) at the source cells; cells from outside the grid read ``fill``."""
    r, k, ok = cells
    out = x[..., np.clip(r, 0, x.shape[-2] - 1), np.clip(k, 0, x.shape[-1] - 1)]
    return np.where(ok, out, fill).astype(x.dtype)


def move_binary(x: np.ndarray, cells, grid: GridConfig, dy: float, dyaw: float) -> np.ndarray:
    """Binary rasters (C, H, W): the backward resampling, or-ed with every set cell carried
    forward to where it lands, so that sparse returns (single LiDAR hits) survive a rotation."""
    out = move_raster(x, cells)
    ch, r, k = np.nonzero(x > 0.5)
    if len(ch):
        cc = grid.cell_centers()[r, k]
        r2, k2, ok = grid.index(move_points(cc, dy, dyaw))
        out[ch[ok], r2[ok], k2[ok]] = 1
    return out


def augment_frame(item: dict, grid: GridConfig, rng: np.random.Generator, cfg: AugmentConfig,
                  with_aux: bool = False) -> dict:
    """A training item (``CachedFrames`` layout) seen from a perturbed ego pose, or the item
    itself when the draw says no. Deterministic in ``rng``."""
    if rng.random() >= cfg.p:
        return item
    dy = float(rng.uniform(-cfg.max_shift_m, cfg.max_shift_m))
    dyaw = float(np.deg2rad(rng.uniform(-cfg.max_yaw_deg, cfg.max_yaw_deg)))
    cells = source_cells(grid, dy, dyaw)
    out = dict(item)
    out["bev"] = move_binary(item["bev"], cells, grid, dy, dyaw)
    out["static"] = move_raster(item["static"], cells, IGNORE)        # unknown, not "background"
    out["waypoints"] = move_points(item["waypoints"], dy, dyaw)
    if "path" in item:
        out["path"] = move_points(item["path"], dy, dyaw)
    ego = np.array(item["ego"], np.float32)
    ego[-2:] = move_points(ego[-2:], dy, dyaw)          # the navigation point is the ego vector's tail
    out["ego"] = ego
    pts = move_points(item["risk_points"], dy, dyaw)
    out["risk_points"] = pts
    off = ~grid.index(pts)[2]                     # candidates that left the grid carry no label
    if off.any():
        pairs = np.asarray(item["risk_pairs"])
        out["risk_labels"] = np.where(off[pairs].any(-1), 0, item["risk_labels"]).astype(np.asarray(item["risk_labels"]).dtype)
        out["risk_scalar"] = np.where(off, np.nan, item["risk_scalar"]).astype(np.float32)   # absolute: masked
    if with_aux:
        from drif.dataset import render_aux
        ag = np.array(item["agents"], np.float32)
        live = ag[:, 0] > 0
        ag[live, 1:3] = move_points(ag[live, 1:3], dy, dyaw)
        ag[live, 3] -= dyaw
        ag[live, 6:8] = ag[live, 6:8] @ _rot(-dyaw).T.astype(np.float32)
        heat, reg = render_aux(ag, grid)
        rng_t = item["aux"]["range"]
        shift = int(round(dyaw / (2 * np.pi) * len(rng_t)))
        out["agents"] = ag
        out["aux"] = {"heatmap": heat, "boxes": reg, "semantic": move_raster(item["aux"]["semantic"], cells, IGNORE),
                      "range": np.roll(rng_t, -shift)}
    return out
