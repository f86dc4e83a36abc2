"""Two-stage training (nanoGPT style: one file, top to bottom).

    stage 1:  L = lambda_aux L_aux                                   (auxiliary perception)
    stage 2:  L = L_plan + lambda_map L_map + lambda_risk L_risk     (+ lambda_aux L_aux if stage2_aux)

``init_from``: ``scratch`` (fresh weights), ``stage1`` (stage 2 warm-starts from the cached
stage-1 checkpoint), ``resume`` (continue this run's own checkpoint; refused if the config
changed), or a path to a checkpoint to warm-start from. A checkpoint is written after every
epoch into a folder that also holds the config; resuming replays the data order and RNG
state, so on CPU a resumed run ends with the same weights as an uninterrupted one.
The learning rate follows a cosine decay, stepped once an epoch or, with ``schedule: step``,
once a batch (``SCHEDULES``). With ``ema`` set, the weights a stage validates and ends with
(``final.pt``) are an exponential moving average of the trained ones, updated every batch
(parameters and BatchNorm statistics alike) with the decay ``min(ema, (1 + n) / (10 + n))`` at
the n-th update, so the starting weights (a new head's random ones) fade out within the first
batches instead of keeping ``ema ** n`` of the average; the checkpoints hold both, so a resumed run
continues the average. Device: CUDA if available (mixed precision there), else CPU. Under ``torchrun`` it trains
data-parallel (DistributedDataParallel).
"""
from __future__ import annotations

import copy
import csv
import hashlib
import json
import os
import time

import numpy as np
import torch
from tqdm import tqdm

from drif.augment import AugmentConfig, augment_frame
from drif.losses import compute_losses, sample_map


#: The cosine decay of the learning rate, from ``lr`` to 0 over the stage: stepped once an epoch
#: ("epoch", the committed runs: epoch e of E trains at lr (1 + cos(pi e / E)) / 2) or once a batch
#: ("step": it reaches 0 at the last batch).
SCHEDULES = ("epoch", "step")


# ------------------------------------------------------------------------------- helpers
def to_torch(batch: list[dict], device) -> dict:
    def stack(xs):
        if isinstance(xs[0], dict):
            return {k: stack([x[k] for x in xs]) for k in xs[0]}
        return torch.as_tensor(np.stack(xs)).to(device, non_blocking=True)
    return stack(batch)


def config_digest(d: dict) -> str:
    return hashlib.sha1(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:12]


def pick_device(kind: str = "auto") -> torch.device:
    if kind == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(kind)


def dist_info() -> tuple[int, int, int]:
    """(rank, world size, local rank) under torchrun; (0, 1, 0) otherwise."""
    ws = int(os.environ.get("WORLD_SIZE", "1"))
    return int(os.environ.get("RANK", "0")), ws, int(os.environ.get("LOCAL_RANK", "0"))


def _save(obj, path):
    tmp = f"{path}.tmp"
    torch.save(obj, tmp)
    os.replace(tmp, path)


def warm_up_cpu_math() -> None:
    """Call the CPU math kernels the optimizer uses once, on throwaway tensors, before training.

    On this project's CPU build (torch 2.13, MKL VML), the first ``torch.sqrt`` of a training
    process now and then (7 of 68 probe processes with the cores busy) returns other values
    than every later call on the same input; why is not known. AdamW's first step then differs, and the whole run diverges
    from an identical rerun (``bench/determinism_probe.py`` measures it). Taking that first
    call here leaves every real step on the normal path; it changes no result of a run that was
    not hit."""
    x = torch.linspace(1e-12, 1.0, 4096)
    for _ in range(2):
        y = x.sqrt() / 0.5
        y.add_(1e-8)
        x.clone().addcdiv_(x, y, value=-1e-3).lerp_(x, 0.1).addcmul_(x, x, value=1e-3)


