"""The benchmark's rule (a hit background vehicle stops for good) against hit vehicles that drive
on, for the same `drif` checkpoints (no simulation): the rule written in README.md before the runs.

    python results/hit_vehicles/compare.py     # prints the blocks and writes them into README.md

Runs: ``../more_routes/runs/drif/seed_<s>`` (the committed evaluations, under the benchmark's rule)
and ``runs/drif_drive_on/seed_<s>`` here (``drive.py --rule drive_on``), paired route by route
within each seed. Blocks: the seeds one by one (``seeds``), the scenario types pooled over the
seeds (``scenarios``), the rule's comparisons and the expert (``rule``).
"""
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

import numpy as np  # noqa: E402

from drif.report import LOWER_IS_BETTER, driven, equal_records, load_runs, mean_ci, paired_line, paired_stats, route_differences, write_blocks  # noqa: E402

METRICS = ("DS", "SR", "CRoute", "Coll_per_km")
SCENARIO = "HardBrake"
PER_SEED = ("Coll_per_km", "Merge", "EmgBrake", "MA_mean")


def pushes(records: list, least: int = 3) -> int:
    """Routes with ``least`` or more registered collisions with one and the same vehicle."""
    n = 0
    for r in records:
        ids = [re.search(r"id=(-?\d+)", c).group(1) for c in r["infractions"]["collisions_vehicle"]]
        n += any(ids.count(i) >= least for i in set(ids))
    return n


def only(runs: dict, scenario: str) -> dict:
    """``runs`` with each seed's records cut to one scenario type."""
    return {name: {s: dict(r, records=[x for x in r["records"] if x["scenario_name"] == scenario])
                   for s, r in seeds.items()} for name, seeds in runs.items()}


def seeds_table(runs: dict) -> str:
    head = [f"{k} {rule}" for k in METRICS + (f"{SCENARIO} DS", "pushes") for rule in ("stop", "drive on")]
    out = ["| seed | " + " | ".join(head) + " | eval s |", "|---|" + "---|" * (len(head) + 1)]
    hb = only(runs, SCENARIO)
    for s in sorted(runs["drive_on"]):
        cells = []
        for k in METRICS:
            cells += [f"{runs[rule][s]['metrics'][k]:.2f}" for rule in ("stop", "drive_on")]
        cells += [f"{np.mean([x['scores']['score_composed'] for x in hb[rule][s]['records']]):.2f}" for rule in ("stop", "drive_on")]
        cells += [str(pushes(runs[rule][s]["records"])) for rule in ("stop", "drive_on")]
        wall = runs["drive_on"][s]["provenance"]["wall_time_s"]["eval"]
        out.append(f"| {s} | " + " | ".join(cells) + f" | {wall:.0f} |")
    out += ["", "pushes: routes with three or more registered collisions with one and the same vehicle."]
    return "\n".join(out)


def scenarios_table(runs: dict) -> str:
    """Per scenario type, pooled over the seeds: routes whose record changed (``driven``: the
    whole record less its wall time, as results/contacts/ counts them), the mean DS difference
    drive on - stop, and the routes that gained or lost their collisions."""
    rows: dict = {}
    for s in sorted(runs["drive_on"]):
        before = {r["route_id"]: r for r in runs["stop"][s]["records"]}
        for r in runs["drive_on"][s]["records"]:
            o, row = before[r["route_id"]], rows.setdefault(r["scenario_name"], [0, 0, [], 0, 0])
            row[0] += 1
            row[1] += driven(r) != driven(o)
            row[2].append(r["scores"]["score_composed"] - o["scores"]["score_composed"])
            n, n0 = r["drif"]["n_collisions"], o["drif"]["n_collisions"]
            row[3] += n > 0 and n0 == 0
            row[4] += n == 0 and n0 > 0
    out = ["| scenario | route records | changed | DS drive on − stop | gained a collision | lost its collisions |",
           "|---|---|---|---|---|---|"]
    for name in sorted(rows):
        n, changed, d, gained, lost = rows[name]
        out.append(f"| {name} | {n} | {changed} | {np.mean(d):+.2f} | {gained} | {lost} |")
    tot = [sum(r[i] for r in rows.values()) for i in (0, 1, 3, 4)]
    out.append(f"| all | {tot[0]} | {tot[1]} | {np.mean([x for r in rows.values() for x in r[2]]):+.2f} | {tot[2]} | {tot[3]} |")
    return "\n".join(out + ["", "changed: route records that differ in anything but their wall time (`drif.report.driven`)."])


