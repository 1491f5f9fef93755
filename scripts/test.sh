#!/usr/bin/env bash
# The README's second command: install dependencies, build in Release with -j2, and run the
# whole CTest suite (GoogleTest units and JSON-driven cases) in parallel; then the same suite
# under ASan+UBSan (build-asan) and 20 s of libFuzzer per parser (build-fuzz).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j2
ctest --test-dir build -j2 --output-on-failure --timeout 900
bash scripts/sanitize.sh
bash scripts/fuzz.sh 20