class MovingAverage:
    """An exponential moving average of a model's weights, in a copy of the model (``.model``):
    ``update(step)`` after each optimiser step, ``step`` the number of updates before it. Warmed up:
    update n = step + 1 keeps at most (1 + n) / (10 + n) of the average, then ``decay``; integer
    tensors (BatchNorm's batch counts) are copied. ``state``: a saved average to continue."""

    def __init__(self, model, decay: float, state: dict | None = None):
        if not 0.0 < float(decay) < 1.0:
            raise ValueError(f"ema={decay}: a moving average's decay lies between 0 and 1, or None")
        self.decay = float(decay)
        self.model = copy.deepcopy(model)
        if state is not None:
            self.model.load_state_dict(state)
        pairs = list(zip(self.model.state_dict().values(), model.state_dict().values()))   # views, updated in place
        self._avg, self._live = ([p[k] for p in pairs if p[1].is_floating_point()] for k in (0, 1))
        self._counts = [p for p in pairs if not p[1].is_floating_point()]

    def update(self, step: int) -> None:
        d = min(self.decay, (2.0 + step) / (11.0 + step))
        with torch.no_grad():
            torch._foreach_lerp_(self._avg, self._live, 1.0 - d)
            for a, t in self._counts:
                a.copy_(t)


# ------------------------------------------------------------------------------ metrics
def stage_outputs(heads: set, stage: int, stage2_aux: bool) -> set:
    """The heads a stage trains (and computes): aux in stage 1; the rest, plus aux if
    ``stage2_aux``, in stage 2."""
    if stage == 1:
        return {"aux"} & set(heads)
    return set(heads) - ({"aux"} if not stage2_aux else set())


@torch.no_grad()
def evaluate_model(model, data, grid, batch_size: int, device, heads: set) -> dict:
    """Validation: waypoint ADE/FDE, static-map mIoU, risk pair-ordering accuracy, detection F1."""
    model.eval()
    ade = fde = n = 0.0
    inter = union = None
    pair_ok = pair_n = 0.0
    tp = fp = fn = 0.0
    path_err = path_n = 0.0
    for k in range(0, len(data), batch_size):
        b = to_torch([data[i] for i in range(k, min(k + batch_size, len(data)))], device)
        out = model(b["bev"], b["ego"], outputs=heads)
        if "waypoints" in out:
            d = (out["waypoints"] - b["waypoints"]).norm(dim=-1)
            v = b["waypoints_valid"]
            ade += float((d * v).sum() / v.sum().clamp(min=1) * len(d))
            fde += float(d[:, -1].sum())
            n += len(d)
        if "path" in out:
            d = (out["path"] - b["path"]).norm(dim=-1)
            v = b["path_valid"]
            path_err += float((d * v).sum())
            path_n += float(v.sum())
        if "static" in out:
            kcls = out["static"].shape[1]
            pred = out["static"].argmax(1)
            i_ = torch.stack([((pred == c) & (b["static"] == c)).sum() for c in range(kcls)]).float()
            u_ = torch.stack([((pred == c) | (b["static"] == c)).sum() for c in range(kcls)]).float()
            inter = i_ if inter is None else inter + i_
            union = u_ if union is None else union + u_
        if "risk" in out:
            r = sample_map(out["risk"], b["risk_points"], grid)
            ri = torch.gather(r, 1, b["risk_pairs"][..., 0])
            rj = torch.gather(r, 1, b["risk_pairs"][..., 1])
            y = b["risk_labels"]
            m = y != 0
            pair_ok += float(((torch.sign(ri - rj) == y) & m).sum())
            pair_n += float(m.sum())
        if "aux" in out:
            hp = out["aux"]["heatmap"].sigmoid()
            peak = (hp > 0.5) & (hp == torch.nn.functional.max_pool2d(hp[:, None], 3, 1, 1)[:, 0])
            gt = b["aux"]["heatmap"] >= 0.99
            near = torch.nn.functional.max_pool2d(gt[:, None].float(), 3, 1, 1)[:, 0] > 0
            tp += float((peak & near).sum())
            fp += float((peak & ~near).sum())
            fn += float((gt & ~(torch.nn.functional.max_pool2d(peak[:, None].float(), 3, 1, 1)[:, 0] > 0)).sum())
    model.train()
    res = {"ADE": ade / n, "FDE": fde / n} if n else {}
    if path_n:
        res["path_ADE"] = path_err / path_n
    if inter is not None:
        res["mIoU"] = float((inter / union.clamp(min=1)).mean())
    if pair_n:
        res["pair_acc"] = pair_ok / pair_n
    if "aux" in heads:
        res["det_F1"] = 2 * tp / max(2 * tp + fp + fn, 1.0)
    return res


