set -x
cd "$(dirname "$0")/../.."
L=results/openblas/logs
t() { local n=$1; shift; local s=$(date +%s); "$@" > $L/$n.log 2>&1; echo "$n,$(( $(date +%s) - s )),$?" >> results/openblas/jobs.csv; }
t sanity_cruise_pinned env -u OPENBLAS_CORETYPE python -m drif.run +ablation=sanity_cruise seed=0 paths.cache=cache/zen5_pinned paths.results=results/openblas/pinned progress=false
t sanity_cruise_pinned_skylakex env OPENBLAS_CORETYPE=SkylakeX python -m drif.run +ablation=sanity_cruise seed=0 paths.cache=cache/zen5_pinned_skylakex paths.results=results/openblas/pinned_skylakex progress=false
t tfpp_pinned env -u OPENBLAS_CORETYPE python -m drif.run +ablation=tfpp seed=0 paths.cache=cache/zen5 paths.results=results/openblas/pinned progress=false
t tfpp_pinned_skylakex env OPENBLAS_CORETYPE=SkylakeX python -m drif.run +ablation=tfpp seed=0 agent.checkpoint=results/openblas/pinned/runs/tfpp/seed_0/checkpoints/final.pt paths.cache=cache/zen5_pinned_skylakex paths.results=results/openblas/pinned_skylakex progress=false
t drif_pinned env -u OPENBLAS_CORETYPE python -m drif.run +ablation=drif seed=0 agent.checkpoint=results/openblas/haswell/runs/drif/seed_0/checkpoints/final.pt paths.cache=cache/zen5_pinned paths.results=results/openblas/pinned progress=false