def rule(runs: dict) -> str:
    seeds = sorted(runs["drive_on"])
    out = [paired_line("", runs, "drive_on", "stop", k) for k in ("DS", "SR", "CRoute")]
    out.append(paired_line(f"{SCENARIO} alone, ", only(runs, SCENARIO), "drive_on", "stop", "DS"))
    for k in PER_SEED:                   # metrics that are no mean over routes: per seed, t interval
        sign = -1 if k in LOWER_IS_BETTER else 1
        d, ci = mean_ci([sign * (runs["drive_on"][s]["metrics"][k] - runs["stop"][s]["metrics"][k]) for s in seeds])
        out.append(f"- {k}{' (fewer is +)' if sign < 0 else ''}, per seed (t interval over {len(seeds)} seeds): "
                   f"{d:+.2f} ± {ci:.2f} ({'resolved' if abs(d) > ci else 'not resolved'})")
    ds = {rule: [runs[rule][s]["metrics"]["DS"] for s in seeds] for rule in ("stop", "drive_on")}
    out.append(f"- spread of DS over the {len(seeds)} seeds (reported, not tested): sd {np.std(ds['stop'], ddof=1):.2f} "
               f"under the benchmark's rule, {np.std(ds['drive_on'], ddof=1):.2f} with hit vehicles driving on")
    d, ci, _, _ = paired_stats(*route_differences(runs, "drive_on", "stop", "DS"))
    verdict = "lowers drif's DS" if d - ci > 0 else "raises drif's DS" if d + ci < 0 else "not resolved"
    out.append(f"- the rule (written before the runs): a hit vehicle that stops for good **{verdict}**")
    return "\n".join(out)


def expert_line() -> str | None:
    """The expert (rule-based, no seed) under both rules: its metrics and the routes that changed."""
    stop = load_runs(os.path.join(HERE, "..")).get("expert", {}).get(0)
    on = load_runs(HERE).get("expert_drive_on", {}).get(0)
    if stop is None or on is None:
        return None

    same, both = equal_records(on["records"], stop["records"])
    changed = both - same
    return (f"- the expert (`../runs/expert/seed_0`, the same suite): DS {stop['metrics']['DS']:.2f} under the benchmark's "
            f"rule, {on['metrics']['DS']:.2f} with hit vehicles driving on (SR {stop['metrics']['SR']:.2f}, "
            f"{on['metrics']['SR']:.2f}; CRoute {stop['metrics']['CRoute']:.2f}, {on['metrics']['CRoute']:.2f}); "
            f"{changed} of {both} route records differ ({on['provenance']['wall_time_s']['eval']:.0f} s)")


def main():
    stop = load_runs(os.path.join(HERE, "..", "more_routes")).get("drif", {})
    here = load_runs(HERE).get("drif_drive_on", {})
    if not here:
        sys.exit("no runs in results/hit_vehicles/runs/drif_drive_on; make them with the command in its README.md")
    missing = sorted(set(here) - set(stop))
    if missing:
        sys.exit(f"seed {missing[0]} has no committed run in results/more_routes/runs/drif to pair with")
    runs = {"stop": {s: stop[s] for s in here}, "drive_on": here}
    expert = expert_line()
    write_blocks(os.path.join(HERE, "README.md"),
                 [("seeds", seeds_table(runs)), ("scenarios", scenarios_table(runs)), ("rule", rule(runs) + ("" if expert is None else "\n" + expert))])


if __name__ == "__main__":
    main()
