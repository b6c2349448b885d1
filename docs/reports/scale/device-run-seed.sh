#!/bin/bash
# On the lent NVIDIA host: #13's seed-scale measurements (the second of two calls;
# device-run.sh is the first). Expects
# .gl/bin/vkgate (this commit, release, stripped) and .gl/bin/vkgate-before
# (3f26f7b: the channel-per-thread pool, one range per thread).
set -uo pipefail
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
export XDG_RUNTIME_DIR=/tmp XDG_CACHE_HOME=/tmp/cache
B=.gl/bin/vkgate; OLD=.gl/bin/vkgate-before
# 3. The seed's scale: the 4M-vertex mesh, loading side by side with tobj,
#    then its Table 1/2 and the ceiling at 4M and 8M triangles.
timeout 40 $B gen-mesh --vertices 4000000 --out fixtures/seed-scale > "$OUT/gen-mesh.log" 2>&1
timeout 120 $B load-bench fixtures/seed-scale/seed.obj --rounds 2 --device nvidia > "$OUT/load-bench.md" 2> "$OUT/load-bench.log"
timeout 150 $B bench fixtures/seed-scale.toml --device nvidia --repeat 10 --ceiling --ceiling-triangles 4000000 --ceiling-triangles 8000000 --out /tmp/seed > "$OUT/seed-bench.log" 2>&1
cp /tmp/seed/table2.md "$OUT/table2-seed.md"; cp /tmp/seed/results.json "$OUT/seed-results.json"
# 4. Detail: the 4M-vertex mesh at full and auto detail (frame time), and
#    the accuracy chart of the seed-scale suite (FLIP against the ground
#    truth for every knob, detail included).
for d in full auto; do
  timeout 60 $B render --mesh fixtures/seed-scale/seed.obj --size 1920x1080 --msaa 4 --threads 16 --repeat 10 --no-validation --device nvidia --detail $d --out "$OUT/seed-detail-$d.png" > "$OUT/seed-detail-$d.txt" 2>&1
done
timeout 120 $B accuracy fixtures/seed-scale.toml --device nvidia --repeat 5 --out /tmp/acc > "$OUT/seed-accuracy.log" 2>&1
cp /tmp/acc/*.md "$OUT/" 2>/dev/null; cp /tmp/acc/results.json "$OUT/seed-accuracy.json" 2>/dev/null
ls -la "$OUT"
