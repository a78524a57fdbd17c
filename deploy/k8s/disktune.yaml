# disktune on Kubernetes: two disktuned replicas (a StatefulSet), HAProxy in front of them
# (deploy/proxy/: a consistent hash of each call's x-disktune-session header), probes, resources
# matched to the server's memory budget, disruption budgets and network policies, in a namespace
# that enforces the Pod Security "restricted" level.
#
#   podman build -t localhost/disktune:0.1.0 .                                 (deploy/container-check.sh)
#   podman build -t localhost/disktune-proxy:0.1.0 -f deploy/proxy/Dockerfile .
#   (load both into the cluster's nodes: kind load / minikube image load / push to your registry)
#   kubectl apply -f deploy/k8s/disktune.yaml
#   kubectl -n disktune create secret generic disktune-tokens --from-file=tokens=./tokens
#   clients: disktune --server disktune.disktune.svc:50051 ... (the proxy's Service)
#
# Why a StatefulSet and not a Deployment. With the embedded store deployed here, sessions live in
# a replica's memory and volume, so a replica is not interchangeable with another:
#  - the proxy hashes sessions over named servers (r0 = disktune-0, r1 = disktune-1): a
#    StatefulSet's pods keep their names (and DNS names, through the headless Service) across
#    restarts, so the ring stays the same and a restarted pod gets its own share back; a
#    Deployment's pods get new random names, which would reshuffle every session;
#  - updateStrategy OnDelete: no controller replaces a pod on its own. A Deployment's
#    RollingUpdate starts a new pod beside the old one, each holding different in-memory
#    sessions behind one Service; here an update is the operator's: drain a replica's clients,
#    `kubectl delete pod disktune-1`, and the StatefulSet brings it back on the new template;
#  - each replica gets a volume of its own (volumeClaimTemplates) for its embedded SQLite store,
#    which a Deployment's replicas would have to share (one server a data folder).
# With the shared store, sessions survive any replica; then RollingUpdate (maxUnavailable 1)
# becomes safe and the StatefulSet may stay for the stable ring.
#
# PostgreSQL: not deployed here. The server has the shared store (--store postgresql://..., README
# "Shared store: replicas on PostgreSQL"); to use it, take a managed database (Cloud SQL, RDS,
# Azure Database) or an operator (CloudNativePG) rather than a hand-made StatefulSet, give its
# URL to --store through a Secret, and add an egress rule for its address and port 5432 to the
# disktune NetworkPolicy below (today it allows no egress at all).
apiVersion: v1
kind: Namespace
metadata:
  name: disktune
  labels:
    # Every pod here must meet the "restricted" level, or the API server refuses it.
    pod-security.kubernetes.io/enforce: restricted
    pod-security.kubernetes.io/enforce-version: latest
---
apiVersion: v1
kind: Service
metadata:
  name: disktune-replicas
  namespace: disktune
  labels: {app.kubernetes.io/name: disktune}
spec:
  # Headless: gives each replica its DNS name (disktune-0.disktune-replicas...), which the proxy
  # re-resolves as pods move; clients never use it.
  clusterIP: None
  selector: {app.kubernetes.io/name: disktune}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
    - {name: metrics, port: 9464, targetPort: metrics}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: disktune
  namespace: disktune
  labels: {app.kubernetes.io/name: disktune}
