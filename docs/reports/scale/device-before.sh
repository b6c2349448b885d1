#!/bin/bash
# On the lent NVIDIA host, before the recording rework: the host's cores,
# Table 2 on the 180,000-draw grid at 50 frames (the "measure first" run),
# then #10's newer faults and #14's profiles (their own scripts).
set -uo pipefail
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
export XDG_RUNTIME_DIR=/tmp
B=.gl/bin/vkgate
lscpu > "$OUT/lscpu.txt" 2>&1
timeout 170 $B bench fixtures/bench-large.toml --device nvidia --repeat 50 --out /tmp/bl > "$OUT/bench-large.log" 2>&1
echo "bench exit $?" >> "$OUT/bench-large.log"
cp /tmp/bl/results.json "$OUT/bench-large-results.json" 2>/dev/null
cp /tmp/bl/*.md "$OUT/" 2>/dev/null
KINDS="none resolve-one-sample depth-off depth-reversed cull-wrong-face srgb-skip srgb-double material-swap" CALIBRATE=0 \
  timeout 220 bash docs/reports/calibration/device-run.sh > "$OUT/calibration.log" 2>&1
echo "calibration exit $?" >> "$OUT/calibration.log"
timeout 170 bash docs/reports/profiles/device-run.sh > "$OUT/profiles.log" 2>&1
echo "profiles exit $?" >> "$OUT/profiles.log"
