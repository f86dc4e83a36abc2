"""The collision monitor's two rules for the same agents (no simulation): ``bench.contacts=shove``
(also a contact where highway-env shoved the ego apart from another box before they overlapped)
against the benchmark's ``overlap``.

    python results/contacts/compare.py     # prints the blocks and writes them into README.md

Runs: ``runs/<agent>/seed_<s>`` here (``bench.contacts=shove``) and
``../cpu_type/epyc_f25m1/runs/<agent>/seed_<s>`` (the same agents, the same suite, the same
machine type, under ``overlap``), paired route by route. The ablation rows at seeds 1 and 2 were
made on another machine type under drif's OpenBLAS pin: their ``overlap`` runs are in
``overlap/runs/<agent>/seed_<s>``, with `drif` at each seed there as the control. Its records must equal
the epyc_f25m1 run's (block ``overlap_checks``, which also holds each run's stage-2 bytes and
records against the archived sweep's in ``../sweep_narrow_heads/runs/``); where the control fails, its (name, seed) is
not paired with the other machine's runs (its comparisons at that seed are left out). Blocks: the agents (``agents``),
`drif`'s scenario types (``scenarios``) and, for each pair of Table I's
four learned rows, what the rule changes in it (``rows``), and each learned row's change per
scenario type (``scenario_rows``, seed 0; ``scenario_rows_pooled``, seeds 0-2); the same for
the pairs within each of the paper's four ablation tables and the six ablation rows
(``ablation_rows``, ``ablation_scenario_rows``, ``ablation_scenario_rows_pooled``); where the
ten rows' losses fall over seeds 0-2 (``losses``).
"""
import os
import sys
from itertools import combinations

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

import numpy as np  # noqa: E402
from omegaconf import OmegaConf  # noqa: E402

from drif.report import (driven, equal_records, load_runs, paired_cells, paired_stats, route_differences,  # noqa: E402
                         stage2_digest as stage2, write_blocks)

BASE = os.path.join(HERE, "..", "cpu_type", "epyc_f25m1")
#: the overlap runs made on another machine type under the OpenBLAS pin (the ablation rows at seeds 1 and 2)
PINNED = os.path.join(HERE, "overlap")
SWEEP = os.path.join(HERE, "..", "sweep_narrow_heads")
METRICS = ("DS", "SR", "CRoute", "Coll_per_km")
#: every pair of Table I's four learned rows, the better by the paper's DS first (the first three: Table I's claims)
COMPARISONS = (("drif", "tfpp"), ("drif", "drif_single"), ("drif", "tfpp_single"),
               ("tfpp", "drif_single"), ("tfpp", "tfpp_single"), ("drif_single", "tfpp_single"))
#: the paper's four ablation tables, as the report reads them
_TABLES = OmegaConf.to_container(OmegaConf.load(os.path.join(HERE, "..", "..", "ablations", "ablations.yaml")))
_DS = _TABLES["columns"].index("DS")
#: every pair within each of those tables, the better by the paper's DS first
ABLATION_COMPARISONS = tuple(pair for t in _TABLES["tables"].values()
                             for pair in combinations(sorted(t["rows"], key=lambda n: -t["rows"][n]["paper"][_DS]), 2))


def collided(r: dict) -> bool:
    return bool(r["infractions"]["collisions_vehicle"] or r["infractions"]["collisions_layout"])


def pairs(x: dict, e: dict) -> list:
    """(shove record, overlap record) per route, in suite order."""
    by_id = {r["route_id"]: r for r in e["records"]}
    assert sorted(by_id) == sorted(r["route_id"] for r in x["records"]), "the two runs drove other suites"
    return [(r, by_id[r["route_id"]]) for r in x["records"]]


