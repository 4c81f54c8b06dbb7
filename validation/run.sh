#!/usr/bin/env bash
# One run of the validation campaign (docs/validation.md), started or continued from its latest
# checkpoint, to its end time; stopping it at any moment loses at most one checkpoint interval.
#
#   validation/run.sh CASE [--set KEY=VALUE ...]
#
# CASE: a built-in case of the paper (R1-R5, P1-P5, 3D) or a case file. The run lives in
# validation/runs/CASE (not kept in the repository: only its statistics are, in
# validation/results/). The campaign's settings, the same for every run:
# - velocity Verlet: the faster of the two second-order integrators (about 17 minutes per
#   simulated second of R3 on 2 cores, against 19 for rk2, benchmarks/README.md);
# - 1 s of start-up transient (statistics from 1 s on), then the flow-through times L_x / U_in
#   the paper needed: 25 in 2-D, 8 in 3-D (validation/end_time.py; R3 in its 4 H0 box, 0.54 s
#   each: 14.5 s in all);
# - 3 sub-iterations of the gas step (gas.sub_iterations; the paper's 2 let noise in fast gas
#   grow from a CFL of about 0.35, docs/gas.md), and the case's 5 particle steps per gas step
#   with the gas CFL held below 0.8 in 2-D and 0.53 in 3-D, the defaults with 3
#   (time.gas_cfl_limit). R3 started from its lattice lifts as a plug, and the gas in the gap
#   below it reaches 3.6 m/s at t = 0.2 s. At a fixed gas step of 5 substeps that is a gas
#   CFL of 0.97, and the gas step blew up at t = 0.21 s. The control takes fewer
#   substeps while the gas is that fast. (In the 2 H0 box of Table 2 the plug still reaches the
#   top wall at t = 0.24 s: the start of R3 is an open question, see validation/README.md);
# - a neighbour-list skin of 0.6 d_p: bubbles throw particles at CFL_p 0.2 and more, and the
#   default 0.3 d_p then rebuilds the list on every step (docs/particles.md: 25-30 % of R3's
#   step); a continued run takes it with `--set numerics.neighbor_skin=0.6`;
# - a snapshot every 0.05 s and a checkpoint every 0.02 s (a few minutes of computing).
# Extra --set options (and END_TIME=...) override them. A restart keeps the run's own settings
# (its checkpoint's case): these apply when a run starts, --set given to a restart changes it.
# Where runs/CASE holds no checkpoint but state/CASE does (validation/keep.sh), the run continues
# from that kept state (remove state/CASE too to start the run afresh).
set -euo pipefail
case=${1:?case name or file}
shift
here=$(cd "$(dirname "$0")" && pwd)
dir="$here/runs/$(basename "$case" .toml)"
python=${PYTHON:-python}
end_time=${END_TIME:-$("$python" "$here/end_time.py" "$case")}
settings=(--set "time.integrator='verlet'" --set gas.sub_iterations=3 --set numerics.neighbor_skin=0.6
          --set output.snapshot_interval=0.05
          --set output.checkpoint_interval=0.02 --set analysis.start_time=1.0 "$@")
if ! compgen -G "$dir/checkpoints/checkpoint_*.h5" > /dev/null && [ -d "$here/state/$(basename "$dir")" ]; then
  "$here/keep.sh" --restore "$case"  # the state kept in the repository (keep.sh)
fi
if compgen -G "$dir/checkpoints/checkpoint_*.h5" > /dev/null; then
  exec "$python" -m fluidbed.cli run --restart "$dir" --end-time "$end_time" "$@"
fi
exec "$python" -m fluidbed.cli run "$case" --out "$dir" --end-time "$end_time" "${settings[@]}"
