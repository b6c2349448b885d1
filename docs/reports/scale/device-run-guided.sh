#!/bin/bash
# On the lent NVIDIA host, in one call: session 10's two changes, measured.
# 1. The cached load of the 4M-vertex mesh (content hash taken while the
#    entry is read): load-bench, two rounds.
# 2. Guided pieces, A/B: Table 2 on the 180,000-draw grid with
#    .gl/bin/vkgate-ec (ec1851c: four equal pieces a thread) and
#    .gl/bin/vkgate (guided), alternated ec, new, ec, new; then the new
#    binary at 1, 2, 4, 8, 12, 14, 15 and 16 threads (is the 16th core the
#    driver's and the caller's?); the seed mesh, ec then new.
# LOAD=0 leaves out step 1. Results in $OUT/results.tar.gz.
set -uo pipefail
BUDGET_S=${BUDGET_S:-560}
START=$(date +%s)
. docs/reports/scale/device-step.sh
device_setup
EC=.gl/bin/vkgate-ec

step gen-mesh 60 $B gen-mesh --vertices 4000000 --out fixtures/seed-scale
if [ "${LOAD:-1}" = 1 ]; then
  step load-bench 120 $B load-bench fixtures/seed-scale/seed.obj --rounds 2 --device nvidia
fi
for round in 1 2; do
  for who in ec new; do
    bin=$B; [ $who = ec ] && bin=$EC
    step "bench-large-$who-$round" 60 $bin bench fixtures/bench-large.toml --device nvidia --repeat 60 --out "/tmp/bl-$who-$round"
    cp "/tmp/bl-$who-$round/table2.md" "$R/table2-large-$who-$round.md" 2>/dev/null
  done
done
sed 's/^threads = .*/threads = [1, 2, 4, 8, 12, 14, 15, 16]/' fixtures/bench-large.toml > fixtures/bench-large-sweep.toml
step bench-sweep 90 $B bench fixtures/bench-large-sweep.toml --device nvidia --repeat 40 --out /tmp/sweep
cp /tmp/sweep/table2.md "$R/table2-sweep.md" 2>/dev/null
for who in ec new; do
  bin=$B; [ $who = ec ] && bin=$EC
  step "seed-bench-$who" 60 $bin bench fixtures/seed-scale.toml --device nvidia --repeat 20 --out "/tmp/seed-$who"
  cp "/tmp/seed-$who/table2.md" "$R/table2-seed-$who.md" 2>/dev/null
done
tar -czf "$OUT/results.tar.gz" -C /tmp results
cat "$R/steps.txt"
