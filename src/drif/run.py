"""The one entry point: ``python -m drif.run [+ablation=<name>] [scale=...] [seed=...]``.

Runs one variant and writes ``<paths.results>/runs/<name>/seed_<seed>/``: ``suite.json``,
``route_records.json``, ``routes.csv``, ``metrics.json``, ``config.yaml`` and, last,
``run.json`` (the summary: metrics, provenance, wall time). A run whose ``run.json`` exists is
skipped unless ``force=true``, so re-issuing a crashed sweep resumes it.
"""
from __future__ import annotations

import copy
import ctypes
import hashlib
import json
import os
import subprocess
import sys
import time

import hydra
from omegaconf import DictConfig, OmegaConf

from drif.config import ABSENT_AT, AGENTS, register, without_absent

register()
CONF_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "conf")


class ConfigError(ValueError):
    pass


def agent_factory(kind: str):
    """A picklable zero-argument callable that makes a fresh agent of ``kind`` (rule-based rows)."""
    from drif.agents.base import SanityCruise, SanityStop
    from drif.agents.expert import Expert
    table = {"expert": Expert, "sanity_stop": SanityStop, "sanity_cruise": SanityCruise}
    if kind == "drif":
        raise ConfigError("agent.kind=drif is trained by the pipeline, not made directly")
    if kind not in table:
        raise ConfigError(f"unknown agent.kind {kind!r}; choose one of {list(AGENTS)}")
    return table[kind]


#: The committed runs' waypoint spacing: accepted so that they stay reproducible, though 0.5 s is
#: not a whole number of 0.2 s frames (their waypoints were 0.4 s apart; README, Status).
LEGACY_WAYPOINT_DT = 0.5


def validate(cfg: DictConfig) -> None:
    """Refuse keys outside the schema (``+key=...`` overrides bypass compose-time checks)."""
    from drif.config import DrifConfig
    try:
        OmegaConf.merge(OmegaConf.structured(DrifConfig), OmegaConf.to_container(cfg, resolve=False))
    except Exception as e:  # noqa: BLE001
        raise ConfigError(f"config does not match the schema: {str(e).splitlines()[0]}") from None
    if int(cfg.model.dense_stride) < 1:
        raise ConfigError(f"model.dense_stride={cfg.model.dense_stride}: the dense heads' stride must be 1 (full "
                          "resolution) or more; set scale.dense_stride")
    for name in ("aux", "static", "risk"):
        head = cfg.model.heads[name]
        if head is not None and int(head.hidden) < 1:
            raise ConfigError(f"model.heads.{name}.hidden={head.hidden}: a dense head needs at least one channel; "
                              "the default is 32 for aux and 16 for static and risk (dense_heads=narrow)")
    from drif.model import PLAN_DECODERS
    if cfg.model.heads.plan.decoder not in PLAN_DECODERS:
        raise ConfigError(f"model.heads.plan.decoder={cfg.model.heads.plan.decoder!r}: use one of "
                          f"{', '.join(PLAN_DECODERS)}")
    from drif.train import SCHEDULES
    for stage in ("stage1", "stage2"):
        if cfg.train[stage].schedule not in SCHEDULES:
            raise ConfigError(f"train.{stage}.schedule={cfg.train[stage].schedule!r}: use one of {', '.join(SCHEDULES)}")
        ema = cfg.train[stage].ema
        if ema is not None and not 0.0 < float(ema) < 1.0:
            raise ConfigError(f"train.{stage}.ema={ema}: a moving average's decay lies between 0 and 1 (e.g. 0.998), "
                              "or null for the trained weights")
    from drif.sim.scenarios import SCENARIOS
    unknown = [s for s in (cfg.bench.scenarios or []) if s not in SCENARIOS]
    if unknown:
        raise ConfigError(f"bench.scenarios: unknown scenario types {unknown}; use some of {', '.join(sorted(SCENARIOS))}")
    if cfg.bench.contacts not in CONTACTS:
        raise ConfigError(f"bench.contacts={cfg.bench.contacts!r}: use one of {', '.join(CONTACTS)} "
                          "(overlap: the boxes overlap; shove: also highway-env's separation before they would)")
    from drif.sim.env import DT
    period, dt = int(cfg.data.stride) * DT, float(cfg.data.waypoint_dt)
    if dt != LEGACY_WAYPOINT_DT and (dt <= 0 or abs(dt / period - round(dt / period)) > 1e-6):
        k = max(1, int(dt / period)) if dt > 0 else 1
        raise ConfigError(f"data.waypoint_dt={dt}: training waypoints must be a whole number of logged frames "
                          f"apart (data.stride={cfg.data.stride} logs every {period:.1f} s), e.g. "
                          f"{k * period:.1f} or {(k + 1) * period:.1f}")
    path = cfg.model.heads.plan.path
    if path is not None and (int(path.n_points) < 1 or float(path.spacing) <= 0):
        raise ConfigError(f"model.heads.plan.path: n_points={path.n_points}, spacing={path.spacing}; it needs at "
                          "least one point and a positive spacing (path=tfpp: 20 points every 1.0 m)")


