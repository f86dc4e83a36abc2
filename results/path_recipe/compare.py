"""Prints each row of the next recipe against the same row under the recipe before (no simulation).

    python results/path_recipe/compare.py      # prints the table and writes it into README.md

The next recipe's runs were the default's from the switch until 2026-12-19, when the default's static
and risk heads were narrowed; they are archived in ../wide_heads_recipe/runs. The recipe before it,
called "current" below as when this was written, is archived in ../blind_recipe/runs.
For every variant with runs in both: DS per
seed under each recipe, and the paired per-route difference next - current (drif.report.paired,
as the claims checks compute it), per seed and pooled over the seeds both have. Runs made on
CPUs of different feature levels drove suites that differ in 11 of 220 routes; the pairs use
the shared routes only, and the last column says how many there were.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.report import load_runs, paired, write_blocks  # noqa: E402


def table() -> str:
    nxt = load_runs(os.path.join(HERE, "..", "wide_heads_recipe"))
    cur = load_runs(os.path.join(HERE, "..", "blind_recipe"))
    lines = ["| row | seeds | DS current recipe | DS next recipe | paired DS next - current, per seed | pooled | routes |",
             "|---|---|---|---|---|---|---|"]
    for name in sorted(set(nxt) & set(cur)):
        seeds = sorted(set(nxt[name]) & set(cur[name]))
        if not seeds:
            continue
        per = []
        for s in seeds:
            r = paired({"next": {s: nxt[name][s]}, "cur": {s: cur[name][s]}}, "next", "cur", "DS")
            per.append(f"{r[0]:+.2f} ± {r[1]:.2f}")
        pooled = paired({"next": {s: nxt[name][s] for s in seeds}, "cur": {s: cur[name][s] for s in seeds}},
                        "next", "cur", "DS")
        ds = lambda runs: ", ".join(f"{runs[name][s]['metrics']['DS']:.2f}" for s in seeds)  # noqa: E731
        lines.append(f"| `{name}` | {', '.join(map(str, seeds))} | {ds(cur)} | {ds(nxt)} | {'; '.join(per)} "
                     f"| {pooled[0]:+.2f} ± {pooled[1]:.2f} | {pooled[2]} |")
    return "\n".join(lines)


def main():
    write_blocks(os.path.join(HERE, "README.md"), (("compare", table()),))


if __name__ == "__main__":
    main()
