"""Closed-loop recovery probe: drive the first RoundaboutYield route of a suite with a checkpoint;
at ticks 360, 380 and 400 (the straight after the roundabout, where the agents of this
experiment drive about 1 m off the lane centre) print the real lateral offset from the route,
the planned lateral waypoints on the real frame, and on the same frame shifted by drif.augment.

    python results/recovery/probe_offset.py <suite.json> <final.pt>
"""
import os
import sys

sys.path[:0] = [os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)
import torch  # noqa: E402

from drif.agents.drif_agent import DRiFAgent  # noqa: E402
from drif.control import Controller  # noqa: E402
from drif.sim.env import DrifEnv  # noqa: E402
from drif.sim.routes import read_suite  # noqa: E402
from probe_shift import move_inputs  # noqa: E402


def main(suite, ckpt, ticks=(360, 380, 400)):
    torch.set_num_threads(1)
    route = next(r for r in read_suite(suite) if r["scenario"] == "RoundaboutYield")
    agent = DRiFAgent(ckpt)
    grid = agent.sensor["grid"]
    env = DrifEnv(config={"route": route, "sensor": agent.sensor})
    agent.reset(route)
    ctl, obs, done, t = Controller(), env.initial_obs, False, 0
    while not done and t <= max(ticks):
        out = agent.act(obs)
        if t in ticks:
            _, lat = env.ref.project_window(env.vehicle.position[None], env.progress - 5, env.progress + 5)
            w = out["waypoints"]
            print(f"tick {t}: real offset {lat[0]:+.2f} m, nav point {obs['nav_point'].round(2)}; "
                  f"planned y wp1 {w[1, 1]:+.2f} wp3 {w[3, 1]:+.2f}")
            for dy in (-1.0, 1.0):
                bev, ego = move_inputs(obs["bev"], obs["ego_vec"], grid, dy)
                with torch.inference_mode():
                    w = agent.model(torch.as_tensor(bev[None]), torch.as_tensor(ego[None]), outputs={"plan"})["waypoints"][0]
                print(f"   the same frame moved by dy {dy:+.1f}: planned y wp1 {w[1, 1]:+.2f} wp3 {w[3, 1]:+.2f}")
        obs, _, done, _, _ = env.step(ctl(out["waypoints"], env.vehicle.speed, out.get("target_speed")))
        t += 1


if __name__ == "__main__":
    main(*sys.argv[1:])
