"""The closed-loop feature builder sees what the training frames show: driving a route with the
online sensor attached and rebuilding the same ticks from the logged frames gives the same
ego vector and, up to the sensor noise (drawn from different streams), the same BEV."""
import numpy as np

import drif.collect as C
import synthetic
import drif.evaluate as ev
from drif.agents.expert import Expert
from drif.dataset import FrameConfig, build_frame
from drif.sensor import GridConfig, SensorConfig
from drif.sim.routes import make_suite


def test_online_sensor_matches_the_training_features(monkeypatch):
    grid, sc = GridConfig(res=1.0), SensorConfig(frames=4)
    route = next(r for r in make_suite(2024, 28, split="train") if r["scenario"] == "SlowTruck")
    online = []

    class Sensing(Expert):
        sensor = {"grid": grid, "sensor": sc, "stride": 2, "seed": 0}
    real = ev.run_route

    def run_route(r, make_agent, on_tick=None):
        def tick(env, obs, out):
            online.append((obs["bev"], obs["ego_vec"]))
            on_tick(env, obs, out)
        return real(r, Sensing, on_tick=tick)
    monkeypatch.setattr(ev, "run_route", run_route)
    fr = synthetic.route_frames(route, C.collect_route(route, C.CollectConfig(n_routes=1, stride=2))["arrays"])
    fc = FrameConfig(grid=grid, sensor=sc)
    agree = []
    for i in range(3, fr.n, 7):
        x = build_frame(fr, i, fc, with_targets=False)
        bev, ego = online[2 * i]                   # logged every 2nd tick
        assert np.array_equal(x["ego"], ego)
        assert x["bev"].shape == bev.shape and x["bev"][:4].sum() > 0
        agree.append([_near_share(bev[c] > 0.5, x["bev"][c] > 0.5) for c in range(len(bev))])
    # per channel, the share of online cells with a training cell within one cell: >= 0.97 here;
    # a history at the wrong stride reads about 0.15 on the oldest sweep
    assert np.mean(agree, 0).min() > 0.9, np.round(np.mean(agree, 0), 3)


def _near_share(a: np.ndarray, b: np.ndarray) -> float:
    """Share of the set cells of ``a`` that have a set cell of ``b`` among their 8 neighbours or themselves."""
    if not a.any():
        return 1.0 if not b.any() else 0.0
    p = np.pad(b, 1)
    near = np.zeros_like(a)
    for dr in (0, 1, 2):
        for dc in (0, 1, 2):
            near |= p[dr:dr + a.shape[0], dc:dc + a.shape[1]]
    return float((a & near).sum() / a.sum())
