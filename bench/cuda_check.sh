#!/bin/bash
# The one short check of the CUDA path (device auto-detection, mixed precision), for a machine
# with a GPU. Not part of CI. Usage: bash bench/cuda_check.sh [OUT_DIR]
# 1. train_stage on synthetic batches with device=auto: it must pick CUDA and run under AMP
#    (float16 autocast + GradScaler), and its checkpoint must load on the CPU;
# 2. the smoke pipeline end to end with train.device=cuda (two routes), closed loop on the CPU.
set -euo pipefail
OUT=${1:-/tmp/drif_cuda_check}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$OUT"
cd "$ROOT"
PYTHONPATH="$ROOT/src:$ROOT/tests" python - "$OUT" <<'EOF'
import sys, time, torch
import synthetic
from drif.pipeline import build_model
from drif.sensor import GridConfig
from drif.train import pick_device, train_stage
from test_config import _compose
out = sys.argv[1]
dev = pick_device("auto")
print("device picked:", dev, torch.cuda.get_device_name(0) if dev.type == "cuda" else "")
assert dev.type == "cuda", "no CUDA device visible"
cfg = _compose("+ablation=drif", "scale=smoke")
model, mc = build_model(cfg, 10)
g = GridConfig(res=2.0)
data = synthetic.items(256, 10, g)
with torch.autocast("cuda", dtype=torch.float16):
    o = model.to("cuda")(torch.as_tensor(data[0]["bev"][None]).cuda(), torch.as_tensor(data[0]["ego"][None]).cuda())
print("autocast output dtype:", o["waypoints"].dtype)
t = time.time()
m = train_stage(2, model, data, data[:32], g, mc["heads"], dict(epochs=2, lr=1e-3, batch_size=32),
                {"plan": 1, "map": 1, "risk": 1}, out + "/stage2", {"cuda_check": 1}, "scratch", False, 0, "auto", False)
print(f"stage 2 on CUDA: 2 epochs in {time.time() - t:.1f} s, val {m}")
ck = torch.load(out + "/stage2/final.pt", map_location="cpu", weights_only=False)
assert all(torch.isfinite(v).all() for v in ck["model"].values() if v.is_floating_point())
print("checkpoint loads on the CPU, all weights finite")
EOF
python -m drif.run +ablation=drif scale=smoke bench.n_routes=2 'bench.scenarios=[HardBrake,SignalizedJunction]' \
  data.train_routes=3 data.stride=3 data.waypoint_dt=0.6 train.device=cuda paths.results="$OUT/results" paths.cache="$OUT/cache" progress=false
echo "cuda check: OK"
