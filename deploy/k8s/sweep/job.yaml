# A large thrust sweep spread over the cluster as an Indexed Job (see deploy/README.md).
#
# Each of the `completions` pods takes the strided slice of APSIS_SWEEP_THRUST_LEVELS that
# belongs to its JOB_COMPLETION_INDEX (levels i, i+N, i+2N, ... for N = APSIS_SWEEP_SLICES), so
# the slow low-thrust levels are spread over every slice, and runs `apsis sweep --fan-out` on it
# against the headless Service: the client resolves every server pod (dns:///) and spreads the
# slice's PlanTransfer calls round-robin over them.
# Every pod prints its rows as CSV; collect them with
#   kubectl logs -l job-name=apsis-sweep --tail=-1 --prefix
# Keep APSIS_SWEEP_SLICES equal to spec.completions.
apiVersion: batch/v1
kind: Job
metadata:
  name: apsis-sweep
  labels:
    app.kubernetes.io/name: apsis
    app.kubernetes.io/component: sweep
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 4
  # A failed slice is retried (on another pod) up to this many times in total.
  backoffLimit: 8
  activeDeadlineSeconds: 3600
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app.kubernetes.io/name: apsis
        app.kubernetes.io/component: sweep
    spec:
      restartPolicy: Never
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: sweep
          image: apsis:0.1.0
          imagePullPolicy: IfNotPresent
          env:
            - name: POD_NAMESPACE
              valueFrom:
                fieldRef:
                  fieldPath: metadata.namespace
            - name: APSIS_SERVER
              value: dns:///apsis.$(POD_NAMESPACE).svc.cluster.local:50051
            - name: APSIS_SWEEP_SLICES
              value: "8"
            # Concurrent PlanTransfer calls per slice, round-robin over the server pods.
            - name: APSIS_SWEEP_FAN_OUT
              value: "4"
            # Thrust-to-mass levels (N/kg): four per decade over the paper's seven decades.
            - name: APSIS_SWEEP_THRUST_LEVELS
              value: >-
                0.01,0.0178,0.0316,0.0562,0.1,0.178,0.316,0.562,1,1.78,3.16,5.62,10,17.8,31.6,
                56.2,100,178,316,562,1000,1780,3160,5620,10000,17800,31600,56200,100000
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              slice=""
              i=0
              for level in $(echo "$APSIS_SWEEP_THRUST_LEVELS" | tr ',' ' '); do
                if [ $((i % APSIS_SWEEP_SLICES)) -eq "$JOB_COMPLETION_INDEX" ]; then
                  slice="${slice:+$slice,}$level"
                fi
                i=$((i + 1))
              done
              echo "slice $JOB_COMPLETION_INDEX/$APSIS_SWEEP_SLICES: $slice" >&2
              [ -n "$slice" ] || exit 0
              exec apsis --format csv --timeout 1800 sweep --fan-out "$APSIS_SWEEP_FAN_OUT" \
                --thrust-levels "$slice"
          resources:
            requests:
              cpu: 50m
              memory: 32Mi
            limits:
              cpu: 500m
              memory: 128Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
