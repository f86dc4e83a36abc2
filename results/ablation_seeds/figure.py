"""The ablations measured at nine seeds, in one picture (no simulation).

    python results/ablation_seeds/figure.py      # writes gaps.png here

For ``drif`` − ``wo_risk`` (../risk_seeds/), − ``wo_static`` and − ``absolute`` (this folder), and
the risk sources' chain ``r1_r2`` − ``r3``, ``drif`` − ``r1_r2`` and end to end ``drif`` − ``r3``
(../source_seeds/), over every seed both rows have (the default's 0-2 in ../runs/ and 3-5, 9-11):
each seed's mean DS difference over the 220 routes (dots), the paired per-route mean with its
95 % interval (drif.report's claims statistic, as the compare scripts' tables), and the paper's gap
(ablations/ablations.yaml).
"""
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "..")
sys.path[:0] = [os.path.join(HERE, "..", "..", "src"), os.path.join(HERE, "..", "risk_seeds")]  # it adds what it imports
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from compare import paper_gaps  # noqa: E402  (../risk_seeds/compare.py)
from drif.figures import save_figure  # noqa: E402
from drif.report import merge_runs, paired_stats, route_differences  # noqa: E402

#: (better, worse, the paper's table that holds both)
PAIRS = (("drif", "wo_risk", "static_risk"), ("drif", "wo_static", "static_risk"), ("drif", "absolute", "supervision"),
         ("r1_r2", "r3", "risk_sources"), ("drif", "r1_r2", "risk_sources"), ("drif", "r3", "risk_sources"))


def main(out: str = os.path.join(HERE, "gaps.png")):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    runs = merge_runs(RESULTS, os.path.join(RESULTS, "risk_seeds"), HERE, os.path.join(RESULTS, "source_seeds"))
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for y, (better, name, table) in enumerate(PAIRS):
        seeds = sorted(set(runs[better]) & set(runs.get(name, {})))
        sub = {k: {s: runs[k][s] for s in seeds} for k in (better, name)}
        diffs, per_seed = route_differences(sub, better, name, "DS")
        m, ci, _, _ = paired_stats(diffs, per_seed)
        gap = paper_gaps(table, better, name)["DS"]
        ax.scatter(per_seed, np.full(len(per_seed), y + 0.18), s=14, color="0.55", zorder=2,
                   label="per seed" if y == 0 else None)
        ax.errorbar(m, y, xerr=ci, fmt="o", color="C0", capsize=4, zorder=3,
                    label="ours, paired, 95 % CI" if y == 0 else None)
        ax.scatter(gap, y, marker="x", s=60, color="C3", zorder=4, label="paper" if y == 0 else None)
        ax.text(30.5, y, f"{m:+.2f} ± {ci:.2f} ({len(seeds)} seeds)".replace("-", "−"),
                va="center", fontsize=7)
    ax.axvline(0, color="0.3", lw=0.8)
    ax.set_yticks(range(len(PAIRS)), [f"{b} − {n}" for b, n, _ in PAIRS])
    ax.set_xlim(-12, 30)
    ax.invert_yaxis()
    ax.set_xlabel("DS difference (first − second)")
    ax.set_title("The ablations at nine seeds under the pin", fontsize=10)
    ax.legend(fontsize=7, loc="lower right", frameon=False)
    fig.tight_layout()
    print(save_figure(fig, out, 120))


if __name__ == "__main__":
    main()
