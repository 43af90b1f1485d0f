#!/bin/sh
# A standalone coordinator with adaptive rounds and one remote worker: the worker stays
# connected through the rounds (the coordinator answers its heartbeats while it plans them)
# and gets its Shutdown only after the last round.
#   coordinator_adaptive.sh GAITSWEEP CONFIG
set -u
. "$(dirname "$0")/coordinator_endpoint.sh"
GS=$1
SOURCE_CONFIG=$2
rm -f coord_adaptive.db coord_adaptive.db-wal coord_adaptive.db-shm coord_adaptive.err
CONFIG=coord_adaptive.toml
URDF=$(cd "$(dirname "$SOURCE_CONFIG")" && pwd)/../models/biped6.urdf
sed -e "s|^urdf = .*|urdf = \"$URDF\"|" -e 's/^starts_per_point = [0-9]*/starts_per_point = 1/' "$SOURCE_CONFIG" > $CONFIG
printf '\n[sweep.adaptive]\nrounds = 2\npoints_per_round = 2\ncandidates = 12\n' >> $CONFIG
"$GS" coordinator --config $CONFIG --db coord_adaptive.db --bind 'tcp://127.0.0.1:*' --no-learn --no-validate \
  --no-report 2> coord_adaptive.err > /dev/null &
C=$!
coordinator_endpoint coord_adaptive.err $C
"$GS" worker --connect "$EP" --give-up 20
echo "worker exit=$?"
wait $C
echo "coordinator exit=$?"
grep 'adaptive' coord_adaptive.err
sqlite3 coord_adaptive.db "SELECT 'adaptive points', COUNT(*) FROM point WHERE origin = 'adaptive'"
