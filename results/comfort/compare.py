"""The comfort limits (+smooth=<preset>) on the default's checkpoints: what they change (no simulation).

    python results/comfort/compare.py      # prints the tables and writes them into README.md

Each run here (runs/<row>_<smooth|comfort>/seed_<s>) evaluated the stage-2 checkpoint of the run
<row>/seed_<s> with the comfort limits on, and nothing else changed: same weights, same suite, same
code of the closed loop. So each pair differs by the limits alone, route by route. That run is
the default's (../sweep_narrow_heads/runs/, seeds 0-2 of the sweep before the OpenBLAS pin, archived)
or one of ../more_seeds/ (seeds 3 and up, same recipe and commit;
each batch of seeds on the CPU type ../more_seeds/machines.yaml names).
The first table lists both runs' metrics; the second the paired per-route differences on minus
off (drif.report's ``paired_stats``, as the claims checks compute them: the per-route interval,
widened to the seeds' t interval) on DS, SR, CRoute (fewer is better) and Comfort; the fourth
Table I's two claims between learned rows, drif - tfpp and drif - drif_single, with the limits
off and on; the fifth Table I with the limits on every learned row over seeds 0-2, and
drif.report's claims check of it; the sixth the same over every seed made with the limits (the
rule rows have 0-2). The second and fourth read each batch of seeds, each CPU type's batches together and
all of them, each where a row has it (``MACHINES``).

The candidates were compared first on another suite (validation/runs/val_<candidate>/seed_<s>:
``bench.seed=7``, 44 routes, the checkpoints of drif seeds 0 and 1); the third table lists them and
applies the rule fixed before they ran (``chosen``).
"""
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ABLATIONS = os.path.join(HERE, "..", "..", "ablations")
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from omegaconf import OmegaConf  # noqa: E402

from drif.report import (LOWER_IS_BETTER, RULE_ROWS, load_runs, merge_runs, paired_stats,  # noqa: E402
                         route_differences, seed_batches, seed_parts, table1_md, write_blocks)

ROWS = ("drif", "tfpp", "drif_single", "tfpp_single")
#: preset (conf/smooth/<preset>.yaml) -> the name of its runs here; "bounds" ran first, as "<row>_smooth"
PRESETS = {"bounds": "{row}_smooth", "comfort": "{row}_comfort"}
METRICS = ("DS", "SR", "Comfort", "CRoute", "Coll_per_km", "Eff", "MA_mean")
PAIRED = ("DS", "SR", "CRoute", "Comfort")
#: per CPU type, the batches of seeds it made (machines.yaml), for drif.report.seed_parts
MACHINES = seed_batches(os.path.join(HERE, "..", "more_seeds", "machines.yaml"))


def pairs(runs: dict, smooth: dict) -> list:
    """(row, preset, seed, committed run, smoothed run) for every smoothed run, with its committed run."""
    out = []
    for row in ROWS:
        for preset, name in PRESETS.items():
            name = name.format(row=row)
            for seed in sorted(smooth.get(name, {})):
                if seed not in runs.get(row, {}):
                    sys.exit(f"runs/{name}/seed_{seed} has no ../sweep_narrow_heads/runs/{row}/seed_{seed} to compare with")
                out.append((row, preset, seed, runs[row][seed], smooth[name][seed]))
    return out


def runs_table(pp: list) -> str:
    lines = ["| row | seed | limits | " + " | ".join(METRICS) + " |", "|---|---|---|" + "---|" * len(METRICS)]
    done = set()
    for row, preset, seed, base, sm in sorted(pp, key=lambda p: (ROWS.index(p[0]), p[2], list(PRESETS).index(p[1]))):
        for label, run in (("off", base), (f"`{preset}`", sm)):
            if (row, seed, label) not in done:
                done.add((row, seed, label))
                lines.append(f"| `{row}` | {seed} | {label} | " + " | ".join(f"{run['metrics'][m]:.2f}" for m in METRICS) + " |")
    return "\n".join(lines)


def diff_table(pp: list) -> str:
    lines = ["| row | limits | metric | seeds | per-seed mean differences | on − off, paired | resolved? |",
             "|---|---|---|---|---|---|---|"]
    for row, preset in ((r, p) for r in ROWS for p in PRESETS):
        mine = {p[2]: p for p in pp if p[:2] == (row, preset)}
        for metric in PAIRED:
            for part in seed_parts(mine, MACHINES):
                runs = {"on": {s: mine[s][4] for s in part}, "off": {s: mine[s][3] for s in part}}
                lines.append(f"| `{row}` | `{preset}` | " + paired_row(runs, "on", "off", metric, part))
    return "\n".join(lines)


def paired_row(runs: dict, better: str, worse: str, metric: str, part) -> str:
    """The cells metric, seeds, per-seed mean differences, paired difference and its verdict."""
    diffs, per_seed = route_differences(runs, better, worse, metric)
    m, ci, _, _ = paired_stats(diffs, per_seed)
    sign = " (fewer is +)" if metric in LOWER_IS_BETTER else ""
    return (f"{metric}{sign} | {','.join(map(str, part))} | " + ", ".join(f"{d:+.2f}" for d in per_seed)
            + f" | {m:+.2f} ± {ci:.2f} | {'yes' if abs(m) > ci else 'no'} |")


