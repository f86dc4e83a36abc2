"""Re-evaluate `drif` checkpoints, or the expert, with background vehicles that keep their
controller after the ego hits them (``--rule drive_on``), or under the benchmark's own rule
(``--rule stop``: a hit vehicle brakes to a standstill for good, highway-env's ``Vehicle.clip_actions``).

    python results/hit_vehicles/drive.py --rule stop --scenario HardBrake --seeds 0 --check
    python results/hit_vehicles/drive.py --rule drive_on --seeds 0,1,2,3
    python results/hit_vehicles/drive.py --agent expert --rule drive_on --seeds 0

The agents and suites are those of ``--runs`` (default ``results/more_routes/runs/drif`` for `drif`:
``seed_<s>/checkpoints/final.pt``, whose digest must be the one its ``run.json`` evaluated, and
``seed_<s>/suite.json``; ``results/runs/expert`` for the expert). ``--check`` compares each route's
record with the run's committed ``route_records.json``, all but the wall time, and exits non-zero
on the first that differs; it writes nothing. Otherwise each seed's records go to
``runs/<agent>_<rule>/seed_<s>/`` here (``route_records.json``, ``routes.csv``, ``metrics.json``,
then ``run.json`` last); a seed whose ``run.json`` exists is skipped.
"""
import argparse
import hashlib
import json
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path[:0] = [os.path.join(ROOT, "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif import scoring  # noqa: E402
from drif.agents.drif_agent import AgentFromCheckpoint  # noqa: E402
from drif.evaluate import parallel_map, run_route  # noqa: E402
from drif.report import driven  # noqa: E402
from drif.run import _atomic_text, agent_factory, cpu_level, git_sha  # noqa: E402
from drif.sim.routes import read_suite  # noqa: E402

RULES = ("stop", "drive_on")


def drive_on() -> None:
    """Background vehicles ignore their crashed mark, as the ego does (``EgoVehicle``)."""
    from highway_env.vehicle.kinematics import Vehicle

    from drif.sim.traffic import Actor

    def clip_actions(self) -> None:
        self.crashed = False
        Vehicle.clip_actions(self)

    Actor.clip_actions = clip_actions


class DriveRoute:
    """Picklable: one route with a fresh agent (from ``ckpt``, or the expert if None) under
    ``rule`` (set in the worker process)."""

    def __init__(self, ckpt: str | None, rule: str):
        self.ckpt, self.rule = ckpt, rule

    def __call__(self, route: dict) -> dict:
        if self.rule == "drive_on":
            drive_on()
        return run_route(route, agent_factory("expert") if self.ckpt is None else AgentFromCheckpoint(self.ckpt))


def records(folder: str) -> dict:
    """route_id -> record of ``folder``'s route_records.json, wall time left out."""
    with open(os.path.join(folder, "route_records.json")) as f:
        recs = json.load(f)["_checkpoint"]["records"]
    return {r["route_id"]: driven(r) for r in recs}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rule", choices=RULES, required=True)
    ap.add_argument("--agent", choices=("drif", "expert"), default="drif")
    ap.add_argument("--seeds", default="0,1,2,3")
    ap.add_argument("--runs", default=None, help="default: results/more_routes/runs/drif, results/runs/expert")
    ap.add_argument("--scenario", default=None, help="only the routes of this scenario type")
    ap.add_argument("--check", action="store_true", help="compare with the committed evaluation; write nothing")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    runs = args.runs or os.path.join("results", *(("more_routes", "runs", "drif") if args.agent == "drif" else ("runs", "expert")))
    for seed in [int(s) for s in args.seeds.split(",")]:
        src = os.path.join(runs, f"seed_{seed}")
        ckpt = digest = None
        if args.agent == "drif":
            ckpt = os.path.join(src, "checkpoints", "final.pt")
            if not os.path.exists(ckpt):
                sys.exit(f"{ckpt}: no checkpoint; this needs the machine that trained {src} (checkpoints are not committed)")
            with open(os.path.join(src, "run.json")) as f:
                evaluated = json.load(f)["provenance"]["checkpoint_sha256"]["stage2"]
            with open(ckpt, "rb") as f:
                digest = hashlib.sha256(f.read()).hexdigest()[:16]
            if digest != evaluated:
                sys.exit(f"{ckpt}: sha256 {digest} is not the {evaluated} its run.json evaluated; retrain it with the run's command")
        routes = read_suite(os.path.join(src, "suite.json"))
        if args.scenario:
            routes = [r for r in routes if r["scenario"] == args.scenario]
            if not routes:
                sys.exit(f"--scenario {args.scenario}: no route of that type in {src}/suite.json")
        out = os.path.join(HERE, "runs", f"{args.agent}_{args.rule}", f"seed_{seed}")
        if not args.check and os.path.exists(os.path.join(out, "run.json")):
            print(f"seed {seed}: {out}/run.json exists; skipped")
            continue
        t0 = time.time()
        logs = parallel_map(DriveRoute(ckpt, args.rule), routes, args.workers, True, f"seed {seed} {args.rule}", "route")
        wall = round(time.time() - t0, 1)
        if args.check:
            with tempfile.TemporaryDirectory() as tmp:
                scoring.write_outputs(tmp, logs)
                now = records(tmp)
            committed = records(src)
            for rid, rec in now.items():
                if rec != committed[rid]:
                    sys.exit(f"seed {seed}: the record of {rid} differs from {src}/route_records.json")
            print(f"seed {seed}: {len(now)} route records identical to {src}/route_records.json ({wall} s)")
            continue
        os.makedirs(out, exist_ok=True)
        metrics = scoring.write_outputs(out, logs)
        summary = {"name": f"{args.agent}_{args.rule}", "seed": seed, "metrics": metrics,
                   "provenance": {"git_sha": git_sha(), "cpu": cpu_level(), "rule": args.rule,
                                  "agent": args.agent, "checkpoint": ckpt, "checkpoint_sha256": digest,
                                  "command": " ".join(["python", "results/hit_vehicles/drive.py"] + sys.argv[1:]),
                                  "n_routes": len(routes), "wall_time_s": {"eval": wall}}}
        _atomic_text(os.path.join(out, "run.json"), json.dumps(scoring._json_safe(summary), indent=1))
        print(f"seed {seed}: DS {metrics['DS']:.2f}  SR {metrics['SR']:.2f}  CRoute {metrics['CRoute']:.2f}  ({wall} s)")


if __name__ == "__main__":
    main()
