"""Prints the tables of this experiment's README from the run folders (no simulation, no training).

    python results/dense_hidden/compare.py

Rows: every run of this experiment (runs/) and the seed-0 control kept with the dense-stride
experiment (../dense_stride/runs/drif_full_res/seed_0). The stage-1 detection F1 is read from the
stage-1 checkpoint's metrics.csv in the local cache, when that cache is there (checkpoints and
caches are not committed); the paired differences use drif.report.paired, as the claims checks do.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path[:0] = [os.path.join(ROOT, "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from drif.report import load_runs, paired_cells  # noqa: E402


def stage1_f1(provenance: dict, cache: str) -> str:
    """The stage-1 checkpoint's last validation detection F1, from the local cache if it is there."""
    try:
        digest = os.path.basename(provenance["artifacts"]["stage1"])
        return f"{pd.read_csv(os.path.join(cache, 'stage1', digest, 'metrics.csv')).det_F1.iloc[-1]:.3f}"
    except (OSError, KeyError):
        return "--"


def main(cache: str = os.path.join(ROOT, "cache")):
    runs = load_runs(HERE)
    control = load_runs(os.path.join(HERE, "..", "dense_stride"))["drif_full_res"]
    runs.setdefault("drif_full_res", {}).update(control)
    print("| run | seed | stage 1 s | stage 2 s | eval s | stage-1 det F1 | val mIoU | val pair acc | val ADE | DS | SR | CRoute | Coll./km | MA-Mean | OnRampMerge DS |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in ("drif_full_res", "drif_sr16", "drif_hidden16"):
        for seed in sorted(runs.get(name, {})):
            r = runs[name][seed]
            m, w = r["metrics"], r["provenance"]["wall_time_s"]
            val = r["provenance"].get("val_metrics") or {}
            merge = np.mean([x["scores"]["score_composed"] for x in r["records"] if x["scenario_name"] == "OnRampMerge"])
            s1 = f"{w['stage1']:.0f}" if w["stage1"] else "reused"
            print(f"| `{name}` | {seed} | {s1} | {w['stage2']:.0f} | {w['eval']:.0f} | {stage1_f1(r['provenance'], cache)} | "
                  f"{val.get('mIoU', float('nan')):.3f} | {val.get('pair_acc', float('nan')):.3f} | {val.get('ADE', float('nan')):.2f} | "
                  f"{m['DS']:.2f} | {m['SR']:.2f} | {m['CRoute']:.2f} | {m['Coll_per_km']:.2f} | {m['MA_mean']:.2f} | {merge:.1f} |")
    print()
    print("| comparison | seeds | DS | SR | CRoute |")
    print("|---|---|---|---|---|")
    for name in ("drif_sr16", "drif_hidden16"):
        sub = {k: runs[k] for k in (name, "drif_full_res")}
        for seeds in [[s] for s in sorted(runs[name])] + ([sorted(runs[name])] if len(runs[name]) > 1 else []):
            part = {k: {s: v[s] for s in seeds if s in v} for k, v in sub.items()}
            cells = paired_cells(part, name, "drif_full_res")
            print(f"| `{name}` − `drif_full_res` | {','.join(map(str, seeds))} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
