# A single stateful replica: sessions are held in memory and stored in a SQLite database on the
# volume below (one server a data folder), so the Service must not spread one client's calls over
# several pods. Scale by running more Deployments, each with its own volume. A rescheduled or restarted pod
# restores every session from the volume, verified, before it reports SERVING.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: disktune-data
spec:
  accessModes: [ReadWriteOnce]
  resources:
    # About 20 bytes a disk for a session's points and as much again for its change logs and
    # checkpoint: 64 sessions of 10^6 disks take about 3 GB.
    requests: {storage: 10Gi}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: disktune
  labels: {app: disktune}
spec:
  replicas: 1
  # The old pod lets go of the data folder before the new one opens it.
  strategy: {type: Recreate}
  selector:
    matchLabels: {app: disktune}
  template:
    metadata:
      labels: {app: disktune}
    spec:
      terminationGracePeriodSeconds: 15  # disktuned drains in-flight calls on SIGTERM
      securityContext: {runAsNonRoot: true, runAsUser: 10001, fsGroup: 10001}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: disktune-data}
        - name: tokens
          secret: {secretName: disktune-tokens, items: [{key: tokens, path: tokens}]}
      containers:
        - name: disktuned
          image: disktune:latest
          # The memory budget is 6 GiB, 75% of the 8 GiB limit below (the default without the
          # flag too, as disktuned reads its cgroup's memory.max; explicit here so that the two
          # numbers are changed together). The other 2 GiB are the process's own: gRPC buffers,
          # messages in flight, allocator slack. Every create, tune, mesh, analyze and points
          # call reserves its estimated peak within the budget before it starts, and held
          # sessions count theirs (about 45 bytes a disk: 64 sessions of 5 M disks would be
          # 14 GB, so the budget, not --max-sessions, is what refuses the 30th or so). Work over
          # the budget is RESOURCE_EXHAUSTED instead of an OOM kill that loses every session.
          # --fsync always: every revision is on the volume before a client is told of it, so a
          # node's power loss loses nothing acknowledged (the default, normal, is safe against a
          # crash of the process or an OOM kill, not against the node's).
          # Tenants: the token file comes from the Secret below (create it first:
          #   kubectl create secret generic disktune-tokens --from-file=tokens=./tokens
          # with one `TOKEN TENANT [max_sessions=N] [max_disks=N] [memory_share=F]` a line).
          # Each tenant sees only its own sessions and gets at most half the budget unless its
          # line says otherwise. Kubernetes updates a mounted Secret in place; send SIGHUP
          # (kubectl exec ... -- kill -HUP 1) to reload it. TLS is best terminated in front of
          # the pod here: the gRPC probes below speak plaintext.
          args: ["--max-disks-per-session", "5000000", "--max-sessions", "64",
                 "--max-memory-bytes", "6442450944", "--fsync", "always",
                 "--auth-tokens", "/etc/disktune/tokens", "--tenant-memory-share", "0.5"]
          volumeMounts:
            - {name: data, mountPath: /var/lib/disktune}
            - {name: tokens, mountPath: /etc/disktune, readOnly: true}
          ports: [{name: grpc, containerPort: 50051}]
          # NOT_SERVING for the service from the start of a drain (SIGTERM), so no new work comes.
          readinessProbe:
            grpc: {port: 50051, service: disktune.v1.PackingService}
            periodSeconds: 10
          # The server listens once every stored session is restored and verified (about 2 s a
          # 10^6-disk session): give a large store time before liveness counts.
          startupProbe: {grpc: {port: 50051}, periodSeconds: 5, failureThreshold: 60}
          livenessProbe: {grpc: {port: 50051}, periodSeconds: 20}
          resources:
            # A request at the budget keeps the scheduler from overcommitting the node below it.
            requests: {cpu: "1", memory: 6Gi}
            limits: {memory: 8Gi}
---
apiVersion: v1
kind: Service
metadata:
  name: disktune
spec:
  selector: {app: disktune}
  ports: [{name: grpc, port: 50051, targetPort: grpc}]
