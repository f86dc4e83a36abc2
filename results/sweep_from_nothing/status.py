"""Writes this folder's status into its README from its run folders and ``jobs.csv`` (no simulation).

    python results/sweep_from_nothing/status.py
    python results/sweep_from_nothing/status.py --folder results/sweep_pinned --runs results \
        --committed results/sweep_narrow_heads
        # another sweep's folder, whose runs were promoted to results/runs/, against the runs they replaced

Three tables, and a fourth where runs here were made with another recipe than the committed ones:
- each run's wall time per stage (from its run.json) and its process's wall time, start to exit
  (``jobs.csv``, written by ``drive.py``): the sum of the process times is the sweep's measured
  wall time so far, imports and suite building included;
- each run against the committed run of the same variant and seed in ``--committed``'s ``runs/`` (default
  ``../wide_heads_recipe/runs/``, the 32-channel runs the default's tables held until 2026-12-20): the config
  hash, the checkpoint bytes (where both recorded them), the 220 route records (without their
  wall times: identical, or how many routes are driven otherwise, named where at most 10) and DS. The committed runs were made at several commits on two CPU types (their
  ``provenance``), so where a record differs this says which commit and CPU made the committed one;
- for each learned variant whose runs here hash apart from the committed ones (another recipe,
  e.g. the narrow heads of ``../sweep_narrow_heads/``): DS, SR and CRoute here minus committed,
  paired per route and pooled over the seeds (``drif.report.paired_cells``);
- while runs are missing, ``drif.report.sweep_projection`` over the runs here.
"""
import csv
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

from drif.report import (RULE_ROWS, driven, load_runs, paired_cells, routes_apart, sweep_projection, wall_times,  # noqa: E402
                         write_blocks)
from drive import jobs as sweep_runs  # noqa: E402  (this folder's driver: the sweep's runs, in its order)

COMMITTED = os.path.join(HERE, "..", "wide_heads_recipe")
BUDGET_H = 6.0                         # the bound for the default sweep on 2 cores


def job_rows(folder: str = HERE) -> list[dict]:
    path = os.path.join(folder, "jobs.csv")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def process_table(rows: list[dict]) -> str:
    out = ["**Process wall time per run** (`jobs.csv`: start to exit of `python -m drif.run`, one run per process)", "",
           "| run | seed | start (UTC) | process s | rc | CPU |", "|---|---|---|---|---|---|"]
    total = 0.0
    for r in rows:
        total += float(r["process_s"])
        out.append(f"| `{r['name']}` | {r['seed']} | {r['start_utc'][:19]} | {float(r['process_s']):.0f} | {r['rc']} | {r['cpu']} |")
    done = sum(1 for r in rows if r["rc"] == "0")
    out += ["", f"{len(rows)} processes ({done} exited 0), {total:.0f} s = {total / 3600:.2f} h in all."]
    return "\n".join(out)


def records_cell(a: list, b: list) -> str:
    """``identical``, or how many of the routes both drove are driven otherwise (``drif.report.routes_apart``),
    naming them where they are few: whether a pair differs by a few routes (the CPU's kernels) or by all."""
    if list(map(driven, a)) == list(map(driven, b)):
        return "identical"
    apart = routes_apart(a, b)
    if len(a) != len(b) or not apart:
        return "differ"
    if len(apart) == len(a):
        return f"all {len(a)} apart"
    return f"{len(apart)} apart" + (f" ({', '.join(map(str, apart))})" if len(apart) <= 10 else "")


def compare_table(runs: dict, committed: dict, where: str = "../runs/") -> str:
    out = [f"**Against the committed run** (`{where}<name>/seed_<s>`)", "",
           "| run | seed | committed at | committed on | config hash | checkpoints | route records | DS here | DS committed |",
           "|---|---|---|---|---|---|---|---|---|"]
    same = 0
    for name in sorted(runs):
        for seed in sorted(runs[name]):
            a, b = runs[name][seed], committed.get(name, {}).get(seed)
            if b is None:
                out.append(f"| `{name}` | {seed} | -- | -- | -- | -- | -- | {a['metrics']['DS']:.2f} | -- |")
                continue
            pa, pb = a["provenance"], b["provenance"]
            ca, cb = pa.get("checkpoint_sha256"), pb.get("checkpoint_sha256")
            ck = "--" if name in RULE_ROWS else ("equal" if ca == cb else "differ") if (ca and cb) else "not recorded there"
            rec = records_cell(a["records"], b["records"])
            same += rec == "identical"
            out.append(f"| `{name}` | {seed} | {(pb.get('git_sha') or '?')[:7]} | {pb['cpu'].get('model', '?')} | "
                       f"{'equal' if pa['config_hash'] == pb['config_hash'] else 'differ'} | {ck} | {rec} | "
                       f"{a['metrics']['DS']:.2f} | {b['metrics']['DS']:.2f} |")
    n = sum(len(v) for v in runs.values())
    out += ["", f"{same} of {n} runs here have route records identical to the committed run's."]
    return "\n".join(out)


