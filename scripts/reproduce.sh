#!/usr/bin/env bash
# The README's first command: install dependencies, build in Release with -j2, and reproduce the
# paper's results (every hydtune.experiment/1 file directly under experiments/), printing the claims table.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j2 --target hydtune
./build/src/hydtune simulate experiments --out results
