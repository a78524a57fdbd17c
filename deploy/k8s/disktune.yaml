# A single stateful replica: sessions live in memory, so the Service must not spread one
# client's calls over several pods. Scale by running more Deployments, one per tenant.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: disktune
  labels: {app: disktune}
spec:
  replicas: 1
  selector:
    matchLabels: {app: disktune}
  template:
    metadata:
      labels: {app: disktune}
    spec:
      terminationGracePeriodSeconds: 15  # disktuned drains in-flight calls on SIGTERM
      securityContext: {runAsNonRoot: true, runAsUser: 10001}
      containers:
        - name: disktuned
          image: disktune:latest
          args: ["--max-disks-per-session", "5000000", "--max-sessions", "64"]
          ports: [{name: grpc, containerPort: 50051}]
          readinessProbe: {grpc: {port: 50051}, periodSeconds: 10}
          livenessProbe: {grpc: {port: 50051}, periodSeconds: 20}
          resources:
            requests: {cpu: "1", memory: 2Gi}
            limits: {memory: 8Gi}
---
apiVersion: v1
kind: Service
metadata:
  name: disktune
spec:
  selector: {app: disktune}
  ports: [{name: grpc, port: 50051, targetPort: grpc}]
