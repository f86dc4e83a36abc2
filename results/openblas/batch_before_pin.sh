set -x
cd "$(dirname "$0")/../.."
L=results/openblas/logs
t() { local n=$1; shift; local s=$(date +%s); "$@" > $L/$n.log 2>&1; echo "$n,$(( $(date +%s) - s )),$?" >> results/openblas/jobs.csv; }
echo "job,seconds,rc" > results/openblas/jobs.csv
t sanity_cruise_chosen python -m drif.run +ablation=sanity_cruise seed=0 paths.cache=cache/zen5 paths.results=results/openblas/chosen progress=false
t sanity_cruise_skylakex env OPENBLAS_CORETYPE=SkylakeX python -m drif.run +ablation=sanity_cruise seed=0 paths.cache=cache/zen5_skylakex paths.results=results/openblas/skylakex progress=false
t drif_chosen python -m drif.run +ablation=drif seed=0 paths.cache=cache/zen5 paths.results=results/openblas/chosen progress=false
t drif_skylakex env OPENBLAS_CORETYPE=SkylakeX python -m drif.run +ablation=drif seed=0 agent.checkpoint=results/openblas/chosen/runs/drif/seed_0/checkpoints/final.pt paths.cache=cache/zen5_skylakex paths.results=results/openblas/skylakex progress=false
