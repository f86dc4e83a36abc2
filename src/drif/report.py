"""``python -m drif.report``: the paper's tables from whatever is in ``results/runs/``.

For Table I and the four ablation tables (rows and the paper's values in ``ablations/*.yaml``)
it writes Markdown, LaTeX and CSV to ``results/tables/``: mean +- 95 % CI over seeds (t
interval), the paper's value beside ours, missing cells marked "--", and a claims check: each
qualitative claim of the paper with whether our numbers support it, judged by paired per-route
differences across seeds. Bar charts with CIs go to ``results/figures/``. If README.md has the
markers ``<!-- tables:start -->`` / ``<!-- tables:end -->``, the tables are written between them.
"""
from __future__ import annotations

import argparse
import csv
import glob
import io
import json
import math
import os
import sys

import numpy as np
from omegaconf import OmegaConf

T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228,
        11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131, 16: 2.120, 17: 2.110, 18: 2.101, 19: 2.093, 20: 2.086}


def t975(df: int) -> float:
    """Student's t 97.5 % quantile: the table to 20 degrees of freedom, then the Cornish-Fisher
    expansion about the normal quantile (2.086 at 20, 2.042 at 30, within 0.001 of the exact)."""
    if df in T975:
        return T975[df]
    z = 1.959964
    return z + (z ** 3 + z) / (4 * df) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * df ** 2)
LABELS = {"DS": "DS", "SR": "SR", "Eff": "Eff.", "CRoute": "CRoute", "Coll_per_km": "Coll./km", "Merge": "Merge",
          "Overtake": "Overtake", "EmgBrake": "EmgBrake", "GiveWay": "GiveWay", "TSign": "TSign", "MA_mean": "MA-Mean"}
LOWER_IS_BETTER = {"CRoute", "Coll_per_km"}

# (claim text, table, metric, [better, worse] pairs that must all hold)
CLAIMS = [
    ("multi-frame DRiF beats multi-frame TF++ on DS", "DS", [("drif", "tfpp")]),
    ("multi-frame DRiF beats multi-frame TF++ on SR", "SR", [("drif", "tfpp")]),
    ("multi-frame DRiF has fewer collision routes (CRoute) than multi-frame TF++", "CRoute", [("drif", "tfpp")]),
    ("DRiF multi-frame is the best non-expert row on DS", "DS", [("drif", "tfpp"), ("drif", "tfpp_single"), ("drif", "drif_single")]),
    ("multi-frame beats single-frame DRiF on DS", "DS", [("drif", "drif_single")]),
    ("the static-map branch helps (DS)", "DS", [("drif", "wo_static")]),
    ("the risk branch helps (DS)", "DS", [("drif", "wo_risk")]),
    ("R3 < R1+R2 < R1+R2+R3 on DS", "DS", [("r1_r2", "r3"), ("drif", "r1_r2")]),
    ("relative beats absolute supervision on DS", "DS", [("drif", "absolute")]),
    ("relative beats absolute supervision on SR", "SR", [("drif", "absolute")]),
    ("keeping aux losses in stage 2 does not help SR", "SR", [("drif", "stage2_aux")]),
    ("the expert is an upper bound on DS", "DS", [("expert", "drif")]),
]
#: which of CLAIMS each table's claims check lists
CLAIMS_BY_TABLE = {"table1": [0, 1, 2, 3, 4, 11], "static_risk": [5, 6], "risk_sources": [7], "supervision": [8, 9],
                   "stage2_aux": [10]}


def load_runs(results: str) -> dict:
    """name -> seed -> {"metrics", "records", "provenance"} for every finished run (run.json present)."""
    runs: dict = {}
    for p in sorted(glob.glob(os.path.join(results, "runs", "*", "seed_*", "run.json"))):
        d = os.path.dirname(p)
        name, seed = os.path.basename(os.path.dirname(d)), int(os.path.basename(d).split("_")[1])
        runs.setdefault(name, {})[seed] = load_run(d)
    return runs


def load_run(folder: str) -> dict:
    """One finished run folder (``<results>/runs/<name>/seed_<s>``): {"metrics", "records",
    "provenance"}. A folder without ``run.json`` exits with a line that says so."""
    if not os.path.isdir(folder):
        raise SystemExit(f"{folder}: no such folder (pass <results>/runs/<name>/seed_<s>)")
    p = os.path.join(folder, "run.json")
    if not os.path.exists(p):
        raise SystemExit(f"{folder}: no run.json, so not a finished run folder (pass <results>/runs/<name>/seed_<s> "
                         "of a run that finished)")
    summary = _read_json(p, _summary_shape)
    rp = os.path.join(folder, "route_records.json")
    recs = _read_json(rp, _records_shape)["_checkpoint"]["records"] if os.path.exists(rp) else []
    return {"metrics": summary["metrics"], "records": recs, "provenance": summary.get("provenance") or {}}


def _summary_shape(d):
    if not isinstance(d["metrics"], dict) or not isinstance(d.get("provenance") or {}, dict):
        raise TypeError("metrics and provenance must be objects")
    if not all(isinstance(v, (int, float)) or v is None for v in d["metrics"].values() if not isinstance(v, dict)):
        raise TypeError("a metric is not a number")


def _records_shape(d):
    recs = d["_checkpoint"]["records"]
    if not isinstance(recs, list) or not all(isinstance(r, dict) and "route_id" in r and isinstance(r.get("scores"), dict)
                                             for r in recs):
        raise TypeError("records must be a list of route records with route_id and scores")


def _read_json(path: str, need) -> dict:
    """The JSON in ``path``; exits with a line naming the file where it is no JSON or ``need(it)``
    fails (a missing key)."""
    try:
        with open(path) as f:
            d = json.load(f)
        need(d)
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise SystemExit(f"{path}: unreadable ({type(e).__name__}: {e}); remake the run with force=true")
    return d


def driven(record: dict) -> dict:
    """A route record less its wall time (``meta.duration_system``), the one field that differs
    between two runs that drove the same: compare these to ask whether two runs drove alike."""
    return {**record, "meta": {k: v for k, v in record.get("meta", {}).items() if k != "duration_system"}}


def equal_records(a: list, b: list) -> tuple[int, int]:
    """(how many of the routes both record lists drove gave equal records, ``driven``; how many
    both drove), by route id: for the results folders' scripts that ask whether two runs drove alike."""
    x, y = ({r["route_id"]: driven(r) for r in recs} for recs in (a, b))
    both = set(x) & set(y)
    return sum(x[i] == y[i] for i in both), len(both)


