"""Every config composes against the schema; typos fail at compose time; the CLI runs and resumes."""
import glob
import json
import os
import subprocess
import sys

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf.errors import ConfigKeyError, ValidationError

from drif.report import stage2_digest
from drif.run import CONF_DIR, ConfigError, agent_factory, validate

ABLATIONS = sorted(os.path.basename(p)[:-5] for p in glob.glob(os.path.join(CONF_DIR, "ablation", "*.yaml")))


#: The recipe of every run in results/blind_recipe/ (the default before the path checkpoints):
#: steering along the waypoints, whose training spacing was declared 0.5 s (README, Status), and
#: the 32-channel static and risk heads of every run made before 2026-12-19
BEFORE_PATH = ("path=none", "data.waypoint_dt=0.5", "dense_heads=wide")
#: The recipe of results/wide_heads_recipe/runs/ (made as results/path_recipe/README.md says; the
#: default's tables until 2026-12-20): path checkpoints, waypoints 0.4 s apart as declared,
#: 32-channel static and risk heads
PATH_RECIPE = ("path=tfpp", "data.waypoint_dt=0.4", "dense_heads=wide")
#: The default recipe: that one with 16-channel static and risk heads (results/runs/, made by the
#: pinned remake of results/sweep_pinned/, and results/sweep_narrow_heads/runs/, the sweep it replaced).
#: Spelled out, it composes what the default composes.
DEFAULT_RECIPE = ("path=tfpp", "data.waypoint_dt=0.4", "dense_heads=narrow")
ROOT = os.path.dirname(CONF_DIR)


def _compose(*overrides):
    with initialize_config_dir(config_dir=os.path.abspath(CONF_DIR), version_base="1.3"):
        return compose(config_name="config", overrides=list(overrides))


@pytest.mark.parametrize("name", ABLATIONS)
def test_every_ablation_composes(name):
    cfg = _compose(f"+ablation={name}", "scale=smoke")
    assert cfg.name == name
    assert cfg.bench.n_routes == 14


def test_default_is_drif_at_default_scale():
    cfg = _compose()
    assert cfg.name == "drif" and cfg.scale.name == "default" and cfg.bench.n_routes == 220
    assert _compose() == _compose(*DEFAULT_RECIPE)              # spelled out, the same config
    assert cfg.model.heads.static.hidden == cfg.model.heads.risk.hidden == 16 and cfg.model.heads.aux.hidden == 32


def _saved_configs(folder):
    return sorted(glob.glob(os.path.join(ROOT, "results", folder, "*", "seed_*", "config.yaml")))


#: the default sweep before the OpenBLAS pin (in results/runs/ until 2026-12-25): the seeds 0-2
#: the experiment folders' runs were made beside and are paired with
ARCHIVED_SWEEP = "results/sweep_narrow_heads"


def _default_run(name, seed, sweep="results"):
    """The default's committed run of a row and seed, relative to the root: ``sweep``'s runs/
    (results/runs/ unless another sweep is named) holds seeds 0-2, results/more_seeds/runs/ 3 and up."""
    return f"{sweep if int(seed) <= 2 else 'results/more_seeds'}/runs/{name}/seed_{seed}"


def _made(saved):
    """A saved run config's variant, seed and settings."""
    from omegaconf import OmegaConf
    name, seed = saved.split(os.sep)[-3], saved.split(os.sep)[-2][len("seed_"):]
    return name, seed, OmegaConf.to_container(OmegaConf.load(saved), resolve=True)


WIDE = _saved_configs(os.path.join("wide_heads_recipe", "runs"))


@pytest.mark.skipif(not WIDE, reason="no archived wide-heads runs in this checkout")
def test_the_wide_heads_commands_find_every_archived_run():
    """``python -m drif.run +ablation=<name> seed=<s> dense_heads=wide`` composes the settings each
    run in results/wide_heads_recipe/runs/ was made with, so with that folder as ``paths.results``
    it finds the run and skips instead of remaking it; the default command composes them too where
    the variant has neither a static nor a risk head."""
    from drif.run import config_diff
    assert len(WIDE) == 39                                     # 10 learned variants and 3 rule rows, seeds 0-2
    for saved in WIDE:
        name, seed, made = _made(saved)
        assert config_diff(made, _compose(f"+ablation={name}", f"seed={seed}", "dense_heads=wide")) == {}, saved
        diff = config_diff(made, _compose(f"+ablation={name}", f"seed={seed}"))
        if made["agent"]["kind"] != "drif":
            assert diff == {}, saved                           # the rule rows build no model
            continue
        narrowed = [f"model.heads.{h}.hidden" for h in ("static", "risk") if made["model"]["heads"][h] is not None]
        assert sorted(diff) == sorted(narrowed), (saved, diff)


COMMITTED = _saved_configs("runs")


@pytest.mark.skipif(not COMMITTED, reason="no committed runs in this checkout")
def test_the_default_commands_find_every_committed_run():
    """Each run in results/runs/ (the pinned remake of results/sweep_pinned/) is what
    ``python -m drif.run +ablation=<name> seed=<s>`` composes today, paths aside, so the sweep
    command finds all 39 and skips them."""
    from drif.run import config_diff
    assert len(COMMITTED) == 39
    for saved in COMMITTED:
        name, seed, made = _made(saved)
        assert config_diff(made, _compose(f"+ablation={name}", f"seed={seed}")) == {}, saved


MORE_SEEDS = _saved_configs(os.path.join("more_seeds", "runs"))


@pytest.mark.skipif(not MORE_SEEDS, reason="no more_seeds runs in this checkout")
def test_the_more_seeds_runs_are_what_the_default_commands_compose():
    """Each run in results/more_seeds/runs/ (seeds 3 and up beside the default's 0-2) is what
    ``python -m drif.run +ablation=<name> seed=<s>`` composes today, paths aside: the same recipe
    as results/runs/, another seed."""
    from drif.run import config_diff
    assert len(MORE_SEEDS) == 30                               # drif, drif_single, tfpp, tfpp_single: seeds 3-5 and 9-11; drif, tfpp: 6-8
    for saved in MORE_SEEDS:
        name, seed, made = _made(saved)
        assert int(seed) >= 3 and config_diff(made, _compose(f"+ablation={name}", f"seed={seed}")) == {}, saved


