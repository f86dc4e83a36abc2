"""TF++'s creep controller: fires after the stuck time, creeps for its duration, never with a
LiDAR return just ahead, and leaves the plan alone otherwise; absent, it changes no key."""
import numpy as np

from drif.agents.drif_agent import Creep
from drif.run import eval_key
from drif.sensor import GridConfig

GRID = GridConfig(res=1.0)
CFG = {"stuck_s": 2.0, "creep_s": 0.5, "speed": 2.0, "box_ahead_m": 8.0, "box_half_width_m": 1.6}


def _obs(speed, blocked=False):
    bev = np.zeros((7, *GRID.shape), np.float32)
    if blocked:
        r, c, _ = GRID.index(np.array([[5.0, 0.3]]))
        bev[3, r[0], c[0]] = 1.0                      # a return 5 m ahead in the current sweep (frames=4)
    ego = np.zeros(11, np.float32)
    ego[0] = speed
    return {"bev": bev, "ego_vec": ego}


STAND = {"waypoints": np.zeros((8, 2)), "target_speed": 0.0}


def test_creeps_after_the_stuck_time_for_its_duration():
    c = Creep(CFG, GRID, frames=4)
    outs = [c(_obs(0.0), STAND) for _ in range(30)]
    speeds = [o["target_speed"] for o in outs]
    assert speeds[:19] == [0.0] * 19                  # 20 ticks = 2 s of standing first
    assert speeds[19:24] == [2.0] * 5                 # then 0.5 s of creep
    assert outs[20]["waypoints"][0, 0] > 0 and np.allclose(outs[20]["waypoints"][:, 1], 0)   # straight ahead
    assert c.fired >= 1
    c.reset()
    assert c.fired == 0 and c(_obs(0.0), STAND) is STAND


def test_never_creeps_into_something_and_leaves_a_moving_plan_alone():
    c = Creep(CFG, GRID, frames=4)
    assert all(c(_obs(0.0, blocked=True), STAND)["target_speed"] == 0.0 for _ in range(60)) and c.fired == 0
    moving = {"waypoints": np.cumsum(np.full((8, 2), [3.0, 0.0]), 0), "target_speed": 6.0}
    c2 = Creep(CFG, GRID, frames=4)
    assert all(c2(_obs(6.0), moving) is moving for _ in range(60))


def test_agent_options_enter_the_evaluation_key_only_when_set():
    routes = [{"id": 1}]
    assert eval_key(routes, "drif", None) == eval_key(routes, "drif", None, None)
    assert eval_key(routes, "drif", None, {"creep": CFG}) != eval_key(routes, "drif", None)
