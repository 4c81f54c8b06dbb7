#!/usr/bin/env bash
# A change of the coupled step measured against an earlier build in one sitting, the two runs
# alternated ROUNDS times (the machine's speed drifts by tens of percent within minutes: compare
# the best of each and the median of the paired ratios, benchmarks/coupled_before_after.py).
#   benchmarks/coupled_before_after.sh BEFORE_SITE OUT_DIR [ROUNDS]
# BEFORE_SITE: the earlier build installed apart, e.g.
#   git worktree add /tmp/before <commit> && pip install --no-deps --target /tmp/before/site /tmp/before
set -euo pipefail
before=${1:?site folder of the earlier build}; out=${2:?output folder}; rounds=${3:-3}
mkdir -p "$out"
py=$(command -v python)
run() {  # who workload integrator round bench-options...
  local who=$1 workload=$2 integrator=$3 round=$4; shift 4
  local path=; [ "$who" = before ] && path=$before
  PYTHONPATH=$path "$py" -m fluidbed.cli bench coupled --workloads "$workload" --integrators "$integrator" \
    --threads 2 "$@" --json "$out/$workload-$integrator-$who-$round.json" | grep "particle-steps/s" ||
    echo "$workload: not a workload of the $who build"
}
for round in $(seq "$rounds"); do
  for who in before after; do
    run $who R3 verlet "$round" --gas-steps 20
    run $who R3 rk2 "$round" --gas-steps 20
    run $who quasi2d verlet "$round" --gas-steps 20
    run $who demo-2d verlet "$round" --threads 1 --gas-steps 400
    run $who 3D-slab verlet "$round" --warmup 2 --gas-steps 6
  done
done
"$py" "$(dirname "$0")/coupled_before_after.py" "$out"
