"""The report on synthetic run folders: expected cells, CIs, missing cells, claims."""
import json
import os

import numpy as np
import pytest

from drif.report import (control_pairs, control_table, equal_records, mean_ci, merge_runs, report, routes_apart, seed_batches,
                         seed_parts, table1_md, write_blocks)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def fake_run(results, name, seed, scores):
    d = os.path.join(results, "runs", name, f"seed_{seed}")
    os.makedirs(d)
    recs = [{"route_id": f"RouteScenario_{k}_rep0", "scores": {"score_composed": float(s)},
             "drif": {"success": bool(s > 99), "n_collisions": int(s < 60)},
             "infractions": {"collisions_vehicle": ["hit"] if s < 60 else [], "min_speed_infractions": ["50%"]}}
            for k, s in enumerate(scores)]
    m = {"DS": float(np.mean(scores)), "SR": 100.0 * float(np.mean([s > 99 for s in scores])), "MA_mean": 50.0,
         "CRoute": 100.0 * float(np.mean([s < 60 for s in scores])), "n_routes": len(scores)}
    with open(os.path.join(d, "route_records.json"), "w") as f:
        json.dump({"_checkpoint": {"records": recs}}, f)
    with open(os.path.join(d, "run.json"), "w") as f:
        json.dump({"metrics": m, "provenance": {"wall_time_s": {"stage2": 10.0, "eval": 5.0 + seed}}}, f)


def test_mean_ci_is_a_t_interval():
    m, ci = mean_ci([1.0, 2.0, 3.0])
    assert m == 2.0 and abs(ci - 4.303 * 1.0 / np.sqrt(3)) < 1e-9
    assert mean_ci([5.0]) == (5.0, None)


def test_merge_runs_joins_seeds_and_names_a_clash(tmp_path):
    a, b = str(tmp_path / "a"), str(tmp_path / "b")
    fake_run(a, "drif", 0, [70.0, 80.0])
    fake_run(b, "drif", 3, [60.0, 90.0])
    fake_run(b, "tfpp", 3, [50.0, 50.0])
    runs = merge_runs(a, b)
    assert sorted(runs["drif"]) == [0, 3] and sorted(runs["tfpp"]) == [3]
    assert runs["drif"][3]["metrics"]["DS"] == 75.0
    fake_run(b, "drif", 0, [1.0, 2.0])
    try:
        merge_runs(a, b)
    except SystemExit as e:
        assert "drif seed 0" in str(e)
    else:
        raise AssertionError("a seed in two folders must be an error")


def test_table1_md_is_the_reports_table_one_over_the_runs_given(tmp_path):
    res = str(tmp_path / "results")
    rng = np.random.default_rng(1)
    for seed in range(2):
        base = rng.uniform(50, 90, 30)
        fake_run(res, "drif", seed, base + 10)
        fake_run(res, "tfpp", seed, base)
    runs = merge_runs(res)
    md = table1_md(runs, "Table I here", os.path.join(ROOT, "ablations"))
    assert md.startswith("**Table I here**") and "| TF++ | 0 | -- (84.41)" in md       # a missing row is marked
    assert "multi-frame DRiF beats multi-frame TF++ on DS: **supported**" in md
    assert "Δ = +10.00" in md and f"over {2 * 30} route-seed pairs, 2 seeds" in md
    assert "multi-frame beats single-frame DRiF on DS: **missing**" in md and sorted(runs) == ["drif", "tfpp"]


