"""Writes the tables of this experiment's README from the run folders (no simulation, no training).

    python results/cpu_type/compare.py      # prints the tables and writes them into README.md

Three sets of `drif` runs of the default recipe, all with the same command and seed:

- "EPYC, before f6a1bb3": the rows the default's tables held until they were replaced
  (before_refactor/runs/drif/seed_<s>), made on an AMD EPYC (AVX2) before the refactor f6a1bb3;
- "EPYC, current": the default's rows until 2026-12-19 (../wide_heads_recipe/runs/drif/seed_<s>), made
  on an AMD EPYC after it;
- "Xeon": made on an Intel Xeon (AVX-512) after it (runs/drif/seed_<s>), seeds 0 and 2.

Then the paired differences between them (per seed and pooled over the seeds both have), and,
per seed, every Xeon-made row of ../wide_heads_recipe/runs against the EPYC's current `drif` and the Xeon's.
The paired differences use drif.report.paired, as the claims checks do.

Last (block ``narrow``), controls with today's 16-channel heads: `tfpp_single` remade on another
Xeon (narrow_heads/runs/tfpp_single/seed_<s>) and on an AMD EPYC of family 26 (zen5/runs/...)
against the family-25 EPYC's run of the same seed in ../more_seeds/runs/, and seed 0 of Table I's
four learned rows and two rule rows remade from an empty cache at later commits on an AVX2 EPYC
of family 25, model 1 (epyc_f25m1/runs/...) against the sweep's runs in ../sweep_narrow_heads/runs/ (archived: the sweep before the OpenBLAS
pin; ``REMADE``).
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path[:0] = [os.path.join(ROOT, "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.report import equal_records, load_runs, paired_cells, stage2_digest, write_blocks  # noqa: E402

PRE, CUR, XEON = "drif (EPYC, before f6a1bb3)", "drif (EPYC, current)", "drif (Xeon)"


def runs_table(sets: dict) -> str:
    lines = ["| run | seed | commit | CPU | torch | stage 1 | stage 2 s | eval s | evaluation key | val ADE | val pair acc | DS | SR | CRoute | Coll./km |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for seed in sorted(set().union(*(s.keys() for s in sets.values()))):
        for name, by_seed in sets.items():
            if seed not in by_seed:
                continue
            p, m = by_seed[seed]["provenance"], by_seed[seed]["metrics"]
            cpu, w, val = p["cpu"], p["wall_time_s"], p.get("val_metrics") or {}
            lines.append(
                f"| `{name}` | {seed} | {p['git_sha'][:7]} | {cpu['model']} | {cpu['torch_cpu']} | "
                f"`{os.path.basename(p['artifacts']['stage1'])}` | {w['stage2']:.0f} | {w['eval']:.0f} | "
                f"`{p['evaluation']['key']}` | {val.get('ADE', float('nan')):.3f} | {val.get('pair_acc', float('nan')):.3f} | "
                f"{m['DS']:.2f} | {m['SR']:.2f} | {m['CRoute']:.2f} | {m['Coll_per_km']:.2f} |")
    return "\n".join(lines)


def controls_table(sets: dict) -> str:
    lines = ["| comparison | what differs | seed | DS | SR | CRoute |", "|---|---|---|---|---|---|"]
    for better, worse, what in ((CUR, PRE, "the code (and a rebuilt stage 1)"),
                                (XEON, CUR, "the CPU type (same code)"),
                                (XEON, PRE, "both")):
        seeds = sorted(set(sets[better]) & set(sets[worse]))
        for part in [[s] for s in seeds] + [seeds]:
            runs = {k: {s: sets[k][s] for s in part} for k in (better, worse)}
            label = str(part[0]) if len(part) == 1 else "pooled " + ", ".join(map(str, part))
            lines.append(f"| `{better}` − `{worse}` | {what} | {label} | " + " | ".join(paired_cells(runs, better, worse)) + " |")
    return "\n".join(lines)


def xeon_rows_table(recipe: dict, sets: dict) -> str:
    lines = ["| comparison | seed | DS | SR | CRoute |", "|---|---|---|---|---|"]
    for seed in sorted(sets[XEON]):
        rows = sorted(n for n, seeds in recipe.items() if seed in seeds and n != "drif"
                      and "Xeon" in (seeds[seed]["provenance"].get("cpu") or {}).get("model", ""))
        runs = {CUR: sets[CUR], XEON: sets[XEON]} | {n: recipe[n] for n in rows}
        for n in rows:
            for c in (CUR, XEON):
                part = {k: {seed: runs[k][seed]} for k in (c, n)}
                lines.append(f"| `{c}` − `{n}` | {seed} | " + " | ".join(paired_cells(part, c, n)) + " |")
    return "\n".join(lines)


#: folder here -> (the CPU type its remade runs were made on, the folder of the runs they remake)
REMADE = {"narrow_heads": ("Xeon", "more_seeds"), "zen5": ("EPYC fam. 26", "more_seeds"),
          "epyc_f25m1": ("EPYC fam. 25 AVX2, at a later commit", "sweep_narrow_heads")}


def same_records(a: list, b: list) -> str:
    """How many of the routes both runs drove gave equal records (less their wall time), out of how many."""
    return "{}/{}".format(*equal_records(a, b))


def narrow_table() -> str:
    lines = ["| comparison | seed | CPU (remade) | stage 1 sha256 (remade / EPYC) | stage 2 sha256 (remade / EPYC) "
             "| equal route records | DS | SR | CRoute | DS (remade / EPYC) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for folder, (cpu, made) in REMADE.items():
        remade, epyc = load_runs(os.path.join(HERE, folder)), load_runs(os.path.join(HERE, "..", made))
        for name in sorted(remade):
            for seed in sorted(remade[name]):
                x, e = remade[name][seed], epyc[name][seed]
                runs = {cpu: {seed: x}, "EPYC": {seed: e}}
                sha = [" / ".join((r["provenance"]["checkpoint_sha256"] or {}).get(k, "—")[:8] for r in (x, e))
                       for k in ("stage1", "stage2")]
                cpuid = x["provenance"]["cpu"].get("cpuid") or {}
                fam = f" (family {cpuid['cpu family']}, model {cpuid['model']})" if cpuid else ""
                lines.append(f"| `{name}` {cpu} − EPYC | {seed} | {x['provenance']['cpu']['model']}{fam} | {sha[0]} | {sha[1]} | "
                             f"{same_records(x['records'], e['records'])} | "
                             + " | ".join(paired_cells(runs, cpu, "EPYC"))
                             + f" | {x['metrics']['DS']:.2f} / {e['metrics']['DS']:.2f} |")
    return "\n".join(lines)


#: earlier runs of the default's rows, by the machine that made them: (folder of results/, CPU type)
EARLIER = (("sweep_narrow_heads/runs", "AVX-512 EPYC, family 25, model 17"), ("sweep_from_nothing/runs", "AVX2 EPYC"),
           ("wide_heads_recipe/runs", "AVX2 EPYC"))


def f25m1_table() -> str:
    """Each run of epyc_f25m1/ against every earlier run of its variant and seed that drove the same
    weights (the same stage-2 sha256, or none: a rule row), by route records equal less wall time."""
    lines = ["| run | seed | against | its CPU | its commit | equal route records | DS (here / there) |",
             "|---|---|---|---|---|---|---|"]
    here = load_runs(os.path.join(HERE, "epyc_f25m1"))
    earlier = {folder: load_runs(os.path.join(HERE, "..", os.path.dirname(folder))) for folder, _ in EARLIER}
    for name in sorted(here):
        for seed, x in sorted(here[name].items()):
            mine = stage2_digest(x)
            for folder, cpu in EARLIER:
                e = earlier[folder].get(name, {}).get(seed)
                if e is None or stage2_digest(e) != mine:
                    continue
                lines.append(f"| `{name}` | {seed} | `../{folder}/` | {cpu} | {e['provenance']['git_sha'][:7]} | "
                             f"{same_records(x['records'], e['records'])} | {x['metrics']['DS']:.2f} / {e['metrics']['DS']:.2f} |")
    return "\n".join(lines)


def main():
    recipe = load_runs(os.path.join(HERE, "..", "wide_heads_recipe"))
    sets = {PRE: load_runs(os.path.join(HERE, "before_refactor"))["drif"],
            CUR: recipe["drif"],
            XEON: load_runs(HERE)["drif"]}
    readme = os.path.join(HERE, "README.md")
    write_blocks(readme, (("runs", runs_table(sets)), ("controls", controls_table(sets)),
                          ("xeon_rows", xeon_rows_table(recipe, sets)), ("narrow", narrow_table()),
                          ("f25m1", f25m1_table())))


if __name__ == "__main__":
    main()
