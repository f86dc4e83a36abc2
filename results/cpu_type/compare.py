"""Prints the tables of this experiment's README from the run folders (no simulation, no training).

    python results/cpu_type/compare.py

Rows: `drif` of the next recipe (now the default) as the AMD EPYC made it (../runs/drif/seed_<s>) and
as the Intel Xeon made it (runs/drif/seed_<s>, the same command), for each seed made here; then,
per seed, every Xeon-made row of ../runs paired against each of the two. The paired differences use
drif.report.paired, as the claims checks do.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path[:0] = [os.path.join(ROOT, "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.report import load_runs, paired_cells  # noqa: E402


def main():
    recipe = load_runs(os.path.join(HERE, ".."))
    xeon = load_runs(HERE)["drif"]
    print("| run | seed | CPU | torch | stage 1 | stage 2 s | eval s | evaluation key | val ADE | val pair acc | DS | SR | CRoute | Coll./km |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for seed in sorted(xeon):
        for name, r in (("drif (EPYC)", recipe["drif"][seed]), ("drif (Xeon)", xeon[seed])):
            p, m = r["provenance"], r["metrics"]
            cpu, w, val = p["cpu"], p["wall_time_s"], p.get("val_metrics") or {}
            print(f"| `{name}` | {seed} | {cpu['model']} | {cpu['torch_cpu']} | `{os.path.basename(p['artifacts']['stage1'])}` | "
                  f"{w['stage2']:.0f} | {w['eval']:.0f} | `{p['evaluation']['key']}` | {val.get('ADE', float('nan')):.3f} | "
                  f"{val.get('pair_acc', float('nan')):.3f} | {m['DS']:.2f} | {m['SR']:.2f} | {m['CRoute']:.2f} | {m['Coll_per_km']:.2f} |")
    print()
    print("| comparison | seed | DS | SR | CRoute |")
    print("|---|---|---|---|---|")
    for seed in sorted(xeon):
        runs = {"drif (EPYC)": recipe["drif"][seed], "drif (Xeon)": xeon[seed]}
        rows = sorted(n for n, seeds in recipe.items() if seed in seeds and n != "drif"
                      and "Xeon" in (seeds[seed]["provenance"].get("cpu") or {}).get("model", ""))
        runs.update({n: recipe[n][seed] for n in rows})
        pairs = [("drif (Xeon)", "drif (EPYC)")] + [(c, n) for n in rows for c in ("drif (EPYC)", "drif (Xeon)")]
        for better, worse in pairs:
            part = {k: {seed: runs[k]} for k in (better, worse)}
            print(f"| `{better}` − `{worse}` | {seed} | " + " | ".join(paired_cells(part, better, worse)) + " |")


if __name__ == "__main__":
    main()