#: folder of results/cpu_type/ -> the folder of results/ whose runs it remakes on another CPU type
REMAKES = {"narrow_heads": "more_seeds", "zen5": "more_seeds", "epyc_f25m1": "sweep_narrow_heads"}
REMADE = [(saved, made) for folder, made in REMAKES.items() for saved in _saved_configs(os.path.join("cpu_type", folder, "runs"))]


@pytest.mark.skipif(not REMADE, reason="no remade cpu_type runs in this checkout")
def test_the_remade_cpu_type_runs_are_the_committed_command():
    """results/cpu_type/{narrow_heads,zen5}/ hold runs of results/more_seeds/ remade on other CPU
    types, results/cpu_type/epyc_f25m1/ runs of results/sweep_narrow_heads/runs/: the same command, so the same
    config, paths aside."""
    from drif.run import config_diff
    assert len(REMADE) == 24       # tfpp_single seed 3 on a Xeon; seeds 3-5 on an EPYC of family 26; on one of family 25, model 1: all ten learned rows, sanity_cruise, expert seed 0, Table I's four learned rows seeds 1 and 2
    for saved, folder in REMADE:
        name, seed, made = _made(saved)
        assert os.path.exists(os.path.join(ROOT, "results", folder, "runs", name, f"seed_{seed}", "config.yaml")), saved
        assert config_diff(made, _compose(f"+ablation={name}", f"seed={seed}")) == {}, saved


def _run(folder: str) -> tuple:
    """A run folder (``drif.report.load_run``) and its route records less their wall time (``drif.report.driven``)."""
    from drif.report import driven, load_run
    run = load_run(folder)
    return run, [driven(r) for r in run["records"]]


CONTACT_RUNS = _saved_configs(os.path.join("contacts", "runs"))


@pytest.mark.skipif(not CONTACT_RUNS, reason="no contacts runs in this checkout")
def test_the_contacts_runs_are_the_f25m1_agents_with_shoves_counted():
    """results/contacts/ re-evaluates results/cpu_type/epyc_f25m1/'s agents (the ablation rows at
    seeds 1 and 2: results/contacts/overlap/'s), the same weights (by sha256: drif seed 0, the seed-1 and
    seed-2 runs and the ablation rows through that run's checkpoint, Table I's other seed-0
    learned rows retrained to its bytes), with ``bench.contacts=shove`` and nothing else changed."""
    from drif.run import config_diff
    ablations = [(n, s) for n in ("absolute", "r1_r2", "r3", "stage2_aux", "wo_risk", "wo_static") for s in ("0", "1", "2")]
    later_seeds = [(n, s) for n in ("drif", "drif_single", "tfpp", "tfpp_single") for s in ("1", "2")]
    assert sorted(_made(s)[:2] for s in CONTACT_RUNS) == sorted([("drif", "0"), ("drif_single", "0"), ("expert", "0"),
                                                               ("sanity_cruise", "0"), ("tfpp", "0"), ("tfpp_single", "0")]
                                                              + ablations + later_seeds)
    through_checkpoint = {("drif", "0"), *later_seeds, *ablations}
    later_names = {n for n, _ in later_seeds}          # their seed-1 overlap runs are epyc_f25m1's; the ablation rows' are overlap/'s
    for saved in CONTACT_RUNS:
        name, seed, made = _made(saved)
        diff = config_diff(made, _compose(f"+ablation={name}", f"seed={seed}"))
        assert diff.pop("bench.contacts") == ("shove", "<absent: overlap>"), saved
        if (name, seed) in through_checkpoint:                  # evaluated through the overlap run's saved checkpoint
            assert list(diff) == ["agent.checkpoint"], saved
        else:                                                   # rule rows, or stage 2 retrained
            assert diff == {}, saved
        overlap = ("contacts", "overlap") if seed != "0" and name not in later_names else ("cpu_type", "epyc_f25m1")
        with open(os.path.join(os.path.dirname(saved), "run.json")) as f, \
                open(os.path.join(ROOT, "results", *overlap, "runs", name, f"seed_{seed}", "run.json")) as g:
            sha = [stage2_digest(json.load(h)) for h in (f, g)]
        assert sha[0] == sha[1] and (sha[0] is None) == name.startswith(("expert", "sanity")), saved


CONTACT_OVERLAP_RUNS = _saved_configs(os.path.join("contacts", "overlap", "runs"))


@pytest.mark.skipif(not CONTACT_OVERLAP_RUNS, reason="no contacts/overlap runs in this checkout")
def test_the_contacts_overlap_runs_are_the_sweeps_rows_remade_under_the_pin():
    """results/contacts/overlap/: `drif` and the six ablation rows at seeds 1 and 2, remade on another
    machine type under drif's OpenBLAS pin with the default command (paths aside). Each ran
    Haswell's kernels and trained the sweep's stage-2 bytes (the archived sweep's, which compare.py pairs them with), and `drif`, the
    control, drove all 220 of results/cpu_type/epyc_f25m1/'s records at each seed, which is what
    lets results/contacts/compare.py pair these rows with that folder's `drif`."""
    from drif.run import config_diff
    assert sorted(_made(s)[:2] for s in CONTACT_OVERLAP_RUNS) == sorted(
        (n, s) for n in ("drif", "absolute", "r1_r2", "r3", "stage2_aux", "wo_risk", "wo_static") for s in ("1", "2"))
    for saved in CONTACT_OVERLAP_RUNS:
        name, seed, made = _made(saved)
        assert config_diff(made, _compose(f"+ablation={name}", f"seed={seed}")) == {}, saved
        summary, records = _run(os.path.dirname(saved))
        sweep, _ = _run(os.path.join(ROOT, _default_run(name, seed, ARCHIVED_SWEEP)))
        assert summary["provenance"]["cpu"]["openblas"] == "Haswell", saved
        assert summary["provenance"]["checkpoint_sha256"] == sweep["provenance"]["checkpoint_sha256"], saved
        if name == "drif":
            twin, twin_records = _run(os.path.join(ROOT, "results", "cpu_type", "epyc_f25m1", "runs", name, f"seed_{seed}"))
            assert twin["provenance"]["cpu"]["cpuid"] != summary["provenance"]["cpu"]["cpuid"], saved   # another machine type
            assert records == twin_records, saved


OPENBLAS_RUNS = _saved_configs(os.path.join("openblas", "*", "runs"))


