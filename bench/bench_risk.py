"""Risk-label generator throughput: frames/s on one core at 300 candidates and 1,000 pairs.

    python bench/bench_risk.py [--agents 15] [--frames 300]

Target (issue): at least 500 frames/s per core. Prints the median of 5 repeats.
"""
import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src"))
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)
import numpy as np  # noqa: E402
from drif.risk import RiskConfig, risk_labels  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--agents", type=int, default=15)
    ap.add_argument("--frames", type=int, default=300)
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    cfg = RiskConfig()
    t = np.asarray(cfg.times)
    frames = []
    for _ in range(a.frames):
        x0 = rng.uniform(-10, 60, a.agents)
        y0 = rng.choice([-3.6, 0.0, 3.6], a.agents)
        v = rng.uniform(0, 20, a.agents)
        ag = np.stack([x0[:, None] + v[:, None] * t, np.repeat(y0[:, None], len(t), 1), np.zeros((a.agents, len(t)))], -1)
        ego = np.stack([12 * t, np.zeros_like(t), np.zeros_like(t)], 1)
        lanes = [np.stack([np.linspace(-16, 64, 81), np.full(81, y)], 1) for y in (-3.6, 0.0, 3.6)]
        frames.append((ego, ag, np.tile([5.0, 2.0], (a.agents, 1)), lanes))
    rates = []
    for _ in range(5):
        t0 = time.perf_counter()
        for ego, ag, sz, lanes in frames:
            risk_labels(ego, ag, sz, lanes, cfg=cfg, rng=rng)
        rates.append(len(frames) / (time.perf_counter() - t0))
    print(f"risk labels: {statistics.median(rates):.0f} frames/s (median of 5; {a.agents} agents, "
          f"{cfg.n_candidates} candidates, {cfg.n_pairs} pairs, T={len(t)}; target >= 500)")


if __name__ == "__main__":
    main()
