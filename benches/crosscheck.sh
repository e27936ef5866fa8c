#!/usr/bin/env bash
# The 3D evaluator against two engines that are not rapier, MuJoCo and
# PyBullet: plans of phis+, phia+ and rphis on papallas and on held-out
# random and dense scenes (or the plans of a results file you give),
# replayed without noise in each, judged by phpush's rules; verdict
# agreement and end-state gaps per folder, each engine against ours and
# pair by pair.
#   bash benches/crosscheck.sh                     # about 9 min on 2 cores, built
#   CROSSCHECK_RESULTS=results.jsonl bash benches/crosscheck.sh
#   CROSSCHECK_ENGINES=mujoco bash benches/crosscheck.sh   # one engine only
#   PHPUSH_BIN=.dev/phpush bash benches/crosscheck.sh
# The first run makes a virtual environment with MuJoCo and PyBullet in
# target/crosscheck-venv (from the Python package index).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=benches/common.sh
. benches/common.sh
VENV=target/crosscheck-venv
ENGINES=${CROSSCHECK_ENGINES:-mujoco pybullet}
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
for engine in $ENGINES; do
  "$VENV/bin/python" -c "import $engine" 2>/dev/null || "$VENV/bin/pip" install -q "$engine" numpy
done
if [ -n "${CROSSCHECK_RESULTS:-}" ]; then
  RESULTS=$CROSSCHECK_RESULTS
else
  "$BIN" gen --kind random --count 40 --seed 777 --out "$RES/heldout-random" >/dev/null 2>&1
  "$BIN" gen --kind dense --count 20 --seed 4242 --out "$RES/heldout-dense" >/dev/null 2>&1
  RESULTS=$RES/plans.jsonl
  "$BIN" bench scenes/papallas "$RES/heldout-random" "$RES/heldout-dense" \
    --planners phis+,phia+,rphis --backend cpu --out "$RESULTS" >/dev/null 2>"$RES/bench.err"
fi
PAIRS=()
for engine in $ENGINES; do
  case $engine in
    mujoco) name=MuJoCo ;;
    pybullet) name=PyBullet ;;
    *) echo "crosscheck.sh: no engine '$engine' (mujoco, pybullet)" >&2; exit 2 ;;
  esac
  "$VENV/bin/python" "benches/crosscheck_$engine.py" "$RESULTS" --out "$RES/$engine.jsonl"
  PAIRS+=("$RES/$engine.jsonl" "$name")
done
cargo bench --quiet --bench crosscheck -- "$RESULTS" "${PAIRS[@]}"
