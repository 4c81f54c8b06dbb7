#!/usr/bin/env bash
# Set up fluidbed on a fresh Debian/Ubuntu machine and run the demo bed:
#   system packages (compiler, CMake, FFTW, Open MPI, hypre), a virtual environment in .venv, the package
#   and its test dependencies (with mpi4py where an MPI compiler wrapper is found), then
#   `fluidbed run demo-2d`. Pass --no-demo to stop after installing.
set -euo pipefail
cd "$(dirname "$0")"

if command -v apt-get >/dev/null 2>&1; then
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q g++ cmake pkg-config libfftw3-dev python3-venv python3-dev openmpi-bin libopenmpi-dev libhypre-dev
fi

python3 -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
extras="test"
if command -v mpicc >/dev/null 2>&1; then extras="test,mpi"; fi  # MPI is optional: without it, one process
.venv/bin/python -m pip install -q ".[$extras]"

if [ "${1:-}" != "--no-demo" ]; then
  .venv/bin/fluidbed run demo-2d --out runs/demo-2d --overwrite
fi