def suite_for(cfg: DictConfig) -> list[dict]:
    from drif.sim.routes import make_suite, read_suite
    if cfg.bench.suite_file:
        if not os.path.exists(cfg.bench.suite_file):
            raise ConfigError(f"bench.suite_file {cfg.bench.suite_file!r} does not exist; "
                              "write one with drif.sim.routes.write_suite or leave it unset")
        routes = read_suite(cfg.bench.suite_file)
    else:                                     # smoke's 14 routes are one per scenario type
        routes = make_suite(cfg.bench.seed, cfg.bench.n_routes,
                            scenarios=list(cfg.bench.scenarios) if cfg.bench.scenarios else None)
    return routes


RULE_BASED_IGNORES = ("data", "model", "train", "scale.train_routes", "scale.stage1_epochs", "scale.stage2_epochs",
                      "scale.batch_size", "scale.dense_stride")


#: Keys a run's results do not depend on: run control, and where results and caches live (the
#: caches are content-addressed, so a run moved to another results folder still matches).
#: the collision monitor's rules (bench.contacts)
CONTACTS = ("overlap", "shove")
RUN_CONTROL = ("force", "progress", "bench.workers", "paths")


def _results_relevant(c: dict, drop) -> dict:
    """``c`` (a resolved config as a plain dict) without ``drop`` and the absent optional blocks; for a
    rule-based agent also without the data, model and training settings it never reads. ``c``
    itself is left as it was."""
    c = without_absent(copy.deepcopy(c))
    if c["agent"]["kind"] != "drif":
        drop = tuple(drop) + RULE_BASED_IGNORES
    for key in drop:
        node = c
        *head, last = key.split(".")
        for h in head:
            node = node.get(h, {})
        node.pop(last, None)
    return c


def config_hash(cfg: DictConfig, drop=RUN_CONTROL) -> str:
    """Hash of what a run's results depend on: run-control keys are left out, and for a
    rule-based agent so are the data, model and training settings it never reads (so a new
    default training schedule does not invalidate the expert row)."""
    c = _results_relevant(OmegaConf.to_container(cfg, resolve=True), drop)
    return hashlib.sha1(json.dumps(c, sort_keys=True).encode()).hexdigest()[:12]


