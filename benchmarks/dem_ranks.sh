#!/usr/bin/env bash
# Threads against ranks for the DEM benchmarks, in one sitting on one machine:
# 1 rank x 2 threads, 2 ranks x 1 thread, 2 ranks x 2 threads (oversubscribed).
#   benchmarks/dem_ranks.sh OUT_DIR [WORKLOAD] [STEPS]
set -euo pipefail
out=${1:?output folder}; workload=${2:-layer}; steps=${3:-2000}
mkdir -p "$out"
bench=(-m fluidbed.cli bench dem --workloads "$workload" --integrators rk2 verlet --warmup 200 --steps "$steps" --repeats 3)
py=$(command -v python)
"$py" "${bench[@]}" --threads 2 --json "$out/$workload-1rank-2threads.json"
mpirun --allow-run-as-root -np 2 "$py" "${bench[@]}" --threads 1 --json "$out/$workload-2ranks-1thread.json"
mpirun --allow-run-as-root --oversubscribe --bind-to none -np 2 "$py" "${bench[@]}" --threads 2 \
  --json "$out/$workload-2ranks-2threads.json"
