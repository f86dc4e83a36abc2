# The six ablation rows at one seed (bash results/contacts/batch_ablation_seed.sh <seed>), on a 2-core
# AMD EPYC of family 26 under drif's OpenBLAS pin (README, "The ablation rows at seed 1" and "... at
# seed 2"). One process at a time; `drif` at that seed first, as a control. (Seed 1 ran this script
# as batch_seed1.sh, the seed written in.)
set -x
S=${1:?usage: batch_ablation_seed.sh <seed>}
cd "$(dirname "$0")/../.."
L=results/contacts/logs
mkdir -p $L results/contacts/overlap/logs
t() { local n=$1; shift; local s=$(date +%s); "$@" > $n.log 2>&1; echo "$(basename $n),$(( $(date +%s) - s )),$?" >> results/contacts/jobs.csv; }
[ -f results/contacts/jobs.csv ] || echo "job,seconds,rc" > results/contacts/jobs.csv
t results/contacts/overlap/logs/drif_seed$S env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python -m drif.run +ablation=drif seed=$S paths.cache=cache/zen5 paths.results=results/contacts/overlap progress=false
for name in wo_static wo_risk absolute r3 r1_r2 stage2_aux; do
  t results/contacts/overlap/logs/${name}_seed$S env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python -m drif.run +ablation=$name seed=$S paths.cache=cache/zen5 paths.results=results/contacts/overlap progress=false
  t $L/${name}_seed$S env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python -m drif.run +ablation=$name seed=$S bench.contacts=shove agent.checkpoint=results/contacts/overlap/runs/$name/seed_$S/checkpoints/final.pt paths.cache=cache/zen5 paths.results=results/contacts progress=false
done
