#!/bin/bash
for f in .gl/*.deb; do dpkg -x $f /; done; ldconfig
export XDG_RUNTIME_DIR=/tmp XDG_CACHE_HOME=/tmp/cache
B=.gl/exp/vkgate; R=/tmp/exp; mkdir -p $R
$B gen-mesh --vertices 4000000 --out fixtures/seed-scale > $R/gen.log 2>&1
for i in 1 2; do for s in 200 30000; do
  rm -rf /tmp/o; VKGATE_EXP_SPIN_US=$s timeout 60 $B bench fixtures/bench-large.toml --device nvidia --repeat 30 --out /tmp/o > /dev/null 2>&1; cp /tmp/o/table2.md $R/large-$s-$i.md
  rm -rf /tmp/o; VKGATE_EXP_SPIN_US=$s timeout 90 $B bench fixtures/seed-scale.toml --device nvidia --repeat 10 --out /tmp/o > /dev/null 2>&1; cp /tmp/o/table2.md $R/seed-$s-$i.md
done; done
tar -czf $OUT/exp.tar.gz -C /tmp exp; ls $R
