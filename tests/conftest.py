import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "src"))
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels before they load)
