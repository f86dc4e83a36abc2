"""Writes this folder's "What exists" list into its README from the run folders (no simulation).

    python results/path_recipe/status.py

The runs this folder collected were the default's from the switch until 2026-12-19; they are
archived in ../wide_heads_recipe/runs/.
One row per run: its commit, wall time per stage (from run.json; "reused" where the stage's
artifact existed, "--" for a stage the run does not have: a rule-based row has no training), DS.
The sum is the measured part of the sweep: every shared artifact is built
by the first run that needs it, so the sum over a complete sweep made one run at a time is the
sweep's wall time (the rule rows' seeds 1-2 reuse the seed-0 evaluation and add nothing).
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.report import load_runs, wall_times, write_blocks  # noqa: E402

LEARNED = ("drif", "tfpp", "drif_single", "tfpp_single", "wo_static", "wo_risk", "r3", "r1_r2", "absolute", "stage2_aux")
RULE = ("expert", "sanity_stop", "sanity_cruise")


def table(runs) -> str:
    have = sum(len(runs.get(n, {})) for n in LEARNED)
    rules = sum(1 for n in RULE if 0 in runs.get(n, {}))
    return (wall_times(runs, order=LEARNED + RULE)
            + f"\n{have} of {3 * len(LEARNED)} learned runs and {rules} of {len(RULE)} rule rows exist.")


def main():
    write_blocks(os.path.join(HERE, "README.md"), (("status", table(load_runs(os.path.join(HERE, "..", "wide_heads_recipe")))),))


if __name__ == "__main__":
    main()
