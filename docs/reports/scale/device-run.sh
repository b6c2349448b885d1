#!/bin/bash
# On the lent NVIDIA host: #13's measurements in one call. Expects
# .gl/bin/vkgate (this commit, release, stripped) and .gl/bin/vkgate-before
# (3f26f7b: the channel-per-thread pool, one range per thread).
set -uo pipefail
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
export XDG_RUNTIME_DIR=/tmp XDG_CACHE_HOME=/tmp/cache
B=.gl/bin/vkgate; OLD=.gl/bin/vkgate-before
lscpu > "$OUT/lscpu.txt" 2>&1; nvidia-smi -L >> "$OUT/lscpu.txt" 2>&1
# 1. Table 2 on the 180,000-draw grid, 60 frames: before, after, after again (A/A).
for who in before after after-again; do
  bin=$B; [ $who = before ] && bin=$OLD
  timeout 70 $bin bench fixtures/bench-large.toml --device nvidia --repeat 60 --out /tmp/bl-$who > "$OUT/bench-large-$who.log" 2>&1
  cp /tmp/bl-$who/table2.md "$OUT/table2-large-$who.md"; cp /tmp/bl-$who/results.json "$OUT/bench-large-$who.json"
done
# 2. The floor (and the ceiling of the grid) on both bench grids.
timeout 80 $B bench fixtures/bench-large.toml --device nvidia --repeat 40 --floor --ceiling --out /tmp/blf > "$OUT/floor-large.log" 2>&1
cp /tmp/blf/table2.md "$OUT/table2-large-floor.md"
timeout 40 $B bench --device nvidia --repeat 40 --floor --out /tmp/bf > "$OUT/floor-small.log" 2>&1
cp /tmp/bf/table2.md "$OUT/table2-small-floor.md"
# 3. The seed's scale: the 4M-vertex mesh, loading side by side with tobj,
#    then its Table 1/2 and the ceiling at 4M and 8M triangles.
timeout 40 $B gen-mesh --vertices 4000000 --out fixtures/seed-scale > "$OUT/gen-mesh.log" 2>&1
timeout 120 $B load-bench fixtures/seed-scale/seed.obj --rounds 2 --device nvidia > "$OUT/load-bench.md" 2> "$OUT/load-bench.log"
timeout 150 $B bench fixtures/seed-scale.toml --device nvidia --repeat 10 --ceiling --ceiling-triangles 4000000 --ceiling-triangles 8000000 --out /tmp/seed > "$OUT/seed-bench.log" 2>&1
cp /tmp/seed/table2.md "$OUT/table2-seed.md"; cp /tmp/seed/results.json "$OUT/seed-results.json"
ls -la $OUT