def test_a_control_table_pairs_each_seed_with_its_default_and_refuses_another_stage_1(tmp_path):
    rng = np.random.default_rng(2)
    for seed in range(2):
        base = rng.uniform(50, 80, 20)
        fake_run(str(tmp_path / "default"), "drif", seed, base)
        fake_run(str(tmp_path / "changed"), "drif", seed, base + 2.0)
    for arm in ("default", "changed"):
        for seed in range(2):
            p = tmp_path / arm / "runs" / "drif" / f"seed_{seed}" / "run.json"
            run = json.loads(p.read_text())
            run["provenance"].update(checkpoint_sha256={"stage1": f"s1-{seed}"}, val_metrics={"ADE": 1.5, "mIoU": 0.4})
            p.write_text(json.dumps(run))
    default, changed = merge_runs(str(tmp_path / "default")), merge_runs(str(tmp_path / "changed"))
    arms = ("schedule", "epoch", "step")
    assert control_pairs(default, changed, "drif") == [0, 1] and control_pairs(default, changed, "tfpp") == []
    md = control_table(default["drif"], changed["drif"], arms)
    assert "| 1 | step | 1.500 | -- | -- | 0.400 | -- | 10 |" in md                  # a metric the run has not: --
    assert "**step − epoch schedule**, paired per route over seeds 0,1" in md
    assert "- DS: +2.00 ± 0.00 (per seed +2.00, +2.00; resolved)" in md
    changed["drif"][1]["provenance"]["checkpoint_sha256"]["stage1"] = "other"
    with pytest.raises(SystemExit, match="drif seed 1: the step-schedule run's stage 1 \\(other\\) is not its "
                                         "epoch-schedule partner's \\(s1-1\\)"):
        control_pairs(default, changed, "drif", ("epoch-schedule", "step-schedule"))


def test_seed_parts_are_the_defaults_the_others_and_all():
    assert seed_parts({0, 1, 2, 3, 4, 5}) == [(0, 1, 2), (3, 4, 5), (0, 1, 2, 3, 4, 5)]
    assert seed_parts([2, 0, 1]) == [(0, 1, 2)]                  # no others: one part, not three
    assert seed_parts({3, 4}) == [(3, 4)]
    assert seed_parts(set()) == []
    two = ((0, 1, 2), (3, 4, 5))                                 # two batches on one machine type, the rest on another
    assert seed_parts(range(9), (two,)) == [(0, 1, 2), (3, 4, 5), (0, 1, 2, 3, 4, 5), (6, 7, 8), tuple(range(9))]
    assert seed_parts(range(6), (two,)) == [(0, 1, 2), (3, 4, 5), (0, 1, 2, 3, 4, 5)]
    assert seed_parts({0, 1, 2, 6}, (two,)) == [(0, 1, 2), (6,), (0, 1, 2, 6)]
    three = (two, ((6, 7, 8),), ((9, 10, 11),))                 # and a batch on each of two other machine types
    assert seed_parts(range(12), three) == [(0, 1, 2), (3, 4, 5), (0, 1, 2, 3, 4, 5), (6, 7, 8), (9, 10, 11),
                                            tuple(range(12))]
    assert seed_parts(range(6), (((0, 1, 2),), ((3, 4), (5,)))) == [(0, 1, 2), (3, 4), (5,), (3, 4, 5), tuple(range(6))]
    assert seed_parts(range(9), three) == seed_parts(range(9), (two,))   # a batch not made yet reads as before
    assert seed_parts({0, 6, 9, 12}, three) == [(0,), (6,), (9,), (12,), (0, 6, 9, 12)]


def test_seed_batches_read_the_machines_file(tmp_path):
    machines = seed_batches(os.path.join(os.path.dirname(__file__), "..", "results", "more_seeds", "machines.yaml"))
    groups, others = machines[0], tuple(b for batches in machines[1:] for b in batches)
    assert groups[0] == (0, 1, 2) and {s for b in groups + others for s in b} >= set(range(9))
    assert not {s for b in groups for s in b} & {s for b in others for s in b}     # each seed on one CPU type
    bad = tmp_path / "machines.yaml"
    bad.write_text("- cpu: x\n  batch: [[0]]\n")
    with pytest.raises(SystemExit, match="machines.yaml: not a list of.*fix the file"):
        seed_batches(str(bad))


