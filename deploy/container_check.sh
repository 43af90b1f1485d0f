#!/usr/bin/env bash
# Builds the container image without any registry and runs the main job in it:
#   1. a debian:12 base image made from Debian's packages (debootstrap, minbase), imported;
#   2. deploy/Containerfile built from a clean export of HEAD (git archive);
#   3. `gaitsweep run` on the default config inside, the database on a mounted volume.
#
#   deploy/container_check.sh [WORK_DIR]        (podman; root, or rootless with subuids)
#
# Podman on hosts like our CI machines needs two settings, which the script passes:
#   - no default ulimits (crun: "setrlimit `RLIMIT_NOFILE`: Operation not permitted");
#   - the runc runtime where cgroups are in hybrid mode (crun: "cgroups in hybrid mode not
#     supported").
# It takes 20–30 minutes on 2 cores (the image runs deploy/setup.sh: packages and a build).
set -euo pipefail
src=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
work=${1:-/tmp/gaitsweep-container}
mkdir -p "$work/data"
chmod 777 "$work/data"  # the image's user writes the database there
command -v podman >/dev/null || { echo "container_check: podman is not installed (apt install podman runc debootstrap)" >&2; exit 2; }
printf '[containers]\ndefault_ulimits = []\n' > "$work/containers.conf"
export CONTAINERS_CONF=$work/containers.conf
runtime=()
command -v runc >/dev/null && runtime=(--runtime=runc)

if ! podman image exists localhost/debian:12; then
  if [[ ! -x $work/rootfs/bin/bash ]]; then
    command -v debootstrap >/dev/null || { echo "container_check: needs debootstrap for the base image" >&2; exit 2; }
    echo "container_check: debian:12 base image from Debian's packages (debootstrap)"
    debootstrap --variant=minbase bookworm "$work/rootfs" http://deb.debian.org/debian
  fi
  tar -C "$work/rootfs" -c . | podman import --change 'CMD ["/bin/bash"]' - localhost/debian:12
fi

rm -rf "$work/context"
mkdir -p "$work/context"
git -C "$src" archive HEAD | tar -x -C "$work/context"
# Vega, which the build downloads over HTTPS, comes from the host: a container does not
# trust the certificate authorities the host was given (e.g. a proxy's). Checked by its hash.
vega=build/_deps/vega-5.30.0/package/build/vega.min.js
if [[ -f $src/$vega ]]; then
  mkdir -p "$work/context/$(dirname "$vega")"
  cp "$src/$vega" "$work/context/$vega"
fi
echo "container_check: building the image from $(git -C "$src" rev-parse --short HEAD)"
podman "${runtime[@]}" build --network=host -f deploy/Containerfile -t localhost/gaitsweep:check "$work/context"
echo "container_check: the main job inside"
podman "${runtime[@]}" run --rm --network=host -v "$work/data:/data" localhost/gaitsweep:check \
  run --config /opt/gaitsweep/configs/default.toml --db /data/gaitsweep.db --model /data/gaitsweep.model
sqlite3 "$work/data/gaitsweep.db" "SELECT status, COUNT(*) FROM task GROUP BY status"
echo "container_check: ok"
