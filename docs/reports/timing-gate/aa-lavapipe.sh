#!/bin/bash
# Interleaved A/A on lavapipe: 10 runs of the same configuration, A B A B ...;
# each B run is reported against all 5 A runs; counts regressed metrics.
export XDG_RUNTIME_DIR=/tmp
B=target/debug/vkgate
rm -rf /tmp/aa2; mkdir -p /tmp/aa2
for i in 1 2 3 4 5; do
  for s in A B; do $B run --no-validation --repeat 5 threads-1/msaa-4 --out /tmp/aa2/$s$i >/dev/null 2>&1; done
done
total=0; regressed=0
for i in 1 2 3 4 5; do
  $B report /tmp/aa2/B$i /tmp/aa2/A1 /tmp/aa2/A2 /tmp/aa2/A3 /tmp/aa2/A4 /tmp/aa2/A5 > /tmp/aa2/rep$i.txt 2>&1
  head -c 0 /dev/null
  n=$(grep -cE '^\| `.*\| (gpu_ms|frame_ms|record_ms) \|' /tmp/aa2/rep$i.txt)
  r=$(grep -c 'slower (regression)' /tmp/aa2/rep$i.txt)
  total=$((total+n)); regressed=$((regressed+r))
  grep -E '^\*\*' /tmp/aa2/rep$i.txt
done
echo "A/A: $regressed regressed of $total metric comparisons"
