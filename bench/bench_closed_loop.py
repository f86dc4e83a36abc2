"""Where a closed-loop tick of a learned agent goes: a cProfile of a few suite routes driven by
a 4-frame DRiF model (random weights, so it mostly stands until the 60 s blocked timeout, the
most common slow case), split into the simulator's parts and the model.

    python bench/bench_closed_loop.py [--routes 5]

Prints ms per tick and the share of each part (cumulative time of its entry point; cProfile
inflates Python-heavy parts, so read the shares, not the absolute figures).
"""
import argparse
import cProfile
import json
import os
import pstats
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path[:0] = [os.path.join(ROOT, "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)
import torch  # noqa: E402


def parts() -> dict:
    """The entry point of each part -> its label (functions, so the profile is read by code object)."""
    from drif.control import Controller
    from drif.model import DRiFModel
    from drif.sensor import OnlineSensor
    from drif.sim.env import DrifEnv, DrifRoad
    from drif.sim.traffic import TrafficManager
    return {TrafficManager.decide: "background traffic decisions (TrafficManager.decide)",
            DrifRoad.step: "highway-env kinematics and collisions (DrifRoad.step)",
            OnlineSensor.__call__: "LiDAR-like sensor and BEV raster (OnlineSensor)",
            DRiFModel.forward: "model forward (planning head only)",
            DrifEnv._monitor: "infraction monitor (DrifEnv._monitor)",
            Controller.__call__: "PID controller"}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--routes", type=int, default=5)
    a = ap.parse_args()
    from hydra import compose, initialize_config_dir
    from drif.agents.drif_agent import AgentFromCheckpoint
    from drif.evaluate import run_route
    from drif.pipeline import _meta, build_model
    from drif.run import CONF_DIR
    from drif.sim.routes import make_suite
    torch.set_num_threads(1)                              # as in the evaluation workers
    with initialize_config_dir(config_dir=os.path.abspath(CONF_DIR), version_base="1.3"):
        cfg = compose(config_name="config", overrides=["+ablation=drif"])
    from drif.sensor import SensorConfig, n_channels
    in_ch = n_channels(SensorConfig(frames=int(cfg.data.frames)))
    model, mc = build_model(cfg, in_ch)
    tmp = tempfile.mkdtemp()
    torch.save({"model": model.state_dict()}, os.path.join(tmp, "final.pt"))
    with open(os.path.join(tmp, "config.json"), "w") as f:
        json.dump({"config": _meta(cfg, in_ch, mc, {}), "digest": "bench"}, f)
    suite = make_suite(int(cfg.bench.seed), 220)
    routes = [suite[k] for k in range(0, 220, max(1, 220 // a.routes))][: a.routes]
    prof = cProfile.Profile()
    ticks, t = 0, time.perf_counter()
    prof.enable()
    for r in routes:
        log = run_route(r, AgentFromCheckpoint(os.path.join(tmp, "final.pt")))
        ticks += int(round(log["duration_game"] / 0.1))
    prof.disable()
    wall = time.perf_counter() - t
    st = pstats.Stats(prof).stats
    total = sum(v[2] for v in st.values())                  # total internal time
    print(f"{len(routes)} routes, {ticks} ticks, {1e3 * wall / ticks:.1f} ms per tick (under cProfile)")
    covered = 0.0
    for fn, label in parts().items():
        c = fn.__code__
        cum = st.get((c.co_filename, c.co_firstlineno, c.co_name), (0, 0, 0, 0.0))[3]
        covered += cum
        print(f"  {100 * cum / total:5.1f} %  {label}")
    print(f"  {100 * (total - covered) / total:5.1f} %  the rest (route set-up, observation assembly, logging)")


if __name__ == "__main__":
    main()
