"""Training throughput with the real data loader (label cache) against in-memory synthetic
batches of the same shape, and model inference time per closed-loop step.

    python bench/bench_train.py --labels cache/labels/<id>     # a built label cache
    python bench/bench_train.py                                 # builds a small one first (smoke data)

Prints samples/s for both and their ratio (target: loader/synthetic >= 0.9), the stage-2 rate
of each model variant (``--variants``: config overrides; by default the default model, the dense
heads at half resolution, and static and risk heads 32 channels wide, as before the default
recipe thinned them to 16), and the median ms per
closed-loop inference step (batch 1, CPU, one thread as in the evaluation workers), and the
time of one update of a moving average of the weights (``train.stage2.ema``, once a step) against
a training step's.
"""
import argparse
import os
import statistics
import sys
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path[:0] = [os.path.join(ROOT, "src"), os.path.join(ROOT, "tests")]
import drif  # noqa: E402,F401  (first: it pins numpy's CPU kernels)
import numpy as np  # noqa: E402
import torch  # noqa: E402

from drif.dataset import CachedFrames  # noqa: E402
from drif.losses import compute_losses  # noqa: E402
from drif.train import MovingAverage, to_torch  # noqa: E402


def _config(frames, overrides: str = ""):
    """The default ``drif`` config with ``overrides`` (space-separated, e.g. ``scale.dense_stride=2``)."""
    from hydra import compose, initialize_config_dir
    from drif.run import CONF_DIR  # noqa: F401  (registers the config schema)
    with initialize_config_dir(config_dir=os.path.abspath(os.path.join(ROOT, "conf")), version_base="1.3"):
        return compose(config_name="config", overrides=["+ablation=drif", f"data.frames={frames}"] + overrides.split())


def _model(frames, in_ch, overrides: str = ""):
    from drif.pipeline import build_model
    return build_model(_config(frames, overrides), in_ch)


def _path_cache(labels: str, frames: int):
    """The path checkpoints of the label cache's dataset, as the default model's plan head is
    trained on them (built if missing: poses only, seconds); None for a model without them."""
    import json
    from omegaconf import OmegaConf
    from drif.dataset import PathConfig, build_path_cache
    path = _config(frames).model.heads.plan.get("path")
    if path is None:
        return None
    with open(os.path.join(labels, "index.json")) as f:
        dataset = json.load(f)["dataset"]
    return build_path_cache(dataset, PathConfig(**OmegaConf.to_container(path, resolve=True)), "cache/paths")


def rate(model, heads, grid, get_batch, n_batches):
    opt = torch.optim.AdamW(model.parameters(), 3e-4)
    t = time.perf_counter()
    n = 0
    for k in range(n_batches):
        b = get_batch(k)
        out = model(b["bev"], b["ego"], outputs={"plan", "static", "risk"})
        loss = sum(compute_losses(out, b, heads, grid, 2, False).values())
        opt.zero_grad()
        loss.backward()
        opt.step()
        n += len(b["ego"])
    return n / (time.perf_counter() - t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--labels")
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--batches", type=int, default=30)
    ap.add_argument("--variants", nargs="+", default=["", "scale.dense_stride=2",
                                                      "model.heads.static.hidden=32 model.heads.risk.hidden=32"],
                    help="model variants to time, each a string of config overrides ('' = the default model, "
                         "which the loader check uses)")
    a = ap.parse_args()
    torch.set_num_threads(2)
    if a.labels is None:
        from drif.collect import CollectConfig, collect, dataset_id
        from drif.dataset import FrameConfig, build_label_cache
        from drif.sensor import GridConfig
        cfg = CollectConfig(n_routes=4, stride=2)
        collect(cfg, "cache/datasets", progress=False)
        a.labels = build_label_cache(os.path.join("cache/datasets", dataset_id(cfg)), FrameConfig(grid=GridConfig(res=1.0)),
                                     "cache/labels", progress=False)
    probe = CachedFrames(a.labels)
    data = CachedFrames(a.labels, path=_path_cache(a.labels, probe.c - 6))
    in_ch = data.c
    models = {v: _model(in_ch - 6, in_ch, v) for v in a.variants}
    model, mc = models[a.variants[0]]
    rng = np.random.default_rng(0)
    order = rng.permutation(len(data))

    def real(k):
        idx = order[(k * a.batch) % len(data):][:a.batch]
        return to_torch([data[int(i)] for i in idx], "cpu")
    fixed = [real(k) for k in range(3)]
    synth = [{kk: (torch.rand_like(v) if v.is_floating_point() else v) if isinstance(v, torch.Tensor) else v
              for kk, v in b.items()} for b in fixed]

    def syn(k):
        return synth[k % len(synth)]
    rate(model, mc["heads"], data.grid, syn, 3)                  # warm-up
    r_syn = statistics.median(rate(model, mc["heads"], data.grid, syn, a.batches) for _ in range(3))
    r_real = statistics.median(rate(model, mc["heads"], data.grid, real, a.batches) for _ in range(3))
    print(f"training samples/s ({a.variants[0] or 'default model'}): loader {r_real:.0f}, in-memory synthetic {r_syn:.0f}, "
          f"ratio {r_real / r_syn:.2f} (target >= 0.9)")
    rates = {}
    for v, (m, c) in models.items():                          # each variant on the same batches
        rate(m, c["heads"], data.grid, syn, 3)
        rates[v] = statistics.median(rate(m, c["heads"], data.grid, syn, a.batches) for _ in range(3))
    base = rates[a.variants[0]]
    print("stage-2 step, synthetic samples/s by model variant (ratio to the first):")
    for v, r in rates.items():
        print(f"  {r:6.0f}  {r / base:5.2f}x  {v or 'default model'}")
    average = MovingAverage(model, 0.998)                     # train.stage2.ema: one update per step
    ts = []
    for k in range(200):
        t = time.perf_counter()
        average.update(100 + k)
        ts.append(1000 * (time.perf_counter() - t))
    step_ms = 1000 * a.batch / base
    print(f"moving average of the weights (train.stage2.ema=0.998): {statistics.median(ts):.3f} ms per update "
          f"(median of 200) against {step_ms:.0f} ms per training step ({statistics.median(ts) / step_ms:.2%})")
    torch.set_num_threads(1)
    model.eval()
    x = fixed[0]
    ts = []
    with torch.no_grad():
        for _ in range(50):
            t = time.perf_counter()
            model(x["bev"][:1], x["ego"][:1], outputs={"plan"})
            ts.append(1000 * (time.perf_counter() - t))
    print(f"inference: {statistics.median(ts):.1f} ms per closed-loop step (median of 50, batch 1, 1 thread, planning head only)")


if __name__ == "__main__":
    main()
