#!/usr/bin/env bash
# Threads against ranks for the coupled benchmark, in one sitting on one machine:
# 1 rank x 2 threads, 2 ranks x 1 thread (the FFT across ranks, then hypre, for the pressure),
# 2 ranks x 2 threads (oversubscribed).
#   benchmarks/coupled_ranks.sh OUT_DIR [WORKLOAD] [GAS_STEPS]
set -euo pipefail
out=${1:?output folder}; workload=${2:-R3}; steps=${3:-20}
mkdir -p "$out"
bench=(-m fluidbed.cli bench coupled --workloads "$workload" --integrators rk2 verlet --warmup 4 --gas-steps "$steps")
py=$(command -v python)
"$py" "${bench[@]}" --threads 2 --json "$out/$workload-1rank-2threads.json"
mpirun --allow-run-as-root -np 2 "$py" "${bench[@]}" --threads 1 --json "$out/$workload-2ranks-1thread.json"
mpirun --allow-run-as-root -np 2 "$py" "${bench[@]}" --threads 1 --set "gas.pressure_solver='hypre'" \
  --json "$out/$workload-2ranks-1thread-hypre.json"
mpirun --allow-run-as-root --oversubscribe --bind-to none -np 2 "$py" "${bench[@]}" --threads 2 \
  --json "$out/$workload-2ranks-2threads.json"
