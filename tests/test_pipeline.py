"""The learned pipeline end to end on a tiny smoke sweep: collect -> label -> stage 1 -> stage 2
-> closed loop, for two variants sharing data and stage 1; a second invocation skips everything."""
import hashlib
import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _run(tmp, *args, variants="drif,wo_risk"):
    cmd = [sys.executable, "-m", "drif.run", "-m", f"+ablation={variants}", "scale=smoke", "bench.n_routes=2",
           "bench.scenarios=[HardBrake,SignalizedJunction]", "data.train_routes=3", "data.stride=3", "data.waypoint_dt=0.6",
           f"paths.results={tmp}/results", f"paths.cache={tmp}/cache", "progress=false", *args]
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "src"))
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900, cwd=tmp)


@pytest.fixture(scope="module")
def smoke_sweep(tmp_path_factory):
    """One smoke sweep of drif and wo_risk, trained once for the tests below that read it."""
    tmp = tmp_path_factory.mktemp("sweep")
    return tmp, _run(tmp)


def test_smoke_sweep_runs_end_to_end_and_resumes(smoke_sweep):
    tmp_path, first = smoke_sweep
    assert first.returncode == 0, first.stderr[-3000:]
    out = first.stdout
    assert out.count("stage 1") == 2 and "stage 1" in out and ": reused" in out   # the second variant reuses stage 1
    for name in ("drif", "wo_risk"):
        run = tmp_path / "results" / "runs" / name / "seed_0"
        summary = json.loads((run / "run.json").read_text())
        assert summary["metrics"]["n_routes"] == 2
        assert set(summary["provenance"]["wall_time_s"]) >= {"collect", "label", "stage1", "stage2", "eval"}
        assert (run / "checkpoints" / "final.pt").exists() and (run / "checkpoints" / "config.json").exists()
    a = json.loads((tmp_path / "results/runs/drif/seed_0/run.json").read_text())["provenance"]["artifacts"]
    b = json.loads((tmp_path / "results/runs/wo_risk/seed_0/run.json").read_text())["provenance"]["artifacts"]
    assert a["stage1"] == b["stage1"] and a["dataset"] == b["dataset"]
    sha = {n: json.loads((tmp_path / f"results/runs/{n}/seed_0/run.json").read_text())["provenance"]["checkpoint_sha256"]
           for n in ("drif", "wo_risk")}
    assert sha["drif"]["stage1"] == sha["wo_risk"]["stage1"] and sha["drif"]["stage2"] != sha["wo_risk"]["stage2"]
    final = (tmp_path / "results/runs/drif/seed_0/checkpoints/final.pt").read_bytes()
    assert sha["drif"]["stage2"] == hashlib.sha256(final).hexdigest()[:16]      # the bytes the run evaluated
    reused = sorted(json.loads((tmp_path / f"results/runs/{n}/seed_0/run.json").read_text())["provenance"]["reused_stages"]
                    for n in ("drif", "wo_risk"))
    assert reused[0] == [] and {"collect", "label", "stage1"} <= set(reused[1])       # the builder, the reuser
    second = _run(tmp_path)
    assert second.returncode == 0 and second.stdout.count("skipping") == 2


LOCK_SCRIPT = r'''
import os, sys, time
sys.path.insert(0, {src!r})
from drif.pipeline import build_once
target, done, log = {target!r}, {done!r}, {log!r}
def build():
    with open(log, "a") as f:
        f.write(f"{{os.getpid()}}\n")
    time.sleep(1.0)                       # a slow build: the other job must wait, not build again
    tmp = done + ".tmp"
    open(tmp, "w").write("ok")
    os.replace(tmp, done)
print("reused" if build_once(target, done, build) else "built")
'''


def test_the_cache_lock_holds_under_two_concurrent_jobs(tmp_path):
    script = tmp_path / "job.py"
    script.write_text(LOCK_SCRIPT.format(src=os.path.join(ROOT, "src"), target=str(tmp_path / "artifact"),
                                         done=str(tmp_path / "artifact.done"), log=str(tmp_path / "builds.log")))
    procs = [subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True) for _ in range(2)]
    outs = sorted(p.communicate(timeout=60)[0].strip() for p in procs)
    assert outs == ["built", "reused"]
    assert len((tmp_path / "builds.log").read_text().split()) == 1