def agents_table(here: dict, base: dict) -> str:
    lines = ["| agent | seed | CPU, OpenBLAS kernels | checkpoint (stage 2) | records changed | gained a collision | "
             + " | ".join(f"{m} overlap / shove" for m in METRICS) + " | "
             + " | ".join(f"{m} shove − overlap" for m in ("DS", "SR", "CRoute")) + " |",
             "|---|---|---|---|---|---|" + "---|" * (len(METRICS) + 3)]
    for name in sorted(here):
        for seed in sorted(here[name]):
            x, e = here[name][seed], base[name][seed]
            sha = [stage2(r) for r in (x, e)]
            assert sha[0] == sha[1], f"{name} seed {seed}: the two runs drove other weights"
            p = pairs(x, e)
            runs = {"shove": {seed: x}, "overlap": {seed: e}}
            lines.append(f"| `{name}` | {seed} | {cpu(x)} | {sha[0][:8] if sha[0] else '—'} | {sum(driven(a) != driven(b) for a, b in p)}/{len(p)} | "
                         f"{gained(p)} | "
                         + " | ".join(f"{e['metrics'][m]:.2f} / {x['metrics'][m]:.2f}" for m in METRICS) + " | "
                         + " | ".join(paired_cells(runs, "shove", "overlap")) + " |")
    return "\n".join(lines) + "\n\nCRoute and Coll_per_km: fewer is better, so a positive difference means fewer."


def gained(p: list) -> int:
    """Routes of ``pairs()`` that have a collision under shove and none under overlap."""
    return sum(collided(a) and not collided(b) for a, b in p)


def ds_change(p: list) -> float:
    """Mean DS shove − overlap over the routes of ``pairs()``."""
    return float(np.mean([a["scores"]["score_composed"] - b["scores"]["score_composed"] for a, b in p]))


def by_scenario(p: list) -> list:
    """(scenario type, its routes of ``pairs()``) per type in name order, then ("all", p)."""
    return [(s, [(a, b) for a, b in p if a["scenario_name"] == s]) for s in sorted({a["scenario_name"] for a, _ in p})] + [("all", p)]


def scenarios_table(x: dict, e: dict) -> str:
    lines = ["| scenario | routes | records changed | gained a collision | DS shove − overlap |", "|---|---|---|---|---|"]
    for s, sel in by_scenario(pairs(x, e)):
        lines.append(f"| {s} | {len(sel)} | {sum(driven(a) != driven(b) for a, b in sel)} | {gained(sel)} | {ds_change(sel):+.2f} |")
    return "\n".join(lines)


LEARNED = tuple(dict.fromkeys(n for pair in COMPARISONS for n in pair))
ABLATIONS = tuple(dict.fromkeys(n for t in _TABLES["tables"].values() for n in t["rows"] if n != "drif"))


def scenario_rows_table(here: dict, base: dict, names: tuple = LEARNED, seeds: tuple = (0,)) -> str:
    """Per scenario type and learned row: DS shove − overlap, and the routes that gained a
    collision, over the routes of ``seeds`` pooled (a route counts once per seed). A row missing
    any of the seeds under either rule is left out."""
    rows = [n for n in names if all(s in here.get(n, {}) and s in base.get(n, {}) for s in seeds)]
    split = [by_scenario([p for s in seeds for p in pairs(here[n][s], base[n][s])]) for n in rows]
    lines = ["| scenario | " + ("routes" if len(seeds) == 1 else "routes × seeds") + " | "
             + " | ".join(f"`{n}`" for n in rows) + " |", "|---|---|" + "---|" * len(rows)]
    for cells in zip(*split):
        assert len({s for s, _ in cells}) == 1, "the rows drove other scenario types"
        lines.append(f"| {cells[0][0]} | {len(cells[0][1])} | " + " | ".join(f"{ds_change(sel):+.2f} ({gained(sel)})" for _, sel in cells) + " |")
    over, unit = ((f"the scenario's routes{'' if seeds == (0,) else f' at seed {seeds[0]}'}", "routes") if len(seeds) == 1 else
                  (f"the scenario's routes at seeds {', '.join(map(str, seeds))} pooled", "route runs"))
    return "\n".join(lines) + f"\n\nEach cell: DS shove − overlap over {over} (in brackets, the {unit} that gained their first collision)."


