"""Does the moving average leave the training alone? Compares, seed by seed, the trained weights a
run here ends with (``checkpoints/last.pt``'s ``model``; ``final.pt`` holds the average) with the
default's run's ``final.pt`` (no simulation).

    python results/ema/same_training.py

Checkpoints are not committed, so it reads the seeds whose checkpoints both folders hold on this
machine (the default's: ../more_seeds/runs/drif/seed_<s>/checkpoints, ../runs/drif/seed_<s>/checkpoints)
and says which it could not read.
"""
import glob
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

import torch  # noqa: E402


def default_final(seed: int) -> str | None:
    for folder in ("runs", os.path.join("more_seeds", "runs")):
        p = os.path.join(HERE, "..", folder, "drif", f"seed_{seed}", "checkpoints", "final.pt")
        if os.path.exists(p):
            return p
    return None


def main():
    seeds = sorted(int(p.split("_")[-1]) for p in glob.glob(os.path.join(HERE, "runs", "drif", "seed_*")))
    if not seeds:
        sys.exit("no runs in results/ema/runs/drif; make them with the command in README.md")
    for s in seeds:
        if not os.path.exists(os.path.join(HERE, "runs", "drif", f"seed_{s}", "run.json")):
            print(f"seed {s}: not finished")
            continue
        last = os.path.join(HERE, "runs", "drif", f"seed_{s}", "checkpoints", "last.pt")
        other = default_final(s)
        if not os.path.exists(last) or other is None:
            print(f"seed {s}: {'no last.pt here' if not os.path.exists(last) else 'no default checkpoint on this machine'}")
            continue
        here = torch.load(last, map_location="cpu", weights_only=False)
        trained, avg = here["model"], here["ema"]
        ref = torch.load(other, map_location="cpu", weights_only=False)["model"]
        same = set(trained) == set(ref) and all(torch.equal(trained[k], ref[k]) for k in ref)
        floats = [k for k in trained if trained[k].is_floating_point()]
        kept = sorted({k.split(".")[0] for k in floats if torch.equal(avg[k], trained[k])})
        print(f"seed {s}: trained weights {'equal to' if same else 'DIFFERENT from'} the default's final.pt; "
              f"the average differs from them in {sum(not torch.equal(avg[k], trained[k]) for k in floats)} of "
              f"{len(floats)} tensors (equal: {', '.join(kept) or 'none'})")


if __name__ == "__main__":
    main()
