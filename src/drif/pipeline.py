"""The learned-variant pipeline: collect -> label -> stage 1 -> stage 2, every artifact cached
by content, then an agent factory for closed-loop evaluation.

* dataset: ``<cache>/datasets/<hash of the collection config>``
* labels:  ``<cache>/labels/<hash of dataset id + frame config (grid, frames, risk sources)>``
* paths:   ``<cache>/paths/<hash of dataset id + path config>`` -- TF++'s path checkpoints,
  only when the plan head has them (``model.heads.plan.path``)
* stage 1: ``<cache>/stage1/<hash of the stage-1-relevant config>`` -- dataset, grid, frames,
  encoder, aux head, stage-1 schedule, seed; *not* risk sources, supervision or stage2_aux,
  so every ablation with the same input and encoder shares one stage-1 checkpoint (as the
  paper's ablations do). Built under a file lock, so concurrent jobs build it once.
* stage 2: ``<run folder>/checkpoints/`` with its config; the same command after a crash
  resumes it; a changed config is refused.
"""
from __future__ import annotations

import copy
import dataclasses
import json
import os
import time

import numpy as np
from filelock import FileLock
from omegaconf import OmegaConf

from drif.config import ABSENT_AT
from drif.train import config_digest

VERSION = 2
FULL_RES = ABSENT_AT["model.dense_stride"]      # the dense heads' stride keys leave out


def _log(msg: str) -> None:
    print(f"[drif] {msg}", flush=True)


def build_once(target: str, done: str, build) -> bool:
    """Run ``build()`` unless ``done`` exists, under a file lock on ``target``: concurrent jobs
    that need the same artifact build it once (the others wait, then reuse). Returns True if
    it was reused. ``build`` must write its outputs atomically (temporary path, then rename)."""
    os.makedirs(os.path.dirname(os.path.abspath(target)), exist_ok=True)
    with FileLock(target + ".lock"):
        if os.path.exists(done):
            return True
        build()
        return False


def frame_config(cfg):
    from drif.dataset import FrameConfig
    from drif.risk import RiskConfig
    from drif.sensor import GridConfig, SensorConfig
    g = OmegaConf.to_container(cfg.data.grid, resolve=True)
    return FrameConfig(grid=GridConfig(**g), sensor=SensorConfig(frames=int(cfg.data.frames)),
                       risk=RiskConfig(sources=tuple(cfg.data.risk_sources), extent=(g["x_min"], g["x_max"], g["y_min"], g["y_max"])),
                       waypoint_dt=float(cfg.data.waypoint_dt), seed=0)


def stage1_key(cfg, dataset_id: str) -> dict:
    from drif.config import without_absent
    c = without_absent(OmegaConf.to_container(cfg, resolve=True))   # e.g. aux.hidden at 32: older keys hold
    key = {"version": VERSION, "dataset": dataset_id, "grid": c["data"]["grid"], "frames": c["data"]["frames"],
           "encoder": c["model"]["encoder"], "aux": c["model"]["heads"]["aux"], "stage1": c["train"]["stage1"],
           "seed": c["seed"], "loss_weights_aux": c["train"]["loss_weights"].get("aux", 1.0)}
    if c["model"].get("blind"):                    # absent when unset: older stage-1 keys stay valid
        key["blind"] = sorted(c["model"]["blind"])
    if "dense_stride" in c["model"]:               # without_absent dropped it at full resolution
        key["dense_stride"] = c["model"]["dense_stride"]
    return key


def split(n_routes_frames: list[int], val_fraction: float) -> tuple[np.ndarray, np.ndarray]:
    """Split frames by route: the last ``val_fraction`` of the routes are held out."""
    starts = np.concatenate([[0], np.cumsum(n_routes_frames)])
    n_val = max(1, int(round(len(n_routes_frames) * val_fraction))) if len(n_routes_frames) > 1 else 0
    cut = len(n_routes_frames) - n_val
    return np.arange(starts[cut]), np.arange(starts[cut], starts[-1])


