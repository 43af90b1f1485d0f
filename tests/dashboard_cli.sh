#!/usr/bin/env bash
# The dashboard cannot write, and refuses bad input:
#   - on a finished database, the file's bytes (sha256) are unchanged after a minute of
#     polling every endpoint;
#   - unknown paths (and paths that try to leave the report directory) get 404;
#   - a missing or foreign database, a bad --bind and a port in use exit 2 with a message
#     naming them; `report` refuses the same databases and an unwritable --out.
#
#   dashboard_cli.sh GAITSWEEP SOURCE_DIR WORK_DIR [POLL_SECONDS]
set -euo pipefail
gs=$1 src=$2 work=$3 poll_for=${4:-60}
rm -rf "$work"
mkdir -p "$work"
cd "$work"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }

cat > sweep.toml <<TOML
[robot]
urdf = "$src/models/biped6.urdf"
[sweep]
solver = "synthetic"
starts_per_point = 2
[sweep.grid]
ks = { min = 0.0, max = 1.2, points = 4 }
kt = { min = 0.5, max = 1.0, points = 3 }
TOML
"$gs" run --config sweep.toml --db done.db --workers 1 > run.log 2>&1 || fail "the sweep: $(tail -3 run.log)"
[[ -d done.db.report ]] || fail "run wrote no report"
before=$(sha256sum done.db | cut -d' ' -f1)

"$gs" dashboard --db done.db --bind 127.0.0.1:0 --poll 0.2 > dashboard.log 2>&1 &
pids+=($!)
for _ in $(seq 1 50); do grep -q "http://" dashboard.log && break; sleep 0.1; done
url=$(grep -o 'http://[0-9.:]*/' dashboard.log) || fail "no dashboard: $(cat dashboard.log)"
port=${url##*:}
port=${port%/}

code() { curl -s -o /dev/null -w '%{http_code}' "$@"; }
for path in / /assets/vega.min.js /assets/charts.js /assets/dashboard.js /assets/page.css /api/config \
            /api/progress /api/points /api/solve_times /api/workers /api/failures /api/report /report/ \
            /report/figures/convergence.png /report/figures/convergence.svg; do
  c=$(code "$url${path#/}")
  [[ $c == 200 ]] || fail "GET $path: HTTP $c"
done
for path in /nope /api/nope /assets/../api/progress.x /report/figures/../../done.db /report/figures/..%2F..%2Fdone.db \
            /report/figures/x.exe /report/index.json /report/figures/.hidden.png /favicon.ico; do
  c=$(code --path-as-is "$url${path#/}")
  [[ $c == 404 ]] || fail "GET $path: HTTP $c, expected 404"
done
c=$(code -X POST --data "x=1" "$url""api/progress")
[[ $c == 404 || $c == 405 ]] || fail "POST /api/progress: HTTP $c"
curl -s -D - -o /dev/null "$url" | grep -qi "^Content-Security-Policy: default-src 'none'" || fail "no CSP on /"
progress=$(curl -s "$url""api/progress")
echo "$progress" | grep -q '"finished":true' || fail "progress of a finished sweep: $progress"
echo "$progress" | grep -q '"settled":' || fail "progress without settled: $progress"
curl -s "$url""api/report" | grep -q '"exists":true' || fail "the report is not listed"
echo "endpoints ok: 200 for the documented, 404 for the rest"

# A second dashboard on the same port is refused, naming the address.
out=$("$gs" dashboard --db done.db --bind "127.0.0.1:$port" 2>&1) && fail "a second dashboard on port $port started"
rc=$?
[[ $rc -eq 2 && $out == *"127.0.0.1:$port"*"cannot listen"* ]] || fail "port in use: exit $rc: $out"
echo "port in use: exit 2: $out"

# A minute of polling every endpoint, then the same bytes.
end=$((SECONDS + poll_for))
n=0
while ((SECONDS < end)); do
  for path in api/progress api/points api/solve_times api/workers api/failures api/report api/config; do
    curl -s -o /dev/null "$url$path"
    n=$((n + 1))
  done
  sleep 0.2
done
after=$(sha256sum done.db | cut -d' ' -f1)
[[ $before == "$after" ]] || fail "done.db changed under $n requests: $before -> $after"
echo "sha256 unchanged after $n requests in $poll_for s: $after"
[[ $(sqlite3 done.db "PRAGMA integrity_check") == ok ]] || fail "integrity_check"

# Bad input: exit 2, the subject named.
expect2() {
  local what=$1 pattern=$2
  shift 2
  set +e
  out=$("$@" 2>&1)
  rc=$?
  set -e
  [[ $rc -eq 2 && $out == *$pattern* ]] || fail "$what: exit $rc: $out"
  echo "$what: exit 2: ${out%%$'\n'*}"
}
echo "not a database" > text.db
sqlite3 foreign.db "CREATE TABLE foo (x INTEGER); INSERT INTO foo VALUES (1)"
expect2 "dashboard, missing database" "missing.db" "$gs" dashboard --db missing.db --bind 127.0.0.1:0
expect2 "dashboard, text file" "text.db" "$gs" dashboard --db text.db --bind 127.0.0.1:0
expect2 "dashboard, foreign database" "foreign.db" "$gs" dashboard --db foreign.db --bind 127.0.0.1:0
expect2 "dashboard, bad --bind" "--bind 'localhost'" "$gs" dashboard --db done.db --bind localhost
expect2 "dashboard, bad port" "--bind '127.0.0.1:99999'" "$gs" dashboard --db done.db --bind 127.0.0.1:99999
expect2 "dashboard, host not local" "--bind '203.0.113.7:8080'" "$gs" dashboard --db done.db --bind 203.0.113.7:8080
expect2 "report, missing database" "missing.db" "$gs" report --db missing.db
expect2 "report, foreign database" "foreign.db" "$gs" report --db foreign.db
mkdir -p ro && touch ro/file
expect2 "report, --out under a file" "ro/file/x" "$gs" report --db done.db --out ro/file/x --no-figures
[[ $(sha256sum done.db | cut -d' ' -f1) == "$before" ]] || fail "done.db changed"
echo "dashboard cli ok"
