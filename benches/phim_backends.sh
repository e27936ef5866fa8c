#!/usr/bin/env bash
# PHIM iterations per second on rapier2d (2 threads, one search at a time)
# and on the GPU backend (every search of the run in lock-step, one
# simulator call per step across scenes), at the same --batch, back to back
# on the same scenes. Plans are judged in 2D so execution stays out of the
# figure. Iterations per second: all iterations over the time spent
# planning (rapier: the sum of the searches' planning times, which run one
# after another; GPU: the lock-step stage's wall time).
#   bash benches/phim_backends.sh                       # 10 dense scenes, batch 64
#   PHIM_SCENES="scenes/dense" PHIM_BATCH=16 bash benches/phim_backends.sh
#   PHPUSH_BIN=.dev/phpush bash benches/phim_backends.sh
set -uo pipefail
cd "$(dirname "$0")/.."
T=${PHIM_TIMEOUT:-900}
BATCH=${PHIM_BATCH:-64}
# shellcheck source=benches/common.sh
. benches/common.sh
if [ -n "${PHIM_SCENES:-}" ]; then
  SCENES=$PHIM_SCENES
else
  mkdir -p "$RES/scenes"
  for k in 001 002 003 004 005 006 007 008 009 010; do cp "scenes/dense/dense-$k.json" "$RES/scenes/"; done
  SCENES=$RES/scenes
fi
echo "| backend | batch | scenes | iterations | planning s | iterations/s | rollouts | 2D success | substeps on the CPU copy |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
for b in cpu gpu; do
  # shellcheck disable=SC2086
  if RAYON_NUM_THREADS=2 timeout "$T" "$BIN" bench $SCENES --planners phim --batch "$BATCH" \
    --backend "$b" --jobs 1 --evaluator 2d --out "$RES/$b.jsonl" >/dev/null 2>"$RES/$b.err"; then
    python3 - "$RES/$b.jsonl" "$b" "$BATCH" "$RES/$b.err" <<'PY'
import json, re, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
stages = open(sys.argv[4]).read()
it = sum(r["iterations"] for r in rows)
if sys.argv[2] == "gpu":
    t = float(re.search(r"lock-step planning ([0-9.]+) s", stages).group(1))
else:
    t = sum(r["planning_time_s"] for r in rows)
ok = sum(r["success"] for r in rows)
# Jobs too big for a workgroup, or with a substep past llvmpipe's loop
# limit, run on the kernel's CPU copy; the stage line names their share
# only when there is one.
share = re.search(r"([0-9.]+)% of the kernel's computed substeps ran on its CPU copy", stages)
copy = "" if sys.argv[2] != "gpu" else (share.group(1) + "%" if share else "0%")
print(f"| {sys.argv[2]} | {sys.argv[3]} | {len(rows)} | {it} | {t:.1f} | {it / t:.2f} | {sum(r['rollouts'] for r in rows)} | {ok}/{len(rows)} | {copy} |")
PY
  else
    echo "| $b | $BATCH | failed or timed out | | | | | | |"
  fi
done
