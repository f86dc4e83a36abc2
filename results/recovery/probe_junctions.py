"""Junction probe: the expert drives junction routes of a suite; on every tick where the expert's
last waypoint is more than 1 m to the side, compare the side the expert goes to with the side the
checkpoint plans to (on the same frame) and with the side of the navigation point (25 m ahead
along the route), and the lateral offset of both plans at the same distance along the path (the
learned plan's length: its 8 waypoints span 3.2 s, the expert's 4 s, see README "Known defects").

    python results/recovery/probe_junctions.py <suite.json> <final.pt> [routes per type]
"""
import os
import sys

sys.path[:0] = [os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)
import numpy as np  # noqa: E402
import torch  # noqa: E402

from drif.agents.drif_agent import DRiFAgent  # noqa: E402
from drif.agents.expert import Expert  # noqa: E402
from drif.control import Controller  # noqa: E402
from drif.sim.env import DrifEnv  # noqa: E402
from drif.sim.routes import read_suite  # noqa: E402

JUNCTIONS = ("MinorRoadEntry", "RoundaboutYield", "SignalizedJunction", "StopSign")


def arc(wp) -> np.ndarray:
    """Arc length along the polyline from the ego through the waypoints."""
    poly = np.vstack([[0.0, 0.0], np.asarray(wp, float)])
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(poly, axis=0), axis=1))])


def lateral_at(wp, s) -> float:
    poly = np.vstack([[0.0, 0.0], np.asarray(wp, float)])
    return float(np.interp(s, arc(wp), poly[:, 1]))


def shadow_drive(agent, route, drive: str):
    """Drive ``route`` with the expert (``drive="expert"``) or the checkpoint (``"learned"``),
    asking the other for its plan on every state; yields (env, obs, learned plan, expert plan)."""
    expert = Expert()
    env = DrifEnv(config={"route": route, "sensor": agent.sensor})
    agent.reset(route)
    expert.reset(route)
    ctl, obs, done = Controller(), env.initial_obs, False
    while not done:
        learned = agent.act(obs)
        e = expert.act(obs, env.privileged())
        yield env, obs, learned["waypoints"], np.asarray(e["waypoints"], float)
        use = e if drive == "expert" else learned
        obs, _, done, _, _ = env.step(ctl(use["waypoints"], env.vehicle.speed, use.get("target_speed")))


def main(suite, ckpt, per_type=2):
    torch.set_num_threads(1)
    agent, routes = DRiFAgent(ckpt), read_suite(suite)
    for scen in JUNCTIONS:
        rows = []
        for route in [r for r in routes if r["scenario"] == scen][:int(per_type)]:
            for env, obs, plan, ew in shadow_drive(agent, route, "expert"):
                ey = float(ew[-1, 1])
                if abs(ey) > 1.0:
                    at = min(arc(plan)[-1], arc(ew)[-1])
                    rows.append((np.sign(ey), np.sign(plan[-1, 1]), np.sign(obs["nav_point"][1]),
                                 lateral_at(ew, at), lateral_at(plan, at)))
        a = np.array(rows)
        print(f"{scen:20s} ticks {len(a):4d}: planned side = expert's {np.mean(a[:, 1] == a[:, 0]):.2f}, "
              f"nav point's side = expert's {np.mean(a[:, 2] == a[:, 0]):.2f}, planned side = nav point's "
              f"{np.mean(a[:, 1] == a[:, 2]):.2f}; mean |y| at the same distance along the path: expert "
              f"{np.abs(a[:, 3]).mean():.2f} m, planned {np.abs(a[:, 4]).mean():.2f} m")


if __name__ == "__main__":
    main(*sys.argv[1:])
