# Workers: stateless, scaled by replicas (one per core is a good start: each solve is
# single-threaded). They need no files; the coordinator sends the problem.
#   kubectl create secret generic gaitsweep-curve-worker --from-file=keys/worker.key \
#     --from-file=keys/worker.pub --from-file=keys/coordinator.pub
#   kubectl scale deployment gaitsweep-worker --replicas=64
apiVersion: apps/v1
kind: Deployment
metadata:
  name: gaitsweep-worker
spec:
  replicas: 8
  selector:
    matchLabels: {app: gaitsweep-worker}
  template:
    metadata:
      labels: {app: gaitsweep-worker}
    spec:
      containers:
        - name: worker
          image: gaitsweep:latest
          args: ["worker", "--connect", "tcp://gaitsweep-coordinator:5555", "--curve-dir", "/keys"]
          volumeMounts:
            - {name: keys, mountPath: /keys, readOnly: true}
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {cpu: "1"}
      volumes:
        - name: keys
          secret: {secretName: gaitsweep-curve-worker, defaultMode: 0400}