def hashed_apart(runs: dict, committed: dict) -> dict:
    """Learned variant -> the seeds (sorted) whose run here hashes apart from the committed run of
    the same variant and seed: made with another recipe. Variants without such a seed are left out."""
    out = {}
    for name in sorted(runs):
        if name in RULE_ROWS or name not in committed:
            continue
        seeds = sorted(s for s in runs[name] if s in committed[name]
                       and runs[name][s]["provenance"].get("config_hash") != committed[name][s]["provenance"].get("config_hash"))
        if seeds:
            out[name] = seeds
    return out


def recipe_table(runs: dict, committed: dict, where: str = "../runs/") -> str:
    """Per learned variant whose runs here hash apart from the committed ones (another recipe):
    here - committed, paired per route and pooled over the seeds both have (``drif.report.paired``)."""
    out = [f"**Against the committed recipe** (runs here minus `{where}`, paired per route, over the seeds both have; "
           "only variants whose config hash differs from the committed runs'; CRoute signed so that higher is better, "
           "as in the claims checks; with one seed the interval covers the routes only, not the seed-to-seed spread; "
           "a pair whose committed run was made on another CPU type differs by that too)", "",
           "| variant | seeds | DS | SR | CRoute | committed on |", "|---|---|---|---|---|---|"]
    header = len(out)
    for name, seeds in hashed_apart(runs, committed).items():
        both = {"here": {s: runs[name][s] for s in seeds}, "committed": {s: committed[name][s] for s in seeds}}
        cpus = sorted({committed[name][s]["provenance"].get("cpu", {}).get("model", "?") for s in seeds})
        out.append(f"| `{name}` | {','.join(map(str, seeds))} | " + " | ".join(paired_cells(both, "here", "committed"))
                   + f" | {'; '.join(cpus)} |")
    return "\n".join(out) if len(out) > header else ""


def main():
    import argparse
    ap = argparse.ArgumentParser()
    ap.add_argument("--folder", default=HERE, help="the sweep's folder (drive.py --folder); its README gets the block")
    ap.add_argument("--runs", help="the folder whose runs/ holds the sweep's runs (default: --folder)")
    ap.add_argument("--committed", default=COMMITTED, help="the folder whose runs/ the sweep is compared with (default: results/wide_heads_recipe)")
    a = ap.parse_args()
    folder = os.path.abspath(a.folder)
    runs = load_runs(os.path.abspath(a.runs or folder))
    have, n_runs = sum(len(v) for v in runs.values()), len(sweep_runs())
    rows = job_rows(folder)
    head = f"{have} of {n_runs} runs finished."
    if have == n_runs:
        total = sum(float(r["process_s"]) for r in rows)
        head += (f" The sweep from nothing took {total:.0f} s = **{total / 3600:.2f} h** of processes "
                 f"against the {BUDGET_H:g} h budget ({'within' if total <= BUDGET_H * 3600 else 'over'} it).")
    committed = load_runs(os.path.abspath(a.committed))
    where = os.path.relpath(os.path.join(os.path.abspath(a.committed), "runs"), folder) + "/"
    recipe = recipe_table(runs, committed, where)
    text = "\n\n".join([head, wall_times(runs, order=tuple(sorted(runs))),
                        process_table(rows), compare_table(runs, committed, where)]
                       + ([recipe] if recipe else [])
                       + ([] if have == n_runs else
                          ["While the sweep is unfinished, the report's projection from the medians of the runs "
                           "here (only a projection: it stands in for the runs not made yet):",
                           sweep_projection(runs, set(runs))]))
    write_blocks(os.path.join(folder, "README.md"), (("status", text),))


if __name__ == "__main__":
    main()