def test_report_tables_missing_cells_and_claims(tmp_path):
    res = str(tmp_path / "results")
    rng = np.random.default_rng(0)
    for seed in range(3):
        base = rng.uniform(50, 100, 40)
        fake_run(res, "drif", seed, np.minimum(base + 10, 100))
        fake_run(res, "absolute", seed, base)
    readme = tmp_path / "README.md"
    readme.write_text("x\n<!-- tables:start -->\nold\n<!-- tables:end -->\ny\n")
    out = report(res, os.path.join(ROOT, "ablations"), str(readme))
    sup = (tmp_path / "results" / "tables" / "supervision.md").read_text()
    assert "**supported**" in sup                                # relative beats absolute on DS
    drif_row = [r for r in out["supervision"] if r["name"] == "drif"][0]
    assert drif_row["seeds"] == 3 and drif_row["DS"][1] is not None
    assert drif_row["paper_DS"] == 88.78
    t1 = (tmp_path / "results" / "tables" / "table1.md").read_text()
    assert "| TF++ | 0 | -- (84.41)" in t1                        # a missing row is marked
    assert "missing" in t1                                       # its claims too
    for ext in ("md", "tex", "csv"):
        assert (tmp_path / "results" / "tables" / f"table1.{ext}").exists()
    assert (tmp_path / "results" / "figures" / "supervision.png").exists()
    extra = (tmp_path / "results" / "tables" / "seed_spread_and_wall_time.md").read_text()
    ds = [json.load(open(os.path.join(res, "runs", "drif", f"seed_{k}", "run.json")))["metrics"]["DS"] for k in range(3)]
    assert f"| drif | {ds[0]:.2f}, {ds[1]:.2f}, {ds[2]:.2f} | {np.mean(ds):.2f} | {np.std(ds, ddof=1):.2f}" in extra
    assert "- drif - absolute: +3.37" in extra                    # the paper's gap, 88.78 - 85.41
    row = [ln for ln in extra.splitlines() if ln.startswith("| drif - absolute | +3.37 | ")][0].split(" | ")
    assert row[3] in ("yes", "no") and row[4] == "3" and (row[6].rstrip(" |").isdigit() or row[6].startswith("more"))
    assert extra.index("| `drif` | 0 |") < extra.index("| `absolute` | 0 |")   # the paper's rows in the yaml order
    assert f"| `drif` | 2 | ? | -- | -- | -- | 10 | 7 | 17 | {ds[2]:.2f} |" in extra and "6 runs, 0.03 h (2 min) in all" in extra
    lines = [ln for ln in extra.splitlines() if ln.startswith("| drif | 3 | 120 |")]
    crash = 100.0 * np.mean([json.load(open(os.path.join(res, "runs", "drif", f"seed_{k}", "run.json")))["metrics"]
                             ["CRoute"] for k in range(3)]) / 100.0
    assert len(lines) == 1 and lines[0].split(" | ")[3] == f"{crash:.1f}"      # vehicle collisions, pooled
    assert lines[0].split(" | ")[4] == "0.0"                                     # no layout collisions
    assert "beyond_paper" not in out                              # every run is in a table
    text = readme.read_text()
    assert "old" not in text and "Table I" in text and text.endswith("y\n")


def test_claim_intervals_cover_seed_to_seed_variation():
    from drif.report import paired, verdict

    def recs(scores):
        return [{"route_id": f"r{k}", "scores": {"score_composed": float(s)}, "drif": {}} for k, s in enumerate(scores)]
    base = np.linspace(40, 60, 50)
    runs = {"a": {}, "b": {}}
    for seed, shift in enumerate([12.0, -9.0, 3.0]):         # per-route diffs are exact within a seed
        runs["a"][seed] = {"records": recs(base + shift)}
        runs["b"][seed] = {"records": recs(base)}
    m, ci, n, seeds = paired(runs, "a", "b", "DS")
    assert abs(m - 2.0) < 1e-9 and n == 150 and seeds == 3
    assert ci > 10.0 and verdict((m, ci, n, seeds)) != "supported"
    one = {"a": {0: runs["a"][0]}, "b": {0: runs["b"][0]}}
    assert paired(one, "a", "b", "DS")[3] == 1 and verdict(paired(one, "a", "b", "DS")) == "supported"
    from drif.report import paired_cells
    ds, sr = paired_cells(one, "a", "b", ("DS", "SR"))
    assert ds == f"+12.00 ± {paired(one, 'a', 'b', 'DS')[1]:.2f}" and sr.startswith("+0.00")
    assert paired_cells(one, "a", "missing") == ["--", "--", "--"]      # a row without runs: cells marked


