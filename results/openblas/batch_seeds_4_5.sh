set -x
cd "$(dirname "$0")/../.."
L=results/openblas/logs
t() { local n=$1; shift; local s=$(date +%s); "$@" > $L/$n.log 2>&1; echo "$n,$(( $(date +%s) - s )),$?" >> results/openblas/jobs.csv; }
for s in 4 5; do
  t tfpp_single_${s}_pinned env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python -m drif.run +ablation=tfpp_single seed=$s paths.cache=cache/zen5 paths.results=results/openblas/pinned progress=false
  t tfpp_single_${s}_pinned_skylakex env -u OPENBLAS_L2_SIZE OPENBLAS_CORETYPE=SkylakeX python -m drif.run +ablation=tfpp_single seed=$s agent.checkpoint=results/openblas/pinned/runs/tfpp_single/seed_$s/checkpoints/final.pt paths.cache=cache/zen5_pinned_skylakex paths.results=results/openblas/pinned_skylakex progress=false
done
