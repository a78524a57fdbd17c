# Multi-stage: build on debian:bookworm, run on debian:bookworm-slim as a non-root user.
#   docker build -t disktune .
#   docker run --rm -p 50051:50051 -v disktune-data:/var/lib/disktune \
#     -v "$PWD/tokens:/etc/disktune/tokens:ro" disktune
# The server listens on every interface, so it needs a token file (`TOKEN TENANT` lines, see
# README "Tenants and tokens"), mounted at /etc/disktune/tokens; for a trial without one, replace
# the default arguments: `docker run ... disktune --allow-unauthenticated`. TLS: mount the PEM
# files too and add --tls-cert/--tls-key (the HEALTHCHECK below then needs --tls-ca).
FROM debian:bookworm AS build
COPY deploy/install-deps.sh /src/deploy/install-deps.sh
RUN /src/deploy/install-deps.sh build
COPY . /src
RUN cmake -S /src -B /build -DCMAKE_BUILD_TYPE=Release \
      -DDISKTUNE_BUILD_TESTS=OFF -DDISKTUNE_BUILD_BENCHMARKS=OFF \
 && cmake --build /build -j"$(nproc)" \
 && strip /build/server/service/disktuned /build/client/disktune

FROM debian:bookworm-slim
COPY deploy/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh \
 && useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin disktune \
 && mkdir -p /var/lib/disktune && chown disktune /var/lib/disktune
COPY --from=build /build/server/service/disktuned /build/client/disktune /usr/local/bin/
USER disktune
EXPOSE 50051
HEALTHCHECK --interval=15s --timeout=5s --start-period=5s \
  CMD ["disktune", "--server", "127.0.0.1:50051", "--timeout", "3", "health"]
# The session store (SQLite, sessions.db): mount a volume here so that sessions outlive the
# container, e.g. docker run -v disktune-data:/var/lib/disktune ...
VOLUME /var/lib/disktune
# Inside a container the service must listen on every interface to be reachable; disktuned
# refuses that without a token file (or --allow-unauthenticated, given instead of this CMD).
ENTRYPOINT ["disktuned", "--address", "0.0.0.0:50051", "--data-dir", "/var/lib/disktune"]
CMD ["--auth-tokens", "/etc/disktune/tokens"]
