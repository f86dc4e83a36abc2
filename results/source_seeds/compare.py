"""The risk sources at more seeds: R3, R1 + R2 and R1 + R2 + R3 (``drif``), under the OpenBLAS
pin (no simulation).

    python results/source_seeds/compare.py      # prints the blocks and writes them into README.md

Seeds 0-2 of every row are the default's runs (../runs/<name>/seed_<s>); seeds 3 and up of
``drif`` are ../risk_seeds/' (runs/drif/seed_<s>), and those of ``r3`` and ``r1_r2`` this
folder's, all made with the same code, pin, cache and machine type (drif.report's ``merge_runs``
joins the three). The blocks: DS per seed; the paper's chain claim "R3 < R1+R2 < R1+R2+R3 on DS"
as drif.report's claims check reads it (its weakest link) over the seeds all three rows share;
for each link of the chain and end to end, the paired per-route difference over each batch of
seeds, the new seeds and all (../risk_seeds/compare.py's ``pair_table``, which reads the paper's
gap from ablations/ablations.yaml), and the DS difference by scenario type (its
``scenario_table``, one unit per seed); and, for every run here, whether it drove on its seed's
stage-1 checkpoint bytes of ``drif``'s run.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "..")
sys.path[:0] = [os.path.join(HERE, "..", "..", "src"), os.path.join(HERE, "..", "risk_seeds")]  # it adds what it imports
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from compare import BATCHES, DEFAULT_SEEDS, mate_digest_table, pair_table, scenario_table  # noqa: E402  (../risk_seeds/compare.py)
from drif.report import claim_line, claims_check, ds_by_seed_md, load_runs, merge_runs, write_blocks  # noqa: E402

TABLE = "risk_sources"
ROWS = ("r3", "r1_r2", "drif")
#: (better, worse): the chain's two links, then its two ends
PAIRS = (("r1_r2", "r3"), ("drif", "r1_r2"), ("drif", "r3"))


def claim_block(runs: dict) -> str:
    """The risk-sources table's claims check over the seeds every row has, as drif.report writes it."""
    seeds = sorted(set.intersection(*(set(runs[n]) for n in ROWS)))
    sub = {n: {s: runs[n][s] for s in seeds} for n in ROWS}
    return "\n".join(claim_line(*c) for c in claims_check(sub, TABLE))


def main():
    runs = merge_runs(RESULTS, os.path.join(RESULTS, "risk_seeds"), HERE)
    here = load_runs(HERE)
    if not any(set(here.get(n, {})) - set(DEFAULT_SEEDS) for n in ROWS[:2]):
        sys.exit("no finished r3 or r1_r2 run of seed 3 or up in runs/ here; make them with the command in README.md")
    blocks = [("seeds", ds_by_seed_md(runs, ROWS)), ("claim", claim_block(runs))]
    for better, worse in PAIRS:
        blocks += [(f"pairs_{better}_{worse}", pair_table(runs, TABLE, better, worse, BATCHES)),
                   (f"scenarios_{better}_{worse}", scenario_table(runs, better, worse))]
    blocks.append(("digests", mate_digest_table(here, ROWS[:2], runs["drif"])))
    write_blocks(os.path.join(HERE, "README.md"), blocks)


if __name__ == "__main__":
    main()
