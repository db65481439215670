# Apsis gRPC servers. Apply with the rest of this folder: kubectl apply -f deploy/k8s/
#
# Shutdown budget (all seconds):
#   preStop sleep 5 (the pod leaves the headless Service's DNS before the server stops)
#   + server --shutdown-grace-s 20 (in-flight calls finish, then exit 0)
#   = 25 < terminationGracePeriodSeconds 40, so the kubelet never SIGKILLs a draining server.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: apsis
  labels:
    app.kubernetes.io/name: apsis
    app.kubernetes.io/component: server
spec:
  replicas: 3
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: apsis
      app.kubernetes.io/component: server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: apsis
        app.kubernetes.io/component: server
      annotations:
        # For Prometheus set up with the common kubernetes-pods scrape config.
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      terminationGracePeriodSeconds: 40
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: apsis
              app.kubernetes.io/component: server
      containers:
        - name: apsis-server
          # Built from deploy/Dockerfile; push it to your registry and put its path here.
          image: apsis:0.1.0
          imagePullPolicy: IfNotPresent
          args:
            - --listen
            - 0.0.0.0:50051
            - --log-format
            - json
            - --shutdown-grace-s
            - "20"
            - --metrics-listen
            - 0.0.0.0:9090
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: metrics
              containerPort: 9090
              protocol: TCP
          resources:
            # A sweep uses both cores of a worker; the HPA scales on the CPU request.
            requests:
              cpu: 500m
              memory: 128Mi
            limits:
              cpu: "2"
              memory: 512Mi
          # Native gRPC probes call grpc.health.v1.Health/Check on the server itself. The server
          # reports NOT_SERVING as soon as it receives SIGTERM, so readiness drops at once.
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 2
            failureThreshold: 15
          readinessProbe:
            grpc:
              port: 50051
              service: apsis.v1.TransferPlannerService
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 1
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            preStop:
              exec:
                command: ["sleep", "5"]
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
