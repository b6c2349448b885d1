#!/bin/bash
# The timing-gate calibration on the lent NVIDIA host (see the device tool's
# README): the loader from .gl/, a release vkgate in .gl/bin, results in $OUT.
set -uo pipefail
for f in .gl/*.deb; do dpkg -x "$f" /; done; ldconfig
export XDG_RUNTIME_DIR=/tmp
if ! .gl/bin/vkgate devices >/dev/null 2>&1; then
  export VK_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
fi
B=.gl/bin/vkgate
{ lscpu | grep -E '^(CPU\(s\)|Thread|Core|Socket|Model name)'; nvidia-smi -L; $B devices; } > "$OUT/host.txt" 2>&1
for p in "${@:-10% 25%}"; do
  $B calibrate-timing 're:^mask/.*/threads-1/' --device nvidia --runs 5 --repeat 5 \
     --inject "slow-gpu=$p" --out "/tmp/tg-${p%\%}" > "$OUT/tg-${p%\%}.log" 2>&1
  cp "/tmp/tg-${p%\%}/timing-gate.md" "$OUT/tg-${p%\%}.md"
done
