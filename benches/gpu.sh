#!/usr/bin/env bash
# Builds phpush, sweeps `bench-sim` over batch sizes on both backends, and times
# the PHIS suite bench on both backends; prints one Markdown table of each.
# Every step runs under a timeout so a hung driver cannot eat the machine.
#   bash benches/gpu.sh            # on any machine; the gpu rows use whatever
#                                  # adapter wgpu finds (lavapipe on a CPU box)
#   STEP_TIMEOUT=300 bash benches/gpu.sh
set -uo pipefail
cd "$(dirname "$0")/.."
T=${STEP_TIMEOUT:-240}
BATCHES=${BATCHES:-"1 64 1024 8192"}
timeout 900 cargo build --release --quiet || exit 1
BIN=target/release/phpush
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
echo "host: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
echo
echo "| backend | adapter | batch | rollouts/s | substeps/s | s per batch |"
echo "|---|---|---:|---:|---:|---:|"
for b in cpu gpu; do
  for n in $BATCHES; do
    out=$(timeout "$T" "$BIN" bench-sim --backend "$b" --batch "$n" --repeat 3 --json 2>/dev/null) || { echo "| $b | (failed or timed out) | $n | | | |"; continue; }
    python3 - "$out" <<'PY'
import json, sys
d = json.loads(sys.argv[1])
print(f"| {d['backend']} | {d['adapter']} | {d['jobs']} | {d['rollouts_per_s']:.0f} | {d['substeps_per_s']:.3e} | {d['seconds']:.4f} |")
PY
  done
done
echo
echo "| suite bench (phis, phis+; 121 scenes) | wall s |"
echo "|---|---:|"
for b in cpu gpu; do
  s=$(date +%s.%N)
  if timeout "$T" "$BIN" bench scenes --planners phis,phis+ --backend "$b" --out "target/gpu-sh-$b.jsonl" >/dev/null 2>&1; then
    e=$(date +%s.%N); echo "| --backend $b | $(python3 -c "print(f'{$e-$s:.2f}')") |"
  else
    echo "| --backend $b | failed or timed out |"
  fi
done
