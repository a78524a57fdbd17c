# Multi-stage: build on debian:bookworm, run on debian:bookworm-slim as a non-root user.
#   docker build -t disktune .        (podman: --format docker, to keep the HEALTHCHECK)
#   docker run --rm -p 50051:50051 -v disktune-data:/var/lib/disktune \
#     -v "$PWD/tokens:/etc/disktune/tokens:ro" disktune
#   docker run --rm -p 6000:6000 disktune --address 0.0.0.0:6000 --allow-unauthenticated
# The arguments (CMD) are disktuned's and replace the defaults whole: the server listens on every
# interface, so it needs a token file (`TOKEN TENANT` lines, see README "Tenants, tokens and
# TLS") mounted at /etc/disktune/tokens, or --allow-unauthenticated for a trial. TLS: mount the
# PEM files too and add --tls-cert/--tls-key (the HEALTHCHECK below then needs --tls-ca).
# deploy/container-check.sh builds and checks this image with podman.
FROM debian:bookworm AS build
COPY deploy/install-deps.sh /src/deploy/install-deps.sh
RUN /src/deploy/install-deps.sh build
COPY . /src
RUN cmake -S /src -B /build -DCMAKE_BUILD_TYPE=Release \
      -DDISKTUNE_BUILD_TESTS=OFF -DDISKTUNE_BUILD_BENCHMARKS=OFF \
 && cmake --build /build -j"$(nproc)" --target disktuned disktune \
 && strip /build/server/service/disktuned /build/client/disktune

FROM debian:bookworm-slim
COPY deploy/install-deps.sh /tmp/install-deps.sh
# apt's lists and downloaded packages go in the same layer that fetched them: a base made with
# debootstrap (unlike Docker's official images) does not delete them on its own. The base itself
# must be clean too, as what its layer holds stays in the image (deploy/container-check.sh).
RUN /tmp/install-deps.sh runtime \
 && apt-get clean && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /tmp/install-deps.sh \
 && useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin disktune \
 && mkdir -p /var/lib/disktune && chown disktune /var/lib/disktune
COPY --from=build /build/server/service/disktuned /build/client/disktune /usr/local/bin/
USER disktune
EXPOSE 50051
# The server writes the port it bound to /tmp/disktuned.port (the ENTRYPOINT's --port-file), so
# the check follows whatever --address the arguments give.
HEALTHCHECK --interval=15s --timeout=5s --start-period=5s \
  CMD ["sh", "-c", "exec disktune --server \"127.0.0.1:$(cat /tmp/disktuned.port)\" --timeout 3 health"]
# The session store (SQLite, sessions.db), whatever the arguments (disktuned reads
# DISKTUNE_DATA_DIR): mount a volume here so that sessions outlive the container.
ENV DISKTUNE_DATA_DIR=/var/lib/disktune
VOLUME /var/lib/disktune
# SIGTERM drains for at most 5 s (--drain-seconds), inside the runtime's 10 s stop timeout.
ENTRYPOINT ["disktuned", "--port-file", "/tmp/disktuned.port"]
CMD ["--address", "0.0.0.0:50051", "--auth-tokens", "/etc/disktune/tokens"]
