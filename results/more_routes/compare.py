"""Twice the training routes (``scale.train_routes=440``) against the default's 220, for `drif`
(no simulation): the rule written in README.md before the runs.

    python results/more_routes/compare.py      # prints the blocks and writes them into README.md

Runs: this folder's (runs/drif/seed_<s>) against the default's twelve seeds, ../sweep_narrow_heads/runs/ (0-2, the sweep
before the OpenBLAS pin, archived) and
../more_seeds/runs/ (3-11). A seed here trains on other data than the default's seed of the same
number, so the comparison is between the seed means (Welch), not paired. Blocks: the runs seed by
seed with their validation metrics and stage times (``seeds``); the two means, the spread and the
rule's verdicts (``rule``).
"""
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

import numpy as np  # noqa: E402

from drif.report import VAL_METRICS, load_runs, merge_runs, t975, write_blocks  # noqa: E402

METRICS = ("DS", "SR", "CRoute")
STAGES = ("collect", "label", "stage1", "stage2", "eval")
#: F(11, n - 1)'s 97.5 % points for n seeds here against the default's twelve
#: (scipy.stats.f.ppf(0.975, 11, n - 1): 39.41, 14.37, 8.79)
F_CRIT = {3: 39.41, 4: 14.37, 5: 8.79}
DEFAULT_SEEDS = 12


def seeds_table(runs: dict) -> str:
    out = ["| seed | commit | " + " | ".join(METRICS) + " | " + " | ".join(VAL_METRICS) + " | "
           + " | ".join(f"{s} s" for s in STAGES) + " |", "|---|---|" + "---|" * (len(METRICS) + len(VAL_METRICS) + len(STAGES))]
    for s in sorted(runs):
        m, p = runs[s]["metrics"], runs[s]["provenance"]
        val, wall = p.get("val_metrics", {}), p.get("wall_time_s", {})
        out.append(f"| {s} | {p.get('git_sha', '')[:7]} | " + " | ".join(f"{m[k]:.2f}" for k in METRICS) + " | "
                   + " | ".join(f"{val[k]:.3f}" if k in val else "--" for k in VAL_METRICS) + " | "
                   + " | ".join(f"{wall.get(k, 0):.0f}" for k in STAGES) + " |")
    return "\n".join(out)


def welch(a: list, b: list) -> tuple[float, float, float]:
    """mean(a) - mean(b), its 95 % half-width (Welch; t at the Welch degrees of freedom rounded
    down) and those degrees of freedom."""
    va, vb = np.var(a, ddof=1) / len(a), np.var(b, ddof=1) / len(b)
    df = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    return float(np.mean(a) - np.mean(b)), float(t975(max(1, math.floor(df))) * math.sqrt(va + vb)), float(df)


def rule(default: dict, here: dict) -> str:
    n = len(here)
    out = ["| metric | the default, 220 routes (12 seeds) | 440 routes | difference (Welch 95 %) | resolved? |",
           "|---|---|---|---|---|"]
    for k in METRICS + tuple(f"val {v}" for v in VAL_METRICS):
        get = ((lambda r, k=k: r["metrics"][k]) if k in METRICS
               else (lambda r, k=k: r["provenance"].get("val_metrics", {}).get(k[4:])))
        a = [get(r) for r in here.values()]
        b = [get(r) for r in default.values()]
        if None in a or None in b:
            continue
        d, ci, df = welch(a, b)
        out.append(f"| {k} | {np.mean(b):.3f} ± sd {np.std(b, ddof=1):.3f} | {np.mean(a):.3f} ± sd {np.std(a, ddof=1):.3f} | "
                   f"{d:+.3f} ± {ci:.3f} | {'yes' if abs(d) > ci else 'no'} |")
        if k == "DS":                                   # the rule's metric
            ds_here, ds_def, ds_diff = a, b, (d, ci, df)
    d, ci, df = ds_diff
    sd_here, sd_def = float(np.std(ds_here, ddof=1)), float(np.std(ds_def, ddof=1))
    ratio = sd_def ** 2 / sd_here ** 2
    ds_verdict = "raises DS" if d - ci > 0 else "lowers DS" if d + ci < 0 else "unresolved"
    if n < 3:       # the rule asks for three seeds at least
        ds_verdict = f"{ds_verdict} at {n} seeds, fewer than the rule's three: a measurement, not its verdict"
    out += ["", f"- DS (the rule, written before the runs): {d:+.2f} ± {ci:.2f} (Welch, {df:.1f} degrees of freedom): "
            f"twice the routes **{ds_verdict}**"]
    if n in F_CRIT and len(default) == DEFAULT_SEEDS:
        crit = F_CRIT[n]
        spread = "shrinks" if ratio > crit else "unresolved"
        out.append(f"- spread: sd {sd_here:.2f} against {sd_def:.2f}, variance ratio {ratio:.2f} against F(11, {n - 1}) "
                   f"= {crit}: the spread **{spread}**")
    else:
        out.append(f"- spread: sd {sd_here:.2f} against {sd_def:.2f}, variance ratio {ratio:.2f} "
                   f"(the rule was written for 3-5 seeds here and {DEFAULT_SEEDS} default ones; these are {n} and {len(default)})")
    return "\n".join(out)


def main():
    default = merge_runs(os.path.join(HERE, "..", "sweep_narrow_heads"), os.path.join(HERE, "..", "more_seeds"))["drif"]
    here = load_runs(HERE).get("drif", {})
    if len(here) < 2:
        sys.exit("fewer than two drif runs in results/more_routes/runs; make them with the command in its README.md")
    bad = [s for s, r in here.items() if "scale.train_routes=440" not in r["provenance"].get("command", "")]
    if bad:
        sys.exit(f"results/more_routes/runs/drif/seed_{bad[0]} was not made with scale.train_routes=440; remove it")
    write_blocks(os.path.join(HERE, "README.md"), [("seeds", seeds_table(here)), ("rule", rule(default, here))])


if __name__ == "__main__":
    main()
