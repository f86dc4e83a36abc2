"""The agent interface (navsim style): ``act(obs, privileged) -> {"waypoints", "target_speed"}``.

``obs`` is what a learned model may see (sensor data, ego state, route command, navigation
point). ``privileged`` is the simulator's ground truth; only agents with ``privileged = True``
(the expert, the sanity rows) are handed it. Waypoints are (T, 2) in the ego frame, x forward
and y to the right, every 0.5 s; ``target_speed`` (m/s) is optional.
"""
from __future__ import annotations

import numpy as np


class Agent:
    name = "agent"
    privileged = False

    def reset(self, route: dict) -> None:
        pass

    def act(self, obs: dict, privileged=None) -> dict:
        raise NotImplementedError


class SanityStop(Agent):
    """Never moves."""
    name, privileged = "sanity_stop", False

    def act(self, obs, privileged=None):
        return {"waypoints": np.zeros((8, 2)), "target_speed": 0.0}


class SanityCruise(Agent):
    """Keeps its lane (the route's lane geometry) and its start speed; reacts to nothing."""
    name, privileged = "sanity_cruise", True

    def reset(self, route):
        self.v = None

    def act(self, obs, privileged=None):
        env = privileged
        ego = env.vehicle
        if self.v is None:
            self.v = max(float(ego.speed), 8.0)
        best, best_lat = None, np.inf
        for p in env.corridor.values():
            s, lat = p.project(ego.position[None])
            if -2 < s[0] < p.length and abs(lat[0]) < abs(best_lat):
                best, best_lat, best_s = p, lat[0], s[0]
        if best is None:
            best, best_s = env.ref, env.progress
        t = np.arange(1, 9) * 0.5
        xy, _ = best.at(best_s + self.v * t)
        return {"waypoints": env.to_ego(xy), "target_speed": self.v}
