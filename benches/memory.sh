#!/usr/bin/env bash
# Peak memory (max RSS) of PHIS on the suite, and on dense scenes that grow a
# deep, wide PHIS tree (up to 20,000 expanded nodes), measured with GNU time.
#   bash benches/memory.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
BIN=target/release/phpush
dir=target/memory
mkdir -p "$dir/dense"
python3 - "$dir/dense" <<'PY'
import json, random, sys
# Dense shelves: 60 obstacles in front of a deep target, seeded.
for k in range(3):
    rng = random.Random(100 + k)
    r, d, w = 0.03, 1.2, 0.8
    target = [1.15, 0.4]
    pts = [target]
    while len(pts) < 61:
        p = [rng.uniform(r, d - 0.12), rng.uniform(r, w - r)]
        if all((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 >= (2 * r + 0.002) ** 2 for q in pts):
            pts.append(p)
    scene = {"name": f"dense-{k}", "units": "m", "shelf": {"depth": d, "width": w}, "object_radius": r,
             "target": target, "obstacles": [[round(x, 5), round(y, 5)] for x, y in pts[1:]], "seed": 100 + k}
    json.dump(scene, open(f"{sys.argv[1]}/dense-{k}.json", "w"))
PY
run() {
  local label=$1; shift
  /usr/bin/time -v "$BIN" bench "$@" --backend cpu --out "$dir/out.jsonl" >/dev/null 2>"$dir/time.txt" || true
  local rss wall nodes
  rss=$(grep "Maximum resident" "$dir/time.txt" | awk '{print $NF}')
  wall=$(grep "Elapsed (wall" "$dir/time.txt" | awk '{print $NF}')
  nodes=$(python3 -c "import json; r=[json.loads(l) for l in open('$dir/out.jsonl')]; print(max(x['nodes_expanded'] for x in r))")
  echo "| $label | $nodes | $((rss / 1024)) MiB | $wall |"
}
echo "| run | most nodes expanded in one search | peak RSS | wall |"
echo "|---|---:|---:|---:|"
run "suite, phis + phis+, default budgets" scenes --planners phis,phis+
run "dense, phis+, 20,000 nodes, depth 40" "$dir/dense" --planners phis+ --max-nodes 20000 --max-depth 40 --time-limit 120
