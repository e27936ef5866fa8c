#!/usr/bin/env bash
# The 3D evaluator against MuJoCo, an engine that is not rapier: plans of
# phis+, phia+ and rphis on papallas and on held-out random and dense scenes
# (or the plans of a results file you give), replayed without noise in both,
# judged by phpush's rules, verdict agreement and end-state gaps per folder.
#   bash benches/crosscheck.sh                     # about 4 min on 2 cores, built
#   CROSSCHECK_RESULTS=results.jsonl bash benches/crosscheck.sh
#   PHPUSH_BIN=.dev/phpush bash benches/crosscheck.sh
# The first run makes a virtual environment with MuJoCo in
# target/crosscheck-venv (from the Python package index).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=benches/common.sh
. benches/common.sh
VENV=target/crosscheck-venv
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import mujoco' 2>/dev/null; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q mujoco numpy
fi
if [ -n "${CROSSCHECK_RESULTS:-}" ]; then
  RESULTS=$CROSSCHECK_RESULTS
else
  "$BIN" gen --kind random --count 40 --seed 777 --out "$RES/heldout-random" >/dev/null 2>&1
  "$BIN" gen --kind dense --count 20 --seed 4242 --out "$RES/heldout-dense" >/dev/null 2>&1
  RESULTS=$RES/plans.jsonl
  "$BIN" bench scenes/papallas "$RES/heldout-random" "$RES/heldout-dense" \
    --planners phis+,phia+,rphis --backend cpu --out "$RESULTS" >/dev/null 2>"$RES/bench.err"
fi
"$VENV/bin/python" benches/crosscheck_mujoco.py "$RESULTS" --out "$RES/mujoco.jsonl"
cargo bench --quiet --bench crosscheck -- "$RESULTS" "$RES/mujoco.jsonl" MuJoCo
