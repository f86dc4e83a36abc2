"""Why is a row's Comfort low? For each 20-sample segment of the routes' traces, which of
Bench2Drive's six smoothness bounds fails, pooled over the routes
(drif.scoring.route_comfort_segments, the metric's own checks); and Comfort with the yaw rate
in rad/s (Bench2Drive compares a deg/s rate against a bound meant for rad/s, a quirk drif keeps
in the metric).

    python bench/comfort_breakdown.py --run results/runs/drif/seed_0      # its cached evaluation
    python bench/comfort_breakdown.py --expert --routes 22                 # drives the expert

``--run`` reads the run's evaluation logs from ``cache/eval/<key>/logs.json`` (not committed:
the run must have been evaluated in this checkout); ``--routes`` takes every k-th route of the
suite. Prints one line per bound: % of segments outside it, then what the segments outside the
longitudinal-jerk bound hold, each counted under the first that applies: a hard brake (an
applied deceleration over 4 m/s^2, the comfort limits' bypass), a standstill, a collision within
0.5 s, or none of these (the control itself).
"""
import argparse
import json
import os
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path[:0] = [os.path.join(ROOT, "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's kernels)
import numpy as np  # noqa: E402

from drif import scoring as S  # noqa: E402


def report(traces: list[dict], per_trace: list[list], label: str) -> None:
    """``per_trace``: each trace's route_comfort_segments (the metric's own checks), [] for none."""
    segs = [c for tr_segs in per_trace for c in tr_segs]
    both = [S.comfort_of_segments(tr_segs) for tr_segs in per_trace if tr_segs]     # route_comfort, from per_trace
    rad = [S.route_comfort(tr, yaw_rate_unit="rad") for tr in traces]
    ok = np.array(segs)
    print(f"{label}: {len(traces)} routes, {len(segs)} segments; Comfort {np.nanmean(both):.2f}, "
          f"with the yaw rate in rad/s {np.nanmean([v for v in rad if v is not None]):.2f}")
    for k, name in enumerate(S.COMFORT_CHECKS):
        print(f"  {100 * (1 - ok[:, k].mean()):5.1f} % of segments outside the {name} bound")
    print(f"  {100 * (1 - ok.all(axis=1).mean()):5.1f} % outside any (the metric's failures)")
    standing = np.array([st for tr, tr_segs in zip(traces, per_trace) for st in standing_segments(tr, len(tr_segs))])
    print(f"  {100 * standing.mean():5.1f} % of segments standing still throughout (under 0.1 m/s), "
          f"{sum(len(tr['speed']) for tr in traces) / 10:.0f} s in all; Comfort over the other segments, pooled: "
          f"{100 * ok[~standing].all(axis=1).mean():.2f}")


def standing_segments(trace: dict, n_segments: int) -> list[bool]:
    """For each of the trace's ``n_segments`` scored segments (20 samples from the start; a
    shorter trace is one): whether the ego stood (< 0.1 m/s) throughout."""
    v, n = np.asarray(trace["speed"], float), S.COMFORT_SEGMENT
    return [bool(v[k * n:(k + 1) * n].max() < 0.1) for k in range(n_segments)]


def jerk_causes(logs: list[dict], per_trace: list[list], label: str) -> None:
    """What each segment outside the longitudinal-jerk bound holds (``per_trace``: as for report)."""
    jerk = S.COMFORT_CHECKS.index("lon jerk")
    causes = dict.fromkeys(("hard brake", "standstill", "collision", "none of these"), 0)
    for lg, segs in zip(logs, per_trace):
        tr = lg["trace"]
        v, t = np.asarray(tr["speed"], float), np.asarray(tr["t"], float)
        acc = np.concatenate([[0.0], np.diff(v) / np.maximum(np.diff(t), 1e-9)])    # the applied acceleration
        hits = [e["t"] for e in lg["events"] if "collision" in e["type"]]
        for k, seg in enumerate(segs):
            if seg[jerk]:
                continue
            sl = slice(k * S.COMFORT_SEGMENT, (k + 1) * S.COMFORT_SEGMENT)
            if acc[sl].min() < -4.0:
                causes["hard brake"] += 1
            elif v[sl].min() < 0.1:
                causes["standstill"] += 1
            elif any(t[sl][0] - 0.5 <= h <= t[sl][-1] + 0.5 for h in hits):
                causes["collision"] += 1
            else:
                causes["none of these"] += 1
    n = sum(causes.values())
    print(f"{label}: {n} segments outside the lon jerk bound hold " + ", ".join(f"{c}: {k}" for c, k in causes.items()))


def breakdown(logs: list[dict], label: str) -> None:
    traces = [lg["trace"] for lg in logs]
    per_trace = [S.route_comfort_segments(tr) or [] for tr in traces]      # once per trace, for both
    report(traces, per_trace, label)
    jerk_causes(logs, per_trace, label)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--run", help="a run folder whose evaluation is in cache/eval/")
    ap.add_argument("--expert", action="store_true", help="drive the expert instead")
    ap.add_argument("--routes", type=int, default=22)
    ap.add_argument("--cache", default="cache")
    a = ap.parse_args()
    if a.run:
        with open(os.path.join(a.run, "run.json")) as f:
            key = json.load(f)["provenance"]["evaluation"]["key"]
        path = os.path.join(a.cache, "eval", key, "logs.json")
        if not os.path.exists(path):
            raise SystemExit(f"comfort_breakdown: {path} not found; evaluate the run in this checkout first "
                             "(python -m drif.run ... with its command)")
        with open(path) as f:
            logs = json.load(f)
        every = max(1, len(logs) // a.routes)
        breakdown(logs[::every][: a.routes], a.run)
    if a.expert:
        from drif.agents.expert import Expert
        from drif.evaluate import evaluate
        from drif.sim.routes import make_suite
        suite = make_suite(2024, 220)
        routes = suite[:: max(1, len(suite) // a.routes)][: a.routes]
        logs = evaluate(routes, Expert, workers=2, progress=False)
        breakdown(logs, "expert")


if __name__ == "__main__":
    main()