def test_a_chain_claim_takes_the_verdict_of_its_weakest_link():
    """R3 < R1+R2 < R1+R2+R3: a link whose mean is below 0 makes the chain unsupported, even when
    another link, above 0, has the lower lower bound (its wider interval)."""
    from drif.report import _all, verdict

    def recs(scores):
        return [{"route_id": f"r{k}", "scores": {"score_composed": float(s)}, "drif": {}} for k, s in enumerate(scores)]
    base = np.linspace(40, 60, 50)
    runs = {"r3": {}, "r1_r2": {}, "drif": {}}
    for seed, (up, down) in enumerate([(20.0, -1.0), (-15.0, 0.5), (1.0, -0.5)]):
        runs["r3"][seed] = {"records": recs(base)}
        runs["r1_r2"][seed] = {"records": recs(base + up)}         # link 1: +2.0, a wide interval
        runs["drif"][seed] = {"records": recs(base + up + down)}   # link 2: -0.33, a narrow one
    res = _all(runs, [("r1_r2", "r3"), ("drif", "r1_r2")], "DS")
    assert res[4] == ("drif", "r1_r2") and res[0] < 0
    assert verdict(res[:4]).startswith("not supported")


def test_runs_outside_the_papers_tables_get_their_own_table(tmp_path):
    res = str(tmp_path / "results")
    base = np.random.default_rng(1).uniform(30, 90, 30)
    fake_run(res, "drif", 0, base)
    fake_run(res, "drif_aug", 0, np.minimum(base + 5, 100))
    out = report(res, os.path.join(ROOT, "ablations"), None)
    assert [r["name"] for r in out["beyond_paper"]] == ["drif", "drif_aug"]
    md = (tmp_path / "results" / "tables" / "beyond_paper.md").read_text()
    assert "- drif_aug beats drif on DS: **supported**" in md
    assert (tmp_path / "results" / "tables" / "beyond_paper.csv").exists()


def test_sweep_projection_counts_shared_artifacts_once_and_names_what_is_missing():
    from drif.report import sweep_projection

    def run(w, art=None, ev=None):
        return {"metrics": {}, "records": [], "provenance": {"wall_time_s": w, "artifacts": art or {}, "evaluation": ev or {}}}
    a0 = {"dataset": "d", "labels": "l", "stage1": "s0"}
    runs = {"drif": {0: run({"collect": 100, "label": 10, "stage1": 50, "stage2": 20, "eval": 30}, a0, {"key": "e0"}),
                     1: run({"collect": 1, "label": 1, "stage1": 60, "stage2": 22, "eval": 50}, dict(a0, stage1="s1"), {"key": "e1"})},
            "tfpp": {0: run({"collect": 1, "label": 1, "stage1": 1, "stage2": 30, "eval": 40}, a0, {"key": "e2"})},
            "expert": {0: run({"eval": 200}, {}, {"key": "x"}),
                       1: run({"eval": 1}, {}, {"key": "x", "reused": True, "built_in_s": 200})},
            "drif_aug": {0: run({"stage2": 9999, "eval": 9999}, a0, {"key": "e3"})},   # not a paper row
            "r3": {0: run({"collect": 0, "label": 0.4, "stage1": 0.0, "stage2": 22, "eval": 40},
                          dict(a0, labels="l3", stage1="s9"), {"key": "e4"})},   # its builds were reused: no build times
            "r1_r2": {0: run({"collect": 0, "label": 9, "stage1": 70, "stage2": 22, "eval": 40},
                             dict(a0, labels="l4", stage1="s8"), {"key": "e5"})}}
    runs["r1_r2"][0]["provenance"]["reused_stages"] = ["collect", "stage1"]   # recorded: stage 1 waited on a lock
    md = sweep_projection(runs, {"drif", "tfpp", "expert", "r3", "r1_r2"})
    # collect 100 + label median(10, 9) x 4 + stage1 median(50, 60) x 6 + stage2 median(20, 22, 22, 22) x 21
    # + aux 30 x 9 + eval median(30, 50, 40, 40, 40) x 30 + expert once (200)
    total = 100 + 38 + 55 * 6 + 22 * 21 + 30 * 9 + 40 * 30 + 200
    assert f"Projected: {total} s" in md
    assert "left out: rule row sanity_stop, rule row sanity_cruise" in md


