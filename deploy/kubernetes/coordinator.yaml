# The coordinator: one replica (it owns the SQLite database), a ReadWriteOnce volume on
# block storage for the database (WAL must not sit on NFS), and a Service for the workers.
# Create the config and the CURVE keys first (see deploy/README.md):
#   kubectl create configmap gaitsweep-config --from-file=sweep.toml=configs/paper.toml \
#     --from-file=biped6.urdf=models/biped6.urdf
#   kubectl create secret generic gaitsweep-curve-coordinator --from-file=keys/coordinator.key \
#     --from-file=keys/coordinator.pub --from-file=keys/worker.pub
apiVersion: v1
kind: Service
metadata:
  name: gaitsweep-coordinator
spec:
  selector: {app: gaitsweep-coordinator}
  ports:
    - {name: zmq, port: 5555, targetPort: 5555}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: gaitsweep-coordinator
spec:
  serviceName: gaitsweep-coordinator
  replicas: 1
  selector:
    matchLabels: {app: gaitsweep-coordinator}
  template:
    metadata:
      labels: {app: gaitsweep-coordinator}
    spec:
      containers:
        - name: coordinator
          image: gaitsweep:latest
          args: ["coordinator", "--config", "/config/sweep.toml", "--db", "/data/gaitsweep.db",
                 "--bind", "tcp://0.0.0.0:5555", "--curve-dir", "/keys"]
          ports: [{containerPort: 5555, name: zmq}]
          volumeMounts:
            - {name: data, mountPath: /data}
            - {name: config, mountPath: /config, readOnly: true}
            - {name: keys, mountPath: /keys, readOnly: true}
          resources:
            requests: {cpu: "500m", memory: 256Mi}
      volumes:
        - name: config
          configMap: {name: gaitsweep-config}
        - name: keys
          secret: {secretName: gaitsweep-curve-coordinator, defaultMode: 0400}
  volumeClaimTemplates:
    - metadata: {name: data}
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests: {storage: 10Gi}