def _flat(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _shown(d: dict, k: str):
    """``d[k]``; a key left out at its "as before" value says which value that is."""
    return d[k] if k in d else f"<absent: {ABSENT_AT[k]}>" if ABSENT_AT.get(k) is not None else "<absent>"


def _differing(a: dict, b: dict) -> list[str]:
    """The keys two flat configs disagree on (a key missing from one counts as ``<absent>``)."""
    return [k for k in sorted(set(a) | set(b)) if a.get(k, "<absent>") != b.get(k, "<absent>")]


def config_diff(saved: dict, cfg: DictConfig) -> dict:
    """The keys a finished run's saved config (its ``config.yaml``) and ``cfg`` disagree on, as
    ``key -> (the run's value, the composed value)``. ``name`` is left out with the run-control
    keys: it only says which folder a run lives in, so a run copied to another variant's folder
    with the same settings is that variant's run."""
    return saved_diff(saved, OmegaConf.to_container(cfg, resolve=True))


def saved_diff(a: dict, b: dict) -> dict:
    """``config_diff`` of two resolved configs as plain dicts (two runs' ``config.yaml``):
    ``key -> (a's value, b's value)``, the run-control keys and ``name`` left out; where either
    agent is rule-based, also the settings a rule-based agent never reads, on both sides."""
    drop = RUN_CONTROL + ("name",)
    if any(c["agent"]["kind"] != "drif" for c in (a, b)):
        drop += RULE_BASED_IGNORES
    a, b = (_flat(_results_relevant(c, drop)) for c in (a, b))
    return {k: (_shown(a, k), _shown(b, k)) for k in _differing(a, b)}


#: The keys in which the default recipe's narrow heads (conf/dense_heads/narrow.yaml) differ from
#: every run made before 2026-12-19 (results/wide_heads_recipe/ and the other archives)
WIDTHS = ("model.heads.risk.hidden", "model.heads.static.hidden")
#: The dense_heads option (conf/dense_heads/) that gives a width, as ``_shown`` writes it
DENSE_HEADS = {"<absent: 32>": "wide", 16: "narrow"}


def dense_heads_option(diff: dict) -> str | None:
    """The ``dense_heads=`` option that composes the other side's settings, when ``diff`` (``key ->
    (theirs, composed)``) is the static and risk heads' widths alone; else None."""
    theirs = {t for t, _ in diff.values()} if diff and set(diff) <= set(WIDTHS) else set()
    return DENSE_HEADS.get(next(iter(theirs))) if len(theirs) == 1 else None


def _listed(diff: dict, theirs: str, limit: int = 3) -> str:
    lines = [f"{k}: {theirs} {t}, composed {c}" for k, (t, c) in diff.items()]
    return "; ".join(lines[:limit]) + (f" (+{len(lines) - limit} more)" if len(lines) > limit else "")


EVAL_VERSION = 1


def eval_key(routes: list[dict], kind: str, ckpt: str | None, options: dict | None = None) -> str:
    """Content address of a closed-loop evaluation: the suite, the agent kind, its options (the
    creep controller, the comfort limits; absent options leave the key as it was) and, for a learned agent, the
    bytes of its checkpoint. Rule-based agents do not depend on ``seed``, so their seed-1 and
    seed-2 rows reuse the seed-0 evaluation."""
    what = {"v": EVAL_VERSION, "kind": kind, "routes": routes}
    if options:
        what["options"] = options
    h = hashlib.sha1(json.dumps(what, sort_keys=True, default=str).encode())
    if ckpt is not None:
        with open(ckpt, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()[:12]


def checkpoint_info(path: str) -> dict:
    """``agent.checkpoint``: evaluate an existing stage-2 checkpoint (no data, no training); its
    files were checked by ``checkpoint_mismatch`` when the run started."""
    import torch
    ck = torch.load(path, map_location="cpu", weights_only=False)
    return {"ckpt": path, "wall_time_s": {}, "val": ck.get("metrics", {})}


def checkpoint_mismatch(cfg: DictConfig, path: str) -> dict:
    """key -> (the checkpoint's value, ``cfg``'s) where the checkpoint at ``path`` was built
    otherwise than ``cfg`` composes: the model (encoder, heads, widths, blind inputs) and its inputs
    (grid, frames, stride). The agent builds what the checkpoint says, so a run whose config said
    otherwise would record a model it did not evaluate. A path that is not a stage-2 checkpoint
    next to its config.json is refused."""
    if not os.path.isfile(path) or not os.path.isfile(os.path.join(os.path.dirname(path), "config.json")):
        raise ConfigError(f"agent.checkpoint {path!r} is not a stage-2 final.pt next to its config.json; "
                          "point it at <run>/checkpoints/final.pt of a finished learned run")
    with open(os.path.join(os.path.dirname(path), "config.json")) as f:
        meta = json.load(f)["config"]
    c = OmegaConf.to_container(cfg, resolve=True)
    m = without_absent({"model": c["model"]})["model"]          # c is this call's own container
    def pick(d):
        return {"model.encoder": d["encoder"], "model.heads": {k: v for k, v in d["heads"].items() if v is not None},
                "model.blind": sorted(d["blind"]) if d.get("blind") else None, "model.dense_stride": d.get("dense_stride"),
                "data.grid": d["grid"], "data.frames": d["frames"], "data.stride": d["stride"]}
    a = _flat(pick(meta))
    b = _flat(pick(dict(m, grid=c["data"]["grid"], frames=c["data"]["frames"], stride=c["data"]["stride"])))
    return {k: (_shown(a, k), _shown(b, k)) for k in _differing(a, b)}


def git_sha() -> str | None:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              cwd=os.path.dirname(__file__), timeout=10).stdout.strip() or None
    except Exception:  # noqa: BLE001
        return None


def numpy_simd() -> list[str] | None:
    """The SIMD targets numpy runs with in this process (baseline + dispatched ones in use)."""
    try:
        from numpy._core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__, __cpu_features__
    except ImportError:                     # numpy moved its private module
        return None
    return list(__cpu_baseline__) + [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]


def openblas_core() -> str | None:
    """The kernels numpy's OpenBLAS runs in this process ("Haswell", "SkylakeX", ...), asked of the
    loaded library; None where numpy has no OpenBLAS that answers (or off Linux)."""
    import numpy  # noqa: F401  (loads its OpenBLAS)
    try:
        with open("/proc/self/maps") as f:
            libs = sorted({ln.split()[-1] for ln in f if "openblas" in ln.lower() and ".so" in ln})
    except OSError:
        return None
    for lib in libs:
        try:
            handle = ctypes.CDLL(lib)
        except OSError:
            continue
        for name in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename64_",
                     "openblas_get_corename"):
            fn = getattr(handle, name, None)
            if fn is not None:
                fn.restype = ctypes.c_char_p
                core = fn()
                return core.decode().strip() if core else None
    return None


