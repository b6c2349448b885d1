#!/bin/bash
# The report-level timing gate (#29), as a user runs it (lavapipe by
# default; RUN_ARGS="--device nvidia" on the lent host): 33
# identical runs of a 32-case selection (`--repeat 5 --no-validation`),
# the first three the bases, and `vkgate report RUN BASE1 BASE2 BASE3` of
# each of the other 30 (A/A: every exit 1 is a false alarm); then 30 runs
# with `--inject slow-gpu=50%` against the same bases (caught: exit 1 with
# a GPU time among the regressions). Prints the raw counts.
set -uo pipefail
B=${VKGATE:-target/release/vkgate}
D=${1:-/tmp/timing-gate-aa}
SEL='re:^(mask|cornell|box|box-glb)/front/256x256/threads-(1|8)/msaa-4/pass-(tiled|load|baseline|dynamic)$'
rm -rf "$D"; mkdir -p "$D"
# Extra run arguments from the environment, e.g. RUN_ARGS="--device nvidia".
read -r -a EXTRA <<< "${RUN_ARGS:-}"
run() { $B run "$SEL" --repeat 5 --no-validation --force --out "$D/$1" "${EXTRA[@]}" "${@:2}" > "$D/$1.log" 2>&1; }
for i in $(seq 1 33); do run "a$i"; done
for i in $(seq 1 30); do run "s$i" --inject slow-gpu=50%; done
alarms=0 caught=0 moved_total=0
for i in $(seq 4 33); do
  $B report "$D/a$i" "$D/a1" "$D/a2" "$D/a3" > "$D/report-a$i.txt" 2>&1
  rc=$?; [ $rc = 1 ] && alarms=$((alarms + 1))
  m=$(grep -o '[0-9]* metrics\? moved beyond noise' "$D/report-a$i.txt" | head -1 | cut -d' ' -f1)
  moved_total=$((moved_total + ${m:-0}))
  echo "a$i: exit $rc, ${m:-0} moved" >> "$D/counts.txt"
done
for i in $(seq 1 30); do
  $B report "$D/s$i" "$D/a1" "$D/a2" "$D/a3" > "$D/report-s$i.txt" 2>&1
  rc=$?
  gpu=$(grep -c '| gpu_ms |.*(regression)' "$D/report-s$i.txt")
  [ $rc = 1 ] && [ "$gpu" -gt 0 ] && caught=$((caught + 1))
  echo "s$i: exit $rc, $gpu GPU-time regressions" >> "$D/counts.txt"
done
echo "A/A: $alarms of 30 reports alarmed; $moved_total metrics moved in all 30"
echo "slow-gpu=50%: caught on GPU time in $caught of 30 reports"
grep -h "The report as a whole" "$D/report-a4.txt" | head -1 | sed 's/.*\(The report as a whole[^|]*\)/\1/'