@pytest.mark.skipif(not OPENBLAS_RUNS, reason="no openblas runs in this checkout")
def test_the_openblas_runs_are_the_default_commands_and_drove_the_records_their_kernels_predict():
    """results/openblas/: seed 0 of drif, tfpp and sanity_cruise and seeds 3-5 of tfpp_single with the
    default commands (the second of each pair through the first's checkpoint), under Haswell's or
    SkylakeX's OpenBLAS kernels; with the same weights, Haswell's drove an AVX2 EPYC's records (for
    seeds 3-5, the family-26 EPYC's of 2026-12-21) and SkylakeX's the family-25 AVX-512 EPYC's
    (results/sweep_narrow_heads/runs/, results/more_seeds/), route for route."""
    from drif.run import config_diff
    made = sorted((saved.split(os.sep)[-5], *_made(saved)[:2]) for saved in OPENBLAS_RUNS)
    assert made == sorted([("haswell", "drif", "0"), ("haswell", "sanity_cruise", "0"), ("skylakex", "drif", "0"),
                           ("skylakex", "sanity_cruise", "0"), ("pinned", "drif", "0"), ("pinned", "sanity_cruise", "0"),
                           ("pinned", "tfpp", "0"), ("pinned_skylakex", "sanity_cruise", "0"),
                           ("pinned_skylakex", "tfpp", "0")]
                          + [(setting, "tfpp_single", seed) for setting in ("pinned", "pinned_skylakex") for seed in "345"])
    haswell = {"drif": "cpu_type/epyc_f25m1/runs", "tfpp": "sweep_from_nothing/runs", "sanity_cruise": "sweep_from_nothing/runs",
               "tfpp_single": "cpu_type/zen5/runs"}
    for saved in OPENBLAS_RUNS:
        setting, (name, seed, cfg) = saved.split(os.sep)[-5], _made(saved)
        diff = config_diff(cfg, _compose(f"+ablation={name}", f"seed={seed}"))
        assert list(diff) == (["agent.checkpoint"] if (setting, name) in {("skylakex", "drif"), ("pinned", "drif"),
                                                                          ("pinned_skylakex", "tfpp"),
                                                                          ("pinned_skylakex", "tfpp_single")} else []), saved
        summary, records = _run(os.path.dirname(saved))
        against = (("more_seeds/runs" if int(seed) >= 3 else "sweep_narrow_heads/runs") if "skylakex" in setting else haswell[name])
        other, other_records = _run(os.path.join(ROOT, "results", against, name, f"seed_{seed}"))
        assert stage2_digest(summary) == stage2_digest(other) and records == other_records, (saved, against)


#: results/<folder>/ -> the override its README's commands add to a row and the seeds they made
#: of each row, each paired with the narrow-head 2-epoch run of the same row and seed
#: (the archived sweep's runs for seeds 0-2, as the folders' compare scripts pair them, results/more_seeds/ for 3 and up)
CONTROLS = {"onramp_lead": ("dense_heads=wide", {"drif": (9, 10, 11)}),
            "stage2_epochs": ("scale.stage2_epochs=4", {"drif": (0, 1, 2, 3, 4, 5, 9, 10, 11), "tfpp": (0, 1, 2, 9, 10, 11)}),
            "lr_schedule": ("train.stage2.schedule=step", {"drif": (0, 1, 2, 3, 4, 5, 9, 10, 11)}),
            "ema": ("train.stage2.ema=0.998", {"drif": (0, 1, 2, 3, 4, 5, 9, 10, 11)}),
            "ema_rows": ("train.stage2.ema=0.998", {"tfpp": (0, 1, 2, 9, 10, 11)})}


@pytest.mark.parametrize("folder", sorted(CONTROLS))
def test_the_control_runs_are_default_rows_with_one_override(folder):
    """results/onramp_lead/, stage2_epochs/, lr_schedule/, ema/ and ema_rows/ hold rows with one override at seeds
    whose default run is committed: what their README's command composes, paths aside, and
    started from the same stage-1 bytes as that run (the digest in run.json), so each seed pairs."""
    from drif.run import config_diff
    saved_all = _saved_configs(os.path.join(folder, "runs"))
    if not saved_all:
        pytest.skip(f"no {folder} runs in this checkout")
    override, seeds = CONTROLS[folder]
    made_all = [_made(p) for p in saved_all]
    made_seeds: dict = {}
    for name, seed, _ in made_all:
        made_seeds.setdefault(name, []).append(int(seed))
    assert {row: tuple(sorted(s)) for row, s in made_seeds.items()} == seeds
    for saved, (name, seed, made) in zip(saved_all, made_all):
        partner = os.path.join(ROOT, _default_run(name, seed, ARCHIVED_SWEEP))
        assert os.path.exists(os.path.join(partner, "config.yaml")), saved
        assert config_diff(made, _compose(f"+ablation={name}", f"seed={seed}", override)) == {}, saved
        digests = [json.load(open(os.path.join(d, "run.json")))["provenance"]["checkpoint_sha256"]["stage1"]
                   for d in (os.path.dirname(saved), partner)]
        assert digests[0] == digests[1], f"{saved}: stage 2 did not start from its partner's stage 1"


MORE_ROUTES = _saved_configs(os.path.join("more_routes", "runs"))


@pytest.mark.skipif(not MORE_ROUTES, reason="no more_routes runs in this checkout")
def test_the_more_routes_runs_are_drif_with_twice_the_training_routes():
    """results/more_routes/ holds `drif` trained on 440 routes instead of 220: what
    ``python -m drif.run +ablation=drif seed=<s> scale.train_routes=440`` composes, paths aside,
    at seeds 0-3, the four the rule names; a dataset of its own, so unlike the controls no seed
    shares the default's stage 1."""
    from drif.run import config_diff
    made_all = [_made(p) for p in MORE_ROUTES]
    assert sorted((name, int(seed)) for name, seed, _ in made_all) == [("drif", s) for s in range(4)]
    for saved, (name, seed, made) in zip(MORE_ROUTES, made_all):
        assert made["scale"]["train_routes"] == 440, saved
        assert config_diff(made, _compose(f"+ablation={name}", f"seed={seed}", "scale.train_routes=440")) == {}, saved
        assert config_diff(made, _compose(f"+ablation={name}", f"seed={seed}")) != {}, saved


HIT_VEHICLES = sorted(glob.glob(os.path.join(ROOT, "results", "hit_vehicles", "runs", "*", "seed_*", "run.json")))


