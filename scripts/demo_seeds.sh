#!/usr/bin/env bash
# The demo with seeds 1..N (issue 26: "does not fall in 20 demo runs with different seeds"):
#   bash scripts/demo_seeds.sh [N=20] [OUT=results/demo_seeds.json] [demo options, e.g. --selector fsm]
# Each run is `multigait_control.demo --seed k --no-record` into a scratch folder (its PNGs are
# not kept); OUT gets per seed the summary's overall figures, its decision changes (switches: of
# gait or frequency) and gait switches, its lowest trunk
# height, and whether it fell (trunk under core.falls.STACK_FALL_HEIGHT at any sample).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/project_env.sh
n=${1:-20}
out=${2:-results/demo_seeds.json}
shift $(( $# < 2 ? $# : 2 ))
scratch=$(mktemp -d)
for k in $(seq 1 "$n"); do
  echo "demo seed $k of $n" >&2
  .venv/bin/python -m multigait_control.demo --seed "$k" --no-record --out "$scratch/seed_$k" "$@" \
    > "$scratch/seed_$k.log" 2>&1 || echo "seed $k: demo failed (log: $scratch/seed_$k.log)" >&2
done
.venv/bin/python - "$scratch" "$n" "$out" "$@" <<'PY'
import json, sys
from pathlib import Path
from multigait_control.core.falls import STACK_FALL_HEIGHT
scratch, n, out, opts = Path(sys.argv[1]), int(sys.argv[2]), Path(sys.argv[3]), sys.argv[4:]
runs = []
for k in range(1, n + 1):
    f = scratch / f"seed_{k}" / "summary.json"
    if not f.exists():
        runs.append({"seed": k, "completed": False})
        continue
    s = json.loads(f.read_text())
    o = s["overall"]
    runs.append({"seed": k, "completed": True, "selector": s["selector"], "fell": o["min_height"] < STACK_FALL_HEIGHT,
                 "min_height": round(o["min_height"], 3), "switches": len(s["switches"]),
                 "gait_switches": sum(w["from"][0] != w["to"][0] for w in s["switches"]),
                 "tracking_rmse": round(o["tracking_rmse"], 4), "cot": round(o["cot"], 4),
                 "cot_net": round(o["cot_net"], 4), "median_joint_velocity_ratio": o["median_joint_velocity_ratio"],
                 "wall_time_s": s["wall_time_s"]})
done = [r for r in runs if r["completed"]]
res = {"demo_options": opts, "runs": n, "completed": len(done), "falls": sum(r["fell"] for r in done), "per_seed": runs}
out.parent.mkdir(parents=True, exist_ok=True)
out.write_text(json.dumps(res, indent=1) + "\n")
for r in runs:
    print(r)
print(f"{len(done)} of {n} demos completed, {res['falls']} fell; written to {out}")
PY
