#!/usr/bin/env bash
# Quick start 2: install, build, and run every test (engine, service, integration) with ctest.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
BUILD_DIR="$build" "$root/deploy/build.sh" -DDISKTUNE_BUILD_TESTS=ON -DDISKTUNE_BUILD_BENCHMARKS=ON
cd "$build"
ctest --output-on-failure --timeout 1200 -j"$(nproc)"
