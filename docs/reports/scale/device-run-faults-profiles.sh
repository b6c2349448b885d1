#!/bin/bash
# On the lent NVIDIA host, after device-run-all.sh when device time is left:
# #10's newer picture faults on the default suite (calibration/device-run.sh,
# without `vkgate calibrate`) and #14's profiles (profiles/device-run.sh),
# each under what is left of BUDGET_S, packed into $OUT/results-2.tar.gz
# (the device returns at most 8 files).
set -uo pipefail
BUDGET_S=${BUDGET_S:-400}
START=$(date +%s)
REAL_OUT=$OUT
export OUT=/tmp/results-2; rm -rf "$OUT"; mkdir -p "$OUT"
left() { echo $((BUDGET_S - ($(date +%s) - START) - 15)); }
KINDS=${KINDS:-"none resolve-one-sample depth-off depth-reversed cull-wrong-face srgb-skip srgb-double material-swap"} CALIBRATE=0 \
  timeout "$(( $(left) * 2 / 3 ))" bash docs/reports/calibration/device-run.sh > "$OUT/calibration.log" 2>&1
echo "calibration exit $? at $(($(date +%s) - START)) s" >> "$OUT/steps.txt"
if (($(left) > 30)); then
  timeout "$(left)" bash docs/reports/profiles/device-run.sh > "$OUT/profiles.log" 2>&1
  echo "profiles exit $? at $(($(date +%s) - START)) s" >> "$OUT/steps.txt"
fi
tar -czf "$REAL_OUT/results-2.tar.gz" -C /tmp results-2
cat "$OUT/steps.txt"
