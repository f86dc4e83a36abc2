"""Target builders: they see the whole ground truth (the road network, every agent).

* :class:`MapRaster` rasterizes a layout's road network once in world coordinates and samples
  it on the ego grid: the static map M_t (classes: 0 background, 1 drivable area, 2 road
  boundary, 3 lane marking, 4 lane centerline; dynamic objects never appear in it).
* :func:`aux_targets`: the stage-1 auxiliary perception targets -- CenterNet-style vehicle
  heatmap with box size, heading and velocity; BEV semantics (0 none, 1 road, 2 vehicle,
  3 light); the true range of every ray.
"""
from __future__ import annotations

import numpy as np
from highway_env.road.lane import LineType

from drif.sensor import GridConfig, to_ego, to_world

MAP_CLASSES = ("background", "drivable", "boundary", "marking", "centerline")
SEM_CLASSES = ("none", "road", "vehicle", "light")


class MapRaster:
    """World-frame raster of a layout (uint8 class ids), built once per layout."""

    def __init__(self, layout, res: float = 0.25, pad: float = 40.0, line_w: float = 0.5):
        pts = np.concatenate([sg.path.xy for sg in layout.segments.values()])
        self.x0, self.y0 = pts.min(0) - pad
        x1, y1 = pts.max(0) + pad
        self.res = res
        self.shape = (int(np.ceil((x1 - self.x0) / res)), int(np.ceil((y1 - self.y0) / res)))
        img = np.zeros(self.shape, np.uint8)
        for sg in layout.segments.values():
            p, w = sg.path, sg.path.width
            s = np.arange(0.0, p.length, res * 0.8)
            for lat in np.arange(-w / 2, w / 2 + 1e-6, res * 0.8):
                self._paint(img, p.pose(s, np.full_like(s, lat))[0], 1)
        for sg in layout.segments.values():
            p, w = sg.path, sg.path.width
            s = np.arange(0.0, p.length, res * 0.8)
            for d in (-line_w / 2, 0.0, line_w / 2):          # lines are painted line_w wide
                for side, lt in zip((-1, 1), sg.lines):
                    if lt in (LineType.CONTINUOUS, LineType.CONTINUOUS_LINE):
                        self._paint(img, p.pose(s, np.full_like(s, side * w / 2 + d))[0], 2, keep=())
                    elif lt == LineType.STRIPED:
                        on = (s % 6.0) < 3.0                      # dashed: 3 m on, 3 m off
                        self._paint(img, p.pose(s[on], np.full(on.sum(), side * w / 2 + d))[0], 3, keep=(2,))
                self._paint(img, p.pose(s, np.full_like(s, d))[0], 4, keep=(2, 3))
        self.img = img

    def _paint(self, img, xy, value, keep=(2, 3, 4)):
        i = np.floor((xy[:, 0] - self.x0) / self.res).astype(np.int64)
        j = np.floor((xy[:, 1] - self.y0) / self.res).astype(np.int64)
        ok = (i >= 0) & (i < self.shape[0]) & (j >= 0) & (j < self.shape[1])
        i, j = i[ok], j[ok]
        cur = img[i, j]
        mask = ~np.isin(cur, keep)
        img[i[mask], j[mask]] = value

    def sample(self, grid: GridConfig, pose) -> np.ndarray:
        """Class ids (H, W) of the grid cells for an ego pose (x, y, yaw)."""
        w = to_world(grid.cell_centers(), pose)
        i = np.floor((w[..., 0] - self.x0) / self.res).astype(np.int64)
        j = np.floor((w[..., 1] - self.y0) / self.res).astype(np.int64)
        ok = (i >= 0) & (i < self.shape[0]) & (j >= 0) & (j < self.shape[1])
        out = np.zeros(ok.shape, np.uint8)
        out[ok] = self.img[i[ok], j[ok]]
        return out

    @staticmethod
    def sensor_maps(static: np.ndarray) -> dict:
        """Drivable and marking layers for the sensor's ground returns (where rays reach)."""
        return {"drivable": (static > 0).astype(np.float32),
                "marking": np.isin(static, (2, 3)).astype(np.float32)}


def aux_targets(grid: GridConfig, pose, agents: np.ndarray, static: np.ndarray, light_xy: list,
                true_ranges: np.ndarray) -> dict:
    """Stage-1 targets. ``agents`` (N, 7): x, y, yaw, length, width, vx, vy in world coordinates."""
    from drif.dataset import render_aux
    sem = np.where(static > 0, 1, 0).astype(np.int64)
    cc = grid.cell_centers()
    rows = np.zeros((0, 8), np.float32)
    if len(agents):
        c_ego = to_ego(agents[:, :2], pose)
        yaw = agents[:, 2] - pose[2]
        cs, sn = np.cos(pose[2]), np.sin(pose[2])
        v_ego = np.stack([agents[:, 5] * cs + agents[:, 6] * sn, -agents[:, 5] * sn + agents[:, 6] * cs], 1)
        rows = np.concatenate([np.ones((len(agents), 1)), c_ego, yaw[:, None], agents[:, 3:5], v_ego], 1)
    heat, reg = render_aux(rows, grid)          # the same renderer the label cache uses at load time
    for k in range(len(agents)):                # vehicle footprints (hidden ones too: ground truth)
        d = cc - c_ego[k]
        lon = d[..., 0] * np.cos(yaw[k]) + d[..., 1] * np.sin(yaw[k])
        lat = -d[..., 0] * np.sin(yaw[k]) + d[..., 1] * np.cos(yaw[k])
        sem[(np.abs(lon) <= agents[k, 3] / 2) & (np.abs(lat) <= agents[k, 4] / 2)] = 2
    for xy in light_xy:
        p = to_ego(np.asarray(xy)[None], pose)[0]
        r, c, ok = grid.index(p[None] + np.stack([np.zeros(9), np.linspace(-1.6, 1.6, 9)], 1))
        sem[r[ok], c[ok]] = 3
    return {"heatmap": heat, "boxes": reg, "semantic": sem, "range": true_ranges.astype(np.float32)}
