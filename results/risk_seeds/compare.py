"""The risk branch at more seeds: DRiF against w/o Risk under the OpenBLAS pin (no simulation).

    python results/risk_seeds/compare.py      # prints the blocks and writes them into README.md

Seeds 0-2 are the default's runs (../runs/<name>/seed_<s>); seeds 3 and up are this folder's
(runs/<name>/seed_<s>), made with the same code, pin and machine type (drif.report's
``merge_runs`` joins the two). Three blocks: DS per seed; ``drif`` − ``wo_risk`` paired per route
(drif.report's ``route_differences`` and ``paired_stats``, as the claims checks compute them)
over each batch of seeds, the new seeds and all, with the per-seed mean differences, their
standard deviation and the seeds a gap of the paper's size and of ours would take
(``seeds_to_resolve``); the DS difference by scenario type (../sweep_narrow_heads/by_scenario.py's
``scenario_means``, one unit per seed); and, for every ``drif`` run here, whether it retrained the checkpoint
bytes of ../more_seeds/' run of the same seed (made before the pin) and how many of its 220
routes it drove otherwise.
"""
import os
import sys

import numpy as np
from omegaconf import OmegaConf

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "..")
sys.path[:0] = [os.path.join(HERE, "..", "..", "src"), os.path.join(HERE, "..", "sweep_narrow_heads"),
                os.path.join(HERE, "..", "sweep_from_nothing")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from by_scenario import scenario_means  # noqa: E402
from drif.report import (ds_by_seed_md, equal_records, load_runs, mean_ci, merge_runs, paired_stats, route_differences,  # noqa: E402
                         seed_parts, seeds_to_resolve, write_blocks)

BETTER, WORSE = "drif", "wo_risk"
METRICS = ("DS", "SR", "CRoute")
#: the batches of seeds read apart, for drif.report.seed_parts: the default's, and the two made
#: here (read together too)
DEFAULT_SEEDS = (0, 1, 2)
BATCHES = ((DEFAULT_SEEDS,), ((3, 4, 5), (9, 10, 11)))


def paper_gaps(table: str = "static_risk", better: str = BETTER, worse: str = WORSE) -> dict:
    """metric -> the paper's ``better`` - ``worse`` in ablation ``table``, from
    ablations/ablations.yaml (what the report reads); the ablation tables give no CRoute."""
    t = OmegaConf.load(os.path.join(HERE, "..", "..", "ablations", "ablations.yaml"))
    rows = t.tables[table].rows
    return {c: rows[better].paper[i] - rows[worse].paper[i] for i, c in enumerate(t.columns)}


def pair_table(runs: dict, table: str = "static_risk", better: str = BETTER, worse: str = WORSE,
               batches=BATCHES) -> str:
    """``better`` - ``worse`` paired per route, per metric, over each of ``seed_parts``' seed sets."""
    gaps = paper_gaps(table, better, worse)
    lines = [f"| metric | seeds | per-seed mean differences | sd | `{better}` − `{worse}`, paired, pooled | paper | "
             "paper's gap inside ours? | resolved? | seeds to resolve the paper's gap | seeds to resolve ours |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for metric in METRICS:
        gap = gaps.get(metric)
        for part in seed_parts(set(runs[better]) & set(runs[worse]), batches):
            sub = {k: {s: runs[k][s] for s in part} for k in (better, worse)}
            diffs, per_seed = route_differences(sub, better, worse, metric)
            m, ci, _, n = paired_stats(diffs, per_seed)
            sd = float(np.std(per_seed, ddof=1)) if n > 1 else None
            need = (lambda g: "--" if sd is None or g is None else str(seeds_to_resolve(sd, g) or "more than 20"))
            lines.append(f"| {metric} | {','.join(map(str, part))} | " + ", ".join(f"{d:+.2f}" for d in per_seed)
                         + f" | {'--' if sd is None else f'{sd:.2f}'} | {m:+.2f} ± {ci:.2f} | "
                         + ("--" if gap is None else f"{gap:+.2f}") + " | "
                         + ("--" if gap is None else ("yes" if abs(m - gap) <= ci else "no"))
                         + f" | {'yes' if abs(m) > ci else 'no'} | {need(gap)} | {need(m)} |")
    return "\n".join(lines)


def scenario_table(runs: dict, better: str = BETTER, worse: str = WORSE) -> str:
    """``better`` - ``worse`` DS by scenario type: one unit per seed (the type's routes, route for route)."""
    seeds = sorted(set(runs[better]) & set(runs[worse]))
    units = {s: scenario_means(runs[better][s]["records"], runs[worse][s]["records"]) for s in seeds}
    counts: dict = {}
    for r in runs[better][seeds[0]]["records"]:
        counts[r["scenario_name"]] = counts.get(r["scenario_name"], 0) + 1
    lines = ["| scenario | routes | " + " | ".join(f"s{s}" for s in seeds) + " | mean ± 95 % t interval | units < 0 |",
             "|---|---|" + "---|" * (len(seeds) + 2)]
    for scen in sorted(counts):
        vals = [units[s].get(scen) for s in seeds]
        m, ci = mean_ci(vals)
        lines.append(f"| {scen} | {counts[scen]} | " + " | ".join(f"{v:+.1f}" for v in vals)
                     + f" | {m:+.2f} ± {'--' if ci is None else f'{ci:.2f}'} | {sum(v < 0 for v in vals)} of {len(vals)} |")
    return "\n".join(lines)


def shared_stage1(run: dict, mate: dict | None) -> str:
    """"yes" where ``mate`` drove on ``run``'s stage-1 checkpoint bytes, "no" where not, "--" without a mate."""
    if mate is None:
        return "--"
    return "yes" if (mate["provenance"].get("checkpoint_sha256", {}).get("stage1")
                     == run["provenance"].get("checkpoint_sha256", {}).get("stage1")) else "no"


def mate_digest_table(here: dict, names, drif_runs: dict) -> str:
    """For each run of ``names`` in ``here``: its checkpoint digests, its DS, and whether it drove on
    ``drif``'s stage-1 bytes of its seed (``shared_stage1``): the other seed folders' digests block."""
    lines = ["| row | seed | stage 1 | `drif`'s stage 1 of the seed? | stage 2 | DS |", "|---|---|---|---|---|---|"]
    for name in names:
        for s in sorted(here.get(name, {})):
            run = here[name][s]
            dig = run["provenance"].get("checkpoint_sha256", {})
            lines.append(f"| `{name}` | {s} | {dig.get('stage1')} | {shared_stage1(run, drif_runs.get(s))} | "
                         f"{dig.get('stage2')} | {run['metrics']['DS']:.2f} |")
    return "\n".join(lines)


def digest_table(here: dict, before: dict) -> str:
    lines = ["| seed | stage 1 (`wo_risk`'s too?) | stage 2 | the same bytes as ../more_seeds/? | routes driven otherwise | "
             "DS here | DS there |", "|---|---|---|---|---|---|---|"]
    for s in sorted(here.get(BETTER, {})):
        run, old = here[BETTER][s], before.get(BETTER, {}).get(s)
        dig = run["provenance"].get("checkpoint_sha256", {})
        shared = shared_stage1(run, here.get(WORSE, {}).get(s))
        if old is None:
            lines.append(f"| {s} | {dig.get('stage1')} ({shared}) | {dig.get('stage2')} | -- (no run there) | -- | "
                         f"{run['metrics']['DS']:.2f} | -- |")
            continue
        same = "yes" if old["provenance"].get("checkpoint_sha256") == dig else "no"
        eq, both = equal_records(run["records"], old["records"])
        lines.append(f"| {s} | {dig.get('stage1')} ({shared}) | {dig.get('stage2')} | {same} | {both - eq} of {both} | "
                     f"{run['metrics']['DS']:.2f} | {old['metrics']['DS']:.2f} |")
    return "\n".join(lines)


def main():
    runs = merge_runs(RESULTS, HERE)
    if not all(set(runs.get(n, {})) - set(DEFAULT_SEEDS) for n in (BETTER, WORSE)):
        sys.exit("no finished drif or wo_risk run of seed 3 or up in runs/ here; make them with the command in README.md")
    write_blocks(os.path.join(HERE, "README.md"),
                 (("seeds", ds_by_seed_md(runs, (BETTER, WORSE))), ("pairs", pair_table(runs)), ("scenarios", scenario_table(runs)),
                  ("digests", digest_table(load_runs(HERE), load_runs(os.path.join(RESULTS, "more_seeds"))))))


if __name__ == "__main__":
    main()
