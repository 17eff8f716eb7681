#!/usr/bin/env bash
# README command (2): install dependencies, build Release, run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install_deps.sh
cmake --preset release -S . >/dev/null
cmake --build --preset release
ctest --preset release