def test_wall_times_mark_reused_and_absent_stages_and_leave_them_out_of_the_sum():
    from drif.report import wall_times

    def run(w, reused=None, ev=None, ds=50.0):
        return {"metrics": {"DS": ds}, "provenance": {"wall_time_s": w, "reused_stages": reused,
                                                      "evaluation": ev or {}, "git_sha": "abcdef123"}}
    runs = {"drif": {0: run({"collect": 100, "label": 10, "stage1": 50, "stage2": 20, "eval": 30}, []),
                     1: run({"collect": 0.2, "label": 0.1, "stage1": 40, "stage2": 20, "eval": 30}, ["collect", "label"])},
            "old": {0: run({"collect": 0.3, "label": 7, "stage1": 1, "stage2": 5, "eval": 5})},   # no reused_stages: by time
            "expert": {0: run({"eval": 60}, None, {"reused": True}, 100.0)}}
    md = wall_times(runs, order=("expert", "drif"))
    rows = [line for line in md.splitlines() if line.startswith("| `")]
    assert rows[0] == "| `expert` | 0 | abcdef1 | -- | -- | -- | -- | reused | 0 | 100.00 |"
    assert rows[2] == "| `drif` | 1 | abcdef1 | reused | reused | 40 | 20 | 30 | 90 | 50.00 |"
    assert rows[3] == "| `old` | 0 | abcdef1 | reused | 7 | reused | 5 | 5 | 17 | 50.00 |"
    assert "4 runs, 0.09 h (5 min) in all." in md       # 210 + 90 + 17 s


def test_suite_check_names_runs_that_drove_other_routes():
    from drif.report import paired, suite_check

    def recs(ids):
        return [{"route_id": i, "scores": {"score_composed": 50.0}, "drif": {}} for i in ids]
    same = [f"r{k}" for k in range(10)]
    other = same[:8] + ["x8", "x9"]               # two routes built differently
    runs = {"a": {0: {"records": recs(same)}, 1: {"records": recs(same)}},
            "b": {0: {"records": recs(same)}, 1: {"records": recs(other)}}}
    text = suite_check(runs)
    assert "3 runs drove the most common suite (10 routes)" in text
    assert "- b s1: 8 of 10 route ids shared, 2 others" in text and "a s0" not in text.split("these did not")[1]
    assert paired(runs, "a", "b", "DS")[2] == 18            # the pairing keeps only the shared routes
    assert "All 2 runs drove the same routes." in suite_check({"a": runs["a"]})


def test_seeds_to_resolve_is_the_first_t_interval_narrower_than_the_gap():
    from drif.report import T975, seeds_to_resolve
    assert seeds_to_resolve(4.76, 3.13) == 12                    # 2.201 * 4.76 / sqrt(12) = 3.02 < 3.13 < 3.20 at 11
    assert T975[10] * 4.76 / 11 ** 0.5 > 3.13
    assert seeds_to_resolve(0.0, 1.0) == 2 and seeds_to_resolve(10.0, -30.0) == 3
    assert seeds_to_resolve(6.58, 1.48) is None                  # more than 20 seeds
    assert seeds_to_resolve(1.0, 0.0) is None                    # a gap of 0 is never resolved
    from drif.report import t975
    assert t975(20) == 2.086 and abs(t975(30) - 2.042) < 1e-3 and abs(t975(120) - 1.980) < 1e-3


