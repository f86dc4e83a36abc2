set -x
cd "$(dirname "$0")/../.."
L=results/openblas/logs
t() { local n=$1; shift; local s=$(date +%s); "$@" > $L/$n.log 2>&1; echo "$n,$(( $(date +%s) - s )),$?" >> results/openblas/jobs.csv; }
t tfpp_single_3_pinned env -u OPENBLAS_CORETYPE python -m drif.run +ablation=tfpp_single seed=3 paths.cache=cache/zen5 paths.results=results/openblas/pinned progress=false
t tfpp_single_3_pinned_skylakex env OPENBLAS_CORETYPE=SkylakeX python -m drif.run +ablation=tfpp_single seed=3 agent.checkpoint=results/openblas/pinned/runs/tfpp_single/seed_3/checkpoints/final.pt paths.cache=cache/zen5_pinned_skylakex paths.results=results/openblas/pinned_skylakex progress=false