@pytest.mark.skipif(not HIT_VEHICLES, reason="no hit_vehicles runs in this checkout")
def test_the_hit_vehicles_runs_re_evaluate_the_committed_agents():
    """results/hit_vehicles/ re-evaluates, with hit vehicles driving on, the four more_routes
    checkpoints its run.json files name (by the digest each more_routes run evaluated) on the
    same suite, and the expert: every route of the suite, each run made by drive.py's rule."""
    made = {}
    for path in HIT_VEHICLES:
        with open(path) as f:
            run = json.load(f)
        folder = os.path.dirname(path)
        made[(os.path.basename(os.path.dirname(folder)), int(folder.rsplit("_", 1)[1]))] = run
        p = run["provenance"]
        assert p["rule"] == "drive_on" and "--rule drive_on" in p["command"], path
        base = (os.path.join(ROOT, "results", "more_routes", "runs", "drif", f"seed_{run['seed']}") if run["name"] == "drif_drive_on"
                else os.path.join(ROOT, "results", "runs", "expert", "seed_0"))
        with open(os.path.join(base, "run.json")) as f:
            committed = json.load(f)
        if run["name"] == "drif_drive_on":
            assert p["checkpoint_sha256"] == committed["provenance"]["checkpoint_sha256"]["stage2"], path
        with open(os.path.join(folder, "route_records.json")) as f, open(os.path.join(base, "route_records.json")) as g:
            ids = [r["route_id"] for r in json.load(f)["_checkpoint"]["records"]]
            assert ids == [r["route_id"] for r in json.load(g)["_checkpoint"]["records"]] and len(ids) == 220, path
    assert sorted(made) == [("drif_drive_on", s) for s in range(4)] + [("expert_drive_on", 0)]


COMFORT = _saved_configs(os.path.join("comfort", "runs")) + _saved_configs(os.path.join("comfort", "validation", "runs"))
COMFORT_COMMANDS = {"smooth": ("+smooth=bounds",), "comfort": ("+smooth=comfort",), "val_off": (),
                    "val_bounds": ("+smooth=bounds",),
                    "val_margin": ("+smooth=bounds", "agent.smooth.jerk_max=3.0", "agent.smooth.accel_max=2.0"),
                    "val_margin_rise": ("+smooth=bounds", "agent.smooth.jerk_max=3.0", "agent.smooth.accel_max=2.0",
                                        "agent.smooth.rise_tau=0.5"),
                    "val_margin_rise_steer": ("+smooth=comfort",)}


@pytest.mark.skipif(not COMFORT, reason="no comfort runs in this checkout")
def test_the_comfort_commands_find_every_committed_comfort_run():
    """Each run of results/comfort/ is what its README's command composes today (the validation's
    last candidate is the comfort preset), so the commands find them and skip."""
    from drif.run import config_diff
    # bounds: drif 0-2; comfort: the four learned rows of Table I 0-2, all four 3-5, drif, tfpp 6-11,
    # drif_single, tfpp_single 9-11; 5 candidates x 2
    assert len(COMFORT) == 3 + 12 + 12 + 12 + 6 + 10
    for saved in COMFORT:
        name, seed, made = _made(saved)
        row, preset = name.rsplit("_", 1) if not name.startswith("val_") else ("drif", name)
        ck = f"{_default_run(row, seed)}/checkpoints/final.pt"
        suite = ("bench.seed=7", "bench.n_routes=44") if name.startswith("val_") else ()
        composed = _compose(f"+ablation={row}", f"seed={seed}", f"agent.checkpoint={ck}", f"name={name}",
                            *COMFORT_COMMANDS[preset], *suite)
        assert config_diff(made, composed) == {}, saved


def test_the_comfort_limits_compose_typed_and_key_the_run_only_when_set():
    from drif.run import config_hash
    on, off = _compose("+ablation=drif", "+smooth=bounds"), _compose("+ablation=drif")
    assert off.agent.smooth is None and on.agent.smooth.jerk_max == 4.0 and on.agent.smooth.brake_bypass == -4.0
    assert config_hash(on) != config_hash(off) == config_hash(_compose("+ablation=drif", "agent.smooth=null"))
    # the low-passes came after the first runs with the limits: at 0 (off) they key nothing, as before
    assert config_hash(_compose("+ablation=drif", "+smooth=bounds", "agent.smooth.rise_tau=0.0")) == config_hash(on)
    assert config_hash(_compose("+ablation=drif", "+smooth=bounds", "agent.smooth.rise_tau=0.5")) != config_hash(on)
    with pytest.raises((ConfigCompositionException, ConfigKeyError, ValidationError)):
        _compose("+ablation=drif", "+smooth=bounds", "agent.smooth.jerk=1")


@pytest.mark.parametrize("bad", ["bench.sed=3", "foo=1", "seed=abc", "scale=huge", "bench.workers=many"])
def test_typos_fail_when_composed(bad):
    with pytest.raises((ConfigCompositionException, ConfigKeyError, ValidationError)):
        _compose(bad)


def test_appended_unknown_keys_are_refused_before_running():
    cfg = _compose("+foo=1")                   # '+' appends past the schema ...
    with pytest.raises(ConfigError, match="foo"):
        validate(cfg)                          # ... so run() checks again


def test_unknown_agent_names_the_choices():
    with pytest.raises(ConfigError, match="sanity_cruise"):
        agent_factory("expertt")


def test_cli_runs_writes_outputs_and_skips_a_finished_run(tmp_path):
    cmd = [sys.executable, "-m", "drif.run", "+ablation=sanity_stop", "scale=smoke", "bench.n_routes=1",
           "bench.scenarios=[HardBrake]", f"paths.results={tmp_path}", "bench.workers=1", "progress=false"]
    env = dict(os.environ, PYTHONPATH=os.path.join(os.path.dirname(CONF_DIR), "src"))
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr
    run_dir = tmp_path / "runs" / "sanity_stop" / "seed_0"
    for f in ("route_records.json", "metrics.json", "routes.csv", "suite.json", "config.yaml", "run.json"):
        assert (run_dir / f).exists(), f
    records = json.loads((run_dir / "route_records.json").read_text())["_checkpoint"]["records"]
    assert records[0]["route_id"].startswith("RouteScenario_") and records[0]["status"].startswith("Failed")
    again = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert "skipping" in again.stdout


