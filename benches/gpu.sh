#!/usr/bin/env bash
# Sweeps `bench-sim` over batch sizes on both backends and times the PHIS
# suite bench on both backends; prints Markdown tables and the ratios the GPU
# issue sets goals for. Every step runs under a timeout so a hung driver
# cannot eat the machine.
#   bash benches/gpu.sh                       # builds with cargo first
#   PHPUSH_BIN=.dev/phpush bash benches/gpu.sh  # a binary built elsewhere
#   STEP_TIMEOUT=300 BATCHES="1024 8192" bash benches/gpu.sh
# The rapier baseline runs on 2 threads (the goals say "rapier on 2 cores"),
# and also on every core when the machine has more. On a hardware adapter the
# GPU rows add GPU_BIG_BATCHES (default 65536), where a big GPU fills up,
# and workgroup widths GPU_WIDTHS (default "64 128") besides the usual 32.
set -uo pipefail
cd "$(dirname "$0")/.."
T=${STEP_TIMEOUT:-240}
BATCHES=${BATCHES:-"1 64 1024 8192"}
BIG=${GPU_BIG_BATCHES:-65536}
# shellcheck source=benches/common.sh
. benches/common.sh
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version --format=csv,noheader
CORES=$(nproc)
echo "host: $CORES cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"

compact() { python3 -c 'import json, sys; print(json.dumps(json.load(sys.stdin)))'; }
sim() { # backend threads batch [bench-sim flags]
  local out
  if out=$(RAYON_NUM_THREADS=$2 timeout "$T" "$BIN" bench-sim --backend "$1" --batch "$3" --repeat 3 --json "${@:4}" 2>>"$RES/log"); then
    compact <<<"$out" >>"$RES/sim.jsonl"
  else
    echo "{\"failed\": \"$1 on $2 threads, batch $3\"}" >>"$RES/sim.jsonl"
  fi
}
# Each batch size on both backends back to back, so a ratio compares runs
# made under the same conditions (a burst of CPU work slows what follows).
for n in $BATCHES; do sim cpu 2 "$n"; sim gpu "$CORES" "$n"; done
if [ "$CORES" -gt 2 ]; then for n in 1024 8192; do sim cpu "$CORES" "$n"; done; fi
if "$BIN" bench-sim --backend auto --batch 1 --repeat 1 --json 2>/dev/null | grep -q '"backend": "gpu"'; then
  for n in $BIG; do sim gpu "$CORES" "$n"; done
  # Other workgroup widths, to see which suits this GPU best.
  for wg in ${GPU_WIDTHS:-64 128}; do
    for n in 8192 $BIG; do sim gpu "$CORES" "$n" --workgroup-size "$wg"; done
  done
fi

# The 121-scene suite the paper's comparisons run on (the dense tier is its own).
SUITE="scenes/fig1 scenes/papallas scenes/simple scenes/random"
suite() { # label threads planners backend
  local s e
  s=$(date +%s.%N)
  # shellcheck disable=SC2086
  if RAYON_NUM_THREADS=$2 timeout "$T" "$BIN" bench $SUITE --planners "$3" --backend "$4" --jobs "$2" \
    --out "$RES/suite.jsonl" >/dev/null 2>"$RES/suite.err"; then
    e=$(date +%s.%N)
    python3 -c "import json,sys; print(json.dumps({'label': sys.argv[1], 'planners': sys.argv[2], 'wall': $e - $s, 'stages': sys.argv[3]}))" \
      "$1" "$3" "$(grep 'wall time:' "$RES/suite.err")" >>"$RES/suite_rows.jsonl"
  else
    echo "{\"label\": \"$1\", \"planners\": \"$3\", \"failed\": true}" >>"$RES/suite_rows.jsonl"
  fi
}
for p in phis phis,phis+; do
  suite "cpu, $CORES threads" "$CORES" "$p" cpu
  [ "$CORES" -gt 2 ] && suite "cpu, 2 threads" 2 "$p" cpu
  suite "gpu" "$CORES" "$p" gpu
done

python3 - "$RES" <<'PY'
import json, sys
res = sys.argv[1]
rows = [json.loads(l) for l in open(f"{res}/sim.jsonl")]
rows.sort(key=lambda d: ("failed" in d, d.get("backend", ""), "on 2 threads" not in d.get("adapter", ""), d.get("jobs", 0)))
print("\n| backend | adapter | batch | rollouts/s | substeps/s | computed substeps/s | s per batch |")
print("|---|---|---:|---:|---:|---:|---:|")
for d in rows:
    if "failed" in d:
        print(f"| {d['failed']}: failed or timed out | | | | | | |")
        continue
    print(f"| {d['backend']} | {d['adapter']} | {d['jobs']} | {d['rollouts_per_s']:.0f} "
          f"| {d['substeps_per_s']:.3e} | {d['executed_substeps_per_s']:.3e} | {d['seconds']:.4f} |")
ok = [d for d in rows if "failed" not in d]
rapier2 = {d["jobs"]: d for d in ok if d["backend"] == "cpu" and "on 2 threads" in d["adapter"]}
gpu = [d for d in ok if d["backend"] == "gpu"]
print("\n| batch | adapter | gpu / rapier on 2 threads (rollouts/s) |")
print("|---:|---|---:|")
for d in gpu:
    base = rapier2.get(d["jobs"]) or rapier2.get(max(rapier2, default=None))
    if base:
        print(f"| {d['jobs']} | {d['adapter']} | {d['rollouts_per_s'] / base['rollouts_per_s']:.1f}× (rapier at batch {base['jobs']}) |")
big = [d for d in gpu if d["jobs"] >= 8192]
if big:
    best = max(big, key=lambda d: d["substeps_per_s"])
    print(f"\nbest gpu substeps/s at batch ≥ 8192: {best['substeps_per_s']:.3e} (batch {best['jobs']}; goal on a real GPU 3e8)")
suite = [json.loads(l) for l in open(f"{res}/suite_rows.jsonl")]
print("\n| suite bench, 121 scenes | planners | wall s | where the time went |")
print("|---|---|---:|---|")
for d in suite:
    if d.get("failed"):
        print(f"| {d['label']} | {d['planners']} | failed or timed out | |")
    else:
        where = d["stages"].split(" = ", 1)[-1]
        print(f"| {d['label']} | {d['planners']} | {d['wall']:.2f} | {where} |")
for p in sorted({d["planners"] for d in suite}):
    walls = {d["label"]: d["wall"] for d in suite if d["planners"] == p and not d.get("failed")}
    g = walls.pop("gpu", None)
    for label, w in walls.items():
        if g:
            print(f"suite {p}: {label} / gpu = {w / g:.1f}× (goal on a real GPU 20×)")
PY
PHPUSH_BIN="$BIN" bash benches/rphis_backends.sh
PHPUSH_BIN="$BIN" bash benches/phim_backends.sh
