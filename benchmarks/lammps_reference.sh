#!/usr/bin/env bash
# Run the reference DEM workload of an established code (LAMMPS, Debian package `lammps`) on
# this machine, for side-by-side ratios with `fluidbed bench dem`. Usage:
#   benchmarks/lammps_reference.sh PATH/TO/dem-settle.lammps [repeats] [workloads] [ranks]
# (defaults: 3 repeats, workloads "layer 3d", ranks "1 2"; LAMMPS_SKIN=0.4 sets the skin in d_p,
# default 0.2, and LAMMPS_STEPS the timed steps, default 2000).
# Prints one JSON object per run: particle-steps per second (particles x timed steps / the second
# "Loop time"), and what was simulated, to set beside fluidbed's record: the neighbour-list
# builds of the timed run, and the kinetic energy and overlaps at its last step (the input's
# thermo columns: step atoms ke vzmean povmax wovfrac zmax cpu; the frictional input's: step
# atoms ke cpu, so its overlaps read 0).
set -euo pipefail
input=${1:?path to dem-settle.lammps}
repeats=${2:-3}
workloads=${3:-"layer 3d"}
rank_counts=${4:-"1 2"}
cpu=$(awk -F': ' '/^model name/ { print $2; exit }' /proc/cpuinfo)
run() {  # label ranks nx ny nz nrun procs
  local label=$1 ranks=$2 nx=$3 ny=$4 nz=$5 nrun=$6 procs=$7
  for r in $(seq "$repeats"); do
    local cmd=(lmp -nocite -var nx "$nx" -var ny "$ny" -var nz "$nz" -var nwarm 200 -var nrun "$nrun"
               -var skinf "${LAMMPS_SKIN:-0.2}" -var procs "$procs" -in "$input" -log none)
    if [ "$ranks" -gt 1 ]; then cmd=(mpirun --allow-run-as-root -np "$ranks" "${cmd[@]}"); fi
    "${cmd[@]}" | awk -v label="$label" -v ranks="$ranks" -v cpu="$cpu" '
      $1 ~ /^[0-9]+$/ && NF == 8 { ke = $3; pov = $5; wov = $6 }
      $1 ~ /^[0-9]+$/ && NF == 4 { ke = $3 }  # the frictional input: step atoms ke cpu
      /^Loop time/ { n++; if (n == 2) { seconds = $4; steps = $9; atoms = $(NF-1) } }
      /^Neighbor list builds/ && n == 2 { builds = $NF }
      END { printf "{\"code\": \"lammps\", \"cpu\": \"%s\", \"workload\": \"%s\", \"ranks\": %d, \"particles\": %d, \"steps\": %d, \"seconds\": %.3f, \"particle_steps_per_second\": %.4e, \"list_builds\": %d, \"final_kinetic_energy\": %.6e, \"final_pair_overlap_ratio\": %.6e, \"final_wall_overlap_ratio\": %.6e}\n",
            cpu, label, ranks, atoms, steps, seconds, atoms * steps / seconds, builds, ke, pov, wov }'
  done
}
for w in $workloads; do
  for ranks in $rank_counts; do
    case $w in
      layer) OMP_NUM_THREADS=1 run layer "$ranks" 653 1 326 "${LAMMPS_STEPS:-2000}" "* 1 1" ;;
      3d) OMP_NUM_THREADS=1 run 3d "$ranks" 100 100 100 "${LAMMPS_STEPS:-2000}" "* * 1" ;;
    esac
  done
done