def cpu_level() -> dict:
    """The CPU, numpy's SIMD targets and torch's CPU capability this process runs with, and the
    numerics and allocator variables in its environment (``drif.NUMERICS_ENV``,
    ``drif.ALLOCATOR_ENV``) and the allocator setting importing drif made (``malloc``). A route
    suite built on an AVX2-only CPU differed from the earlier (AVX-512) machines' in 11 of 220
    routes before numpy was pinned (drif/__init__)."""
    import platform
    info = {}
    try:
        with open("/proc/cpuinfo") as f:
            for ln in f:
                if not ln.strip():
                    break                                       # the first processor's fields
                k, _, v = ln.partition(":")
                info.setdefault(k.strip(), v.strip())
    except OSError:
        pass
    model = info.get("model name")
    # "AMD EPYC" names more than one CPU type (family 25 model 17, family 26 model 2): they train the
    # same checkpoints, but 3-5 of 220 routes drove otherwise (results/cpu_type/, block narrow)
    ident = {k: info[k] for k in ("vendor_id", "cpu family", "model", "stepping") if k in info} or None
    import torch
    from drif import ALLOCATOR_ENV, MALLOC, NUMERICS_ENV
    return {"machine": platform.machine(), "model": model or platform.processor() or None, "cpuid": ident,
            "numpy_simd": numpy_simd(),
            "torch_cpu": torch.backends.cpu.get_cpu_capability(),
            "openblas": openblas_core(),
            "env": {k: os.environ.get(k) for k in NUMERICS_ENV + ALLOCATOR_ENV},
            "malloc": dict(MALLOC)}