def test_where_results_and_caches_live_is_not_part_of_a_run(tmp_path, capsys):
    from drif.run import RUN_CONTROL, config_hash, run
    base = _compose("+ablation=drif", "scale=smoke")
    moved = _compose("+ablation=drif", "scale=smoke", f"paths.results={tmp_path}", "paths.cache=/elsewhere")
    assert config_hash(moved) == config_hash(base)
    assert config_hash(moved, drop=RUN_CONTROL[:-1]) != config_hash(base, drop=RUN_CONTROL[:-1])
    # a finished run hashed the old way (paths included) is still recognised, and skipped
    run_dir = tmp_path / "runs" / "drif" / "seed_0"
    run_dir.mkdir(parents=True)
    old = config_hash(moved, drop=RUN_CONTROL[:-1])
    (run_dir / "run.json").write_text(json.dumps({"metrics": {"DS": 1.0}, "provenance": {"config_hash": old}}))
    assert run(moved) == {"DS": 1.0} and "skipping" in capsys.readouterr().out
    (run_dir / "run.json").write_text(json.dumps({"metrics": {}, "provenance": {"config_hash": "0" * 12}}))
    with pytest.raises(ConfigError, match="another config"):
        run(moved)


def test_a_finished_run_is_matched_on_its_settings_and_a_changed_one_is_named(tmp_path, capsys):
    from omegaconf import OmegaConf
    from drif.run import run
    res = f"paths.results={tmp_path}"
    run_dir = tmp_path / "runs" / "drif" / "seed_0"
    run_dir.mkdir(parents=True)
    made = _compose("scale=smoke", "name=drif_blind", res, "paths.cache=/elsewhere")  # made under another name
    (run_dir / "config.yaml").write_text(OmegaConf.to_yaml(made, resolve=True))
    (run_dir / "run.json").write_text(json.dumps({"metrics": {"DS": 2.0}, "provenance": {"config_hash": "x"}}))
    assert run(_compose("scale=smoke", res)) == {"DS": 2.0} and "skipping" in capsys.readouterr().out
    with pytest.raises(ConfigError, match=r"model.blind: run \['speed', 'accel', 'yaw_rate'\], composed <absent>"):
        run(_compose("scale=smoke", "blind=none", res))
    with pytest.raises(ConfigError, match=r"model.heads.risk.gamma: run 1.0, composed <absent>"):
        run(_compose("+ablation=wo_risk", "scale=smoke", "name=drif", res))
    # a run with the heads of before 2026-12-19, found by today's default: the widths and the fix named
    made = _compose("scale=smoke", "dense_heads=wide", res)
    (run_dir / "config.yaml").write_text(OmegaConf.to_yaml(made, resolve=True))
    with pytest.raises(ConfigError, match=r"model.heads.risk.hidden: run <absent: 32>, composed 16; "
                                          r"model.heads.static.hidden: run <absent: 32>, composed 16\); "
                                          r"dense_heads=wide finds it, force=true"):
        run(_compose("scale=smoke", res))
    assert run(_compose("scale=smoke", "dense_heads=wide", res)) == {"DS": 2.0}
    # and the other way round: a run of today's default, found with dense_heads=wide
    (run_dir / "config.yaml").write_text(OmegaConf.to_yaml(_compose("scale=smoke", res), resolve=True))
    with pytest.raises(ConfigError, match=r"run 16, composed <absent: 32>\); dense_heads=narrow finds it"):
        run(_compose("scale=smoke", "dense_heads=wide", res))
    with pytest.raises(ConfigError, match=r"another config \(model.blind: [^)]*\); force=true"):   # no hint: not widths alone
        run(_compose("scale=smoke", "dense_heads=wide", "blind=none", res))


def test_provenance_names_the_commit_a_run_started_at(tmp_path, monkeypatch):
    import drif.run as R
    shas = iter(["start", "end"])
    monkeypatch.setattr(R, "git_sha", lambda: next(shas))
    cfg = _compose("+ablation=sanity_stop", "scale=smoke", "bench.n_routes=1", "bench.scenarios=[HardBrake]",
                   f"paths.results={tmp_path}", f"paths.cache={tmp_path}/cache", "bench.workers=1", "progress=false")
    R.run(cfg)
    summary = json.loads((tmp_path / "runs" / "sanity_stop" / "seed_0" / "run.json").read_text())
    assert summary["provenance"]["git_sha"] == "start"
    cpu = summary["provenance"]["cpu"]                       # which numpy kernels made these numbers
    assert cpu["machine"] and cpu["numpy_simd"] and all(isinstance(f, str) for f in cpu["numpy_simd"])
    if os.path.exists("/proc/cpuinfo") and "cpu family" in open("/proc/cpuinfo").read():   # x86; "AMD EPYC" names two types
        assert cpu["cpuid"]["cpu family"].isdigit() and cpu["cpuid"]["model"].isdigit(), cpu["cpuid"]


@pytest.mark.parametrize("launcher", ["local", "slurm", "slurm_local"])
def test_launcher_configs_compose(launcher):
    from hydra import compose, initialize_config_dir
    with initialize_config_dir(config_dir=os.path.abspath(CONF_DIR), version_base="1.3"):
        cfg = compose(config_name="config", overrides=[f"hydra/launcher={launcher}", "+ablation=expert"],
                      return_hydra_config=True)
    assert "launcher" in cfg.hydra and cfg.hydra.launcher._target_


def test_sweep_through_submitit_local_executor(tmp_path):
    cmd = [sys.executable, "-m", "drif.run", "-m", "hydra/launcher=slurm_local", "+ablation=sanity_stop,sanity_cruise",
           "scale=smoke", "bench.n_routes=1", "bench.scenarios=[HardBrake]", f"paths.results={tmp_path}",
           "bench.workers=1", "progress=false"]
    env = dict(os.environ, PYTHONPATH=os.path.join(os.path.dirname(CONF_DIR), "src"))
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    for name in ("sanity_stop", "sanity_cruise"):
        assert (tmp_path / "runs" / name / "seed_0" / "run.json").exists(), name


