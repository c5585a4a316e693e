#!/usr/bin/env bash
# Rewrite one gait's files under results/ from policies/<gait>.pt, by the commands that
# results/README.md gives for each (after adopting a policy; then `python scripts/results_doc.py`).
#
#   bash scripts/regenerate_gait_results.sh <gait> "<sim2sim speeds at the low frequency>" "<... at the high one>"
#   bash scripts/regenerate_gait_results.sh trot "0.4 0.8 1.2" "0.6 1.2 1.8"
#
# Writes: feasibility_<gait>.{json,png,txt} (0.1 m/s command noise) and its noiseless twin under
# results/noiseless/, obs_noise/feasibility_<gait>.*, power_<gait>_<F>Hz_<V>.{json,txt} at 0.375,
# 0.9 and 1.5 m/s for both frequencies (the old power files of the gait go), sim2sim_<gait>.json,
# step_response/<gait>.{json,txt}, and for the trot and walk the trot-to-walk handoffs.
set -euo pipefail
gait=$1 lo_speeds=$2 hi_speeds=$3
cd "$(dirname "$0")/.."
py=.venv/bin/python
read -r f_lo f_hi < <($py -c "from multigait_msgs_py.gait_table import GAITS; print(*GAITS['$gait'].eval_frequencies)")
$py -m multigait_control.evaluation.feasibility "$gait" --step 0.1 --duration 40 > "results/feasibility_$gait.txt"
mkdir -p results/noiseless results/obs_noise results/step_response
$py -m multigait_control.evaluation.feasibility "$gait" --step 0.1 --duration 40 --command-noise 0 \
  --out results/noiseless > "results/noiseless/feasibility_$gait.txt"
$py -m multigait_control.evaluation.feasibility "$gait" --step 0.1 --duration 40 --obs-noise \
  --out results/obs_noise > "results/obs_noise/feasibility_$gait.txt"
rm -f results/power_"$gait"_*
for f in $f_lo $f_hi; do
  for v in 0.375 0.9 1.5; do
    $py -m multigait_control.evaluation.power "$gait" --frequency "$f" --speed "$v" \
      --json "results/power_${gait}_${f}Hz_$v.json" > "results/power_${gait}_${f}Hz_$v.txt"
  done
done
$py -m multigait_control.evaluation.step_response "$gait" --json "results/step_response/$gait.json" \
  > "results/step_response/$gait.txt"
rows=$(mktemp -d)
k=0
for pair in $(for v in $lo_speeds; do echo "$f_lo:$v"; done; for v in $hi_speeds; do echo "$f_hi:$v"; done); do
  k=$((k + 1))
  $py -m multigait_control.evaluation.sim2sim "$gait" --frequency "${pair%%:*}" --speed "${pair##*:}" \
    --duration 20 --json "$rows/$k.json"
done
$py - "$rows" "results/sim2sim_$gait.json" <<'EOF'
import json, sys
from pathlib import Path
rows = [json.loads(p.read_text()) for p in sorted(Path(sys.argv[1]).glob("*.json"), key=lambda p: int(p.stem))]
rows = [r for x in rows for r in (x if isinstance(x, list) else [x])]
Path(sys.argv[2]).write_text(json.dumps(rows, indent=1) + "\n")
EOF
rm -rf "$rows"
if [ "$gait" = trot ] || [ "$gait" = walk ]; then
  $py -m multigait_control.evaluation.handoff --speeds 0.22 0.3 --json results/handoff_trot_walk.json \
    > results/handoff_trot_walk.txt
  $py -m multigait_control.evaluation.handoff --speeds 0.22 0.3 --blend 0 --json results/handoff_trot_walk_blend0.json \
    > results/handoff_trot_walk_blend0.txt
fi
echo "results of $gait rewritten; now: python scripts/results_doc.py"
