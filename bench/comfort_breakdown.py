"""Why is a row's Comfort low? For each 20-sample segment of the routes' traces, which of
Bench2Drive's six smoothness bounds fails (drif.scoring.route_comfort's checks), pooled over
the routes; and Comfort with the yaw rate in rad/s (Bench2Drive compares a deg/s rate against
a bound meant for rad/s, a quirk drif keeps in the metric).

    python bench/comfort_breakdown.py --run results/runs/drif/seed_0      # its cached evaluation
    python bench/comfort_breakdown.py --expert --routes 22                 # drives the expert

``--run`` reads the run's evaluation logs from ``cache/eval/<key>/logs.json`` (not committed:
the run must have been evaluated in this checkout); ``--routes`` takes every k-th route of the
suite. Prints one line per bound: % of segments outside it.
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

CHECKS = ("lon accel", "lat accel", "jerk magnitude", "lon jerk", "yaw accel", "yaw rate")


def segment_checks(trace: dict, unit: str = "deg") -> list[list[bool]]:
    """Per segment, whether each of the six bounds holds (the arithmetic of route_comfort)."""
    speed, yaw = np.asarray(trace["speed"], float), np.asarray(trace["yaw"], float)
    t = np.asarray(trace["t"], float)
    n = len(speed)
    if n < S.COMFORT_POLY_ORDER + 1:
        return []
    steps = np.diff(t)
    delta = float(np.median(steps[steps > 0])) if (steps > 0).any() else S.COMFORT_TIME_INTERVAL
    fwd = np.column_stack([np.cos(yaw), np.sin(yaw)])
    right = np.column_stack([-np.sin(yaw), np.cos(yaw)])
    acc = S._backward_diff(speed[:, None] * fwd, t)
    yaw_rate = S._backward_diff(np.unwrap(yaw), t)
    if unit == "deg":
        yaw_rate = np.degrees(yaw_rate)
    seg = S.COMFORT_SEGMENT
    slices = [slice(0, n)] if n <= seg else [slice(s, s + seg) for s in range(0, n - seg + 1, seg)]
    out = []
    b = S.COMFORT_BOUNDS
    for sl in slices:
        a, yr, f, r = acc[sl], yaw_rate[sl], fwd[sl], right[sl]
        w = min(S.COMFORT_WINDOW, len(a))
        o = S.COMFORT_POLY_ORDER
        yaw_s = S._savgol(S._phase_unwrap(yr), w, o)
        lon = S._savgol(np.einsum("ij,ij->i", a, f), w, o)
        lat = S._savgol(np.einsum("ij,ij->i", a, r), w, o)
        mag = S._savgol(np.hypot(a[:, 0], a[:, 1]), w, o)
        sigs = ((lon, b["min_lon_accel"], b["max_lon_accel"]), (lat, -b["max_abs_lat_accel"], b["max_abs_lat_accel"]),
                (S._savgol(mag, w, o, deriv=1, delta=delta), -b["max_abs_mag_jerk"], b["max_abs_mag_jerk"]),
                (S._savgol(lon, w, o, deriv=1, delta=delta), -b["max_abs_lon_jerk"], b["max_abs_lon_jerk"]),
                (yaw_s, -b["max_abs_yaw_accel"], b["max_abs_yaw_accel"]),
                (yaw_s, -b["max_abs_yaw_rate"], b["max_abs_yaw_rate"]))
        out.append([bool(np.all((s > lo) & (s < hi))) for s, lo, hi in sigs])
    return out


def report(traces: list[dict], label: str) -> None:
    segs = [c for tr in traces for c in segment_checks(tr)]
    for tr in traces:                         # the breakdown is the metric's own arithmetic
        c, m = segment_checks(tr), S.route_comfort(tr)
        assert m is None or abs(100.0 * np.mean([all(x) for x in c]) - m) < 1e-9, (m, c)
    both = [S.route_comfort(tr) for tr in traces]
    rad = [S.route_comfort(tr, yaw_rate_unit="rad") for tr in traces]
    ok = np.array(segs)
    print(f"{label}: {len(traces)} routes, {len(segs)} segments; Comfort {np.nanmean([v for v in both if v is not None]):.2f}, "
          f"with the yaw rate in rad/s {np.nanmean([v for v in rad if v is not None]):.2f}")
    for k, name in enumerate(CHECKS):
        print(f"  {100 * (1 - ok[:, k].mean()):5.1f} % of segments outside the {name} bound")
    print(f"  {100 * (1 - ok.all(axis=1).mean()):5.1f} % outside any (the metric's failures)")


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
        report([lg["trace"] for lg in logs[::every][: a.routes]], a.run)
    if a.expert:
        from drif.agents.expert import Expert
        from drif.evaluate import evaluate
        from drif.sim.routes import make_suite
        suite = make_suite(2024, 220)
        routes = suite[:: max(1, len(suite) // a.routes)][: a.routes]
        logs = evaluate(routes, Expert, workers=2, progress=False)
        report([lg["trace"] for lg in logs], "expert")


if __name__ == "__main__":
    main()