def check_kernel_pins(simd: list[str] | None = None, mkl_late: bool | None = None, blas: str | None = None) -> None:
    """Refuse to run when numpy uses AVX-512 kernels although drif's pin is in the environment:
    numpy was imported before drif, so the pin came too late. A pin the environment overrides
    (to remake runs an AVX-512 machine made before the pin: ``NPY_DISABLE_CPU_FEATURES=''``) is
    deliberate; ``cpu_level`` records it in the run's provenance. Likewise for torch's pin: a
    process that loaded torch before drif set ``MKL_CBWR`` (``drif.MKL_PIN_LATE``) is refused, and
    so is one whose OpenBLAS runs other kernels (``blas``, default ``openblas_core()``) than
    ``drif.BLAS_PINS`` names while the pin is in the environment (numpy was imported first)."""
    from drif import KERNEL_PINS, NUMPY_OFF
    bad = [f for f in ((numpy_simd() if simd is None else simd) or []) if f in NUMPY_OFF]
    pinned = all(os.environ.get(k) == v for k, v in KERNEL_PINS.items()) and "NPY_ENABLE_CPU_FEATURES" not in os.environ
    if bad and pinned:
        raise ConfigError(f"numpy uses AVX-512 kernels ({', '.join(bad)}), so the simulator's results would differ "
                          "from other machines' in the last bit; import drif before numpy, or start with "
                          + " ".join(f"{k}='{v}'" for k, v in KERNEL_PINS.items()) + " (and NPY_ENABLE_CPU_FEATURES unset)")
    import drif
    want = drif.BLAS_PINS.get("OPENBLAS_CORETYPE")
    if want and os.environ.get("OPENBLAS_CORETYPE") == want:
        got = openblas_core() if blas is None else blas
        if got is not None and got.lower() != want.lower():
            raise ConfigError(f"numpy's OpenBLAS runs its {got} kernels, not {want}'s (numpy was imported before drif), "
                              "so the closed loop would drive some routes otherwise than other machines; import drif "
                              f"before numpy, or start with OPENBLAS_CORETYPE={want} (another value is taken as deliberate)")
    if mkl_late if mkl_late is not None else drif.MKL_PIN_LATE:
        raise ConfigError("torch was imported before drif, so MKL may not have seen drif's MKL_CBWR=AVX2 and training "
                          "would differ from the committed runs'; import drif before torch, or start with MKL_CBWR=AVX2 "
                          "(MKL_CBWR= with an empty value lifts the pin)")


def _atomic_text(path: str, text: str) -> None:
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def job_command() -> str:
    """The command that makes this one run: in a Hydra job its own overrides (a sweep's job
    gets its single values, not the sweep's comma lists), else the process's arguments."""
    import shlex
    try:
        from hydra.core.hydra_config import HydraConfig
        if HydraConfig.initialized():
            return " ".join(["python -m drif.run"] + [shlex.quote(o) for o in HydraConfig.get().overrides.task])
    except Exception:  # noqa: BLE001 - provenance must not stop a finished run
        pass
    return " ".join(["python -m drif.run"] + sys.argv[1:])


def checkpoint_digests(train_info: dict) -> dict:
    """sha256 (first 16 hex digits) of the stage-1 and stage-2 checkpoints a run used, so that two
    runs of one config can tell whether they trained the same weights (a cache key hashes the
    config, not the bytes: the same key on two machines may hold other weights)."""
    out = {}
    s1, s2 = train_info.get("stage1"), train_info.get("ckpt")
    for stage, path in (("stage1", s1 and os.path.join(s1, "final.pt")), ("stage2", s2)):
        if path and os.path.isfile(path):
            with open(path, "rb") as f:
                out[stage] = hashlib.sha256(f.read()).hexdigest()[:16]
    return out