def test_the_seed_route_split_tells_a_whole_model_shift_from_routes_that_vary_alone():
    from drif.report import seed_route_split
    rng = np.random.default_rng(0)
    route = rng.uniform(0, 100, 400)
    shift = np.array([-3.0, 0.0, 1.0, 2.0])                      # seeds that differ as wholes
    s = seed_route_split(route[None, :] + shift[:, None])
    assert abs(s["sd"] - np.std(shift, ddof=1)) < 1e-9 and abs(s["routes_share"] - 1 / 400) < 1e-9  # each route sees the shift
    assert abs(s["seed_sd"] - s["sd"]) < 1e-9 and s["F"] > 1e6
    noise = route[None, :] + rng.normal(0, 20, (12, 400))        # each route varies alone
    s = seed_route_split(noise)
    assert abs(s["routes_sd"] - 20 / 20) < 0.05                  # 20 / sqrt(400)
    assert 0.5 < s["routes_share"] < 2 and s["seed_sd"] < 0.6 and s["F"] < 3
    both = noise + 3 * rng.normal(size=(12, 1))
    s = seed_route_split(both)
    assert s["routes_share"] < 0.3 and s["F"] > 5                # the seed part: the variance adds up exactly
    assert abs(s["sd"] ** 2 - s["seed_sd"] ** 2 * (1 - 1 / 400) - s["routes_sd"] ** 2) < 1e-9
    with pytest.raises(ValueError, match="two seeds"):
        seed_route_split(np.ones((1, 5)))


def test_the_sweep_driver_stops_at_the_next_occurrence_of_its_time():
    """results/sweep_from_nothing/drive.py --stop-at HH:MM: a time already past today is
    tomorrow's (a sweep started at 23:46 with --stop-at 01:45 used to stop before its first run)."""
    import datetime as dt
    import importlib.util
    spec = importlib.util.spec_from_file_location("drive", os.path.join(ROOT, "results", "sweep_from_nothing", "drive.py"))
    drive = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(drive)
    now = dt.datetime(2026, 12, 21, 23, 46, 52, tzinfo=dt.timezone.utc)
    assert drive.deadline_at("01:45", now) == dt.datetime(2026, 12, 22, 1, 45, tzinfo=dt.timezone.utc)
    assert drive.deadline_at("23:50", now) == dt.datetime(2026, 12, 21, 23, 50, tzinfo=dt.timezone.utc)
    with pytest.raises(SystemExit, match="HH:MM"):
        drive.deadline_at("1745", now)
    assert drive.cpu_name()                                     # the model name, with family and model on x86


def test_write_blocks_writes_between_markers_and_names_a_missing_pair(tmp_path, capsys):
    """The compare scripts' README blocks: each written and printed in turn; a block without its
    markers, or no README, exits with a line naming them (two scripts used to skip it silently)."""
    readme = tmp_path / "README.md"
    readme.write_text("intro\n<!-- a:start -->\nold\n<!-- a:end -->\nend\n")
    with pytest.raises(SystemExit, match="<!-- b:start -->"):
        write_blocks(str(readme), (("a", "new"), ("b", "never")))
    assert readme.read_text() == "intro\n<!-- a:start -->\nnew\n<!-- a:end -->\nend\n"
    assert "new" in capsys.readouterr().out
    with pytest.raises(SystemExit, match="missing.md"):
        write_blocks(str(tmp_path / "missing.md"), (("a", "x"),))


def test_equal_records_and_routes_apart_ignore_wall_time_and_pair_by_route_id():
    """Two runs drove alike where their records differ only in wall time; the routes apart are
    named by suite index, in suite order, whatever the order of the lists; a route one run lacks
    is in neither count."""
    def rec(i, ds, wall):
        return {"index": i, "route_id": f"r{i}", "scores": {"score_composed": ds},
                "meta": {"duration_game": 10.0, "duration_system": wall}}
    a = [rec(0, 50.0, 1.0), rec(1, 60.0, 2.0), rec(2, 70.0, 3.0), rec(3, 80.0, 4.0)]
    b = [rec(3, 80.5, 9.0), rec(2, 70.0, 9.0), rec(0, 51.0, 9.0)]           # route 1 missing, 0 and 3 changed
    assert equal_records(a, b) == (1, 3)
    assert routes_apart(a, b) == routes_apart(b, a) == [0, 3]
    assert equal_records(a, a) == (4, 4) and routes_apart(a, a) == []
    b[1]["meta"]["duration_game"] = 11.0                                       # any other field counts
    assert routes_apart(a, b) == [0, 2, 3]


