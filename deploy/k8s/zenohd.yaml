# The zenohd router (image from deploy/docker/build.sh, loaded into the cluster's nodes or pushed
# to the cluster's registry) and its Service: replicas and planners connect to tcp/zenohd:7447.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: zenohd
  labels: {app.kubernetes.io/name: zenohd, app.kubernetes.io/part-of: neurosym}
spec:
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/name: zenohd}
  template:
    metadata:
      labels: {app.kubernetes.io/name: zenohd, app.kubernetes.io/part-of: neurosym}
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      containers:
        - name: zenohd
          image: zenohd:latest
          imagePullPolicy: IfNotPresent
          args: ["-c", "/etc/neurosym/zenohd.json5"]
          ports:
            - {name: zenoh, containerPort: 7447, protocol: TCP}
          resources:
            requests: {cpu: 500m, memory: 64Mi}
            limits: {cpu: "1", memory: 256Mi}
          securityContext:
            readOnlyRootFilesystem: true
            allowPrivilegeEscalation: false
            capabilities: {drop: [ALL]}
          readinessProbe:
            tcpSocket: {port: zenoh}
            periodSeconds: 2
          livenessProbe:
            tcpSocket: {port: zenoh}
            periodSeconds: 5
            failureThreshold: 3
---
apiVersion: v1
kind: Service
metadata:
  name: zenohd
  labels: {app.kubernetes.io/name: zenohd, app.kubernetes.io/part-of: neurosym}
spec:
  selector: {app.kubernetes.io/name: zenohd}
  ports:
    - {name: zenoh, port: 7447, targetPort: zenoh, protocol: TCP}
