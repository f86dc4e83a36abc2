"""Open-loop recovery probe: move training frames sideways with drif.augment (no rotation) and
print the mean lateral position of the planned waypoints next to the (moved) expert targets.

    python results/recovery/probe_shift.py <label cache> <final.pt> [<final.pt> ...]

A planner that has learned to recover plans back towards the lane (the target's sign)."""
import os
import sys

sys.path[:0] = [os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)
import numpy as np  # noqa: E402
import torch  # noqa: E402

from drif.agents.drif_agent import DRiFAgent  # noqa: E402
from drif.augment import move_binary, move_points, source_cells  # noqa: E402
from drif.dataset import CachedFrames  # noqa: E402


def move_inputs(bev, ego, grid, dy):
    """The BEV and ego vector seen from ``dy`` metres to the side, as drif.augment moves them."""
    ego = np.array(ego, np.float32)
    ego[-2:] = move_points(ego[-2:], dy, 0.0)          # the navigation point is the ego vector's tail
    return move_binary(bev, source_cells(grid, dy, 0.0), grid, dy, 0.0), ego


def shifted(item, grid, dy):
    return *move_inputs(item["bev"], item["ego"], grid, dy), move_points(item["waypoints"], dy, 0.0)


def main(labels, *ckpts, n=400):
    torch.set_num_threads(2)
    ds = CachedFrames(labels, aux=False)
    items = [ds[int(k)] for k in np.random.default_rng(1).choice(len(ds), n, replace=False)]
    for ck in ckpts:
        agent = DRiFAgent(ck)
        print(ck)
        for dy in (-1.5, -0.75, 0.0, 0.75, 1.5):
            bev, ego, tgt = map(np.stack, zip(*(shifted(it, agent.sensor["grid"], dy) for it in items)))
            with torch.inference_mode():
                p = agent.model(torch.as_tensor(bev), torch.as_tensor(ego), outputs={"plan"})["waypoints"].numpy()
            print(f"  dy {dy:+.2f}: planned y wp1 {p[:, 1, 1].mean():+.2f} wp3 {p[:, 3, 1].mean():+.2f} "
                  f"wp7 {p[:, 7, 1].mean():+.2f} | target wp1 {tgt[:, 1, 1].mean():+.2f} wp3 {tgt[:, 3, 1].mean():+.2f} "
                  f"wp7 {tgt[:, 7, 1].mean():+.2f}")


if __name__ == "__main__":
    main(*sys.argv[1:])
