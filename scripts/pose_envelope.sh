#!/usr/bin/env bash
# The head-turn envelope through the CLI: simulate captures of the sample CT over a grid of
# yaw x pitch x roll, register each against the ct-face model, evaluate against the truth, and
# print a Markdown table (path used, status, TRE). Needs a build and the sample (run_main.sh),
# and python3 (to read the JSON outputs; not installed by scripts/setup.sh).
#   bash scripts/pose_envelope.sh [OUT_DIR]     (default out/envelope)
# Environment: ROLLS (default "0 30"), SIM_ARGS (more simulate options, e.g. "--tube --noise 2").
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/bin/facereg
ct=data/sample/ct.nrrd
out=${1:-out/envelope}
command -v python3 >/dev/null || { echo "pose_envelope.sh: python3 is needed (apt-get install python3)" >&2; exit 2; }
[ -x "$bin" ] || { echo "pose_envelope.sh: $bin missing: run bash scripts/run_main.sh first" >&2; exit 2; }
mkdir -p "$out"
[ -f "$out/ct_model/ct_face.json" ] || $bin ct-face --ct "$ct" --out "$out/ct_model" 2>/dev/null
echo "| yaw | pitch | roll | path | status | TRE mean / max (mm) | registration (s) |"
echo "|---|---|---|---|---|---|---|"
for roll in ${ROLLS:-0 30}; do
  for pitch in -30 0 30; do
    for yaw in -60 -45 -30 0 30 45 60; do
      d="$out/y${yaw}_p${pitch}_r${roll}"
      if ! $bin simulate --ct "$ct" --out "$d" --yaw "$yaw" --pitch "$pitch" --roll "$roll" --distance 550 --seed 3 ${SIM_ARGS:-} 2>/dev/null; then
        echo "| $yaw | $pitch | $roll | - | face out of view | - | - |"
        continue
      fi
      $bin register --ct-model "$out/ct_model" --capture "$d" --out "$d/reg" >/dev/null 2>&1 || true
      tre="-"
      if grep -q '"status": "ok"' "$d/reg/registration.json"; then
        $bin evaluate --registration "$d/reg/registration.json" --truth "$d/ground_truth.json" --ct "$ct" >/dev/null 2>&1
        tre=$(python3 -c "import json; e=json.load(open('$d/reg/evaluation.json'))['tre_mm']; print('%.2f / %.2f' % (e['mean'], e['max']))")
      fi
      python3 -c "
import json
j = json.load(open('$d/reg/registration.json'))
print('| $yaw | $pitch | $roll | %s | %s | $tre | %.2f |' % (j['landmarks']['camera_path'] or '-', j['status'] if j['status'] == 'ok' else 'refused (' + (j.get('failed_rule') or j['failed_stage']) + ')', j['timing_s'].get('registration', 0)))"
    done
  done
done
