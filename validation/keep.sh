#!/usr/bin/env bash
# Keep a campaign run's latest state in the repository, so that the campaign continues from a
# fresh clone or on another machine:
#
#   validation/keep.sh CASE             pack runs/CASE into state/CASE (xz-compressed)
#   validation/keep.sh --restore CASE   unpack state/CASE into runs/CASE (run.sh does this itself
#                                       when runs/CASE holds no checkpoint)
#
# CASE: a built-in case name or a case file, as for run.sh. What is kept: the latest checkpoint
# whose analyses' state (the accumulated statistics) was saved with it, with the parts of a
# checkpoint written by several ranks; the time series (coupling.csv, diagnostics.csv, the
# analyses' files), the case and the log. Snapshots are not kept (a restored run writes its
# snapshots from the checkpoint on). The files are copied first, so a run still writing may be
# packed; a restart from the kept state is bit for bit.
set -euo pipefail
restore=false
if [ "${1:-}" = "--restore" ]; then restore=true; shift; fi
case=${1:?case name or file}
here=$(cd "$(dirname "$0")" && pwd)
name=$(basename "$case" .toml)
run="$here/runs/$name" state="$here/state/$name"

if $restore; then
  [ -f "$state/run.tar.xz" ] || { echo "keep.sh: no kept state for $name in $state" >&2; exit 1; }
  mkdir -p "$run"
  tar -C "$run" -xJf "$state/run.tar.xz"
  echo "restored $run from $state ($(cat "$state/at.txt"))"
  exit 0
fi

# The newest checkpoint with its analyses' state (a run writes the state just after the
# checkpoint; without analyses, the newest checkpoint).
latest=
for path in $(ls -r "$run"/checkpoints/checkpoint_*.h5 2>/dev/null || true); do
  step=$(basename "$path" .h5); step=${step#checkpoint_}
  if [ -f "$run/checkpoints/analysis_$step.pkl" ] || ! compgen -G "$run/checkpoints/analysis_*.pkl" > /dev/null; then
    latest=$path
    break
  fi
done
[ -n "$latest" ] || { echo "keep.sh: $run holds no checkpoint to keep" >&2; exit 1; }
files=()
for f in case.toml fluidbed-run.json log.txt coupling.csv diagnostics.csv analysis \
         "checkpoints/checkpoint_$step.h5" "checkpoints/analysis_$step.pkl"; do
  [ -e "$run/$f" ] && files+=("$f")
done
for parts in "$run"/checkpoints/checkpoint_"$step".parts-*; do
  [ -e "$parts" ] && files+=("checkpoints/$(basename "$parts")")
done
copy=$(mktemp -d)
trap 'rm -rf "$copy"' EXIT
(cd "$run" && cp -a --parents "${files[@]}" "$copy/")
mkdir -p "$state"
tar -C "$copy" -cJf "$state/run.tar.xz.part" "${files[@]}"
mv "$state/run.tar.xz.part" "$state/run.tar.xz"  # a stopped pack leaves the last good one
at=$(grep -o "checkpoint checkpoint_$step.h5 at t = [0-9.e+-]* s" "$run/log.txt" | tail -1 || true)
echo "step $((10#$step)), ${at:-checkpoint_$step.h5}, packed $(date -u +%Y-%m-%dT%H:%MZ)" > "$state/at.txt"
echo "kept $name at step $((10#$step)) in $state ($(du -h "$state/run.tar.xz" | cut -f1))"
