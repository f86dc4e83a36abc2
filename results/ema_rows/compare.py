"""Does the moving average tighten `drif` − `tfpp`? (no simulation)

    python results/ema_rows/compare.py      # prints the blocks and writes them into README.md

Runs: `tfpp` with ``train.stage2.ema=0.998`` here (runs/tfpp/seed_<s>), `drif` with it in ../ema/;
the default's are ../sweep_narrow_heads/runs/ (seeds 0-2 of the sweep before the OpenBLAS pin,
archived) and ../more_seeds/runs/ (3 and up), the 4-epoch ones
../stage2_epochs/. Each seed's stage-1 digest must equal its default partner's (else it exits
naming the seed). Blocks: `tfpp` seed by seed, the average − the default (``tfpp``); `drif` − `tfpp`
under each recipe over the seeds all of them have, the per-seed sd of that difference and the
rule written in README.md before the runs (``rows``).
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

import numpy as np  # noqa: E402

from drif.report import (control_pairs, control_table, load_runs, merge_runs, paired_line,  # noqa: E402
                         route_differences, write_blocks)

METRICS = ("DS", "SR", "CRoute")
#: the rule's threshold: F(5, 5)'s 97.5 % point (scipy.stats.f.ppf(0.975, 5, 5) = 7.146)
F_CRIT = 7.15


def rows(default: dict, average: dict, long: dict) -> str:
    """`drif` − `tfpp` paired per route under each recipe, over the seeds every recipe has both rows at."""
    recipes = {"the default, 2 epochs": default, "the moving average, 2 epochs": average,
               "the default, 4 epochs": long}
    seeds = sorted(set.intersection(*(set(r.get(row, {})) for r in recipes.values() for row in ("drif", "tfpp"))))
    if len(seeds) < 2:
        return "(fewer than two seeds have both rows under every recipe yet)"
    out = [f"**`drif` − `tfpp`, paired per route over seeds {','.join(map(str, seeds))}** "
           "(fewer collision routes is +):", ""]
    sd = {}
    for name, r in recipes.items():
        runs = {row: {s: r[row][s] for s in seeds} for row in ("drif", "tfpp")}
        out += [paired_line(f"{name}, ", runs, "drif", "tfpp", m) for m in METRICS]
        sd[name] = float(np.std(route_differences(runs, "drif", "tfpp", "DS")[1], ddof=1))
    out += ["", "| recipe | sd of the per-seed DS differences | variance ratio, the default's over | "
            "`drif`'s DS sd | `tfpp`'s DS sd | their correlation |", "|---|---|---|---|---|---|"]
    base = sd["the default, 2 epochs"] ** 2
    for name, r in recipes.items():
        ds = [[r[row][s]["metrics"]["DS"] for s in seeds] for row in ("drif", "tfpp")]
        row_sd = [float(np.std(v, ddof=1)) for v in ds]
        out += [f"| {name} | {sd[name]:.2f} | {base / sd[name] ** 2:.2f} | {row_sd[0]:.2f} | {row_sd[1]:.2f} | "
                f"{float(np.corrcoef(*ds)[0, 1]):+.2f} |"]
    ratio = base / sd["the moving average, 2 epochs"] ** 2
    verdict = ("tightens it" if ratio > F_CRIT else "loosens it" if ratio < 1 / F_CRIT else "unresolved")
    out += ["", f"- the rule (README, written before the runs; {len(seeds)} seeds, F(5, 5) at {F_CRIT}): "
            f"variance ratio {ratio:.2f}: the moving average **{verdict}**"
            + ("" if len(seeds) == 6 else f" (the rule was written for 6 seeds; these are {len(seeds)})")]
    return "\n".join(out)


def main():
    default = merge_runs(os.path.join(HERE, "..", "sweep_narrow_heads"), os.path.join(HERE, "..", "more_seeds"))
    here = load_runs(HERE)
    drif_avg = load_runs(os.path.join(HERE, "..", "ema"))
    long = load_runs(os.path.join(HERE, "..", "stage2_epochs"))
    if not control_pairs(default, here, "tfpp", ("default", "moving-average")):
        sys.exit("no seed has both a default tfpp run and one in results/ema_rows; make them with the command in its README.md")
    control_pairs(default, drif_avg, "drif", ("default", "moving-average"))
    average = {"tfpp": here["tfpp"], "drif": drif_avg.get("drif", {})}
    write_blocks(os.path.join(HERE, "README.md"), [
        ("tfpp", control_table(default["tfpp"], here["tfpp"], ("ema", "none", "0.998"))),
        ("rows", rows(default, average, long)),
    ])


if __name__ == "__main__":
    main()
