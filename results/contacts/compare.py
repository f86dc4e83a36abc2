"""The collision monitor's two rules for the same agents (no simulation): ``bench.contacts=shove``
(also a contact where highway-env shoved the ego apart from another box before they overlapped)
against the benchmark's ``overlap``.

    python results/contacts/compare.py     # prints the blocks and writes them into README.md

Runs: ``runs/<agent>/seed_0`` here (``bench.contacts=shove``) and
``../cpu_type/epyc_f25m1/runs/<agent>/seed_0`` (the same agents, the same suite, the same
machine type, under ``overlap``), paired route by route. Blocks: the agents (``agents``) and
`drif`'s scenario types (``scenarios``).
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

import numpy as np  # noqa: E402

from drif.report import driven, load_runs, paired_cells, write_blocks  # noqa: E402

BASE = os.path.join(HERE, "..", "cpu_type", "epyc_f25m1")
METRICS = ("DS", "SR", "CRoute", "Coll_per_km")


def collided(r: dict) -> bool:
    return bool(r["infractions"]["collisions_vehicle"] or r["infractions"]["collisions_layout"])


def pairs(x: dict, e: dict) -> list:
    """(shove record, overlap record) per route, in suite order."""
    by_id = {r["route_id"]: r for r in e["records"]}
    assert sorted(by_id) == sorted(r["route_id"] for r in x["records"]), "the two runs drove other suites"
    return [(r, by_id[r["route_id"]]) for r in x["records"]]


def agents_table(here: dict, base: dict) -> str:
    lines = ["| agent | checkpoint (stage 2) | records changed | gained a collision | "
             + " | ".join(f"{m} overlap / shove" for m in METRICS) + " | "
             + " | ".join(f"{m} shove − overlap" for m in ("DS", "SR", "CRoute")) + " |",
             "|---|---|---|---|" + "---|" * (len(METRICS) + 3)]
    for name in sorted(here):
        x, e = here[name][0], base[name][0]
        sha = [(r["provenance"].get("checkpoint_sha256") or {}).get("stage2") for r in (x, e)]
        assert sha[0] == sha[1], f"{name}: the two runs drove other weights"
        p = pairs(x, e)
        runs = {"shove": {0: x}, "overlap": {0: e}}
        lines.append(f"| `{name}` | {sha[0][:8] if sha[0] else '—'} | {sum(driven(a) != driven(b) for a, b in p)}/{len(p)} | "
                     f"{sum(collided(a) and not collided(b) for a, b in p)} | "
                     + " | ".join(f"{e['metrics'][m]:.2f} / {x['metrics'][m]:.2f}" for m in METRICS) + " | "
                     + " | ".join(paired_cells(runs, "shove", "overlap")) + " |")
    return "\n".join(lines) + "\n\nCRoute and Coll_per_km: fewer is better, so a positive difference means fewer."


def scenarios_table(x: dict, e: dict) -> str:
    p = pairs(x, e)
    lines = ["| scenario | routes | records changed | gained a collision | DS shove − overlap |", "|---|---|---|---|---|"]
    for s in sorted({a["scenario_name"] for a, _ in p}) + ["all"]:
        sel = [(a, b) for a, b in p if s in ("all", a["scenario_name"])]
        d = [a["scores"]["score_composed"] - b["scores"]["score_composed"] for a, b in sel]
        lines.append(f"| {s} | {len(sel)} | {sum(driven(a) != driven(b) for a, b in sel)} | "
                     f"{sum(collided(a) and not collided(b) for a, b in sel)} | {np.mean(d):+.2f} |")
    return "\n".join(lines)


def main():
    here, base = load_runs(HERE), load_runs(BASE)
    write_blocks(os.path.join(HERE, "README.md"), (("agents", agents_table(here, base)),
                                                   ("scenarios", scenarios_table(here["drif"][0], base["drif"][0]))))


if __name__ == "__main__":
    main()