def routes_apart(a: list, b: list) -> list[int]:
    """The suite indices of the routes both record lists drove whose records differ (``driven``),
    in suite order: the routes that ``equal_records`` counts as not equal."""
    x, y = ({r["route_id"]: r for r in recs} for recs in (a, b))
    apart = [x[i].get("index", i) for i in set(x) & set(y) if driven(x[i]) != driven(y[i])]
    return sorted(apart, key=lambda v: (isinstance(v, str), v))   # records without an index: by route id


def merge_runs(*folders: str) -> dict:
    """``load_runs`` of several results folders, merged seed by seed (the default's seeds 0-2 in
    ``results/`` and more seeds elsewhere). A (name, seed) in two of them is an error, named."""
    out: dict = {}
    for folder in folders:
        for name, seeds in load_runs(folder).items():
            clash = set(seeds) & set(out.get(name, {}))
            if clash:
                raise SystemExit(f"{name} seed {min(clash)} is in two of {', '.join(folders)}; keep one")
            out.setdefault(name, {}).update(seeds)
    return out


def seed_parts(seeds, machines=(((0, 1, 2),),)) -> list[tuple]:
    """The seed sets to read a comparison over. ``machines`` holds, per CPU type, the batches of
    seeds it made (default: one type, the default sweep's seeds); a type can train other weights
    than another. The parts: each batch, each type's batches together, the seeds in no batch, and
    all; each once and only where not empty. E.g. (((0, 1, 2), (3, 4, 5)), ((6, 7, 8),)) for two
    batches on one type and one on another."""
    have = sorted(seeds)
    parts = []
    for batches in machines:
        parts += [tuple(s for s in have if s in b) for b in batches]
        parts.append(tuple(s for s in have if any(s in b for b in batches)))
    made = {s for batches in machines for b in batches for s in b}
    parts += [tuple(s for s in have if s not in made), tuple(have)]
    return [p for p in dict.fromkeys(parts) if p]


def seed_batches(path: str) -> tuple[tuple, ...]:
    """``machines`` for ``seed_parts`` from a machines file: a list of ``{cpu, batches}`` entries,
    the CPU type that made each batch of seeds."""
    try:
        entries = OmegaConf.to_container(OmegaConf.load(path))
        return tuple(tuple(tuple(int(s) for s in b) for b in e["batches"]) for e in entries)
    except (OSError, KeyError, TypeError, ValueError) as e:
        raise SystemExit(f"{path}: not a list of {{cpu, batches: [[seed, ...], ...]}} entries ({e}); fix the file")


def mean_ci(values: list) -> tuple[float, float | None]:
    v = np.array([x for x in values if x is not None and not (isinstance(x, float) and math.isnan(x))], float)
    if len(v) == 0:
        return float("nan"), None
    if len(v) == 1:
        return float(v[0]), None
    t = t975(len(v) - 1)
    return float(v.mean()), float(t * v.std(ddof=1) / math.sqrt(len(v)))


#: the metrics ``per_route`` gives per route (means over routes, so they pair route by route)
ROUTE_METRICS = ("DS", "SR", "CRoute", "Comfort")


def per_route(records: list, metric: str) -> dict:
    """route_id -> per-route value of ``metric`` (DS: score; SR: success; CRoute: had a collision;
    Comfort: the route's smoothness, absent for a route too short to have one, as the metric's
    mean leaves it out)."""
    out = {}
    for r in records:
        d = r.get("drif", {})
        if metric == "DS":
            out[r["route_id"]] = r["scores"]["score_composed"]
        elif metric == "SR":
            out[r["route_id"]] = 100.0 * bool(d.get("success"))
        elif metric == "CRoute":
            out[r["route_id"]] = 100.0 * (d.get("n_collisions", 0) > 0)
        elif metric == "Comfort" and d.get("comfort") is not None:
            out[r["route_id"]] = d["comfort"]
    return out


def route_differences(runs, better: str, worse: str, metric: str) -> tuple[list, list]:
    """The per-route differences better - worse on the routes both drove, pooled over the seeds
    both have (sign-flipped for lower-is-better), and their mean per seed."""
    diffs, per_seed = [], []
    for seed in sorted(set(runs[better]) & set(runs[worse])):
        a = per_route(runs[better][seed]["records"], metric)
        b = per_route(runs[worse][seed]["records"], metric)
        d_seed = [(a[rid] - b[rid]) * (-1 if metric in LOWER_IS_BETTER else 1) for rid in sorted(set(a) & set(b))]
        diffs += d_seed
        if d_seed:
            per_seed.append(float(np.mean(d_seed)))
    return diffs, per_seed


def seed_route_split(scores) -> dict:
    """Where a row's seed-to-seed spread of a mean over routes comes from: ``scores`` is a seeds x
    routes array (one value per route and seed, e.g. DS). Read as score = route + seed + rest, the
    variance of the seed means is ``seed_sd**2 + rest/routes``: ``routes_sd`` is the sd the seed
    means would have if only each route varied, independently (the mean over routes of each route's
    variance across seeds, over the number of routes), ``routes_share`` its share of the variance,
    ``seed_sd`` the part shared by the routes (method of moments, 0 when negative) and ``F`` the
    two-way ANOVA statistic of the seed effect on (seeds - 1, (seeds - 1)(routes - 1)) degrees of
    freedom (large: the seeds differ as wholes)."""
    m = np.asarray(scores, float)
    n_seeds, n_routes = m.shape
    if n_seeds < 2 or n_routes < 2:
        raise ValueError(f"need at least two seeds and two routes, got {n_seeds} x {n_routes}")
    means = m.mean(axis=1)
    v = float(means.var(ddof=1))
    w = float(m.var(axis=0, ddof=1).mean())
    rest = m - m.mean(axis=0, keepdims=True) - means[:, None] + m.mean()
    ms_rest = float((rest ** 2).sum()) / ((n_seeds - 1) * (n_routes - 1))
    seed_var = (v - w / n_routes) / (1 - 1 / n_routes)
    return {"seeds": n_seeds, "routes": n_routes, "sd": math.sqrt(v), "routes_sd": math.sqrt(w / n_routes),
            "routes_share": (w / n_routes) / v if v > 0 else float("nan"), "seed_sd": math.sqrt(max(seed_var, 0.0)),
            "F": n_routes * v / ms_rest if ms_rest > 0 else float("inf")}


def seeds_to_resolve(sd: float, gap: float, most: int = 21) -> int | None:
    """The fewest seeds whose t interval of the per-seed mean difference, at the standard
    deviation ``sd`` measured, is narrower than ``|gap|``; None if more than ``most - 1`` (or
    never: a gap of 0, an unknown ``sd``)."""
    for n in range(2, most):
        if t975(n - 1) * sd / math.sqrt(n) < abs(gap):
            return n
    return None