def build_model(cfg, in_ch: int, ego_dim: int = 11, stage: int = 2):
    """The model for ``cfg``, initialised from ``cfg.seed`` (so runs are reproducible).

    ``stage=1`` builds the stage-1 model: the encoder and the aux head only, so the shared
    stage-1 checkpoint holds nothing that depends on which variant happened to build it."""
    import torch
    from drif.model import DRiFModel
    c = OmegaConf.to_container(cfg.model, resolve=True)
    if stage == 1:
        c["heads"] = {"aux": c["heads"]["aux"]}
    torch.manual_seed(int(cfg.seed))
    return DRiFModel(in_ch, ego_dim, c["encoder"], c["heads"], blind=c.get("blind"),
                     dense_stride=c.get("dense_stride", FULL_RES)), c


def artifacts(cfg) -> dict:
    """Where ``cfg``'s content-addressed training artifacts live (built or not): the collection
    config and dataset folder, the frame config and label-cache folder, the stage-1 key and folder."""
    from drif.collect import CollectConfig, PerturbConfig, dataset_id
    from drif.dataset import cache_id
    cache = cfg.paths.cache
    pert = None if cfg.data.perturb is None else PerturbConfig(**OmegaConf.to_container(cfg.data.perturb, resolve=True))
    ccfg = CollectConfig(n_routes=int(cfg.data.train_routes), stride=int(cfg.data.stride), workers=int(cfg.data.workers),
                         perturb=pert)
    did = dataset_id(ccfg)
    dataset = os.path.join(cache, "datasets", did)
    fcfg = frame_config(cfg)
    key = stage1_key(cfg, did)
    out = {"collect": ccfg, "dataset_id": did, "dataset": dataset, "frame": fcfg,
           "labels": os.path.join(cache, "labels", cache_id(dataset, fcfg)),
           "stage1_key": key, "stage1": os.path.join(cache, "stage1", config_digest(key))}
    if cfg.model.heads.plan.get("path") is not None:
        from drif.dataset import PathConfig, path_cache_id
        out["path_cfg"] = PathConfig(**OmegaConf.to_container(cfg.model.heads.plan.path, resolve=True))
        out["paths"] = os.path.join(cache, "paths", path_cache_id(dataset, out["path_cfg"]))
    return out


