#!/usr/bin/env bash
# Builds the image with podman and proves it: health, a create and a tune through the published
# port, a non-root server, and a clean stop within the default stop timeout with a call in
# flight. No registry is needed: the Debian bases are made here with debootstrap. Too slow for
# every CI run (30 minutes here on a loaded 2-core machine, mostly the build stage); its result
# is in README "Container and cluster".
#   sudo deploy/container-check.sh            (root: rootful podman)
# Environment: DISKTUNE_IMAGE (default localhost/disktune:check), DISKTUNE_CHECK_PORT (published
# host port, default 50071), DISKTUNE_MIRROR (default http://deb.debian.org/debian).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
image="${DISKTUNE_IMAGE:-localhost/disktune:check}"
port="${DISKTUNE_CHECK_PORT:-50071}"
mirror="${DISKTUNE_MIRROR:-http://deb.debian.org/debian}"
name="disktune-check-$$"
work="$(mktemp -d /tmp/disktune-container-check.XXXXXX)"
t_start=$(date +%s)

say() { echo "container-check: $*"; }
fail() { say "FAIL: $*"; exit 1; }
cleanup() {
  podman rm -f -t 0 "$name" >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT

[ "$(id -u)" -eq 0 ] || fail "run as root (rootful podman; debootstrap needs root too)"
"$root/deploy/install-deps.sh" container

# This machine: crun refuses its mixed cgroup hierarchy (runc does not), and the hard limits are
# nofile 20000 / nproc 32768, under podman's defaults; the events log goes to a file (no
# systemd journal here).
cat >"$work/containers.conf" <<'CONF'
[containers]
default_ulimits = ["nofile=20000:20000", "nproc=32768:32768"]
[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
events_logger = "file"
CONF
export CONTAINERS_CONF="$work/containers.conf"

# The bases: debootstrap minbase trees imported under the names the Dockerfile uses. They are
# cleaned as Docker's official images are, since what a base layer holds stays in every image
# built on it whatever later layers delete: no apt lists or package cache, apt configured to
# delete what it downloads, and for -slim no documentation, manuals or locales (dpkg excludes,
# as the official slim image). Made once (label disktune.base marks this recipe); later runs
# reuse them.
recipe=2
make_base() {  # make_base IMAGE SLIM(0|1)
  local image="$1" slim="$2" tree="$work/rootfs-$2"
  say "debootstrap bookworm (minbase) from $mirror for $image"
  debootstrap --variant=minbase bookworm "$tree" "$mirror" >"$work/debootstrap.log" 2>&1 ||
    { tail -20 "$work/debootstrap.log"; fail "debootstrap"; }
  # The host's apt settings that the mirror needs (e.g. a snapshot's expired Valid-Until).
  for f in /etc/apt/apt.conf.d/99*; do [ -f "$f" ] && cp "$f" "$tree/etc/apt/apt.conf.d/"; done
  cat >"$tree/etc/apt/apt.conf.d/docker-clean" <<'APT'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
APT
  if [ "$slim" = 1 ]; then
    cat >"$tree/etc/dpkg/dpkg.cfg.d/docker-slim" <<'DPKG'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
DPKG
    find "$tree/usr/share/doc" -mindepth 1 ! -name copyright ! -type d -delete
    rm -rf "$tree/usr/share/man/"* "$tree/usr/share/info/"*
    find "$tree/usr/share/locale" -mindepth 1 -maxdepth 1 ! -name locale.alias -exec rm -rf {} +
  fi
  rm -rf "$tree/var/lib/apt/lists/"* "$tree/var/cache/apt/archives/"*.deb "$tree/var/cache/apt/"*.bin
  tar -C "$tree" -cf "$work/base.tar" .
  podman import --change "LABEL disktune.base=$recipe" "$work/base.tar" "$image" >/dev/null
  rm -rf "$tree" "$work/base.tar"
  say "imported $image ($(( $(podman image inspect --format '{{.Size}}' "$image") / 1000000 )) MB)"
}
for base in "docker.io/library/debian:bookworm 0" "docker.io/library/debian:bookworm-slim 1"; do
  set -- $base
  label=$(podman image inspect --format '{{index .Config.Labels "disktune.base"}}' "$1" 2>/dev/null || true)
  [ "$label" = "$recipe" ] || make_base "$1" "$2"
done

say "building $image"
t_build=$(date +%s)
podman build --pull=never --format docker --network host -t "$image" "$root" >"$work/build.log" 2>&1 ||
  { tail -40 "$work/build.log"; fail "podman build"; }
build_seconds=$(( $(date +%s) - t_build ))
size=$(podman image inspect --format '{{.Size}}' "$image")
say "built in ${build_seconds} s; image size $(( size / 1000000 )) MB"
podman image inspect --format '{{json .Config.Healthcheck}}' "$image" | grep -q disktuned.port ||
  fail "the image has no HEALTHCHECK (built without --format docker?)"

# Arguments replace the CMD: another port inside, published on the host's loopback.
podman run -d --name "$name" -p "127.0.0.1:$port:6000" "$image" \
  --address 0.0.0.0:6000 --allow-unauthenticated >/dev/null
client="$work/disktune"
podman cp "$name:/usr/local/bin/disktune" "$client"
C=("$client" --server "127.0.0.1:$port" --timeout 30)
for _ in $(seq 50); do
  podman healthcheck run "$name" >/dev/null 2>&1 && break
  sleep 0.2
done
podman healthcheck run "$name" >/dev/null || fail "HEALTHCHECK does not pass: $(podman logs "$name")"
say "HEALTHCHECK passes"
[ "$("${C[@]}" health)" = SERVING ] || fail "health through the published port"
"${C[@]}" create --domain torus --side 1 --radius 0.005 --seed 7 --id check >/dev/null
"${C[@]}" tune check --target 0.6 --max-seconds 20 >"$work/tune.txt" 2>&1 || { cat "$work/tune.txt"; fail "tune"; }
"${C[@]}" stats check | grep -q "conflict-free: *yes" || fail "stats after the tune"
say "health, create and tune through 127.0.0.1:$port: ok"
uid=$(podman exec "$name" awk '/^Uid:/ {print $2}' /proc/1/status)
[ "$uid" = 10001 ] || fail "the server runs as uid $uid, not 10001"
say "the server runs as uid $uid"

# A call in flight when the stop comes: the drain is bounded (5 s), so the default 10 s stop
# timeout ends with exit 0, not SIGKILL (137).
"${C[@]}" tune check --target 0.89 --max-seconds 60 >"$work/long-tune.txt" 2>&1 &
tune_pid=$!
sleep 2
t_stop=$(date +%s%N)
podman stop "$name" >/dev/null
stop_ms=$(( ($(date +%s%N) - t_stop) / 1000000 ))
stop_seconds="$(( stop_ms / 1000 )).$(printf %03d $(( stop_ms % 1000 )))"
wait "$tune_pid" || true
# Exit status 0 is the proof: at the timeout podman sends SIGKILL (137). podman stop's own wall
# time also counts its teardown (network, conmon), seconds more on a loaded machine, so the
# server's own time from the signal to its exit is read from its log.
code=$(podman inspect --format '{{.State.ExitCode}}' "$name")
[ "$code" = 0 ] || fail "exit status $code after podman stop (137: killed at the timeout)"
server_stop=$(podman logs -t "$name" 2>&1 | awk '
  function secs(t) { split(substr(t, 12), h, ":"); return h[1] * 3600 + h[2] * 60 + h[3] }
  /disktuned: signal 15/ { s = secs($1) } /disktuned: drained, exiting/ { e = secs($1) }
  END { if (s && e) printf "%.3f", e - s }')
[ -n "$server_stop" ] || fail "the server's log lacks its signal and exit lines: $(podman logs "$name" 2>&1 | tail -5)"
awk -v t="$server_stop" 'BEGIN { exit !(t < 10) }' ||
  fail "the server took ${server_stop} s from SIGTERM to its exit, the whole default timeout"
say "stopped with a tune in flight: exit status 0, ${server_stop} s from SIGTERM to the server's exit (podman stop ${stop_seconds} s in all)"
grep -q "UNAVAILABLE" "$work/long-tune.txt" && say "the tune in flight ended UNAVAILABLE, as a drain's end says"
say "PASS in $(( $(date +%s) - t_start )) s (build ${build_seconds} s, image $(( size / 1000000 )) MB, stop ${server_stop} s)"