def paired(runs, better: str, worse: str, metric: str):
    """Mean and 95 % CI of the per-route difference better - worse (sign-flipped for lower-is-better),
    pooled over the seeds both have. None if either is missing."""
    if better not in runs or worse not in runs:
        return None
    return paired_stats(*route_differences(runs, better, worse, metric))


def paired_stats(diffs: list, per_seed: list):
    """``paired``'s result from ``route_differences``'s: mean, CI, pairs, seeds (None if no pairs)."""
    if not diffs:
        return None
    d = np.array(diffs)
    ci = 1.96 * d.std(ddof=1) / math.sqrt(len(d)) if len(d) > 1 else float("inf")
    if len(per_seed) >= 2:          # seeds vary more than routes do: the interval must cover them
        ci = max(ci, t975(len(per_seed) - 1) * float(np.std(per_seed, ddof=1)) / math.sqrt(len(per_seed)))
    return float(d.mean()), float(ci), len(d), len(per_seed)


def paired_line(label: str, runs, better: str, worse: str, metric: str) -> str:
    """One metric's paired comparison as the control folders' READMEs print it: mean ± CI, the
    per-seed means and whether the interval excludes 0 (``paired``'s statistics)."""
    diffs, per_seed = route_differences(runs, better, worse, metric)
    mean, ci, _, _ = paired_stats(diffs, per_seed)
    sign = " (fewer is +)" if metric in LOWER_IS_BETTER else ""
    return (f"- {label}{metric}{sign}: {mean:+.2f} ± {ci:.2f} (per seed {', '.join(f'{d:+.2f}' for d in per_seed)}; "
            f"{'resolved' if abs(mean) > ci else 'not resolved'})")


#: Stage 2's validation metrics (run.json's provenance.val_metrics) the control tables show.
VAL_METRICS = ("ADE", "FDE", "path_ADE", "mIoU", "pair_acc")


def control_pairs(default: dict, changed: dict, row: str, labels=("default", "changed")) -> list:
    """The seeds where ``row`` has a run in both ``default`` and ``changed`` (load_runs results),
    after checking that each pair started stage 2 from the same stage-1 bytes (run.json's
    checkpoint digest): a pair that did not is no paired unit, and exits naming the seed and the
    two runs by ``labels`` (e.g. ("2-epoch", "4-epoch"))."""
    seeds = sorted(set(default.get(row, {})) & set(changed.get(row, {})))
    for s in seeds:
        a, b = (r[row][s]["provenance"]["checkpoint_sha256"]["stage1"] for r in (default, changed))
        if a != b:
            sys.exit(f"{row} seed {s}: the {labels[1]} run's stage 1 ({b}) is not its {labels[0]} partner's ({a}); "
                     "it is no paired unit")
    return seeds


def control_table(default: dict, changed: dict, arms: tuple, metrics=("DS", "SR", "CRoute")) -> str:
    """One row's runs at the default value of an option and at a changed one, seed by seed: stage 2's
    validation metrics ("--" for a head the row has not), its wall time and the closed-loop
    ``metrics``; then changed − default paired per route over the seeds. ``default`` and
    ``changed``: seed -> run; ``arms``: (what the option is, the default's label, the changed one's)."""
    what, a, b = arms
    seeds = sorted(set(default) & set(changed))
    out = [f"| seed | {what} | " + " | ".join(VAL_METRICS) + " | stage 2 (s) | " + " | ".join(metrics) + " |",
           "|---|---|" + "---|" * (len(VAL_METRICS) + 1 + len(metrics))]
    for s in seeds:
        for label, run in ((a, default[s]), (b, changed[s])):
            p = run["provenance"]
            val = [f"{p['val_metrics'][k]:.3f}" if k in p["val_metrics"] else "--" for k in VAL_METRICS]
            out.append(f"| {s} | {label} | " + " | ".join(val)
                       + f" | {p['wall_time_s']['stage2']:.0f} | " + " | ".join(f"{run['metrics'][m]:.2f}" for m in metrics) + " |")
    out += ["", f"**{b} − {a} {what}**, paired per route over seeds {','.join(map(str, seeds))} (fewer collision routes is +):", ""]
    out += [paired_line("", {"changed": changed, "default": default}, "changed", "default", m) for m in metrics]
    return "\n".join(out)


def paired_cells(runs, better: str, worse: str, metrics=("DS", "SR", "CRoute")) -> list[str]:
    """``paired`` for each metric, formatted "+m ± ci" ("--" where missing): the comparison
    rows of the experiment folders' compare.py."""
    cells = []
    for metric in metrics:
        res = paired(runs, better, worse, metric)
        cells.append("--" if res is None else f"{res[0]:+.2f} ± {res[1]:.2f}")
    return cells


def verdict(res) -> str:
    if res is None:
        return "missing"
    m, ci = res[0], res[1]
    if m - ci > 0:
        return "supported"
    if m > 0:
        return "weakly supported (CI includes 0)"
    if m + ci < 0:
        return "contradicted"
    return "not supported (CI includes 0)"


def fmt(m, ci, digits=2):
    if m is None or (isinstance(m, float) and math.isnan(m)):
        return "--"
    return f"{m:.{digits}f}" if ci is None else f"{m:.{digits}f} ± {ci:.{digits}f}"


def build_table(runs, rows: dict, columns: list) -> list[dict]:
    out = []
    for name, spec in rows.items():
        row = {"name": name, "label": spec["label"], "seeds": len(runs.get(name, {}))}
        for k, col in enumerate(columns):
            vals = [s["metrics"].get(col) for s in runs.get(name, {}).values()]
            m, ci = mean_ci(vals)
            row[col] = (m, ci)
            paper = spec.get("paper")
            row[f"paper_{col}"] = paper[k] if paper else None
        out.append(row)
    return out


