"""The learning rate decayed a batch at a time: ``train.stage2.schedule=step`` against the default's
``epoch`` (no simulation).

    python results/lr_schedule/compare.py      # prints the blocks and writes them into README.md

The default's runs are ../sweep_narrow_heads/runs/<row>/seed_<s> (seeds 0-2 of the sweep before the
OpenBLAS pin, archived there, with which these were made) and ../more_seeds/runs/<row>/seed_<s>
(seeds 3 and up); the step-schedule runs are runs/<row>/seed_<s> here; the 4-epoch runs are
../stage2_epochs/runs/<row>/seed_<s>. A seed pairs when both runs start stage 2 from the same
stage-1 bytes (run.json's digest); a pair that does not exits with the seed named.
Blocks: per row, the seed-by-seed table and step − epoch paired per route (``compare`` for `drif`,
``tfpp``); step at 2 epochs − the 4-epoch runs (``four_epochs``); `drif`'s DS spread under each and
stage 2's time (``spread``). ``main`` takes another folder's option, for ../ema/compare.py.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

import numpy as np  # noqa: E402

from drif.report import (control_pairs, control_table, load_runs, merge_runs, paired_line, route_differences,  # noqa: E402
                         write_blocks)

METRICS = ("DS", "SR", "CRoute")
ROWS = ("drif", "tfpp")
BLOCK = {"drif": "compare", "tfpp": "tfpp"}
#: this folder's option: (what it is, the default's value, these runs'), and how an error names the two runs
ARMS = ("schedule", "epoch", "step")
LABELS = ("epoch-schedule", "step-schedule")
CHANGED = "step schedule"                                  # these runs, in the block titles


def four_epochs(changed: dict, long: dict, labels=LABELS, name=CHANGED) -> str:
    """These runs (2 stage-2 epochs) against the default's recipe at 4 (``scale.stage2_epochs=4``), per row."""
    out = []
    for row in ROWS:
        seeds = control_pairs(long, changed, row, ("4-epoch", labels[1]))
        if not seeds:
            continue
        sub = {"changed": {s: changed[row][s] for s in seeds}, "long": {s: long[row][s] for s in seeds}}
        out += [f"**`{row}`, {name} at 2 epochs − the default at 4**, paired per route over seeds "
                f"{','.join(map(str, seeds))} (fewer collision routes is +):", ""]
        out += [paired_line("", sub, "changed", "long", m) for m in METRICS]
        ade = [(changed[row][s]["provenance"]["val_metrics"]["ADE"], long[row][s]["provenance"]["val_metrics"]["ADE"])
               for s in seeds]
        out += [f"- validation ADE: {np.mean([a for a, _ in ade]):.3f} against {np.mean([b for _, b in ade]):.3f} m (means)", ""]
    return "\n".join(out).rstrip() or "(no seed has both a run here and a 4-epoch run yet)"


def spread(default: dict, changed: dict, long: dict, name=CHANGED) -> str:
    """`drif`'s DS mean and sd under each arm over the seeds all three have, and stage 2's time."""
    seeds = sorted(set(default) & set(changed) & set(long))
    if len(seeds) < 2:
        return "(fewer than two seeds have all three arms)"
    arms = {"the default, 2 epochs": default, f"{name}, 2 epochs": changed, "the default, 4 epochs": long}
    ds = {k: [r[s]["metrics"]["DS"] for s in seeds] for k, r in arms.items()}
    sd = {k: float(np.std(v, ddof=1)) for k, v in ds.items()}
    out = [f"**`drif`'s DS over seeds {','.join(map(str, seeds))}:**", "", "| recipe | mean | sd |", "|---|---|---|"]
    out += [f"| {k} | {np.mean(v):.2f} | {sd[k]:.2f} |" for k, v in ds.items()]
    base = sd["the default, 2 epochs"] ** 2
    out += ["", "- variance ratio, the default's over: " + ", ".join(f"{k} {base / sd[k] ** 2:.2f}" for k in list(ds)[1:])]
    runs = {k: {s: r[s] for s in seeds} for k, r in arms.items()}
    names = list(arms)
    pair_sd = [(b, a, float(np.std(route_differences(runs, b, a, "DS")[1], ddof=1)))
               for a, b in ((names[0], names[1]), (names[0], names[2]), (names[2], names[1]))]
    out += ["- sd of the per-seed paired DS differences: " + ", ".join(f"{b} − {a} {v:.2f}" for b, a, v in pair_sd)]
    better = {"ADE": min, "FDE": min, "path_ADE": min, "mIoU": max, "pair_acc": max}
    val = {k: {m: [r[s]["provenance"]["val_metrics"][m] for s in seeds] for m in better} for k, r in arms.items()}
    out += ["", "| validation (mean; range) | " + " | ".join(better) + " |", "|---|" + "---|" * len(better)]
    out += [f"| {k} | " + " | ".join(f"{np.mean(v[m]):.3f} ({min(v[m]):.3f}-{max(v[m]):.3f})" for m in better) + " |"
            for k, v in val.items()]
    wins = {m: sum(better[m](a, b) == a != b for a, b in zip(val[names[1]][m], val[names[0]][m])) for m in better}
    out += [f"| {names[1]} better than the default at | " + " | ".join(f"{wins[m]} of {len(seeds)}" for m in better) + " |", ""]
    t = [changed[s]["provenance"]["wall_time_s"]["stage2"] / default[s]["provenance"]["wall_time_s"]["stage2"] for s in seeds]
    out += [f"- stage 2 here takes {np.median(t):.2f}x the default's time (median; {min(t):.2f}-{max(t):.2f}x; "
            "the two were made in other sessions, whose machines ran at other speeds)"]
    return "\n".join(out)


def main(here: str = HERE, arms=ARMS, labels=LABELS, name=CHANGED):
    """Write ``here``/README.md's blocks: ``here``/runs/ against the default's runs and the 4-epoch ones."""
    default = merge_runs(os.path.join(HERE, "..", "sweep_narrow_heads"), os.path.join(HERE, "..", "more_seeds"))
    changed = load_runs(here)
    long = load_runs(os.path.join(HERE, "..", "stage2_epochs"))
    blocks = []
    for row in ROWS:
        if control_pairs(default, changed, row, labels):
            blocks.append((BLOCK[row], control_table(default[row], changed[row], arms)))
    if not blocks:
        sys.exit(f"no seed has both a default run and one in {os.path.relpath(here)}; make them with the commands in its README.md")
    blocks.append(("four_epochs", four_epochs(changed, long, labels, name)))
    if "drif" in changed:
        blocks.append(("spread", spread(default["drif"], changed["drif"], long.get("drif", {}), name)))
    write_blocks(os.path.join(here, "README.md"), blocks)


if __name__ == "__main__":
    main()