def test_a_parallel_joblib_sweep_gives_the_sequential_sweeps_metrics(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.path.join(os.path.dirname(CONF_DIR), "src"))
    metrics = {}
    for launcher in ("local", "basic"):                 # hydra/launcher=local: joblib, two jobs at once
        res = tmp_path / launcher
        cmd = [sys.executable, "-m", "drif.run", "-m", f"hydra/launcher={launcher}", "+ablation=sanity_stop,sanity_cruise",
               "scale=smoke", "bench.n_routes=1", "bench.scenarios=[HardBrake]", f"paths.results={res}",
               f"paths.cache={res}/cache", "bench.workers=1", "progress=false"]
        out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path)
        assert out.returncode == 0, out.stderr[-3000:]
        metrics[launcher] = {n: json.loads((res / "runs" / n / "seed_0" / "metrics.json").read_text())
                             for n in ("sanity_stop", "sanity_cruise")}
    assert metrics["local"] == metrics["basic"]


def test_one_failing_variant_does_not_stop_the_others_and_the_report_marks_it_missing(tmp_path):
    from drif.report import report
    cmd = [sys.executable, "-m", "drif.run", "-m", "+ablation=drif,sanity_stop", "scale=smoke", "bench.n_routes=1",
           "bench.scenarios=[HardBrake]", f"agent.checkpoint={tmp_path}/none.pt", f"paths.results={tmp_path}/results",
           f"paths.cache={tmp_path}/cache", "bench.workers=1", "progress=false"]
    env = dict(os.environ, PYTHONPATH=os.path.join(os.path.dirname(CONF_DIR), "src"))
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "agent.checkpoint" in out.stderr                          # drif's refusal, one line
    assert not (tmp_path / "results/runs/drif/seed_0/run.json").exists()
    assert (tmp_path / "results/runs/sanity_stop/seed_0/run.json").exists()   # the sweep went on
    report(str(tmp_path / "results"), os.path.join(os.path.dirname(CONF_DIR), "ablations"), None)
    t1 = (tmp_path / "results/tables/table1.md").read_text()
    assert "| DRiF multi-frame | 0 | -- (88.78)" in t1 and "| sanity: never moves | 1 | " in t1


def test_a_crash_in_a_sweep_is_kept_in_error_txt_and_cleared_when_the_run_succeeds(tmp_path, monkeypatch):
    import drif.run as R
    cfg = _compose("+ablation=sanity_stop", "scale=smoke", "bench.n_routes=1", "bench.scenarios=[HardBrake]",
                   f"paths.results={tmp_path}", f"paths.cache={tmp_path}/cache", "bench.workers=1", "progress=false")
    real = R.run

    def crash(c):
        raise RuntimeError("simulated crash")
    monkeypatch.setattr(R, "run", crash)
    with pytest.raises(RuntimeError):
        R.guarded(cfg, sweep=False)                                  # alone, a crash is a crash
    assert R.guarded(cfg, sweep=True) is None                        # in a sweep it is recorded
    err = tmp_path / "runs" / "sanity_stop" / "seed_0" / "error.txt"
    assert "simulated crash" in err.read_text()
    monkeypatch.setattr(R, "run", real)
    assert R.guarded(cfg, sweep=True)["n_routes"] == 1               # re-issued: it runs, and resumes clean
    assert not err.exists() and (err.parent / "run.json").exists()


def test_unknown_scenario_types_fail_before_anything_runs():
    with pytest.raises(ConfigError, match=r"bench.scenarios: unknown scenario types \['Nope'\]; use some of .*HardBrake"):
        validate(_compose("scale=smoke", "bench.scenarios=[HardBrake,Nope]"))


def test_the_contact_rule_is_checked_and_keys_the_evaluation_only_when_it_counts_shoves():
    from drif.run import config_hash, eval_key
    with pytest.raises(ConfigError, match=r"bench.contacts='touch': use one of overlap, shove"):
        validate(_compose("scale=smoke", "bench.contacts=touch"))
    validate(_compose("scale=smoke", "bench.contacts=shove"))
    assert config_hash(_compose("seed=3")) == config_hash(_compose("seed=3", "bench.contacts=overlap"))  # as before
    assert config_hash(_compose("seed=3")) != config_hash(_compose("seed=3", "bench.contacts=shove"))
    routes = [{"route_id": "r"}]
    assert eval_key(routes, "expert", None) != eval_key(routes, "expert", None, {"contacts": "shove"})


def test_importing_drif_pins_numpy_before_it_loads_and_numpy_honours_the_variable():
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NPY_DISABLE", "NPY_ENABLE"))}
    code = ("import drif, os, sys\n"
            "assert 'numpy' not in sys.modules\n"                       # drif sets the pin before numpy loads
            "import numpy\n"
            "from numpy._core._multiarray_umath import __cpu_features__ as f\n"
            "assert os.environ['NPY_DISABLE_CPU_FEATURES'] == drif.KERNEL_PINS['NPY_DISABLE_CPU_FEATURES']\n"
            "assert not any(f.get(x) for x in drif.NUMPY_OFF)\n"
            "from drif.run import check_kernel_pins; check_kernel_pins()")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    # the mechanism on any x86-64 machine: a feature level named in the variable is off (the pin
    # names AVX-512 levels, which this machine may not have; X86_V3 is AVX2, which CI machines have)
    probe = "from numpy._core._multiarray_umath import __cpu_features__ as f; print(f.get('X86_V3'))"
    with_v3 = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True).stdout.strip()
    without = subprocess.run([sys.executable, "-c", probe], env=dict(env, NPY_DISABLE_CPU_FEATURES="X86_V3"),
                             capture_output=True, text=True).stdout.strip()
    if with_v3 != "True":
        pytest.skip("this CPU has no AVX2 level to switch off")
    assert without == "False"
    # numpy refuses both variables at once, so drif leaves its pin out when NPY_ENABLE_CPU_FEATURES is set
    both = subprocess.run([sys.executable, "-c", "import drif, numpy"], env=dict(env, NPY_ENABLE_CPU_FEATURES="X86_V3"),
                          capture_output=True, text=True)
    assert both.returncode == 0, both.stderr


def test_a_run_refuses_avx512_kernels_and_says_how_to_pin_them():
    from drif.run import check_kernel_pins
    check_kernel_pins()                             # this process imported drif first (conftest)
    with pytest.raises(ConfigError, match="numpy uses AVX-512 kernels.*import drif before numpy.*NPY_DISABLE_CPU_FEATURES"):
        check_kernel_pins(["X86_V2", "X86_V3", "X86_V4"])


