"""A moving average of stage 2's weights: ``train.stage2.ema=0.998`` against the default's trained
weights (no simulation); the blocks of ../lr_schedule/compare.py for this folder.

    python results/ema/compare.py      # prints the blocks and writes them into README.md
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "lr_schedule")]
import compare  # noqa: E402  (../lr_schedule/compare.py)

if __name__ == "__main__":
    compare.main(HERE, arms=("ema", "none", "0.998"), labels=("trained-weights", "moving-average"),
                 name="the moving average")
