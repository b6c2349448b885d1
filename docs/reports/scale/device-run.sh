#!/bin/bash
# On the lent NVIDIA host: #13's recording before and after the pool rework
# (device-run-all.sh measures the rest), packed into $OUT/results-pool.tar.gz
# (the device returns at most 8 files). Expects
# .gl/bin/vkgate (this commit, release, stripped) and .gl/bin/vkgate-before
# (3f26f7b: the channel-per-thread pool, one range per thread).
set -uo pipefail
REAL_OUT=$OUT
OUT=/tmp/results-pool; rm -rf "$OUT"; mkdir -p "$OUT"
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
tar -czf "$REAL_OUT/results-pool.tar.gz" -C /tmp results-pool
ls -la "$REAL_OUT"