def test_diff_runs_names_settings_bytes_routes_and_paired_differences(tmp_path):
    """``python -m drif.report --diff A B``: the settings that differ (a head on in one run only
    shown as one line), the checkpoint bytes, the routes driven otherwise by suite index, A − B
    paired per route and per scenario type; a folder that is no finished run exits naming it."""
    import shutil
    from drif.report import diff_runs, main

    def folder(name, cfg_from, scores, sha):
        d = tmp_path / name
        d.mkdir()
        shutil.copyfile(os.path.join(ROOT, "results", "runs", cfg_from, "seed_0", "config.yaml"), d / "config.yaml")
        recs = [{"index": i, "route_id": f"r{i}", "scenario_name": ("CutIn", "HardBrake")[i % 2],
                 "scores": {"score_composed": float(s)}, "drif": {"success": s > 99, "n_collisions": int(s < 60)},
                 "meta": {"duration_system": float(i)}} for i, s in enumerate(scores)]
        (d / "route_records.json").write_text(json.dumps({"_checkpoint": {"records": recs}}))
        m = {"DS": float(np.mean(scores)), "SR": 100.0 * float(np.mean([s > 99 for s in scores])),
             "CRoute": 100.0 * float(np.mean([s < 60 for s in scores]))}
        (d / "run.json").write_text(json.dumps({"metrics": m, "provenance": {"checkpoint_sha256": {"stage2": sha}}}))
        return str(d)

    a = folder("a", "drif", [100, 50, 80, 90], "aa" * 32)
    b = folder("b", "tfpp", [100, 40, 80, 70], "bb" * 32)
    text = diff_runs(a, b)
    assert "- settings: 3 keys differ" in text
    assert "`model.heads.risk`: A on (supervision=relative, gamma=1.0, hidden=16), B off" in text
    assert "`train.stage2_aux`: A False, B True" in text
    assert f"stage 2 checkpoint: A {'aa' * 8}, B {'bb' * 8}" in text
    assert "2 of the 4 routes both drove are equal (less wall time); otherwise (suite index): 1, 3" in text
    assert "| DS | 80.00 | 72.50 | +7.50 ±" in text
    assert "| CutIn | 2 | 0 | +0.00 ± 0.00 |" in text and "| HardBrake | 2 | 2 | +15.00 ± 9.80 |" in text
    same = diff_runs(a, a)
    assert "- settings: 0 keys differ" in same and "the same bytes" in same and "4 of the 4 routes" in same
    with pytest.raises(SystemExit, match=r"nothing: no such folder"):
        main(["--diff", a, str(tmp_path / "nothing")])
    (tmp_path / "unfinished").mkdir()
    with pytest.raises(SystemExit, match=r"unfinished: no run.json, so not a finished run folder"):
        main(["--diff", str(tmp_path / "unfinished"), a])


def test_diff_runs_reads_the_committed_contacts_pair_as_results_contacts_does():
    """On committed runs: `drif` seed 0 under the shove rule against the same weights under
    overlap differs in the rule and the checkpoint it was given, drives 153 of 220 records alike
    and loses 1.22 ± 0.83 DS, as results/contacts/README.md reports."""
    from drif.report import diff_runs
    a, b = (os.path.join(ROOT, "results", *p, "runs", "drif", "seed_0") for p in (("contacts",), ("cpu_type", "epyc_f25m1")))
    if not (os.path.exists(os.path.join(a, "run.json")) and os.path.exists(os.path.join(b, "run.json"))):
        pytest.skip("no committed contacts runs in this checkout")
    text = diff_runs(a, b)
    assert "- settings: 2 keys differ" in text and "`bench.contacts`: A shove, B <absent: overlap>" in text
    assert "stage 2 checkpoint: the same bytes (b45099e8696cd1df)" in text
    assert "153 of the 220 routes both drove are equal" in text and "| DS | 66.59 | 67.81 | -1.22 ± 0.83 |" in text


