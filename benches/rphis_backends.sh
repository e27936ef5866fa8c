#!/usr/bin/env bash
# rphis (K = 16 particles, σ_p = σ_a = 5 mm) on rapier2d and on the GPU
# backend in one run, back to back on the same scenes: wall time, median
# planning time per scene, and the lock-step batches the GPU run made.
#   bash benches/rphis_backends.sh                      # scenes/papallas
#   ROBUST_SCENES="scenes/papallas scenes/random" bash benches/rphis_backends.sh
#   PHPUSH_BIN=.dev/phpush bash benches/rphis_backends.sh
set -uo pipefail
cd "$(dirname "$0")/.."
T=${ROBUST_TIMEOUT:-900}
SCENES=${ROBUST_SCENES:-scenes/papallas}
# shellcheck source=benches/common.sh
. benches/common.sh
echo "| backend | scenes | wall s | median planning s | mean planning s | success under noise | stages |"
echo "|---|---|---:|---:|---:|---:|---|"
for b in cpu gpu; do
  s=$(date +%s.%N)
  # shellcheck disable=SC2086
  if timeout "$T" "$BIN" bench $SCENES --planners rphis --backend "$b" --particles 16 \
    --pose-noise 0.005 --actuation-noise 0.005 --trials 1 --out "$RES/$b.jsonl" >/dev/null 2>"$RES/$b.err"; then
    e=$(date +%s.%N)
    python3 - "$RES/$b.jsonl" "$b" "$(echo "$e - $s" | bc)" "$(grep 'wall time:' "$RES/$b.err" | cut -d= -f2-)" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
t = [r["planning_time_s"] for r in rows]
ok = statistics.mean(r["success_rate"] for r in rows)
print(f"| {sys.argv[2]} | {len(rows)} | {float(sys.argv[3]):.1f} | {statistics.median(t):.3f} | {statistics.mean(t):.3f} | {100 * ok:.0f}% (1 trial) | {sys.argv[4].strip()} |")
PY
  else
    echo "| $b | failed or timed out | | | | | |"
  fi
done