def _pins_after_import(var: str, cases, extra: str = "") -> tuple[dict, str]:
    """For each (value or None, expected output) of ``cases``: a fresh process with ``var`` set
    to the value (None: unset) imports drif and prints the variable's repr and ``extra``.
    Returns the environment without ``var`` and the script, for further checks."""
    env = {k: v for k, v in os.environ.items() if k != var}
    show = f"import drif, os; print(repr(os.environ.get('{var}')){extra})"
    for value, expect in cases:
        e = env if value is None else dict(env, **{var: value})
        out = subprocess.run([sys.executable, "-c", show], env=e, capture_output=True, text=True)
        assert out.stdout.strip() == expect, (var, value, out.stdout, out.stderr[-500:])
    return env, show


def test_importing_drif_pins_mkl_unless_the_environment_has_a_value_and_a_late_pin_is_refused():
    env, show = _pins_after_import("MKL_CBWR", ((None, "'AVX2' False"), ("", "'' False"), ("COMPATIBLE", "'COMPATIBLE' False")),
                                   ", drif.MKL_PIN_LATE")
    late = subprocess.run([sys.executable, "-c", "import torch; " + show + "; import importlib; importlib.reload(drif); "
                           "print(drif.MKL_PIN_LATE); from drif.run import check_kernel_pins; check_kernel_pins()"],
                          env=env, capture_output=True, text=True)
    assert late.stdout.split() == ["'AVX2'", "True", "True"], late.stderr[-500:]          # a reload keeps it
    assert "ConfigError: torch was imported before drif" in late.stderr                  # the default path refuses
    from drif.run import check_kernel_pins
    check_kernel_pins(mkl_late=False)
    with pytest.raises(ConfigError, match="torch was imported before drif.*MKL_CBWR=AVX2"):
        check_kernel_pins(mkl_late=True)


def test_importing_drif_caps_onednn_at_avx2_unless_the_environment_has_a_value():
    _pins_after_import("ONEDNN_MAX_CPU_ISA", ((None, "'AVX2'"), ("ALL", "'ALL'"), ("AVX512_CORE", "'AVX512_CORE'")))


def _avx512() -> bool:
    return "avx512f" in __import__("drif")._cpu_flags()


@pytest.mark.skipif(not __import__("drif").BLAS_PINS, reason="this CPU cannot run OpenBLAS's Haswell kernels")
def test_importing_drif_pins_openblas_to_haswell_kernels_so_a_2_vector_dot_rounds_as_on_avx2_machines():
    """0.1 * 0.7 + 0.2 * 1.7 rounds to 0.41000000000000003 with both products rounded (Haswell's
    ddot) and to 0.41 with the second fused (SkylakeX's, which OpenBLAS picks on AVX-512 Zen 4s
    and Xeons): highway-env takes such dot products at every step (results/openblas/)."""
    from fractions import Fraction as F
    plain, fused = 0.1 * 0.7 + 0.2 * 1.7, float(F(0.2) * F(1.7) + F(0.1 * 0.7))
    assert (plain, fused) == (0.41000000000000003, 0.41)               # the pair tells the kernels apart
    env, show = _pins_after_import("OPENBLAS_CORETYPE", ((None, "'Haswell'"), ("SkylakeX", "'SkylakeX'")))
    dot = ("import drif, numpy as np; from drif.run import openblas_core, check_kernel_pins; check_kernel_pins(); "
           "print(openblas_core(), repr(float(np.dot(np.array([0.1, 0.2]), np.array([0.7, 1.7])))))")
    out = subprocess.run([sys.executable, "-c", dot], env=env, capture_output=True, text=True)
    assert out.stdout.split() == ["Haswell", repr(plain)], out.stderr[-500:]
    if _avx512():                                                       # the kernels the pin keeps out
        out = subprocess.run([sys.executable, "-c", dot], env=dict(env, OPENBLAS_CORETYPE="SkylakeX"),
                             capture_output=True, text=True)
        assert out.stdout.split() == ["SkylakeX", repr(fused)], out.stderr[-500:]
    from drif.run import cpu_level
    lvl = cpu_level()
    assert lvl["openblas"] == "Haswell" and lvl["env"]["OPENBLAS_CORETYPE"] == "Haswell"


def test_a_run_refuses_openblas_kernels_other_than_the_pins_unless_the_environment_chose_them(monkeypatch):
    import drif
    from drif.run import check_kernel_pins
    monkeypatch.setattr(drif, "BLAS_PINS", {"OPENBLAS_CORETYPE": "Haswell"})
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Haswell")
    check_kernel_pins(blas="Haswell")
    check_kernel_pins(blas=None if drif.HASWELL_FLAGS <= drif._cpu_flags() else "Haswell")   # this process: pinned in time
    with pytest.raises(ConfigError, match="OpenBLAS runs its SkylakeX kernels, not Haswell's.*import drif before numpy"
                                          ".*OPENBLAS_CORETYPE=Haswell"):
        check_kernel_pins(blas="SkylakeX")                              # numpy loaded first: OpenBLAS chose
    monkeypatch.setenv("OPENBLAS_CORETYPE", "SkylakeX")                 # chosen on purpose (remaking the sweep)
    check_kernel_pins(blas="SkylakeX")


@pytest.mark.skipif(not __import__("drif").MALLOC, reason="drif set no malloc parameter here (not glibc on "
                    "Linux, or the environment sets them)")
def test_importing_drif_keeps_freed_arrays_in_the_heap_unless_the_environment_sets_malloc():
    """drif.MALLOC: four 1 MiB arrays allocated and freed together 200 times are paged in about
    once with drif's setting, but about every time with glibc's own (it raises its mmap threshold
    as blocks are freed, then trims the heap's top); an environment variable wins, per parameter;
    a run records what was set."""
    loop = ("import resource, numpy as np; f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt\n"
            "for _ in range(200):\n    a = [np.ones(1 << 18, np.float32) for _ in range(4)]; del a\n"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)")
    env = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_") and k != "GLIBC_TUNABLES"}

    def run(imports: str, **extra) -> tuple[str, int]:
        code = imports + "\nkeys = sorted(getattr(sys.modules.get('drif'), 'MALLOC', {}))\n" + loop.replace(
            "print(", "print(keys, ")
        out = subprocess.run([sys.executable, "-c", "import sys\n" + code], env={**env, **extra}, capture_output=True,
                             text=True)
        assert out.returncode == 0, out.stderr[-500:]
        keys, faults = out.stdout.rsplit(" ", 1)
        return keys, int(faults)
    tuned, glibc, one = run("import drif"), run("import numpy"), run("import drif", MALLOC_TRIM_THRESHOLD_="131072")
    assert tuned[0] == "['M_MMAP_THRESHOLD', 'M_TRIM_THRESHOLD']" and glibc[0] == "[]"
    assert one[0] == "['M_MMAP_THRESHOLD']"                              # the variable keeps its parameter
    assert tuned[1] < 5000 < 200 * 4 * 256 // 4 < glibc[1], (tuned, glibc)    # 256 pages per array
    assert one[1] > 200 * 4 * 256 // 4, one                             # trimming back: faults again
    from drif.run import cpu_level
    lvl = cpu_level()
    assert lvl["malloc"] == dict(__import__("drif").MALLOC) and "MALLOC_MMAP_THRESHOLD_" in lvl["env"]