def test_diff_runs_on_committed_pairs_and_bad_folders(tmp_path):
    """A rule-based agent against a learned one differs in the agent alone (the settings it never
    reads left out on both sides); a head one run has is shown with all its settings, old
    defaults too; an older run's bare digest is its stage-2 checkpoint; CPU kernels that differ are
    named; an unreadable run.json or route_records.json exits with a line naming the file."""
    import shutil
    from drif.report import diff_runs
    runs = os.path.join(ROOT, "results")

    def there(*p):
        d = os.path.join(runs, *p)
        if not os.path.exists(os.path.join(d, "run.json")):
            pytest.skip(f"no {d} in this checkout")
        return d
    text = diff_runs(there("runs", "expert", "seed_0"), there("runs", "drif", "seed_0"))
    assert "- settings: 1 key differs\n  - `agent.kind`: A expert, B drif\n  (a rule-based agent" in text
    wide = diff_runs(there("wide_heads_recipe", "runs", "tfpp", "seed_0"), there("wide_heads_recipe", "runs", "drif", "seed_0"))
    assert "`model.heads.static`: A off, B on (classes=5, hidden=32)" in wide
    older = diff_runs(there("paper_recipe", "runs", "tfpp", "seed_0"), there("paper_recipe", "runs", "drif", "seed_0"))
    assert "`model.heads.static`: A off, B on (classes=5, hidden=32)" in older     # a config from before `hidden`
    old = diff_runs(there("hit_vehicles", "runs", "drif_drive_on", "seed_0"), there("more_routes", "runs", "drif", "seed_0"))
    assert "stage 2 checkpoint: the same bytes (296df68ee406832e)" in old and "recorded `rule`: A drive_on" in old
    cpu = diff_runs(there("sweep_from_nothing", "runs", "drif", "seed_0"), there("runs", "drif", "seed_0"))
    assert "`torch_cpu` A AVX2, B AVX512" in cpu
    bad = tmp_path / "bad"
    shutil.copytree(there("runs", "drif", "seed_0"), bad, ignore=shutil.ignore_patterns("checkpoints"))
    (bad / "route_records.json").write_text('{"x": 1}')
    with pytest.raises(SystemExit, match=r"route_records.json: unreadable \(KeyError"):
        diff_runs(str(bad), there("runs", "drif", "seed_0"))
    (bad / "route_records.json").write_text('{"_checkpoint": {"records": [{"scores": {}}]}}')    # no route_id
    with pytest.raises(SystemExit, match=r"route_records.json: unreadable \(TypeError: records must be"):
        diff_runs(str(bad), there("runs", "drif", "seed_0"))
    (bad / "run.json").write_text('{"metrics": null}')
    with pytest.raises(SystemExit, match=r"run.json: unreadable \(TypeError: metrics and provenance must be objects"):
        diff_runs(str(bad), there("runs", "drif", "seed_0"))
    (bad / "run.json").write_text("{")
    with pytest.raises(SystemExit, match=r"bad/run.json: unreadable \(JSONDecodeError"):
        diff_runs(str(bad), there("runs", "drif", "seed_0"))


def test_saved_diff_leaves_the_configs_it_reads_as_they_were():
    import copy
    from drif.run import saved_diff
    from omegaconf import OmegaConf
    p = os.path.join(ROOT, "results", "wide_heads_recipe", "runs", "drif", "seed_0", "config.yaml")
    if not os.path.exists(p):
        pytest.skip("no wide_heads_recipe run in this checkout")
    a = OmegaConf.to_container(OmegaConf.load(p), resolve=True)
    b = copy.deepcopy(a)
    b["seed"] = 7
    before = copy.deepcopy((a, b))
    assert saved_diff(a, b) == {"seed": (0, 7)} and (a, b) == before
