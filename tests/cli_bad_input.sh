#!/bin/sh
# Bad input on the command line and bad files given as databases: every case exits 2 with a
# message that names the flag or the file, and no file is created or changed.
#   cli_bad_input.sh GAITSWEEP MODEL_FILE     (run in a scratch folder of the build tree)
set -u
GS=$1
MODEL=$2
failures=0
here=$(pwd)
scratch="$here/bad_input"
rm -rf "$scratch"
mkdir -p "$scratch"
cd "$scratch" || exit 1

# expect CODE SUBSTRING COMMAND...: runs the command, checks its exit code and that its
# output holds SUBSTRING.
expect() {
  want_code=$1
  want_text=$2
  shift 2
  out=$(timeout 30 "$@" 2>&1)
  code=$?
  if [ "$code" -ne "$want_code" ] || ! printf '%s' "$out" | grep -qF -- "$want_text"; then
    echo "FAIL: $* -> exit $code (want $want_code), output:"
    printf '%s\n' "$out" | head -5
    echo "  (wanted the text: $want_text)"
    failures=$((failures + 1))
  else
    echo "ok: $*"
  fi
}

printf 'ks,kt\n' > foreign.csv
sqlite3 foreign.db "CREATE TABLE t (x); INSERT INTO t VALUES (1);"
: > empty.urdf
before=$(md5sum foreign.db)

# Flags: finite numbers in range, written in full.
expect 2 "--ks: 'nan' is not a finite number" "$GS" best --db foreign.db --ks nan --kt 0.8
expect 2 "--ks: '1e308' is out of range" "$GS" predict --model "$MODEL" --ks 1e308 --kt 0.8
expect 2 "--kt: 'inf' is not a finite number" "$GS" predict --model "$MODEL" --ks 0.5 --kt inf
expect 2 "--dt: 'nan' is not a finite number" "$GS" predict --model "$MODEL" --ks 0.5 --kt 0.8 --dt nan
expect 2 "--dt: 'nan' is not a finite number" "$GS" solve --dt nan
expect 2 "--ks: '' is not a number" "$GS" solve --ks ''
expect 2 "--seed: '-1' is not a whole number" "$GS" solve --seed -1
expect 2 "--seed: '1.5' is not a whole number" "$GS" solve --seed 1.5
expect 2 "--give-up: '-1' is out of range" "$GS" worker --connect tcp://127.0.0.1:5 --give-up -1
expect 2 "--give-up: 'nan' is not a finite number" "$GS" worker --connect tcp://127.0.0.1:5 --give-up nan
expect 2 "--connect 'tcp://127.0.0.1:99999': port 99999 is out of range" "$GS" worker --connect tcp://127.0.0.1:99999
expect 2 "--config-hash: 'xyz' is not a hash" "$GS" worker --connect tcp://127.0.0.1:5 --config-hash xyz
expect 2 "--task: '-3' is not a whole number" "$GS" retry --db foreign.db --task -3

# Databases: foreign, empty and text files are refused by name and left as they were.
expect 2 "database 'foreign.db' is not a gaitsweep database" "$GS" status --db foreign.db
expect 2 "database 'foreign.db' is not a gaitsweep database" "$GS" best --db foreign.db
expect 2 "database 'foreign.db' is not a gaitsweep database" "$GS" export --db foreign.db --out x.model
expect 2 "database 'foreign.db' is not a gaitsweep database" "$GS" coordinator --db foreign.db --bind 'tcp://127.0.0.1:*' \
  --config "$GAITSWEEP_SOURCE_DIR/configs/default.toml"
expect 2 "database 'foreign.db' is not a gaitsweep database" "$GS" retry --db foreign.db

# [sweep.adaptive]: a bad key names the table, the key, the value and what is allowed.
cp "$GAITSWEEP_SOURCE_DIR/configs/default.toml" adaptive_bad.toml
sed -i "s|^urdf = .*|urdf = \"$GAITSWEEP_SOURCE_DIR/models/biped6.urdf\"|" adaptive_bad.toml
printf '\n[sweep.adaptive]\nrounds = 2\ncriterion = "luck"\n' >> adaptive_bad.toml
expect 2 '[sweep.adaptive] criterion = "luck": allowed: variance, cv_error, violation, violation_distance' "$GS" run --config adaptive_bad.toml --db adaptive_bad.db
sed -i 's/^criterion = "luck"/budget_points = 5/' adaptive_bad.toml
expect 2 "[sweep.adaptive] budget_points = 5: must exceed the initial grid's 12 points" "$GS" coordinator --config adaptive_bad.toml --db adaptive_bad.db --bind 'tcp://127.0.0.1:*'
[ -e adaptive_bad.db ] && { echo "FAIL: a bad config created its database"; failures=$((failures + 1)); }
expect 2 "--points: Value 0 not in range" "$GS" assess --model "$MODEL" --points 0
expect 2 "database 'empty.urdf' is an empty file" "$GS" status --db empty.urdf
expect 2 "database 'empty.urdf' is an empty file" "$GS" coordinator --db empty.urdf --bind 'tcp://127.0.0.1:*' \
  --config "$GAITSWEEP_SOURCE_DIR/configs/default.toml"
expect 2 "database 'foreign.csv' is not a SQLite database" "$GS" best --db foreign.csv
expect 2 "URDF 'empty.urdf': the file is empty" "$GS" robot --urdf empty.urdf
expect 2 "is a directory" "$GS" robot --urdf "$scratch"

# Rollouts: a source, a database or model that is one, a range, a writable log.
expect 2 "database 'foreign.db' is not a gaitsweep database" "$GS" rollout --db foreign.db --ks 0.4 --kt 0.79
expect 2 "foreign.csv" "$GS" rollout --model foreign.csv --ks 0.4 --kt 0.79
expect 2 "excludes" "$GS" rollout --db foreign.db --model "$MODEL" --ks 0.4 --kt 0.79
expect 2 "--steps" "$GS" rollout --model "$MODEL" --ks 0.4 --kt 0.79 --steps 0
expect 2 "--log: cannot write '/nonexistent/x.csv'" "$GS" rollout --model "$MODEL" --ks 0.4 --kt 0.79 --log /nonexistent/x.csv
expect 2 "--kt: 'inf' is not a finite number" "$GS" rollout --model "$MODEL" --ks 0.4 --kt inf
expect 2 "outside the trained range" "$GS" rollout --model "$MODEL" --ks 1.4 --kt 0.79 --strict
expect 2 "database 'foreign.db' is not a gaitsweep database" "$GS" validate --db foreign.db
expect 2 "--workers" "$GS" validate --db foreign.db --workers 0

if [ "$(md5sum foreign.db)" != "$before" ]; then echo "FAIL: foreign.db changed"; failures=$((failures + 1)); fi
if [ -s empty.urdf ]; then echo "FAIL: empty.urdf was written"; failures=$((failures + 1)); fi
for f in foreign.db-wal foreign.db-shm foreign.db.lock empty.urdf.lock x.model; do
  if [ -e "$f" ]; then echo "FAIL: $f was created"; failures=$((failures + 1)); fi
done

cd "$here" || exit 1
if [ "$failures" -ne 0 ]; then
  echo "$failures case(s) failed"
  exit 1
fi
echo "all bad input refused"
