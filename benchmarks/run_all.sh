#!/usr/bin/env bash
# Every fluidbed benchmark, results as JSON in benchmarks/results/. Run on an otherwise idle
# machine (nothing else building or running): a second process halves what is measured.
set -euo pipefail
cd "$(dirname "$0")/.."
out=benchmarks/results
mkdir -p "$out"
fluidbed bench dem --workloads layer --repeats 3 --json "$out/dem-layer.json"
fluidbed bench dem --workloads 3d --repeats 3 --json "$out/dem-3d.json"
fluidbed bench gas --threads 1 --output "$out/gas-1thread.json"
fluidbed bench gas --threads 2 --output "$out/gas-2threads.json"
fluidbed bench coupled --json "$out/coupled.json"
python benchmarks/mollify.py
