#!/bin/bash
# This machine's half of docs/reports/scale/ (lavapipe, 2 cores). Needs
# target/release/vkgate, a vkgate-before binary (3f26f7b) as $BEFORE, and
# fixtures/seed-scale/ made by `vkgate gen-mesh --vertices 4000000`.
set -uo pipefail
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp}
B=target/release/vkgate; OUT=${OUT:-/tmp/here}; mkdir -p "$OUT"
# Table 2 on the 20,000-draw grid, before and after, interleaved (A B A' B').
for round in 1 2 3; do
  for who in before after; do
    bin=$B; [ $who = before ] && bin=$BEFORE
    $bin bench --device lavapipe --repeat 30 --out "/tmp/t2-$who-$round" > /dev/null 2>&1
    cp "/tmp/t2-$who-$round/table2.md" "$OUT/table2-$who-$round.md"
  done
done
$B bench --device lavapipe --repeat 30 --floor --ceiling --out /tmp/t2-floor > /dev/null 2>&1
cp /tmp/t2-floor/table2.md "$OUT/table2-floor-ceiling.md"
$B load-bench fixtures/seed-scale/seed.obj --rounds 2 --device lavapipe > "$OUT/load-bench.md" 2> "$OUT/load-bench.log"
for d in full auto; do
  $B render --mesh fixtures/seed-scale/seed.obj --size 1920x1080 --msaa 4 --threads 2 --repeat 3 \
    --no-validation --device lavapipe --detail $d --out "$OUT/seed-$d.png" > "$OUT/seed-detail-$d.txt" 2>&1
done
