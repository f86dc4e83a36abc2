"""Twice the stage-2 epochs: `drif` with ``scale.stage2_epochs=4`` against the default's 2 (no simulation).

    python results/stage2_epochs/compare.py      # prints the block and writes it into README.md

The 2-epoch runs are ../more_seeds/runs/drif/seed_<s>; the 4-epoch runs are runs/drif/seed_<s>
here, the same seeds, reusing the same stage-1 checkpoint, so each seed is one paired unit.
Per seed: the validation metrics stage 2 ended with, the stage-2 wall time and DS, SR, CRoute;
then 4 − 2 epochs paired per route over the seeds (drif.report's claims statistics).
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.report import LOWER_IS_BETTER, load_runs, paired_stats, route_differences, write_blocks  # noqa: E402

VAL = ("ADE", "FDE", "path_ADE", "mIoU", "pair_acc")       # stage 2's validation metrics (provenance)
METRICS = ("DS", "SR", "CRoute")


def table(short: dict, long: dict) -> str:
    seeds = sorted(set(short) & set(long))
    out = ["| seed | epochs | " + " | ".join(VAL) + " | stage 2 (s) | " + " | ".join(METRICS) + " |",
           "|---|---|" + "---|" * (len(VAL) + 1 + len(METRICS))]
    for s in seeds:
        for epochs, run in ((2, short[s]), (4, long[s])):
            p = run["provenance"]
            out.append(f"| {s} | {epochs} | " + " | ".join(f"{p['val_metrics'][k]:.3f}" for k in VAL)
                       + f" | {p['wall_time_s']['stage2']:.0f} | " + " | ".join(f"{run['metrics'][m]:.2f}" for m in METRICS) + " |")
    out += ["", f"**4 − 2 epochs**, paired per route over seeds {','.join(map(str, seeds))} (fewer collision routes is +):", ""]
    for m in METRICS:
        diffs, per_seed = route_differences({"long": long, "short": short}, "long", "short", m)
        mean, ci, _, _ = paired_stats(diffs, per_seed)
        sign = " (fewer is +)" if m in LOWER_IS_BETTER else ""
        out.append(f"- {m}{sign}: {mean:+.2f} ± {ci:.2f} (per seed {', '.join(f'{d:+.2f}' for d in per_seed)}; "
                   f"{'resolved' if abs(mean) > ci else 'not resolved'})")
    return "\n".join(out)


def main():
    short = load_runs(os.path.join(HERE, "..", "more_seeds")).get("drif", {})
    long = load_runs(HERE).get("drif", {})
    if not set(short) & set(long):
        sys.exit("no seed has both a 2-epoch and a 4-epoch drif run; make the 4-epoch ones with the command in README.md")
    write_blocks(os.path.join(HERE, "README.md"), (("compare", table(short, long)),))


if __name__ == "__main__":
    main()
