#!/usr/bin/env bash
# The deployment recipes parse: Kubernetes YAML (with Debian's python3-yaml), the Slurm and
# setup scripts as bash, and the container recipe builds with the project's own set-up.
set -euo pipefail
src=$1
/usr/bin/python3 - "$src" <<'PY'
import sys, yaml
src = sys.argv[1]
kinds = []
for name in ("coordinator.yaml", "workers.yaml"):
    for doc in yaml.safe_load_all(open(f"{src}/deploy/kubernetes/{name}")):
        kinds.append(doc["kind"])
        if doc["kind"] == "StatefulSet":
            assert doc["spec"]["replicas"] == 1, "one coordinator replica"
            modes = doc["spec"]["volumeClaimTemplates"][0]["spec"]["accessModes"]
            assert modes == ["ReadWriteOnce"], modes
assert sorted(kinds) == ["Deployment", "Service", "StatefulSet"], kinds
print("kubernetes:", ", ".join(sorted(kinds)))
PY
bash -n "$src/deploy/slurm/sweep.sbatch"
bash -n "$src/deploy/setup.sh"
bash -n "$src/deploy/container_check.sh"
grep -q "deploy/setup.sh" "$src/deploy/Containerfile"
grep -q "^FROM debian:12" "$src/deploy/Containerfile"
for unit in "$src"/deploy/systemd/*.service; do grep -q "^ExecStart=/usr/local/bin/gaitsweep" "$unit"; done
echo "deploy recipes ok"