def render(table: list[dict], columns: list, caption: str, claims: list) -> dict:
    digits = {"Coll_per_km": 3}
    head = ["Setting", "seeds"] + [f"{LABELS[c]}" for c in columns]
    md = io.StringIO()
    md.write(f"**{caption}** (ours: mean ± 95% CI over seeds; paper in parentheses; -- = missing)\n\n")
    md.write("| " + " | ".join(head) + " |\n|" + "---|" * len(head) + "\n")
    tex = io.StringIO()
    tex.write("\\begin{tabular}{l" + "c" * (len(columns) + 1) + "}\n\\toprule\n" + " & ".join(head) + " \\\\\n\\midrule\n")
    rows_csv = []
    for r in table:
        cells = []
        for c in columns:
            m, ci = r[c]
            p = r[f"paper_{c}"]
            s = fmt(m, ci, digits.get(c, 2))
            cells.append(s + (f" ({p:.{digits.get(c, 2)}f})" if p is not None else ""))
            rows_csv.append({"table": caption, "setting": r["name"], "metric": c, "mean": None if math.isnan(m) else m,
                             "ci95": ci, "seeds": r["seeds"], "paper": p})
        md.write(f"| {r['label']} | {r['seeds']} | " + " | ".join(cells) + " |\n")
        tex.write(f"{r['label']} & {r['seeds']} & " + " & ".join(c.replace('±', '$\\pm$') for c in cells) + " \\\\\n")
    tex.write("\\bottomrule\n\\end{tabular}\n")
    if claims:
        md.write("\nClaims check (paired per-route differences pooled over seeds, mean ± 95% CI; with two or more "
                 "seeds the interval is at least the t-interval of the per-seed mean differences):\n\n")
        for claim in claims:
            md.write(claim_line(*claim) + "\n")
    return {"md": md.getvalue(), "tex": tex.getvalue(), "csv": rows_csv}


def claim_line(text: str, res, v: str) -> str:
    """One claims-check line as the tables write it, from one of ``claims_check``'s results."""
    detail = "" if res is None else (f" — Δ = {res[0]:+.2f} ± {res[1]:.2f} over {res[2]} route-seed pairs"
                                     + (", one seed: the interval covers routes, not seeds" if res[3] < 2
                                        else f", {res[3]} seeds")
                                     + (f"; weakest link {res[4][0]} - {res[4][1]}" if len(res) > 4 else ""))
    return f"- {text}: **{v}**{detail}"


def write_table(base: str, rendered: dict) -> None:
    """A rendered table as ``base``.md, .tex and .csv."""
    _write(base + ".md", rendered["md"])
    _write(base + ".tex", rendered["tex"])
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=["table", "setting", "metric", "mean", "ci95", "seeds", "paper"])
    w.writeheader()
    w.writerows(rendered["csv"])
    _write(base + ".csv", buf.getvalue())