def prepare(cfg, run_dir: str, progress: bool = True) -> dict:
    """Make sure every training artifact exists; returns paths and wall times per stage."""
    from drif.collect import collect
    from drif.dataset import CachedFrames, build_label_cache, build_path_cache
    from drif.train import train_stage
    art = artifacts(cfg)
    times = {}
    # ---- data
    t = time.time()
    ccfg, did, ds_root = art["collect"], art["dataset_id"], art["dataset"]
    reused = build_once(ds_root, os.path.join(ds_root, "manifest.json"),
                        lambda: collect(ccfg, os.path.dirname(ds_root), progress))
    _log(f"dataset {did}: {'reused' if reused else 'collected'}")
    times["collect"] = round(time.time() - t, 1)
    reused_stages = ["collect"] if reused else []
    # ---- labels
    t = time.time()
    fcfg, lab_dir = art["frame"], art["labels"]
    lab_root = os.path.dirname(lab_dir)
    os.makedirs(lab_root, exist_ok=True)
    reused = build_once(lab_dir, os.path.join(lab_dir, "index.json"),
                        lambda: build_label_cache(ds_root, fcfg, lab_root, int(cfg.data.workers), progress))
    _log(f"labels {os.path.basename(lab_dir)}: {'reused' if reused else 'built'}")
    times["label"] = round(time.time() - t, 1)
    reused_stages += ["label"] if reused else []
    path_dir = art.get("paths")
    if path_dir is not None:                       # path checkpoints: poses only, seconds
        reused = build_once(path_dir, os.path.join(path_dir, "index.json"),
                            lambda: build_path_cache(ds_root, art["path_cfg"], os.path.dirname(path_dir)))
        _log(f"path checkpoints {os.path.basename(path_dir)}: {'reused' if reused else 'built'}")
        times["label"] = round(time.time() - t, 1)
    frames = CachedFrames(lab_dir)
    tr_idx, va_idx = split(frames.meta["routes"], float(cfg.data.val_fraction))
    in_ch = frames.meta["bev_channels"]
    lw = OmegaConf.to_container(cfg.train.loss_weights, resolve=True)
    # ---- stage 1 (shared, content-addressed)
    t = time.time()
    key, s1 = art["stage1_key"], art["stage1"]
    s1_final = os.path.join(s1, "final.pt")
    def train1():
        model, mc = build_model(cfg, in_ch, stage=1)
        init = "resume" if os.path.exists(os.path.join(s1, "last.pt")) else "scratch"
        _log(f"stage 1 {os.path.basename(s1)}: training ({'resuming' if init == 'resume' else 'from scratch'})")
        train_stage(1, model, CachedFrames(lab_dir, tr_idx), CachedFrames(lab_dir, va_idx), frames.grid, mc["heads"],
                    OmegaConf.to_container(cfg.train.stage1, resolve=True), lw, s1, _meta(cfg, in_ch, mc, key), init,
                    False, int(cfg.seed), cfg.train.device, progress)
    if build_once(s1, s1_final, train1):
        _log(f"stage 1 {os.path.basename(s1)}: reused")
        reused_stages.append("stage1")
    times["stage1"] = round(time.time() - t, 1)
    # ---- stage 2 (this run)
    t = time.time()
    s2 = os.path.join(run_dir, "checkpoints")
    s2_final = os.path.join(s2, "final.pt")
    model, mc = build_model(cfg, in_ch)
    meta = _meta(cfg, in_ch, mc, {"stage1": config_digest(key), "labels": os.path.basename(lab_dir),
                                  "run": _model_key(cfg),
                                  "train": _train_key(cfg)})
    if os.path.exists(s2_final) and _same_digest(s2, meta):
        _log("stage 2: reused")
        reused_stages.append("stage2")
    else:
        init = str(cfg.train.init_from)
        if os.path.exists(os.path.join(s2, "last.pt")) and init != "scratch":
            init = "resume"                        # the same command continues a crashed run
        elif init == "stage1":
            init = s1_final
        _log(f"stage 2: training (init_from={'resume' if init == 'resume' else os.path.basename(str(init))})")
        aux2 = bool(cfg.train.stage2_aux)                # without its aux losses stage 2 skips the aux targets
        train_stage(2, model, CachedFrames(lab_dir, tr_idx, aux=aux2, path=path_dir),
                    CachedFrames(lab_dir, va_idx, aux=aux2, path=path_dir), frames.grid, mc["heads"],
                    OmegaConf.to_container(cfg.train.stage2, resolve=True), lw, s2, meta, init,
                    aux2, int(cfg.seed), cfg.train.device, progress,
                    augment=OmegaConf.to_container(cfg.train.augment, resolve=True) if cfg.train.augment is not None else None)
    times["stage2"] = round(time.time() - t, 1)
    return {"dataset": ds_root, "labels": lab_dir, "paths": path_dir, "stage1": s1, "stage2": s2, "ckpt": s2_final,
            "reused_stages": reused_stages,
            "wall_time_s": times, "val": _val_metrics(s2_final)}


def _model_key(cfg) -> dict:
    """The model config stage 2 depends on; an unset ``blind``, a full-resolution
    ``dense_stride`` and 32-channel dense heads are left out (older digests hold)."""
    from drif.config import without_absent
    return without_absent({"model": OmegaConf.to_container(cfg.model, resolve=True)})["model"]


def _train_key(cfg) -> dict:
    """The training settings stage 2 depends on; an absent ``augment`` block is left out, so the
    checkpoints trained before the block existed keep their digest."""
    from drif.config import without_absent
    return without_absent({"train": OmegaConf.to_container(cfg.train, resolve=True)})["train"]


def _meta(cfg, in_ch, mc, key) -> dict:
    g = OmegaConf.to_container(cfg.data.grid, resolve=True)
    from drif.config import without_absent
    m = without_absent({"model": copy.deepcopy(mc)})["model"]   # keys at their "as before" value left out
    meta = {"in_ch": in_ch, "ego_dim": 11, "encoder": m["encoder"], "heads": m["heads"], "grid": g,
            "frames": int(cfg.data.frames), "stride": int(cfg.data.stride), "seed": int(cfg.seed), "key": key}
    if m.get("blind"):
        meta["blind"] = sorted(m["blind"])
    if "dense_stride" in m:
        meta["dense_stride"] = m["dense_stride"]
    return meta


def _same_digest(folder: str, meta: dict) -> bool:
    p = os.path.join(folder, "config.json")
    if not os.path.exists(p):
        return False
    with open(p) as f:
        return json.load(f)["digest"] == config_digest(meta)


def _val_metrics(ckpt: str) -> dict:
    import torch
    return torch.load(ckpt, map_location="cpu", weights_only=False).get("metrics", {})
