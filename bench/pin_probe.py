"""Does a kernel pin change what this machine computes? Four AdamW steps of the `drif` model
(with the 32-channel heads of the runs made before 2026-12-19: ``dense_heads=wide``) on
synthetic batches (2 threads), then one closed-loop inference, in fresh processes that differ
only in one environment variable; prints a hash of the weights and the output per setting.

    python bench/pin_probe.py

The first row runs twice: its two hashes show the noise floor (equal on this project's
machines). A hash equal to the first row's: the setting leaves this machine's training as it is
(drif sets MKL_CBWR=AVX2 and ONEDNN_MAX_CPU_ISA=AVX2 itself unless the environment has a value;
see drif/__init__; the third row lifts the first, the last row the second). Compare the first
row's hash across machines; the first line names this one. Asserts nothing.
"""
import argparse
import hashlib
import os
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
SETTINGS = {"as drif runs (its pin MKL_CBWR=AVX2)": {}, "as drif runs, again": {},
            "MKL_CBWR= (pin lifted: MKL's own choice)": {"MKL_CBWR": ""},
            "MKL_CBWR=COMPATIBLE": {"MKL_CBWR": "COMPATIBLE"},
            "ATEN_CPU_CAPABILITY=avx2": {"ATEN_CPU_CAPABILITY": "avx2"},
            "ONEDNN_MAX_CPU_ISA=ALL (cap lifted)": {"ONEDNN_MAX_CPU_ISA": "ALL"}}


def child() -> None:
    sys.path[:0] = [os.path.join(ROOT, "src"), os.path.join(ROOT, "tests")]
    import drif  # noqa: F401
    import torch
    from hydra import compose, initialize_config_dir
    import synthetic
    from drif.losses import compute_losses
    from drif.pipeline import build_model
    from drif.run import CONF_DIR
    from drif.sensor import GridConfig
    from drif.train import to_torch, warm_up_cpu_math
    with initialize_config_dir(config_dir=os.path.abspath(CONF_DIR), version_base="1.3"):
        # the model every hash written down was made with (32-channel static and risk heads),
        # so hashes stay comparable across machines and sessions
        cfg = compose(config_name="config", overrides=["+ablation=drif", "dense_heads=wide"])
    grid = GridConfig(res=1.0)
    torch.set_num_threads(2)
    warm_up_cpu_math()                 # as training does: a process's first sqrt can differ from every later one
    model, mc = build_model(cfg, in_ch=10)
    opt = torch.optim.AdamW(model.parameters(), 3e-4)
    for k in range(4):
        b = to_torch(synthetic.items(16, 10, grid, seed=k), "cpu")
        out = model(b["bev"], b["ego"], outputs={"plan", "static", "risk"})
        loss = sum(compute_losses(out, b, mc["heads"], grid, 2, False).values())
        opt.zero_grad()
        loss.backward()
        opt.step()
    model.eval()
    torch.set_num_threads(1)
    with torch.no_grad():
        y = model(b["bev"][:1], b["ego"][:1], outputs={"plan"})["waypoints"]
    blob = b"".join(p.detach().numpy().tobytes() for p in model.parameters()) + y.numpy().tobytes()
    print(hashlib.sha1(blob).hexdigest()[:12])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    if ap.parse_args().child:
        return child()
    sys.path.insert(0, os.path.join(ROOT, "src"))
    from drif import NUMERICS_ENV
    from drif.run import cpu_level
    lvl = cpu_level()
    print(f"{lvl['model']}; numpy {' '.join(lvl['numpy_simd'] or [])}; torch {lvl['torch_cpu']}")
    base = {k: v for k, v in os.environ.items() if k not in NUMERICS_ENV[2:5]}    # the torch-side ones
    for label, change in SETTINGS.items():
        out = subprocess.run([sys.executable, __file__, "--child"], env=dict(base, **change), capture_output=True, text=True)
        err = (out.stderr.strip().splitlines() or ["no output"])[-1]
        print(f"{label:36s} {out.stdout.strip() or err}")


if __name__ == "__main__":
    main()