spec:
  serviceName: disktune-replicas
  # The proxy's configuration names as many servers (DISKTUNE_REPLICA_0..); change both together.
  replicas: 2
  podManagementPolicy: Parallel
  updateStrategy: {type: OnDelete}
  selector:
    matchLabels: {app.kubernetes.io/name: disktune}
  template:
    metadata:
      labels: {app.kubernetes.io/name: disktune}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
    spec:
      # disktuned drains for at most 5 s on SIGTERM, then cancels what is left (README); the
      # kubelet's SIGKILL comes only after this.
      terminationGracePeriodSeconds: 15
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001  # the data volume is writable by the server
        seccompProfile: {type: RuntimeDefault}
      # Replicas on different nodes where possible: one node's loss takes one replica's sessions.
      affinity:
        podAntiAffinity:
          preferredDuringSchedulingIgnoredDuringExecution:
            - weight: 100
              podAffinityTerm:
                topologyKey: kubernetes.io/hostname
                labelSelector:
                  matchLabels: {app.kubernetes.io/name: disktune}
      containers:
        - name: disktuned
          # A local image (podman names it localhost/...), never pulled: with a public name the
          # kubelet would try docker.io and fail with ErrImagePull. From a registry of your
          # own, use its name and imagePullPolicy: IfNotPresent.
          image: localhost/disktune:0.1.0
          imagePullPolicy: Never
          securityContext:
            allowPrivilegeEscalation: false
            capabilities: {drop: [ALL]}
            readOnlyRootFilesystem: true
            seccompProfile: {type: RuntimeDefault}
          command: [disktuned]
          # The memory budget is 6 GiB, 75% of the 8 GiB limit below (the default without the
          # flag too, as disktuned reads its cgroup's memory.max; explicit so that the two numbers
          # change together). The other 2 GiB are the process's own: gRPC buffers, messages in
          # flight, allocator slack (README "Memory budget"). Every create, tune, mesh, analyze
          # and points call reserves its estimated peak within the budget before it starts, and
          # held sessions count theirs (about 42 bytes a disk), so work over it is
          # RESOURCE_EXHAUSTED instead of an OOM kill that loses every session. Tenants: the token
          # file comes from the Secret disktune-tokens (`TOKEN TENANT [quotas]` a line; SIGHUP
          # reloads it: kubectl exec ... -- kill -HUP 1); each tenant gets at most half the
          # budget. TLS is best terminated in front (the probes and the proxy speak plaintext).
          args: ["--address", "0.0.0.0:50051", "--metrics-address", "0.0.0.0:9464",
                 "--max-disks-per-session", "5000000", "--max-sessions", "64",
                 "--max-memory-bytes", "6442450944",
                 "--auth-tokens", "/etc/disktune/tokens", "--tenant-memory-share", "0.5",
                 "--data-dir", "/var/lib/disktune", "--fsync", "always"]
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9464}
          volumeMounts:
            - {name: tokens, mountPath: /etc/disktune, readOnly: true}
            # The replica's own embedded store (SQLite; --fsync always: every revision is on the
            # volume before a client hears of it): a restarted pod restores its sessions,
            # verified, before it reports SERVING.
            - {name: data, mountPath: /var/lib/disktune}
          # The server listens once every stored session is restored (about 2 s a 10^6-disk
          # session): the startup probe gives a large store 5 minutes before readiness counts.
          startupProbe:
            grpc: {port: 50051}
            periodSeconds: 5
            timeoutSeconds: 5
            failureThreshold: 60
          # NOT_SERVING from the start of a drain, so no new work comes. Tuning may keep every
          # core busy: 5 s to answer, three misses before the pod counts as not ready.
          readinessProbe:
            grpc: {port: 50051, service: disktune.v1.PackingService}
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          # No livenessProbe: a liveness restart takes the replica's sessions away for the time
          # of a restore (and any call in flight with them), which is worse than the hang it would
          # cure; a replica that stops answering is taken
          # out by readiness and by the proxy's own checks, and an operator decides. (With the
          # shared store, a lenient liveness probe becomes safe.)
          resources:
            # Requests equal to limits: the Guaranteed QoS class, the last a node evicts under
            # memory pressure (an eviction loses the sessions). 8Gi matches the budget above.
            requests: {cpu: "2", memory: 8Gi}
            limits: {cpu: "2", memory: 8Gi}
      volumes:
        - name: tokens
          secret: {secretName: disktune-tokens, items: [{key: tokens, path: tokens}]}
  # One volume a replica, kept across restarts and rescheduling under the pod's stable name.
  volumeClaimTemplates:
    - metadata: {name: data}
      spec:
        accessModes: [ReadWriteOnce]
        # About 20 bytes a disk for a session's points and as much again for its change logs and
        # checkpoint: 64 sessions of 10^6 disks take about 3 GB.
        resources: {requests: {storage: 10Gi}}
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: disktune
  namespace: disktune
