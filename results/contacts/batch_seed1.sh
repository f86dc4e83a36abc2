# The six ablation rows at seed 1, on a 2-core AMD EPYC of family 26 under drif's OpenBLAS pin
# (README, "The ablation rows at seed 1"). One process at a time; `drif` seed 1 first, as a control.
set -x
cd "$(dirname "$0")/../.."
L=results/contacts/logs
mkdir -p $L results/contacts/overlap/logs
t() { local n=$1; shift; local s=$(date +%s); "$@" > $n.log 2>&1; echo "$(basename $n),$(( $(date +%s) - s )),$?" >> results/contacts/jobs.csv; }
[ -f results/contacts/jobs.csv ] || echo "job,seconds,rc" > results/contacts/jobs.csv
t results/contacts/overlap/logs/drif_seed1 env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python -m drif.run +ablation=drif seed=1 paths.cache=cache/zen5 paths.results=results/contacts/overlap progress=false
for name in wo_static wo_risk absolute r3 r1_r2 stage2_aux; do
  t results/contacts/overlap/logs/${name}_seed1 env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python -m drif.run +ablation=$name seed=1 paths.cache=cache/zen5 paths.results=results/contacts/overlap progress=false
  t $L/${name}_seed1 env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python -m drif.run +ablation=$name seed=1 bench.contacts=shove agent.checkpoint=results/contacts/overlap/runs/$name/seed_1/checkpoints/final.pt paths.cache=cache/zen5 paths.results=results/contacts progress=false
done
