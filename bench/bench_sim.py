"""Simulator speed: raw env.step rate per scenario type against the full harness loop
(expert + shared controller + env.step), and the suite's wall time on 1 and 2 workers.

    python bench/bench_sim.py                 # per-scenario rates + the 220-route suite on 1 and 2 workers
    python bench/bench_sim.py --routes 28     # a smaller suite for a quick look

Prints figures; asserts nothing. Rates are medians over 3 repeats measured in this one run.
"""
import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src"))
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)
import numpy as np  # noqa: E402

from drif.agents.expert import Expert  # noqa: E402
from drif.control import Controller  # noqa: E402
from drif.evaluate import evaluate  # noqa: E402
from drif.sim.env import DrifEnv  # noqa: E402
from drif.sim.routes import make_suite, smoke_suite  # noqa: E402


def raw_rate(route, ticks):
    env = DrifEnv(config={"route": route})
    a = np.array([0.0, 0.0], np.float32)       # highway-env action only: no agent, no controller
    t = time.perf_counter()
    n = 0
    while n < ticks and env.ended is None:
        env.step(a)
        n += 1
    return n / (time.perf_counter() - t)


def harness_rate(route, ticks):
    env = DrifEnv(config={"route": route})
    agent, ctl = Expert(), Controller()
    agent.reset(route)
    obs = env.observe()
    t = time.perf_counter()
    n = 0
    while n < ticks and env.ended is None:
        out = agent.act(obs, env.privileged())
        obs, *_ = env.step(ctl(out["waypoints"], env.vehicle.speed, out["target_speed"]))
        n += 1
    return n / (time.perf_counter() - t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ticks", type=int, default=200)
    ap.add_argument("--routes", type=int, default=220)
    ap.add_argument("--skip-suite", action="store_true")
    args = ap.parse_args()
    print(f"{'scenario':20s} {'raw steps/s':>12s} {'harness steps/s':>16s} {'overhead x':>11s}")
    ratios = []
    for r in smoke_suite():
        raw = statistics.median(raw_rate(r, args.ticks) for _ in range(3))
        har = statistics.median(harness_rate(r, args.ticks) for _ in range(3))
        ratios.append(raw / har)
        print(f"{r['scenario']:20s} {raw:12.0f} {har:16.0f} {raw / har:11.2f}")
    print(f"median overhead (raw rate / harness rate): {statistics.median(ratios):.2f}x")
    if args.skip_suite:
        return
    routes = make_suite(2024, args.routes)
    walls = {}
    for w in (1, 2):
        t = time.perf_counter()
        evaluate(routes, Expert, workers=w, progress=False)
        walls[w] = time.perf_counter() - t
        print(f"suite of {len(routes)} routes, expert, {w} worker(s): {walls[w]:.0f} s")
    print(f"speed-up 2 vs 1 workers: {walls[1] / walls[2]:.2f}x")


if __name__ == "__main__":
    main()
