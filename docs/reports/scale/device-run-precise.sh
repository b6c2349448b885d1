#!/bin/bash
# On the lent NVIDIA host: #13's 2- and 4-thread goals and the floor ratio
# with more frames (the bootstrap lower bound over 200 frames, not 60),
# twice each (A/A): the 180,000-draw grid at 1, 2 and 4 threads, then
# bench --floor on it. Results in $OUT/results.tar.gz.
set -uo pipefail
BUDGET_S=${BUDGET_S:-300}
START=$(date +%s)
. docs/reports/scale/device-step.sh
device_setup
sed 's/^threads = .*/threads = [1, 2, 4]/' fixtures/bench-large.toml > fixtures/bench-large-124.toml
for run in a b; do
  step "precise-$run" 80 $B bench fixtures/bench-large-124.toml --device nvidia --repeat 200 --out "/tmp/p-$run"
  cp "/tmp/p-$run/table2.md" "$R/table2-precise-$run.md" 2>/dev/null
done
for run in a b; do
  step "floor-$run" 60 $B bench fixtures/bench-large-124.toml --device nvidia --repeat 100 --floor --no-interleaved --out "/tmp/f-$run"
  cp "/tmp/f-$run/table2.md" "$R/table2-floor-$run.md" 2>/dev/null
done
tar -czf "$OUT/results.tar.gz" -C /tmp results
cat "$R/steps.txt"