def losses_table(here: dict, base: dict, names: tuple, seeds: tuple = (0, 1, 2), top: int = 5) -> str:
    """Where the rule's DS losses fall, over ``seeds`` pooled: the ``top`` scenario types with
    the largest loss over all ``names`` together, and per row the share of its loss in them, its
    route runs that gained a first collision in them, and its worst type at each seed."""
    by_seed = {n: {s: pairs(here[n][s], base[n][s]) for s in seeds} for n in names}
    split = {n: [p for s in seeds for p in by_seed[n][s]] for n in names}

    def loss(p):  # DS shove − overlap summed per scenario type
        out = {}
        for a, b in p:
            out[a["scenario_name"]] = out.get(a["scenario_name"], 0.0) + a["scores"]["score_composed"] - b["scores"]["score_composed"]
        return out

    total = {}
    for p in split.values():
        for k, v in loss(p).items():
            total[k] = total.get(k, 0.0) + v
    worst = sorted(total, key=lambda k: total[k])[:top]
    whole = sum(total.values())
    lines = [f"The {top} types with the largest loss over the {len(names)} rows: "
             + ", ".join(f"`{k}` {total[k] / whole:.0%}" for k in worst) + f" of it ({sum(total[k] for k in worst) / whole:.0%} together).", "",
             "| row | share of its loss in them | route runs that gained a collision: in them / all | worst type at seed "
             + ", ".join(map(str, seeds)) + " |", "|---|---|---|---|"]
    for n, p in split.items():
        own = loss(p)
        at = [min(by_scenario(by_seed[n][s])[:-1], key=lambda t: ds_change(t[1]))[0] for s in seeds]
        lines.append(f"| `{n}` | {sum(own.get(k, 0.0) for k in worst) / sum(own.values()):.0%} | "
                     f"{gained([q for q in p if q[0]['scenario_name'] in worst])} / {gained(p)} | " + ", ".join(f"`{t}`" for t in at) + " |")
    return "\n".join(lines + ["", "Worst type: the one with the largest DS loss at that seed (ties: the first by name)."])


def change(by_rule: dict, metric: str) -> tuple:
    """What the rule changes in the comparison A − B: per route, (A − B under shove) − (A − B
    under overlap), i.e. (A's shove − overlap) − (B's), from drif.report.route_differences
    (paired per route, pooled over the seeds, sign-flipped for fewer-is-better); mean and 95 %
    interval by drif.report.paired_stats. ``by_rule``: rule -> {"A": {seed: run}, "B": {...}}."""
    (d_s, p_s), (d_o, p_o) = (route_differences(by_rule[r], "A", "B", metric) for r in ("shove", "overlap"))
    assert len(d_s) == len(d_o), "the two rules' runs drove other routes"
    mean, ci, _, _ = paired_stats([x - y for x, y in zip(d_s, d_o)], [x - y for x, y in zip(p_s, p_o)])
    return mean, ci


