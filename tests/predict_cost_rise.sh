#!/bin/sh
# predict --polish --polish-cost-rise: an SQP polish whose cost rose past the threshold is
# polished by Ipopt too and the cheaper kept. At -1 every SQP polish is; at 1e9 none is.
# Usage: predict_cost_rise.sh GAITSWEEP MODEL (in the build tree).
set -eu
gsb=$1
model=$2
cost() { sed -n 's/.*"cost":\([-0-9.eE+]*\).*/\1/p'; }
for k in "0.5 0.7" "0.3 0.9" "0.9 0.6"; do
  set -- $k
  sqp=$("$gsb" predict --model "$model" --ks "$1" --kt "$2" --polish --polish-method sqp --polish-cost-rise 1e9 --json)
  ipopt=$("$gsb" predict --model "$model" --ks "$1" --kt "$2" --polish --polish-method ipopt --json)
  both=$("$gsb" predict --model "$model" --ks "$1" --kt "$2" --polish --polish-method sqp --polish-cost-rise -1 --json)
  case $sqp in *'"polish_method":"sqp"'*) ;; *) echo "k=($1, $2): the SQP did not finish: $sqp"; exit 1 ;; esac
  case $sqp in *polish_sqp_stop*) echo "k=($1, $2): a threshold of 1e9 ran Ipopt: $sqp"; exit 1 ;; esac
  case $both in *'"polish_sqp_stop":"cost_rise"'*'"polished":true'*) ;; *) echo "k=($1, $2): -1 did not run both: $both"; exit 1 ;; esac
  a=$(echo "$sqp" | cost); b=$(echo "$ipopt" | cost); c=$(echo "$both" | cost)
  awk -v a="$a" -v b="$b" -v c="$c" -v k="$1 $2" 'BEGIN {
    m = a < b ? a : b
    if (c > m * (1 + 1e-9) || c < m * (1 - 1e-9)) { printf "k=(%s): kept %.9g, the cheaper of sqp %.9g and ipopt %.9g is %.9g\n", k, c, a, b, m; exit 1 }
    printf "k=(%s): sqp %.9g ipopt %.9g kept %.9g\n", k, a, b, c }'
done
echo "the cheaper polish kept"
