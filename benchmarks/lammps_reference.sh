#!/usr/bin/env bash
# Run the reference DEM workload of an established code (LAMMPS, Debian package `lammps`) on
# this machine, for side-by-side ratios with `fluidbed bench dem`. Usage:
#   benchmarks/lammps_reference.sh PATH/TO/dem-settle.lammps [repeats]
# Prints particle-steps per second = particles x timed steps / the second "Loop time".
set -euo pipefail
input=${1:?path to dem-settle.lammps}
repeats=${2:-3}
run() {  # label ranks nx ny nz nrun procs
  local label=$1 ranks=$2 nx=$3 ny=$4 nz=$5 nrun=$6 procs=$7
  for r in $(seq "$repeats"); do
    local cmd=(lmp -nocite -var nx "$nx" -var ny "$ny" -var nz "$nz" -var nwarm 200 -var nrun "$nrun"
               -var skinf 0.2 -var procs "$procs" -in "$input" -log none)
    if [ "$ranks" -gt 1 ]; then cmd=(mpirun --allow-run-as-root -np "$ranks" "${cmd[@]}"); fi
    "${cmd[@]}" | awk -v label="$label" -v ranks="$ranks" '
      /^Loop time/ { n++; if (n == 2) { printf "%s ranks %d: %.3e particle-steps/s (%d particles, %d steps, %.2f s)\n",
                     label, ranks, $(NF-1) * $9 / $4, $(NF-1), $9, $4 } }'
  done
}
OMP_NUM_THREADS=1 run layer 1 653 1 326 2000 "* 1 1"
OMP_NUM_THREADS=1 run layer 2 653 1 326 2000 "* 1 1"
OMP_NUM_THREADS=1 run 3d 1 100 100 100 2000 "* * 1"
OMP_NUM_THREADS=1 run 3d 2 100 100 100 2000 "* * 1"
