"""Synthetic training items in the label-cache format (for model tests and the loader bench)."""
import numpy as np

from drif.sensor import GridConfig


def items(n: int, in_ch: int, grid: GridConfig | None = None, seed: int = 0) -> list[dict]:
    g = grid or GridConfig(res=2.0)
    h, w = g.shape
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        bev = (rng.random((in_ch, h, w)) < 0.1).astype(np.float32)
        wp = np.cumsum(np.stack([rng.uniform(2, 6, 8), rng.normal(0, 0.2, 8)], 1), 0).astype(np.float32)
        heat = np.zeros((h, w), np.float32)
        heat[rng.integers(h), rng.integers(w)] = 1.0
        out.append({
            "bev": bev, "ego": rng.normal(0, 1, 11).astype(np.float32), "waypoints": wp,
            "waypoints_valid": np.ones(8, np.float32), "target_speed": np.float32(rng.uniform(0, 10)),
            "static": rng.integers(0, 5, (h, w)).astype(np.int64),
            "aux": {"heatmap": heat, "boxes": np.zeros((6, h, w), np.float32),
                    "semantic": rng.integers(0, 4, (h, w)).astype(np.int64), "range": rng.uniform(0, 70, 360).astype(np.float32)},
            "risk_points": np.stack([rng.uniform(g.x_min, g.x_max, 300), rng.uniform(g.y_min, g.y_max, 300)], 1).astype(np.float32),
            "risk_pairs": rng.integers(0, 300, (1000, 2)).astype(np.int64),
            "risk_labels": rng.integers(-1, 2, 1000).astype(np.int64), "risk_scalar": rng.random(300).astype(np.float32),
            "path": np.stack([np.arange(1, 21, dtype=np.float32), rng.normal(0, 0.2, 20).astype(np.float32)], 1),
            "path_valid": np.ones(20, np.float32),
        })
    return out


def route_frames(route: dict, arrays: dict):
    """``drif.dataset.RouteFrames`` of one route from ``collect_route(...)["arrays"]``, as if it
    were the only route of a shard."""
    from drif.dataset import RouteFrames
    arrays = dict(arrays, routes=[route])
    for k, c in (("frames_per_route", "t"), ("agents_per_route", "agents"), ("objects_per_route", "objects")):
        arrays[k] = np.array([len(arrays[c])])
    return RouteFrames(arrays, 0)
