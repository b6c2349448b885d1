#!/bin/bash
# On the lent NVIDIA host, in one call: what session 9 changed, measured.
# 1. The verdict: the default suite plain and under the picture faults (with
#    the derived levels' clear-edge check), and the profiles
#    (device-run-faults-profiles.sh, its own tarball results-2.tar.gz).
# 2. The floor at every thread count of the 180,000-draw grid (bench --floor).
# 3. Spinning between frames, A/B: Table 2 on the grid and on the seed mesh
#    with .gl/bin/vkgate-old (the commit before the spin) and .gl/bin/vkgate,
#    alternated old, new, old, new.
# 4. The cached load of the 4M-vertex mesh (load-bench, second round).
# Results in $OUT/results.tar.gz. Expects .gl/bin/vkgate and vkgate-old.
# FAULTS_S (default 190) bounds step 1; KINDS picks its faults.
set -uo pipefail
BUDGET_S=${BUDGET_S:-560}
START=$(date +%s)
. docs/reports/scale/device-step.sh
device_setup
OLD=.gl/bin/vkgate-old

step faults-profiles 200 env BUDGET_S=${FAULTS_S:-190} bash docs/reports/scale/device-run-faults-profiles.sh
step floor-large 90 $B bench fixtures/bench-large.toml --device nvidia --repeat 40 --floor --out /tmp/blf
cp /tmp/blf/table2.md "$R/table2-large-floor.md" 2>/dev/null
for round in 1 2; do
  for who in old new; do
    bin=$B; [ $who = old ] && bin=$OLD
    step "bench-large-$who-$round" 60 $bin bench fixtures/bench-large.toml --device nvidia --repeat 60 --out "/tmp/bl-$who-$round"
    cp "/tmp/bl-$who-$round/table2.md" "$R/table2-large-$who-$round.md" 2>/dev/null
  done
done
step gen-mesh 60 $B gen-mesh --vertices 4000000 --out fixtures/seed-scale
step load-bench 120 $B load-bench fixtures/seed-scale/seed.obj --rounds 2 --device nvidia
for who in old new; do
  bin=$B; [ $who = old ] && bin=$OLD
  step "seed-bench-$who" 60 $bin bench fixtures/seed-scale.toml --device nvidia --repeat 10 --out "/tmp/seed-$who"
  cp "/tmp/seed-$who/table2.md" "$R/table2-seed-$who.md" 2>/dev/null
done
tar -czf "$OUT/results.tar.gz" -C /tmp results
cat "$R/steps.txt"
