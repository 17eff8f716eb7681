#!/usr/bin/env bash
# README command (1): install dependencies, build the vseg tool (Release; only what it needs,
# not the tests and benchmarks), run the main job on the built-in CT head phantom; outputs
# under out/, a short summary on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install_deps.sh
cmake --preset release -S . >/dev/null
cmake --build --preset release --target vseg
build/bin/vseg run phantom:head -o out
