"""Where the seed-to-seed spread of DS comes from (no simulation): each learned row's seeds x routes
DS scores split by ``drif.report.seed_route_split`` into the part 220 independently varying routes
would give and a seed-level part shared by the routes; the same for the per-route differences of
the pairs Table I's claims compare; and which scenario types carry the spread.

    python results/more_routes/spread.py      # prints the blocks and writes them into README.md

Runs: the default's seeds 0-2 (../runs/) and 3 and up (../more_seeds/runs/); `drif` with 440
training routes from this folder (runs/drif/seed_<s>) where there are two seeds or more. A route
is used where every seed of the row (or of both rows of a pair) drove it.
"""
import collections
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "..", "..", "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)

import numpy as np  # noqa: E402

from drif.report import load_runs, merge_runs, per_route, seed_route_split, write_blocks  # noqa: E402

ROWS = ("drif", "tfpp", "drif_single", "tfpp_single")
PAIRS = (("drif", "tfpp"), ("drif", "drif_single"), ("drif", "tfpp_single"))


def scores(seeds: dict, metric: str = "DS") -> tuple[list, list, np.ndarray]:
    """(seeds, route ids, seeds x routes array) over the routes every seed drove."""
    order = sorted(seeds)
    per = [per_route(seeds[s]["records"], metric) for s in order]
    rids = sorted(set.intersection(*(set(p) for p in per)))
    return order, rids, np.array([[p[r] for r in rids] for p in per])


def by_type(m: np.ndarray, rids: list, scenario: dict, top: int = 3) -> str:
    """The scenario types with the largest shares of the seed means' variance (each type's
    covariance with the mean, weighted by its routes: the shares add to 1)."""
    mean = m.mean(axis=1)
    v = mean.var(ddof=1)
    cols = collections.defaultdict(list)
    for j, r in enumerate(rids):
        cols[scenario[r]].append(j)
    share = {t: len(js) / len(rids) * np.cov(m[:, js].mean(axis=1), mean)[0, 1] / v for t, js in cols.items()}
    best = sorted(share, key=share.get, reverse=True)[:top]
    return ", ".join(f"{t} {share[t]:.2f}" for t in best) + f" (of {len(share)} types)"


def line(label: str, seeds: list, rids: list, m: np.ndarray, scenario: dict) -> str:
    s = seed_route_split(m)
    n = s["routes"]
    twice = np.sqrt(s["seed_sd"] ** 2 + (s["routes_sd"] ** 2 * n - s["seed_sd"] ** 2) / (2 * n))
    return (f"| {label} | {','.join(map(str, seeds))} | {n} | {s['sd']:.2f} | {s['routes_sd']:.2f} | "
            f"{100 * s['routes_share']:.0f} % | {s['seed_sd']:.2f} | {s['F']:.1f} | {twice:.2f} | {by_type(m, rids, scenario)} |")


def split_table(default: dict, routes: dict) -> str:
    first = next(iter(default["drif"].values()))["records"]
    scenario = {r["route_id"]: r["scenario_name"] for r in first}
    out = ["| row or pair | seeds | routes | sd of the seed means | routes alone | routes' share | seed-level sd "
           "| F (seed effect) | sd with twice the routes, predicted | scenario types' shares, largest |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for row in ROWS:
        out.append(line(f"`{row}`", *scores(default[row]), scenario))
    for a, b in PAIRS:
        common = sorted(set(default[a]) & set(default[b]))
        sa, ra, ma = scores({s: default[a][s] for s in common})
        sb, rb, mb = scores({s: default[b][s] for s in common})
        keep = sorted(set(ra) & set(rb))
        ia, ib = [ra.index(r) for r in keep], [rb.index(r) for r in keep]
        out.append(line(f"`{a}` − `{b}`", sa, keep, ma[:, ia] - mb[:, ib], scenario))
    if len(routes.get("drif", {})) >= 2:
        out.append(line("`drif`, 440 training routes", *scores(routes["drif"]), scenario))
    return "\n".join(out)


def main():
    default = merge_runs(os.path.join(HERE, "..", "sweep_narrow_heads"), os.path.join(HERE, "..", "more_seeds"))
    missing = [r for r in ROWS if len(default.get(r, {})) < 2]
    if missing:
        raise SystemExit(f"fewer than two seeds of {', '.join(missing)} in results/runs and results/more_seeds/runs")
    write_blocks(os.path.join(HERE, "README.md"), [("split", split_table(default, load_runs(HERE)))])


if __name__ == "__main__":
    main()
