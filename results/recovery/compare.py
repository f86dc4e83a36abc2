"""Prints the tables of this experiment's README from the run folders (no simulation, no training).

    python results/recovery/compare.py

Rows: every run of this experiment (runs/) and the default recipe's control on the same CPU type
(seed 0 in ../dense_stride/runs/drif_full_res, seeds 1-2 in ../dense_hidden/runs/drif_full_res).
"Junction off-route" is the mean share of the route driven outside the route lanes (Bench2Drive's
OutsideRouteLanesTest) over the four junction scenario types; "layout" counts road-boundary
collisions over the 220 routes. Paired differences use drif.report.paired, as the claims checks do.
"""
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path[:0] = [os.path.join(ROOT, "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)
import numpy as np  # noqa: E402

from drif.report import load_runs, paired_cells  # noqa: E402

JUNCTIONS = ("MinorRoadEntry", "RoundaboutYield", "SignalizedJunction", "StopSign")
ORDER = ("drif_full_res", "drif_gru", "drif_gru_aug", "drif_dart", "drif_path", "drif_path_dart")


def off_route(rec) -> float:
    inf = rec["infractions"]["outside_route_lanes"]
    return float(re.search(r"\(([\d.]+)% of", inf[0]).group(1)) if inf else 0.0


def main():
    runs = load_runs(HERE)
    control = {}
    for exp in ("dense_stride", "dense_hidden"):
        control.update(load_runs(os.path.join(HERE, "..", exp)).get("drif_full_res", {}))
    runs["drif_full_res"] = control
    names = [n for n in ORDER if n in runs] + sorted(set(runs) - set(ORDER))
    print("| run | seed | collect s | stage 1 s | stage 2 s | eval s | val ADE | DS | SR | CRoute | Coll./km | MA-Mean "
          "| junction off-route % | layout | OnRampMerge DS | junction DS |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        for seed in sorted(runs[name]):
            r = runs[name][seed]
            m, w = r["metrics"], r["provenance"]["wall_time_s"]
            val = r["provenance"].get("val_metrics") or {}
            recs = r["records"]
            junc = [x for x in recs if x["scenario_name"] in JUNCTIONS]
            merge = np.mean([x["scores"]["score_composed"] for x in recs if x["scenario_name"] == "OnRampMerge"])
            layout = sum(len(x["infractions"]["collisions_layout"]) for x in recs)
            reused = set(r["provenance"].get("reused_stages") or ())
            cell = lambda k: "reused" if k in reused else f"{w[k]:.0f}"  # noqa: E731
            print(f"| `{name}` | {seed} | {cell('collect')} | {cell('stage1')} | {w['stage2']:.0f} | {w['eval']:.0f} | "
                  f"{val.get('ADE', float('nan')):.2f} | {m['DS']:.2f} | {m['SR']:.2f} | {m['CRoute']:.2f} | "
                  f"{m['Coll_per_km']:.2f} | {m['MA_mean']:.2f} | {np.mean([off_route(x) for x in junc]):.1f} | {layout} | "
                  f"{merge:.1f} | {np.mean([x['scores']['score_composed'] for x in junc]):.1f} |")
    print()
    print("| comparison | seeds | DS | SR | CRoute |")
    print("|---|---|---|---|---|")
    for name in names:
        if name == "drif_full_res":
            continue
        seeds_all = sorted(set(runs[name]) & set(control))
        for seeds in [[s] for s in seeds_all] + ([seeds_all] if len(seeds_all) > 1 else []):
            part = {k: {s: runs[k][s] for s in seeds} for k in (name, "drif_full_res")}
            cells = paired_cells(part, name, "drif_full_res")
            print(f"| `{name}` − `drif_full_res` | {','.join(map(str, seeds))} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