def test_an_overridden_pin_is_deliberate_and_runs(monkeypatch):
    from drif.run import check_kernel_pins, cpu_level
    monkeypatch.setenv("NPY_DISABLE_CPU_FEATURES", "")      # remaking a run an AVX-512 machine made before the pin
    check_kernel_pins(["X86_V2", "X86_V3", "X86_V4"])
    assert cpu_level()["env"]["NPY_DISABLE_CPU_FEATURES"] == ""


def test_a_dense_stride_below_1_fails_before_anything_runs():
    cfg = _compose("scale=smoke", "scale.dense_stride=0")
    with pytest.raises(ConfigError, match="model.dense_stride=0.*scale.dense_stride"):
        validate(cfg)


def test_a_dense_head_without_channels_fails_before_anything_runs():
    cfg = _compose("scale=smoke", "model.heads.risk.hidden=0")
    with pytest.raises(ConfigError, match="model.heads.risk.hidden=0"):
        validate(cfg)
    validate(_compose("scale=smoke", "+ablation=wo_risk"))                 # a removed head has no width to check


def test_an_unknown_plan_decoder_fails_before_anything_runs():
    cfg = _compose("scale=smoke", "model.heads.plan.decoder=transformer")
    with pytest.raises(ConfigError, match="model.heads.plan.decoder='transformer'.*mlp, gru"):
        validate(cfg)
    validate(_compose("scale=smoke", "model.heads.plan.decoder=gru"))


def test_an_unknown_lr_schedule_fails_before_anything_runs_and_the_default_schedule_and_ema_hash_as_before():
    from drif.pipeline import artifacts, _train_key
    from drif.run import config_hash
    with pytest.raises(ConfigError, match="train.stage2.schedule='linear': use one of epoch, step"):
        validate(_compose("scale=smoke", "train.stage2.schedule=linear"))
    step, plain = _compose("+ablation=drif", "train.stage2.schedule=step"), _compose("+ablation=drif")
    validate(step)
    assert not {"schedule", "ema"} & set(_train_key(plain)["stage2"])     # "epoch" and null hash as the keys' absence
    assert config_hash(step) != config_hash(plain) and _train_key(step)["stage2"]["schedule"] == "step"
    assert artifacts(step)["stage1"] == artifacts(plain)["stage1"]          # stage 2's schedule: the same stage 1


def test_recovery_data_is_its_own_dataset_and_stage1_and_leaves_the_default_alone():
    from drif.pipeline import artifacts
    from drif.run import config_hash
    dart, plain = _compose("+ablation=drif", "+perturb=dart"), _compose("+ablation=drif")
    validate(dart)
    a, b = artifacts(dart), artifacts(plain)
    assert a["collect"].perturb.rate == dart.data.perturb.rate and b["collect"].perturb is None
    assert a["dataset_id"] != b["dataset_id"] == "0e292ec9a8af"
    assert a["stage1"] != b["stage1"] and a["labels"] != b["labels"]
    assert config_hash(dart) != config_hash(plain)


def test_path_checkpoints_need_a_point_and_a_positive_spacing():
    validate(_compose("scale=smoke", *PATH_RECIPE))
    assert _compose("scale=smoke").model.heads.plan.path.n_points == 20     # on by default
    assert _compose("scale=smoke", "path=none").model.heads.plan.path is None
    for bad in ("model.heads.plan.path.n_points=0", "model.heads.plan.path.spacing=0"):
        with pytest.raises(ConfigError, match="model.heads.plan.path"):
            validate(_compose("scale=smoke", *PATH_RECIPE, bad))


def test_training_waypoints_are_a_whole_number_of_logged_frames_apart():
    """The default 0.4 s is two 0.2 s frames; 0.5 s (the archived blind recipe's setting, 0.4 s in
    fact) stays accepted so its runs can be remade; anything else off the frame grid is refused."""
    assert _compose("scale=smoke").data.waypoint_dt == 0.4 and _compose("scale=smoke", *BEFORE_PATH).data.waypoint_dt == 0.5
    validate(_compose("scale=smoke", "data.waypoint_dt=0.5"))
    validate(_compose("scale=smoke", "data.waypoint_dt=0.6"))
    for bad in ("data.waypoint_dt=0.3", "data.waypoint_dt=0", "data.stride=5 data.waypoint_dt=0.4"):
        with pytest.raises(ConfigError, match="data.waypoint_dt"):
            validate(_compose("scale=smoke", *bad.split()))


def test_the_waypoint_spacing_keys_the_labels_and_the_committed_spacing_finds_the_committed_cache():
    from drif.pipeline import artifacts, frame_config
    new, old = _compose("+ablation=drif"), _compose("+ablation=drif", *BEFORE_PATH)
    assert frame_config(new).waypoint_dt == 0.4 and frame_config(old).waypoint_dt == 0.5
    assert os.path.basename(artifacts(old)["labels"]) == "33af14588da6"     # the blind recipe's 4-frame labels
    assert os.path.basename(artifacts(new)["labels"]) == "2e6ecc3c9505"     # the default's (results/runs/)
    assert artifacts(new)["labels"] != artifacts(old)["labels"]
    assert artifacts(new)["stage1"] == artifacts(old)["stage1"]             # stage 1 reads no waypoint or risk label
    # a reader built with no arguments (ShardDataset(root), the figures) reads the default's spacing
    from drif.dataset import FrameConfig
    assert FrameConfig().waypoint_dt == frame_config(new).waypoint_dt
