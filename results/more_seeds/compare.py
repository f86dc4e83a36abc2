"""Table I's comparisons of DRiF with a learned row at more seeds than the default's three:
multi-frame DRiF against multi-frame TF++, single-frame DRiF and single-frame TF++ (no simulation).

    python results/more_seeds/compare.py      # prints the tables and writes them into README.md

Seeds 0-2 are the default's runs as they were before the OpenBLAS pin
(../sweep_narrow_heads/runs/<name>/seed_<s>, the sweep archived there); seeds 3 and up
are this folder's (runs/<name>/seed_<s>), made with the same command and commit (drif.report's
``merge_runs`` joins the two), each batch of seeds on the CPU type machines.yaml names (another
type can train other weights: ../cpu_type/).
For each pair of rows: DS per seed, and the paired per-route differences (drif.report's
``route_differences`` and ``paired_stats``, as the claims checks compute them) over each batch
of seeds, each CPU type's batches together and all of them (each where the pair has it), with the
per-seed mean differences and their standard deviation. The seed-spread table of the default's report
predicted, from seeds 0-2, how many seeds would resolve the paper's gap; this measures it.
"""
import os
import sys

import numpy as np
from omegaconf import OmegaConf

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.report import (LOWER_IS_BETTER, ds_by_seed_md, merge_runs, paired_stats, route_differences, seed_batches, seed_parts,  # noqa: E402
                         table1_md, write_blocks)

#: (better, worse): Table I's claims between learned rows (tfpp_single: the "best non-expert row" chain)
PAIRS = (("drif", "tfpp"), ("drif", "drif_single"), ("drif", "tfpp_single"))
METRICS = ("DS", "SR", "CRoute")
#: per CPU type, the batches of seeds it made (machines.yaml), for drif.report.seed_parts
MACHINES = seed_batches(os.path.join(HERE, "machines.yaml"))


def paper_gap(t1, better: str, worse: str, metric: str) -> float:
    """The paper's better - worse on ``metric``, from ``t1``: ablations/table1.yaml (what the report reads)."""
    col = list(t1.columns).index(metric)
    gap = t1.rows[better].paper[col] - t1.rows[worse].paper[col]
    return -gap if metric in LOWER_IS_BETTER else gap


def pair_table(runs: dict) -> str:
    lines = ["| pair | metric | seeds | per-seed mean differences | sd | paired, pooled | paper | paper's gap inside ours? | resolved? |",
             "|---|---|---|---|---|---|---|---|---|"]
    t1 = OmegaConf.load(os.path.join(HERE, "..", "..", "ablations", "table1.yaml"))
    for better, worse in PAIRS:
        parts = seed_parts(set(runs[better]) & set(runs[worse]), MACHINES)
        for metric in METRICS:
            gap = paper_gap(t1, better, worse, metric)
            for part in parts:
                sub = {k: {s: runs[k][s] for s in part} for k in (better, worse)}
                diffs, per_seed = route_differences(sub, better, worse, metric)
                m, ci, _, n = paired_stats(diffs, per_seed)
                sd = f"{np.std(per_seed, ddof=1):.2f}" if n > 1 else "--"
                paper, inside = f"{gap:+.2f}", "yes" if abs(m - gap) <= ci else "no"
                lines.append(f"| `{better}` − `{worse}` | {metric} | {','.join(map(str, part))} | "
                             + ", ".join(f"{d:+.2f}" for d in per_seed)
                             + f" | {sd} | {m:+.2f} ± {ci:.2f} | {paper} | {inside} | {'yes' if abs(m) > ci else 'no'} |")
    return "\n".join(lines)


def main():
    runs = merge_runs(os.path.join(HERE, "..", "sweep_narrow_heads"), HERE)
    missing = sorted({n for p in PAIRS for n in p} - set(runs))
    if missing:
        sys.exit(f"no finished {missing[0]} run in ../sweep_narrow_heads/runs/ or runs/ here; make it with the command in README.md")
    readme = os.path.join(HERE, "README.md")
    t1 = table1_md(runs, "Table I over every seed made (seeds 0-2 from ../sweep_narrow_heads/runs/, 3 and up from runs/ here)",
                   os.path.join(HERE, "..", "..", "ablations"))
    write_blocks(readme, (("seeds", ds_by_seed_md(runs, {n for p in PAIRS for n in p})), ("pairs", pair_table(runs)), ("table1", t1)))


if __name__ == "__main__":
    main()
