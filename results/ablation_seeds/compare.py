"""Two more ablations at more seeds: DRiF against w/o Static and against Absolute, under the
OpenBLAS pin (no simulation).

    python results/ablation_seeds/compare.py      # prints the blocks and writes them into README.md

Seeds 0-2 of every row are the default's runs (../runs/<name>/seed_<s>); seeds 3 and up of
``drif`` are ../risk_seeds/' (runs/drif/seed_<s>), and those of ``wo_static`` and ``absolute``
this folder's, all made with the same code, pin, cache and machine type (drif.report's
``merge_runs`` joins the three). The blocks: DS per seed; for each pair, ``drif`` − the ablation
paired per route over each batch of seeds, the new seeds and all (../risk_seeds/compare.py's
``pair_table``, which reads the paper's gap from ablations/ablations.yaml), and the DS difference
by scenario type (its ``scenario_table``, one unit per seed); and, for every run here, whether it
drove on its seed's stage-1 checkpoint bytes of ``drif``'s run.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "..")
sys.path[:0] = [os.path.join(HERE, "..", "..", "src"), os.path.join(HERE, "..", "risk_seeds")]  # it adds what it imports
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from compare import BATCHES, DEFAULT_SEEDS, mate_digest_table, pair_table, scenario_table  # noqa: E402  (../risk_seeds/compare.py)
from drif.report import ds_by_seed_md, load_runs, merge_runs, write_blocks  # noqa: E402

BETTER = "drif"
#: ablation -> the paper's table that holds it beside drif (ablations/ablations.yaml)
PAIRS = {"wo_static": "static_risk", "absolute": "supervision"}


def main():
    runs = merge_runs(RESULTS, os.path.join(RESULTS, "risk_seeds"), HERE)
    here = load_runs(HERE)
    made = [n for n in PAIRS if set(here.get(n, {})) - set(DEFAULT_SEEDS)]
    if not made:
        sys.exit("no finished wo_static or absolute run of seed 3 or up in runs/ here; make them with the command in README.md")
    blocks = [("seeds", ds_by_seed_md(runs, (BETTER, *made)))]
    for name in made:
        blocks += [(f"pairs_{name}", pair_table(runs, PAIRS[name], BETTER, name, BATCHES)),
                   (f"scenarios_{name}", scenario_table(runs, BETTER, name))]
    blocks.append(("digests", mate_digest_table(here, PAIRS, runs[BETTER])))
    write_blocks(os.path.join(HERE, "README.md"), blocks)


if __name__ == "__main__":
    main()