def rows_table(here: dict, base: dict, comparisons: tuple = COMPARISONS) -> str:
    lines = ["| comparison | seed | A − B overlap: DS | SR | CRoute | A − B shove: DS | SR | CRoute "
             "| change (shove − overlap): DS | SR | CRoute | reordered on DS |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for a, b in comparisons:
        seeds = sorted(set.intersection(*(set(runs.get(n, {})) for n in (a, b) for runs in (here, base))))
        if not seeds:
            lines.append(f"| `{a}` − `{b}` | -- | " + " | ".join(["--"] * 9) + " | -- |")
            continue
        for part in [[s] for s in seeds] + ([seeds] if len(seeds) > 1 else []):
            by_rule = {r: {"A": {s: runs[a][s] for s in part}, "B": {s: runs[b][s] for s in part}}
                       for r, runs in (("overlap", base), ("shove", here))}
            rule = {r: paired_cells(by_rule[r], "A", "B") for r in by_rule}
            moved = [change(by_rule, m) for m in ("DS", "SR", "CRoute")]
            gap = {r: np.mean([x["A"][s]["metrics"]["DS"] - x["B"][s]["metrics"]["DS"] for s in part]) for r, x in by_rule.items()}
            label = str(part[0]) if len(part) == 1 else "pooled " + ", ".join(map(str, part))
            lines.append(f"| `{a}` − `{b}` | {label} | " + " | ".join(rule["overlap"] + rule["shove"])
                         + " | " + " | ".join(f"{m:+.2f} ± {ci:.2f}{' (resolved)' if abs(m) > ci else ''}" for m, ci in moved)
                         + f" | {'yes' if gap['overlap'] * gap['shove'] < 0 else 'no'} |")
    return ("\n".join(lines) + "\n\nEach cell: mean ± 95 % interval over the 220 routes of a seed; pooled over seeds, the larger of "
            "that and the t-interval over the seeds' means (drif.report.paired). CRoute: fewer is better, so a positive "
            "difference means A has fewer.")


def cpu(run: dict) -> str:
    c = run["provenance"]["cpu"]
    ids = c.get("cpuid") or {}
    return f"{c['model']} fam. {ids.get('cpu family', '?')} m. {ids.get('model', '?')}, {c.get('openblas') or 'not recorded'}"


def with_pinned(base: dict, pinned: dict) -> tuple:
    """(``base`` with ``pinned``'s runs added, the same for pairing rows across the two machine
    types, the ``overlap_checks`` block). A (name, seed) in both is a control: it stays ``base``'s,
    and where ``pinned``'s drove other weights or records, it is left out of the second (the other
    machine type does not drive as this one, so its runs pair only among themselves)."""
    sweep = load_runs(SWEEP)
    merged = {n: dict(s) for n, s in base.items()}
    failed = set()
    lines = ["| agent | seed | CPU, OpenBLAS kernels | stage 2 | = sweep's bytes | records = sweep's | "
             "records = epyc_f25m1's | DS here / sweep |", "|---|---|---|---|---|---|---|---|"]
    for name in sorted(pinned):
        for seed in sorted(pinned[name]):
            x = pinned[name][seed]
            s = sweep.get(name, {}).get(seed)
            b = base.get(name, {}).get(seed)
            if b is None:
                merged.setdefault(name, {})[seed] = x
                twin = "—"
            else:
                n, both = equal_records(x["records"], b["records"])
                twin = f"{n}/{both}"
                if n != len(x["records"]) or stage2(x) != stage2(b):
                    failed.add((name, seed))
                    twin += " (control failed: not paired across machines)"
            versus_sweep = (f"{'yes' if stage2(s) == stage2(x) else 'no'} | " + "{}/{}".format(*equal_records(x["records"], s["records"]))
                            if s else "— | —")
            ds = f"{x['metrics']['DS']:.2f} / {s['metrics']['DS']:.2f}" if s else f"{x['metrics']['DS']:.2f} / —"
            lines.append(f"| `{name}` | {seed} | {cpu(x)} | {(stage2(x) or '—')[:8]} | {versus_sweep} | {twin} | {ds} |")
    cross = {n: {s: r for s, r in seeds.items() if (n, s) not in failed} for n, seeds in merged.items()}
    return merged, cross, "\n".join(lines)


def main():
    here, base = load_runs(HERE), load_runs(BASE)
    base, cross, checks = with_pinned(base, load_runs(PINNED))
    write_blocks(os.path.join(HERE, "README.md"), (("agents", agents_table(here, base)),
                                                   ("scenarios", scenarios_table(here["drif"][0], base["drif"][0])),
                                                   ("rows", rows_table(here, base)),
                                                   ("scenario_rows", scenario_rows_table(here, base)),
                                                   ("ablation_rows", rows_table(here, cross, ABLATION_COMPARISONS)),
                                                   ("ablation_scenario_rows", scenario_rows_table(here, base, ABLATIONS)),
                                                   ("scenario_rows_pooled", scenario_rows_table(here, base, seeds=(0, 1, 2))),
                                                   ("ablation_scenario_rows_pooled", scenario_rows_table(here, base, ABLATIONS, (0, 1, 2))),
                                                   ("losses", losses_table(here, base, LEARNED + ABLATIONS)),
                                                   ("overlap_checks", checks)))


if __name__ == "__main__":
    main()