def _write(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def write_block(readme: str, name: str, body: str) -> bool:
    """Replace what stands between ``<!-- name:start -->`` and ``<!-- name:end -->`` in
    ``readme`` with ``body`` (atomic rename). False, and nothing written, without both markers."""
    with open(readme) as f:
        text = f.read()
    a, b = f"<!-- {name}:start -->", f"<!-- {name}:end -->"
    if a not in text or b not in text:
        return False
    _write(readme, text[: text.index(a) + len(a)] + "\n" + body + "\n" + text[text.index(b):])
    return True


def ds_by_seed_md(runs: dict, names) -> str:
    """A Markdown table of each of ``names``' DS per seed (``--`` where a row lacks a seed), with
    its mean and standard deviation over the seeds it has: for the results folders' scripts."""
    names = sorted(names)
    seeds = sorted(set().union(*(runs[n] for n in names)))
    lines = ["| row | " + " | ".join(f"seed {s}" for s in seeds) + " | mean | std |",
             "|---|" + "---|" * (len(seeds) + 2)]
    for n in names:
        ds = [runs[n][s]["metrics"]["DS"] if s in runs[n] else None for s in seeds]
        have = [d for d in ds if d is not None]
        std = f"{np.std(have, ddof=1):.2f}" if len(have) > 1 else "--"
        lines.append(f"| `{n}` | " + " | ".join("--" if d is None else f"{d:.2f}" for d in ds)
                     + f" | {np.mean(have):.2f} | {std} |")
    return "\n".join(lines)


def write_blocks(readme: str, blocks) -> None:
    """Write each ``(name, body)`` of ``blocks`` into ``readme`` (``write_block``) and print it; a
    readme or a pair of markers missing exits with a one-line error that names them (the blocks
    before it are written). For the results folders' compare scripts."""
    for name, body in blocks:
        if not (os.path.exists(readme) and write_block(readme, name, body)):
            raise SystemExit(f"{readme}: no '<!-- {name}:start -->' / '<!-- {name}:end -->' markers; add them")
        print(body + "\n")


def bar_chart(table, columns, title, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(columns), figsize=(3.2 * len(columns), 3.2))
    axes = np.atleast_1d(axes)
    for ax, c in zip(axes, columns):
        names = [r["label"] for r in table]
        means = [r[c][0] for r in table]
        errs = [r[c][1] or 0.0 for r in table]
        papers = [r[f"paper_{c}"] for r in table]
        x = np.arange(len(names))
        ax.bar(x - 0.2, np.nan_to_num(means), 0.4, yerr=errs, capsize=3, label="ours")
        ax.bar(x + 0.2, [p if p is not None else 0 for p in papers], 0.4, alpha=0.5, label="paper")
        ax.set_xticks(x, names, rotation=30, ha="right", fontsize=8)
        ax.set_title(LABELS[c])
    # one legend for the figure, above the panels, so it never covers a bar
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper right", ncol=2, fontsize=8, frameon=False)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    from drif.figures import save_figure
    save_figure(fig, path, 100)


def report(results: str = "results", ablations: str = "ablations", readme: str | None = "README.md") -> dict:
    runs = load_runs(results)
    os.makedirs(os.path.join(results, "tables"), exist_ok=True)
    os.makedirs(os.path.join(results, "figures"), exist_ok=True)
    t1 = OmegaConf.to_container(OmegaConf.load(os.path.join(ablations, "table1.yaml")))
    ab = OmegaConf.to_container(OmegaConf.load(os.path.join(ablations, "ablations.yaml")))
    specs = [("table1", "Table I: closed loop", t1["rows"], t1["columns"])]
    specs += [(k, v["caption"], v["rows"], ab["columns"]) for k, v in ab["tables"].items()]
    out, md_all = {}, []
    for key, caption, rows, columns in specs:
        table = build_table(runs, rows, columns)
        r = render(table, columns, caption, claims_check(runs, key))
        base = os.path.join(results, "tables", key)
        write_table(base, r)
        if key != "table1":
            bar_chart(table, columns, caption, os.path.join(results, "figures", f"{key}.png"))
        md_all.append(r["md"])
        out[key] = table
    in_tables = list(dict.fromkeys([*t1["rows"], *(k for t in ab["tables"].values() for k in t["rows"])]))  # as listed
    beyond = sorted(n for n in runs if n not in in_tables)
    if beyond:                      # runs of experiments the paper does not have, e.g. +augment=shift_rotate
        cols = ["DS", "SR", "CRoute", "MA_mean"]
        table = build_table(runs, {n: {"label": n} for n in ["drif"] + beyond}, cols)
        cl = [(f"{n} beats drif on {m}", paired(runs, n, "drif", m), None) for n in beyond for m in ("DS", "SR")]
        cl = [(t, r, verdict(r)) for t, r, _ in cl]
        r = render(table, cols, "Beyond the paper: runs outside its tables, against drif", cl)
        base = os.path.join(results, "tables", "beyond_paper")
        write_table(base, r)
        md_all.append(r["md"])
        out["beyond_paper"] = table
    paper_ds = {**{k: (v["paper"] or [None])[0] for k, v in t1["rows"].items()},
                **{k: v["paper"][0] for t in ab["tables"].values() for k, v in t["rows"].items()}}
    extra = (suite_check(runs) + "\n" + seed_spread(runs, paper_ds) + "\n" + failure_modes(runs) + "\n"
             + wall_times(runs, in_tables) + "\n" + sweep_projection(runs, set(in_tables)))
    _write(os.path.join(results, "tables", "seed_spread_and_wall_time.md"), extra)
    md_all.append(extra)
    if readme and os.path.exists(readme):
        write_block(readme, "tables", "\n".join(md_all))
    return out


def claims_check(runs: dict, key: str) -> list:
    """Table ``key``'s claims check: (text, result, verdict) for each of its CLAIMS (CLAIMS_BY_TABLE),
    a chain of pairs taking its weakest link's result (``_all``)."""
    out = []
    for i in CLAIMS_BY_TABLE.get(key, []):
        text, metric, pairs = CLAIMS[i]
        res = paired(runs, *pairs[0], metric) if len(pairs) == 1 else _all(runs, pairs, metric)
        out.append((text, res, verdict(res)))
    return out


def table1_md(runs: dict, caption: str, ablations: str = "ablations") -> str:
    """Table I and its claims check as ``report`` writes them, over ``runs`` (Markdown): for the
    experiment folders that read it over other runs (more seeds, other control)."""
    t1 = OmegaConf.to_container(OmegaConf.load(os.path.join(ablations, "table1.yaml")))
    return render(build_table(runs, t1["rows"], t1["columns"]), t1["columns"], caption,
                  claims_check(runs, "table1"))["md"].rstrip()


def suite_check(runs) -> str:
    """Were all runs evaluated on the same routes? Route ids are hashes of each route's content,
    so a run whose set of ids differs from the most common one drove (partly) other routes, e.g.
    a suite built on a CPU whose floating-point kernels round differently. Paired comparisons
    then use only the routes both runs have."""
    suites: dict = {}
    for name in sorted(runs):
        for seed in sorted(runs[name]):
            ids = frozenset(r["route_id"] for r in runs[name][seed]["records"])
            if ids:
                suites.setdefault(ids, []).append(f"{name} s{seed}")
    md = io.StringIO()
    md.write("**Route suites** (sets of route ids among the runs' records)\n\n")
    if len(suites) <= 1:
        md.write(f"All {sum(len(v) for v in suites.values())} runs drove the same routes.\n")
        return md.getvalue()
    common = max(suites, key=lambda k: (len(suites[k]), sorted(k)))
    md.write(f"{len(suites[common])} runs drove the most common suite ({len(common)} routes); "
             "these did not, so their paired comparisons use only the shared routes:\n\n")
    for ids, names in sorted(suites.items(), key=lambda kv: kv[1]):
        if ids is not common:
            md.write(f"- {', '.join(names)}: {len(ids & common)} of {len(common)} route ids shared, "
                     f"{len(ids - common)} others\n")
    return md.getvalue()


def seed_spread(runs, paper_rows: dict, claims=CLAIMS) -> str:
    """Is the default scale big enough? DS per seed of every variant with two or more seeds,
    next to the DS gaps the paper reports between the rows its claims compare."""
    md = io.StringIO()
    md.write("**Seed-to-seed spread of DS** (seeds change initialisation, data order and stage 1; "
             "the suite and the data are the same unless the route-suite check above says otherwise)\n\n| Setting | DS per seed | mean | std | max - min |\n|---|---|---|---|---|\n")
    spread = {}
    for name in sorted(runs):
        ds = [runs[name][k]["metrics"]["DS"] for k in sorted(runs[name])]
        if len(ds) < 2:
            continue
        spread[name] = float(np.std(ds, ddof=1))
        md.write(f"| {name} | " + ", ".join(f"{v:.2f}" for v in ds) +
                 f" | {np.mean(ds):.2f} | {spread[name]:.2f} | {max(ds) - min(ds):.2f} |\n")
    if not spread:
        md.write("| (no variant has two seeds yet) | | | | |\n")
    ref = spread.get("drif")
    md.write("\nThe paper's DS gaps between the rows its claims compare"
             + (f", against `drif`'s seed std ({ref:.2f}):" if ref is not None else " (no `drif` spread yet):") + "\n\n")
    seen, rows = set(), []
    for text, metric, pairs in claims:
        for a, b in pairs:
            if (a, b) in seen or a not in paper_rows or b not in paper_rows:
                continue
            seen.add((a, b))
            pa, pb = paper_rows[a], paper_rows[b]
            if pa is None or pb is None:
                continue
            gap = pa - pb
            judge = "" if ref is None else (f" — {abs(gap) / ref:.1f}x the seed std" if ref > 0 else "")
            md.write(f"- {a} - {b}: {gap:+.2f}{judge}\n")
            rows.append((a, b, gap))
    md.write("\nWould more seeds resolve the paper's gaps? Our paired DS difference for the same pairs (pooled "
             "over the seeds both rows have, as in the claims checks), whether the paper's gap lies inside its "
             "interval, the standard deviation of the per-seed mean differences, and the fewest seeds whose "
             "t interval at that deviation would be narrower than the paper's gap (the route-level interval "
             "shrinks with them and is smaller already). A deviation from three seeds is itself uncertain (its 95 % "
             "range is about 0.5x to 6x the value), so read the counts as orders of magnitude:\n\n"
             "| pair | paper | ours | paper's gap inside ours? | seeds | sd of per-seed differences | seeds to resolve the paper's gap |\n"
             "|---|---|---|---|---|---|---|\n")
    for a, b, gap in rows:
        diffs, per_seed = route_differences(runs, a, b, "DS") if a in runs and b in runs else ([], [])
        res = paired_stats(diffs, per_seed)
        if res is None:
            md.write(f"| {a} - {b} | {gap:+.2f} | -- | -- | 0 | -- | -- |\n")
            continue
        inside = "yes" if abs(res[0] - gap) <= res[1] else "no"
        if len(per_seed) < 2:
            sd_txt, need = "--", "-- (one seed)"
        else:
            sd = float(np.std(per_seed, ddof=1))
            n = seeds_to_resolve(sd, gap)
            sd_txt = f"{sd:.2f}"
            need = str(n) if n is not None else ("never (a gap of 0)" if gap == 0 else "more than 20")
        md.write(f"| {a} - {b} | {gap:+.2f} | {res[0]:+.2f} ± {res[1]:.2f} | {inside} | {len(per_seed)} | {sd_txt} | {need} |\n")
    return md.getvalue()


FAILURES = [("collisions_vehicle", "vehicle coll."), ("collisions_layout", "layout coll."),
            ("outside_route_lanes", "outside lanes"), ("route_dev", "route dev."), ("vehicle_blocked", "blocked"),
            ("route_timeout", "route timeout"), ("red_light", "red light"), ("stop_infraction", "stop sign"),
            ("yield_emergency_vehicle_infractions", "emerg. yield"), ("scenario_timeouts", "scen. timeout")]


def failure_modes(runs: dict) -> str:
    """What goes wrong: the share of routes (pooled over seeds) with at least one infraction of
    each kind. Min-speed events are left out: Bench2Drive records them on every route and never
    penalises them."""
    md = io.StringIO()
    md.write("**Failure modes** (% of routes, pooled over seeds, with at least one infraction of each kind; "
             "a route can have several)\n\n| Setting | seeds | routes | "
             + " | ".join(lab for _, lab in FAILURES) + " |\n|---|---|---|" + "---|" * len(FAILURES) + "\n")
    for name in sorted(runs):
        recs = [r for seed in sorted(runs[name]) for r in runs[name][seed]["records"]]
        if not recs:
            continue
        share = [100.0 * sum(bool((r.get("infractions") or {}).get(k)) for r in recs) / len(recs) for k, _ in FAILURES]
        md.write(f"| {name} | {len(runs[name])} | {len(recs)} | " + " | ".join(f"{v:.1f}" for v in share) + " |\n")
    return md.getvalue()


#: What the full sweep (11 variants x 3 seeds) builds: one dataset; four label caches (4-frame with
#: R1+R2+R3, R3 only and R1+R2; 1-frame); a stage-1 checkpoint per input kind (4- and 1-frame) and
#: seed; a stage 2 and a closed-loop evaluation per learned variant and seed (9 of the 30 stage-2
#: runs keep the aux losses); the rule-based rows evaluate once for all three seeds.
SWEEP_COUNTS = {"collect": 1, "label": 4, "stage1": 6, "stage2": 21, "stage2 (aux kept)": 9, "eval": 30}
RULE_ROWS = ("expert", "sanity_stop", "sanity_cruise")
#: For runs without ``provenance.reused_stages``: a shared stage (collect, label, stage 1) that took
#: less than this [s] was reused, not built. An artifact that the committed runs only reused (its
#: builder was rerun since) has no build time.
REUSED_BELOW_S = 5.0
AUX_KEPT = ("tfpp", "tfpp_single", "stage2_aux")


STAGES = ("collect", "label", "stage1", "stage2", "eval")


def reused_of(prov: dict) -> set:
    """The stages a run did not build but read from a cache (its time there is a reuse, no cost).
    Runs that predate ``provenance.reused_stages`` are judged by time (see ``REUSED_BELOW_S``)."""
    w, listed = prov.get("wall_time_s") or {}, prov.get("reused_stages")
    out = set(listed) if listed is not None else {
        s for s in ("collect", "label", "stage1") if s in w and float(w[s]) < REUSED_BELOW_S}
    if (prov.get("evaluation") or {}).get("reused"):
        out.add("eval")                    # a cached evaluation: its cost is counted where it was built
    return out


def wall_times(runs: dict, order=None) -> str:
    """Measured wall time of every run, per stage, and the sweep total they add up to: every shared
    artifact is built by the first run that needs it, so over a sweep made one run at a time the
    sum is the sweep's wall time. ``order``: run names first, in this order (the rest sorted)."""
    names = [n for n in (order or ()) if n in runs] + sorted(set(runs) - set(order or ()))
    md = io.StringIO()
    md.write("**Wall time per run** (seconds, from each run's provenance; \"reused\": the stage's artifact "
             "existed, \"--\": the run has no such stage, e.g. a rule-based row has no training)\n\n"
             "| run | seed | commit | " + " | ".join(STAGES) + " | total | DS |\n|---|---|---|" + "---|" * (len(STAGES) + 2) + "\n")
    total, n = 0.0, 0
    for name in names:
        for seed in sorted(runs[name]):
            prov = runs[name][seed]["provenance"]
            w, reused = prov.get("wall_time_s") or {}, reused_of(prov)
            t = sum(float(w[s]) for s in STAGES if s in w and s not in reused)
            total, n = total + t, n + 1
            cells = ["--" if s not in w else "reused" if s in reused else f"{float(w[s]):.0f}" for s in STAGES]
            md.write(f"| `{name}` | {seed} | {(prov.get('git_sha') or '?')[:7]} | " + " | ".join(cells)
                     + f" | {t:.0f} | {fmt(runs[name][seed]['metrics'].get('DS'), None)} |\n")
    md.write(f"\n{n} runs, {total / 3600:.2f} h ({total / 60:.0f} min) in all.\n")
    return md.getvalue()


def sweep_projection(runs: dict, paper_names: set, budget_h: float = 6.0) -> str:
    """The wall time the whole default-scale sweep would take, from the medians of the stages the
    committed runs of the paper's variants measured. A shared artifact (dataset, label cache,
    stage-1 checkpoint) counts once, at the longest time any run using it spent on it (the run
    that built it; the others only read it). An artifact that every committed run only reused
    (its builder was rerun later, reusing it) is not a measurement."""
    art_of = {"collect": "dataset", "label": "labels", "stage1": "stage1"}
    built: dict = {stage: {} for stage in art_of}   # stage -> artifact id -> the time it took to build
    stage2 = {"stage2": [], "stage2 (aux kept)": []}
    evals, rule = {}, {}                  # evaluation key -> the time it took to build
    for name in sorted(runs):
        if name not in paper_names:
            continue
        for seed in sorted(runs[name]):
            prov = runs[name][seed]["provenance"]
            w, art = prov.get("wall_time_s") or {}, prov.get("artifacts") or {}
            ev = prov.get("evaluation") or {}
            t_eval = ev.get("built_in_s") if ev.get("reused") else w.get("eval")
            if t_eval is not None:
                into = rule.setdefault(name, {}) if name in RULE_ROWS else evals
                ekey = ev.get("key", f"{name}/{seed}")
                into[ekey] = max(into.get(ekey, 0.0), float(t_eval))
            if name in RULE_ROWS:
                continue
            reused = reused_of(prov)
            for stage, key in art_of.items():
                if stage in w and key in art and stage not in reused:               # a reuse is no build time
                    built[stage][art[key]] = max(built[stage].get(art[key], 0.0), float(w[stage]))
            if "stage2" in w:
                stage2["stage2 (aux kept)" if name in AUX_KEPT else "stage2"].append(float(w["stage2"]))
    measured = {**{k: list(v.values()) for k, v in built.items()}, **stage2, "eval": list(evals.values())}
    md = io.StringIO()
    md.write("**The whole sweep, projected** (11 variants x 3 seeds at this scale, from the medians of the stages "
             "the committed runs measured; the runs may come from different sessions' machines)\n\n"
             "| stage | measured | median s | needed | subtotal s |\n|---|---|---|---|---|\n")
    total, gaps = 0.0, []
    for stage, n in SWEEP_COUNTS.items():
        v = measured[stage]
        if not v:
            gaps.append(stage)
            md.write(f"| {stage} | 0 | -- | {n} | -- |\n")
            continue
        med = float(np.median(v))
        total += n * med
        md.write(f"| {stage} | {len(measured[stage])} | {med:.0f} | {n} | {n * med:.0f} |\n")
    rule_s = sum(sum(v.values()) for v in rule.values())
    total += rule_s
    missing_rules = [r for r in RULE_ROWS if r not in rule]
    gaps += [f"rule row {r}" for r in missing_rules]
    md.write(f"| rule-based rows ({', '.join(sorted(rule)) or 'none'}) | {len(rule)} | -- | 1 each | {rule_s:.0f} |\n")
    md.write(f"\nProjected: {total:.0f} s = **{total / 3600:.2f} h** against the {budget_h:g} h budget"
             + (f" ({'within' if total <= budget_h * 3600 else 'over'} it)" if not gaps else
                f"; not measured yet, so left out: {', '.join(gaps)}") + ".\n")
    return md.getvalue()


VERDICT_RANK = ("contradicted", "not supported", "weakly supported", "supported")


def _all(runs, pairs, metric):
    """A chain claim holds only as far as every link holds: report the weakest link, the one with
    the weakest verdict (a link whose mean is below 0 outranks one whose interval merely reaches
    it), then the lowest lower bound; the link's names are appended to the result."""
    res = [paired(runs, a, b, metric) for a, b in pairs]
    if any(r is None for r in res):
        return None
    rank = lambda r: next(i for i, v in enumerate(VERDICT_RANK) if verdict(r).startswith(v))  # noqa: E731
    k = min(range(len(res)), key=lambda i: (rank(res[i]), res[i][0] - res[i][1]))
    return res[k] + (pairs[k],)


#: provenance keys that describe the run's making or outcome, not its options (``diff_runs`` lists
#: the other keys that differ; a few of these it shows in lines of their own)
_PROVENANCE_NOT_OPTIONS = ("git_sha", "config_hash", "command", "cpu", "checkpoint", "checkpoint_sha256", "wall_time_s",
                               "reused_stages", "artifacts", "evaluation", "val_metrics", "bg_crash_ticks")


def _digests(run: dict) -> dict:
    """stage -> checkpoint digest (older runs that evaluated a given checkpoint kept its digest as a
    bare string: the stage-2 checkpoint they drove, as later runs record it)."""
    sha = run["provenance"].get("checkpoint_sha256") or {}
    return {"stage2": sha} if isinstance(sha, str) else sha


def stage2_digest(run: dict):
    """The sha256 prefix of the stage-2 checkpoint a run (``load_run``'s, or its run.json) drove;
    None for a rule agent: for the results folders' scripts that pair runs of the same weights."""
    return _digests(run).get("stage2")


def _at(c: dict, path: str):
    for part in path.split("."):
        if not isinstance(c, dict) or part not in c:
            return None
        c = c[part]
    return c


def _settings(a: str, b: str) -> list[str]:
    """``diff_runs``' lines on the two runs' settings: ``drif.run.saved_diff`` of their config.yaml,
    a block (a head, an option group) that one run has and the other has not shown as one line
    with all its settings."""
    from drif.run import _flat, saved_diff
    cfg = []
    for label, d in (("A", a), ("B", b)):
        p = os.path.join(d, "config.yaml")
        if not os.path.exists(p):
            return [f"- settings: not compared ({label} has no config.yaml)"]
        try:
            c = OmegaConf.to_container(OmegaConf.load(p), resolve=True)
        except Exception as e:  # noqa: BLE001  (any unreadable YAML)
            raise SystemExit(f"{p}: not a readable config ({type(e).__name__}); restore it from the run's commit")
        if not isinstance(c, dict) or not isinstance(c.get("agent"), dict) or "kind" not in c["agent"]:
            return [f"- settings: not compared ({label}'s config.yaml has no agent.kind)"]
        cfg.append(c)
    try:
        diff = saved_diff(*cfg)
    except (KeyError, TypeError) as e:
        return [f"- settings: not compared (a config.yaml lacks {e})"]
    blocks, plain = {}, {}
    for k, v in diff.items():
        parts = k.split(".")
        block = next((".".join(parts[:i]) for i in range(1, len(parts) + 1)
                      if isinstance(_at(cfg[0], ".".join(parts[:i])), dict) != isinstance(_at(cfg[1], ".".join(parts[:i])), dict)), None)
        if block is None:
            plain[k] = v
        else:
            blocks.setdefault(block, None)
    from drif.config import ABSENT_AT
    shown = dict(plain)
    for block in blocks:
        sides = []
        for c in cfg:
            v = _at(c, block)
            if isinstance(v, dict):     # with the settings an older config leaves out at their "as before" value
                v = _flat(v)
                v.update({k[len(block) + 1:]: d for k, d in ABSENT_AT.items()
                          if k.startswith(block + ".") and d is not None and k[len(block) + 1:] not in v})
            sides.append(f"on ({', '.join(f'{kk}={vv}' for kk, vv in v.items())})" if isinstance(v, dict)
                         else "off" if v is None else str(v))
        shown[block] = tuple(sides)
    n = len(shown)
    out = [f"- settings: {n} key{' differs' if n == 1 else 's differ'}"]
    out += [f"  - `{k}`: A {va}, B {vb}" for k, (va, vb) in sorted(shown.items())]
    if any(c["agent"]["kind"] != "drif" for c in cfg):
        out.append("  (a rule-based agent: the data, model and training settings it never reads are left out, as its "
                   "config hash leaves them; agent options are shown)")
    return out


def diff_runs(a: str, b: str) -> str:
    """What differs between two finished run folders, as Markdown: their settings (``config.yaml``,
    run-control keys left out) and other recorded options, the commands that made them, checkpoint
    bytes, the CPU and its kernels; how many routes both drove alike and which not; A − B per
    metric paired over the routes both drove; and A − B's DS per scenario type."""
    from drif.run import _flat
    runs = {"A": {0: load_run(a)}, "B": {0: load_run(b)}}
    x, y = runs["A"][0], runs["B"][0]
    out = [f"- A: `{a}`", f"- B: `{b}`"] + _settings(a, b)
    px, py = x["provenance"], y["provenance"]
    other = [k for k in sorted(set(px) | set(py)) if k not in _PROVENANCE_NOT_OPTIONS and px.get(k) != py.get(k)]
    out += [f"- recorded `{k}`: A {px.get(k, 'not recorded')}, B {py.get(k, 'not recorded')}" for k in other]
    for label, r in (("A", x), ("B", y)):
        sha_ = r["provenance"].get("git_sha")
        out.append(f"- {label}'s command: `{r['provenance'].get('command', 'not recorded')}` (commit "
                   f"{str(sha_)[:8] if sha_ else 'not recorded'})"
                   + (f"; it evaluated `{r['provenance']['checkpoint']}`" if r["provenance"].get("checkpoint") else ""))
    sha = [_digests(r) for r in (x, y)]
    if not (sha[0] or sha[1]):
        out.append("- checkpoints: no digests recorded (a rule-based agent, or a run from before they were)")
    for stage in sorted(set(sha[0]) | set(sha[1])):
        u, v = (s.get(stage) for s in sha)
        out.append(f"- {stage.replace('stage', 'stage ')} checkpoint: " + (f"the same bytes ({str(u)[:16]})" if u == v and u else
                   f"A {str(u or 'none recorded')[:16]}, B {str(v or 'none recorded')[:16]}"))
    cpu = [c if isinstance(c, dict) else {} for c in (r["provenance"].get("cpu") for r in (x, y))]
    for label, c in zip("AB", cpu):
        ids = c.get("cpuid") or {}
        out.append(f"- {label}'s machine: {c.get('model', 'not recorded')}"
                   + (f", family {ids['cpu family']} model {ids['model']}" if "cpu family" in ids else ""))
    if not (cpu[0] and cpu[1]):
        out.append("- CPU features, kernels and numerical pins: not compared (" + " and ".join(
            label for label, c in zip("AB", cpu) if not c) + " recorded none)")
    else:
        fa, fb = ({("env." + k[5:] if k.startswith("pins.") else k): v for k, v in _flat(c).items()} for c in cpu)
        def same(k):                # an environment variable unset or not recorded: the same (older runs kept fewer)
            u, v = fa.get(k, "?"), fb.get(k, "?")
            return u == v or (k.startswith("env.") and {u, v} <= {None, "?"})
        apart = [k for k in sorted(set(fa) | set(fb)) if not same(k) and not k.startswith("cpuid.") and k not in ("model", "machine")]

        def val(f, k):
            return "not recorded" if k not in f else "unset" if f[k] is None else f[k]
        out.append("- CPU features, kernels and numerical pins: " + ("the same as recorded" if not apart else "differ in " + "; ".join(
            f"`{k}` A {val(fa, k)}, B {val(fb, k)}" for k in apart)))
    same, both = equal_records(x["records"], y["records"])
    empty = [label for label, r in (("A", x), ("B", y)) if not r["records"]]
    if empty:
        out.append(f"- route records: {' and '.join(empty)} {'has' if len(empty) == 1 else 'have'} none, so nothing is paired")
    elif not both:
        out.append("- route records: no route in common (the two runs drove other suites), so nothing is paired")
    else:
        apart = routes_apart(x["records"], y["records"])
        shown = ", ".join(map(str, apart[:30])) + (f" (+{len(apart) - 30} more)" if len(apart) > 30 else "")
        out.append(f"- route records: {same} of the {both} routes both drove are equal (less wall time)"
                   + (f"; otherwise (suite index): {shown}" if apart else "")
                   + (f"; A drove {len(x['records'])} routes, B {len(y['records'])}" if len(x["records"]) != both or len(y["records"]) != both else ""))
    head = (f"A − B paired over the {both} routes both drove (95 % CI)" if both else
            "A − B paired per route (nothing to pair)")
    out += ["", f"| metric | A (its routes) | B (its routes) | {head} |", "|---|---|---|---|"]
    for m in ("DS", "SR", "CRoute", "Coll_per_km", "MA_mean", "Comfort"):
        va, vb = (r["metrics"].get(m) for r in (x, y))
        if not (isinstance(va, (int, float)) and isinstance(vb, (int, float))):
            continue
        res = paired(runs, "A", "B", m) if m in ROUTE_METRICS and both else None
        sign = -1 if m in LOWER_IS_BETTER else 1        # paired() flips fewer-is-better metrics; show A − B as is
        cell = "— (not a mean over routes)" if m not in ROUTE_METRICS else "—" if res is None else f"{sign * res[0]:+.2f} ± {res[1]:.2f}"
        out.append(f"| {m} | {va:.2f} | {vb:.2f} | {cell} |")
    by_id = {r["route_id"]: r for r in y["records"]}
    pairs = [(r, by_id[r["route_id"]]) for r in x["records"] if r["route_id"] in by_id]
    if pairs:
        out += ["", "| scenario | routes | driven otherwise | DS A − B paired (95 % CI) |", "|---|---|---|---|"]
        for s in sorted({str(p.get("scenario_name", "?")) for p, _ in pairs}):
            sel = [(p, q) for p, q in pairs if str(p.get("scenario_name", "?")) == s]
            d, ci, _, _ = paired_stats([p["scores"]["score_composed"] - q["scores"]["score_composed"] for p, q in sel], [])
            out.append(f"| {s} | {len(sel)} | {sum(driven(p) != driven(q) for p, q in sel)} | {d:+.2f} ± {ci:.2f} |")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m drif.report")
    ap.add_argument("--results", default="results")
    ap.add_argument("--ablations", default="ablations")
    ap.add_argument("--readme", default="README.md")
    ap.add_argument("--diff", nargs=2, metavar=("RUN_A", "RUN_B"),
                    help="print what differs between two run folders (<results>/runs/<name>/seed_<s>) and write nothing")
    a = ap.parse_args(argv)
    if a.diff:
        print(diff_runs(*a.diff))
        return
    report(a.results, a.ablations, a.readme)
    print(f"[drif] tables written to {a.results}/tables/, charts to {a.results}/figures/")


if __name__ == "__main__":
    main()
