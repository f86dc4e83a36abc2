"""Twice the stage-2 epochs: ``scale.stage2_epochs=4`` against the default's 2, for `drif` and `tfpp` (no simulation).

    python results/stage2_epochs/compare.py      # prints the blocks and writes them into README.md

The 2-epoch runs are ../sweep_narrow_heads/runs/<row>/seed_<s> (seeds 0-2 of the default sweep made
before the OpenBLAS pin, archived there: these runs were paired with them) and
../more_seeds/runs/<row>/seed_<s> (seeds 3 and up); the 4-epoch runs are runs/<row>/seed_<s> here.
A seed is one paired unit when both runs start stage 2 from the same stage-1 bytes (the digest in
run.json); a pair that does not exits with the seed named.
Per row and seed: the validation metrics stage 2 ended with ("--" for a head the row has not),
the stage-2 wall time and DS, SR, CRoute; then 4 − 2 epochs paired per route over the seeds
(drif.report's claims statistics); then `drif` − `tfpp` at each number of epochs, over the seeds
where both rows have both.
"""
import csv
import glob
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.report import control_pairs, control_table, load_runs, merge_runs, paired_line, write_blocks  # noqa: E402

METRICS = ("DS", "SR", "CRoute")
ROWS = ("drif", "tfpp")
BLOCK = {"drif": "compare", "tfpp": "tfpp"}                 # README block per row (drif's kept its first name)
ARMS = ("epochs", 2, 4)                                    # scale.stage2_epochs: the default's and these runs'


def gap(short: dict, long: dict) -> str:
    """`drif` − `tfpp` at 2 and at 4 epochs, over the seeds where both rows have both."""
    seeds = sorted(set(short["drif"]) & set(short["tfpp"]) & set(long["drif"]) & set(long["tfpp"]))
    if not seeds:
        return "(no seed has both rows at both numbers of epochs yet)"
    out = [f"**`drif` − `tfpp`**, paired per route over seeds {','.join(map(str, seeds))} (fewer collision routes is +):", ""]
    for epochs, runs in ((2, short), (4, long)):
        sub = {row: {s: runs[row][s] for s in seeds} for row in ("drif", "tfpp")}
        out += [paired_line(f"{epochs} epochs, ", sub, "drif", "tfpp", m) for m in METRICS]
    return "\n".join(out)


def cost(short: dict, long: dict) -> str:
    """The prose figures of README's Found, from the runs: `drif`'s DS spread at 2 and 4 epochs,
    how validation ADE tracks DS, and stage 2's time ratio applied to the measured sweep."""
    import numpy as np
    seeds = sorted(set(short) & set(long))
    ds = {e: [r[s]["metrics"]["DS"] for s in seeds] for e, r in ((2, short), (4, long))}
    sd = {e: float(np.std(v, ddof=1)) for e, v in ds.items()}
    ade = {e: [r[s]["provenance"]["val_metrics"]["ADE"] for s in seeds] for e, r in ((2, short), (4, long))}
    ratio = [long[s]["provenance"]["wall_time_s"]["stage2"] / short[s]["provenance"]["wall_time_s"]["stage2"] for s in seeds]
    r = float(np.median(ratio))

    def applied(folder: str, what: str) -> str:
        """The ratio applied to a sweep from nothing: its processes' sum, stage 2's share."""
        with open(os.path.join(HERE, "..", folder, "jobs.csv")) as f:
            sweep = sum(float(row["process_s"]) for row in csv.DictReader(f))
        stage2 = 0.0
        for p in glob.glob(os.path.join(HERE, "..", folder, "runs", "*", "seed_*", "run.json")):
            with open(p) as f:
                stage2 += json.load(f)["provenance"]["wall_time_s"].get("stage2", 0.0)
        return (f"{what} (`../{folder}/`, {sweep:,.0f} s, stage 2 {stage2 / sweep:.0%} of it) at that ratio: "
                f"{(sweep + stage2 * (r - 1)) / 3600:.1f} h")
    return "\n".join([
        f"**`drif`, seeds {','.join(map(str, seeds))}:**", "",
        f"- DS mean {np.mean(ds[2]):.2f} / {np.mean(ds[4]):.2f}, sd {sd[2]:.2f} / {sd[4]:.2f} at 2 / 4 epochs "
        f"(variance ratio {max(sd.values()) ** 2 / min(sd.values()) ** 2:.1f})",
        f"- validation ADE against DS over the {2 * len(seeds)} runs: correlation "
        f"{np.corrcoef(ade[2] + ade[4], ds[2] + ds[4])[0, 1]:+.2f}; the change in ADE against the change in DS, "
        f"seed by seed: {np.corrcoef(np.subtract(ade[4], ade[2]), np.subtract(ds[4], ds[2]))[0, 1]:+.2f}",
        f"- stage 2 at 4 epochs takes {r:.2f}x the time (median; {min(ratio):.2f}-{max(ratio):.2f}x); "
        + applied("sweep_narrow_heads", "the sweep measured before the pin, whose runs these are paired with")
        + "; " + applied("sweep_pinned_clean", "the sweep measured under the pin")])


def main():
    short = merge_runs(os.path.join(HERE, "..", "sweep_narrow_heads"), os.path.join(HERE, "..", "more_seeds"))
    long = load_runs(HERE)
    blocks = []
    for row in ROWS:
        if control_pairs(short, long, row, ("2-epoch", "4-epoch")):
            blocks.append((BLOCK[row], control_table(short[row], long[row], ARMS)))
    if not blocks:
        sys.exit("no seed has both a 2-epoch and a 4-epoch run; make the 4-epoch ones with the commands in README.md")
    if all(row in long for row in ROWS):
        blocks.append(("gap", gap(short, long)))
    if "drif" in long:
        blocks.append(("cost", cost(short["drif"], long["drif"])))
    write_blocks(os.path.join(HERE, "README.md"), blocks)


if __name__ == "__main__":
    main()
