#!/usr/bin/env bash
# Configures and builds hourglass (Release) into ./build with every core.
set -euo pipefail
cd "$(dirname "$0")/.."
launcher=()
# ccache, where installed, makes rebuilds in other worktrees cheap; the build is the same without it.
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" -DHOURGLASS_BUILD_PYTHON=ON -DHOURGLASS_BUILD_BENCH=ON
cmake --build build -j"$(nproc)"
