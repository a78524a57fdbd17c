#!/usr/bin/env bash
# The one place that installs system packages (Debian bookworm).
#   deploy/install-deps.sh          build, test and run (default)
#   deploy/install-deps.sh runtime  only what disktuned and disktune need to run
#   deploy/install-deps.sh proxy    only the affinity proxy (deploy/proxy/)
#   deploy/install-deps.sh container  podman, debootstrap and runc (deploy/container-check.sh)
# Idempotent: packages already present are skipped, and apt is not touched at all
# when nothing is missing.
set -euo pipefail

mode="${1:-build}"
case "$mode" in
  build)
    pkgs=(
      ca-certificates cmake g++ make pkg-config
      libgrpc++-dev libgrpc-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc
      libcgal-dev libgmp-dev libmpfr-dev libboost-dev
      libgtest-dev libgmock-dev libbenchmark-dev
      libcli11-dev libcairo2-dev
      python3-grpcio python3-protobuf python3-grpc-tools python3-yaml
      libsqlite3-dev sqlite3 openssl
      clang libfuzzer-14-dev libclang-rt-14-dev
      gmsh libgmsh-dev
      prometheus-cpp-dev haproxy
      postgresql libpq-dev libpqxx-dev
      libcgal-demo  # its data.tar.gz holds the surface test meshes (issue 13), read at test time
    )
    ;;
  runtime)
    pkgs=(libgrpc++1.51 libgrpc29 libprotobuf32 libgmp10 libmpfr6 libcairo2 libsqlite3-0
          libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 libpqxx-6.4 libpq5)
    ;;
  proxy)
    pkgs=(haproxy)
    ;;
  container)
    pkgs=(podman debootstrap runc)
    ;;
  *)
    echo "usage: $0 [build|runtime|proxy|container]" >&2
    exit 2
    ;;
esac

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#pkgs[@]} packages present ($mode)"
  exit 0
fi

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
