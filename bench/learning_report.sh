#!/bin/sh
# Markdown tables of a database's evaluation (after `gaitsweep evaluate` or `run`):
# Table I (best setting per learner), Table II (prediction runtime), Figs. 4-5 (density).
#   bench/learning_report.sh gaitsweep.db
set -eu
db=${1:?usage: learning_report.sh DATABASE}
q() { sqlite3 -separator ' | ' "$db" "$1"; }

echo "Curation (kNN, 11-fold CV MSE in p):"
echo
echo "| | points | MSE |"
echo "|---|---|---|"
q "SELECT '| ' || spec, train_samples, printf('%.3e |', mse) FROM evaluation WHERE study = 'curation' ORDER BY id"
echo
echo "Table I: best setting per learner (grid search, 11-fold CV, MSE in p), scored with the NLP:"
echo
echo "| learner | setting | settings tried | CV MSE | optimality loss | max violation (knots / 1 ms) |"
echo "|---|---|---|---|---|---|"
q "SELECT '| ' || g.learner, g.spec, (SELECT COUNT(*) FROM evaluation x WHERE x.study = 'grid_search' AND x.learner = g.learner),
          printf('%.3e', g.mse), printf('%+.2f %%', 100 * c.optimality_loss),
          printf('%.3g / %.3g |', c.max_violation, c.max_violation_dense)
   FROM evaluation g JOIN evaluation c ON c.study = 'cross_validation' AND c.learner = g.learner
   WHERE g.study = 'grid_search' AND g.selected = 1 ORDER BY g.mse"
echo
echo "Table II: mean time of one prediction (µs) by training-set size:"
echo
echo "| learner | 220 | 110 | 55 | 28 |"
echo "|---|---|---|---|---|"
q "SELECT '| ' || learner,
          printf('%.3g', 1e6 * MAX(CASE WHEN train_samples = 220 THEN predict_seconds END)),
          printf('%.3g', 1e6 * MAX(CASE WHEN train_samples = 110 THEN predict_seconds END)),
          printf('%.3g', 1e6 * MAX(CASE WHEN train_samples = 55 THEN predict_seconds END)),
          printf('%.3g |', 1e6 * MAX(CASE WHEN train_samples = 28 THEN predict_seconds END))
   FROM evaluation WHERE study = 'runtime' GROUP BY learner ORDER BY MIN(id)"
for axis in ks kt; do
  echo
  echo "Sampling density along $axis (training on every n-th grid line; MSE / optimality loss / max violation at the knots):"
  echo
  echo "| learner | 1/1 | 1/2 | 1/3 | 1/4 |"
  echo "|---|---|---|---|---|"
  q "SELECT '| ' || learner,
            coalesce(MAX(CASE WHEN density = 1.0 THEN printf('%.2e / %+.2f%% / %.2g', mse, 100 * optimality_loss, max_violation) END), '–'),
            coalesce(MAX(CASE WHEN abs(density - 0.5) < 1e-9 THEN printf('%.2e / %+.2f%% / %.2g', mse, 100 * optimality_loss, max_violation) END), '–'),
            coalesce(MAX(CASE WHEN abs(density - 1.0 / 3) < 1e-9 THEN printf('%.2e / %+.2f%% / %.2g', mse, 100 * optimality_loss, max_violation) END), '–'),
            coalesce(MAX(CASE WHEN abs(density - 0.25) < 1e-9 THEN printf('%.2e / %+.2f%% / %.2g', mse, 100 * optimality_loss, max_violation) END), '–') || ' |'
     FROM evaluation WHERE study = 'density' AND axis = '$axis' GROUP BY learner ORDER BY MIN(id)"
done
