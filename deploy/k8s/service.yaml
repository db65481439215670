# Headless Service: DNS returns one A record per ready pod, so `apsis --server
# dns:///apsis.<namespace>.svc.cluster.local:50051` balances calls round-robin over every replica
# on the client side (a ClusterIP would pin each long-lived HTTP/2 connection to one pod).
apiVersion: v1
kind: Service
metadata:
  name: apsis
  labels:
    app.kubernetes.io/name: apsis
    app.kubernetes.io/component: server
spec:
  clusterIP: None
  publishNotReadyAddresses: false
  selector:
    app.kubernetes.io/name: apsis
    app.kubernetes.io/component: server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
