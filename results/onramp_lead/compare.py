"""The OnRampMerge lead on new seeds: DRiF's narrow heads against wide, by scenario type (no simulation).

    python results/onramp_lead/compare.py      # prints the block and writes it into README.md

Narrow: the default's `drif` (16-channel static and risk heads) at seeds 0-2 (../sweep_narrow_heads/runs/,
the sweep before the OpenBLAS pin, archived) and 9-11
(../more_seeds/runs/). Wide: the same command with ``dense_heads=wide`` (32 channels) at seeds 0-2
(../wide_heads_recipe/runs/) and 9-11 (runs/ here). Within a seed both share the stage-1
checkpoint and the data, so each seed is one paired unit. For every scenario type: narrow − wide,
route for route, averaged over the type's routes (../sweep_narrow_heads/by_scenario.py's
``scenario_means``), per seed, then the mean and 95 % t interval over the new seeds and over all
six. Last, the whole suite's DS, paired per route (drif.report's claims statistics).
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "..")
sys.path[:0] = [os.path.join(HERE, "..", "..", "src"), os.path.join(HERE, "..", "sweep_narrow_heads"),
                os.path.join(HERE, "..", "sweep_from_nothing")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from by_scenario import scenario_means  # noqa: E402
from drif.report import load_runs, mean_ci, paired_stats, route_differences, write_blocks  # noqa: E402

#: seed -> (folder of the narrow run, folder of the wide run), each holding runs/drif/seed_<s>
SOURCES = {**{s: ("sweep_narrow_heads", "wide_heads_recipe") for s in (0, 1, 2)}, **{s: ("more_seeds", "onramp_lead") for s in (9, 10, 11)}}
NEW = (9, 10, 11)      # the seeds the test added; 0-2 are the lead's own


def load() -> dict:
    """seed -> {"narrow": run, "wide": run} for the seeds whose two runs are finished."""
    cache, pairs = {}, {}
    for seed, folders in SOURCES.items():
        got = []
        for folder in folders:
            if folder not in cache:
                cache[folder] = load_runs(os.path.join(RESULTS, folder))
            got.append(cache[folder].get("drif", {}).get(seed))
        if all(got):
            pairs[seed] = dict(zip(("narrow", "wide"), got))
    return pairs


def interval(values: list) -> str:
    if not values:
        return "--"
    m, ci = mean_ci(values)
    return f"{m:+.1f}" + (f" ± {ci:.1f}" if ci is not None else "")


def table(pairs: dict) -> str:
    seeds = sorted(pairs)
    units = {s: scenario_means(pairs[s]["narrow"]["records"], pairs[s]["wide"]["records"]) for s in seeds}
    counts: dict = {}
    for r in pairs[seeds[0]]["narrow"]["records"]:
        counts[r["scenario_name"]] = counts.get(r["scenario_name"], 0) + 1
    new = [s for s in NEW if s in pairs]
    out = [f"**`drif`, narrow − wide heads, by scenario type** (DS, route for route, averaged over each type's routes; "
           f"one unit per seed; mean and 95 % t interval over seeds {','.join(map(str, new)) or '(none yet)'} and over "
           f"all {len(seeds)})", "",
           "| scenario | routes | " + " | ".join(f"s{s}" for s in seeds) + " | new seeds | all seeds | units < 0 |",
           "|---|---|" + "---|" * (len(seeds) + 3)]
    for scen in sorted(counts):
        vals = {s: units[s].get(scen) for s in seeds}
        row = f"**{scen}**" if scen == "OnRampMerge" else scen
        out.append(f"| {row} | {counts[scen]} | " + " | ".join(f"{vals[s]:+.1f}" for s in seeds)
                   + f" | {interval([vals[s] for s in new])} | {interval(list(vals.values()))} | "
                   f"{sum(v < 0 for v in vals.values())} of {len(seeds)} |")
    out += ["", "**The whole suite** (220 routes; paired per route, the interval covering the seeds' spread):", ""]
    for label, part in (("new seeds", new), ("all seeds", seeds)):
        if not part:
            continue
        runs = {"narrow": {s: pairs[s]["narrow"] for s in part}, "wide": {s: pairs[s]["wide"] for s in part}}
        diffs, per_seed = route_differences(runs, "narrow", "wide", "DS")
        m, ci, _, _ = paired_stats(diffs, per_seed)
        out.append(f"- {label} ({','.join(map(str, part))}): DS narrow − wide {m:+.2f} ± {ci:.2f} "
                   f"(per seed {', '.join(f'{d:+.2f}' for d in per_seed)})")
    return "\n".join(out)


def main():
    pairs = load()
    if not pairs:
        sys.exit("no seed has both a narrow and a wide drif run; make the wide ones with the command in README.md")
    write_blocks(os.path.join(HERE, "README.md"), (("lead", table(pairs)),))


if __name__ == "__main__":
    main()
