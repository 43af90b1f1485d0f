#!/bin/sh
# A standalone coordinator with adaptive rounds and one remote worker: the worker stays
# connected through the rounds (the coordinator answers its heartbeats while it plans them)
# and gets its Shutdown only after the last round.
#   coordinator_adaptive.sh GAITSWEEP CONFIG
set -u
. "$(dirname "$0")/coordinator_endpoint.sh"
serve_rounds "$1" "$2" coord_adaptive "$(printf '[sweep.adaptive]\nrounds = 2\npoints_per_round = 2\ncandidates = 12')"
grep 'adaptive' coord_adaptive.err
sqlite3 coord_adaptive.db "SELECT 'adaptive points', COUNT(*) FROM point WHERE origin = 'adaptive'"