def run(cfg: DictConfig) -> dict:
    from drif.evaluate import evaluate
    from drif import scoring
    from drif.sim.routes import write_suite

    validate(cfg)
    check_kernel_pins()
    if cfg.agent.kind == "drif" and cfg.agent.checkpoint:
        diff = checkpoint_mismatch(cfg, cfg.agent.checkpoint)
        if diff:
            option = dense_heads_option(diff)
            raise ConfigError(f"agent.checkpoint {cfg.agent.checkpoint} was built otherwise than the config composes "
                              f"({_listed(diff, 'checkpoint')}); compose the checkpoint's settings"
                              f"{f' (here: dense_heads={option})' if option else ''} so that the run records the model it evaluates")
    out = os.path.join(cfg.paths.results, "runs", cfg.name, f"seed_{cfg.seed}")
    summary_path = os.path.join(out, "run.json")
    if os.path.exists(summary_path) and not cfg.force:
        with open(summary_path) as f:
            summary = json.load(f)
        saved = os.path.join(out, "config.yaml")
        if os.path.exists(saved):               # compare settings, so the error can name what changed
            diff = config_diff(OmegaConf.to_container(OmegaConf.load(saved), resolve=True), cfg)
        else:
            old, new = summary["provenance"]["config_hash"], config_hash(cfg)
            legacy = config_hash(cfg, drop=RUN_CONTROL[:-1])   # runs hashed before paths were left out
            diff = {} if old in (new, legacy) else {"config hash": (old, new)}
        if diff:
            option = dense_heads_option(diff)
            raise ConfigError(f"{out} holds a finished run made with another config ({_listed(diff, 'run')}); "
                              + (f"dense_heads={option} finds it, " if option else "")
                              + "force=true replaces it, or pick another name= / paths.results= to keep both")
        print(f"[drif] {cfg.name} seed {cfg.seed}: finished run found at {out}; skipping (force=true reruns)")
        return summary["metrics"]
    sha = git_sha()                          # read now: the code this run starts with, not what it ends beside
    os.makedirs(out, exist_ok=True)
    if os.path.exists(summary_path):         # force=true: the old summary goes until the new one is written,
        os.remove(summary_path)              # so a rerun that crashes is not mistaken for a finished run
    _atomic_text(os.path.join(out, "config.yaml"), OmegaConf.to_yaml(cfg, resolve=True))
    wall = {}
    train_info = None
    if cfg.agent.kind == "drif":
        from drif.agents.drif_agent import AgentFromCheckpoint
        from drif.pipeline import prepare
        if cfg.force and not cfg.agent.checkpoint and os.path.isdir(os.path.join(out, "checkpoints")):
            import shutil
            shutil.rmtree(os.path.join(out, "checkpoints"))
        train_info = checkpoint_info(cfg.agent.checkpoint) if cfg.agent.checkpoint else prepare(cfg, out, cfg.progress)
        wall.update(train_info["wall_time_s"])
        agent = without_absent({"agent": OmegaConf.to_container(cfg.agent, resolve=True)})["agent"]
        options = {k: agent[k] for k in ("creep", "smooth") if agent.get(k)}   # those at "as before" key nothing
        make_agent = AgentFromCheckpoint(train_info["ckpt"], **options)
    else:
        make_agent, options = agent_factory(cfg.agent.kind), {}
    if cfg.bench.contacts != "overlap":       # the monitor's rule keys the evaluation; "overlap" keys nothing
        options = dict(options, contacts=cfg.bench.contacts)
    options = options or None
    t0 = time.time()
    routes = suite_for(cfg)
    write_suite(routes, os.path.join(out, "suite.json"))
    ekey = eval_key(routes, cfg.agent.kind, None if train_info is None else train_info["ckpt"], options)
    edir = os.path.join(cfg.paths.cache, "eval", ekey)
    logs_path = os.path.join(edir, "logs.json")
    eval_info = {"key": ekey, "reused": os.path.exists(logs_path)}
    if eval_info["reused"]:                  # content-addressed: force=true reruns the run, not a cached eval
        print(f"[drif] {cfg.name} seed {cfg.seed}: evaluation {ekey} reused (same agent, same suite)")
        with open(logs_path) as f:
            logs = json.load(f)
        meta_path = os.path.join(edir, "meta.json")
        if os.path.exists(meta_path):
            with open(meta_path) as f:
                eval_info["built_in_s"] = json.load(f)["wall_s"]
    else:
        print(f"[drif] {cfg.name} seed {cfg.seed}: evaluating {len(routes)} routes -> {out}")
        logs = evaluate(routes, make_agent, cfg.bench.workers, cfg.progress, desc=f"{cfg.name} routes",
                        contacts=cfg.bench.contacts)
        os.makedirs(edir, exist_ok=True)
        _atomic_text(os.path.join(edir, "meta.json"), json.dumps({"wall_s": round(time.time() - t0, 1)}))
        _atomic_text(logs_path, json.dumps(scoring._json_safe(logs)))
    t_eval = time.time() - t0
    metrics = scoring.write_outputs(out, logs)
    summary = {"name": cfg.name, "seed": cfg.seed, "metrics": metrics,
               "provenance": {"git_sha": sha, "config_hash": config_hash(cfg), "cpu": cpu_level(),
                              "bench_seed": cfg.bench.seed, "n_routes": len(routes),
                              "command": job_command(),
                              "wall_time_s": dict(wall, eval=round(t_eval, 1)),
                              "reused_stages": None if train_info is None else train_info.get("reused_stages", []),
                              "artifacts": dict({"eval": edir}, **({} if train_info is None else
                                                {k: train_info[k] for k in ("dataset", "labels", "stage1", "stage2", "ckpt")
                                                 if k in train_info})),
                              "evaluation": eval_info,
                              "checkpoint_sha256": None if train_info is None else checkpoint_digests(train_info),
                              "val_metrics": None if train_info is None else train_info["val"],
                              "bg_crash_ticks": int(sum(l.get("bg_crashes", 0) for l in logs))}}
    stale = os.path.join(out, "error.txt")
    if os.path.exists(stale):               # a crash of an earlier attempt, resumed since
        os.remove(stale)
    _atomic_text(summary_path, json.dumps(scoring._json_safe(summary), indent=1))
    keys = ("DS", "SR", "Eff", "Comfort", "CRoute", "Coll_per_km", "MA_mean")
    print("[drif] " + "  ".join(f"{k}={metrics[k]:.2f}" for k in keys if metrics.get(k) is not None))
    return metrics


@hydra.main(config_path=CONF_DIR, config_name="config", version_base="1.3")
def main(cfg: DictConfig):
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode
    return guarded(cfg, HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN)


def guarded(cfg: DictConfig, sweep: bool):
    """``run(cfg)``; a bad config stops with one line (exit 2), but in a sweep a failing variant
    is reported, its traceback kept in its run folder's ``error.txt``, and the sweep goes on."""
    try:
        return run(cfg)
    except (ConfigError, NotImplementedError, FileNotFoundError) as e:
        print(f"drif: error: {e}", file=sys.stderr)
        if not sweep:
            raise SystemExit(2)
    except Exception as e:  # noqa: BLE001 - in a sweep one failing variant must not stop the others
        if not sweep:
            raise
        import traceback
        out = os.path.join(cfg.paths.results, "runs", cfg.name, f"seed_{cfg.seed}")
        os.makedirs(out, exist_ok=True)
        _atomic_text(os.path.join(out, "error.txt"), traceback.format_exc())
        print(f"drif: {cfg.name} seed {cfg.seed} failed ({type(e).__name__}: {e}); see {out}/error.txt", file=sys.stderr)
    return None


if __name__ == "__main__":
    main()
