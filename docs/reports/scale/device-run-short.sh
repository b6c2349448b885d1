#!/bin/bash
# On the lent NVIDIA host, when little device time is left: #13's recording
# acceptance alone (Table 2 on the 180,000-draw grid at 60 frames, an A/A
# pair, then the floor and the ceiling on that grid). device-run.sh is the
# full call (with the old pool beside it). Expects .gl/bin/vkgate.
set -uo pipefail
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
export XDG_RUNTIME_DIR=/tmp XDG_CACHE_HOME=/tmp/cache
B=.gl/bin/vkgate
lscpu > "$OUT/lscpu.txt" 2>&1; nvidia-smi -L >> "$OUT/lscpu.txt" 2>&1
for who in a b; do
  timeout 70 $B bench fixtures/bench-large.toml --device nvidia --repeat 60 --out /tmp/bl-$who > "$OUT/bench-large-$who.log" 2>&1
  cp /tmp/bl-$who/table2.md "$OUT/table2-large-$who.md"; cp /tmp/bl-$who/results.json "$OUT/bench-large-$who.json"
done
timeout 80 $B bench fixtures/bench-large.toml --device nvidia --repeat 40 --floor --ceiling --out /tmp/blf > "$OUT/floor-large.log" 2>&1
cp /tmp/blf/table2.md "$OUT/table2-large-floor.md"
ls -la "$OUT"