def test_figures_from_a_trained_smoke_run(smoke_sweep):
    """Fig. 4 (risk fields) and a closed-loop GIF from the smoke sweep's run."""
    tmp_path, r = smoke_sweep
    assert r.returncode == 0, r.stderr[-2000:]
    from drif.figures import draw_animation, draw_risk_fields
    run = str(tmp_path / "results" / "runs" / "drif" / "seed_0")
    png = draw_risk_fields(run, str(tmp_path / "rf.png"), types=["OnRampMerge", "LaneDrop", "HighwayExit"])
    gif = draw_animation(run, "HardBrake", str(tmp_path / "a.gif"), max_frames=5, every=2)
    assert os.path.getsize(png) > 10_000 and os.path.getsize(gif) > 1_000
    # a committed run folder without its checkpoint (checkpoints are not committed): one line naming the fix
    bare = tmp_path / "bare" / "runs" / "drif" / "seed_0"
    bare.mkdir(parents=True)
    summary = json.loads((tmp_path / "results/runs/drif/seed_0/run.json").read_text())
    summary["provenance"]["artifacts"].update(stage2=str(tmp_path / "gone"), ckpt=str(tmp_path / "gone" / "final.pt"))
    (bare / "run.json").write_text(json.dumps(summary))
    with pytest.raises(SystemExit, match=r"checkpoint of .*bare.*remake the run first: python -m drif.run "
                                         r"\+ablation=drif scale=smoke .*force=true"):
        draw_risk_fields(str(bare), str(tmp_path / "rf2.png"))
    job = summary["provenance"]["command"].split()
    assert job[:4] == ["python", "-m", "drif.run", "+ablation=drif"] and "-m" not in job[3:]   # the job, not the sweep
    rule = tmp_path / "bare" / "runs" / "sanity_stop" / "seed_0"      # a rule-based row has no checkpoint
    rule.mkdir(parents=True)
    (rule / "run.json").write_text(json.dumps({"name": "sanity_stop", "seed": 0, "provenance": {"artifacts": {"eval": "x"}}}))
    with pytest.raises(SystemExit, match="not a learned variant"):
        draw_animation(str(rule), "HardBrake", str(tmp_path / "b.gif"))
    # the same checkpoint evaluated again with an agent option: no training, its own evaluation
    ck = os.path.join(run, "checkpoints", "final.pt")
    again = _run(tmp_path, f"agent.checkpoint={ck}", "+creep=tfpp", "name=drif_creep", variants="drif")
    assert again.returncode == 0, again.stderr[-2000:]
    s1 = json.loads((tmp_path / "results/runs/drif/seed_0/run.json").read_text())["provenance"]
    s2 = json.loads((tmp_path / "results/runs/drif_creep/seed_0/run.json").read_text())["provenance"]
    assert set(s2["wall_time_s"]) == {"eval"} and s2["artifacts"]["ckpt"] == ck
    assert s2["evaluation"]["key"] != s1["evaluation"]["key"] and not s2["evaluation"]["reused"]
    # a config that composes another model than the checkpoint's is refused, the keys named, nothing run
    wide = _run(tmp_path, f"agent.checkpoint={ck}", "dense_heads=wide", "name=drif_wide", variants="drif")
    assert "model.heads.risk.hidden: checkpoint 16, composed <absent: 32>" in wide.stderr, wide.stderr[-2000:]
    assert "(here: dense_heads=narrow)" in wide.stderr and not (tmp_path / "results/runs/drif_wide/seed_0/run.json").exists()
    bad = _run(tmp_path, f"agent.checkpoint={tmp_path}/none.pt", "name=drif_none", variants="drif")
    assert "agent.checkpoint" in bad.stderr and "final.pt" in bad.stderr


def _rule(tmp, *args):
    cmd = [sys.executable, "-m", "drif.run", "+ablation=sanity_stop", "scale=smoke", "bench.n_routes=2",
           "bench.scenarios=[HardBrake,StopSign]", f"paths.results={tmp}/results", f"paths.cache={tmp}/cache",
           "progress=false", *args]
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "src"))
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300, cwd=tmp)


def test_evaluations_are_content_addressed_and_a_changed_config_is_not_skipped(tmp_path):
    a = _rule(tmp_path, "seed=0")
    b = _rule(tmp_path, "seed=1")                      # a rule-based agent does not depend on the seed
    assert a.returncode == 0 and b.returncode == 0, a.stderr[-2000:] + b.stderr[-2000:]
    assert "evaluating 2 routes" in a.stdout and "reused" in b.stdout and "evaluating" not in b.stdout
    ra = json.loads((tmp_path / "results/runs/sanity_stop/seed_0/route_records.json").read_text())
    rb = json.loads((tmp_path / "results/runs/sanity_stop/seed_1/route_records.json").read_text())
    assert ra == rb
    ev = json.loads((tmp_path / "results/runs/sanity_stop/seed_1/run.json").read_text())["provenance"]["evaluation"]
    assert ev["reused"] and ev["built_in_s"] > 0
    s = _rule(tmp_path, "seed=0", "scale.stage2_epochs=9")  # a setting a rule-based agent never reads
    assert s.returncode == 0 and "skipping" in s.stdout
    f = _rule(tmp_path, "seed=0", "force=true")                # rerun the run; the evaluation stays cached
    assert f.returncode == 0 and "reused" in f.stdout
    c = _rule(tmp_path, "seed=0", "bench.scenarios=[HardBrake,CutIn]")   # same folder, other config
    assert c.returncode == 2 and "another config" in c.stderr and "force=true" in c.stderr
    bad = _rule(tmp_path, "seed=0", "force=true", f"bench.suite_file={tmp_path}/none.json")   # a rerun that fails
    assert bad.returncode == 2 and not (tmp_path / "results/runs/sanity_stop/seed_0/run.json").exists()
