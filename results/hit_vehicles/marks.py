"""How background vehicles come to be marked crashed under the benchmark's rule, counted over a
run's suite (a diagnostic: it changes no drive, and writes nothing but what it prints).

    python results/hit_vehicles/marks.py --seed 0          # a more_routes drif checkpoint
    python results/hit_vehicles/marks.py --agent expert

highway-env's ``Road.step`` marks two vehicles crashed when their boxes overlap, and also when they
would overlap within the next tick at their current velocities (it then shoves them apart, its
``impact``, and marks them at their next step), so a vehicle can be marked, and stop for good,
with no contact the benchmark ever sees. Per route this counts the vehicles marked, those among
them the ego never touched (no raw contact event with it), the ticks where the ego itself was
marked (overlap or shove) with no contact logged in that tick, and the routes where the ego was
shoved but no contact was logged at all (they score as collision-free).
"""
import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.agents.drif_agent import AgentFromCheckpoint  # noqa: E402
from drif.evaluate import parallel_map, run_route  # noqa: E402
from drif.run import agent_factory  # noqa: E402
from drif.sim.routes import read_suite  # noqa: E402


def instrument() -> None:
    """DrifEnv counts the marks each tick, after its own monitor, and adds them to the route log."""
    from drif.sim.env import DrifEnv
    if getattr(DrifEnv, "_marks_on", False):
        return
    monitor, route_log = DrifEnv._monitor, DrifEnv.route_log

    def counted(self) -> None:
        n_events = len(self.events)
        monitor(self)
        if not hasattr(self, "_marked"):
            self._marked, self._silent_ego = set(), 0
        self._marked |= {a.uid for a in self.traffic.actors if a.crashed}
        contact = any(e["type"] == "collision" for e in self.events[n_events:])
        self._silent_ego += bool(self.vehicle.crashed and not contact)

    def logged(self, *args, **kwargs) -> dict:
        log = route_log(self, *args, **kwargs)
        touched = {e.get("actor_id") for e in self.events if e["type"] == "collision"}
        marked = getattr(self, "_marked", set())
        log["marks"] = {"marked": len(marked), "untouched": len(marked - touched),
                        "silent_ego_ticks": getattr(self, "_silent_ego", 0)}
        return log

    DrifEnv._monitor, DrifEnv.route_log, DrifEnv._marks_on = counted, logged, True


class CountRoute:
    def __init__(self, ckpt: str | None):
        self.ckpt = ckpt

    def __call__(self, route: dict) -> dict:
        instrument()
        log = run_route(route, agent_factory("expert") if self.ckpt is None else AgentFromCheckpoint(self.ckpt))
        contact = any(e["type"] == "collision" for e in log["events"])
        return {"scenario": log["scenario_name"], "contact": contact,
                **log.get("marks", {"marked": 0, "untouched": 0, "silent_ego_ticks": 0})}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--agent", choices=("drif", "expert"), default="drif")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    if args.agent == "drif":
        src = os.path.join("results", "more_routes", "runs", "drif", f"seed_{args.seed}")
        ckpt = os.path.join(src, "checkpoints", "final.pt")
        if not os.path.exists(ckpt):
            sys.exit(f"{ckpt}: no checkpoint; this needs the machine that trained {src} (checkpoints are not committed)")
    else:
        src, ckpt = os.path.join("results", "runs", "expert", "seed_0"), None
    rows = parallel_map(CountRoute(ckpt), read_suite(os.path.join(src, "suite.json")), args.workers, True, "routes", "route")
    print(f"{args.agent} ({src}), {len(rows)} routes, under the benchmark's rule")
    print(f"{'scenario':20s} {'routes':>6s} {'marked':>7s} {'untouched':>9s} {'routes w/ untouched':>19s} "
          f"{'silent ego ticks':>16s} {'routes shoved, no contact':>25s}")
    for name in sorted({r["scenario"] for r in rows}) + ["all"]:
        sel = [r for r in rows if name in ("all", r["scenario"])]
        print(f"{name:20s} {len(sel):6d} {sum(r['marked'] for r in sel):7d} {sum(r['untouched'] for r in sel):9d} "
              f"{sum(r['untouched'] > 0 for r in sel):19d} {sum(r['silent_ego_ticks'] for r in sel):16d} "
              f"{sum(r['silent_ego_ticks'] > 0 and not r['contact'] for r in sel):25d}")


if __name__ == "__main__":
    main()