#: Table I's claims between two learned rows: (better, worse)
ROW_PAIRS = (("drif", "tfpp"), ("drif", "drif_single"))


def rows_table(pp: list) -> str:
    """Table I's two claims between learned rows, drif - tfpp and drif - drif_single, with the
    limits off and under each preset both rows ran, over seeds 0-2, the others and all."""
    lines = ["| pair | limits | metric | seeds | per-seed mean differences | paired | resolved? |",
             "|---|---|---|---|---|---|---|"]
    for better, worse in ROW_PAIRS:
        for preset in ("off", *PRESETS):
            runs = {row: {p[2]: (p[3] if preset == "off" else p[4]) for p in pp
                          if p[0] == row and (preset == "off" or p[1] == preset)} for row in (better, worse)}
            for metric in ("DS", "SR", "CRoute"):
                for part in seed_parts(set(runs[better]) & set(runs[worse]), MACHINES):
                    sub = {k: {s: runs[k][s] for s in part} for k in runs}
                    lines.append(f"| `{better}` − `{worse}` | {'off' if preset == 'off' else f'`{preset}`'} | "
                                 + paired_row(sub, better, worse, metric, part))
    return "\n".join(lines)


def table1_with_limits(base: dict, smooth: dict, seeds=(0, 1, 2)) -> str:
    """Table I and its claims check as drif.report writes them, with every learned row's runs
    replaced by its ``+smooth=comfort`` runs (the rule rows as they are: the limits act on learned
    agents only; a learned row without them is missing), over ``seeds``: the default's, which
    every row has, or (None) every seed made with the limits."""
    names = OmegaConf.load(os.path.join(ABLATIONS, "table1.yaml")).rows
    runs = {n: (base[n] if n in RULE_ROWS else smooth[f"{n}_comfort"]) for n in names
            if (n in RULE_ROWS and n in base) or f"{n}_comfort" in smooth}
    if seeds is not None:
        runs = {n: {s: r for s, r in by_seed.items() if s in seeds} for n, by_seed in runs.items()}
    which = "every seed made with it" if seeds is None else f"seeds {','.join(map(str, seeds))}"
    return table1_md(runs, f"Table I with +smooth=comfort on every learned row, {which}", ABLATIONS)


CANDIDATES = ("off", "bounds", "margin", "margin_rise", "margin_rise_steer")
DS_SLACK = 1.0          # the rule: the highest mean Comfort among candidates within 1 DS of "off"


def chosen(val: dict) -> str | None:
    """The candidate the rule picks from the validation runs: the highest mean Comfort over the
    seeds among those whose mean DS is at least "off"'s minus ``DS_SLACK``."""
    mean = {c: {m: np.mean([r["metrics"][m] for r in val[f"val_{c}"].values()]) for m in ("DS", "Comfort")}
            for c in CANDIDATES if f"val_{c}" in val}
    if "off" not in mean:
        return None
    ok = [c for c in mean if c != "off" and mean[c]["DS"] >= mean["off"]["DS"] - DS_SLACK]
    return max(ok, key=lambda c: mean[c]["Comfort"]) if ok else None


def validation_table(val: dict) -> str:
    seeds = sorted(set().union(*(v for v in val.values())))
    lines = ["| candidate | " + " | ".join(f"DS seed {s} | Comfort seed {s}" for s in seeds) + " | mean DS | mean Comfort |",
             "|---|" + "---|---|" * len(seeds) + "---|---|"]
    for c in CANDIDATES:
        runs = val.get(f"val_{c}", {})
        if not runs:
            continue
        cells = [f"{runs[s]['metrics'][m]:.2f}" if s in runs else "--" for s in seeds for m in ("DS", "Comfort")]
        lines.append(f"| `{c}` | " + " | ".join(cells) + f" | {np.mean([r['metrics']['DS'] for r in runs.values()]):.2f}"
                     f" | {np.mean([r['metrics']['Comfort'] for r in runs.values()]):.2f} |")
    pick = chosen(val)
    return "\n".join(lines) + f"\n\nThe rule picks: **{pick or 'none'}**."


def main():
    val = load_runs(os.path.join(HERE, "validation"))
    base, smooth = merge_runs(os.path.join(HERE, "..", "sweep_narrow_heads"), os.path.join(HERE, "..", "more_seeds")), load_runs(HERE)
    pp = pairs(base, smooth)
    if not pp:
        sys.exit(f"no finished runs under {HERE}/runs/; make them with the command in README.md")
    readme = os.path.join(HERE, "README.md")
    write_blocks(readme, (("validation", validation_table(val)), ("runs", runs_table(pp)), ("pairs", diff_table(pp)),
                          ("rows", rows_table(pp)), ("table1", table1_with_limits(base, smooth)),
                          ("table1_all", table1_with_limits(base, smooth, seeds=None))))


if __name__ == "__main__":
    main()
