"""What a closed-loop tick costs with each checkpoint: the agent's share and the simulator's.

    python bench/bench_agent_cost.py A/final.pt B/final.pt --routes 6 --repeats 3

Drives the same routes of the bench-seed suite with each checkpoint in turn (alternating, one
process, one torch thread) and prints, per checkpoint, the median over repeats of the wall time
per simulated tick, split into the agent's ``act`` and the rest (environment, sensor,
controller). Agents that drive differently meet different traffic, so the rest differs too;
the agent's own cost per tick is the comparable figure. Run it on an otherwise idle machine or
read the ratios only.
"""
import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src"))
import drif  # noqa: E402,F401  (first: it pins numpy's and MKL's kernels before torch loads them)


class Timed:
    """An agent factory whose agents add their ``act`` time to a shared counter."""

    def __init__(self, factory, counter):
        self.factory, self.counter = factory, counter

    def __call__(self):
        agent = self.factory()
        act = agent.act

        def timed(obs, privileged=None):
            t = time.perf_counter()
            out = act(obs, privileged)
            self.counter["act"] += time.perf_counter() - t
            self.counter["ticks"] += 1
            return out
        agent.act = timed
        return agent


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("checkpoints", nargs="+")
    ap.add_argument("--routes", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    import torch
    torch.set_num_threads(1)
    from drif.agents.drif_agent import AgentFromCheckpoint
    from drif.evaluate import run_route
    from drif.sim.routes import make_suite
    suite = make_suite(2024, 220)
    ids = [int(round(k * (len(suite) - 1) / max(a.routes - 1, 1))) for k in range(a.routes)]   # spread over the types
    res = {ck: [] for ck in a.checkpoints}
    for ck in a.checkpoints:                                       # warm-up: imports, first calls
        run_route(suite[ids[0]], AgentFromCheckpoint(ck))
    for _ in range(a.repeats):
        for ck in a.checkpoints:
            c = {"act": 0.0, "ticks": 0}
            t = time.perf_counter()
            for k in ids:
                run_route(suite[k], Timed(AgentFromCheckpoint(ck), c))
            wall = time.perf_counter() - t
            res[ck].append((wall / c["ticks"] * 1e3, c["act"] / c["ticks"] * 1e3, c["ticks"]))
    print(f"routes {ids}, {a.repeats} repeats; medians per simulated tick")
    print(f"{'checkpoint':60s} {'ticks':>6s} {'ms/tick':>8s} {'act ms':>7s} {'rest ms':>8s}")
    for ck, rows in res.items():
        tot = statistics.median(r[0] for r in rows)
        act = statistics.median(r[1] for r in rows)
        print(f"{ck[-60:]:60s} {rows[0][2]:6d} {tot:8.2f} {act:7.2f} {tot - act:8.2f}")


if __name__ == "__main__":
    main()
