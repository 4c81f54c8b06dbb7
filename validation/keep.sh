#!/usr/bin/env bash
# Keep a campaign run's latest state in the repository, so that the campaign continues from a
# fresh clone or on another machine:
#
#   validation/keep.sh CASE       pack runs/CASE into state/CASE (xz-compressed)
#   validation/keep.sh --restore CASE   unpack state/CASE into runs/CASE (run.sh does this itself
#                                 when runs/CASE holds no checkpoint)
#
# CASE: a built-in case name or a case file, as for run.sh. What is kept: the latest checkpoint and
# the analyses' state saved with it (the accumulated statistics), the time series (coupling.csv,
# diagnostics.csv, the analyses' files), the case and the log. Snapshots are not kept (a restored
# run writes its snapshots from the checkpoint on). A restart from the kept state is bit for bit.
set -euo pipefail
restore=false
if [ "${1:-}" = "--restore" ]; then restore=true; shift; fi
case=${1:?case name or file}
here=$(cd "$(dirname "$0")" && pwd)
name=$(basename "$case" .toml)
run="$here/runs/$name" state="$here/state/$name"

if $restore; then
  [ -d "$state" ] || { echo "keep.sh: no kept state for $name in $state" >&2; exit 1; }
  mkdir -p "$run"
  tar -C "$run" -xJf "$state/run.tar.xz"
  echo "restored $run from $state ($(cat "$state/at.txt"))"
  exit 0
fi

latest=$(ls "$run"/checkpoints/checkpoint_*.h5 2>/dev/null | sort | tail -1 || true)
[ -n "$latest" ] || { echo "keep.sh: $run holds no checkpoint" >&2; exit 1; }
step=$(basename "$latest" .h5); step=${step#checkpoint_}
files=(case.toml fluidbed-run.json log.txt coupling.csv diagnostics.csv analysis "checkpoints/$(basename "$latest")")
[ -f "$run/checkpoints/analysis_$step.pkl" ] && files+=("checkpoints/analysis_$step.pkl")
mkdir -p "$state"
tar -C "$run" -cJf "$state/run.tar.xz.part" "${files[@]}"
mv "$state/run.tar.xz.part" "$state/run.tar.xz"  # a stopped pack leaves the last good one
time_line=$(grep -o "t = [0-9.e+-]* s" "$run/log.txt" | tail -1 || true)
echo "step $step, last logged $time_line, packed $(date -u +%Y-%m-%dT%H:%MZ)" > "$state/at.txt"
echo "kept $name at step $step in $state ($(du -h "$state/run.tar.xz" | cut -f1))"
