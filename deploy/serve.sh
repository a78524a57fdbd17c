#!/usr/bin/env bash
# Quick start 1: install, build, and run disktuned on 127.0.0.1:50051 with its embedded
# defaults: sessions are stored in ~/.local/state/disktune (SQLite; disktuned prints the folder at
# start), so they survive a restart. Extra arguments go to disktuned (see `disktuned --help`),
# e.g. --address 0.0.0.0:50051, --data-dir DIR, or --data-dir '' for memory only.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
BUILD_DIR="$build" "$root/deploy/build.sh" -DDISKTUNE_BUILD_TESTS=OFF -DDISKTUNE_BUILD_BENCHMARKS=OFF
echo "serve: client at $build/client/disktune (try: $build/client/disktune health)"
exec "$build/server/service/disktuned" "$@"
