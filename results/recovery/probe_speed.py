"""Closed-loop probe: the learned agent drives junction routes of a suite; each tick the expert is
asked for its plan on the same state. Prints, by ego speed, how far the learned plan's lateral
offset is from the expert's at the same distance along the path, and how often it points to the
other side (where the expert's offset is over 0.3 m), on the ticks where the ego is still within
0.5 m of its route (so the expert's plan is not a way back from far off); and the share of ticks
with the ego that close to its route.

    python results/recovery/probe_speed.py <suite.json> <final.pt> [routes per type]
"""
import os
import sys

sys.path[:0] = [os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)
import numpy as np  # noqa: E402
import torch  # noqa: E402

from drif.agents.drif_agent import DRiFAgent  # noqa: E402
from drif.sim.routes import read_suite  # noqa: E402
from probe_junctions import JUNCTIONS, arc, lateral_at, shadow_drive  # noqa: E402


def main(suite, ckpt, per_type=1):
    torch.set_num_threads(1)
    agent, routes, rows = DRiFAgent(ckpt), read_suite(suite), []
    for scen in JUNCTIONS:
        for route in [r for r in routes if r["scenario"] == scen][:int(per_type)]:
            for env, obs, plan, ew in shadow_drive(agent, route, "learned"):
                at = min(arc(plan)[-1], arc(ew)[-1])
                _, lat = env.ref.project_window(env.vehicle.position[None], env.progress - 5, env.progress + 5)
                if at > 0.5:
                    ye, yl = lateral_at(ew, at), lateral_at(plan, at)
                    rows.append((env.vehicle.speed, abs(yl - ye), abs(ye) > 0.3 and np.sign(yl) != np.sign(ye),
                                 abs(lat[0]) < 0.5))
    a = np.array(rows, float)
    for lo, hi in ((0, 2), (2, 5), (5, 8), (8, 30)):
        b = (a[:, 0] >= lo) & (a[:, 0] < hi)
        s = b & (a[:, 3] > 0)
        line = f"speed {lo:2d}-{hi:2d} m/s: ticks {b.sum():5d}, within 0.5 m of the route {s.sum() / max(b.sum(), 1):.2f}"
        if s.any():
            line += (f"; there |learned - expert| lateral {a[s, 1].mean():.2f} m (median {np.median(a[s, 1]):.2f}), "
                     f"other side {a[s, 2].mean():.2f}")
        print(line)


if __name__ == "__main__":
    main(*sys.argv[1:])
