#!/bin/bash
# On the lent NVIDIA host, in one call: session 11's two changes to the
# recording pool measured, and the threads checked under the validation
# layers on a real driver for the first time.
# 1. On the 180,000-draw grid, alternated, three rounds of 100 frames:
#    .gl/bin/vkgate-guided (cc60890: guided pieces, a small piece reserved
#    for each pool thread, the caller only waits), .gl/bin/vkgate-caller
#    (d557be7: the caller records as thread 0) and .gl/bin/vkgate (no
#    piece reserved: a thread that comes after every piece is claimed is
#    not waited for).
# 2. The new binary: 1, 2 and 4 threads over 200 frames, twice (A/A); the
#    floor twice; the sweep 1-16 threads (start skew at 14, 15, 16).
# 3. The default suite under Debian's validation layers (1.3.239, unpacked
#    from .gl/extra/ into /tmp/vvl).
# 4. The seed mesh (15,610 draws), guided then new.
# ROUNDS (3) sets step 1's rounds; PRECISE=0, SEED=0 leave out step 2's
# 200-frame runs and step 4. Results in $OUT/results.tar.gz.
set -uo pipefail
BUDGET_S=${BUDGET_S:-400}
START=$(date +%s)
. docs/reports/scale/device-step.sh
device_setup
OLD=.gl/bin/vkgate-guided
CALLER=.gl/bin/vkgate-caller

for round in $(seq "${ROUNDS:-3}"); do
  for who in guided caller new; do
    bin=$B; [ $who = guided ] && bin=$OLD; [ $who = caller ] && bin=$CALLER
    step "bench-large-$who-$round" 40 $bin bench fixtures/bench-large.toml --device nvidia --repeat 100 --out "/tmp/bl-$who-$round"
    cp "/tmp/bl-$who-$round/table2.md" "$R/table2-large-$who-$round.md" 2>/dev/null
  done
done
sed 's/^threads = .*/threads = [1, 2, 4]/' fixtures/bench-large.toml > fixtures/bench-large-124.toml
for run in a b; do
  [ "${PRECISE:-1}" = 1 ] || break
  step "precise-$run" 80 $B bench fixtures/bench-large-124.toml --device nvidia --repeat 200 --out "/tmp/p-$run"
  cp "/tmp/p-$run/table2.md" "$R/table2-precise-$run.md" 2>/dev/null
done
for run in a b; do
  step "floor-$run" 60 $B bench fixtures/bench-large-124.toml --device nvidia --repeat 100 --floor --no-interleaved --out "/tmp/f-$run"
  cp "/tmp/f-$run/table2.md" "$R/table2-floor-$run.md" 2>/dev/null
done
sed 's/^threads = .*/threads = [1, 2, 4, 8, 12, 14, 15, 16]/' fixtures/bench-large.toml > fixtures/bench-large-sweep.toml
step bench-sweep 90 $B bench fixtures/bench-large-sweep.toml --device nvidia --repeat 60 --out /tmp/sweep
cp /tmp/sweep/table2.md "$R/table2-sweep.md" 2>/dev/null

dpkg -x .gl/extra/vulkan-validationlayers_*.deb /tmp/vvl
step validated 120 env VK_ADD_LAYER_PATH=/tmp/vvl/usr/share/vulkan/explicit_layer.d \
  LD_LIBRARY_PATH=/tmp/vvl/usr/lib/x86_64-linux-gnu \
  $B run --device nvidia --reruns 0 --out /tmp/validated
for f in summary.md failures.csv results.jsonl; do cp "/tmp/validated/$f" "$R/validated-$f" 2>/dev/null; done
python3 - > "$R/validated-header.txt" 2>&1 <<'PY'
import json
r = json.load(open("/tmp/validated/results.json"))
print(json.dumps(r.get("header", {}).get("validation"), indent=1))
from collections import Counter
print(Counter(c["outcome"] for c in r["cases"]))
print(sum("validation" in (c.get("message") or "") for c in r["cases"]), "cases say validation")
PY

[ "${SEED:-1}" = 1 ] && step gen-mesh 60 $B gen-mesh --vertices 4000000 --out fixtures/seed-scale
for who in guided new; do
  [ "${SEED:-1}" = 1 ] || break
  bin=$B; [ $who = guided ] && bin=$OLD
  step "seed-bench-$who" 60 $bin bench fixtures/seed-scale.toml --device nvidia --repeat 20 --out "/tmp/seed-$who"
  cp "/tmp/seed-$who/table2.md" "$R/table2-seed-$who.md" 2>/dev/null
done
tar -czf "$OUT/results.tar.gz" -C /tmp results
cat "$R/steps.txt"
