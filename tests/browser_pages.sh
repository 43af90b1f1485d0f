#!/usr/bin/env bash
# The dashboard of a live synthetic sweep and the report of the finished one, in a real
# browser (headless Chromium through Selenium and chromedriver):
#   - every chart renders with data marks, the pages log no console error, data never run as
#     code (the config carries '</script><img onerror>' markup, and so does a failure reason);
#   - the progress number changes while the sweep runs;
#   - the sweep completes with the dashboard polling, and its database passes integrity_check.
# Screenshots go to WORK/shots. Exit 77 when the browser stack is missing.
#
#   browser_pages.sh GAITSWEEP SOURCE_DIR WORK_DIR
set -euo pipefail
gs=$1 src=$2 work=$3
py=${GAITSWEEP_SYSTEM_PYTHON:-/usr/bin/python3}
[[ -x $py ]] || py=python3
"$py" -c "import selenium" 2>/dev/null || { echo "SKIP: python3-selenium is not installed"; exit 77; }
command -v chromium >/dev/null || { echo "SKIP: chromium is not installed"; exit 77; }
command -v chromedriver >/dev/null || [[ -x /usr/bin/chromedriver ]] || { echo "SKIP: chromedriver is not installed"; exit 77; }
check="$src/tests/browser/check_page.py"

rm -rf "$work"
mkdir -p "$work/shots"
cd "$work"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap cleanup EXIT

hostile='</script><img src=x onerror="window.gsPwned=1">'
cat > sweep.toml <<TOML
# $hostile <b>not bold</b>
[robot]
urdf = "$src/models/biped6.urdf"
[sweep]
solver = "synthetic"
synthetic_seconds = 0.2
starts_per_point = 2
[sweep.grid]
ks = { min = 0.0, max = 1.2, points = 7 }
kt = { min = 0.5, max = 1.0, points = 5 }
TOML

"$gs" run --config sweep.toml --db live.db --workers 2 > run.log 2>&1 &
run=$!
pids+=("$run")
for _ in $(seq 1 100); do
  [[ -s live.db ]] && [[ $(sqlite3 live.db "SELECT COUNT(*) FROM point" 2>/dev/null || echo 0) -gt 0 ]] && break
  sleep 0.1
done
"$gs" dashboard --db live.db --bind 127.0.0.1:0 --poll 0.5 > dashboard.log 2>&1 &
pids+=($!)
for _ in $(seq 1 50); do grep -q "http://" dashboard.log && break; sleep 0.1; done
url=$(grep -o 'http://[0-9.:]*/' dashboard.log)
echo "dashboard at $url while the sweep runs"

"$py" "$check" dashboard "$url" --shots shots --progress-change 20 --wait-finished 180 --min-charts 4 \
  --expect-text "#config-box-body=$hostile"

set +e
wait "$run"
rc=$?
set -e
pids=("${pids[@]:1}")
[[ $rc -eq 0 ]] || { echo "FAIL: the sweep exited $rc with the dashboard polling"; cat run.log; exit 1; }
integrity=$(sqlite3 live.db "PRAGMA integrity_check")
not_done=$(sqlite3 live.db "SELECT COUNT(*) FROM task WHERE status != 'done'")
echo "sweep exit $rc, integrity_check $integrity, tasks not done $not_done"
[[ $integrity == ok && $not_done -eq 0 ]] || { echo "FAIL: database after the sweep"; exit 1; }

# The report `run` wrote at the end.
grep -q "report: live.db.report/index.html" run.log || { echo "FAIL: run wrote no report"; cat run.log; exit 1; }
"$py" "$check" report "file://$work/live.db.report/index.html" --shots shots/live_report \
  --expect-absent table1 table2 density parameters branches rollouts zmp_tracking
for f in convergence solve_time cost_surface; do
  [[ -s live.db.report/figures/$f.svg && -s live.db.report/figures/$f.png ]] || { echo "FAIL: figure $f missing"; exit 1; }
done

# A failure reason that carries markup, on a copy (the dashboard and the report show it as text).
sqlite3 live.db ".backup hostile.db"
sqlite3 hostile.db "UPDATE task SET status = 'failed', failure_reason = '$hostile' WHERE id = 1"
"$gs" report --db hostile.db --no-figures > /dev/null
"$py" "$check" report "file://$work/hostile.db.report/index.html" --shots shots/hostile_report \
  --expect-text "#section-sweep=$hostile"
"$gs" dashboard --db hostile.db --bind 127.0.0.1:0 > dashboard2.log 2>&1 &
pids+=($!)
for _ in $(seq 1 50); do grep -q "http://" dashboard2.log && break; sleep 0.1; done
url2=$(grep -o 'http://[0-9.:]*/' dashboard2.log)
"$py" "$check" dashboard "$url2" --shots shots/hostile_dashboard --min-charts 3 \
  --expect-text "#failures-box-body=$hostile"
echo "browser pages ok"
