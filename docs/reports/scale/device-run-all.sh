#!/bin/bash
# On the lent NVIDIA host, in one call of at most 10 minutes: #13's recording
# acceptance (Table 2 on the 180,000-draw grid, an A/A pair, the floor and the
# ceiling), then the seed's scale (the 4M-vertex mesh: load beside tobj, the
# cached load, Table 1/2 with the ceiling at 4M and 8M triangles, detail).
# Each step runs under what is left of BUDGET_S and is skipped when too
# little is left, so the call always ends in time with what it finished.
# The device returns at most 8 files, so everything is packed into one
# tarball, $OUT/results.tar.gz. Expects .gl/bin/vkgate (release, stripped).
#
# DEVICE=lavapipe BUDGET_S=... OUT=/tmp/x bash docs/reports/scale/device-run-all.sh
# tries the script here first.
set -uo pipefail
DEVICE=${DEVICE:-nvidia}
BUDGET_S=${BUDGET_S:-560}
START=$(date +%s)
R=/tmp/results; rm -rf "$R"; mkdir -p "$R"
if [ "$DEVICE" = nvidia ]; then
  for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
fi
export XDG_RUNTIME_DIR=/tmp XDG_CACHE_HOME=/tmp/cache
B=${B:-.gl/bin/vkgate}

. docs/reports/scale/device-step.sh

{ lscpu; nvidia-smi -L; nvidia-smi --query-gpu=name,clocks.sm,clocks.max.sm --format=csv; $B devices; } > "$R/host.txt" 2>&1

# 1. Recording: Table 2 on the 180,000-draw grid at 60 frames, A and A again.
for who in a b; do
  step "bench-large-$who" 80 $B bench fixtures/bench-large.toml --device "$DEVICE" --repeat 60 --out "/tmp/bl-$who"
  cp "/tmp/bl-$who/table2.md" "$R/table2-large-$who.md" 2>/dev/null
  cp "/tmp/bl-$who/results.json" "$R/bench-large-$who.json" 2>/dev/null
done
# 2. The floor and the grid's ceiling.
step floor-large 90 $B bench fixtures/bench-large.toml --device "$DEVICE" --repeat 40 --floor --ceiling --out /tmp/blf
cp /tmp/blf/table2.md "$R/table2-large-floor.md" 2>/dev/null
cp /tmp/blf/results.json "$R/floor-large.json" 2>/dev/null
# 3. The seed's scale: generate, load beside tobj (the second round is the
#    cached load), then Table 1/2 with the ceiling at 4M and 8M triangles.
step gen-mesh 60 $B gen-mesh --vertices "${SEED_VERTICES:-4000000}" --out fixtures/seed-scale
step load-bench 120 $B load-bench fixtures/seed-scale/seed.obj --rounds 2 --device "$DEVICE"
step seed-bench 150 $B bench fixtures/seed-scale.toml --device "$DEVICE" --repeat 10 --ceiling --ceiling-triangles 4000000 --ceiling-triangles 8000000 --out /tmp/seed
cp /tmp/seed/table2.md "$R/table2-seed.md" 2>/dev/null; cp /tmp/seed/table1.md "$R/table1-seed.md" 2>/dev/null
cp /tmp/seed/results.json "$R/seed-results.json" 2>/dev/null
# 4. Detail: full against auto at the seed's frame (1920x1080, MSAA 4).
for d in full auto; do
  step "seed-detail-$d" 60 $B render --mesh fixtures/seed-scale/seed.obj --size 1920x1080 --msaa 4 --threads 16 --repeat 10 --no-validation --device "$DEVICE" --detail $d --out "$R/seed-detail-$d.png"
done
step seed-accuracy 120 $B accuracy fixtures/seed-scale.toml --device "$DEVICE" --repeat 5 --out /tmp/acc
cp /tmp/acc/*.md "$R/" 2>/dev/null; cp /tmp/acc/results.json "$R/seed-accuracy.json" 2>/dev/null

tar -czf "$OUT/results.tar.gz" -C /tmp results
ls -la "$OUT"; cat "$R/steps.txt"