spec:
  # A node drain takes one replica at a time (and waits for it to be back: StatefulSet pods
  # keep their names). Not 0: that would block every drain and node upgrade forever.
  maxUnavailable: 1
  selector:
    matchLabels: {app.kubernetes.io/name: disktune}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: disktune-proxy
  namespace: disktune
  labels: {app.kubernetes.io/name: disktune-proxy}
spec:
  # Stateless: every proxy builds the same hash ring from the same server names, so any of
  # them routes a session to the same replica, and a RollingUpdate is harmless.
  replicas: 2
  strategy:
    type: RollingUpdate
    rollingUpdate: {maxUnavailable: 0, maxSurge: 1}
  selector:
    matchLabels: {app.kubernetes.io/name: disktune-proxy}
  template:
    metadata:
      labels: {app.kubernetes.io/name: disktune-proxy}
    spec:
      terminationGracePeriodSeconds: 15
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10002
        runAsGroup: 10002
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: haproxy
          # Debian's haproxy with deploy/proxy/haproxy.cfg (deploy/proxy/Dockerfile).
          image: localhost/disktune-proxy:0.1.0
          imagePullPolicy: Never
          securityContext:
            allowPrivilegeEscalation: false
            capabilities: {drop: [ALL]}
            readOnlyRootFilesystem: true
            seccompProfile: {type: RuntimeDefault}
          env:
            - {name: DISKTUNE_PROXY_BIND, value: "0.0.0.0:50051"}
            - {name: DISKTUNE_PROXY_DNS, value: "1"}
            - {name: DISKTUNE_REPLICA_0, value: "disktune-0.disktune-replicas.disktune.svc.cluster.local:50051"}
            - {name: DISKTUNE_REPLICA_1, value: "disktune-1.disktune-replicas.disktune.svc.cluster.local:50051"}
          ports:
            - {name: grpc, containerPort: 50051}
          readinessProbe:
            tcpSocket: {port: 50051}
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          # The proxy holds no state: a restart costs the calls in flight through it, nothing more.
          livenessProbe:
            tcpSocket: {port: 50051}
            periodSeconds: 20
            timeoutSeconds: 5
            failureThreshold: 3
          resources:
            requests: {cpu: 250m, memory: 128Mi}
            limits: {cpu: "1", memory: 256Mi}
---
apiVersion: v1
kind: Service
metadata:
  name: disktune
  namespace: disktune
  labels: {app.kubernetes.io/name: disktune-proxy}
spec:
  # What clients use: the proxies, which route each session to its replica.
  selector: {app.kubernetes.io/name: disktune-proxy}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: disktune-proxy
  namespace: disktune
spec:
  minAvailable: 1
  selector:
    matchLabels: {app.kubernetes.io/name: disktune-proxy}
---
# Replicas: gRPC from the proxies only, metrics from the monitoring namespace only, no egress
# (nothing to call until the shared store; then allow PostgreSQL's address and port here).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: disktune
  namespace: disktune
spec:
  podSelector:
    matchLabels: {app.kubernetes.io/name: disktune}
  policyTypes: [Ingress, Egress]
  ingress:
    - from:
        - podSelector:
            matchLabels: {app.kubernetes.io/name: disktune-proxy}
      ports:
        - {protocol: TCP, port: 50051}
    - from:
        - namespaceSelector:
            matchLabels: {kubernetes.io/metadata.name: monitoring}
      ports:
        - {protocol: TCP, port: 9464}
  egress: []
---
# Proxies: gRPC from anywhere in the cluster (the tokens authenticate callers), out only to the
# replicas and to the cluster's DNS (they re-resolve the replicas' names).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: disktune-proxy
  namespace: disktune
spec:
  podSelector:
    matchLabels: {app.kubernetes.io/name: disktune-proxy}
  policyTypes: [Ingress, Egress]
  ingress:
    - ports:
        - {protocol: TCP, port: 50051}
  egress:
    - to:
        - podSelector:
            matchLabels: {app.kubernetes.io/name: disktune}
      ports:
        - {protocol: TCP, port: 50051}
    - to:
        - namespaceSelector:
            matchLabels: {kubernetes.io/metadata.name: kube-system}
          podSelector:
            matchLabels: {k8s-app: kube-dns}
      ports:
        - {protocol: UDP, port: 53}
        - {protocol: TCP, port: 53}
