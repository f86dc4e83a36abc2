"""One route driven by the same checkpoint with the comfort limits off and on: speed, applied
acceleration and yaw rate against Bench2Drive's bounds (results/comfort/trace.png).

    python results/comfort/trace.py [--row drif] [--seed 0] [--route ROUTE_ID] [--cache cache/sweep_narrow_heads]

Reads both evaluations' route logs from the cache they were evaluated into (not committed: the
runs must have been evaluated in this checkout, as README.md's commands do). Without --route it
takes the route whose Comfort rose most among those both runs completed (99 % or more of the
route), each in 30 s or more.
"""
import argparse
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drif.scoring import COMFORT_BOUNDS, route_comfort  # noqa: E402


def logs_of(run: str, cache: str) -> dict:
    with open(os.path.join(run, "run.json")) as f:
        key = json.load(f)["provenance"]["evaluation"]["key"]
    path = os.path.join(cache, "eval", key, "logs.json")
    if not os.path.exists(path):
        sys.exit(f"trace.py: {path} not found; evaluate {run} in this checkout first (the command in README.md)")
    with open(path) as f:
        return {lg["route_id"]: lg for lg in json.load(f)}


def pick(off: dict, on: dict) -> int:
    best, gain = None, -np.inf
    for rid in sorted(set(off) & set(on)):
        a, b = off[rid], on[rid]
        if min(a["duration_game"], b["duration_game"]) < 30.0 or min(a["progress_pct"], b["progress_pct"]) < 99:
            continue
        ca, cb = route_comfort(a["trace"]), route_comfort(b["trace"])
        if ca is not None and cb is not None and cb - ca > gain:
            best, gain = rid, cb - ca
    if best is None:
        sys.exit("trace.py: no route both runs completed in 30 s or more; pass --route")
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--row", default="drif")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--route", type=int)
    ap.add_argument("--cache", default="cache/sweep_narrow_heads")
    ap.add_argument("--out", default=os.path.join(HERE, "trace.png"))
    a = ap.parse_args()
    off = logs_of(os.path.join(HERE, "..", "sweep_narrow_heads", "runs", a.row, f"seed_{a.seed}"), a.cache)
    on = logs_of(os.path.join(HERE, "runs", f"{a.row}_comfort", f"seed_{a.seed}"), a.cache)
    rid = a.route if a.route is not None else pick(off, on)
    if rid not in off or rid not in on:
        sys.exit(f"trace.py: route {rid} is not in both evaluations")
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    b = COMFORT_BOUNDS
    for label, lg, color in (("limits off", off[rid], "tab:red"), ("+smooth=comfort", on[rid], "tab:blue")):
        tr = lg["trace"]
        t, v, yaw = (np.asarray(tr[k], float) for k in ("t", "speed", "yaw"))
        acc = np.concatenate([[0.0], np.diff(v) / np.diff(t)])
        yaw_rate = np.degrees(np.concatenate([[0.0], np.diff(np.unwrap(yaw)) / np.diff(t)]))
        name = f"{label}: Comfort {route_comfort(tr):.0f}, {lg['progress_pct']:.0f} % of the route"
        ax[0].plot(t, v, color=color, lw=1.2, label=name)
        ax[1].plot(t, acc, color=color, lw=0.9)
        ax[2].plot(t, yaw_rate, color=color, lw=0.9)
    for y in (b["min_lon_accel"], b["max_lon_accel"]):
        ax[1].axhline(y, color="k", ls=":", lw=0.8)
    for y in (-b["max_abs_yaw_rate"], b["max_abs_yaw_rate"]):
        ax[2].axhline(y, color="k", ls=":", lw=0.8)
    ax[0].set_ylabel("speed [m/s]")
    ax[1].set_ylabel("acceleration [m/s²]")
    ax[2].set_ylabel("yaw rate [deg/s]")
    ax[2].set_xlabel("time [s]")
    ax[2].set_ylim(-8, 8)
    ax[0].legend(loc="best", fontsize=8)
    ax[0].set_title(f"{a.row} seed {a.seed}, route {rid} ({off[rid]['scenario_name']}); dotted: Bench2Drive's bounds", fontsize=9)
    fig.tight_layout()
    tmp = a.out + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, a.out)
    print(f"route {rid} ({off[rid]['scenario_name']}) -> {a.out}")


if __name__ == "__main__":
    main()
