# Two neurosym-server replicas behind the zenohd Service (client mode), their settings from a
# ConfigMap (the TOML of deploy/server.example.toml; NEUROSYM_* variables override it), the models
# from a PersistentVolumeClaim (read-only here; write new files as NAME.safetensors.tmp, then
# rename). Readiness and liveness run `neurosym-server probe`, which asks this pod's replica
# only: readiness fails unless it is `ok`; liveness (`--live`) only when it does not answer, so a
# degraded replica (a rejected file, a queue near capacity) or a draining one is not restarted.
# Clients find replicas by their zenoh liveliness tokens, not by a Service.
apiVersion: v1
kind: ConfigMap
metadata:
  name: neurosym-server
  labels: {app.kubernetes.io/name: neurosym-server, app.kubernetes.io/part-of: neurosym}
data:
  server.toml: |
    models_dir = "/models"
    poll_interval_ms = 1000
    default_model = "default"
    workers = 1
    queue_capacity = 256
    probe_listen = "127.0.0.1:7449"
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: neurosym-models
  labels: {app.kubernetes.io/part-of: neurosym}
spec:
  # Many replicas (and the trainer) mount it: a ReadWriteMany storage class is needed across
  # nodes (ReadWriteOnce works while every pod runs on one node).
  accessModes: [ReadWriteMany]
  resources:
    requests: {storage: 1Gi}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: neurosym-server
  labels: {app.kubernetes.io/name: neurosym-server, app.kubernetes.io/part-of: neurosym}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: neurosym-server}
  strategy:
    type: RollingUpdate
    rollingUpdate: {maxUnavailable: 0, maxSurge: 1}
  template:
    metadata:
      labels: {app.kubernetes.io/name: neurosym-server, app.kubernetes.io/part-of: neurosym}
    spec:
      # SIGTERM drains: the token goes first, queued queries are answered, then it exits.
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: neurosym-server
          image: neurosym-server:latest
          imagePullPolicy: IfNotPresent
          args: ["-e", "tcp/zenohd:7447"]
          env:
            - {name: NEUROSYM_SERVE_CONFIG, value: /etc/neurosym/config/server.toml}
            - {name: NEUROSYM_PROBE_LISTEN, value: "127.0.0.1:7449"}
            - {name: RUST_LOG, value: "info,zenoh=warn"}
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {cpu: "1", memory: 1Gi}
          securityContext:
            readOnlyRootFilesystem: true
            allowPrivilegeEscalation: false
            capabilities: {drop: [ALL]}
          readinessProbe:
            exec: {command: ["/usr/local/bin/neurosym-server", "probe"]}
            periodSeconds: 2
            timeoutSeconds: 3
            failureThreshold: 1
          livenessProbe:
            exec: {command: ["/usr/local/bin/neurosym-server", "probe", "--live"]}
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          volumeMounts:
            - {name: config, mountPath: /etc/neurosym/config, readOnly: true}
            - {name: models, mountPath: /models, readOnly: true}
      volumes:
        - name: config
          configMap: {name: neurosym-server}
        - name: models
          persistentVolumeClaim: {claimName: neurosym-models, readOnly: true}
