# Voluntary disruptions (node drains, upgrades) take at most one server at a time.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: apsis
  labels:
    app.kubernetes.io/name: apsis
    app.kubernetes.io/component: server
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: apsis
      app.kubernetes.io/component: server
