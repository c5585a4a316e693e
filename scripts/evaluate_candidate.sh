#!/usr/bin/env bash
# Evaluate a candidate gait policy against the committed one, before adopting it.
#
#   bash scripts/evaluate_candidate.sh <gait> <run-dir> <out-dir> [quick]
#
# Exports <run-dir>/latest.pt into <out-dir>/policies/ (beside copies of the committed
# policies, so the stack tools run it with the others), then runs the adoption table of
# docs/TRAINING.md into <out-dir>: the 40 s feasibility sweeps with the 0.1 m/s command
# noise and without it, the power breakdowns at 0.375, 0.9 and 1.5 m/s at both evaluation
# frequencies, and the step responses over the noisy sweep's range. `quick` runs 12 s
# sweeps at 0.2 m/s spacing and nothing else (an interim look at a live run).
# Threads: one MuJoCo thread, so that it runs beside a training run on the other core.
set -euo pipefail
gait=$1 run=$2 out=$3 mode=${4:-full}
here=$(cd "$(dirname "$0")/.." && pwd)
py="$here/.venv/bin/python"
mkdir -p "$out/policies"
cp "$here"/policies/{walk,trot,gallop}.pt "$out/policies/"
snap=$(mktemp -d)
cp "$run/latest.pt" "$run/record.json" "$snap/"  # a live run rewrites latest.pt every 25 iterations
"$py" -m multigait_control.training.export "$gait" --run-dir "$snap" --out "$out/policies/$gait.pt"
rm -rf "$snap"
pol="$out/policies/$gait.pt"
freqs=$("$py" -c "from multigait_msgs_py.gait_table import GAITS; print(*GAITS['$gait'].eval_frequencies)")
if [ "$mode" = quick ]; then
  "$py" -m multigait_control.evaluation.feasibility "$gait" --policy "$pol" --step 0.2 --duration 12 \
    --nthread 1 --out "$out/quick" | tee "$out/quick_$gait.txt"
  exit 0
fi
"$py" -m multigait_control.evaluation.feasibility "$gait" --policy "$pol" --step 0.1 --duration 40 \
  --nthread 1 --out "$out" | tee "$out/feasibility_$gait.txt"
"$py" -m multigait_control.evaluation.feasibility "$gait" --policy "$pol" --step 0.1 --duration 40 \
  --nthread 1 --command-noise 0 --out "$out/noiseless" | tee "$out/feasibility_${gait}_noiseless.txt"
for f in $freqs; do
  for v in 0.375 0.9 1.5; do
    "$py" -m multigait_control.evaluation.power "$gait" --policy "$pol" --frequency "$f" --speed "$v" \
      --json "$out/power_${gait}_${f}Hz_$v.json" > "$out/power_${gait}_${f}Hz_$v.txt" || true
  done
done
mkdir -p "$out/step_response"
"$py" -m multigait_control.evaluation.step_response "$gait" --policy "$pol" \
  --feasibility "$out/feasibility_$gait.json" --json "$out/step_response/$gait.json" \
  | tee "$out/step_response/$gait.txt"
echo "candidate $gait evaluated into $out"
