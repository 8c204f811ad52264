#!/usr/bin/env bash
# Configures and builds hourglass (Release) into ./build with every core.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DHOURGLASS_BUILD_PYTHON=ON -DHOURGLASS_BUILD_BENCH=ON
cmake --build build -j"$(nproc)"
