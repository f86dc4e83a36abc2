"""Writes this folder's "What exists" list into its README from the run folders (no simulation).

    python results/path_recipe/status.py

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

from drif.report import load_runs, write_block  # noqa: E402

LEARNED = ("drif", "tfpp", "drif_single", "tfpp_single", "wo_static", "wo_risk", "r3", "r1_r2", "absolute", "stage2_aux")
RULE = ("expert", "sanity_stop", "sanity_cruise")
STAGES = ("collect", "label", "stage1", "stage2", "eval")


def table(runs) -> str:
    lines = ["| run | seed | commit | " + " | ".join(f"{s} s" for s in STAGES) + " | total s | DS |",
             "|---|---|---|" + "---|" * (len(STAGES) + 2)]
    total = 0.0
    for name in [n for n in LEARNED + RULE if n in runs] + sorted(set(runs) - set(LEARNED + RULE)):
        for seed in sorted(runs[name]):
            p = runs[name][seed]["provenance"]
            w, reused = p["wall_time_s"], set(p.get("reused_stages") or ())
            if (p.get("evaluation") or {}).get("reused"):
                reused.add("eval")
            cells = ["--" if s not in w else "reused" if s in reused else f"{w[s]:.0f}" for s in STAGES]   # -- : no such stage
            t = sum(w.get(s, 0.0) for s in STAGES if s not in reused)
            total += t
            lines.append(f"| `{name}` | {seed} | {p.get('git_sha', '?')[:7]} | " + " | ".join(cells)
                         + f" | {t:.0f} | {runs[name][seed]['metrics']['DS']:.2f} |")
    have = sum(len(runs.get(n, {})) for n in LEARNED)
    lines += ["", f"{have} of {3 * len(LEARNED)} learned runs and "
              f"{sum(1 for n in RULE if 0 in runs.get(n, {}))} of {len(RULE)} rule rows exist; "
              f"their wall times sum to {total:.0f} s ({total / 3600:.2f} h)."]
    return "\n".join(lines)


def main():
    text = table(load_runs(HERE))
    write_block(os.path.join(HERE, "README.md"), "status", text)
    print(text)


if __name__ == "__main__":
    main()