# ------------------------------------------------------------------------------ training
def train_stage(stage: int, model, train_data, val_data, grid, heads_cfg: dict, opt_cfg: dict,
                loss_weights: dict, out_dir: str, run_config: dict, init_from: str = "scratch",
                stage2_aux: bool = False, seed: int = 0, device="auto", progress: bool = True,
                log_every: int = 20, augment: dict | None = None) -> dict:
    """Train one stage into ``out_dir`` (checkpoints, config.json, metrics.csv, TensorBoard).

    Returns the final validation metrics. ``run_config`` is saved beside the weights and
    compared on resume. ``augment`` (stage 2 only): :class:`drif.augment.AugmentConfig` fields;
    each training frame's draw is a function of (seed, epoch, frame index), never of the batch."""
    from torch.utils.tensorboard import SummaryWriter
    rank, world, local = dist_info()
    dev = pick_device(device)
    if world > 1:
        import torch.distributed as dist
        if not dist.is_initialized():
            dist.init_process_group("nccl" if dev.type == "cuda" else "gloo")
        if dev.type == "cuda":
            dev = torch.device("cuda", local)
    os.makedirs(out_dir, exist_ok=True)
    cfg_path = os.path.join(out_dir, "config.json")
    last = os.path.join(out_dir, "last.pt")
    digest = config_digest(run_config)
    torch.manual_seed(seed)
    if dev.type == "cpu":
        warm_up_cpu_math()
    model.to(dev)
    opt = torch.optim.AdamW(model.parameters(), lr=opt_cfg["lr"], weight_decay=opt_cfg.get("weight_decay", 0.01))
    epochs = int(opt_cfg["epochs"])
    bs = int(opt_cfg["batch_size"])
    per_rank = (len(train_data) - len(train_data) % world) // world if world > 1 else len(train_data)
    steps_per_epoch = (per_rank + bs - 1) // bs
    schedule = opt_cfg.get("schedule", "epoch")
    if schedule not in SCHEDULES:
        raise ValueError(f"schedule={schedule!r}: use one of {', '.join(SCHEDULES)}")
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(
        opt, T_max=max(epochs if schedule == "epoch" else epochs * steps_per_epoch, 1))
    start_epoch = 0
    resumed = None
    if init_from == "resume":
        if not os.path.exists(last):
            raise FileNotFoundError(f"init_from=resume but {last} does not exist; use init_from=scratch")
        with open(cfg_path) as f:
            saved = json.load(f)
        if saved["digest"] != digest:
            raise ValueError(f"refusing to resume {out_dir}: its config differs from this run's "
                             f"(saved {saved['digest']}, now {digest}); use a new output folder or init_from=scratch")
        ck = torch.load(last, map_location=dev, weights_only=False)
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["opt"])
        sched.load_state_dict(ck["sched"])
        start_epoch = ck["epoch"] + 1
        torch.set_rng_state(ck["rng"])
        resumed = ck
    elif init_from not in ("scratch",):
        if not os.path.exists(init_from):
            raise FileNotFoundError(f"checkpoint {init_from} not found (init_from expects scratch | stage1 | resume | <path>)")
        ck = torch.load(init_from, map_location=dev, weights_only=False)
        missing, unexpected = model.load_state_dict(ck["model"], strict=False)
    average = None if opt_cfg.get("ema") is None else \
        MovingAverage(model, opt_cfg["ema"], None if resumed is None else resumed["ema"])
    validated = model if average is None else average.model
    if rank == 0:
        tmp = cfg_path + ".tmp"
        with open(tmp, "w") as f:
            json.dump({"digest": digest, "config": run_config, "stage": stage}, f, indent=1, default=str)
        os.replace(tmp, cfg_path)
    net = model
    if world > 1:
        net = torch.nn.parallel.DistributedDataParallel(model, device_ids=[local] if dev.type == "cuda" else None,
                                                        find_unused_parameters=True)   # heads idle in a stage
    trained = stage_outputs(model.heads, stage, stage2_aux)
    aug = AugmentConfig(**augment) if (augment and stage == 2) else None
    amp = dev.type == "cuda"
    scaler = torch.amp.GradScaler("cuda", enabled=amp)
    writer = SummaryWriter(os.path.join(out_dir, "tb")) if rank == 0 else None
    csv_path = os.path.join(out_dir, "metrics.csv")
    metrics = {}
    step = start_epoch * steps_per_epoch
    for epoch in range(start_epoch, epochs):
        g = np.random.default_rng([seed, stage, epoch])            # the data order is a function of the epoch
        order = g.permutation(len(train_data))
        if world > 1:                                              # equal shares: DDP needs the same step count
            order = order[: len(order) - len(order) % world][rank::world]
        bar = tqdm(range(0, len(order), bs), desc=f"stage {stage} epoch {epoch + 1}/{epochs}",
                   disable=not progress or rank != 0, unit="batch")
        for k in bar:
            items = [train_data[int(i)] for i in order[k:k + bs]]
            if aug is not None:
                items = [augment_frame(x, grid, np.random.default_rng([seed, stage, epoch, int(i), 77]), aug, stage2_aux)
                         for x, i in zip(items, order[k:k + bs])]
            b = to_torch(items, dev)
            with torch.autocast(dev.type, dtype=torch.float16, enabled=amp):
                out = net(b["bev"], b["ego"], outputs=trained)
                losses = compute_losses(out, b, heads_cfg, grid, stage, stage2_aux)
                loss = sum(loss_weights.get(name, 1.0) * v for name, v in losses.items())
            opt.zero_grad(set_to_none=True)
            scaler.scale(loss).backward()
            scaler.step(opt)
            scaler.update()
            if schedule == "step":
                sched.step()
            if average is not None:
                average.update(step)
            step += 1
            if rank == 0:
                bar.set_postfix({n: f"{float(v.detach()):.3f}" for n, v in losses.items()})
                if step % log_every == 0:
                    for n, v in losses.items():
                        writer.add_scalar(f"stage{stage}/loss_{n}", float(v.detach()), step)
                    writer.add_scalar(f"stage{stage}/lr", opt.param_groups[0]["lr"], step)
        if schedule == "epoch":
            sched.step()
        if rank == 0:
            metrics = evaluate_model(validated, val_data, grid, bs, dev, trained) if len(val_data) else {}
            row = {"epoch": epoch + 1, "step": step, **{f"loss_{n}": float(v.detach()) for n, v in losses.items()}, **metrics}
            new = not os.path.exists(csv_path) or epoch == 0
            with open(csv_path, "w" if epoch == 0 else "a", newline="") as f:
                w = csv.DictWriter(f, fieldnames=list(row))
                if new:
                    w.writeheader()
                w.writerow(row)
            for n, v in metrics.items():
                writer.add_scalar(f"stage{stage}/val_{n}", v, epoch + 1)
            state = {"model": model.state_dict(), "opt": opt.state_dict(), "sched": sched.state_dict(),
                     "epoch": epoch, "rng": torch.get_rng_state(), "metrics": metrics, "digest": digest}
            if average is not None:
                state["ema"] = average.model.state_dict()
            _save(state, os.path.join(out_dir, f"epoch_{epoch + 1:03d}.pt"))
            _save(state, last)
    if writer:
        writer.close()
    if rank == 0:
        ck = torch.load(last, map_location="cpu", weights_only=False)
        _save({"model": ck.get("ema", ck["model"]), "metrics": ck.get("metrics", {}), "digest": digest, "stage": stage},
              os.path.join(out_dir, "final.pt"))
    return metrics
