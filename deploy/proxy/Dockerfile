# The affinity proxy: Debian's haproxy with deploy/proxy/haproxy.cfg, as a non-root user.
#   podman build -t localhost/disktune-proxy:0.1.0 -f deploy/proxy/Dockerfile .
#   podman run --rm -p 50051:50051 -e DISKTUNE_PROXY_BIND=0.0.0.0:50051 \
#       -e DISKTUNE_REPLICA_0=10.0.0.5:50051 -e DISKTUNE_REPLICA_1=10.0.0.6:50051 \
#       localhost/disktune-proxy:0.1.0
FROM debian:bookworm-slim
COPY deploy/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh proxy \
 && apt-get clean && rm -rf /var/lib/apt/lists/* /var/cache/apt/archives/*.deb /tmp/install-deps.sh \
 && useradd --system --uid 10002 --no-create-home --shell /usr/sbin/nologin disktune-proxy
COPY deploy/proxy/haproxy.cfg /etc/disktune/haproxy.cfg
USER disktune-proxy
EXPOSE 50051
ENV DISKTUNE_PROXY_BIND=0.0.0.0:50051
ENTRYPOINT ["haproxy", "-db", "-f", "/etc/disktune/haproxy.cfg"]
