# Scales the servers on CPU (utilization is relative to the container's 500m request).
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: apsis
  labels:
    app.kubernetes.io/name: apsis
    app.kubernetes.io/component: server
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: apsis
  minReplicas: 3
  maxReplicas: 12
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 0
      policies:
        - type: Pods
          value: 4
          periodSeconds: 30
    scaleDown:
      # Sweeps come in bursts: keep capacity for 5 minutes before shrinking.
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
