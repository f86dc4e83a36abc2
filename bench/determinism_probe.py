"""Is stage-2 training bit-reproducible on this CPU, alone and under load?

Trains the first ``--steps`` stage-2 steps of a variant (the real ``drif.train.train_stage``,
from the real stage-1 checkpoint, on the real label cache of the default scale) several times
in fresh processes, and prints for each repeat the first step whose losses, gradients or
updated parameters differ from the first repeat's. ``--busy N`` runs N busy-looping processes beside every repeat after the
first, the way a run shares the machine with the test suite or a second job.

    python bench/determinism_probe.py --ablation absolute --steps 300 --repeats 3 --busy 2

A differing repeat names the records that differ at its first differing step: the losses, each
parameter's gradient (``grad.<name>``) and each parameter after the optimizer step
(``after.<name>``). That is how the first-``sqrt`` effect that ``drif.train.warm_up_cpu_math``
absorbs was found: loss and gradients equal, ``after.enc.body.0.0.weight`` different, at step 0.

Needs a finished default-scale run of that variant's inputs (its label cache and stage-1
checkpoint under ``cache/``); it names what is missing otherwise.
"""
import argparse
import hashlib
import json
import os
import signal
import subprocess
import sys
import tempfile

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path[:0] = [os.path.join(ROOT, "src")]
import drif  # noqa: E402,F401  (first: it pins numpy's kernels, here and in the children)


def child(ablation: str, steps: int, dst: str, seed: int) -> None:
    """One training in this process; writes one record per step to ``dst``."""
    import torch
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf
    import drif.train as T
    from drif.dataset import CachedFrames
    from drif.pipeline import artifacts, build_model, split
    from drif.run import CONF_DIR
    with initialize_config_dir(config_dir=os.path.abspath(CONF_DIR), version_base="1.3"):
        cfg = compose(config_name="config", overrides=[f"+ablation={ablation}", f"seed={seed}"])
    os.chdir(ROOT)                                        # paths.cache is relative to the project root
    art = artifacts(cfg)
    lab, s1, paths = art["labels"], os.path.join(art["stage1"], "final.pt"), art.get("paths")
    for need in (os.path.join(lab, "index.json"), s1) + ((os.path.join(paths, "index.json"),) if paths else ()):
        if not os.path.exists(need):
            sys.exit(f"determinism_probe: {need} is missing; run `python -m drif.run +ablation={ablation} "
                     f"seed={seed}` once to build it")
    frames = CachedFrames(lab)
    tr, va = split(frames.meta["routes"], float(cfg.data.val_fraction))
    bs = int(cfg.train.stage2.batch_size)
    train_data, val_data = CachedFrames(lab, tr[: steps * bs], path=paths), CachedFrames(lab, va[:bs], path=paths)
    log = []
    losses = T.compute_losses

    def spy(*a, **k):
        out = losses(*a, **k)
        log.append({"loss": {n: float(v.detach()).hex() for n, v in out.items()}})
        return out

    step = torch.amp.GradScaler.step

    def hashed_step(self, opt, *a, **k):
        for n, p in model.named_parameters():         # per tensor, so a difference names its layer
            if p.grad is not None:
                log[-1][f"grad.{n}"] = hashlib.sha1(p.grad.numpy().tobytes()).hexdigest()[:10]
        out = step(self, opt, *a, **k)
        for n, p in model.named_parameters():
            log[-1][f"after.{n}"] = hashlib.sha1(p.detach().numpy().tobytes()).hexdigest()[:10]
        return out

    T.compute_losses, torch.amp.GradScaler.step = spy, hashed_step
    model, mc = build_model(cfg, frames.meta["bev_channels"])
    opt = OmegaConf.to_container(cfg.train.stage2, resolve=True)
    opt["epochs"] = 1
    with tempfile.TemporaryDirectory() as out:
        T.train_stage(2, model, train_data, val_data, frames.grid, mc["heads"], opt,
                      OmegaConf.to_container(cfg.train.loss_weights, resolve=True), out, {"probe": ablation},
                      s1, bool(cfg.train.stage2_aux), seed, "cpu", False)
    with open(dst, "w") as f:
        json.dump(log, f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ablation", default="absolute")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--busy", type=int, default=2, help="busy processes beside every repeat after the first")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        return child(a.ablation, a.steps, a.child, a.seed)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))   # so `finally` stops the busy processes
    tmp = tempfile.TemporaryDirectory()
    logs = []
    for r in range(a.repeats):
        busy = [] if r == 0 else [subprocess.Popen([sys.executable, "-c", "while 1: pass"]) for _ in range(a.busy)]
        dst = os.path.join(tmp.name, f"repeat_{r}.json")
        try:
            res = subprocess.run([sys.executable, __file__, "--ablation", a.ablation, "--steps", str(a.steps),
                                  "--seed", str(a.seed), "--child", dst], stderr=subprocess.PIPE, text=True)
        finally:
            for p in busy:
                p.kill()
        if res.returncode:                     # the child's stderr is library warnings but for its last line
            sys.exit(res.stderr.strip().splitlines()[-1] if res.stderr.strip() else f"repeat {r} failed")
        with open(dst) as f:
            logs.append(json.load(f))
        if r == 0:
            print(f"{a.ablation} seed {a.seed}: repeat 0 alone, {len(logs[0])} steps (the reference)")
            continue
        diff = [k for k, (x, y) in enumerate(zip(logs[0], logs[r])) if x != y]
        if diff:
            x, y = logs[0][diff[0]], logs[r][diff[0]]
            what = [k for k in x if x[k] != y.get(k)]
            where = (f"first differs at step {diff[0]} ({len(diff)} of {len(logs[0])} steps differ); there "
                     f"{len(what)} of {len(x)} records differ: {', '.join(what[:12])}")
        else:
            where = f"identical for all {len(logs[0])} steps"
        print(f"{a.ablation} seed {a.seed}: repeat {r} beside {a.busy} busy processes: {where}")


if __name__ == "__main__":
    main()
