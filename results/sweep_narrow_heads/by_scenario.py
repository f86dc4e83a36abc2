"""Narrow heads against wide, by scenario type: is a change confined to some scenarios (no simulation).

    python results/sweep_narrow_heads/by_scenario.py     # the narrow heads' runs in runs/ here against
                                                         # the wide heads' in results/wide_heads_recipe/runs/

For every learned run here whose config hash differs from the committed run of the same variant
and seed (the variants with a static or a risk head: another recipe), and every scenario type of
the suite: the mean DS of that type's routes here minus committed, route for route. A (variant,
seed) pair is one unit; the table gives, per scenario type, the units' mean and 95 % t interval,
and how many units are negative. The units share stage-1 checkpoints and training data within a
seed, so they are not independent: read the interval as a lower bound on the uncertainty. The
``drif`` rows are listed on their own, per seed. The block goes into this folder's README.
"""
import argparse
import os
import sys
from collections import defaultdict

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src"), os.path.join(HERE, "..", "sweep_from_nothing")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.report import load_runs, mean_ci, per_route, write_blocks  # noqa: E402
from status import hashed_apart  # noqa: E402  (the sweep status script: which runs were made with another recipe)


def scenario_means(records: list, other: list) -> dict:
    """scenario type -> mean of (DS here - DS committed) over that type's routes both drove."""
    a, b = per_route(records, "DS"), per_route(other, "DS")
    d = defaultdict(list)
    for r in records:
        if r["route_id"] in b:
            d[r["scenario_name"]].append(a[r["route_id"]] - b[r["route_id"]])
    return {k: sum(v) / len(v) for k, v in d.items()}


def units(here: dict, committed: dict) -> dict:
    """(variant, seed) -> scenario type -> mean DS difference, for the learned runs that hash apart."""
    return {(name, seed): scenario_means(here[name][seed]["records"], committed[name][seed]["records"])
            for name, seeds in hashed_apart(here, committed).items() for seed in seeds}


def table(u: dict, here: dict) -> str:
    if not u:
        return "No learned run here hashes apart from a committed run of the same variant and seed."
    names = sorted({n for n, _ in u})
    drif_seeds = sorted(s for n, s in u if n == "drif")
    counts = defaultdict(int)
    for r in next(iter(here[names[0]].values()))["records"]:
        counts[r["scenario_name"]] += 1
    out = [f"**By scenario type** (DS here minus committed, route for route, averaged over each type's routes; "
           f"{len(u)} units = (variant, seed) pairs: {', '.join(f'`{n}`' for n in names)}; "
           "mean and 95 % t interval over the units, which share stage 1 and data within a seed)", "",
           "| scenario | routes | mean over units | units < 0 | " + " | ".join(f"`drif` s{s}" for s in drif_seeds) + " |",
           "|---|---|---|---|" + "---|" * len(drif_seeds)]
    for scen in sorted(counts):
        vals = [v[scen] for v in u.values() if scen in v]
        m, ci = mean_ci(vals)
        ci_s = f" ± {ci:.1f}" if ci is not None else ""
        out.append(f"| {scen} | {counts[scen]} | {m:+.1f}{ci_s} | {sum(x < 0 for x in vals)} of {len(vals)} | "
                   + " | ".join(f"{u[('drif', s)].get(scen, float('nan')):+.1f}" for s in drif_seeds) + " |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--here", default=HERE,
                    help="the folder whose runs/ holds the narrow heads' runs (default: this folder, where they were archived)")
    ap.add_argument("--committed", default=os.path.join(HERE, "..", "wide_heads_recipe"),
                    help="the folder whose runs/ holds the wide heads' runs (default: results/wide_heads_recipe)")
    a = ap.parse_args()
    here, committed = load_runs(os.path.abspath(a.here)), load_runs(os.path.abspath(a.committed))
    write_blocks(os.path.join(HERE, "README.md"), (("by_scenario", table(units(here, committed), here)),))


if __name__ == "__main__":
    main()
