#!/usr/bin/env bash
# The dense-tier comparison of phis+ and phim under 5 mm of pose and
# actuation noise (10 trials a scene, judged in 3D), once per --seed: the
# seed picks the planners' particles and the trials' draws, so the spread
# over seeds is how far one run's figures can be trusted.
#   bash benches/phim_seeds.sh                 # seeds 0-4, about 7 min on 2 cores
#   PHIM_SEEDS="0 1" bash benches/phim_seeds.sh
set -uo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=benches/common.sh
. benches/common.sh
SEEDS=${PHIM_SEEDS:-0 1 2 3 4}
echo "| seed | planner | nominal | under noise | mean actions | actions where all solve | median planning (s) |"
echo "|---:|---|---:|---:|---:|---:|---:|"
for seed in $SEEDS; do
  "$BIN" bench scenes/dense --planners phis+,phim --backend cpu --pose-noise 0.005 \
    --actuation-noise 0.005 --trials 10 --seed "$seed" --out "$RES/$seed.jsonl" 2>/dev/null |
    awk -F'|' -v s="$seed" '$2 ~ /dense/ {
      gsub(/ /, "", $3); gsub(/ \(3d\)/, "", $6); gsub(/ \(10 trials\)/, "", $10)
      print "| " s " | " $3 " |" $6 "|" $10 "|" $11 "|" $12 "|" $14 "|" }'
done
